"""feeder_model_demo (and ./scripts/demo.sh) shows what ITS node publishes: the diagnostics of
its namespace, not of whichever node published last, and the feed rate and conveying regime of
each drive as the node publishes them."""

import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from ros_support import RosHarness  # noqa: I100  (skips the module without rclpy)

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402
from feeder_model.ros.demo_client import (describes_drive, find_status, same_feed_rate,  # noqa: E402
                                          status_name, status_values)

pytestmark = pytest.mark.ros


def test_the_status_of_the_namespace_is_picked_among_others():
    """Catches the demo taking status[0] of any DiagnosticArray (another feeder's)."""
    other = DiagnosticStatus(name="/line1/feeder_b/feeder_model_node: feeder model", level=b"\x02")
    ours = DiagnosticStatus(name="/line1/feeder_a/feeder_model_node: feeder model", level=b"\x00")
    assert find_status([other, ours], status_name("/line1/feeder_a/")) is ours
    assert find_status([other], status_name("/line1/feeder_a")) is None
    assert status_name("") == "/feeder_model_node: feeder model"


def test_status_name_is_the_name_the_node_publishes():
    """Catches the demo's expected name drifting from the node's f"{fqn}: feeder model"."""
    from feeder_model.ros.node import FeederModelNode
    ros = RosHarness(["--ros-args", "--params-file", str(resolve_config("bfv")),
                      "-r", "__ns:=/line1/feeder_a"])
    try:
        node = ros.add(FeederModelNode(context=ros.context))
        assert node.diagnostic_status().name == status_name("/line1/feeder_a")
    finally:
        ros.close()


def test_waiting_for_listeners_does_not_count_the_demo_itself():
    """Catches the demo counting its own /diagnostics and feed_rate subscriptions as the
    listener it waits for (it would start the sweep before the listener is there), and a wait
    that ends before the node's next diagnostics period (two statuses) once the listener shows."""
    from feeder_model.ros.demo_client import wait_for_listeners

    class Graph:
        subscribers = {"/diagnostics": 1, "/a/prediction/feed_rate": 1}  # the demo's own

        def count_subscribers(self, topic):
            return self.subscribers[topic]

    def spin_until(predicate, timeout):
        return predicate()

    graph, statuses = Graph(), ["old"]
    assert not wait_for_listeners(graph, "/a", 1, statuses, spin_until, 1.0)
    graph.subscribers = {"/diagnostics": 2, "/a/prediction/feed_rate": 1}
    assert not wait_for_listeners(graph, "/a", 1, statuses, spin_until, 1.0)
    graph.subscribers = {"/diagnostics": 2, "/a/prediction/feed_rate": 2}
    assert not wait_for_listeners(graph, "/a", 1, statuses, spin_until, 1.0)  # no status since
    arrivals = iter([["s1"], ["s1", "s2"]])

    def spin_with_statuses(predicate, timeout):
        for heard in arrivals:
            statuses[:] = heard
            if predicate():
                return True
        return predicate()

    assert wait_for_listeners(graph, "/a", 1, statuses, spin_with_statuses, 1.0)
    assert statuses == ["s1", "s2"]


def test_the_go_gate_waits_for_a_line_and_takes_only_it():
    """Catches --wait-for-go starting the sweep before its harness spoke (a select that blocks
    or reports an empty pipe readable), eating more than the go line, or hanging on a harness
    that closed its end (end of input is a go: nothing will ever come)."""
    from feeder_model.ros.demo_client import line_ready
    read_end, write_end = os.pipe()
    with os.fdopen(read_end) as stream, os.fdopen(write_end, "w") as harness:
        assert not line_ready(stream)
        harness.write("go\nnext\n")
        harness.flush()
        assert line_ready(stream)
        assert stream.readline() == "next\n"  # only the go line was taken
        harness.close()
        assert line_ready(stream)  # end of input


# ---------------------------------------------------------------- scripts/demo.sh end to end
ROOT = Path(__file__).resolve().parents[1]
NAMESPACE = "/line1/feeder_a"
REGIMES = {"rest", "sliding", "hopping"}  # docs/conveying.md
ROW = re.compile(r"^\s*(?P<f>\d+\.\d+)\s+(?P<az>-?\d+\.\d+)\s+(?P<g>-?\d+\.\d+)\s+(?P<at>-?\d+\.\d+)"
                 r"\s+(?P<fz>-?\d+\.\d+)\s+(?P<ft>-?\d+\.\d+)\s+(?P<feed>-?\d+\.\d+|-)\s+"
                 r"(?P<regime>\S+)\s+(?P<level>OK|WARN|ERROR|STALE)\s*$")


def run_demo_listening(*demo_args):
    """Run ./scripts/demo.sh on a test domain while a listener records what the node publishes
    on prediction/feed_rate and /diagnostics; returns (stdout, statuses, feed rates)."""
    ros = RosHarness()
    statuses, feed_rates = [], []
    try:
        client = ros.client("demo_listener")
        feed_rate_reader = client.create_subscription(
            Float64, f"{NAMESPACE}/prediction/feed_rate", lambda m: feed_rates.append(m.data),
            1000)
        name = status_name(NAMESPACE)

        def on_diagnostics(message):
            status = find_status(message.status, name)
            if status is not None:
                statuses.append(status)

        client.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 1000)
        env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
        # --wait-for-listeners 1: the demo holds its sweep until it sees this listener;
        # --wait-for-go: and until this listener says it hears the node itself (the node's
        # writers matched to its readers: a status heard after its feed_rate reader matched) -
        # by events, not by luck (a listener the node had not matched yet missed the first
        # step's status under load: issue 25 item 31).
        demo = subprocess.Popen([str(ROOT / "scripts" / "demo.sh"), *demo_args,
                                 "--wait-for-listeners", "1", "--wait-for-go"], cwd=ROOT,
                                env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        heard_after_match, went = None, False  # statuses heard when feed_rate had matched
        while demo.poll() is None and time.monotonic() < deadline:
            ros.executor.spin_once(timeout_sec=0.05)  # the listener hears while the demo runs
            if went:
                continue
            if heard_after_match is None and feed_rate_reader.get_publisher_count() >= 1:
                heard_after_match = len(statuses)
            if heard_after_match is not None and len(statuses) > heard_after_match:
                statuses.clear()  # what the sweep publishes from here on
                demo.stdin.write("go\n")
                demo.stdin.flush()  # (communicate() closes it)
                went = True
        if demo.poll() is None:
            demo.kill()
        out, err = demo.communicate()
        # Drain what was sent before the demo exited (a listener that fell behind under load
        # still has messages queued): until every step the demo printed with its conveying is
        # heard here too, its status and its feed_rate message (at most 10 s).
        printed = [row.groupdict() for row in map(ROW.match, out.splitlines()) if row]

        def heard_every_step():
            return all(any(same_feed_rate(rate, values["feed_rate_parts_per_min"])
                           for values in the_status_of(statuses, float(row["f"]))
                           for rate in feed_rates)
                       for row in printed if row["regime"] != "-")

        end = time.monotonic() + 10.0
        while time.monotonic() < end and not heard_every_step():
            ros.executor.spin_once(timeout_sec=0.05)
    finally:
        ros.close()
    assert demo.returncode == 0, err[-3000:]
    assert "node stopped cleanly (exit 0)" in out
    return printed, statuses, feed_rates


def the_status_of(statuses, frequency_hz):
    """The node's statuses for one drive frequency that carry its conveying."""
    found = [status_values(s) for s in statuses
             if describes_drive(status_values(s), frequency_hz)
             and "conveying_regime" in status_values(s)]
    return found


def test_demo_script_prints_feed_rate_and_regime_as_the_node_publishes():
    """Catches the demo printing a feed rate or regime the node did not publish for that drive
    (a stale message of the previous step, a value computed by the demo, the regime of another
    feeder), and a node whose published feed rate breaks its definition 60 v / part_pitch
    (docs/conveying.md) or names a regime outside rest/sliding/hopping."""
    rows, statuses, feed_rates = run_demo_listening("--start", "49", "--stop", "52", "--step", "1")
    assert [float(row["f"]) for row in rows] == [49.0, 50.0, 51.0, 52.0]
    part_pitch = feeder_model.load("bfv").params.part_pitch  # m, config/bfv.yaml: 0.025
    for row in rows:
        frequency = float(row["f"])
        published = the_status_of(statuses, frequency)
        assert published, f"no status with conveying heard for {frequency} Hz"
        values = published[-1]
        assert row["regime"] == values["conveying_regime"] and row["regime"] in REGIMES
        feed = float(values["feed_rate_parts_per_min"])
        assert float(row["feed"]) == pytest.approx(feed, abs=0.05)  # printed to 0.1 parts/min
        assert any(same_feed_rate(rate, values["feed_rate_parts_per_min"])
                   for rate in feed_rates), "the feed rate is not one prediction/feed_rate sent"
        velocity = float(values["mean_part_velocity_m_s"])
        assert feed == pytest.approx(60.0 * velocity / part_pitch, rel=1e-5)
        assert float(row["az"]) == pytest.approx(
            float(values["bowl_vertical_acceleration_m_s2"]), abs=5e-4)
        assert float(row["fz"]) == pytest.approx(float(values["floor_force_vertical_n"]),
                                                 abs=5e-3)
    # Through the 52 Hz resonance the parts go faster: the BFV's bowl motion at 52 Hz is ~5x
    # that at 49 Hz (prediction), and its parts hop there (throw number 6.8 > 1).
    by_frequency = {float(row["f"]): row for row in rows}
    assert float(by_frequency[52.0]["feed"]) > float(by_frequency[49.0]["feed"]) > 0.0
    assert by_frequency[52.0]["regime"] == "hopping"


def test_demo_with_the_drive_off_prints_no_motion_and_no_feed():
    """Catches a drive-off (0 N) step printing a feed rate or a moving regime: with no magnet
    force the bowl does not move, so the parts rest and the feed rate is exactly 0."""
    rows, statuses, _ = run_demo_listening("--amplitude", "0", "--start", "50", "--stop", "50")
    assert len(rows) == 1
    row = rows[0]
    assert float(row["az"]) == 0.0 and float(row["fz"]) == 0.0
    assert float(row["feed"]) == 0.0 and row["regime"] == "rest"
    assert the_status_of(statuses, 50.0)[-1]["feed_rate_parts_per_min"] == "0"
