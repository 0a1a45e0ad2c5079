"""Issue 20's acceptance over DDS on sim time: the closed loop through a raw 2 kHz accelerometer
stream. feeder_model_node, feeder_controller_node, feeder_accelerometer_node and feeder_sim_node
as four processes in one namespace; the sim (``publish_raw``, ``raw_rate`` 2000 Hz, 5 % of the
samples dropped, stamps off by up to +-0.5 ms: 1 ms of jitter peak to peak, seeded) publishes
its own lock-in only on ``simulation/lockin/*`` (remapped away from ``measurement/*``), so the
controller hears only the accelerometer node, which demodulates sensor/bowl_imu on drive/sync.
The sim runs in lockstep with the accelerometer node (``raw_max_lag_s``): a machine too busy
for 2000 messages a second slows the feeder's clock (/clock) instead of losing samples.

The loop acceptance of tests/test_feeder_loop.py, on a faster drain (5.1 kg to 1.0 kg at
0.1 kg/s, so that 45 s of feeder time cross a resonance move of 0.3 %): after the soft start the
bowl amplitude within +-3 % of 10 m/s^2 (both as the controller heard it, and as the sim's own
lock-in, the truth, has it), the drive frequency within 0.1 % of f_res(t)(1 - offset) (the
mode-3 natural frequency for the drained mass), the load estimate written into the prediction
node within 0.5 kg (median) and 1 kg (worst) of the drain law. All judged on the stamps
(feeder time). Waits are for events, each with a generous wall-clock bound."""

import time

import numpy as np
import pytest

from ros_support import RosHarness, next_domain_id  # noqa: I100 (skips without rclpy)
from test_feeder_loop import (NS, OFFSET, Log, Proc, f_res, parts_mass_errors,  # noqa: E402
                              tracking_start)

from feeder_model.files.config_files import resolve_config  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import AccelStamped, Vector3Stamped  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

pytestmark = pytest.mark.ros

RTF = 4.0
RAW_RATE = 2000.0
PARTS_MASS_0, DRAIN_RATE, PARTS_MASS_MIN = 5.1, 0.1, 1.0
FEEDER_S = 45.0
#: The sim runs at most this far (feeder time) ahead of the samples the accelerometer node has
#: taken; its stale_after_s is larger, so that the node's clock (/clock, the sim's time) never
#: finds the newest sample too old while the node works through the lockstep's backlog.
MAX_LAG_S, STALE_AFTER_S = 0.1, 0.25
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)
SIM_REMAPS = ("-r", "measurement/bowl_acceleration:=simulation/lockin/bowl_acceleration",
              "-r", "measurement/bowl_phase:=simulation/lockin/bowl_phase")


def _t(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


class RawLog(Log):
    """The loop's log (tests/test_feeder_loop.py) plus the sim's own lock-in and the
    accelerometer node's diagnostics."""

    def __init__(self, node):
        super().__init__(node)
        self.lockin_accel, self.lockin_phase, self.phase, self.accel_diag = [], [], [], []
        sub = node.create_subscription
        sub(AccelStamped, f"{NS}/simulation/lockin/bowl_acceleration",
            lambda m: self.lockin_accel.append((_t(m.header.stamp), m.accel.linear.z,
                                                m.accel.linear.y)), QOS)
        sub(Vector3Stamped, f"{NS}/simulation/lockin/bowl_phase",
            lambda m: self.lockin_phase.append((_t(m.header.stamp), m.vector.z, m.vector.y)),
            QOS)
        sub(Vector3Stamped, f"{NS}/measurement/bowl_phase",
            lambda m: self.phase.append((_t(m.header.stamp), m.vector.z, m.vector.y)), QOS)
        sub(DiagnosticArray, "/diagnostics", self._on_accel_diag, QOS)

    def _on_accel_diag(self, msg):
        for status in msg.status:
            if status.name.endswith(": accelerometer"):
                level = status.level
                level = int.from_bytes(level, "little") if isinstance(level, bytes) else level
                self.accel_diag.append((level, status.message,
                                        {kv.key: kv.value for kv in status.values}))


def truth_at(times):
    """The sim's parts mass at feeder times ``times`` (s): its drain law."""
    return np.maximum(PARTS_MASS_MIN, PARTS_MASS_0 - DRAIN_RATE * np.asarray(times, dtype=float))


def write_sim_file(tmp_path):
    path = tmp_path / "sim.yaml"
    path.write_text(
        "/**/feeder_sim_node:\n  ros__parameters:\n"
        f"    measurement_rate: 100.0\n    parts_mass_rate: {DRAIN_RATE}\n"
        f"    parts_mass_min: {PARTS_MASS_MIN}\n    real_time_factor: {RTF}\n"
        "    publish_clock: true\n    seed: 11\n    wait_for_subscribers: 1\n"
        f"    publish_raw: true\n    raw_rate: {RAW_RATE}\n    raw_noise: 0.2\n"
        "    raw_drop_fraction: 0.05\n    raw_jitter_s: 0.001\n"
        f"    raw_max_lag_s: {MAX_LAG_S}\n")
    return path


@pytest.fixture(scope="module")
def raw_loop(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("raw_loop")
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    log = RawLog(harness.client("raw_loop_recorder"))
    bfv = str(resolve_config("bfv"))
    model = Proc(domain, "feeder_model_node", "--params-file", bfv, "-p", "use_sim_time:=true")
    # loss_timeout_s 2 s of feeder time: on sim time the controller's own starvation counts
    # as silence (0.5 s of wall at 4 x real time, which a machine shared by 8 developers
    # does hold a process off the CPU); clock_timeout_s 15 s of wall: one run in eight here
    # had the sim publish nothing for ~5 s of wall (the accelerometer node's wall-clock
    # stale warning said so), and the default 2 s then ramped the drive down and searched
    # again, as designed. With lockstep a stalled process pauses the feeder's clock for the
    # whole graph; the losses themselves are tests/test_feeder_loop.py's.
    controller = Proc(domain, "feeder_controller_node", "--params-file",
                      str(resolve_config("controller_example")), "-p", "use_sim_time:=true",
                      "-p", "loss_timeout_s:=2.0", "-p", "clock_timeout_s:=15.0")
    accel = Proc(domain, "feeder_accelerometer_node", "-p", "use_sim_time:=true",
                 "-p", f"nominal_rate:={RAW_RATE}", "-p", f"stale_after_s:={STALE_AFTER_S}")
    sim = None
    try:
        assert harness.spin_until(lambda: any(not d[2].startswith("waiting for the model")
                                              for d in log.diagnostics), 90.0), \
            "controller never got the prediction node's parameters"
        sim = Proc(domain, "feeder_sim_node", "--params-file", bfv, "--params-file",
                   str(write_sim_file(tmp_path)), *SIM_REMAPS)
        assert harness.spin_until(lambda: log.state_time("searching")[0] is not None, 90.0), \
            "the controller never started its search"
        end = FEEDER_S
        # lockstep: on a busy machine feeder time runs slower than RTF x wall; the bound is
        # for a machine 4 x slower than real time
        wall = time.monotonic()
        assert harness.spin_until(lambda: log.t >= end, 30.0 + 4.0 * FEEDER_S), \
            f"feeder time reached only {log.t:.1f} s of {end:.1f} s"
        print(f"{FEEDER_S:g} s of feeder time in {time.monotonic() - wall:.1f} s of wall; "
              f"searching at {log.state_time('searching')[0]:.2f} s, tracking at "
              f"{log.state_time('tracking')[0]} s")
        return log
    finally:
        outputs = {}
        for name, p in (("sim", sim), ("accelerometer", accel), ("controller", controller),
                        ("model", model)):
            if p is not None:
                outputs[name] = p.stop()[1]
        harness.close()
        for name, out in outputs.items():   # what went wrong, when something did
            print("\n".join(f"{name}: {line}" for line in out.splitlines()
                            if "WARN" in line or "ERROR" in line or "FATAL" in line))


def smoothed(rows, start):
    """0.5 s means (50 measurements) of column 1 from feeder time ``start`` on."""
    rows = np.asarray(rows, dtype=float)
    keep = rows[:, 0] >= start
    assert rows[keep, 0].max() - start > 25.0, "less than 25 s of tracking recorded"
    return np.convolve(rows[:, 1], np.ones(50) / 50, mode="valid")[keep[49:]]


def test_amplitude_and_frequency_through_the_raw_stream(raw_loop):
    """After the soft start (+1 s): the amplitude the controller heard (the accelerometer
    node's) and the sim's own lock-in (the bowl's true amplitude) in 0.5 s means within +-3 %
    of 10 m/s^2; the drive frequency (simulation/drive) within 0.1 % of f_res(t)(1 - offset),
    which moves by more than 0.25 % over the run. Bugs: a demodulation that loses amplitude to
    the drops or the jitter (the loop then drives the bowl too hard: the truth fails), a
    phase reference in another clock than the samples (the frequency loop walks off), the
    sim's own measurement still reaching the controller, samples lost when the machine is
    busy (lockstep broken: stale measurements, the loop holds)."""
    log = raw_loop
    start = tracking_start(log)
    heard = smoothed(log.meas, start)
    truth = smoothed(log.lockin_accel, start)
    drive = np.array(log.drive)
    run = drive[drive[:, 0] >= start]
    target = f_res(truth_at(run[:, 0])) * (1.0 - OFFSET)
    error = run[:, 1] / target - 1.0
    print(f"amplitude heard {heard.min():.3f}..{heard.max():.3f}, true {truth.min():.3f}.."
          f"{truth.max():.3f} m/s^2; frequency error max {100 * np.max(np.abs(error)):.4f} %")
    assert np.all(np.abs(heard / 10.0 - 1.0) < 0.03), (heard.min(), heard.max())
    assert np.all(np.abs(truth / 10.0 - 1.0) < 0.03), (truth.min(), truth.max())
    assert np.max(np.abs(error)) < 1e-3
    assert target.max() / target.min() - 1.0 > 2e-3
    assert np.max(np.abs(run[0, 1] / target - 1.0)) > 1e-3   # holding the frequency fails
    assert drive[:, 2].max() <= 400.0


def test_load_estimate_through_the_raw_stream(raw_loop):
    """The parts_mass the controller writes into the prediction node (its parameter events,
    on its sim-time clock) within 0.5 kg of the drain law (median), 1 kg worst, from the soft
    start's end on. Bugs: a phase offset of the demodulated stream against the virtual
    feeder's lock-in (0.5 deg is ~0.3 kg), estimates never sent (5.1 kg for ever)."""
    log = raw_loop
    sets, err = parts_mass_errors(log, tracking_start(log), truth_at)
    assert len(sets) > 20, f"only {len(sets)} parts_mass updates of the prediction node"
    print(f"parts_mass: {len(sets)} updates, error median {np.median(err):.3f} kg, worst "
          f"{err.max():.3f} kg")
    assert np.median(err) < 0.5 and err.max() < 1.0, (np.median(err), err.max())


def test_accelerometer_diagnostics_count_the_drops(raw_loop):
    """The accelerometer node's diagnostics in the run, once fresh: about 2000 samples a
    second, 5 % of the samples counted as dropped (the sim drops 5 %, seeded: within 4-6 %)
    and lost over the last second (3-7 %), none duplicated, the stamp jitter measured as the
    sim's +-0.5 ms uniform one (sigma 0.29 ms, within 0.22-0.36 ms), and WARN "stream quality:
    amplitude uncertain by ..." with an error bound of 1-3 % (each 0.1 s window at 2 kHz
    with this jitter scatters 0.6 % about a 0.4 % bias: above the 1 % promised at OK; issue
    25). Bugs: drops counted from the received rate instead of the nominal one, the
    diagnostic never published or stuck at the start-up's stale state, jitter not measured,
    a stream this jittery reported OK."""
    log = raw_loop
    fresh = [d for d in log.accel_diag if not d[1].startswith("stale")]
    assert fresh, f"no fresh diagnostic of the accelerometer node: {log.accel_diag[-3:]}"
    level, message, values = fresh[-1]
    assert level == 1 and message.startswith("stream quality: amplitude uncertain by "), message
    assert 1.0 < float(values["amplitude_error_bound_percent"]) < 3.0
    assert 0.22 < float(values["stamp_jitter_ms"]) < 0.36
    assert 3.0 < float(values["loss_last_second_percent"]) < 7.0
    received = int(values["samples_received"])
    dropped = int(values["dropped"])
    fraction = dropped / (received + dropped)
    print(f"accelerometer: {message}; received {received}, dropped {dropped} "
          f"({100 * fraction:.2f} %), out of order {values['out_of_order']}")
    assert 0.04 < fraction < 0.06
    assert int(values["duplicates"]) == 0
    assert 0.9 * RAW_RATE * 0.95 < float(values["sample_rate_hz"]) < 1.1 * RAW_RATE * 0.95
