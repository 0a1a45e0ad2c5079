"""A line of feeders in one process (``feeder_line``) against one ``feeder_model_node`` per
feeder, over DDS on loopback, on this machine.

* Memory: resident memory (VmRSS, once every feeder is discovered) of a line process with
  1, 10, 25 and 50 feeders; the memory per added feeder is the slope of a least-squares line
  through them, against the resident memory of one feeder_model_node process.
* Load: 50 feeders in one process, 100 Hz of commands each (5 000 commands/s in total) for
  ``seconds``; every bowl-acceleration prediction is matched to its command by value (the
  core's ``model.predict`` of the commanded frequency to 1e-12), so lost = sent - matched per
  feeder; latency of each prediction under that load; the line's CPU from /proc.
* Latency: ping-pong (one command in flight, ``ros_bench.measure_latency``) alternating between
  one feeder_model_node process and three feeders of an idle 50-feeder line.

Usage: ``python -m bench.line_bench [--seconds 10] [--pings 1000] [--out results.json]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))

from geometry_msgs.msg import AccelStamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

import feeder_model  # noqa: E402
from bench import ros_bench as rb  # noqa: E402
from bench.ros_bench import Client, Process, Target, _stats_us  # noqa: E402
from feeder_model.files.config_files import resolve_config  # noqa: E402

MIB = 1024.0


def line_file(directory: Path, count: int) -> Path:
    """A params file with ``count`` BFV feeders ``/bench_line/feeder_NN``."""
    lines = resolve_config("bfv").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if "ros__parameters" in line)
    body = [line for line in lines[start + 1:] if line.strip() and not line.strip().startswith("#")]
    text = []
    for i in range(count):
        text += [f"/bench_line/feeder_{i:02d}/feeder_model_node:", "  ros__parameters:", *body]
    path = directory / f"line{count}.yaml"
    path.write_text("\n".join(text) + "\n")
    return path


def line_command(path: Path):
    return [str(Path(sys.executable).with_name("feeder_line")), "--ros-args", "--params-file",
            str(path)]


class Feeders:
    """The client's publisher and bowl-acceleration subscription for each line feeder."""

    def __init__(self, client: Client, count: int):
        self.client = client
        node = client.node
        self.namespaces = [f"/bench_line/feeder_{i:02d}" for i in range(count)]
        self.publishers = [node.create_publisher(Float64, f"{ns}/drive/frequency", rb.CLIENT_QOS)
                           for ns in self.namespaces]
        self.on_bowl = [None] * count
        self.subscriptions = [node.create_subscription(
            AccelStamped, f"{ns}/prediction/bowl_acceleration", self._callback(i), rb.CLIENT_QOS)
            for i, ns in enumerate(self.namespaces)]

    def _callback(self, i):
        def callback(msg):
            if self.on_bowl[i] is not None:
                self.on_bowl[i](msg, time.perf_counter_ns())
        return callback

    def discovered(self, count: int) -> bool:
        return all(self.publishers[i].get_subscription_count() >= 1
                   and self.subscriptions[i].get_publisher_count() >= 1 for i in range(count))


def measure_memory(client: Client, feeders: Feeders, directory: Path, domain_id: int,
                   counts=(1, 10, 25, 50)) -> dict:
    """VmRSS of a line of each size once discovered (+1 s settling), and of one node."""
    rows = []
    for count in counts:
        process = Process(line_command(line_file(directory, count)), domain_id)
        try:
            if not client.spin_until(lambda: feeders.discovered(count), 120.0):
                raise RuntimeError(f"line of {count} not discovered:\n{process.output()}")
            started = time.perf_counter() - process.started
            client.spin_for(1.0)
            rows.append({"feeders": count, "discovered_s": started, **process.memory_kib()})
        finally:
            status = process.stop()
        rows[-1]["exit_status"] = status
    single = Target(client, "single", "node", "/bench/single", rb.node_command("/bench/single"))
    process = single.start(domain_id)
    try:
        if not client.spin_until(single.discovered, 60.0):
            raise RuntimeError(f"single node not discovered:\n{process.output()}")
        client.spin_for(1.0)
        single_kib = process.memory_kib()
    finally:
        process.stop()
    n = np.array([r["feeders"] for r in rows], dtype=float)
    rss = np.array([r["VmRSS"] for r in rows], dtype=float)
    slope, intercept = np.polyfit(n, rss, 1)
    return {"lines": rows, "single_node_kib": single_kib,
            "per_added_feeder_mib": float(slope / MIB),
            "line_base_mib": float(intercept / MIB),
            "single_node_rss_mib": single_kib["VmRSS"] / MIB,
            "fifty_processes_mib": 50 * single_kib["VmRSS"] / MIB,
            "fifty_in_one_process_mib": float(rss[-1] / MIB)}


def measure_load(client: Client, feeders: Feeders, process: Process, rate_hz: float = 100.0,
                 seconds: float = 10.0, offset_hz: float = 0.0) -> dict:
    """``rate_hz`` commands to every feeder for ``seconds``; every prediction matched."""
    count = len(feeders.namespaces)
    total = int(rate_hz * seconds)
    model = feeder_model.load("bfv")
    frequencies = [40.0 + offset_hz + 0.005 * i for i in range(total)]
    values = np.array([model.predict(f).acceleration[3] for f in frequencies])
    order = np.argsort(values)
    sorted_values = values[order]
    sent_ns = np.zeros((count, total), dtype=np.int64)
    received = np.zeros(count, dtype=int)
    stray = np.zeros(count, dtype=int)
    latencies = []

    def on_bowl_for(i):
        def on_bowl(msg, t):
            z = msg.accel.linear.z
            k = int(np.searchsorted(sorted_values, z))
            for j in (k - 1, k):
                if 0 <= j < total and abs(sorted_values[j] - z) <= 1e-12 * abs(z):
                    index = order[j]
                    if sent_ns[i, index]:
                        received[i] += 1
                        latencies.append(t - sent_ns[i, index])
                        return
            stray[i] += 1
        return on_bowl

    for i in range(count):
        feeders.on_bowl[i] = on_bowl_for(i)
    state = {"next": 0}
    msg = Float64()

    def tick():
        i = state["next"]
        if i >= total:
            return
        msg.data = frequencies[i]
        for f, publisher in enumerate(feeders.publishers):
            sent_ns[f, i] = time.perf_counter_ns()
            publisher.publish(msg)
        state["next"] = i + 1

    cpu0, t0 = process.cpu_seconds(), time.perf_counter()
    timer = client.node.create_timer(1.0 / rate_hz, tick)
    try:
        client.spin_until(lambda: state["next"] >= total, seconds * 3 + 30)
        elapsed = time.perf_counter() - t0
        client.spin_until(lambda: int(received.sum()) >= count * total, 15.0)
    finally:
        client.node.destroy_timer(timer)
        for i in range(count):
            feeders.on_bowl[i] = None
    cpu = process.cpu_seconds() - cpu0
    lost = count * total - int(received.sum())
    return {"feeders": count, "rate_per_feeder_hz": rate_hz,
            "commands_sent": count * state["next"], "commands_per_s": count * state["next"]
            / elapsed, "predictions_matched": int(received.sum()), "lost": lost,
            "lost_per_feeder_max": int((total - received).max()), "stray": int(stray.sum()),
            "line_cpu_percent_of_one_core": 100.0 * cpu / elapsed,
            "latency_under_load": _stats_us(latencies)}


def bench_line(seconds: float = 10.0, pings: int = 1000, domain_id=None,
               rates=(20.0, 50.0, 100.0)) -> dict:
    domain_id = rb.private_domain_id() if domain_id is None else domain_id
    client = Client(domain_id)
    feeders = Feeders(client, 50)
    results = {"domain_id": domain_id, "executor": rb.node_executor_kind()}
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        try:
            results["memory"] = measure_memory(client, feeders, directory, domain_id)
            line = Process(line_command(line_file(directory, 50)), domain_id)
            single = Target(client, "single_process", "node", "/bench/single",
                            rb.node_command("/bench/single"))
            in_line = [Target(client, f"line_feeder_{i:02d}", "node", f"/bench_line/feeder_{i:02d}",
                              None) for i in (0, 25, 49)]
            try:
                single.start(domain_id)
                if not client.spin_until(lambda: feeders.discovered(50) and single.discovered()
                                         and all(t.discovered() for t in in_line), 120.0):
                    raise RuntimeError("line or single node not discovered:\n" + line.output())
                client.spin_for(0.5)
                results["latency"] = rb.measure_latency(client, [single, *in_line], pings)
                results["load_sweep"] = []
                for k, rate in enumerate(rates):
                    results["load_sweep"].append(measure_load(
                        client, feeders, line, rate_hz=rate, seconds=seconds,
                        offset_hz=0.0011 * k))
                    client.spin_for(3.0)  # drain: no late prediction counts in the next rate
                results["load"] = next(r for r in results["load_sweep"]
                                       if r["rate_per_feeder_hz"] == 100.0)
                results["line_memory_after_load_kib"] = line.memory_kib()
            finally:
                results["exit_status"] = {"line": line.stop(), "single": single.process.stop()}
        finally:
            client.close()
    lat = results["latency"]
    line_median = float(np.median([lat[t.name]["median_us"] for t in in_line]))
    line_p99 = float(np.median([lat[t.name]["p99_us"] for t in in_line]))
    results["ratios"] = {
        "latency_median_line_vs_single": line_median / lat["single_process"]["median_us"],
        "latency_p99_line_vs_single": line_p99 / lat["single_process"]["p99_us"]}
    memory = results["memory"]
    results["met"] = {"zero_lost_at_5000_per_s": results["load"]["lost"] == 0,
                      "under_5_mib_per_added_feeder": memory["per_added_feeder_mib"] < 5.0}
    return results


def summary(results: dict) -> str:
    m, load, r = results["memory"], results["load"], results["ratios"]
    lat = results["latency"]
    u = load["latency_under_load"]
    return "\n".join([
        f"memory: {m['per_added_feeder_mib']:.2f} MiB per added feeder (line base "
        f"{m['line_base_mib']:.1f} MiB); one feeder_model_node process "
        f"{m['single_node_rss_mib']:.1f} MiB; 50 feeders: {m['fifty_in_one_process_mib']:.0f} MiB "
        f"in one process vs {m['fifty_processes_mib']:.0f} MiB as 50 processes",
        "  " + ", ".join(f"{row['feeders']} feeders {row['VmRSS'] / MIB:.1f} MiB "
                         f"(discovered in {row['discovered_s']:.1f} s)" for row in m["lines"]),
        f"load: {load['feeders']} feeders x {load['rate_per_feeder_hz']:g} Hz = "
        f"{load['commands_per_s']:.0f} commands/s sent, {load['predictions_matched']} of "
        f"{load['commands_sent']} predictions matched, lost {load['lost']}, stray "
        f"{load['stray']}; line CPU {load['line_cpu_percent_of_one_core']:.0f} % of one core; "
        f"latency under load median {u['median_us']:.0f} us, p99 {u['p99_us']:.0f} us",
        "ping-pong latency (idle line of 50): single process median "
        f"{lat['single_process']['median_us']:.0f} us p99 {lat['single_process']['p99_us']:.0f}"
        " us; line feeders " + ", ".join(
            f"{k} {v['median_us']:.0f}/{v['p99_us']:.0f} us" for k, v in lat.items()
            if k.startswith("line")) + f"; ratio median {r['latency_median_line_vs_single']:.2f}"
        f", p99 {r['latency_p99_line_vs_single']:.2f}",
        "sweep (50 feeders, one process): " + "; ".join(
            f"{x['rate_per_feeder_hz']:g} Hz each ({x['commands_per_s']:.0f}/s): lost {x['lost']}, "
            f"median {x['latency_under_load']['median_us']:.0f} us, p99 "
            f"{x['latency_under_load']['p99_us']:.0f} us, CPU "
            f"{x['line_cpu_percent_of_one_core']:.0f} %" for x in results["load_sweep"]),
        f"met: {results['met']}"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--pings", type=int, default=1000)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    results = bench_line(args.seconds, args.pings)
    print(summary(results))
    if args.out:
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
