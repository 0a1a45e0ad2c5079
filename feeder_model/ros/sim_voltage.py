"""The supply-voltage drive of ``feeder_sim_node`` (``drive_input: voltage``): its topics.

It only translates :class:`~feeder_model.plant.virtual_supply.VirtualSupplyFeeder`:

* subscribes ``drive/voltage`` (std_msgs/Float64, V: the supply voltage amplitude; a
  negative, NaN or infinite value is refused with one ERROR line and the last valid voltage
  kept) in place of ``drive/amplitude`` (refused likewise: the coils make the force);
* publishes ``measurement/coil_current`` (std_msgs/Float64, A: the RMS current of one coil
  over the last drive period, what a current transducer and an RMS converter read) and
  ``simulation/air_gap`` (std_msgs/Float64, m: the least air gap over the last drive period,
  ground truth) each measurement, ``simulation/drive``'s ``z`` the voltage amplitude (V), its
  ``y`` the peak force of one magnet over the last period (N), and ``/diagnostics`` (ERROR
  "armature strikes its stop" with the count of strikes while they happen, else OK with
  the coil's values) once a second of wall time and at each change of level.
"""

from __future__ import annotations

import time

from feeder_model.ros.interface import (COMMAND_QOS, DIAGNOSTICS_QOS, quiet_at_shutdown,
                                        status_message)

DIAGNOSTICS_PERIOD_S = 1.0


class SupplyTopics:
    """The voltage drive's topics on a :class:`~feeder_model.ros.sim_node.FeederSimNode`."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import Float64
        from feeder_model.ros.interface import MEASUREMENT_QOS
        self.node = node
        self._Float64, self._DiagnosticArray = Float64, DiagnosticArray
        voltage_sub = node.create_subscription(Float64, "drive/voltage", self.on_voltage,
                                               COMMAND_QOS)
        # the feeder's time waits for a frequency and a voltage drive (wait_for_subscribers)
        node._drive_subs = (node._drive_subs[0], voltage_sub)
        self._current_pub = node.create_publisher(Float64, "measurement/coil_current",
                                                  MEASUREMENT_QOS)
        self._gap_pub = node.create_publisher(Float64, "simulation/air_gap", MEASUREMENT_QOS)
        self._diag_pub = node.create_publisher(DiagnosticArray, "/diagnostics",
                                               DIAGNOSTICS_QOS)
        self._name = f"{node.get_fully_qualified_name()}: virtual feeder supply"
        self._last_level = None
        self._last_diag = -1e9

    @quiet_at_shutdown
    def on_voltage(self, msg) -> None:
        self.node._command(self.node.sim.command_voltage, "drive/voltage", msg.data)

    def publish(self, stamp, drive_msg) -> None:
        """One measurement's coil topics stamped ``stamp``; ``drive_msg`` (simulation/drive)
        gets the voltage amplitude as ``z``."""
        sim = self.node.sim
        drive_msg.vector.z = sim.stepper.supply_voltage_v
        self._current_pub.publish(self._Float64(data=float(sim.coil_current_rms_a)))
        self._gap_pub.publish(self._Float64(data=float(sim.least_gap_m)))
        status = sim.status()
        now = time.monotonic()
        if status.level != self._last_level or now - self._last_diag >= DIAGNOSTICS_PERIOD_S:
            if status.level != self._last_level and int(status.level) >= 2:
                self.node.get_logger().error(status.message)
            self._last_level, self._last_diag = status.level, now
            msg = self._DiagnosticArray()
            msg.header.stamp = stamp
            msg.status = [status_message(status, self._name, "")]
            self._diag_pub.publish(msg)
