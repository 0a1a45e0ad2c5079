"""The node under attack, cross-process over real DDS: floods of garbage, a soak, parameter
updates under load, signals during a flood. Figures are printed (run with -s to see them)."""

import math
import signal
import time

import pytest

from ros_support import NodeProcess, Recorder, RosHarness, next_domain_id  # noqa: I100

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import AccelStamped, WrenchStamped  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

pytestmark = pytest.mark.ros
NS = "/attack/feeder"
DEEP = QoSProfile(depth=200000, history=HistoryPolicy.KEEP_LAST,
                  reliability=ReliabilityPolicy.RELIABLE)
#: A commander's writer as docs/reliability.md asks for one: reliable, the newest 100.
SETPOINTS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE)
ERROR = DiagnosticStatus.ERROR[0] if isinstance(DiagnosticStatus.ERROR, bytes) else DiagnosticStatus.ERROR
INVALID = [math.nan, math.inf, -math.inf, 0.0, -0.0, -49.0, -1e308, 1e308, 5e-324, 2.2e-308,
           1e5]


def level(status):
    return status.level[0] if isinstance(status.level, (bytes, bytearray)) else status.level


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS")


class Attacker:
    """A client that records everything the node publishes, with deep queues."""

    def __init__(self, domain_id):
        self.ros = RosHarness(domain_id=domain_id)
        node = self.node = self.ros.client("attacker")
        self.bowl = Recorder(node, AccelStamped, f"{NS}/prediction/bowl_acceleration", DEEP)
        self.base = Recorder(node, AccelStamped, f"{NS}/prediction/base_acceleration", DEEP)
        self.force = Recorder(node, WrenchStamped, f"{NS}/prediction/floor_force", DEEP)
        self.response = Recorder(node, Float64MultiArray, f"{NS}/prediction/response", DEEP)
        self.diagnostics = Recorder(node, DiagnosticArray, "/diagnostics", DEEP)
        self.frequency = node.create_publisher(Float64, f"{NS}/drive/frequency", DEEP)
        self.amplitude = node.create_publisher(Float64, f"{NS}/drive/amplitude", DEEP)
        assert self.ros.spin_until(lambda: self.frequency.get_subscription_count() >= 1
                                   and self.amplitude.get_subscription_count() >= 1
                                   and len(self.diagnostics) >= 1, 30.0)

    def handshake(self, frequency_hz, publisher=None):
        """Send one valid command and wait for its four predictions and a diagnostic counting
        it, then forget them: the graph shows this writer matched once this side discovered
        the node's reader, not once the node's reader matched this writer (a flood sent before
        that is never heard: 0 predictions in 120 s under load). Returns the (accepted,
        rejected) counters then, the baseline of what follows."""
        (publisher or self.frequency).publish(Float64(data=frequency_hz))
        assert self.wait_predictions(1, 60.0), "the node never answered the handshake"
        assert self.ros.spin_until(lambda: self.counters()[0] >= 1, 30.0)
        for recorder in (self.bowl, self.base, self.force, self.response):
            recorder.messages.clear()
        return self.counters()

    def errors(self):
        return [s for a in self.diagnostics.messages for s in a.status if level(s) == ERROR]

    def counters(self):
        """(accepted, rejected) from the newest diagnostic that carries them."""
        for array in reversed(self.diagnostics.messages):
            for status in array.status:
                values = {kv.key: kv.value for kv in status.values}
                if "commands_rejected" in values:
                    return int(values["commands_accepted"]), int(values["commands_rejected"])
        return 0, 0

    def wait_counted(self, total, timeout):
        return self.ros.spin_until(lambda: sum(self.counters()) >= total, timeout)

    def wait_predictions(self, count, timeout=30.0):
        """Until every prediction topic has ``count`` messages."""
        return self.ros.spin_until(lambda: min(len(self.bowl), len(self.base), len(self.force),
                                               len(self.response)) >= count, timeout)

    def all_outputs_finite(self):
        for msg in self.bowl.messages + self.base.messages:
            a = msg.accel
            values = (a.linear.x, a.linear.y, a.linear.z, a.angular.x, a.angular.y, a.angular.z)
            if not all(math.isfinite(v) for v in values):
                return False
        for msg in self.force.messages:
            w = msg.wrench
            if not all(math.isfinite(v) for v in (w.force.x, w.force.y, w.force.z, w.torque.x,
                                                  w.torque.y, w.torque.z)):
                return False
        return all(math.isfinite(v) for msg in self.response.messages for v in msg.data)

    def close(self):
        self.ros.close()


def flood_values(count, valid=(48.0, 49.0, 50.5)):
    """``count`` commands, valid and invalid interleaved (7 of every 10 invalid)."""
    values = []
    for i in range(count):
        values.append(valid[i % len(valid)] if i % 10 in (0, 4, 8) else INVALID[i % len(INVALID)])
    return values


def steady_stream(attacker, frequencies, rate_hz):
    """Publish ``frequencies`` on drive/frequency at a steady ``rate_hz``, spinning the
    attacker in between; the values sent.

    Steady means no catch-up bursts: if the client itself is held up (a garbage collection
    of a test process that has run hundreds of tests, another process on the core), the
    schedule restarts from now instead of sending the missed commands at once, which would
    be a burst, not the steady stream under test (set-points keep only the newest 100).
    """
    import gc
    period = 1.0 / rate_hz
    msg = Float64()
    sent = []
    gc.disable()  # the client's own pauses are not the node's
    try:
        next_time = time.monotonic()
        for value in frequencies:
            msg.data = value
            attacker.frequency.publish(msg)
            sent.append(value)
            next_time = max(next_time + period, time.monotonic() - period)
            while time.monotonic() < next_time:
                attacker.ros.executor.spin_once(timeout_sec=0.0)
    finally:
        gc.enable()
    return sent


def assert_prediction_equals_core(attacker, model, frequency):
    p = model.predict(frequency)
    assert attacker.bowl.last.accel.linear.z == p.accelerations["bowl_vertical"]
    assert attacker.base.last.accel.linear.y == p.accelerations["base_tangential"]
    assert attacker.force.last.wrench.force.z == p.floor_forces["vertical"]
    data = attacker.response.last.data
    assert [complex(data[2 * i], data[2 * i + 1]) for i in range(4)] == list(p.response)


def stamp_ns(msg):
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def test_flood_of_20000_mixed_commands_answers_the_newest_at_once(capsys):
    """A burst from a reliable set-point writer (KEEP_LAST with the commands' own depth, as
    docs/reliability.md asks of a commander): the node survives, every output is finite, the
    newest command is answered after at most a queue depth of stale ones (set-point
    semantics), the ERROR reports are rate-limited and the counters exact.

    The writer's depth is the commands' depth, not a deep one: a reliable writer delivers in
    order, so once the transport loses part of a burst (a busy machine: the reader's receive
    thread descheduled) the newest waits until every lost sample the writer still keeps is
    repaired, a few hundred per heartbeat. A writer keeping all 20001 then takes minutes
    (seen: 81 of them delivered in 120 s, the newest never, under load; 1 s idle), one that
    keeps the newest 100 skips the rest with a GAP. No reader QoS on the node's side changes
    that; the writer's does.

    Bugs caught: KEEP_ALL commands (the newest answered seconds late, after thousands of stale
    ones), one ERROR diagnostic per garbage command on the shared /diagnostics, counters that
    drift from what was predicted, a crash or a non-finite output on garbage."""
    from feeder_model.ros.interface import COMMAND_QOS
    from feeder_model.service import REJECTION_REPORTS_PER_S
    domain = next_domain_id()
    node = NodeProcess(domain, "bfv", NS)
    attacker = Attacker(domain)
    model = feeder_model.load("bfv")
    newest = model.predict(47.25)
    try:
        setpoints = attacker.node.create_publisher(Float64, f"{NS}/drive/frequency", SETPOINTS)
        base = attacker.handshake(46.0, setpoints)  # (not 47.25: the newest must be distinct)
        # one node answers on this domain: a second one (an earlier test's, not reaped) would
        # answer the newest with its own model and the wait below would time out unexplained
        publishers = attacker.node.get_publishers_info_by_topic(
            f"{NS}/prediction/bowl_acceleration")
        assert len(publishers) == 1, [(p.node_namespace, p.node_name) for p in publishers]
        values = flood_values(20000) + [47.25]  # the newest command is valid and distinct
        start = time.monotonic()
        msg = Float64()
        for value in values:  # full speed: no pause between commands
            msg.data = value
            setpoints.publish(msg)
        sent_ns = time.time_ns()  # after the newest was sent: a late reading only spares stamps
        sent_s = time.monotonic() - start
        assert attacker.ros.spin_until(
            lambda: attacker.bowl.messages
            and attacker.bowl.last.accel.linear.z == newest.accelerations["bowl_vertical"],
            120.0), (len(attacker.bowl), newest.accelerations["bowl_vertical"],
                     [m.accel.linear.z for m in attacker.bowl.messages[-3:]],
                     attacker.counters(), node.proc.poll())
        handled_s = time.monotonic() - start
        assert attacker.wait_predictions(len(attacker.bowl))
        attacker.ros.spin_for(0.3)
        assert attacker.bowl.last.accel.linear.z == newest.accelerations["bowl_vertical"]
        assert_prediction_equals_core(attacker, model, 47.25)
        stale = sum(1 for m in attacker.bowl.messages[:-1] if stamp_ns(m) > sent_ns)
        assert stale <= 2 * COMMAND_QOS.depth, stale
        # the counters stay exact: one prediction per accepted frequency command
        assert attacker.wait_counted(0, 5.0)
        assert attacker.ros.spin_until(
            lambda: attacker.counters()[0] - base[0] == len(attacker.bowl), 5.0), \
            (attacker.counters(), base, len(attacker.bowl))
        accepted, rejected = (now - then for now, then in zip(attacker.counters(), base))
        assert accepted + rejected <= len(values) and rejected > 0
        errors = attacker.errors()
        reports = [e for e in errors if e.message.startswith("rejected drive/frequency")]
        assert len(reports) <= REJECTION_REPORTS_PER_S * handled_s + 3, len(reports)
        numbered = [int(kv.value) for e in reports for kv in e.values
                    if kv.key == "commands_rejected"]
        assert numbered == sorted(numbered) and numbered[-1] <= rejected + base[1]
        assert attacker.all_outputs_finite()
        assert node.proc.poll() is None  # still up
    finally:
        attacker.close()
        status, stop_s, out, err = node.stop(signal.SIGINT)
    assert status == 0 and "Traceback" not in err
    log_lines = sum(1 for line in err.splitlines() if "rejected command" in line)
    assert log_lines <= handled_s + 3  # throttled: about one line a second, not one per command
    with capsys.disabled():
        print(f"\n[flood] {len(values)} commands sent in {sent_s:.2f} s; the newest answered "
              f"after {handled_s:.2f} s, {stale} stale predictions after the burst; "
              f"{accepted} accepted, {rejected} rejected (the rest superseded in the queue); "
              f"{len(reports)} ERROR reports, {log_lines} log lines; exit {status}")


def test_soak_of_valid_commands_at_500_hz(capsys, soak):
    duration = 60.0 if soak else 6.0
    domain = next_domain_id()
    node = NodeProcess(domain, "bft", NS)
    attacker = Attacker(domain)
    model = feeder_model.load("bft")
    try:
        sent = []

        def stream(seconds, rate=500.0):
            count = int(seconds * rate)
            sent.extend(steady_stream(attacker, [45.0 + 0.001 * ((len(sent) + i) % 5000)
                                                 for i in range(count)], rate))

        stream(2.0)  # warm-up: allocator, DDS history, caches
        attacker.wait_predictions(len(sent), 10.0)
        rss_start = rss_kib(node.proc.pid)
        stream(duration)
        assert attacker.wait_predictions(len(sent), 30.0), (
            len(sent), [len(r) for r in (attacker.bowl, attacker.base, attacker.force,
                                         attacker.response)], attacker.counters())
        rss_end = rss_kib(node.proc.pid)
        growth_mib = (rss_end - rss_start) / 1024
        assert len(attacker.bowl) == len(sent)  # none lost
        assert attacker.all_outputs_finite()
        assert growth_mib < 10.0
        assert_prediction_equals_core(attacker, model, sent[-1])
    finally:
        attacker.close()
        status, stop_s, out, err = node.stop(signal.SIGTERM)
    assert status == 0 and "Traceback" not in err
    with capsys.disabled():
        print(f"\n[soak] {len(sent)} commands at 500 Hz over {duration + 2:.0f} s, "
              f"{len(attacker.bowl)} predictions, RSS {rss_start / 1024:.1f} -> "
              f"{rss_end / 1024:.1f} MiB ({growth_mib:+.2f} MiB); exit {status} in {stop_s:.2f} s")


def test_parameter_updates_under_load_are_atomic(capsys):
    """Updates interleaved with a 200 Hz command stream: every prediction stamped after an
    accepted update's response comes from the new model, every one stamped before the request
    from the old one, and none mixes two models.

    Bugs caught: a node that never applies an update (its predictions after the response come
    from the old model), one that applies a refused update, one that swaps the model in pieces
    (a prediction matching no single model), one whose validation has side effects."""
    domain = next_domain_id()
    node = NodeProcess(domain, "bfv", NS)
    attacker = Attacker(domain)
    service = attacker.node.create_client(SetParameters, f"{NS}/feeder_model_node/set_parameters")
    assert service.wait_for_service(timeout_sec=10.0)
    updates = [("spring_angle_deg", 100.0), ("spring_angle_deg", 90.0), ("base_mass", 45.0),
               ("base_mass", -1.0), ("spring_angle_deg", 110.0), ("modal_damping", [0.1, 0.1, 2.0]),
               ("spring_stiffness", 4.0e5), ("bowl_mass", math.nan), ("spring_angle_deg", 105.0),
               ("architecture", "tangential"), ("magnet_force", 400.0), ("spring_twist_deg", 90.0)]
    mapping = feeder_model.load_parameters("bfv").to_mapping()
    states = [feeder_model.FeederModel.from_mapping(mapping)]  # the models in force, in order
    windows = []  # (request sent, response received) in ns, per accepted update
    frequencies = []
    pending = None
    results = []

    def settle(pending):
        name, value, future, sent_ns = pending
        ok = future.result().results[0].successful
        results.append((name, value, ok))
        if ok:
            nonlocal mapping
            mapping = dict(mapping, **{name: value})
            states.append(feeder_model.FeederModel.from_mapping(mapping))
            windows.append((sent_ns, time.time_ns()))

    try:
        msg = Float64()
        for step in range(1200):  # ~6 s of commands at ~200 Hz, an update every ~100 commands
            msg.data = 46.0 + 0.005 * step
            frequencies.append(msg.data)
            attacker.frequency.publish(msg)
            if step % 100 == 50 and pending is None and len(results) < len(updates):
                name, value = updates[len(results)]
                # the window opens before the request is sent: a node may apply the update
                # before call_async returns, and its predictions stamped then are legitimate
                sent_ns = time.time_ns()
                pending = (name, value, service.call_async(SetParameters.Request(
                    parameters=[Parameter(name, value=value).to_parameter_msg()])), sent_ns)
            end = time.monotonic() + 0.005
            while time.monotonic() < end:
                attacker.ros.executor.spin_once(timeout_sec=0.001)
                if pending is not None and pending[2].done():
                    settle(pending)
                    pending = None
        if pending is not None:
            assert attacker.ros.spin_until(pending[2].done)
            settle(pending)
        assert attacker.ros.spin_until(
            lambda: min(len(attacker.bowl), len(attacker.base), len(attacker.force),
                        len(attacker.response)) >= len(frequencies), 30.0)
        attacker.ros.spin_for(0.5)
    finally:
        attacker.close()
        status, _, _, err = node.stop()
    assert status == 0 and "Traceback" not in err
    for name, value, ok in results:  # every invalid update was refused, every valid one taken
        is_valid = not ((name == "spring_angle_deg" and value == 90.0) or
                        (name == "spring_twist_deg" and value == 90.0) or
                        (name == "base_mass" and value < 0) or
                        (name == "bowl_mass" and math.isnan(value)) or
                        (name == "modal_damping") or (name == "architecture"))
        assert ok == is_valid, (name, value)
    assert len(results) == len(updates) and len(states) == 7
    counts = {len(attacker.bowl), len(attacker.base), len(attacker.force), len(attacker.response)}
    assert len(counts) == 1

    def expected(model, frequency):
        p = model.predict(frequency)
        a, f = p.accelerations, p.floor_forces
        return (a["bowl_vertical"], a["bowl_tangential"], a["base_vertical"],
                a["base_tangential"], f["vertical"], f["tangential"],
                *[part for z in p.response for part in (z.real, z.imag)])

    cursor, checked_new = 0, 0
    for k in range(len(attacker.bowl)):
        bowl, base = attacker.bowl.messages[k], attacker.base.messages[k]
        force, response = attacker.force.messages[k], attacker.response.messages[k]
        assert bowl.header.stamp == base.header.stamp == force.header.stamp
        stamp = stamp_ns(bowl)
        in_force = sum(1 for _, received in windows if received < stamp)
        allowed = {in_force}
        if any(sent <= stamp <= received for sent, received in windows):
            allowed.add(in_force + 1)  # the update is being applied around this command
        observed = (bowl.accel.linear.z, bowl.accel.linear.y, base.accel.linear.z,
                    base.accel.linear.y, force.wrench.force.z, force.wrench.force.y,
                    *response.data)
        match = None
        for index in range(max(cursor - 1, 0), len(frequencies)):  # superseded: skipped
            for state in sorted(allowed):
                if all(math.isclose(o, e, rel_tol=1e-12, abs_tol=0)
                       for o, e in zip(observed, expected(states[state], frequencies[index]))):
                    match = index
                    break
            if match is not None:
                break
        assert match is not None, (f"prediction {k} (stamp {stamp}) is not from the model(s) "
                                   f"in force then: {sorted(allowed)}")
        checked_new += in_force > 0 and len(allowed) == 1
        cursor = match
    assert checked_new > 100  # many predictions stamped after a response were checked
    with capsys.disabled():
        print(f"\n[updates] {len(frequencies)} commands, {len(attacker.bowl)} predictions, "
              f"{len(states) - 1} updates accepted, {len(results) - len(states) + 1} refused: "
              "every prediction from the model in force at its stamp")


def prediction_at_49_hz(attacker):
    """Drive a fresh node at 49 Hz; its first prediction as a tuple of exact values."""
    attacker.frequency.publish(Float64(data=49.0))
    assert attacker.ros.spin_until(lambda: len(attacker.bowl) == 1)
    assert attacker.wait_predictions(1)
    return (attacker.bowl.last.accel.linear.z, attacker.force.last.wrench.force.y,
            tuple(attacker.response.last.data))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_during_a_flood_exits_0_and_restart_is_identical(capsys, sig):
    domain = next_domain_id()
    node = NodeProcess(domain, "bfv", NS)
    attacker = Attacker(domain)
    try:
        first = prediction_at_49_hz(attacker)
        msg = Float64()
        for value in flood_values(8000):
            msg.data = value
            attacker.frequency.publish(msg)
        # the node is busy with the flood once its first prediction of it is out
        assert attacker.ros.spin_until(lambda: len(attacker.bowl) >= 2, 30.0)
        status, stop_s, out, err = node.stop(sig, timeout=30.0)
    finally:
        attacker.close()
    assert status == 0, err[-2000:]
    assert "Traceback" not in err + out
    assert stop_s < 10.0  # SIGTERM is served within the 0.1 s spin timeout; 2 cores shared
    # Restart with the same params: the same predictions, to the bit.
    domain = next_domain_id()
    again = NodeProcess(domain, "bfv", NS)
    attacker = Attacker(domain)
    try:
        assert prediction_at_49_hz(attacker) == first
    finally:
        attacker.close()
        restart_status = again.stop()[0]
    assert restart_status == 0
    with capsys.disabled():
        print(f"\n[shutdown] {signal.Signals(sig).name} during a flood: exit {status} in "
              f"{stop_s:.2f} s")


@pytest.mark.parametrize("track", [True, False], ids=["with-track", "without-track"])
def test_a_fast_stream_loses_no_vibration_prediction_with_conveying_on(capsys, tmp_path, track):
    """Conveying costs ~1 ms a point: computed per command it would make the node fall behind
    a 500 Hz stream (2 ms a command on two shared cores). Deferred to the newest prediction
    and held to 5 % of the node's time, every vibration prediction is still published, as
    without a track (the baseline in the same run), and the last conveying is that of the
    last command."""
    from geometry_msgs.msg import TwistStamped
    domain = next_domain_id()
    path = tmp_path / "bfv.yaml"
    text = resolve_config("bfv").read_text()
    if not track:
        text = "\n".join(line for line in text.splitlines() if not line.strip().startswith(
            ("track_", "friction", "static_friction", "restitution", "part_pitch"))) + "\n"
    path.write_text(text)
    node = NodeProcess(domain, params_file=path, namespace=NS)  # the BFV preset has its track
    attacker = Attacker(domain)
    feed = Recorder(attacker.node, Float64, f"{NS}/prediction/feed_rate", DEEP)
    conveying = Recorder(attacker.node, TwistStamped, f"{NS}/prediction/conveying", DEEP)
    model = feeder_model.load("bfv")
    try:
        sent = steady_stream(attacker, [45.0 + 0.003 * i for i in range(2000)], 500.0)  # 4 s
        assert attacker.wait_predictions(len(sent), 30.0), (len(sent), len(attacker.bowl))
        if not track:
            return
        expected = model.convey(sent[-1])
        assert attacker.ros.spin_until(  # the two topics arrive each in its own time
            lambda: feed.messages and feed.last.data == expected.feed_rate
            and conveying.messages
            and conveying.last.twist.linear.x == expected.mean_velocity, 10.0)
        assert len(attacker.bowl) == len(sent) and len(feed) < len(sent)
        assert_prediction_equals_core(attacker, model, sent[-1])
    finally:
        attacker.close()
        status, _, _, err = node.stop()
    assert status == 0 and "Traceback" not in err
    with capsys.disabled():
        print(f"\n[conveying] {len(sent)} commands at 500 Hz: {len(attacker.bowl)} vibration "
              f"predictions, {len(feed)} conveying updates (newest first)")
