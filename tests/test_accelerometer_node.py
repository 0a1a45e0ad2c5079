"""feeder_accelerometer_node over DDS on sim time: the sim node with publish_raw streams
sensor/bowl_imu at 2000 Hz and drive/sync, in lockstep with the accelerometer node
(``raw_max_lag_s``: a machine too busy for the stream slows the feeder's clock instead of losing
samples); the accelerometer node (in its own namespace, its inputs remapped to the sim's)
demodulates them. In steady state at 49 Hz each of its outputs equals the sim's own lock-in
(the virtual feeder's) for the window ending at the same instant (the same stamp) within
0.5 % and 0.5 deg.

Waits are for events (messages), each with a generous wall-clock bound."""

import numpy as np
import pytest

from ros_support import RosHarness, ScriptProcess, next_domain_id  # noqa: I100 (skips without rclpy)

from feeder_model.files.config_files import resolve_config  # noqa: E402

from geometry_msgs.msg import AccelStamped, Vector3Stamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

pytestmark = pytest.mark.ros

SIM_NS = "/line1/feeder_a"
RAW_NS = "/line1/raw"
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)


class Series:
    """(stamp s, vertical, tangential) of one measurement pair of topics."""

    def __init__(self, node, ns):
        self.accel, self.phase = [], []
        node.create_subscription(AccelStamped, f"{ns}/measurement/bowl_acceleration",
                                 lambda m: self.accel.append(
                                     (_t(m.header.stamp), m.accel.linear.z, m.accel.linear.y)),
                                 QOS)
        node.create_subscription(Vector3Stamped, f"{ns}/measurement/bowl_phase",
                                 lambda m: self.phase.append(
                                     (_t(m.header.stamp), m.vector.z, m.vector.y)), QOS)

    def after(self, name, t0):
        rows = np.array(getattr(self, name), dtype=float).reshape(-1, 3)
        return rows[rows[:, 0] >= t0]


def same_stamps(measured, reference):
    """The rows of ``measured`` and ``reference`` (stamp first) with the same stamp (1 us)."""
    j = np.clip(np.searchsorted(reference[:, 0], measured[:, 0] - 1e-6), 0, len(reference) - 1)
    same = np.abs(reference[j, 0] - measured[:, 0]) < 1e-6
    return measured[same], reference[j[same]]


def _t(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


def test_raw_stream_through_the_accelerometer_node_equals_the_sims_lockin(tmp_path):
    """Catches axes or signs swapped between the sim's Imu and the node, stamps in another
    clock than the sync reference (the phase then drifts), and a node that publishes
    nothing or on other topics than the virtual feeder."""
    sim_file = tmp_path / "sim.yaml"
    sim_file.write_text("/**/feeder_sim_node:\n  ros__parameters:\n"
                        "    publish_raw: true\n    raw_rate: 2000.0\n    publish_clock: true\n"
                        "    raw_max_lag_s: 0.02\n    real_time_factor: 2.0\n"
                        "    measurement_rate: 100.0\n    initial_frequency: 49.0\n"
                        "    wait_for_subscribers: 1\n")
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    client = harness.client("raw_recorder")
    sim_series, raw_series = Series(client, SIM_NS), Series(client, RAW_NS)
    frequency = client.create_publisher(Float64, f"{SIM_NS}/drive/frequency", QOS)
    amplitude = client.create_publisher(Float64, f"{SIM_NS}/drive/amplitude", QOS)
    remaps = [a for topic in ("sensor/bowl_imu", "drive/sync", "drive/frequency",
                              "sensor/bowl_imu/received")
              for a in ("-r", f"{topic}:={SIM_NS}/{topic}")]
    accel = ScriptProcess(domain, "feeder_accelerometer_node",
                          ["--ros-args", "-r", f"__ns:={RAW_NS}", *remaps,
                           "-p", "use_sim_time:=true", "-p", "initial_frequency:=49.0"],
                          merge_stderr=True)
    sim = ScriptProcess(domain, "feeder_sim_node",
                        ["--ros-args", "-r", f"__ns:={SIM_NS}", "--params-file",
                         str(resolve_config("bfv")), "--params-file", str(sim_file)],
                        merge_stderr=True)
    try:
        # the sim waits for the recorder (bowl_phase); both nodes subscribe drive/frequency
        # ... and the sim drive/amplitude: a command sent before its subscription matched is
        # lost (volatile), the sim then runs undriven and both lock-ins read 0 (0/0 below:
        # failed once in a fresh-clone CI run on a loaded machine)
        assert harness.spin_until(lambda: frequency.get_subscription_count() >= 2
                                  and amplitude.get_subscription_count() >= 1, 120.0), \
            "the sim and the accelerometer node never subscribed"
        frequency.publish(Float64(data=49.0))
        amplitude.publish(Float64(data=300.0))
        assert harness.spin_until(lambda: len(sim_series.accel) > 0, 60.0), "no sim output"
        t0 = 2.0  # steady state: 8 time constants of mode 3
        # wait for what is compared: the recorder may match the node's publishers late on a
        # loaded machine (its first outputs, volatile, are then not heard)
        assert harness.spin_until(
            lambda: len(raw_series.after("accel", t0)) > 20
            and len(raw_series.after("phase", t0)) > 20
            and len(sim_series.after("accel", t0)) > 20
            and len(sim_series.after("phase", t0)) > 20, 90.0), \
            "the accelerometer node published fewer than 20 outputs after 2 s of feeder time"
        reference_a, measured_a = sim_series.after("accel", t0), raw_series.after("accel", t0)
        reference_p, measured_p = sim_series.after("phase", t0), raw_series.after("phase", t0)
        assert len(measured_a) > 20 and len(reference_a) > 20
        # each output against the sim's lock-in of the window that ends at the same stamp
        for name, measured, reference in (("amplitude", measured_a, reference_a),
                                          ("phase", measured_p, reference_p)):
            ours, theirs = same_stamps(measured, reference)
            assert len(ours) > 0.9 * len(measured), "outputs not stamped at the windows' ends"
            for column in (1, 2):
                if name == "amplitude":
                    error = np.max(np.abs(ours[:, column] / theirs[:, column] - 1.0))
                    assert error < 0.005, (name, column, error)
                else:
                    error = np.max(np.abs(ours[:, column] - theirs[:, column]))
                    assert error < 0.5, (name, column, error)
                print(f"{name} column {column}: worst difference {error:.2e} over "
                      f"{len(ours)} windows")
    finally:
        _, _, sim_log, _ = sim.stop()
        _, _, accel_log, _ = accel.stop()
        harness.close()
        print(sim_log[-2000:], accel_log[-2000:])
