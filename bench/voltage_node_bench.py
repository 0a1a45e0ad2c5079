"""The prediction node's answer to a ``drive/voltage`` command over DDS (issue 18's 25 ms).

    .venv/bin/python bench/voltage_node_bench.py [--commands N] [--quick]

``feeder_model_node`` (the BFV preset) in its own process on a private domain, loopback
only; a client (bench/ros_bench.py's: rclpy, EventsExecutor) sends ping-pong commands, one in
flight, alternating ``drive/amplitude`` (N: the linear prediction, the baseline) and
``drive/voltage`` (V: the coupled coil steady state, then the prediction) at 50 Hz, each a new
value so that each is computed afresh, and times the command's publication to the
``prediction/bowl_acceleration`` that answers it (matched by value: the client's own
``predict`` of the command, to 1e-9; for a voltage the prediction at the steady state's
equivalent force). Printed: the median, p90 and max of each, and the voltage's median over
the amplitude's (the same machine load at every moment: they alternate). The node's
``drive/voltage`` cost without DDS is ``bench/electromagnet_bench.py``'s
``service_voltage_command``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))
if str(BENCH.parent) not in sys.path:
    sys.path.append(str(BENCH.parent))

from ros_bench import Client, Process, _stats_us, node_command, private_domain_id  # noqa: E402

import feeder_model  # noqa: E402

FREQUENCY_HZ = 50.0
NAMESPACE = "/bench/voltage"


def expected_answers(commands: int):
    """``[(kind, value, bowl vertical acceleration)]``, alternating amplitude and voltage."""
    model = feeder_model.load("bfv")
    plan = []
    for i in range(commands):
        force = 100.0 + 0.01 * i
        plan.append(("amplitude", force, model.predict(FREQUENCY_HZ, force).acceleration[3]))
        voltage = 200.0 + 0.01 * i
        steady = model.supply_steady_state(FREQUENCY_HZ, voltage)
        answer = model.predict(steady.vibration_frequency_hz,
                               steady.equivalent_magnet_force_n).acceleration[3]
        plan.append(("voltage", voltage, answer))
    return plan


def bench_voltage_node(commands: int = 60, warmup: int = 5, timeout_s: float = 2.0) -> dict:
    """Latency of the node's answers (see the module docstring), in microseconds."""
    from geometry_msgs.msg import AccelStamped
    from std_msgs.msg import Float64
    from ros_bench import CLIENT_QOS
    plan = expected_answers(commands + warmup)
    domain = private_domain_id()
    client = Client(domain)
    node = client.node
    pubs = {kind: node.create_publisher(Float64, f"{NAMESPACE}/drive/{kind}", CLIENT_QOS)
            for kind in ("frequency", "amplitude", "voltage")}
    state = {"step": -1, "t0": 0, "waiting": False}
    samples = {"amplitude": [], "voltage": []}
    stray = {"amplitude": 0, "voltage": 0}

    def on_bowl(msg):
        t = time.perf_counter_ns()
        if not state["waiting"]:
            return
        kind, _, answer = plan[state["step"]]
        if abs(msg.accel.linear.z - answer) <= 1e-9 * abs(answer):
            if state["step"] >= 2 * warmup:
                samples[kind].append(t - state["t0"])
            state["waiting"] = False
        else:
            stray[kind] += 1

    sub = node.create_subscription(AccelStamped, f"{NAMESPACE}/prediction/bowl_acceleration",
                                   on_bowl, CLIENT_QOS)
    process = Process(node_command(NAMESPACE), domain)
    try:
        assert client.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values())
                                 and sub.get_publisher_count(), 60.0), "node not discovered"
        pubs["frequency"].publish(Float64(data=FREQUENCY_HZ))
        client.spin_for(0.5)   # the frequency applied before the first timed command
        for step, (kind, value, _) in enumerate(plan):
            state.update(step=step, waiting=True, t0=time.perf_counter_ns())
            pubs[kind].publish(Float64(data=value))
            client.spin_until(lambda: not state["waiting"], timeout_s)
            state["waiting"] = False
    finally:
        process.stop()
        client.close()
    result = {kind: dict(_stats_us(values), stray=stray[kind])
              for kind, values in samples.items()}
    if result["amplitude"].get("samples") and result["voltage"].get("samples"):
        result["voltage_over_amplitude"] = (result["voltage"]["median_us"]
                                            / result["amplitude"]["median_us"])
    return result


def summary(result: dict) -> str:
    """One line: the drive/voltage answer against the drive/amplitude one."""
    a, v = result["amplitude"], result["voltage"]
    if not (a.get("samples") and v.get("samples")):
        return "drive/voltage answer: no samples"
    return (f"drive/voltage answer: median {v['median_us'] / 1e3:.2f} ms (p90 "
            f"{v['p90_us'] / 1e3:.2f}, max {v['max_us'] / 1e3:.2f}) over {v['samples']} "
            f"commands; drive/amplitude {a['median_us'] / 1e3:.2f} ms; ratio "
            f"{result['voltage_over_amplitude']:.2f} (target 25 ms median)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=60,
                        help="timed commands of each kind (default 60)")
    parser.add_argument("--quick", action="store_true", help="5 of each: a check that it runs")
    args = parser.parse_args(argv)
    result = bench_voltage_node(5 if args.quick else args.commands)
    print(json.dumps(result, indent=2))
    print(summary(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
