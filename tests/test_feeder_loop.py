"""Issue 12's acceptance over DDS: feeder_model_node, feeder_sim_node and feeder_controller_node
as three processes in one namespace on sim time (the sim publishes /clock at 10 x real time),
the BFV (config/bfv.yaml) draining from 5.1 kg to 1.0 kg at 0.05 kg/s, target 10 m/s^2,
band 45-56 Hz, max_force 400 N, sensor noise 0.1 m/s^2. The numbers are asserted from the
recorded topics against the model: f_res(t) is the mode-3 natural frequency for the
ground-truth parts mass at the time of the command.

The numbers are judged on the feeder's clock from the stamps the nodes put on their messages,
never from when the recorder happened to receive them: the recorder, one Python process
taking ~4000 messages per wall second, falls behind by up to a second of wall time (10 s of
feeder time) on a busy machine, and by more on its busy topics than on its quiet ones. The
ground-truth parts mass is the sim's drain law at feeder time t (5.1 - 0.05 t kg, down to
1.0 kg: the sim drains exactly that per tick, tests/test_lockin.py); the load estimates that
reach the prediction node are its parameter events (/parameter_events, stamped on its sim-time
clock when it accepted them); the drive the feeder ran at is simulation/drive, stamped by the
sim. Unstamped topics (drive commands, estimate/parts_mass) carry the feeder time of the newest
measurement received before them, used only where a lag does not matter. Waits are for events
(topics, diagnostics), each with a generous wall-clock bound."""

import os
import signal
import subprocess
import time

import numpy as np
import pytest

from ros_support import (RosHarness, ScriptProcess, next_domain_id,  # noqa: F401,I100
                         script)  # (skips without rclpy)

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import AccelStamped, Vector3Stamped  # noqa: E402
from rcl_interfaces.msg import ParameterEvent  # noqa: E402
from std_msgs.msg import Float64, Header  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy  # noqa: E402

pytestmark = pytest.mark.ros

NS = "/line1/feeder_a"
OFFSET = 0.02
RATE = 100.0
RTF = 10.0
PARTS_MASS_0, DRAIN_RATE, PARTS_MASS_MIN = 5.1, 0.05, 1.0   # the BFV's load; the sim's drain
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)


class Proc(ScriptProcess):
    """One node of the loop in namespace NS, stderr merged into its log."""

    def __init__(self, domain_id, name, *ros_args):
        super().__init__(domain_id, name, ["--ros-args", "-r", f"__ns:={NS}", *ros_args],
                         merge_stderr=True)

    def stop(self, timeout=10.0, sig=signal.SIGINT):
        status, _, out, _ = super().stop(sig=sig, timeout=timeout)
        return status, out


class Log:
    """Every message of the run with the feeder time of the newest measurement."""

    def __init__(self, node):
        self.t = 0.0
        self.meas, self.freq, self.force, self.estimate = [], [], [], []
        self.prediction, self.diagnostics, self.drive = [], [], []
        self.model_parts_mass = []   # (stamp, kg): parts_mass set on the prediction node
        self.received = []   # the controller's lockstep reports: measurement stamps (s)
        sub = node.create_subscription
        sub(Header, f"{NS}/measurement/received",
            lambda m: self.received.append(m.stamp.sec + m.stamp.nanosec * 1e-9), QOS)
        sub(AccelStamped, f"{NS}/measurement/bowl_acceleration", self._on_meas, QOS)
        sub(ParameterEvent, "/parameter_events", self._on_parameter_event, QOS)
        sub(Vector3Stamped, f"{NS}/simulation/drive", self._on_drive, QOS)
        sub(Float64, f"{NS}/drive/frequency", lambda m: self.freq.append((self.t, m.data)), QOS)
        sub(Float64, f"{NS}/drive/amplitude", lambda m: self.force.append((self.t, m.data)), QOS)
        sub(Float64, f"{NS}/estimate/parts_mass",
            lambda m: self.estimate.append((self.t, m.data)), QOS)
        # the sim starts its clock once two nodes listen to it (wait_for_subscribers)
        sub(Vector3Stamped, f"{NS}/measurement/bowl_phase", lambda m: None, QOS)
        sub(AccelStamped, f"{NS}/prediction/bowl_acceleration", self._on_prediction, QOS)
        sub(DiagnosticArray, "/diagnostics", self._on_diag, QOS)

    def _on_meas(self, msg):
        self.t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.meas.append((self.t, msg.accel.linear.z))

    def _on_parameter_event(self, msg):
        if msg.node != f"{NS}/feeder_model_node":
            return
        for p in msg.changed_parameters:
            if p.name == "parts_mass":
                stamp = msg.stamp.sec + msg.stamp.nanosec * 1e-9
                self.model_parts_mass.append((stamp, p.value.double_value))

    def _on_drive(self, msg):
        s = msg.header.stamp
        self.drive.append((s.sec + s.nanosec * 1e-9, msg.vector.x, msg.vector.y))

    def _on_prediction(self, msg):
        s = msg.header.stamp
        self.prediction.append((s.sec + s.nanosec * 1e-9, msg.accel.linear.z, self.t))

    def _on_diag(self, msg):
        for status in msg.status:
            if "feeder controller" in status.name:
                values = {kv.key: kv.value for kv in status.values}
                stamp = msg.header.stamp  # the controller's clock: feeder time
                self.diagnostics.append((stamp.sec + stamp.nanosec * 1e-9, int.from_bytes(status.level, "little")
                                         if isinstance(status.level, bytes) else status.level,
                                         status.message, values))

    def state_time(self, state):
        for t, _, _, values in self.diagnostics:
            if values.get("state") == state:
                return t, values
        return None, None

    def array(self, name):
        return np.array(getattr(self, name), dtype=float).reshape(-1, 2)


def write_sim_file(tmp_path, **settings):
    values = dict(measurement_rate=RATE, sensor_noise=0.1, parts_mass_rate=DRAIN_RATE,
                  parts_mass_min=PARTS_MASS_MIN, real_time_factor=RTF, publish_clock=True,
                  seed=11,
                  wait_for_subscribers=2,  # the controller and this recorder
                  # lockstep with the controller: a controller held off the CPU slows the
                  # feeder's clock instead of hearing the feeder late (without it, a 0.15 s
                  # stall of the controller on a loaded machine let the sim run 1.5 s of
                  # feeder time on stale commands: amplitude +3 %, load estimate 0.4 kg off)
                  measurement_max_lag_s=0.25)
    values.update(settings)
    lines = ["/**/feeder_sim_node:", "  ros__parameters:"]
    lines += [f"    {k}: {str(v).lower() if isinstance(v, bool) else v}"
              for k, v in values.items()]
    path = tmp_path / "sim.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def run_three(tmp_path, sim_s, controller_args=(), sim_settings=None, stop_sim=False):
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    log = Log(harness.client("loop_recorder"))
    bfv = str(resolve_config("bfv"))
    controller_file = str(resolve_config("controller_example"))
    model = Proc(domain, "feeder_model_node", "--params-file", bfv, "-p", "use_sim_time:=true")
    # loss_timeout_s 1 s of feeder time (0.1 s of wall at 10 x), counted on the controller's
    # clock (sim time): a machine busy with other work that holds the sim back holds its
    # clock too
    controller = Proc(domain, "feeder_controller_node", "--params-file", controller_file,
                      "-p", "use_sim_time:=true", "-p", "loss_timeout_s:=1.0", *controller_args)
    sim = None
    try:
        # the controller has the prediction node's model: its diagnostics leave "waiting for"
        # (process start-up and discovery: ~5 s on a machine with 6 runnable jobs per core,
        # more at its peaks)
        assert harness.spin_until(lambda: any(not d[2].startswith("waiting for the model")
                                              for d in log.diagnostics), 90.0), \
            "controller never got the prediction node's parameters"
        sim = Proc(domain, "feeder_sim_node", "--params-file", bfv, "--params-file",
                   str(write_sim_file(tmp_path, **(sim_settings or {}))))
        # discovery takes a second or two of wall time: the run starts with the search
        assert harness.spin_until(lambda: log.state_time("searching")[0] is not None, 90.0), \
            "the controller never started its search"
        end = log.state_time("searching")[0] + sim_s
        wall = time.monotonic()
        assert harness.spin_until(lambda: log.t >= end, 20.0 + 6.0 * sim_s / RTF), \
            f"feeder time reached only {log.t:.1f} s of {end:.1f} s"
        print(f"{sim_s:g} s of feeder time in {time.monotonic() - wall:.1f} s wall")
        outputs = {}
        if stop_sim:
            sim_rc, outputs["sim"] = sim.stop()
            assert sim_rc == 0
            assert harness.spin_until(lambda: any(d[1] == 2 for d in log.diagnostics), 10.0), \
                "no ERROR diagnostics after the measurement stopped"
            assert harness.spin_until(lambda: log.force and log.force[-1][1] == 0.0, 15.0), \
                "the force was not ramped down to 0"
        dump = os.environ.get("FEEDER_LOOP_DUMP")
        if dump:  # for looking at a run: the recorded series as .npz
            np.savez(f"{dump}_{int(sim_s)}.npz", meas=log.array("meas"),
                     model_parts_mass=log.array("model_parts_mass"),
                     freq=log.array("freq"), force=log.array("force"),
                     estimate=log.array("estimate"), prediction=np.array(log.prediction),
                     drive=np.array(log.drive),
                     diag_t=np.array([d[0] for d in log.diagnostics]),
                     diag=np.array([d[2] for d in log.diagnostics]))
        return log, outputs
    finally:
        for p in (sim, controller, model):
            if p is not None:
                p.stop()
        harness.close()


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    return run_three(tmp_path_factory.mktemp("loop"), 90.0, stop_sim=True)


def f_res(parts_mass):
    model = feeder_model.load("bfv")
    cache = {}
    out = []
    for m in np.round(parts_mass, 3):
        if m not in cache:
            cache[m] = model.with_parameters(parts_mass=float(m)).natural_frequencies[2]
        out.append(cache[m])
    return np.array(out)


def truth_at(times):
    """The sim's parts mass at feeder times ``times`` (s): its drain law (write_sim_file's
    settings; the BFV's 5.1 kg at feeder time 0)."""
    return np.maximum(PARTS_MASS_MIN, PARTS_MASS_0 - DRAIN_RATE * np.asarray(times, dtype=float))


def parts_mass_errors(log, start, truth):
    """The parts_mass updates of the prediction node (stamp s, kg) from feeder time ``start``
    on, and their errors against ``truth`` (the parts mass at given feeder times, kg)."""
    sets = log.array("model_parts_mass")
    sets = sets[sets[:, 0] >= start]
    return sets, np.abs(sets[:, 1] - truth(sets[:, 0]))


def transitions(log):
    """The controller's diagnostics where their text changed: (feeder time s, message), for
    an assertion's message (what the loop went through)."""
    out = []
    for t, _, message, _ in log.diagnostics:
        if not out or out[-1][1][:25] != message[:25]:
            out.append((round(t, 2), message[:120]))
    return out


def tracking_start(log):
    t, _ = log.state_time("tracking")
    assert t is not None, "the controller never reached tracking"
    return t + 1.0


def test_search_finds_the_resonance_over_dds(loop):
    """Resonance from the search (the controller's diagnostics) within 0.3 Hz of mode 3 for
    the parts mass at that time."""
    log, _ = loop
    t, values = log.state_time("starting")
    assert t is not None
    found = float(values["resonance_found_hz"])
    print(f"search {found:.3f} Hz, true {f_res(truth_at([t]))[0]:.3f} Hz")
    assert abs(found - f_res(truth_at([t]))[0]) < 0.3


def test_amplitude_frequency_force_over_dds(loop):
    """After the soft start (+1 s): measured amplitude (0.5 s means) within +-3 % of 10 m/s^2;
    drive frequency within 0.1 % of f_res(t)(1 - offset), which moves 0.3 % over the drain;
    force never above 400 N. Bugs: a frequency that holds, commands lost between the nodes,
    stamps on the wrong clock."""
    log, _ = loop
    start = tracking_start(log)
    meas = log.array("meas")
    keep = meas[:, 0] >= start
    assert meas[keep, 0].max() - start > 60.0
    smooth = np.convolve(meas[:, 1], np.ones(50) / 50, mode="valid")[keep[49:]]
    assert np.all(np.abs(smooth / 10.0 - 1.0) < 0.03), (smooth.min(), smooth.max(),
                                                        transitions(log))
    # the drive the feeder ran at (simulation/drive, stamped on the feeder's clock)
    drive = np.array(log.drive)
    run = drive[drive[:, 0] >= start]
    target = f_res(truth_at(run[:, 0])) * (1.0 - OFFSET)
    error = run[:, 1] / target - 1.0
    print(f"amplitude (0.5 s means) {smooth.min():.3f}..{smooth.max():.3f} m/s^2; frequency "
          f"error max {100 * np.max(np.abs(error)):.4f} %; force max {drive[:, 2].max():.1f} N")
    assert np.max(np.abs(error)) < 1e-3, transitions(log)
    assert target.max() / target.min() - 1.0 > 2.5e-3
    assert np.max(np.abs(run[0, 1] / target - 1.0)) > 1e-3   # holding the frequency fails
    assert log.array("force")[:, 1].max() <= 400.0
    assert drive[:, 2].max() <= 400.0


def test_load_estimate_and_predictions_over_dds(loop):
    """The parts_mass the controller writes into the prediction node (its parameter events,
    stamped on its clock) within 0.5 kg of the sim's drain law (median), 1 kg worst, from the
    soft start's end (+1 s) on; the prediction node, kept in step, predicts the measured
    amplitude within 5 %. Bugs: parts_mass never set (5.1 kg for ever: ~15 % off at the end),
    an estimate from the resonance frequency alone (0.04 Hz/kg), estimates written unfiltered.

    This test failed one run in four (worst error 1.17 kg): it paired unstamped
    estimate/parts_mass and simulation/parts_mass messages by when the recorder received
    them, and the recorder lags most on its busiest topics (the measurement, the truth): the
    prediction node's stamps were measured 2-10 s of feeder time ahead of the recorder's
    newest measurement on a busy machine, and at 0.05 kg/s each second of lag put 0.05 kg
    into the "error"; the prediction check read measurement windows past the recorded ones
    (NaN) for the same reason."""
    log, _ = loop
    start = tracking_start(log)
    sets, err = parts_mass_errors(log, start, truth_at)
    assert len(sets) > 30, f"only {len(sets)} parts_mass updates of the prediction node"
    print(f"parts_mass set on the prediction node: {len(sets)} updates, error median "
          f"{np.median(err):.3f} kg, worst {err.max():.3f} kg")
    assert np.median(err) < 0.5 and err.max() < 1.0, (np.median(err), err.max(),
                                                      transitions(log))
    assert truth_at([sets[-1, 0]])[0] == pytest.approx(1.0)
    assert sets[-1, 1] == pytest.approx(1.0, abs=0.5)
    pred = np.array(log.prediction)
    meas = log.array("meas")
    # by the stamps (the prediction node's and the sim's clocks: feeder time), while the
    # feeder ran: the sim's stop freezes /clock, and the predictions for the ramp-down's
    # commands carry the last stamps (1 s of feeder time is 0.1 s of wall before the stop)
    pred = pred[(pred[:, 0] >= start + 2.0) & (pred[:, 0] < meas[-1, 0] - 1.0)]
    ratios = []
    for t, value, _ in pred[::20]:
        window = (meas[:, 0] > t - 0.5) & (meas[:, 0] <= t)
        if window.sum() >= 25:   # of 50: the recorder may have dropped some (it lags)
            ratios.append(value / np.mean(meas[window, 1]) - 1.0)
    assert len(ratios) > 20
    print(f"prediction / measurement - 1: worst {np.max(np.abs(ratios)):.4f} of {len(ratios)}")
    assert np.max(np.abs(ratios)) < 0.05, (np.max(np.abs(ratios)), transitions(log))


def test_the_controller_reports_the_measurements_it_acted_on(loop):
    """The lockstep's other half: the controller reports on measurement/received the stamps
    of the measurements it acted on (each a multiple of the 10 ms measurement period, on the
    feeder's clock), in order, the last within the lockstep's 0.25 s of the run's last
    measurement. Bugs: no report (the sim holds 0.25 s, waits 10 s of wall time, then runs
    free: the loop's accuracy under load rests on luck again), reports out of order or at
    the wrong scale (ns as s), a controller that stops reporting once tracking."""
    log, _ = loop
    received = np.array(log.received)
    meas = log.array("meas")
    assert len(received) > 1000, len(received)   # at 10 x, a fraction of the 9000 sent
    periods = received * RATE
    assert np.max(np.abs(periods - np.round(periods))) < 1e-6
    assert np.all(np.diff(received) > 0.0)
    # The recorder may miss the sim's last samples (in flight when the sim exits: 91.56 s
    # reported by the controller, which got it, and 91.55 s the recorder's last, once in a
    # loaded series run), so the report may run ahead of the recorder's last measurement
    # by that much; never by more than the lockstep's window.
    assert meas[-1, 0] - 0.25 - 1.0 / RATE <= received[-1] <= meas[-1, 0] + 0.25


def test_losing_the_measurement_is_an_error_and_ramps_down(loop):
    """The sim stopped: ERROR 'lost' in the diagnostics and drive/amplitude ramps down to 0
    (never up) from the operating force."""
    log, _ = loop
    lost = [d for d in log.diagnostics if d[1] == 2]
    assert lost and "lost" in lost[0][2]
    forces = np.array([f for t, f in log.force if t >= log.t - 1e-9])  # after the stop
    tail = forces[np.argmax(forces):]
    assert tail[0] > 50.0 and tail[-1] == 0.0
    assert np.all(np.diff(tail) <= 1e-9)


def test_unreachable_target_warns_force_limited_over_dds(tmp_path):
    """30 m/s^2 with max_force 200 N: a force-limited WARN, and the force held at the limit
    (no oscillation), the amplitude steady."""
    log, _ = run_three(tmp_path, 35.0, ("-p", "target_bowl_acceleration:=30.0",
                                        "-p", "max_force:=200.0",
                                        "-p", "estimate_load:=false"),
                       sim_settings={"parts_mass_rate": 0.0})
    warn = [d for d in log.diagnostics if d[1] == 1]
    assert warn and "force-limited" in warn[0][2]
    force = log.array("force")
    late = force[:, 0] > log.t - 5.0
    assert late.sum() > 20 and np.all(force[late, 1] == 200.0), transitions(log)
    meas = log.array("meas")
    late = meas[:, 0] > log.t - 5.0
    assert np.std(meas[late, 1]) < 0.3        # noise 0.1 m/s^2; a limit cycle is metres/s^2


def run_once(name, *ros_args, timeout=30.0):
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.run([script(name), *ros_args], env=env, capture_output=True, text=True,
                          timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.mark.parametrize("name, args, words", [
    ("feeder_sim_node", ["--params-file", "{sim}"], "no feeder parameters for "
                                                    "/line1/feeder_a/feeder_model_node"),
    ("feeder_sim_node", ["--params-file", "{bfv}", "-p", "sensor_noise:=-1.0"],
     "sensor_noise=-1.0: must be >= 0"),
    ("feeder_sim_node", ["--params-file", "{bfv}", "-p", "waveform:=square"], "waveform"),
    ("feeder_controller_node", ["-p", "frequency_band:=[56.0, 45.0]"], "frequency_band"),
    ("feeder_controller_node", ["-p", "search_force:=500.0"], "above max_force"),
])
def test_bad_settings_stop_the_node_with_one_line(tmp_path, name, args, words):
    """Bad input: exit status 1 and one FATAL line naming the setting, no traceback (bugs: a
    sim that starts with no feeder and crashes at its first tick, a traceback from deep in
    the settings)."""
    paths = {"sim": str(write_sim_file(tmp_path)), "bfv": str(resolve_config("bfv"))}
    args = [a.format(**paths) for a in args]
    status, output = run_once(name, "--ros-args", "-r", f"__ns:={NS}", *args)
    assert status == 1, output
    assert words in output and "invalid parameters" in output
    assert "Traceback" not in output


@pytest.mark.parametrize("name", ["feeder_sim_node", "feeder_controller_node"])
def test_help(name):
    status, output = run_once(name, "--help")
    assert status == 0 and "usage:" in output and "Traceback" not in output


# ------------------------------------------------------------------ in-process, issue 17
def controller_node(harness, overrides=(), params_files=()):
    from rclpy.parameter import Parameter
    from feeder_model.ros.controller_node import FeederControllerNode
    return harness.add(FeederControllerNode(
        context=harness.context, params_files=list(params_files),
        parameter_overrides=[Parameter(k, value=v) for k, v in overrides]))


def test_no_prediction_node_is_a_warning_after_the_timeout():
    """Alone, without feeder_model_node: diagnostics WARN 'no prediction node'-like text
    after model_timeout_s (0.3 s here) of wall time, OK before. Bug: OK 'waiting for the
    model' for ever."""
    harness = RosHarness()
    try:
        statuses = []
        harness.client().create_subscription(
            DiagnosticArray, "/diagnostics",
            lambda m: statuses.extend(s for s in m.status if "feeder controller" in s.name),
            QOS)
        controller_node(harness, [("model_timeout_s", 0.3)])
        level = (lambda s: int.from_bytes(s.level, "little") if isinstance(s.level, bytes)
                 else s.level)
        assert harness.spin_until(lambda: any(level(s) == 1 for s in statuses), 10.0)
        warn = next(s for s in statuses if level(s) == 1)
        assert "model_timeout_s 0.3" in warn.message
        assert "is the prediction node running" in warn.message
    finally:
        harness.close()


def test_runtime_settings_are_validated_and_others_refused():
    """target_bowl_acceleration and max_force may change while running; a bad value
    (max_force below search_force) and any other setting (frequency_band) are refused with
    the reason, and the settings in force stay. Bug: every change accepted and never applied,
    or applied unchecked."""
    from rclpy.parameter import Parameter
    harness = RosHarness()
    try:
        node = controller_node(harness)
        ok = node.set_parameters([Parameter("target_bowl_acceleration", value=12.0)])[0]
        assert ok.successful and node.settings.target_bowl_acceleration == 12.0
        bad = node.set_parameters([Parameter("max_force", value=10.0)])[0]
        assert not bad.successful and "search_force=20.0: above max_force" in bad.reason
        frozen = node.set_parameters([Parameter("frequency_band", value=[40.0, 50.0])])[0]
        assert not frozen.successful and "frequency_band: cannot change" in frozen.reason
        assert node.settings.max_force == 400.0
        assert node.settings.frequency_band == (45.0, 56.0)
    finally:
        harness.close()


def test_unknown_keys_of_every_node_only_warn_own_ones_fail(tmp_path):
    """A key that only a section for every node (/**) gives belongs to some other node of a
    launch: the controller starts; the same key in its own section is a typo: refused.
    Bug: refusing shared params files, or accepting typos in the node's own section."""
    from feeder_model.core.errors import FeederConfigError
    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters:\n    some_other_nodes_key: 1.0\n")
    own = tmp_path / "own.yaml"
    own.write_text("/**/feeder_controller_node:\n  ros__parameters:\n    max_forc: 3.0\n")
    harness = RosHarness(args=["--ros-args", "--params-file", str(shared)])
    try:
        assert controller_node(harness, params_files=[str(shared)]).settings.max_force == 400.0
    finally:
        harness.close()
    harness = RosHarness(args=["--ros-args", "--params-file", str(own)])
    try:
        with pytest.raises(FeederConfigError, match="did you mean 'max_force'"):
            controller_node(harness, params_files=[str(own)])
    finally:
        harness.close()


def test_a_restarted_sim_gets_a_clean_restart_over_dds(tmp_path):
    """Issue 17, item 1, across processes: the sim is SIGTERMed while the controller tracks
    and started again (its clock from 0, its bowl full again). On the restarted sim's clock:
    the feeder runs at search_force within 2 s (the controller's commands go out at once),
    never above it before the controller's 'starting', the search finds the restarted
    feeder's resonance within 0.3 Hz, and the first parts_mass written into the prediction
    node after the restart is within 0.5 kg of the drain law. Bugs: the last-command time
    compared with the new, smaller stamps (no command for seconds while it 'searches' an
    undriven feeder), a first command of 400 N without a soft start, a load estimate from
    that search (0.5 kg for a 3.1 kg bowl) written into the prediction node."""
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    log = Log(harness.client("loop_recorder"))
    bfv = str(resolve_config("bfv"))
    sim_file = str(write_sim_file(tmp_path))
    model = Proc(domain, "feeder_model_node", "--params-file", bfv, "-p", "use_sim_time:=true")
    controller = Proc(domain, "feeder_controller_node", "--params-file",
                      str(resolve_config("controller_example")), "-p", "use_sim_time:=true",
                      "-p", "loss_timeout_s:=1.0")
    sims = []
    try:
        assert harness.spin_until(lambda: any(not d[2].startswith("waiting for the model")
                                              for d in log.diagnostics), 30.0)
        sims.append(Proc(domain, "feeder_sim_node", "--params-file", bfv, "--params-file",
                         sim_file))
        assert harness.spin_until(lambda: log.state_time("tracking")[0] is not None, 60.0), \
            "the controller never reached tracking"
        first_tracking = log.state_time("tracking")[0]
        assert harness.spin_until(lambda: log.t >= first_tracking + 3.0, 30.0)
        status, _ = sims[0].stop(sig=signal.SIGTERM)
        assert status == 0
        # The restart comes after the controller noticed the loss and ramped its force to 0:
        # a feeder restarted within the ramp-down runs the ramp's last command until its first
        # measurement reaches the controller (the controller cannot know of it before).
        ramp_from = len(log.force)
        assert harness.spin_until(lambda: any(f == 0.0 for _, f in log.force[ramp_from:]),
                                  60.0), "the controller never ramped the force down to 0"
        before = (len(log.drive), len(log.diagnostics), len(log.model_parts_mass))
        sims.append(Proc(domain, "feeder_sim_node", "--params-file", bfv, "--params-file",
                         sim_file))
        after = lambda name, i: getattr(log, name)[before[i]:]  # noqa: E731
        assert harness.spin_until(
            lambda: any(d[3].get("state") == "tracking" for d in after("diagnostics", 1)),
            60.0), "no tracking after the restart"
        assert harness.spin_until(lambda: len(after("model_parts_mass", 2)) > 0, 30.0), \
            "no parts_mass written after the restart"
    finally:
        for p in sims[1:] + [model]:
            p.stop()
        _, controller_log = controller.stop()
        harness.close()
    assert "the feeder's clock went back" in controller_log, "the restart was not reported"
    starting = next(d for d in after("diagnostics", 1) if d[3].get("state") == "starting")
    drive = np.array(after("drive", 0))
    drive = drive[drive[:, 0] < 0.9 * first_tracking]   # the restarted sim's clock only
    driven = drive[drive[:, 2] > 0.0]
    # 2 s of the restarted feeder's clock: 0.2 s of wall time at RTF 10, for the first
    # measurement's way to the controller and its command's way back to the new process (0.5 s
    # of feeder time, 50 ms of wall time, was missed at 0.62 s on a loaded machine). The bug
    # leaves the feeder undriven until the new clock passes the old last command's stamp: at
    # least first_tracking (> 10 s) of feeder time.
    assert first_tracking > 10.0
    assert driven[0, 0] < 2.0 and driven[0, 2] == pytest.approx(20.0), driven[:3]
    assert drive[drive[:, 0] < starting[0], 2].max() <= 20.0
    found = float(starting[3]["resonance_found_hz"])
    assert abs(found - f_res(truth_at([starting[0]]))[0]) < 0.3
    t, mass = after("model_parts_mass", 2)[0]
    print(f"restart: found {found:.3f} Hz; first parts_mass after it {mass:.3f} kg at "
          f"{t:.2f} s (truth {truth_at([t])[0]:.3f} kg)")
    assert t > starting[0] and abs(mass - truth_at([t])[0]) < 0.5
