"""A bare relay node: ``drive/frequency`` (Float64) in, ``prediction/bowl_acceleration`` out.

The baseline of the node benchmarks: the least an rclpy node can do per command (copy the
value into a preallocated AccelStamped and publish it, nothing computed, no stamp), with the
same topics, QoS and executor as the feeder node. It imports nothing from feeder_model, so
that its start-up time and memory are those of rclpy alone. ``--all-topics`` also publishes
the node's three other prediction topics (preallocated messages, nothing computed): the floor
of the node's own publishing.

    python bench/relay_node.py [--executor events|single] [--command-depth N]
        [--command-history keep_all|keep_last] [--prediction-depth N] [--all-topics]
        --ros-args ...
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from geometry_msgs.msg import AccelStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, Float64MultiArray

HISTORY = {"keep_all": HistoryPolicy.KEEP_ALL, "keep_last": HistoryPolicy.KEEP_LAST}


class RelayNode(Node):
    """Float64 in, AccelStamped out (``accel.linear.z`` = the command), nothing computed.

    With ``all_topics``, also the node's three other prediction topics (base acceleration,
    floor force, response), each the same preallocated message every time: the relay that
    does the node's publishing and nothing else (a diagnostic baseline, not the headline one).
    """

    def __init__(self, command_qos: QoSProfile, prediction_qos: QoSProfile,
                 all_topics: bool = False):
        super().__init__("relay_node")
        self._msg = AccelStamped()
        self._publish = self.create_publisher(AccelStamped, "prediction/bowl_acceleration",
                                              prediction_qos).publish
        self._others = []
        if all_topics:
            response = Float64MultiArray()
            response.data = [0.0] * 8
            for msg_type, topic, msg in ((AccelStamped, "base_acceleration", AccelStamped()),
                                         (WrenchStamped, "floor_force", WrenchStamped()),
                                         (Float64MultiArray, "response", response)):
                publisher = self.create_publisher(msg_type, f"prediction/{topic}",
                                                  prediction_qos)
                self._others.append((publisher.publish, msg))
        self.create_subscription(Float64, "drive/frequency", self._on_command, command_qos)

    def _on_command(self, msg: Float64) -> None:
        self._msg.accel.linear.z = msg.data
        self._publish(self._msg)
        for publish, other in self._others:
            publish(other)


def make_executor(kind: str, context=None):
    """``events`` (rclpy.experimental.EventsExecutor) or ``single`` (SingleThreadedExecutor)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin(node, executor) -> None:
    """Spin until shutdown, in ``spin_once(timeout_sec=1.0)`` steps.

    Not ``rclpy.spin(node, executor=...)`` nor ``executor.spin()``: with rclpy 7.1.6's
    EventsExecutor both busy-wait while holding the GIL (no callbacks run, a core at 100 %,
    deaf to SIGINT); with a timeout it waits properly. The same loop serves both executors.
    """
    executor.add_node(node)
    try:
        while executor.context.ok():
            executor.spin_once(timeout_sec=1.0)
    finally:
        executor.remove_node(node)


def main(argv=None) -> int:
    argv = sys.argv if argv is None else argv
    ros_args = rclpy.utilities.remove_ros_args(argv)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--executor", choices=("events", "single"), default="single")
    parser.add_argument("--command-depth", type=int, default=100)
    parser.add_argument("--command-history", choices=tuple(HISTORY), default="keep_last")
    parser.add_argument("--prediction-depth", type=int, default=100)
    parser.add_argument("--all-topics", action="store_true",
                        help="also publish the node's other three prediction topics")
    options = parser.parse_args(ros_args[1:])
    command_qos = QoSProfile(depth=options.command_depth, reliability=ReliabilityPolicy.RELIABLE,
                             history=HISTORY[options.command_history])
    prediction_qos = QoSProfile(depth=options.prediction_depth,
                                reliability=ReliabilityPolicy.RELIABLE,
                                history=HistoryPolicy.KEEP_LAST)
    rclpy.init(args=argv)
    node = None
    try:
        node = RelayNode(command_qos, prediction_qos, options.all_topics)
        spin(node, make_executor(options.executor))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
