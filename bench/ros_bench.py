"""Node benchmarks over DDS on loopback: the node (and the relay) in their own processes, a client.

* Latency: command published -> prediction received on ``prediction/bowl_acceleration``,
  ping-pong (one command in flight, one every 3 ms). The node and the relay run side by side
  (own namespaces) and the pings alternate between them, so both see the same machine load at
  every moment. Every reply is matched to its command by value: the node's bowl acceleration
  equals the client's own ``model.predict`` of the commanded frequency to 1e-12, the relay
  echoes the frequency.
* Throughput: a sustained 1 kHz command stream for 10 s to one process at a time; every
  prediction counted on each prediction topic (lost = published commands - received), the
  process's CPU from ``/proc/<pid>/stat`` (utime + stime) and the latency of each prediction
  under that load.
* Start-up: spawn -> discovered (the client's publisher and subscription matched) -> first
  prediction received for a frequency published as soon as it is discovered; peak memory
  ``VmHWM`` from ``/proc/<pid>/status``.

The baseline is ``bench/relay_node.py`` (Float64 in, AccelStamped out, nothing computed), with
the node's QoS and executor, measured in the same run with the same client. The client is an
rclpy node too (EventsExecutor, RELIABLE KEEP_LAST 100), so its own cost is in every figure,
the relay's as much as the node's. ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a private
ROS_DOMAIN_ID (150-170) keep the traffic on this machine and away from the tests.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from geometry_msgs.msg import AccelStamped, WrenchStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

import feeder_model  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402

try:
    from feeder_model.ros.interface import COMMAND_QOS, PREDICTION_QOS  # noqa: E402
except ImportError:  # an older tree (PYTHONPATH=<old tree>): the QoS lived in node.py
    from feeder_model.ros.node import COMMAND_QOS, PREDICTION_QOS  # noqa: E402

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))
from relay_node import make_executor  # noqa: E402

#: The client's QoS: a controller's (reliable, keep last 100).
CLIENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST)
CLK_TCK = os.sysconf("SC_CLK_TCK")
PREDICTION_TOPICS = (("bowl_acceleration", AccelStamped), ("base_acceleration", AccelStamped),
                     ("floor_force", WrenchStamped), ("response", Float64MultiArray))


def private_domain_id() -> int:
    """A ROS domain in 150..170 (not used by the tests), random per run."""
    return random.Random(os.getpid() ^ time.time_ns()).randrange(150, 171)


def node_executor_kind() -> str:
    """``events`` or ``single``: what ``feeder_model_node`` (``node.main``) spins with here.

    (A feeder_model without ``node.make_executor`` spun rclpy's default, single-threaded.)
    """
    from feeder_model.ros import node
    if not hasattr(node, "make_executor"):
        return "single"
    return "events" if type(node.make_executor()).__name__ == "EventsExecutor" else "single"


# ---------------------------------------------------------------------- processes
def node_command(namespace: str, executor=None):
    """``feeder_model_node`` (the installed console script), or the bench launcher that spins
    the same node with a given executor (``single`` or ``events``)."""
    params = ["--ros-args", "--params-file", str(resolve_config("bfv")), "-r", f"__ns:={namespace}"]
    if executor is None:
        return [str(Path(sys.executable).with_name("feeder_model_node")), *params]
    return [sys.executable, str(BENCH / "feeder_node_with_executor.py"), "--executor", executor,
            *params]


def relay_command(namespace: str, executor: str, all_topics: bool = False):
    """The relay with the node's own QoS (read from feeder_model.ros.node, so they cannot drift).

    ``all_topics``: it also publishes the node's three other prediction topics per command.
    """
    history = "keep_all" if COMMAND_QOS.history == HistoryPolicy.KEEP_ALL else "keep_last"
    return [sys.executable, str(BENCH / "relay_node.py"), "--executor", executor,
            "--command-depth", str(COMMAND_QOS.depth), "--command-history", history,
            "--prediction-depth", str(PREDICTION_QOS.depth),
            *(["--all-topics"] if all_topics else []),
            "--ros-args", "-r", f"__ns:={namespace}"]


class Process:
    """A node process on the benchmark's domain; its log goes to a temporary file."""

    def __init__(self, command, domain_id: int):
        self.command = command
        self.log = tempfile.TemporaryFile(mode="w+")
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
        self.started = time.perf_counter()
        self.proc = subprocess.Popen(command, env=env, stdout=self.log, stderr=subprocess.STDOUT)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def cpu_seconds(self) -> float:
        """utime + stime of the process so far (s), from /proc/<pid>/stat."""
        with open(f"/proc/{self.pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLK_TCK

    def memory_kib(self) -> dict:
        """VmHWM (peak resident) and VmRSS of the process (KiB), from /proc/<pid>/status."""
        values = {}
        with open(f"/proc/{self.pid}/status") as status:
            for line in status:
                key, _, rest = line.partition(":")
                if key in ("VmHWM", "VmRSS"):
                    values[key] = int(rest.split()[0])
        return values

    def stop(self) -> int:
        """SIGINT, then the exit status (killed after 10 s)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()

    def output(self) -> str:
        self.log.seek(0)
        return self.log.read()


# ---------------------------------------------------------------------- client
class Target:
    """One process under test as the client sees it: its command publisher, its predictions."""

    def __init__(self, client: "Client", name: str, kind: str, namespace: str, command,
                 topics=None):
        self.name, self.kind, self.namespace, self.command = name, kind, namespace, command
        self.topics = topics or (4 if kind == "node" else 1)
        self.process = None
        node = client.node
        self.publisher = node.create_publisher(Float64, f"{namespace}/drive/frequency",
                                               CLIENT_QOS)
        self.counts = dict.fromkeys(name for name, _ in PREDICTION_TOPICS[:self.topics])
        self.reset_counts()
        self.on_bowl = None
        self.subscriptions = []
        for topic, msg_type in PREDICTION_TOPICS[:self.topics]:
            callback = self._bowl if topic == "bowl_acceleration" else self._counter(topic)
            self.subscriptions.append(node.create_subscription(
                msg_type, f"{namespace}/prediction/{topic}", callback, CLIENT_QOS))
        if kind == "relay":
            self.key = float
        else:
            model = feeder_model.load("bfv")
            self.key = lambda f: model.predict(f).acceleration[3]  # bowl vertical

    def _counter(self, topic):
        def count(_msg):
            self.counts[topic] += 1
        return count

    def _bowl(self, msg) -> None:
        t = time.perf_counter_ns()
        self.counts["bowl_acceleration"] += 1
        if self.on_bowl is not None:
            self.on_bowl(msg, t)

    def reset_counts(self) -> None:
        for topic in self.counts:
            self.counts[topic] = 0

    def discovered(self) -> bool:
        return (self.publisher.get_subscription_count() >= 1
                and all(s.get_publisher_count() >= 1 for s in self.subscriptions))

    def start(self, domain_id: int) -> "Process":
        self.process = Process(self.command, domain_id)
        return self.process


class Client:
    """The benchmark's controller node, in its own context, with an EventsExecutor."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.context = Context()
        rclpy.init(args=["bench_client"], context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("bench_client", context=self.context)
        self.executor = make_executor("events", context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.002)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _stats_us(samples_ns) -> dict:
    if not len(samples_ns):
        return {"samples": 0}
    a = np.asarray(samples_ns, dtype=float) / 1e3
    return {"median_us": float(np.median(a)), "p90_us": float(np.percentile(a, 90)),
            "p99_us": float(np.percentile(a, 99)), "max_us": float(a.max()),
            "mean_us": float(a.mean()), "samples": int(a.size)}


def _matches(value: float, expected: float) -> bool:
    return abs(value - expected) <= 1e-12 * abs(expected)


# ---------------------------------------------------------------------- measurements
def measure_latency(client: Client, targets, pings: int, period_s: float = 0.003,
                    warmup: int = 50) -> dict:
    """Ping-pong, alternating between ``targets``: ``pings`` each, one command in flight.

    Returns per target the latency statistics (the first ``warmup`` pings of each dropped),
    stray replies (not matching the command in flight) and timeouts (no reply in 200 ms).
    """
    frequencies = [40.0 + 0.0005 * i for i in range(pings)]
    plan = [(t, i) for i in range(pings) for t in targets]  # round robin
    expected = {t.name: [t.key(f) for f in frequencies] for t in targets}
    samples = {t.name: [] for t in targets}
    stray = dict.fromkeys(samples, 0)
    timeouts = dict.fromkeys(samples, 0)
    state = {"step": -1, "t0": 0, "waiting": None}
    msg = Float64()

    def on_bowl_for(target):
        def on_bowl(reply, t_received):
            step = state["step"]
            if (state["waiting"] is target
                    and _matches(reply.accel.linear.z, expected[target.name][plan[step][1]])):
                samples[target.name].append(t_received - state["t0"])
                state["waiting"] = None
            else:
                stray[target.name] += 1
        return on_bowl

    def ping():
        if state["waiting"] is not None:
            if time.perf_counter_ns() - state["t0"] < 200_000_000:
                return
            timeouts[state["waiting"].name] += 1
            state["waiting"] = None
        if state["step"] + 1 >= len(plan):
            return
        state["step"] += 1
        target, i = plan[state["step"]]
        msg.data = frequencies[i]
        state["waiting"] = target
        state["t0"] = time.perf_counter_ns()
        target.publisher.publish(msg)

    for target in targets:
        target.on_bowl = on_bowl_for(target)
    timer = client.node.create_timer(period_s, ping)
    try:
        client.spin_until(lambda: state["step"] + 1 >= len(plan) and state["waiting"] is None,
                          len(plan) * period_s * 3 + 20)
    finally:
        client.node.destroy_timer(timer)
        for target in targets:
            target.on_bowl = None
    result = {}
    for name, values in samples.items():
        result[name] = _stats_us(values[min(warmup, len(values) // 10):])
        result[name].update(pings=pings, stray=stray[name], timeouts=timeouts[name])
    return result


def measure_throughput(client: Client, target: Target, rate_hz: float = 1000.0,
                       seconds: float = 10.0) -> dict:
    """A sustained command stream to ``target``: every prediction counted, CPU, latencies."""
    total = int(rate_hz * seconds)
    frequencies = [40.0 + 4.0 * i / total for i in range(total)]  # distinct, 40-44 Hz
    keys = [target.key(f) for f in frequencies]  # what each command's reply carries
    sent_at = dict.fromkeys(keys)
    latencies = []
    state = {"sent": 0, "start": 0.0}
    publish = target.publisher.publish
    msg = Float64()

    def on_bowl(reply, t_received):
        t0 = sent_at.get(reply.accel.linear.z)
        if t0:
            latencies.append(t_received - t0)

    def tick():
        # Catch up from the start time, so that the mean rate is exact whatever the timer jitter.
        due = min(total, int((time.perf_counter() - state["start"]) * rate_hz) + 1)
        while state["sent"] < due:
            i = state["sent"]
            msg.data = frequencies[i]
            sent_at[keys[i]] = time.perf_counter_ns()
            publish(msg)
            state["sent"] = i + 1

    process = target.process
    target.reset_counts()
    target.on_bowl = on_bowl
    cpu0, wall0 = process.cpu_seconds(), time.perf_counter()
    state["start"] = time.perf_counter()
    timer = client.node.create_timer(1.0 / rate_hz, tick)
    try:
        client.spin_until(lambda: state["sent"] >= total, seconds * 2 + 5)
        send_s = time.perf_counter() - state["start"]
        client.node.destroy_timer(timer)
        timer = None
        client.spin_until(lambda: all(v >= total for v in target.counts.values()), 5.0)
        cpu1, wall1 = process.cpu_seconds(), time.perf_counter()
    finally:
        if timer is not None:
            client.node.destroy_timer(timer)
        target.on_bowl = None
    counts = dict(target.counts)
    return {"rate_hz": rate_hz, "seconds": seconds, "published": state["sent"],
            "publish_seconds": send_s, "received": counts,
            "lost": {topic: state["sent"] - n for topic, n in counts.items()},
            "lost_bowl_acceleration": state["sent"] - counts["bowl_acceleration"],
            "lost_any_topic": max(state["sent"] - n for n in counts.values()),
            "cpu_seconds": cpu1 - cpu0, "wall_seconds": wall1 - wall0,
            "cpu_percent_of_one_core": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
            "latency_under_load": _stats_us(latencies)}


def measure_startup(client: Client, target: Target, timeout: float = 30.0,
                    resend_s: float = 0.01) -> dict:
    """Spawn -> discovered -> first prediction, the client commanding like a streaming controller.

    The first command (49 Hz) goes out as soon as the client has discovered the process, and a
    new one (49.0001 Hz, ...) every ``resend_s`` until a prediction arrives; replies are matched
    to their command. ``answered_command`` 0 means the very first command was answered; more
    means DDS had not delivered it (the process had not yet matched the client's writer, and
    the reliable protocol resends only on its next heartbeat).
    """
    frequencies = [49.0 + 1e-4 * i for i in range(int(timeout / resend_s) + 1)]
    index = {target.key(f): i for i, f in enumerate(frequencies)}
    got, state = {}, {"sent": 0}
    msg = Float64()

    def on_bowl(reply, t_received):
        if "first" not in got and reply.accel.linear.z in index:
            got["first"], got["command"] = time.perf_counter(), index[reply.accel.linear.z]

    def send():
        if "first" not in got and state["sent"] < len(frequencies):
            msg.data = frequencies[state["sent"]]
            target.publisher.publish(msg)
            state["sent"] += 1

    target.on_bowl = on_bowl
    process = target.start(client.domain_id)
    timer = None
    try:
        if not client.spin_until(target.discovered, timeout):
            raise RuntimeError(f"{target.name} not discovered in {timeout} s:\n{process.output()}")
        discovered = time.perf_counter()
        send()
        timer = client.node.create_timer(resend_s, send)
        if not client.spin_until(lambda: "first" in got, timeout):
            raise RuntimeError(f"{target.name}: no prediction in {timeout} s:\n{process.output()}")
        memory = process.memory_kib()
    finally:
        if timer is not None:
            client.node.destroy_timer(timer)
        target.on_bowl = None
        status = process.stop()
        target.process = None
    client.spin_until(lambda: target.publisher.get_subscription_count() == 0, 5.0)
    return {"discovered_s": discovered - process.started,
            "first_prediction_s": got["first"] - process.started,
            "first_prediction_after_discovery_ms": (got["first"] - discovered) * 1e3,
            "answered_command": got["command"], "commands_sent": state["sent"],
            "memory_kib_at_first_prediction": memory, "exit_status": status}


def _median(runs, key) -> float:
    return float(np.median([r[key] for r in runs]))


# ---------------------------------------------------------------------- the section
def _start_all(client: Client, targets, domain_id: int) -> None:
    for target in targets:
        target.start(domain_id)
    for target in targets:
        if not client.spin_until(target.discovered, 30.0):
            raise RuntimeError(f"{target.name} not discovered:\n{target.process.output()}")
    client.spin_for(0.5)


def bench_node(pings: int = 3000, throughput_s: float = 10.0, startups: int = 5,
               compare_executors: bool = True, domain_id=None) -> dict:
    """Sections 3 and 4: the feeder node against the relay, same client, same run.

    Phases: start-up (one process at a time, relay and node alternating); latency with the
    node, the relay and the 4-topic relay alive, ``pings`` each, interleaved; 1 kHz throughput
    of each in turn; then, with ``compare_executors``, the node and the relay under the other
    executor too (a third as many pings, half as long at 1 kHz).
    """
    domain_id = private_domain_id() if domain_id is None else domain_id
    executor = node_executor_kind()
    other = "single" if executor == "events" else "events"
    client = Client(domain_id)
    node = Target(client, "node", "node", "/bench/node", node_command("/bench/node"))
    relay = Target(client, "relay", "relay", "/bench/relay",
                   relay_command("/bench/relay", executor))
    relay_all = Target(client, "relay_all_topics", "relay", "/bench/relay_all_topics",
                       relay_command("/bench/relay_all_topics", executor, all_topics=True),
                       topics=4)
    others = [Target(client, f"node_{other}", "node", f"/bench/node_{other}",
                     node_command(f"/bench/node_{other}", other)),
              Target(client, f"relay_{other}", "relay", f"/bench/relay_{other}",
                     relay_command(f"/bench/relay_{other}", other))] if compare_executors else []
    targets = [node, relay, relay_all, *others]
    results = {"domain_id": domain_id, "node_executor": executor, "relay_executor": executor,
               "client": "rclpy node, EventsExecutor, RELIABLE KEEP_LAST 100",
               "node_qos": {"commands": f"RELIABLE {COMMAND_QOS.history.name} "
                                        f"{COMMAND_QOS.depth}",
                            "predictions": f"RELIABLE {PREDICTION_QOS.history.name} "
                                           f"{PREDICTION_QOS.depth}"}}
    try:
        runs = {"relay": [], "node": []}
        for _ in range(startups):
            for target in (relay, node):
                runs[target.name].append(measure_startup(client, target))
        if startups:
            results["startup"] = {name: {
                "runs": r, "median_first_prediction_s": _median(r, "first_prediction_s"),
                "median_discovered_s": _median(r, "discovered_s"),
                "median_after_discovery_ms": _median(r, "first_prediction_after_discovery_ms"),
                "first_command_answered": sum(x["answered_command"] == 0 for x in r)}
                for name, r in runs.items()}
        main = [node, relay, relay_all]
        _start_all(client, main, domain_id)
        results["latency"] = measure_latency(client, main, pings)
        if throughput_s > 0:
            results["throughput"] = {t.name: measure_throughput(
                client, t, seconds=throughput_s if t is not relay_all else throughput_s / 2)
                for t in main}
        if others:
            _start_all(client, others, domain_id)
            results["latency_executor_round"] = measure_latency(client, [node, relay, *others],
                                                                max(pings // 3, 100))
            if throughput_s > 0:
                results["throughput"].update({t.name: measure_throughput(
                    client, t, seconds=throughput_s / 2) for t in others})
        results["memory_kib"] = {t.name: t.process.memory_kib() for t in targets
                                 if t.process is not None}
    finally:
        results["exit_status"] = {t.name: t.process.stop() for t in targets
                                  if t.process is not None}
        client.close()
    lat = results["latency"]
    ratios = {"latency_median_vs_relay": lat["node"]["median_us"] / lat["relay"]["median_us"],
              "latency_p99_vs_relay": lat["node"]["p99_us"] / lat["relay"]["p99_us"],
              "latency_median_vs_relay_all_topics": (lat["node"]["median_us"]
                                                     / lat["relay_all_topics"]["median_us"]),
              "latency_p99_vs_relay_all_topics": (lat["node"]["p99_us"]
                                                  / lat["relay_all_topics"]["p99_us"]),
              "peak_memory_vs_relay": (results["memory_kib"]["node"]["VmHWM"]
                                       / results["memory_kib"]["relay"]["VmHWM"])}
    if startups:
        ratios["startup_vs_relay"] = (results["startup"]["node"]["median_first_prediction_s"]
                                      / results["startup"]["relay"]["median_first_prediction_s"])
    if throughput_s > 0:
        tp = results["throughput"]
        ratios["cpu_at_1khz_vs_relay"] = (tp["node"]["cpu_percent_of_one_core"]
                                          / tp["relay"]["cpu_percent_of_one_core"])
        ratios["cpu_at_1khz_vs_relay_all_topics"] = (
            tp["node"]["cpu_percent_of_one_core"]
            / tp["relay_all_topics"]["cpu_percent_of_one_core"])
    if others:
        round_ = results["latency_executor_round"]
        results["executor_comparison"] = comparison = {"main_uses": executor, "other": other}
        for kind in ("node", "relay"):
            comparison[f"{kind}_latency_median_other_vs_main"] = (
                round_[f"{kind}_{other}"]["median_us"] / round_[kind]["median_us"])
            if throughput_s > 0:
                tp = results["throughput"]
                comparison[f"{kind}_cpu_at_1khz_other_vs_main"] = (
                    tp[f"{kind}_{other}"]["cpu_percent_of_one_core"]
                    / tp[kind]["cpu_percent_of_one_core"])
    results["ratios"] = ratios
    results["targets"] = {"latency_median_vs_relay_max": 1.3, "latency_p99_vs_relay_max": 1.5,
                          "lost_at_1khz": 0}
    met = {"latency_median": ratios["latency_median_vs_relay"] <= 1.3,
           "latency_p99": ratios["latency_p99_vs_relay"] <= 1.5}
    if throughput_s > 0:
        met["zero_lost_at_1khz"] = results["throughput"]["node"]["lost_any_topic"] == 0
    results["met"] = met
    return results
