"""The supply-voltage output of ``feeder_controller_node`` (``output: voltage``): its topics.

It only translates :class:`~feeder_model.control.voltage_drive.VoltageController`: publishes
``drive/voltage`` (std_msgs/Float64, V: the supply voltage amplitude of a half-wave supply)
in place of ``drive/amplitude``, and subscribes ``measurement/coil_current``
(std_msgs/Float64, A: the RMS current of one coil over the last drive period) for the
``max_current`` limit.
"""

from __future__ import annotations

from feeder_model.ros.interface import COMMAND_QOS, quiet_at_shutdown


class VoltageOutput:
    """The voltage drive's topics on a
    :class:`~feeder_model.ros.controller_node.FeederControllerNode`."""

    def __init__(self, node):
        from std_msgs.msg import Float64
        from feeder_model.ros.interface import MEASUREMENT_QOS
        self.node = node
        self._Float64 = Float64
        self._voltage_pub = node.create_publisher(Float64, "drive/voltage", COMMAND_QOS)
        node.create_subscription(Float64, "measurement/coil_current", self.on_coil_current,
                                 MEASUREMENT_QOS)

    @quiet_at_shutdown
    def on_coil_current(self, msg) -> None:
        if self.node.controller is not None:
            self.node.controller.on_coil_current(msg.data)

    def publish(self, command) -> None:
        """The command's voltage amplitude on drive/voltage."""
        self._voltage_pub.publish(self._Float64(data=float(command.supply_voltage_v)))
