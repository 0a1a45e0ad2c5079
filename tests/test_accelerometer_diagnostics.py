"""feeder_accelerometer_node's diagnostics over DDS (wall clock, as with a real sensor): the
test streams sensor/bowl_imu at 500 Hz stamped on the wall clock (a 50 Hz tone, drive/sync
each period), with every 10th sample left out, 3 samples sent twice and 2 pairs swapped;
the node's /diagnostics count them; the stream stops until the diagnostics say WARN
"stale: no sample for X s", and comes back until they say OK again.

Waits are for events (diagnostics), each with a generous wall-clock bound; the stream is
published as the wall clock passes each sample's stamp."""

import math
import re
import time

import numpy as np
import pytest

from ros_support import RosHarness, ScriptProcess, next_domain_id  # noqa: I100 (skips without rclpy)

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import AccelStamped  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

pytestmark = pytest.mark.ros

NS = "/line1/feeder_a"
RATE = 500.0
QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)


def record_accelerometer(node):
    """Subscribe ``node`` to the accelerometer node's own diagnostics (level, message,
    key/values) and to its bowl measurement (stamp s, vertical m/s^2); the two lists fill as
    the harness spins."""
    diagnostics, measured = [], []

    def on_diag(msg):
        for status in msg.status:
            if status.name.endswith(": accelerometer"):
                level = status.level
                level = int.from_bytes(level, "little") if isinstance(level, bytes) else level
                diagnostics.append((level, status.message,
                                    {kv.key: kv.value for kv in status.values}))

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QOS)
    node.create_subscription(AccelStamped, f"{NS}/measurement/bowl_acceleration",
                             lambda m: measured.append((m.header.stamp.sec
                                                        + 1e-9 * m.header.stamp.nanosec,
                                                        m.accel.linear.z)), QOS)
    return diagnostics, measured


class Stream:
    """Samples on the grid t0 + k / RATE, published once the wall clock has passed them."""

    def __init__(self, node):
        self.imu_pub = node.create_publisher(Imu, f"{NS}/sensor/bowl_imu", QOS)
        self.sync_pub = node.create_publisher(Header, f"{NS}/drive/sync", QOS)
        self.t0 = time.time()
        self.k = 0
        self.left_out = self.twice = self.swapped = 0
        self.faults = True

    def _msg(self, k):
        msg = Imu()
        ns = int(round((self.t0 + k / RATE) * 1e9))
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.linear_acceleration.z = 10.0 * math.cos(2.0 * math.pi * 50.0 * k / RATE)
        return msg

    def skip_to_now(self):
        self.k = int((time.time() - self.t0) * RATE)

    def pump(self):
        """Publish every sample whose instant has passed (the faults while ``faults``)."""
        due = int((time.time() - self.t0) * RATE)
        while self.k < due:
            k = self.k
            if k % 10 == 0:
                header = Header()
                header.stamp = self._msg(k).header.stamp
                self.sync_pub.publish(header)     # 50 Hz: a period every 10 samples
            if self.faults and k % 10 == 5:
                self.left_out += 1
            elif self.faults and k % 97 == 3 and self.twice < 3:
                self.imu_pub.publish(self._msg(k))
                self.imu_pub.publish(self._msg(k))
                self.twice += 1
            elif self.faults and k % 89 == 1 and self.swapped < 2 and k + 1 < due:
                self.imu_pub.publish(self._msg(k + 1))
                self.imu_pub.publish(self._msg(k))
                self.swapped += 1
                self.k += 1
            else:
                self.imu_pub.publish(self._msg(k))
            self.k += 1


def test_stale_warning_and_counts_over_dds():
    """OK while streaming, with the counts the test made: rate 450 samples/s (500 less the
    10th left out), dropped = the samples left out, duplicates 3, out of order 2; WARN
    "stale: no sample for X s" (X > stale_after_s) once the stream stops, OK again when it
    comes back. Bugs: no diagnostics, the stale state never left (or never entered: a
    measurement of old samples passed off as fresh), drops not counted from the nominal rate,
    a swapped pair counted as a duplicate."""
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    node = harness.client("stream_source")

    diagnostics, _ = record_accelerometer(node)
    accel = ScriptProcess(domain, "feeder_accelerometer_node",
                          ["--ros-args", "-r", f"__ns:={NS}", "-p", f"nominal_rate:={RATE}",
                           "-p", "stale_after_s:=0.1"], merge_stderr=True)
    stream = Stream(node)
    try:
        assert harness.spin_until(lambda: stream.imu_pub.get_subscription_count() > 0, 60.0), \
            "the accelerometer node never subscribed sensor/bowl_imu"
        stream.skip_to_now()
        stream.t0 = time.time() - stream.k / RATE      # the grid starts now
        start = len(diagnostics)

        def streaming_until(predicate, timeout):
            def step():
                stream.pump()
                return predicate()
            return harness.spin_until(step, timeout)

        # clean until the node has taken a sample: a sample left out before the first one
        # the node gets is outside the span it can know of (the test counted it and the
        # node could not: dropped 26 against 27, one loaded run in four)
        stream.faults = False
        assert streaming_until(lambda: any(float(d[2].get("newest_sample_s", "nan"))
                                           >= stream.t0 for d in diagnostics), 60.0), \
            "the accelerometer node reported no sample taken"
        stream.faults = True
        assert streaming_until(lambda: stream.twice == 3 and stream.swapped == 2
                               and any(d[0] == 0 for d in diagnostics[start:]), 60.0), \
            f"no OK diagnostic while streaming: {diagnostics[-2:]}"
        # the last sample sent, then the counts: the faults stop, the stream stays clean
        stream.faults = False
        sent_faults = (stream.left_out, stream.twice, stream.swapped)
        # a diagnostic of samples past the faults (a sample left out is known as missing
        # only once a later one came)
        clean_from = stream.t0 + stream.k / RATE + 0.05
        after = lambda: [d for d in diagnostics if d[0] == 0  # noqa: E731
                         and float(d[2]["newest_sample_s"]) > clean_from]
        assert streaming_until(lambda: after(), 30.0), "no OK diagnostic after the faults"
        _, message, values = after()[-1]
        print(f"streaming: {message}; {values}")
        assert int(values["dropped"]) == sent_faults[0]
        assert int(values["duplicates"]) == 3
        assert int(values["out_of_order"]) == 2
        rate = float(values["sample_rate_hz"])
        assert 400.0 < rate <= 500.0       # 450 while left out, 500 since
        # the stream stops: stale
        mark = len(diagnostics)
        assert harness.spin_until(lambda: any(d[0] == 1 for d in diagnostics[mark:]), 30.0), \
            "no WARN after the stream stopped"
        level, message, _ = next(d for d in diagnostics[mark:] if d[0] == 1)
        print(f"stopped: {message}")
        assert message.startswith("stale: no sample for ")
        # the age is printed to three significant figures: an age just over 0.1 s reads 0.1
        assert float(message.split()[4]) >= 0.1
        # back: OK again
        stream.skip_to_now()
        mark = len(diagnostics)
        assert streaming_until(lambda: any(d[0] == 0 for d in diagnostics[mark:]), 30.0), \
            f"no OK after the stream came back: {diagnostics[-2:]}"
    finally:
        _, _, log, _ = accel.stop()
        harness.close()
        print(log[-1500:])


def test_bad_samples_stamps_and_commands_are_named_and_the_stream_goes_on():
    """Issue 25, items 4, 6, 7 over DDS (the node's wiring): a clean 500 Hz stream (a 10 m/s^2
    tone) until OK; then one sample NaN, one stamped 1000 s ahead of the clock, one stamped
    -5 s (a wrapped stamp), and drive/frequency NaN then 0.01 Hz. The diagnostic names them
    all within EVENT_HOLD_S: ERROR (the refused command, the 0.01 Hz one: its window would be
    500 s), the NaN, the stamp ahead, the negative stamp, counted as 1 non-finite sample and 2
    refused stamps; the measurements go on, the tone within 0.1 %, at the 50 Hz kept; OK
    again once the events are 5 s old. Before: the NaN made the outputs NaN at OK, the stamp
    1000 s ahead stopped every later output ("stale: no sample"), the negative one left
    dropped at 3.29e12, the bad commands were dropped without a diagnostic."""
    from std_msgs.msg import Float64
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    node = harness.client("bad_stream_source")

    diagnostics, outputs = record_accelerometer(node)
    frequency = node.create_publisher(Float64, f"{NS}/drive/frequency", QOS)
    accel = ScriptProcess(domain, "feeder_accelerometer_node",
                          ["--ros-args", "-r", f"__ns:={NS}", "-p", f"nominal_rate:={RATE}",
                           "-p", "stale_after_s:=0.1"], merge_stderr=True)
    stream = Stream(node)
    stream.faults = False
    try:
        assert harness.spin_until(lambda: stream.imu_pub.get_subscription_count() > 0
                                  and frequency.get_subscription_count() > 0, 60.0), \
            "the accelerometer node never subscribed"
        stream.skip_to_now()
        stream.t0 = time.time() - stream.k / RATE

        def streaming_until(predicate, timeout):
            def step():
                stream.pump()
                return predicate()
            return harness.spin_until(step, timeout)

        assert streaming_until(lambda: any(d[0] == 0 for d in diagnostics), 60.0), \
            f"no OK diagnostic while streaming: {diagnostics[-2:]}"
        stream.pump()
        bad = stream._msg(stream.k)
        bad.linear_acceleration.z = math.nan
        stream.imu_pub.publish(bad)
        stream.k += 1
        injected_s = stream.t0 + stream.k / RATE
        ahead = stream._msg(stream.k)
        ahead.header.stamp.sec += 1000
        stream.imu_pub.publish(ahead)
        frequency.publish(Float64(data=math.nan))
        frequency.publish(Float64(data=0.01))
        named = ["rejected command on drive/frequency: frequency_hz=0.01: the lock-in window "
                 "of 5 periods would be 500 s", "value not finite (nan, 0.0), dropped (1 so far)",
                 "s ahead of the clock (more than 1 s), dropped (1 so far)"]

        def all_named():
            return [d for d in diagnostics if d[0] == 2 and all(n in d[1] for n in named)]

        assert streaming_until(all_named, 30.0), \
            f"not all named: {[d[:2] for d in diagnostics if d[0]][-1:]}"
        stream.pump()
        wrapped = stream._msg(stream.k)
        wrapped.header.stamp.sec = -5      # a stamp that wrapped negative
        stream.imu_pub.publish(wrapped)
        print(f"named: {all_named()[-1][1]}")

        def wrapped_named():
            return [d for d in diagnostics
                    if d[0] >= 1 and "s: not a time >= 0, dropped (2 so far)" in d[1]]

        assert streaming_until(lambda: wrapped_named() and len(
            [o for o in outputs if o[0] > injected_s + 0.2]) >= 10, 30.0), \
            f"the wrapped stamp not named, or no outputs after the bad stamps: {diagnostics[-1:]}"
        _, message, values = wrapped_named()[-1]
        print(f"named: {message}")
        assert values["nonfinite_samples"] == "1" and values["refused_stamps"] == "2"
        after = np.array([o[1] for o in outputs if o[0] > injected_s + 0.2])
        assert np.all(np.abs(after / 10.0 - 1.0) < 1e-3), (after.min(), after.max())
        mark = len(diagnostics)
        assert streaming_until(lambda: any(d[0] == 0 for d in diagnostics[mark:]), 30.0), \
            f"no OK once the events were old: {diagnostics[-1:]}"
    finally:
        _, _, log, _ = accel.stop()
        harness.close()
        print(log[-1500:])


class SimTimeStream(Stream):
    """The stream on a simulator's clock: stamps ``base + k / RATE`` (s of sim time), published
    as the wall clock passes ``k / RATE`` from the start, each batch followed by /clock at the
    newest stamp (as feeder_sim_node publishes /clock)."""

    def __init__(self, node, base_s):
        super().__init__(node)
        from rosgraph_msgs.msg import Clock
        self.base_s, self._clock_msg = base_s, Clock()
        self.clock_pub = node.create_publisher(Clock, "/clock", QOS)
        self.faults, self._started = False, False

    def _msg(self, k):
        msg = Imu()
        ns = int(round((self.base_s + k / RATE) * 1e9))
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.linear_acceleration.z = 10.0 * math.cos(2.0 * math.pi * 50.0 * k / RATE)
        return msg

    def pump(self):
        if not self._started:          # the grid starts at the first pump: no burst
            self.t0, self._started = time.time(), True
        super().pump()
        self._clock_msg.clock = self._msg(max(self.k - 1, 0)).header.stamp
        self.clock_pub.publish(self._clock_msg)


def test_a_time_base_that_jumps_back_is_re_synced_over_dds():
    """Issue 25, item 6, on sim time: a clean 500 Hz stream and /clock from 1000 s; then the
    simulator restarts 100 s back (the stamps and /clock from 900 s on). The node re-syncs,
    names it (WARN "the stamps' time base jumped by -100 s: re-synced ..."), counts one
    re-sync, publishes the tone again (within 0.1 %) stamped on the new time base, and is OK
    again. Before: stale for the whole phase (every sample older than the newest's window,
    the next output instant 100 s ahead)."""
    domain = next_domain_id()
    harness = RosHarness(domain_id=domain)
    node = harness.client("restarting_stream_source")

    diagnostics, outputs = record_accelerometer(node)
    accel = ScriptProcess(domain, "feeder_accelerometer_node",
                          ["--ros-args", "-r", f"__ns:={NS}", "-p", f"nominal_rate:={RATE}",
                           "-p", "stale_after_s:=0.1", "-p", "use_sim_time:=true"],
                          merge_stderr=True)
    stream = SimTimeStream(node, 1000.0)
    try:
        assert harness.spin_until(lambda: stream.imu_pub.get_subscription_count() > 0, 60.0), \
            "the accelerometer node never subscribed sensor/bowl_imu"

        def streaming_until(predicate, timeout):
            def step():
                stream.pump()
                return predicate()
            return harness.spin_until(step, timeout)

        assert streaming_until(lambda: len([o for o in outputs if o[0] > 1000.5]) >= 10,
                               60.0), f"no outputs on the first time base: {diagnostics[-1:]}"
        stream.base_s -= 100.0          # the restart: stamps and /clock 100 s back
        jumped = re.compile(r"the stamps' time base jumped by (-[0-9.]+) s: re-synced on 8 "
                            r"samples from ")

        def resynced():     # the jump: -100 s less the samples between the last and the next
            return [d for d in diagnostics if d[0] == 1 and jumped.search(d[1])
                    and -100.5 < float(jumped.search(d[1]).group(1)) < -99.5]

        assert streaming_until(lambda: resynced() and len(
            [o for o in outputs if 900.3 < o[0] < 1000.0]) >= 10, 60.0), \
            f"no re-sync, or no outputs on the new time base: {diagnostics[-1:]}"
        assert resynced()[-1][2]["time_base_resyncs"] == "1"
        after = np.array([o[1] for o in outputs if 900.3 < o[0] < 1000.0])
        assert np.all(np.abs(after / 10.0 - 1.0) < 1e-3), (after.min(), after.max())
        mark = len(diagnostics)
        assert streaming_until(lambda: any(d[0] == 0 for d in diagnostics[mark:]), 30.0), \
            f"no OK after the re-sync: {diagnostics[-1:]}"
    finally:
        _, _, log, _ = accel.stop()
        harness.close()
        print(log[-1500:])
