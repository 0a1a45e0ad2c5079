"""``feeder_accelerometer_node``: a real accelerometer stream into the controller.

Subscribes the raw stream ``sensor/bowl_imu`` (sensor_msgs/Imu, one message a sample, stamped
at the sample; ``linear_acceleration`` axes chosen by the settings), the drive's phase
reference ``drive/sync`` (std_msgs/Header, stamped at the instant each drive period's force
phase is zero) and ``drive/frequency`` (std_msgs/Float64, Hz). Demodulates on that reference
(:class:`~feeder_model.control.stream_lockin.StreamLockIn`: jitter, gaps, out-of-order and
duplicated samples) and publishes what the virtual feeder publishes
(:mod:`feeder_model.ros.sim_node`): ``measurement/bowl_acceleration``
(geometry_msgs/AccelStamped: ``linear.z`` vertical, ``linear.y`` tangential amplitude,
m/s^2) and ``measurement/bowl_phase`` (geometry_msgs/Vector3Stamped: ``z``, ``y`` their
phases relative to the drive force, deg), ``measurement_rate`` times a second, stamped with
the node clock (sim time works). A stale measurement (a gap in the samples longer than
``stale_after_s``, no sync reference) is not published; a throttled warning says why.

Started as ``feeder_accelerometer_node --ros-args -r __ns:=NS --params-file SENSOR.yaml``
(section ``feeder_accelerometer_node``: the fields of
:class:`~feeder_model.control.stream_lockin.AccelerometerSettings`).
"""

from __future__ import annotations

import dataclasses
import sys

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from feeder_model.control.stream_lockin import AccelerometerSettings, StreamLockIn
from feeder_model.core.errors import FeederModelError
from feeder_model.ros.interface import COMMAND_QOS, quiet_at_shutdown
from feeder_model.ros.sim_node import MeasurementPublishers, declare_settings

NODE_NAME = "feeder_accelerometer_node"
#: The raw stream: 1-10 kHz of one-sample messages; keep a second of them queued.
SAMPLE_QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST)

USAGE = """\
usage: feeder_accelerometer_node --ros-args -r __ns:=NS --params-file SENSOR.yaml

Demodulates a raw accelerometer stream on the drive's sync reference, as the virtual
feeder's lock-in does, for the controller.

Settings (section feeder_accelerometer_node): {settings}

Topics (relative to the namespace):
  subscribes sensor/bowl_imu (sensor_msgs/Imu), drive/sync (std_msgs/Header),
             drive/frequency (std_msgs/Float64)
  publishes  measurement/bowl_acceleration (geometry_msgs/AccelStamped),
             measurement/bowl_phase (geometry_msgs/Vector3Stamped)
"""


def _seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class AccelerometerNode(Node):
    """The accelerometer node (see the module docstring)."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
        from sensor_msgs.msg import Imu
        from std_msgs.msg import Float64, Header
        self.settings = AccelerometerSettings.from_mapping(
            declare_settings(self, AccelerometerSettings))
        s = self.settings
        self.lockin = StreamLockIn(s.lockin_periods, s.stale_after_s, s.initial_frequency)
        self._measurement = MeasurementPublishers(self)
        self._subs = (
            self.create_subscription(Imu, "sensor/bowl_imu", self.on_sample, SAMPLE_QOS),
            self.create_subscription(Header, "drive/sync", self.on_sync, SAMPLE_QOS),
            self.create_subscription(Float64, "drive/frequency", self.on_frequency,
                                     COMMAND_QOS))
        self._timer = self.create_timer(1.0 / s.measurement_rate, self.on_tick)
        self.get_logger().info(
            f"accelerometer: vertical {'+' if s.vertical_sign > 0 else '-'}{s.vertical_axis}, "
            f"tangential {'+' if s.tangential_sign > 0 else '-'}{s.tangential_axis} x "
            f"{s.tangential_scale:g}; lock-in over {s.lockin_periods} periods, stale after "
            f"{s.stale_after_s:g} s; {s.measurement_rate:g} measurements/s")

    @property
    def node(self):  # for quiet_at_shutdown
        return self

    @quiet_at_shutdown
    def on_sample(self, msg) -> None:
        vertical, tangential = self.settings.components(msg.linear_acceleration)
        self.lockin.add_sample(_seconds(msg.header.stamp), vertical, tangential)

    @quiet_at_shutdown
    def on_sync(self, msg) -> None:
        self.lockin.add_sync(_seconds(msg.stamp))

    @quiet_at_shutdown
    def on_frequency(self, msg) -> None:
        try:
            self.lockin.set_frequency(msg.data)
        except FeederModelError as exc:
            self.get_logger().error(f"rejected command on drive/frequency: {exc} (keeping "
                                    "the last)", throttle_duration_sec=1.0)

    @quiet_at_shutdown
    def on_tick(self) -> None:
        now = self.get_clock().now()
        meas = self.lockin.measure(now.nanoseconds * 1e-9)
        if meas.stale:
            self.get_logger().warn(f"measurement stale: {meas.reason}",
                                   throttle_duration_sec=1.0)
            return
        self._measurement.publish(now.to_msg(), meas)


def main(args=None) -> int:
    from feeder_model.ros.node import run_node, wants_help
    if wants_help(sys.argv if args is None else args):
        print(USAGE.format(settings=", ".join(f.name for f in
                                              dataclasses.fields(AccelerometerSettings))),
              end="")
        return 0
    return run_node(AccelerometerNode, NODE_NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
