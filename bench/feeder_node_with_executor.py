"""The feeder node spun by a chosen executor, for the benchmark's executor comparison only.

``feeder_model_node`` (``feeder_model.ros.node:main``) is what the headline figures measure; this
launcher runs the same :class:`~feeder_model.ros.node.FeederModelNode` with the same
:func:`feeder_model.ros.node.spin` loop under ``--executor single|events`` to show what the
executor choice costs or gains.

    python bench/feeder_node_with_executor.py --executor single --ros-args --params-file ...
"""

from __future__ import annotations

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from feeder_model.ros.node import FeederModelNode

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from relay_node import make_executor  # noqa: E402

try:
    from feeder_model.ros.node import spin
except ImportError:  # a feeder_model from before node.spin (benchmarking an old tree)
    from relay_node import spin  # noqa: E402


def main(argv=None) -> int:
    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--executor", choices=("events", "single"), default="single")
    options = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = FeederModelNode()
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
