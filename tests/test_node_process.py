"""The node as its own process (the installed console script), driven over DDS on loopback."""

import os
import signal
import subprocess

import pytest

from ros_support import (NodeProcess, Recorder, RosHarness, next_domain_id,  # noqa: I100
                         node_command)
from wait_support import wait_until  # noqa: I100

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402
from feeder_model.ros.interface import LATCHED_QOS  # noqa: E402

from geometry_msgs.msg import AccelStamped, WrenchStamped  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

pytestmark = pytest.mark.ros


class Client:
    """Test client in its own context, on the node's domain."""

    def __init__(self, domain_id, namespace):
        self.ros = RosHarness(domain_id=domain_id)
        self.node = self.ros.client("process_test_client")
        ns = namespace
        self.bowl = Recorder(self.node, AccelStamped, f"{ns}/prediction/bowl_acceleration", 100)
        self.force = Recorder(self.node, WrenchStamped, f"{ns}/prediction/floor_force", 100)
        self.response = Recorder(self.node, Float64MultiArray, f"{ns}/prediction/response", 100)
        self.modes = Recorder(self.node, Float64MultiArray, f"{ns}/prediction/natural_frequencies",
                              LATCHED_QOS)
        self.frequency_pub = self.node.create_publisher(Float64, f"{ns}/drive/frequency", 10)
        self.namespace = ns

    def wait_for_node(self, timeout=30.0):
        assert self.ros.spin_until(lambda: len(self.modes) >= 1
                                   and self.frequency_pub.get_subscription_count() >= 1, timeout)

    def drive(self, frequency):
        count = len(self.response)
        self.frequency_pub.publish(Float64(data=frequency))
        assert self.ros.spin_until(lambda: len(self.response) > count and len(self.bowl) > 0
                                   and len(self.force) > 0
                                   and self.bowl.last.accel.linear.z > 0, 10.0)
        self.ros.spin_for(0.1)

    def close(self):
        self.ros.close()


@pytest.fixture()
def domain_id():
    return next_domain_id()


def test_node_process_predictions_equal_the_core_and_late_subscriber(domain_id):
    node = NodeProcess(domain_id, "bfv", "/line1/feeder_a")
    client = Client(domain_id, "/line1/feeder_a")
    try:
        client.wait_for_node()
        model = feeder_model.load("bfv")
        assert list(client.modes.last.data) == pytest.approx(list(model.natural_frequencies),
                                                            rel=1e-12)
        client.drive(49.0)
        p = model.predict(49.0)
        assert client.bowl.last.accel.linear.z == pytest.approx(
            p.accelerations["bowl_vertical"], rel=1e-9)
        assert client.bowl.last.accel.linear.y == pytest.approx(
            p.accelerations["bowl_tangential"], rel=1e-9)
        assert client.force.last.wrench.force.z == pytest.approx(p.floor_forces["vertical"],
                                                                rel=1e-9)
        data = list(client.response.last.data)
        for i, value in enumerate(p.response):
            assert complex(data[2 * i], data[2 * i + 1]) == pytest.approx(value, rel=1e-9)
        late = Recorder(client.node, Float64MultiArray,
                        "/line1/feeder_a/prediction/natural_frequencies", LATCHED_QOS)
        assert client.ros.spin_until(lambda: len(late) == 1, 15.0)
    finally:
        client.close()
        status, seconds, out, err = node.stop(signal.SIGINT)
    assert status == 0, err
    assert "Traceback" not in err + out


def test_parameter_update_across_processes(domain_id):
    node = NodeProcess(domain_id, "bfv", "/line1/feeder_a")
    client = Client(domain_id, "/line1/feeder_a")
    try:
        client.wait_for_node()
        client.drive(49.0)
        service = client.node.create_client(SetParameters,
                                            "/line1/feeder_a/feeder_model_node/set_parameters")
        assert service.wait_for_service(timeout_sec=10.0)

        def call(*params):
            future = service.call_async(SetParameters.Request(
                parameters=[p.to_parameter_msg() for p in params]))
            assert client.ros.spin_until(future.done, 10.0)
            return future.result().results[0]

        rejected = call(Parameter("spring_angle_deg", value=90.0))
        assert not rejected.successful and "spring_angle_deg" in rejected.reason
        count = len(client.force)
        accepted = call(Parameter("spring_angle_deg", value=100.0))
        assert accepted.successful
        assert client.ros.spin_until(lambda: len(client.force) > count and len(client.modes) >= 2)
        modified = feeder_model.load("bfv", {"spring_angle_deg": 100.0})
        assert client.force.last.wrench.force.z == pytest.approx(
            modified.predict(49.0).floor_forces["vertical"], rel=1e-9)
        assert list(client.modes.last.data) == pytest.approx(list(modified.natural_frequencies))
    finally:
        client.close()
        status, _, _, err = node.stop()
    assert status == 0, err


def test_two_feeders_in_two_namespaces_without_crosstalk(domain_id):
    bfv = NodeProcess(domain_id, "bfv", "/line1/feeder_a")
    bft = NodeProcess(domain_id, "bft", "/line1/feeder_b")
    a = Client(domain_id, "/line1/feeder_a")
    b_ros_node = a.node  # one client process, two sets of subscriptions
    b = type("B", (), {})()
    b.bowl = Recorder(b_ros_node, AccelStamped, "/line1/feeder_b/prediction/bowl_acceleration", 100)
    b.modes = Recorder(b_ros_node, Float64MultiArray,
                       "/line1/feeder_b/prediction/natural_frequencies", LATCHED_QOS)
    b_pub = b_ros_node.create_publisher(Float64, "/line1/feeder_b/drive/frequency", 10)
    try:
        a.wait_for_node()
        assert a.ros.spin_until(lambda: len(b.modes) >= 1 and b_pub.get_subscription_count() >= 1,
                                30.0)
        a.drive(49.0)
        assert len(b.bowl) == 0  # feeder_b heard nothing of feeder_a's command
        b_pub.publish(Float64(data=49.3))
        assert a.ros.spin_until(lambda: len(b.bowl) >= 1, 10.0)
        a.ros.spin_for(0.2)
        bfv_model, bft_model = feeder_model.load("bfv"), feeder_model.load("bft")
        assert list(a.modes.last.data) == pytest.approx(list(bfv_model.natural_frequencies))
        assert list(b.modes.last.data) == pytest.approx(list(bft_model.natural_frequencies))
        assert a.bowl.last.accel.linear.z == pytest.approx(
            bfv_model.predict(49.0).accelerations["bowl_vertical"], rel=1e-9)
        assert b.bowl.last.accel.linear.z == pytest.approx(
            bft_model.predict(49.3).accelerations["bowl_vertical"], rel=1e-9)
        # every message of each feeder is its own model's prediction (no crosstalk, no stray
        # prediction from the other feeder's model or command)
        bfv_expected = bfv_model.predict(49.0).accelerations["bowl_vertical"]
        assert a.bowl.messages and all(
            m.accel.linear.z == pytest.approx(bfv_expected, rel=1e-9) for m in a.bowl.messages)
        assert len(b.bowl) == 1
    finally:
        a.close()
        results = [bfv.stop(), bft.stop()]
    assert [r[0] for r in results] == [0, 0], [r[3] for r in results]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_exits_0_without_traceback(domain_id, sig):
    node = NodeProcess(domain_id, "bft", "/line2")
    client = Client(domain_id, "/line2")
    try:
        client.wait_for_node()
        client.drive(49.3)
    finally:
        client.close()
    status, seconds, out, err = node.stop(sig)
    assert status == 0, err
    assert "Traceback" not in err + out
    assert seconds < 5.0


def _maps_numpy(pid) -> bool:
    """The process has loaded numpy's extension (so its console script is past the Ctrl-C
    handler, which it installs before any import of numpy)."""
    try:
        with open(f"/proc/{pid}/maps", encoding="utf-8") as maps:
            return "_multiarray_umath" in maps.read()
    except OSError:
        return False


def test_ctrl_c_while_the_executable_still_imports_exits_0_without_traceback(domain_id):
    """SIGINT the moment numpy is loaded: the node executable is still importing scipy, rclpy
    and the model (about a second), far from spinning. Bug: Python's default handler raises
    KeyboardInterrupt inside that import (exit -2, a traceback from numpy or geometry_msgs:
    6 of 8 tries before the console scripts went through feeder_model.ros.executables), or the
    recorded Ctrl-C is not read and the node starts and runs on (the stop times out)."""
    node = NodeProcess(domain_id, "bft", "/line2")
    assert wait_until(lambda: _maps_numpy(node.proc.pid) or node.proc.poll() is not None,
                      30.0, 0.001), "the node process never loaded numpy"
    status, seconds, out, err = node.stop(signal.SIGINT, timeout=30.0)
    assert "Traceback" not in err + out and "KeyboardInterrupt" not in err + out, err + out
    assert status == 0, err + out


@pytest.mark.parametrize("mutation, fragment", [
    (lambda t: t.replace("spring_angle_deg: 105.0", "spring_angle_deg: 90.0"), "spring_angle_deg"),
    (lambda t: t.replace("base_mass: 39.0", "base_mass: -39.0"), "base_mass"),
    (lambda t: t.replace("bowl_mass:", "bowl_mas:"), "bowl_mas"),
    (lambda t: t.replace("architecture: vertical", "architecture: 3"), "architecture"),
    (lambda t: t.replace("feeder_model_node:", "other_node:"), "architecture"),
    (lambda t: t + "\n  : [\n", "cannot start ROS"),
], ids=["singular-angle", "negative-mass", "unknown-key", "wrong-type", "other-node",
        "malformed-yaml"])
def test_bad_params_file_refuses_to_start_with_a_clear_message(domain_id, tmp_path, mutation,
                                                               fragment):
    path = tmp_path / "bad.yaml"
    path.write_text(mutation(resolve_config("bfv").read_text()))
    status, out, err = NodeProcess(domain_id, params_file=path).wait()
    assert status != 0
    assert fragment in err + out
    assert "Traceback" not in err + out


def test_missing_params_file_refuses_to_start(domain_id, tmp_path):
    status, out, err = NodeProcess(domain_id, params_file=tmp_path / "absent.yaml").wait()
    assert status != 0 and "Traceback" not in err + out
    assert "absent.yaml" in err + out


def test_help_prints_usage_and_exits_0():
    # Issue 9, item 10: --help started ROS and failed on the missing parameters.
    result = subprocess.run([*node_command(), "--help"], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: feeder_model_node --ros-args --params-file FILE")
    assert "drive/frequency (std_msgs/Float64, Hz)" in result.stdout
    assert "Traceback" not in result.stderr


def test_no_params_file_says_how_to_pass_one(domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    result = subprocess.run(node_command(), capture_output=True, text=True, timeout=60, env=env)
    assert result.returncode == 1
    assert "--ros-args --params-file FILE" in result.stderr + result.stdout
    assert "Traceback" not in result.stderr + result.stdout
