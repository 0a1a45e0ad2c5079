"""The raw accelerometer stream over DDS: what one sample costs, and how fast the sim sends them.

* Demodulation: the client streams ``sensor/bowl_imu`` (sensor_msgs/Imu, one message a
  sample, stamped on the wall clock, a 50 Hz tone) at ``--rate`` (2000/s) for ``--seconds``,
  with ``drive/sync`` at 50 Hz, to ``feeder_accelerometer_node``. Figures: the node's CPU per
  sample (utime + stime from /proc over the stream, divided by the samples its diagnostics
  count as received), the samples a core could take at that cost, and the samples lost
  (sent - received). Baseline in the same run with the same client: ``bench/relay_node.py``
  (std_msgs/Float64 in, AccelStamped out, nothing computed) taking Float64 at the same rate:
  the least an rclpy node can do per message.
* The sim's raw output: ``feeder_sim_node`` with ``publish_raw`` (2000 samples a feeder
  second) at a real-time factor the machine cannot reach (``--sim-rtf``, default 20: 40 000
  samples/s asked), the accelerometer node consuming, no lockstep. Figures: the feeder time
  per wall second it reached (the stamps of its simulation/drive), so the raw samples it published per second, its CPU
  per raw sample; baseline in the same run: the same sim without ``publish_raw`` at the same
  factor (its CPU per tick: the simulation itself), and the client's own rclpy publish of an
  Imu (the floor of one sample's publishing).

    python bench/raw_stream_bench.py [--rate 2000] [--seconds 5] [--sim-rtf 20] [--json]

Absolute figures depend on the machine's load (recorded as the load average); the ratios are
the figures to quote.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
for path in (str(BENCH), str(ROOT)):
    if path not in sys.path:
        sys.path.append(path)

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import Float64, Header  # noqa: E402

from bench import ros_bench  # noqa: E402
from bench.ros_bench import Process, private_domain_id, relay_command  # noqa: E402

from feeder_model.files.config_files import resolve_config  # noqa: E402

QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)
DRIVE_HZ = 50.0
SIM_NAMESPACES = {True: "/bench/sim_raw", False: "/bench/sim_no_raw"}


def script(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


class Client(ros_bench.Client):
    """The benchmark's client node (bench/ros_bench.py's), listening to the diagnostics and
    the sims' feeder time."""

    def __init__(self, domain_id: int):
        super().__init__(domain_id)
        self.diagnostics = {}
        self.feeder_s = {}   # namespace -> the newest stamp of its simulation/drive (s)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, QOS)
        for ns in SIM_NAMESPACES.values():
            # depth 1: the newest stamp, never a backlog (a fast sim sends hundreds a second)
            self.node.create_subscription(Vector3Stamped, f"{ns}/simulation/drive",
                                          lambda msg, ns=ns: self._on_drive(ns, msg), 1)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    def _on_drive(self, ns, msg) -> None:
        """simulation/drive, stamped with the sim's feeder time."""
        self.feeder_s[ns] = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def stream(client: Client, publisher, message_for, rate: float, seconds: float,
           on_sample=None) -> int:
    """Publish ``message_for(k, t)`` at ``rate`` per second for ``seconds`` (wall); the count."""
    start = time.monotonic()
    k = 0
    while True:
        now = time.monotonic() - start
        if now >= seconds:
            return k
        due = int(now * rate)
        while k < due:
            publisher.publish(message_for(k, k / rate))
            if on_sample is not None:
                on_sample(k)
            k += 1
        client.executor.spin_once(timeout_sec=0.0005)


def bench_demodulation(client: Client, domain_id: int, rate: float, seconds: float) -> dict:
    """CPU per sample of feeder_accelerometer_node vs per message of the Float64 relay."""
    ns_accel, ns_relay = "/bench/accel", "/bench/relay"
    accel = Process([script("feeder_accelerometer_node"), "--ros-args", "-r",
                     f"__ns:={ns_accel}", "-p", f"initial_frequency:={DRIVE_HZ}",
                     "-p", f"nominal_rate:={rate}"], domain_id)
    relay = Process(relay_command(ns_relay, "events"), domain_id)
    node = client.node
    imu_pub = node.create_publisher(Imu, f"{ns_accel}/sensor/bowl_imu", QOS)
    sync_pub = node.create_publisher(Header, f"{ns_accel}/drive/sync", QOS)
    f64_pub = node.create_publisher(Float64, f"{ns_relay}/drive/frequency", QOS)
    results = {}
    try:
        assert client.spin_until(lambda: imu_pub.get_subscription_count() > 0
                                 and f64_pub.get_subscription_count() > 0, 60.0), \
            "the accelerometer node or the relay never subscribed"
        imu, header, f64 = Imu(), Header(), Float64()
        t0 = time.time()
        per_sync = max(1, int(round(rate / DRIVE_HZ)))

        def imu_for(k, t):
            stamp = t0 + t
            ns = int(stamp * 1e9)
            imu.header.stamp.sec, imu.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            imu.linear_acceleration.z = 10.0 * math.cos(2.0 * math.pi * DRIVE_HZ * t - 1.0)
            return imu

        def sync_for(k):
            if k % per_sync == 0:
                header.stamp = imu.header.stamp
                sync_pub.publish(header)

        def f64_for(k, t):
            f64.data = 50.0 + 1e-6 * k
            return f64

        for name, proc, publisher, message_for, on_sample in (
                ("accelerometer", accel, imu_pub, imu_for, sync_for),
                ("relay", relay, f64_pub, f64_for, None)):
            cpu0, wall0 = proc.cpu_seconds(), time.monotonic()
            sent = stream(client, publisher, message_for, rate, seconds, on_sample)
            client.spin_for(0.5)   # the queue drains
            cpu = proc.cpu_seconds() - cpu0
            results[name] = {"sent": sent, "cpu_s": cpu, "wall_s": time.monotonic() - wall0}
        client.spin_for(1.5)   # a diagnostic after the stream
        values = next((v for k, v in client.diagnostics.items()
                       if k.startswith(ns_accel)), {})
        received = int(values.get("samples_received", "0"))
        a, r = results["accelerometer"], results["relay"]
        a["received"] = received
        a["lost"] = a["sent"] - received
        a["cpu_us_per_sample"] = 1e6 * a["cpu_s"] / max(received, 1)
        a["samples_per_core_s"] = 1e6 / a["cpu_us_per_sample"]
        r["cpu_us_per_message"] = 1e6 * r["cpu_s"] / r["sent"]
        results["ratio_accelerometer_to_relay"] = (a["cpu_us_per_sample"]
                                                   / r["cpu_us_per_message"])
        results["rate_hz"] = rate
    finally:
        accel.stop()
        relay.stop()
    return results


def bench_sim_publishing(client: Client, domain_id: int, rtf: float, seconds: float) -> dict:
    """Raw samples per second the sim sends and its CPU per sample, vs the same sim without
    the raw stream and the client's plain Imu publish."""
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for raw in (True, False):
            ns = SIM_NAMESPACES[raw]   # its own simulation/drive
            sim_file = Path(tmp) / f"sim_{raw}.yaml"
            sim_file.write_text(
                "/**/feeder_sim_node:\n  ros__parameters:\n"
                f"    real_time_factor: {rtf}\n    publish_clock: true\n"
                f"    publish_raw: {str(raw).lower()}\n    raw_rate: 2000.0\n"
                "    initial_frequency: 50.0\n")
            procs = [Process([script("feeder_accelerometer_node"), "--ros-args", "-r",
                              f"__ns:={ns}", "-p", "use_sim_time:=true"], domain_id)]
            sim = Process([script("feeder_sim_node"), "--ros-args", "-r", f"__ns:={ns}",
                           "--params-file", str(resolve_config("bfv")), "--params-file",
                           str(sim_file)], domain_id)
            procs.append(sim)
            try:
                def feeder():
                    return client.feeder_s.get(ns, 0.0)
                assert client.spin_until(lambda: feeder() > 0.5, 60.0), "no feeder time"
                cpu0, clock0, wall0 = sim.cpu_seconds(), feeder(), time.monotonic()
                client.spin_for(seconds)
                cpu = sim.cpu_seconds() - cpu0
                feeder_s = feeder() - clock0
                assert feeder_s > 0.0, f"{ns}: feeder time did not advance"
                wall = time.monotonic() - wall0
            finally:
                for proc in procs:
                    proc.stop()
            key = "raw" if raw else "no_raw"
            results[key] = {"feeder_s_per_wall_s": feeder_s / wall, "cpu_s": cpu,
                            "cpu_us_per_tick": 1e6 * cpu / (100.0 * feeder_s)}
            if raw:
                samples = 2000.0 * feeder_s
                results[key]["raw_samples_per_s"] = samples / wall
                results[key]["cpu_us_per_sample"] = 1e6 * cpu / samples
    # the floor: the client's own publish of one Imu (no subscriber), in this process
    publisher = client.node.create_publisher(Imu, "/bench/floor/imu", QOS)
    imu = Imu()
    n = 20000
    cpu0 = time.process_time()
    for _ in range(n):
        publisher.publish(imu)
    floor = 1e6 * (time.process_time() - cpu0) / n
    raw, no_raw = results["raw"], results["no_raw"]
    extra = (raw["cpu_us_per_tick"] - no_raw["cpu_us_per_tick"]) / 20.0
    results["imu_publish_floor_us"] = floor
    results["raw_cost_us_per_sample"] = extra
    results["ratio_raw_cost_to_publish_floor"] = extra / floor
    results["asked_rtf"] = rtf
    return results


def bench_raw_stream(rate: float = 2000.0, seconds: float = 5.0,
                     sim_rtf: float = 20.0) -> dict:
    """Both parts (see the module docstring) on a private ROS domain: the figures as a dict."""
    domain_id = private_domain_id()
    client = Client(domain_id)
    try:
        return {"load_average": os.getloadavg()[0],
                "demodulation": bench_demodulation(client, domain_id, rate, seconds),
                "sim": bench_sim_publishing(client, domain_id, sim_rtf, seconds)}
    finally:
        client.close()


def summary(results: dict) -> str:
    """The figures in two lines."""
    d, s = results["demodulation"], results["sim"]
    a, r = d["accelerometer"], d["relay"]
    return (f"raw stream: accelerometer node {a['cpu_us_per_sample']:.1f} us CPU per sample at "
            f"{d['rate_hz']:g}/s ({a['samples_per_core_s']:.0f} samples/s a core), "
            f"{a['lost']} of {a['sent']} lost; relay {r['cpu_us_per_message']:.1f} us per "
            f"Float64: ratio {d['ratio_accelerometer_to_relay']:.2f}\n"
            f"raw stream: sim asked {s['asked_rtf']:g} x real time: with publish_raw "
            f"{s['raw']['feeder_s_per_wall_s']:.2f} x ({s['raw']['raw_samples_per_s']:.0f} raw "
            f"samples/s, {s['raw']['cpu_us_per_tick']:.0f} us CPU a tick), without "
            f"{s['no_raw']['feeder_s_per_wall_s']:.2f} x ({s['no_raw']['cpu_us_per_tick']:.0f} "
            f"us a tick); raw cost {s['raw_cost_us_per_sample']:.1f} us a sample = "
            f"{s['ratio_raw_cost_to_publish_floor']:.2f} x a plain Imu publish "
            f"({s['imu_publish_floor_us']:.1f} us); load average {results['load_average']:.1f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=2000.0)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--sim-rtf", type=float, default=20.0)
    parser.add_argument("--json", action="store_true")
    options = parser.parse_args(argv)
    results = bench_raw_stream(options.rate, options.seconds, options.sim_rtf)
    print(json.dumps(results, indent=2) if options.json else summary(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
