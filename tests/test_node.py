"""The ROS 2 node in-process: node and test client on one executor, real rclpy and DDS."""

import math

import pytest

from ros_support import Recorder, RosHarness  # noqa: I100  (skips the module without rclpy)

from conveying_reference import REFERENCE_REL, reference_velocity  # noqa: E402

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import AccelStamped, WrenchStamped  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

from feeder_model.ros.node import FeederModelNode  # noqa: E402
from feeder_model.ros.interface import LATCHED_QOS  # noqa: E402
from feeder_model.core.parameters import PARAMETER_SPECS  # noqa: E402

NS = "/line1/feeder_a"
pytestmark = pytest.mark.ros


class NodeUnderTest:
    """A FeederModelNode in namespace NS with a client that records every output topic."""

    def __init__(self, config="bfv", extra_args=(), params_file=None):
        path = params_file or resolve_config(config)
        self.ros = RosHarness(["--ros-args", "--params-file", str(path), "-r", f"__ns:={NS}",
                               *extra_args])
        self.node = self.ros.add(FeederModelNode(context=self.ros.context,
                                                 params_files=[str(path)]))
        self.client = self.ros.client()
        c = self.client
        self.bowl = Recorder(c, AccelStamped, f"{NS}/prediction/bowl_acceleration", 1000)
        self.base = Recorder(c, AccelStamped, f"{NS}/prediction/base_acceleration", 1000)
        self.force = Recorder(c, WrenchStamped, f"{NS}/prediction/floor_force", 1000)
        self.response = Recorder(c, Float64MultiArray, f"{NS}/prediction/response", 1000)
        self.modes = Recorder(c, Float64MultiArray, f"{NS}/prediction/natural_frequencies",
                              LATCHED_QOS)
        self.diagnostics = Recorder(c, DiagnosticArray, "/diagnostics", 1000)
        self.frequency_pub = c.create_publisher(Float64, f"{NS}/drive/frequency", 100)
        self.amplitude_pub = c.create_publisher(Float64, f"{NS}/drive/amplitude", 100)
        assert self.ros.spin_until(lambda: len(self.modes) >= 1
                                   and self.frequency_pub.get_subscription_count() == 1
                                   and self.amplitude_pub.get_subscription_count() == 1)

    def handled(self):
        """Commands the node has taken (accepted or rejected), from its service."""
        return self.node.service.accepted + self.node.service.rejected

    def drive(self, frequency=None, amplitude=None, expect_prediction=True):
        before, handled = len(self.response), self.handled()
        sent = (amplitude is not None) + (frequency is not None)
        if amplitude is not None:
            self.amplitude_pub.publish(Float64(data=float(amplitude)))
        if frequency is not None:
            self.frequency_pub.publish(Float64(data=float(frequency)))
        if expect_prediction:
            assert self.ros.spin_until(lambda: len(self.response) > before
                                       and len(self.force) == len(self.response)
                                       and len(self.bowl) == len(self.response)
                                       and len(self.base) == len(self.response))
        else:
            # the event that the node has taken the commands, then what it would have
            # published by now (same process, same executor: it is already in the queue)
            assert self.ros.spin_until(lambda: self.handled() >= handled + sent)
            self.ros.spin_for(0.05)

    def set_parameters(self, *parameters):
        """Call the node's set_parameters service like `ros2 param set` does."""
        service = self.client.create_client(SetParameters, f"{NS}/feeder_model_node/set_parameters")
        assert service.wait_for_service(timeout_sec=5.0)
        request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in parameters])
        future = service.call_async(request)
        assert self.ros.spin_until(future.done)
        self.client.destroy_client(service)
        return future.result().results

    def errors(self):
        return [s for a in self.diagnostics.messages for s in a.status
                if s.level == DiagnosticStatus.ERROR]

    def close(self):
        self.ros.close()


@pytest.fixture()
def bfv_node():
    harness = NodeUnderTest("bfv")
    yield harness
    harness.close()


def assert_messages_equal_core(harness, model, frequency, force=None):
    p = model.predict(frequency, force)
    a = p.accelerations
    bowl, base = harness.bowl.last.accel, harness.base.last.accel
    for got, want in ((bowl.linear.z, a["bowl_vertical"]), (bowl.linear.y, a["bowl_tangential"]),
                      (bowl.angular.z, a["bowl_angular"]), (base.linear.z, a["base_vertical"]),
                      (base.linear.y, a["base_tangential"]), (base.angular.z, a["base_angular"])):
        assert got == pytest.approx(want, rel=1e-9, abs=0)
    assert (bowl.linear.x, bowl.angular.x, bowl.angular.y) == (0.0, 0.0, 0.0)
    wrench = harness.force.last.wrench
    f = p.floor_forces
    assert wrench.force.z == pytest.approx(f["vertical"], rel=1e-9)
    assert wrench.force.y == pytest.approx(f["tangential"], rel=1e-9)
    assert wrench.torque.z == pytest.approx(f["torque"], rel=1e-9)
    data = list(harness.response.last.data)
    assert len(data) == 8
    for i, value in enumerate(p.response):
        assert complex(data[2 * i], data[2 * i + 1]) == pytest.approx(value, rel=1e-9)


def test_predictions_on_every_topic_equal_the_core(bfv_node):
    model = feeder_model.load("bfv")
    bfv_node.drive(frequency=49.0)
    assert_messages_equal_core(bfv_node, model, 49.0)
    assert bfv_node.bowl.last.header.frame_id == "feeder_base"
    dims = bfv_node.response.last.layout.dim
    assert [d.size for d in dims] == [4, 2] and "theta_p" in dims[0].label and "im" in dims[1].label
    bfv_node.drive(frequency=30.0)
    assert_messages_equal_core(bfv_node, model, 30.0)


def test_stamp_comes_from_the_node_clock(bfv_node):
    before = bfv_node.node.get_clock().now().nanoseconds
    bfv_node.drive(frequency=49.0)
    stamp = bfv_node.bowl.last.header.stamp
    ns = stamp.sec * 10 ** 9 + stamp.nanosec
    assert before <= ns <= bfv_node.node.get_clock().now().nanoseconds
    assert bfv_node.force.last.header.stamp == stamp


def test_no_prediction_before_the_first_valid_frequency(bfv_node):
    bfv_node.drive(amplitude=200.0, expect_prediction=False)
    bfv_node.drive(frequency=math.nan, expect_prediction=False)
    assert len(bfv_node.response) == 0 and len(bfv_node.bowl) == 0
    assert bfv_node.node.prediction is None


def test_amplitude_command_scales_the_prediction(bfv_node):
    model = feeder_model.load("bfv")
    bfv_node.drive(frequency=49.0)
    assert_messages_equal_core(bfv_node, model, 49.0, model.params.magnet_force)
    bfv_node.drive(amplitude=650.0)  # republished with the new force
    assert_messages_equal_core(bfv_node, model, 49.0, 650.0)
    assert bfv_node.force.last.wrench.force.z == pytest.approx(
        2 * model.predict(49.0).floor_forces["vertical"], rel=1e-9)


def test_late_subscriber_gets_the_natural_frequencies(bfv_node):
    bfv_node.ros.spin_for(0.2)
    late = Recorder(bfv_node.client, Float64MultiArray,
                    f"{NS}/prediction/natural_frequencies", LATCHED_QOS)
    assert bfv_node.ros.spin_until(lambda: len(late) == 1)
    assert list(late.last.data) == pytest.approx(list(feeder_model.load("bfv").natural_frequencies),
                                                 rel=1e-12)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 0.0, -49.0, 1e308, 5e-324, 1e5])
def test_bad_frequency_gives_error_diagnostic_and_keeps_the_prediction(bfv_node, bad):
    bfv_node.drive(frequency=49.0)
    kept = bfv_node.node.prediction
    count = len(bfv_node.response)
    bfv_node.drive(frequency=bad, expect_prediction=False)
    assert bfv_node.ros.spin_until(lambda: len(bfv_node.errors()) >= 1)
    error = bfv_node.errors()[-1]
    assert "drive/frequency" in error.message and "frequency_hz" in error.message
    assert len(bfv_node.response) == count  # nothing published for a rejected command
    assert bfv_node.node.prediction is kept
    bfv_node.drive(frequency=50.0)  # and the node still works
    assert_messages_equal_core(bfv_node, feeder_model.load("bfv"), 50.0)


@pytest.mark.parametrize("bad", [math.nan, -325.0, -5e-324, math.inf, 1e300])
def test_bad_amplitude_is_rejected(bfv_node, bad):
    bfv_node.drive(frequency=49.0)
    bfv_node.drive(amplitude=bad, expect_prediction=False)
    assert bfv_node.ros.spin_until(lambda: len(bfv_node.errors()) >= 1)
    assert "magnet_force_n" in bfv_node.errors()[-1].message
    bfv_node.drive(frequency=49.0)
    assert_messages_equal_core(bfv_node, feeder_model.load("bfv"), 49.0)  # default force kept


# Every value is inside the ROS descriptor's range (or has no range), so it is the core that
# refuses it, with its own wording: a node whose on-set callback forgot to validate would
# accept them all.
@pytest.mark.parametrize("name, value, reason", [
    ("spring_angle_deg", 90.0, "spring_angle_deg=90.0: within 1 deg of 90 deg, tan(phi_z) is "
                               "singular"),
    ("modal_damping", [0.01, 0.02, 1.5], "modal_damping[2]=1.5: must be in [0.001, 0.999]"),
    ("modal_damping", [0.0, 0.0, 0.0], "modal_damping[0]=0.0: must be in [0.001, 0.999]"),
    ("architecture", "diagonal", "architecture='diagonal': must be one of vertical | tangential"),
    ("architecture", "tangential",
     "magnet_radius: missing, required by architecture='tangential'"),
])
def test_rejected_parameter_update_keeps_the_old_model(bfv_node, name, value, reason):
    bfv_node.drive(frequency=49.0)
    old_model, modes_before = bfv_node.node.model, len(bfv_node.modes)
    results = bfv_node.set_parameters(Parameter(name, value=value))
    assert not results[0].successful and results[0].reason == reason
    assert bfv_node.node.model is old_model
    bfv_node.ros.spin_for(0.2)
    assert len(bfv_node.modes) == modes_before
    bfv_node.drive(frequency=49.0)
    assert_messages_equal_core(bfv_node, feeder_model.load("bfv"), 49.0)


def test_accepted_parameter_update_rebuilds_and_republishes(bfv_node):
    bfv_node.drive(frequency=49.0)
    count = len(bfv_node.response)
    results = bfv_node.set_parameters(Parameter("spring_angle_deg", value=100.0))
    assert results[0].successful
    modified = feeder_model.load("bfv", {"spring_angle_deg": 100.0})
    assert bfv_node.ros.spin_until(lambda: len(bfv_node.response) > count
                                   and len(bfv_node.modes) >= 2)
    assert list(bfv_node.modes.last.data) == pytest.approx(list(modified.natural_frequencies))
    assert_messages_equal_core(bfv_node, modified, 49.0)
    # Section 4 of the paper: 56 N vertical peak-to-peak into the floor with Phi_z = 100 deg.
    assert 2 * bfv_node.force.last.wrench.force.z == pytest.approx(56.0, rel=0.01)


def test_integer_value_for_a_double_parameter_is_accepted_at_runtime(bfv_node):
    service_param = ParameterMsg(name="base_mass", value=ParameterValue(
        type=ParameterType.PARAMETER_INTEGER, integer_value=40))
    results = bfv_node.set_parameters(Parameter.from_parameter_msg(service_param))
    assert results[0].successful
    assert bfv_node.node.get_parameter("base_mass").value == 40.0
    assert bfv_node.node.get_parameter("base_mass").type_ == Parameter.Type.DOUBLE
    assert bfv_node.node.model.params.base_mass == 40.0


def test_integer_yaml_value_in_the_params_file_works(tmp_path):
    text = resolve_config("bfv").read_text().replace("base_mass: 39.0", "base_mass: 39")
    text = text.replace("    frame_id: feeder_base", "    bowl_sensor_radius: 1\n    frame_id: feeder_base")
    assert "base_mass: 39 " in text and "bowl_sensor_radius: 1\n" in text
    path = tmp_path / "int.yaml"
    path.write_text(text)
    harness = NodeUnderTest(params_file=path)
    try:
        params = harness.node.model.params
        assert params.base_mass == 39.0 and params.bowl_sensor_radius == 1.0
        assert harness.node.get_parameter("base_mass").type_ == Parameter.Type.DOUBLE
    finally:
        harness.close()


@pytest.mark.parametrize("old, new, message", [
    ("bowl_mass:", "bowl_mas:", "bowl_mas: unknown parameter"),
    ("spring_angle_deg: 105.0", "spring_angle_deg: 90.0", "spring_angle_deg=90.0"),
], ids=["unknown-key", "invalid-value"])
def test_bad_params_file_refuses_to_start_in_process(tmp_path, old, new, message):
    path = tmp_path / "bad.yaml"
    path.write_text(resolve_config("bfv").read_text().replace(old, new))
    ros = RosHarness(["--ros-args", "--params-file", str(path)])
    try:
        with pytest.raises(feeder_model.FeederConfigError, match=message):
            FeederModelNode(context=ros.context)
    finally:
        ros.close()


def statuses(harness):
    """Every diagnostic status of the node under test, in arrival order."""
    name = f"{NS}/feeder_model_node: feeder model"
    return [s for a in harness.diagnostics.messages for s in a.status if s.name == name]


def test_diagnostics_warn_at_once_on_entering_and_ok_on_leaving_the_band(bfv_node):
    # Bug caught: the immediate status on a level change never published (only the 1 Hz
    # timer), or published before the prediction that caused it. Waits for the message on the
    # topic, well before the 1 s timer could have sent it.
    bfv_node.drive(frequency=49.0)  # 5.8 % below mode 3: outside the 2 % band
    assert bfv_node.ros.spin_until(lambda: len(statuses(bfv_node)) >= 1, 0.5)
    status = statuses(bfv_node)[-1]
    assert status.level == DiagnosticStatus.OK
    keys = {kv.key: kv.value for kv in status.values}
    assert float(keys["drive_frequency_hz"]) == 49.0 and keys["nearest_mode"] == "3"
    count = len(statuses(bfv_node))
    bfv_node.drive(frequency=51.5)  # 1.0 % below 52.03 Hz
    assert bfv_node.ros.spin_until(lambda: len(statuses(bfv_node)) > count, 0.5)
    status = statuses(bfv_node)[count]
    assert status.level == DiagnosticStatus.WARN and "mode 3 (52.03 Hz)" in status.message
    count = len(statuses(bfv_node))
    bfv_node.drive(frequency=49.0)
    assert bfv_node.ros.spin_until(lambda: len(statuses(bfv_node)) > count, 0.5)
    assert statuses(bfv_node)[count].level == DiagnosticStatus.OK


def test_drive_off_predicts_zero_and_says_so(bfv_node):
    # Issue 9, item 7: a line controller switching the magnets off (amplitude 0) got an ERROR
    # and kept the last non-zero prediction.
    bfv_node.drive(frequency=49.0)
    assert bfv_node.force.last.wrench.force.z > 60.0
    bfv_node.drive(amplitude=0.0)
    assert bfv_node.force.last.wrench.force.z == 0.0
    assert bfv_node.bowl.last.accel.linear.z == 0.0 and bfv_node.base.last.accel.linear.y == 0.0
    assert bfv_node.ros.spin_until(lambda: "drive off" in statuses(bfv_node)[-1].message, 2.0)
    assert statuses(bfv_node)[-1].level == DiagnosticStatus.OK and not bfv_node.errors()


def test_drive_above_the_validity_limit_warns(bfv_node):
    # Issue 9, item 9: 150 Hz is above the bowl's own modes (paper Fig. 4): not OK.
    bfv_node.drive(frequency=150.0)
    assert bfv_node.ros.spin_until(
        lambda: statuses(bfv_node) and statuses(bfv_node)[-1].level == DiagnosticStatus.WARN,
        2.0)
    assert "rigid-body validity limit 100 Hz" in statuses(bfv_node)[-1].message


def test_diagnostics_warn_when_commands_go_stale():
    # The 1 Hz diagnostics timer reports the stale drive (no private call).
    harness = NodeUnderTest("bft", extra_args=["-p", "stale_timeout:=0.2"])
    try:
        harness.drive(frequency=45.0)
        assert harness.ros.spin_until(
            lambda: any(s.level == DiagnosticStatus.WARN and "stale" in s.message
                        for s in statuses(harness)), 5.0)
    finally:
        harness.close()


def test_runtime_changes_of_the_node_settings(bfv_node):
    # Bug caught: settings read once at start-up (publish_rate timer never made, frame_id
    # cached, band frozen), or a setting change that rebuilds nothing but is reported applied.
    bfv_node.drive(frequency=49.0)
    results = bfv_node.set_parameters(Parameter("frame_id", value="feeder_a_base"),
                                      Parameter("resonance_warning_band", value=0.1))
    assert all(r.successful for r in results)
    # the band now covers 49 Hz (5.8 % below mode 3): the status turns WARN at once
    assert bfv_node.ros.spin_until(
        lambda: statuses(bfv_node)[-1].level == DiagnosticStatus.WARN, 2.0)
    bfv_node.drive(frequency=49.0)
    assert bfv_node.bowl.last.header.frame_id == "feeder_a_base"
    count = len(bfv_node.bowl)
    assert bfv_node.set_parameters(Parameter("publish_rate", value=50.0))[0].successful
    assert bfv_node.ros.spin_until(lambda: len(bfv_node.bowl) >= count + 10, 5.0)
    assert bfv_node.set_parameters(Parameter("publish_rate", value=0.0))[0].successful
    bfv_node.ros.spin_for(0.1)
    count = len(bfv_node.bowl)
    bfv_node.ros.spin_for(0.3)
    assert len(bfv_node.bowl) == count  # republishing stopped
    refused = bfv_node.set_parameters(Parameter("frame_id", value="with space"))
    assert not refused[0].successful and "frame_id" in refused[0].reason
    bfv_node.drive(frequency=49.0)
    assert bfv_node.bowl.last.header.frame_id == "feeder_a_base"


def test_publish_rate_republishes_the_last_prediction():
    harness = NodeUnderTest("bfv", extra_args=["-p", "publish_rate:=50.0"])
    try:
        harness.drive(frequency=49.0)
        count = len(harness.bowl)
        harness.ros.spin_for(0.5)
        assert len(harness.bowl) - count >= 10  # ~25 expected at 50 Hz
        assert harness.bowl.last.accel.linear.z == pytest.approx(
            feeder_model.load("bfv").predict(49.0).accelerations["bowl_vertical"], rel=1e-9)
    finally:
        harness.close()


def test_use_sim_time_stamps_with_the_simulated_clock():
    from rosgraph_msgs.msg import Clock
    harness = NodeUnderTest("bfv", extra_args=["-p", "use_sim_time:=true"])
    try:
        clock_pub = harness.client.create_publisher(Clock, "/clock", 10)
        sim = Clock()
        sim.clock.sec, sim.clock.nanosec = 1234, 500
        assert harness.ros.spin_until(lambda: clock_pub.get_subscription_count() >= 1)
        clock_pub.publish(sim)
        assert harness.ros.spin_until(
            lambda: harness.node.get_clock().now().nanoseconds == 1234 * 10 ** 9 + 500)
        harness.drive(frequency=49.0)
        assert (harness.bowl.last.header.stamp.sec, harness.bowl.last.header.stamp.nanosec) == (
            1234, 500)
    finally:
        harness.close()


def test_every_core_parameter_is_declared_with_units_and_range(bfv_node):
    for spec in PARAMETER_SPECS:
        descriptor = bfv_node.node.describe_parameter(spec.name)
        if spec.unit:
            assert f"[{spec.unit}]" in descriptor.description, spec.name
        if spec.kind == "float":
            assert descriptor.floating_point_range, spec.name
            assert descriptor.floating_point_range[0].to_value == spec.high
            # optional ones take 0.0 (= not set) too, and keep a negative bound (a clipped
            # range refused the mirror helix track_angle_deg = -3 of the BFT preset)
            low = spec.low if spec.required else min(0.0, spec.low)
            assert descriptor.floating_point_range[0].from_value == low, spec.name
        if spec.kind == "int":
            # an optional integer (coil_turns) takes 0 (= not set) too, as the doubles 0.0
            low = spec.low if spec.required else min(0, spec.low)
            assert descriptor.integer_range[0].from_value == low, spec.name


def test_frame_id_parameter_sets_the_header():
    harness = NodeUnderTest("bfv", extra_args=["-p", "frame_id:=feeder_a_base"])
    try:
        harness.drive(frequency=49.0)
        assert harness.bowl.last.header.frame_id == "feeder_a_base"
        assert harness.force.last.header.frame_id == "feeder_a_base"
    finally:
        harness.close()


def launch_wide_file(tmp_path, own_extra=""):
    """A params file shared across a launch: a /** section for every node (rclpy's own
    parameters and another node's key) before the feeder's own section."""
    feeder = resolve_config("bfv").read_text().split("ros__parameters:", 1)[1]
    path = tmp_path / "launch.yaml"
    path.write_text("/**:\n  ros__parameters:\n    use_sim_time: false\n"
                    "    start_type_description_service: true\n"
                    "    controller_gain: 3.0\n"
                    "/**/feeder_model_node:\n  ros__parameters:" + own_extra + feeder)
    return path


def test_a_launch_wide_params_file_starts_the_node_and_warns_once(tmp_path, capfd):
    # Issue 9, item 5: rclpy's own parameters and another node's key in /** stopped start-up.
    harness = NodeUnderTest(params_file=launch_wide_file(tmp_path))
    try:
        assert harness.node.model.params == feeder_model.load("bfv").params
        harness.drive(frequency=49.0)
        assert_messages_equal_core(harness, feeder_model.load("bfv"), 49.0)
    finally:
        harness.close()
    err = capfd.readouterr().err
    assert err.count("controller_gain") == 1 and "ignoring parameters given to every node" in err


def test_a_typo_in_the_nodes_own_section_still_stops_it(tmp_path):
    path = launch_wide_file(tmp_path, own_extra="\n    bowl_mas: 24.0")
    ros = RosHarness(["--ros-args", "--params-file", str(path)])
    try:
        with pytest.raises(feeder_model.FeederConfigError,
                           match="bowl_mas: unknown parameter .did you mean 'bowl_mass'"):
            FeederModelNode(context=ros.context, params_files=[str(path)])
    finally:
        ros.close()


def test_without_a_params_file_the_error_says_how_to_pass_one():
    # Issue 9, item 10: the message was only "no value for node /feeder_model_node".
    ros = RosHarness([])
    try:
        with pytest.raises(feeder_model.FeederConfigError) as info:
            FeederModelNode(context=ros.context, params_files=[])
        assert "--ros-args --params-file FILE" in str(info.value)
        assert str(info.value).startswith("architecture: missing required parameter")
    finally:
        ros.close()


def test_a_best_effort_command_publisher_is_heard_with_the_documented_qos_override(tmp_path):
    # Issue 9, item 11: a best-effort drive/* publisher gets nothing from a reliable
    # subscription (DDS QoS compatibility); the README's topic table gives this override.
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    text = resolve_config("bfv").read_text().replace(
        "    frame_id: feeder_base",
        f"    qos_overrides:\n      {NS}/drive/frequency:\n        subscription:\n"
        "          reliability: best_effort\n    frame_id: feeder_base")
    path = tmp_path / "best_effort.yaml"
    path.write_text(text)
    harness = NodeUnderTest(params_file=path)
    try:
        best_effort = harness.client.create_publisher(
            Float64, f"{NS}/drive/frequency",
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        assert harness.ros.spin_until(lambda: best_effort.get_subscription_count() == 1)
        # DDS matches the endpoints asynchronously: resend until the node has heard one
        assert harness.ros.spin_until(
            lambda: best_effort.publish(Float64(data=49.0)) or len(harness.response) > 0, 10.0)
        assert harness.ros.spin_until(lambda: len(harness.bowl) == len(harness.response)
                                      and len(harness.force) == len(harness.response))
        assert_messages_equal_core(harness, feeder_model.load("bfv"), 49.0)
    finally:
        harness.close()
    # the override stays the node's: rclpy writes it into the profile it is given, and the
    # shared COMMAND_QOS once came out best-effort for every later node of the process (an
    # in-process controller's drive/amplitude writer then reached no reliable reader)
    from feeder_model.ros.interface import COMMAND_QOS
    assert COMMAND_QOS.reliability == ReliabilityPolicy.RELIABLE


# ----------------------------------------------------------------------------- conveying
def conveying_recorders(harness):
    from geometry_msgs.msg import TwistStamped
    harness.conveying = Recorder(harness.client, TwistStamped, f"{NS}/prediction/conveying", 1000)
    harness.feed_rate = Recorder(harness.client, Float64, f"{NS}/prediction/feed_rate", 1000)
    return harness


def test_conveying_and_feed_rate_follow_each_command(bfv_node):
    # Issue 10: the node publishes the parts' mean velocity and the feed rate of the model's
    # track (BFV preset: r_t 0.1605 m, alpha 3 deg, pitch 25 mm). Bugs caught: conveying of a
    # stale command, a feed rate not 60 v / pitch, angular velocity not v cos(alpha) / r_t.
    # Expected velocities: the fixed-step reference (tests/conveying_reference.py), 5.8 mm/s
    # at 49 Hz and 276 mm/s at 51 Hz.
    conveying_recorders(bfv_node)
    for frequency in (49.0, 51.0):
        bfv_node.drive(frequency=frequency)
        velocity = reference_velocity("bfv", frequency)
        assert bfv_node.ros.spin_until(
            lambda: bfv_node.feed_rate.messages
            and bfv_node.feed_rate.last.data == pytest.approx(60.0 * velocity / 0.025,
                                                              rel=REFERENCE_REL))
        assert bfv_node.ros.spin_until(lambda: len(bfv_node.conveying) == len(bfv_node.feed_rate))
        twist = bfv_node.conveying.last.twist
        assert twist.linear.x == pytest.approx(velocity, rel=REFERENCE_REL)
        assert bfv_node.feed_rate.last.data == pytest.approx(
            60.0 * twist.linear.x / 0.025, rel=1e-12)
        assert twist.angular.z == pytest.approx(
            twist.linear.x * math.cos(math.radians(3.0)) / 0.1605, rel=1e-12)
        assert bfv_node.conveying.last.header.frame_id == "feeder_base"
    assert bfv_node.ros.spin_until(
        lambda: {kv.key: kv.value for kv in statuses(bfv_node)[-1].values}.get(
            "conveying_regime") == "hopping", 3.0)


@pytest.mark.parametrize("extra, frequency, fragment", [
    ("    track_angle_deg: -3.0\n", 49.0, "parts convey backwards"),
    ("", 30.0, "parts do not move at 30 Hz"),
], ids=["backwards", "at-rest"])
def test_conveying_backwards_or_not_at_all_warns(tmp_path, extra, frequency, fragment):
    # The BFV throws its parts towards +theta_p: on a helix rising towards -theta_p they go
    # down (-70 mm/s); at 30 Hz the bowl (0.5 g) does not move them at all.
    text = resolve_config("bfv").read_text().replace(
        "    track_angle_deg: 3.0               # deg, alpha, rising towards +theta_p\n", extra)
    path = tmp_path / "track.yaml"
    path.write_text(text)
    harness = conveying_recorders(NodeUnderTest(params_file=path))
    try:
        harness.drive(frequency=frequency)
        assert harness.ros.spin_until(
            lambda: statuses(harness) and fragment in statuses(harness)[-1].message
            and harness.conveying.messages, 3.0)
        assert statuses(harness)[-1].level == DiagnosticStatus.WARN
        if extra:
            assert harness.conveying.last.twist.linear.x < -0.05
        else:
            assert harness.conveying.last.twist.linear.x == 0.0
    finally:
        harness.close()


def test_without_a_track_no_conveying_is_published(tmp_path):
    text = "\n".join(line for line in resolve_config("bfv").read_text().splitlines()
                     if not line.strip().startswith(("track_", "friction", "static_friction",
                                                     "restitution", "part_pitch")))
    path = tmp_path / "no_track.yaml"
    path.write_text(text + "\n")
    harness = conveying_recorders(NodeUnderTest(params_file=path))
    try:
        harness.drive(frequency=49.0)
        harness.ros.spin_for(0.2)
        assert len(harness.conveying) == 0 and len(harness.feed_rate) == 0
        assert_messages_equal_core(harness, feeder_model.load("bfv"), 49.0)
    finally:
        harness.close()


def test_runaway_parts_warn_and_publish_no_velocity(tmp_path):
    # Issue 17 item 8: on a 30 deg track (BFV mu_k 0.4: friction angle 21.8 deg) the node
    # published -11195 parts/min, a "mean" that grows with the averaging window. Expected: a
    # WARN naming the runaway and nothing on prediction/conveying or prediction/feed_rate.
    # The publishers are counted in this process: the conveying would be published before
    # the diagnostics of the same computation, so the WARN's arrival closes the window.
    # Bugs caught: a number published for a runaway, or no WARN.
    text = resolve_config("bfv").read_text().replace(
        "    track_angle_deg: 3.0               # deg, alpha, rising towards +theta_p\n",
        "    track_angle_deg: 30.0\n")
    path = tmp_path / "steep.yaml"
    path.write_text(text)
    harness = conveying_recorders(NodeUnderTest(params_file=path))
    published = []
    interface = harness.node.interface
    for publisher in (interface._conveying_pub, interface._feed_rate_pub):
        publisher.publish = lambda msg, sent=published: sent.append(msg)
    try:
        harness.drive(frequency=50.0)
        assert harness.ros.spin_until(
            lambda: statuses(harness)
            and statuses(harness)[-1].message.startswith("parts run away down the track "
                                                         "at 50 Hz"), 5.0)
        status = statuses(harness)[-1]
        assert status.level == DiagnosticStatus.WARN
        values = {kv.key: kv.value for kv in status.values}
        assert values["conveying_regime"] == "runaway" and "feed_rate_parts_per_min" not in values
        assert published == []
    finally:
        harness.close()


def test_a_node_section_written_twice_is_refused_at_start_up(tmp_path):
    # Issue 17 item 13: rclpy merges "/line1/feeder_a/feeder_model_node" and
    # "line1/feeder_a/feeder_model_node" (the later base_mass 50 would win silently); the
    # node refuses the file as it refuses a literally repeated key. Bug caught: the check
    # only in the CLI's reader.
    path = tmp_path / "twice.yaml"
    fqn = f"{NS}/feeder_model_node"
    text = resolve_config("bfv").read_text().replace("/**/feeder_model_node:", f"{fqn}:")
    path.write_text(text + f"{fqn[1:]}:\n  ros__parameters:\n    base_mass: 50.0\n")
    ros = RosHarness(["--ros-args", "--params-file", str(path), "-r", f"__ns:={NS}"])
    try:
        with pytest.raises(feeder_model.FeederConfigError,
                           match=f"'{fqn[1:]}': the same node as the section '{fqn}'"):
            FeederModelNode(context=ros.context, params_files=[str(path)])
    finally:
        ros.close()
