"""``feeder_model_demo``: a small ROS client that sweeps a running node's drive through resonance.

It waits for ``prediction/natural_frequencies`` (latched), then publishes ``drive/frequency``
steps and prints, for each, what the node publishes as a line integrator would watch it: the
bowl acceleration (``prediction/bowl_acceleration``), the floor forces
(``prediction/floor_force``), the parts' feed rate (``prediction/feed_rate``, parts/min), the
conveying regime (the ``conveying_regime`` value of the node's diagnostic status) and the
diagnostic level::

    feeder_model_node --ros-args --params-file config/bfv.yaml &
    feeder_model_demo --start 40 --stop 60 --step 1

The demo computes nothing: every number it prints is one the node published for that drive. A
feeder without a track (no conveying) prints ``-`` for the feed rate and the regime.
"""

from __future__ import annotations

import argparse
import select
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from std_msgs.msg import Float64, Float64MultiArray

from feeder_model.core.constants import STANDARD_GRAVITY
from feeder_model.ros.interface import LATCHED_QOS, shutdown

LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
NODE_NAME = "feeder_model_node"
#: Seconds a step waits for the conveying of its drive (the node's diagnostics come at 1 Hz).
CONVEYING_WAIT_S = 3.0
HEADER = (f"{'drive Hz':>8}  {'bowl z m/s^2':>12}  {'bowl z g':>8}  {'bowl tan m/s^2':>14}  "
          f"{'floor Fz N':>10}  {'floor Ft N':>10}  {'feed parts/min':>14}  {'regime':>8}  "
          "diagnostics")


def status_name(namespace: str, node_name: str = NODE_NAME) -> str:
    """The name of the DiagnosticStatus the node publishes: ``"<fully qualified name>: feeder
    model"`` (``/line1/feeder_model_node: feeder model``)."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{node_name}: feeder model"


def find_status(statuses, name: str):
    """The status called ``name`` in a DiagnosticArray's ``status`` list, or None: other
    feeders (and other nodes) publish on the same /diagnostics topic."""
    for status in statuses:
        if status.name == name:
            return status
    return None


def status_values(status) -> dict:
    """The key/values of a DiagnosticStatus as a dict of strings."""
    return {item.key: item.value for item in status.values}


def describes_drive(values: dict, frequency_hz: float) -> bool:
    """Whether a status's key/values are those of the drive at ``frequency_hz`` (the node
    prints ``drive_frequency_hz`` to 6 significant digits)."""
    try:
        published = float(values["drive_frequency_hz"])
    except (KeyError, ValueError):
        return False
    return abs(published - frequency_hz) <= 1e-5 * max(abs(frequency_hz), 1.0)


def same_feed_rate(topic_value: float, status_value: str) -> bool:
    """Whether ``prediction/feed_rate`` and the status's ``feed_rate_parts_per_min`` (6
    significant digits) are the same number: the topic message belongs to that status."""
    try:
        printed = float(status_value)
    except ValueError:
        return False
    return abs(topic_value - printed) <= 1e-5 * max(abs(printed), 1e-9) or topic_value == printed


def level_name(level) -> str:
    """Name of a DiagnosticStatus level (a byte in rclpy)."""
    value = level[0] if isinstance(level, (bytes, bytearray)) else int(level)
    return LEVELS.get(value, str(value))


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="feeder_model_demo", description=__doc__.split("\n")[0])
    parser.add_argument("--namespace", default="", help="namespace of the node, e.g. /line1")
    parser.add_argument("--start", type=float, default=40.0, help="first drive frequency (Hz)")
    parser.add_argument("--stop", type=float, default=60.0, help="last drive frequency (Hz)")
    parser.add_argument("--step", type=float, default=1.0, help="frequency step (Hz)")
    parser.add_argument("--amplitude", type=float, default=None,
                        help="magnet force amplitude to command (N); default: the node's")
    parser.add_argument("--timeout", type=float, default=30.0, help="wait for the node (s)")
    parser.add_argument("--wait-for-listeners", type=int, default=0, metavar="N",
                        help="before the sweep, wait until N other subscribers listen to the "
                             "node's /diagnostics and prediction/feed_rate (a recorder or a "
                             "test that must see every step), then one diagnostics period more")
    parser.add_argument("--wait-for-go", action="store_true",
                        help="before the sweep (after --wait-for-listeners), wait for a line on "
                             "standard input: a harness that must see every step sends it once "
                             "it hears the node itself (its own readers matched)")
    args = parser.parse_args(argv)
    if args.wait_for_listeners < 0:
        parser.error(f"--wait-for-listeners: {args.wait_for_listeners} is negative")
    return args


def _frequencies(start, stop, step):
    count = int(round((stop - start) / step)) + 1
    return [start + i * step for i in range(max(count, 1))]


def wait_for_listeners(node, ns, count, statuses, spin_until, timeout) -> bool:
    """Wait until ``count`` subscribers besides this demo's own are in the graph on
    ``/diagnostics`` and ``{ns}/prediction/feed_rate``, then until two more statuses of the
    node arrive: the graph shows a subscriber once this demo's participant has discovered it;
    the node's participant discovers it at the same time, and one diagnostics period (1 s)
    later its writers have matched the new readers too."""
    topics = ("/diagnostics", f"{ns}/prediction/feed_rate")
    if not spin_until(lambda: all(node.count_subscribers(t) >= count + 1 for t in topics),
                      timeout):
        return False
    statuses.clear()
    return spin_until(lambda: len(statuses) >= 2, timeout)


def line_ready(stream) -> bool:
    """Whether ``stream`` (standard input) has a line, or its end, to read now: ``select`` with
    no wait, so the demo keeps spinning its subscriptions while it waits for the go."""
    if stream.closed:
        return True
    readable, _, _ = select.select([stream], [], [], 0.0)
    if readable:
        stream.readline()  # the go line (or '' at end of input: a harness that went away)
        return True
    return False


def wait_before_sweep(args, node, ns, latest, statuses, frequency_pub, spin_until):
    """Wait for the node (its latched modes, a subscriber of the drive), then for the listeners
    (``--wait-for-listeners``) and the harness's go (``--wait-for-go``). Returns None, or the
    one-line reason the sweep cannot start."""
    if not spin_until(lambda: "modes" in latest and frequency_pub.get_subscription_count(),
                      args.timeout):
        return f"no feeder_model_node found in namespace '{ns or '/'}' within {args.timeout:g} s"
    if args.wait_for_listeners > 0 and not wait_for_listeners(
            node, ns, args.wait_for_listeners, statuses, spin_until, args.timeout):
        return (f"fewer than {args.wait_for_listeners} other listener(s) of /diagnostics and "
                f"{ns}/prediction/feed_rate within {args.timeout:g} s")
    went = []  # latched: spin_until asks its predicate once more after it held

    def go():
        if not went and line_ready(sys.stdin):
            went.append(True)
        return bool(went)

    if args.wait_for_go and not spin_until(go, args.timeout):
        return f"no go line on standard input within {args.timeout:g} s (--wait-for-go)"
    return None


def _sweep_step(frequency: float, conveys: bool, latest: dict, statuses: list,
                feed_rates: list, frequency_pub, spin_until) -> bool:
    """One drive frequency of the sweep: command it, wait for its prediction and its status
    (with the conveying, while the node has a track) and print its line. Returns whether the
    node still conveys (False once a drive's status came without its conveying)."""
    latest.pop("bowl", None)
    latest.pop("force", None)
    feed_rates.clear()
    statuses.clear()
    frequency_pub.publish(Float64(data=frequency))
    if not spin_until(lambda: "bowl" in latest and "force" in latest, 5.0):
        print(f"{frequency:8.2f}  (no prediction)")
        return conveys
    step = {}

    def conveying_out():
        """The status of this drive with its conveying, and the feed_rate message
        that carries the same number; or, without a track, this drive's status."""
        for status in statuses:
            values = status_values(status)
            if not describes_drive(values, frequency):
                continue
            step["status"] = status
            if "conveying_regime" not in values:
                if not conveys:
                    return True
                continue
            for rate in feed_rates:
                if same_feed_rate(rate, values["feed_rate_parts_per_min"]):
                    step["feed_rate"], step["regime"] = rate, values["conveying_regime"]
                    return True
        return False

    if not spin_until(conveying_out, CONVEYING_WAIT_S) and "status" in step:
        conveys = False  # this drive's status came, its conveying did not: no track
    bowl, force = latest["bowl"].accel, latest["force"].wrench
    status = step.get("status") or latest.get("diag")
    level = level_name(status.level) if status else ""
    in_g = bowl.linear.z / STANDARD_GRAVITY
    feed = f"{step['feed_rate']:14.1f}" if "feed_rate" in step else f"{'-':>14}"
    regime = step.get("regime", "-")
    print(f"{frequency:8.2f}  {bowl.linear.z:12.3f}  {in_g:8.3f}  "
          f"{bowl.linear.y:14.3f}  {force.force.z:10.2f}  {force.force.y:10.2f}  "
          f"{feed}  {regime:>8}  {level}")
    return conveys


def run(args) -> int:
    node = rclpy.create_node("feeder_model_demo")
    ns = args.namespace.rstrip("/")
    latest = {}
    node.create_subscription(AccelStamped, f"{ns}/prediction/bowl_acceleration",
                             lambda m: latest.__setitem__("bowl", m), 10)
    node.create_subscription(WrenchStamped, f"{ns}/prediction/floor_force",
                             lambda m: latest.__setitem__("force", m), 10)
    node.create_subscription(Float64MultiArray, f"{ns}/prediction/natural_frequencies",
                             lambda m: latest.__setitem__("modes", list(m.data)), LATCHED_QOS)
    feed_rates = []  # prediction/feed_rate values since the current step's command
    node.create_subscription(Float64, f"{ns}/prediction/feed_rate",
                             lambda m: feed_rates.append(m.data), 10)
    wanted = status_name(ns)
    statuses = []  # this node's statuses since the current step's command

    def on_diagnostics(message):
        status = find_status(message.status, wanted)
        if status is not None:
            latest["diag"] = status
            statuses.append(status)

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    frequency_pub = node.create_publisher(Float64, f"{ns}/drive/frequency", 10)
    amplitude_pub = node.create_publisher(Float64, f"{ns}/drive/amplitude", 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def spin_until(predicate, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            executor.spin_once(timeout_sec=0.02)
        return predicate()

    try:
        refusal = wait_before_sweep(args, node, ns, latest, statuses, frequency_pub, spin_until)
        if refusal:
            print(f"feeder_model_demo: error: {refusal}", file=sys.stderr)
            return 1
        print("natural frequencies [Hz]: " + ", ".join(f"{f:.2f}" for f in latest["modes"]))
        if args.amplitude is not None:
            amplitude_pub.publish(Float64(data=args.amplitude))
        print(HEADER)
        conveys = True  # until a step shows that the node has no track
        for frequency in _frequencies(args.start, args.stop, args.step):
            conveys = _sweep_step(frequency, conveys, latest, statuses, feed_rates,
                                  frequency_pub, spin_until)
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()


def main(argv=None) -> int:
    """Entry point of ``feeder_model_demo``."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    rclpy.init()
    try:
        return run(args)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        shutdown()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
