"""feeder_model_node under drive/voltage (issue 18): the coil's topics and the hammering
diagnostics over DDS equal the core's steady state."""

import pytest

from ros_support import Recorder  # noqa: I100  (skips the module without rclpy)

import feeder_model  # noqa: E402
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from test_node import NS, NodeUnderTest, statuses  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture()
def node():
    harness = NodeUnderTest("bfv")
    c = harness.client
    harness.coil_current = Recorder(c, Float64, f"{NS}/prediction/coil_current", 100)
    harness.air_gap = Recorder(c, Float64, f"{NS}/prediction/air_gap", 100)
    harness.voltage_pub = c.create_publisher(Float64, f"{NS}/drive/voltage", 100)
    assert harness.ros.spin_until(lambda: harness.voltage_pub.get_subscription_count() == 1)
    yield harness
    harness.close()


def test_drive_voltage_publishes_the_coil_current_and_the_gap(node):
    """Bug caught: the voltage topic not subscribed, the coil topics not published or
    carrying another drive's numbers, the hammering ERROR missing."""
    model = feeder_model.load("bfv")
    node.drive(frequency=50.0)
    before = len(node.coil_current)
    node.voltage_pub.publish(Float64(data=325.3))
    assert node.ros.spin_until(lambda: len(node.coil_current) > before
                               and len(node.air_gap) == len(node.coil_current))
    steady = model.supply_steady_state(50.0, 325.3)
    assert node.coil_current.last.data == pytest.approx(steady.current_rms_a, rel=1e-9)
    assert node.air_gap.last.data == pytest.approx(steady.min_air_gap_m, rel=1e-9)
    expected = model.predict(50.0, steady.equivalent_magnet_force_n).accelerations
    assert node.ros.spin_until(lambda: node.bowl.last.accel.linear.z == pytest.approx(
        expected["bowl_vertical"], rel=1e-9))
    count = len(statuses(node))
    node.voltage_pub.publish(Float64(data=650.0))
    assert node.ros.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR
                                           for s in statuses(node)[count:]), 10.0)
    error = [s for s in statuses(node)[count:] if s.level == DiagnosticStatus.ERROR][0]
    assert error.message.startswith("hammering")
