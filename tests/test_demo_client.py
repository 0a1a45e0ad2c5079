"""feeder_model_demo shows the diagnostics of ITS node, not of whichever node published last."""

import pytest

from ros_support import RosHarness  # noqa: I100  (skips the module without rclpy)

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402

from feeder_model.files.config_files import resolve_config  # noqa: E402
from feeder_model.ros.demo_client import find_status, status_name  # noqa: E402

pytestmark = pytest.mark.ros


def test_the_status_of_the_namespace_is_picked_among_others():
    """Catches the demo taking status[0] of any DiagnosticArray (another feeder's)."""
    other = DiagnosticStatus(name="/line1/feeder_b/feeder_model_node: feeder model", level=b"\x02")
    ours = DiagnosticStatus(name="/line1/feeder_a/feeder_model_node: feeder model", level=b"\x00")
    assert find_status([other, ours], status_name("/line1/feeder_a/")) is ours
    assert find_status([other], status_name("/line1/feeder_a")) is None
    assert status_name("") == "/feeder_model_node: feeder model"


def test_status_name_is_the_name_the_node_publishes():
    """Catches the demo's expected name drifting from the node's f"{fqn}: feeder model"."""
    from feeder_model.ros.node import FeederModelNode
    ros = RosHarness(["--ros-args", "--params-file", str(resolve_config("bfv")),
                      "-r", "__ns:=/line1/feeder_a"])
    try:
        node = ros.add(FeederModelNode(context=ros.context))
        assert node.diagnostic_status().name == status_name("/line1/feeder_a")
    finally:
        ros.close()
