"""feeder_line: a line of feeders in one process (the installed console script), driven over
DDS on loopback like separate feeder_model_node processes would be."""

import signal

import pytest

from ros_support import Recorder, RosHarness, next_domain_id  # noqa: I100

from lifecycle_support import LifecycleClient, ScriptProcess, Transition  # noqa: E402

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402
from feeder_model.ros.line import UsageError, parse_options  # noqa: E402
from feeder_model.ros.interface import LATCHED_QOS  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import AccelStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

pytestmark = pytest.mark.ros


def preset_body(preset, changes):
    """The parameter lines of a preset's section, with ``changes`` written in."""
    lines, inside = [], False
    for line in resolve_config(preset).read_text().splitlines():
        if "ros__parameters" in line:
            inside = True
            continue
        text = line.split("#")[0].rstrip()
        if not inside or not text.strip():
            continue
        key = text.strip().split(":")[0]
        lines.append(f"    {key}: {changes[key]}" if key in changes else text)
    return lines


def write_line(path, feeders):
    """A line params file: feeders = [(namespace, preset, {key: value}), ...]."""
    text = []
    for ns, preset, changes in feeders:
        text += [f"{ns}/feeder_model_node:", "  ros__parameters:",
                 *preset_body(preset, changes), ""]
    path.write_text("\n".join(text))
    return path


def twenty_feeders():
    """20 feeders, BFV and BFT alternating, each with its own parts mass: 20 distinct models."""
    return [(f"/line{1 + i // 10}/feeder_{i % 10:02d}", "bfv" if i % 2 == 0 else "bft",
             {"parts_mass": f"{2.0 + 0.25 * i:.2f}"}) for i in range(20)]


class Feeder:
    """The client side of one feeder of the line."""

    def __init__(self, node, ns, preset, changes):
        self.ns, self.preset = ns, preset
        self.overrides = {k: float(v) for k, v in changes.items()}
        self.bowl = Recorder(node, AccelStamped, f"{ns}/prediction/bowl_acceleration", 100)
        self.modes = Recorder(node, Float64MultiArray, f"{ns}/prediction/natural_frequencies",
                              LATCHED_QOS)
        self.pub = node.create_publisher(Float64, f"{ns}/drive/frequency", 10)

    def model(self, **changes):
        return feeder_model.load(self.preset, {**self.overrides, **changes})

    def ready(self):
        return len(self.modes) >= 1 and self.pub.get_subscription_count() == 1


class LineUnderTest:
    def __init__(self, path, feeders, options=()):
        self.domain_id = next_domain_id()
        self.process = ScriptProcess(self.domain_id, "feeder_line",
                                     [*options, "--ros-args", "--params-file", path])
        self.ros = RosHarness(domain_id=self.domain_id)
        self.node = self.ros.client("line_test_client")
        self.feeders = [Feeder(self.node, *f) for f in feeders]
        self.diagnostics = Recorder(self.node, DiagnosticArray, "/diagnostics", 1000)

    def wait_ready(self, feeders=None, timeout=90.0):
        feeders = self.feeders if feeders is None else feeders
        assert self.ros.spin_until(lambda: all(f.ready() for f in feeders), timeout), \
            [f.ns for f in feeders if not f.ready()]

    def statuses(self, name):
        return [s for a in self.diagnostics.messages for s in a.status if s.name == name]

    def close(self, sig=signal.SIGINT):
        self.ros.close()
        return self.process.stop(sig, timeout=30.0)


def bowl_z(model, frequency):
    return model.predict(frequency).accelerations["bowl_vertical"]


def test_twenty_feeders_in_one_process_each_its_own_model_without_crosstalk(tmp_path):
    """Catches: every node reading the same section (the global --params-file applied by
    name is what gives each its own), nodes sharing a namespace or one subscription answering
    for all (crosstalk: a command answered by another feeder or twice), a parameter update
    that reaches the other feeders (shared callbacks or service), a rejected command on one
    feeder that stops the others, and a line that does not exit 0 on SIGINT."""
    feeders = twenty_feeders()
    line = LineUnderTest(write_line(tmp_path / "line20.yaml", feeders), feeders)
    try:
        line.wait_ready()
        for f in line.feeders:
            assert list(f.modes.last.data) == pytest.approx(list(f.model().natural_frequencies),
                                                            rel=1e-12), f.ns
        assert len({tuple(f.modes.last.data) for f in line.feeders}) == 20
        frequencies = [45.0 + 0.2 * i for i in range(20)]
        for f, hz in zip(line.feeders, frequencies):
            f.pub.publish(Float64(data=hz))
        assert line.ros.spin_until(lambda: all(len(f.bowl) >= 1 for f in line.feeders), 30.0)
        line.ros.spin_for(0.5)
        for f, hz in zip(line.feeders, frequencies):
            assert len(f.bowl) == 1, f.ns  # its own command once, nobody else's
            assert f.bowl.last.accel.linear.z == pytest.approx(bowl_z(f.model(), hz), rel=1e-9)

        # a parameter update on feeder 3 only
        target, other = line.feeders[3], line.feeders[4]
        client = LifecycleClient(line.ros, line.node, f"{target.ns}/feeder_model_node")
        assert client.set_parameters(Parameter("spring_angle_deg", value=70.0))[0].successful
        assert line.ros.spin_until(lambda: len(target.bowl) == 2 and len(target.modes) >= 2)
        assert target.bowl.last.accel.linear.z == pytest.approx(
            bowl_z(target.model(spring_angle_deg=70.0), frequencies[3]), rel=1e-9)
        other_params = LifecycleClient(line.ros, line.node, f"{other.ns}/feeder_model_node")
        assert other_params.get_parameter("spring_angle_deg").double_value == (
            105.0 if other.preset == "bfv" else 75.0)

        # a rejected command on feeder 0: an ERROR for it alone, the others keep answering
        line.feeders[0].pub.publish(Float64(data=-5.0))
        for f, hz in zip(line.feeders[1:], frequencies[1:]):
            f.pub.publish(Float64(data=hz + 1.0))
        assert line.ros.spin_until(lambda: all(len(f.bowl) >= (3 if f is target else 2)
                                               for f in line.feeders[1:]), 30.0)
        bad_name = f"{line.feeders[0].ns}/feeder_model_node: feeder model"

        def error_names():
            return {s.name for a in line.diagnostics.messages for s in a.status
                    if s.level == DiagnosticStatus.ERROR}
        assert line.ros.spin_until(lambda: bad_name in error_names(), 10.0)
        line.ros.spin_for(0.3)
        assert error_names() == {bad_name}
        assert len(line.feeders[0].bowl) == 1  # the last valid prediction is kept, not resent
        for f, hz in zip(line.feeders[1:], frequencies[1:]):
            model = f.model(spring_angle_deg=70.0) if f is target else f.model()
            assert len(f.bowl) == (3 if f is target else 2), f.ns
            assert f.bowl.last.accel.linear.z == pytest.approx(bowl_z(model, hz + 1.0), rel=1e-9)

        # the line's own status and one diagnostics name per feeder
        assert line.ros.spin_until(lambda: len(line.statuses("feeder_line: line")) >= 1, 10.0)
        status = line.statuses("feeder_line: line")[-1]
        assert status.level == DiagnosticStatus.OK and status.message == "20 feeders running"
        names = {s.name for a in line.diagnostics.messages for s in a.status}
        assert {f"{f.ns}/feeder_model_node: feeder model" for f in line.feeders} <= names
    finally:
        status, seconds, out, err = line.close(signal.SIGINT)
    assert status == 0, err[-2000:]
    assert "Traceback" not in out + err


def test_managed_line_autostart_each_feeder_its_own_lifecycle_and_sigterm():
    """Catches: --managed nodes not reachable by their full names (a lifecycle manager could
    not find them), one feeder's deactivate reaching the others, and SIGTERM not exiting 0."""
    path = resolve_config("line_example")
    feeders = [("/line1/feeder_a", "bfv", {}), ("/line1/feeder_b", "bft", {}),
               ("/line1/feeder_c", "bfv", {"parts_mass": "8.0", "magnet_force": "300.0"}),
               ("/line2/feeder_a", "bft", {"parts_mass": "2.0",
                                           "spring_stiffness": "600000.0"})]
    line = LineUnderTest(path, feeders, ["--managed", "--autostart"])
    try:
        line.wait_ready()
        b = LifecycleClient(line.ros, line.node, "/line1/feeder_b/feeder_model_node")
        b.wait()
        assert b.state() == "active"
        assert b.set(Transition.TRANSITION_DEACTIVATE)
        assert not b.set(Transition.TRANSITION_DEACTIVATE)  # rclpy #1209 guard in the line too
        a_state = LifecycleClient(line.ros, line.node, "/line1/feeder_a/feeder_model_node")
        assert a_state.state() == "active"
        for f in line.feeders:
            f.pub.publish(Float64(data=49.0))
        others = [f for f in line.feeders if f.ns != "/line1/feeder_b"]
        assert line.ros.spin_until(lambda: all(len(f.bowl) == 1 for f in others), 20.0)
        # feeder_b's diagnostics say inactive, and its command was not predicted
        name = "/line1/feeder_b/feeder_model_node: feeder model"
        assert line.ros.spin_until(lambda: any(
            s.message.startswith("inactive") and dict(
                (v.key, v.value) for v in s.values)["commands_accepted"] == "0"
            for s in line.statuses(name)), 10.0)
        assert len(line.feeders[1].bowl) == 0
        for f in others:
            assert f.bowl.last.accel.linear.z == pytest.approx(bowl_z(f.model(), 49.0), rel=1e-9)
    finally:
        status, seconds, out, err = line.close(signal.SIGTERM)
    assert status == 0, err[-2000:]
    assert "Traceback" not in out + err and seconds < 10.0


def test_bad_section_stops_start_up_naming_it_or_is_skipped_and_reported(tmp_path):
    """Catches: a bad section that takes the line down with a traceback, or that stops it
    without naming the section; with --skip-invalid, a skipped section still in the graph
    (a half-built node answering parameter services) or not reported on /diagnostics."""
    feeders = [("/line1/feeder_a", "bfv", {}), ("/line1/feeder_b", "bft", {"base_mass": "-1.0"}),
               ("/line1/feeder_c", "bft", {})]
    path = write_line(tmp_path / "bad.yaml", feeders)
    status, out, err = ScriptProcess(next_domain_id(), "feeder_line",
                                     ["--ros-args", "--params-file", path]).wait()
    assert status == 1
    fatal = [line for line in (out + err).splitlines() if line.startswith("[FATAL]")]
    assert len(fatal) == 1 and "section /line1/feeder_b/feeder_model_node" in fatal[0]
    assert "base_mass" in fatal[0] and "Traceback" not in out + err

    good = [feeders[0], feeders[2]]
    line = LineUnderTest(path, good, ["--skip-invalid"])
    try:
        line.wait_ready()
        assert line.ros.spin_until(lambda: len(line.statuses("feeder_line: line")) >= 1, 10.0)
        status_msg = line.statuses("feeder_line: line")[-1]
        assert status_msg.level == DiagnosticStatus.ERROR
        assert "/line1/feeder_b/feeder_model_node" in status_msg.message
        values = {v.key: v.value for v in status_msg.values}
        assert values["feeders"] == "2" and "base_mass" in values[
            "/line1/feeder_b/feeder_model_node"]
        nodes = line.node.get_node_names_and_namespaces()
        assert ("feeder_model_node", "/line1/feeder_b") not in nodes
        assert ("feeder_model_node", "/line1/feeder_c") in nodes
        for f in line.feeders:
            f.pub.publish(Float64(data=49.3))
        assert line.ros.spin_until(lambda: all(len(f.bowl) == 1 for f in line.feeders), 20.0)
        for f in line.feeders:
            assert f.bowl.last.accel.linear.z == pytest.approx(bowl_z(f.model(), 49.3), rel=1e-9)
    finally:
        status, _, out, err = line.close()
    assert status == 0, err[-2000:]


@pytest.mark.parametrize("argv, fragment", [
    (["feeder_line"], "no params file"),
    (["feeder_line", "--autostart", "--ros-args", "--params-file", "x.yaml"], "--managed"),
    (["feeder_line", "--fast", "--ros-args", "--params-file", "x.yaml"], "--fast"),
    (["feeder_line", "--ros-args", "--params-file", "x.yaml", "-r", "__ns:=/l"], "__ns"),
], ids=["no-file", "autostart-alone", "unknown-option", "ns-remap"])
def test_bad_command_line_is_refused(argv, fragment):
    """Catches a -r __ns:= that would silently put all feeders in one namespace, and options
    that are silently ignored."""
    with pytest.raises(UsageError, match=fragment.replace("-", r"\-")):
        parse_options(argv)


@pytest.mark.parametrize("flag", ["-r", "--remap"])
@pytest.mark.parametrize("remap", ["__ns:=/line2", "__node:=one_feeder", "__name:=one_feeder",
                                   "feeder_model_node:__ns:=/line2",
                                   "feeder_model_node:__node:=one_feeder"])
def test_every_node_name_remap_is_refused_naming_it(flag, remap):
    """Issue 25, item 3: each of the node-name remaps (``__ns``, ``__node`` and its alias
    ``__name``, also with a node prefix, after ``-r`` or ``--remap``) is refused in one line
    quoting the remap given. Bug (of the mutation run): one of the three names dropped from
    the refused set, silently putting every feeder in one namespace or under one name (a
    second feeder's topics then collide with the first's)."""
    argv = ["feeder_line", "--ros-args", "--params-file", "x.yaml", flag, remap]
    with pytest.raises(UsageError) as info:
        parse_options(argv)
    assert str(info.value) == (f"'-r {remap}' would apply to every feeder: each feeder's "
                               "namespace comes from its section /<namespace>/feeder_model_node")


@pytest.mark.parametrize("remap", ["drive/frequency:=cmd", "feeder_model_node:ns:=x",
                                   "__nsx:=/a", "my__node:=b"])
def test_topic_remaps_are_not_taken_for_node_name_remaps(remap):
    """A topic remap, or a name that only contains ``__ns``/``__node``, is passed on to ROS.
    Bug: a substring or prefix test refusing ordinary remaps."""
    options = parse_options(["feeder_line", "--ros-args", "--params-file", "a.yaml",
                             "-r", remap])
    assert options.files == ["a.yaml"]


def test_options_and_files_are_read():
    options = parse_options(["feeder_line", "--managed", "--autostart", "--skip-invalid",
                             "--ros-args", "--params-file", "a.yaml", "--params-file", "b.yaml",
                             "-r", "drive/frequency:=cmd"])
    assert (options.managed, options.autostart, options.skip_invalid) == (True, True, True)
    assert options.files == ["a.yaml", "b.yaml"]


def test_skip_invalid_with_every_section_invalid_stops_start_up(tmp_path):
    """Issue 17 item 12: with --skip-invalid and every section invalid the line kept running
    with 0 feeders (INFO "0 feeders in one process: ;"). Expected: exit 1, an ERROR line per
    skipped section and one line saying no feeder is left. Catches: a line of no feeders
    spun for ever, reported as running."""
    feeders = [("/line1/feeder_a", "bfv", {"base_mass": "-1.0"}),
               ("/line1/feeder_b", "bft", {"parts_mass": "-2.0"})]
    path = write_line(tmp_path / "all_bad.yaml", feeders)
    status, out, err = ScriptProcess(next_domain_id(), "feeder_line",
                                     ["--skip-invalid", "--ros-args", "--params-file",
                                      path]).wait()
    text = out + err
    assert status == 1, text[-2000:]
    errors = [line for line in text.splitlines() if line.startswith("[ERROR]")]
    assert len(errors) == 2 and "base_mass" in errors[0] and "parts_mass" in errors[1]
    fatal = [line for line in text.splitlines() if line.startswith("[FATAL]")]
    assert len(fatal) == 1 and "every section is invalid (2 skipped" in fatal[0]
    assert "0 feeders" not in text and "Traceback" not in text


def test_autostart_after_a_failed_configure_is_a_bad_section(tmp_path):
    """--managed --autostart with a section the managed node accepts at construction but
    refuses at configure (base_mass -1: lifecycle nodes validate on configure): without
    --skip-invalid start-up stops naming the section and the key; with it, the section is
    skipped (not in the line's feeders, named in line.skipped) and the good feeders are
    active. Built in-process with build_line (what feeder_line runs). Bug caught: the line
    ignoring the failed configure and activating the unconfigured node anyway, or counting it
    among the running feeders (its diagnostics would say OK for a feeder that predicts
    nothing)."""
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.ros.line import build_line
    feeders = [("/line1/feeder_a", "bfv", {}), ("/line1/feeder_b", "bft", {"base_mass": "-1.0"}),
               ("/line1/feeder_c", "bft", {})]
    path = str(write_line(tmp_path / "bad.yaml", feeders))
    ros = RosHarness(args=["--ros-args", "--params-file", path])  # as feeder_line's rclpy.init
    try:
        with pytest.raises(FeederConfigError) as error:
            build_line([path], managed=True, autostart=True, context=ros.context)
        assert str(error.value).startswith("section /line1/feeder_b/feeder_model_node: ")
        line = build_line([path], managed=True, autostart=True, skip_invalid=True,
                          context=ros.context)
        try:
            assert [n.get_namespace() for n in line.feeders] == ["/line1/feeder_a",
                                                                 "/line1/feeder_c"]
            assert list(line.skipped) == ["/line1/feeder_b/feeder_model_node"]
            assert "configure failed" in line.skipped["/line1/feeder_b/feeder_model_node"]
            assert [n.state for n in line.feeders] == ["active", "active"]
            status = line.status_node.status()
            assert status.level == DiagnosticStatus.ERROR
            assert {v.key: v.value for v in status.values}["feeders"] == "2"
        finally:
            for node in line.nodes:
                node.destroy_node()
    finally:
        ros.close()
