"""Track control in ``feeder_controller_node``: its parameters, the sensor topics, the reset,
the operator's soft stop and restart.

With ``track_control`` ``single`` or ``min_max`` (the keys of
:data:`~feeder_model.station.settings.TRACK_CONTROL_KEYS` in the ``feeder_controller_node``
section, as ``feeder-model station`` reads them), the controller switches the feeder off and
on from the outlet track's part sensors
(:class:`~feeder_model.control.track_drive.TrackDrive`): off, the force ramps to 0 over
``soft_stop_s``; on, a soft start at the tracked operating point, no new search.

Subscribes (relative to the namespace; std_msgs/Bool, reliable, depth 10: rclpy's default
publisher, a PLC bridge's):

``station/track_sensor``
    ``single``: the sensor; ``min_max``: the min sensor (true: a part is there).
``station/track_sensor_max``
    ``min_max``: the max sensor.
``track_control/reset`` (std_msgs/Empty)
    The operator's reset of a latched sensor time-out (the feeder soft-starts again, unless
    parts have stood at the (max) sensor for ``off_delay_s``, timed from their arrival: then it
    stays off until the sensor clears), as the reset input of a maker's controller.

Services (relative to the namespace; std_srvs/Trigger, with ``track_control`` ``off`` too):

``track_control/soft_stop``
    The operator's stop: the force ramps to 0 over ``soft_stop_s`` at the frequency in force
    and is held there, as the track control's off (a controller still searching finishes its
    search first); ``success`` false if the operator holds the feeder already.
``track_control/restart``
    The operator's release: a soft start at the tracked operating point (no new search), or,
    under track control, what the sensors say; ``success`` false if not held.

They are a maker's controller's enable input (the "halt" contact of a CUH SDVC31, the
enable of a RNA ESG): the hold lies over the track control's own command, whose sensors and
timers run on underneath. Both answer with one line saying what they did, logged; the
diagnostics count them (``operator_soft_stops``, ``operator_restarts``), and while held
``track_control_state`` is ``operator-stop`` (unless a time-out is latched). With
``output: voltage`` both are refused (the voltage drive has no soft stop here).

The sensor edges are stamped with the node's clock (the feeder's time under
``use_sim_time``) when they arrive. A real sensor on a PLC bridge plugs in unchanged:
publish its input on ``station/track_sensor`` on every change, and periodically.

No message on a sensor topic for ``sensor_silence_s`` (node clock; 0 = never): the
controller assumes the sensor is **free** (no part), as a sensor with a broken wire reads on a
maker's controller, and reports a WARN: the feeder then runs as without track control (a full
track sends parts back into the bowl; nothing is lost), and the sensor time-out, if set,
guards against a feeder that runs on with no part arriving.
"""

from __future__ import annotations

import math
import sys
from typing import Callable, Optional

from rcl_interfaces.msg import ParameterDescriptor

from feeder_model.control.track_drive import DRIVING, RUNNING, TrackDrive
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.status import Level, Status
from feeder_model.ros.sim_station import SENSOR_QOS, SENSOR_TOPICS
from feeder_model.station.settings import (CONTROLLER_SECTION, TRACK_CONTROL_KEYS,
                                           ControlSettings, DriveSettings, control_settings)
from feeder_model.view.operator import OperatorTrack

RESET_TOPIC = "track_control/reset"
#: The operator's services (std_srvs/Trigger), relative to the namespace.
SOFT_STOP_SERVICE = "track_control/soft_stop"
RESTART_SERVICE = "track_control/restart"
#: Default of ``sensor_silence_s`` (s): three periods of the sim's sensor topics at its
#: default ``station.sample_period_s`` of 1 s.
SENSOR_SILENCE_S = 3.0
#: The node's own key next to :data:`TRACK_CONTROL_KEYS`.
SILENCE_KEY = "sensor_silence_s"
#: Every parameter the front end declares (the ``--help`` of the node lists them).
TRACK_CONTROL_PARAMETERS = list(TRACK_CONTROL_KEYS) + [SILENCE_KEY]
#: Wall seconds between the front end's checks of the timers and the sensors' silence.
CHECK_PERIOD_S = 0.05

DESCRIPTIONS = {
    "track_control": "off | single | min_max: the feeder switched by the track's part sensors",
    "sensor_position_parts": "single: the sensor's place in parts from the pick point "
                             "(the sim's; the controller only checks it)",
    "sensor_min_parts": "min_max: the min sensor's place in parts from the pick point",
    "sensor_max_parts": "min_max: the max sensor's place in parts from the pick point",
    "on_delay_s": "s of a gap at the (min) sensor before the feeder switches on",
    "off_delay_s": "s of parts standing at the (max) sensor before the feeder switches off",
    "sensor_timeout_s": "s without a part at the (min) sensor while on: off and ERROR "
                        "(latched; reset on track_control/reset); 0 = none",
    "soft_stop_s": "s, the force's ramp to 0 when track control switches off",
    SILENCE_KEY: "s without a sensor message before the sensor is assumed free (WARN); "
                 "0 = never",
}


def _defaults() -> dict:
    control, drive = ControlSettings(), DriveSettings()
    return {"track_control": control.track.mode,
            "sensor_position_parts": control.sensor_position_parts,
            "sensor_min_parts": control.sensor_min_parts,
            "sensor_max_parts": control.sensor_max_parts,
            "on_delay_s": control.track.on_delay_s, "off_delay_s": control.track.off_delay_s,
            "sensor_timeout_s": control.track.sensor_timeout_s,
            "soft_stop_s": drive.soft_stop_s, SILENCE_KEY: SENSOR_SILENCE_S}


def declare_track_control(node) -> tuple:
    """Declare the track-control parameters (read-only); their checked settings.

    Returns
    -------
    tuple
        ``(ControlSettings, soft_stop_s, sensor_silence_s)``.

    Raises
    ------
    FeederConfigError
        One line naming the key, the value and the reason.
    """
    values = {}
    defaults = _defaults()
    for name in TRACK_CONTROL_PARAMETERS:
        node.declare_parameter(name, defaults[name], ParameterDescriptor(
            dynamic_typing=True, read_only=True, description=DESCRIPTIONS[name]))
        values[name] = node.get_parameter(name).value
    silence = values.pop(SILENCE_KEY)
    if isinstance(silence, bool) or not isinstance(silence, (int, float)) or not silence >= 0:
        raise FeederConfigError(f"{CONTROLLER_SECTION}: {SILENCE_KEY}={silence!r}: must be a "
                                "number of seconds >= 0")
    control, drive = control_settings(values)
    drive.check()
    control.check(sys.maxsize)   # the track's capacity is the sim's (the station checks it)
    return control, drive.soft_stop_s, float(silence)


class TrackControlFrontEnd:
    """The track control of one controller node (see the module).

    Parameters
    ----------
    node : rclpy.node.Node
        The controller node (its clock stamps the sensor edges).
    control : ControlSettings
    soft_stop_s, silence_s : float
        s.
    on_change : callable
        Called with no argument when the track control's state changes (for diagnostics).
    """

    def __init__(self, node, control: ControlSettings, soft_stop_s: float, silence_s: float,
                 on_change: Callable[[], None]):
        from rclpy.clock import Clock, ClockType
        from std_msgs.msg import Bool, Empty
        from std_srvs.srv import Trigger
        self.node = node
        self.silence_s = silence_s
        self._on_change = on_change
        self._control, self._soft_stop_s = control, soft_stop_s
        self._last_now = -math.inf
        start = self._now()
        self.drive = self._new_drive(start, held=False)
        #: The operator's soft stops and restarts accepted so far.
        self.operator_stops = self.operator_restarts = 0
        names = self.drive.track.sensor_names
        self.topics = {name: SENSOR_TOPICS[name] for name in names}
        self._heard: dict = {name: None for name in names}
        self.silent: dict = {name: False for name in names}
        self._since_s: Optional[float] = None
        self._key = None
        for name in names:
            node.create_subscription(Bool, self.topics[name],
                                     lambda msg, name=name: self.on_sensor(name, msg.data),
                                     SENSOR_QOS)
        node.create_subscription(Empty, RESET_TOPIC, self.on_reset, SENSOR_QOS)
        node.create_service(Trigger, SOFT_STOP_SERVICE, self.on_soft_stop)
        node.create_service(Trigger, RESTART_SERVICE, self.on_restart)
        if control.track.mode == "off":
            return
        node.create_timer(CHECK_PERIOD_S, self.check,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        node.get_logger().info(
            f"track control {control.track.mode} on {', '.join(self.topics.values())}: off "
            f"after {control.track.off_delay_s:g} s of parts, on after "
            f"{control.track.on_delay_s:g} s of gap, sensor time-out "
            f"{control.track.sensor_timeout_s:g} s, soft stop {soft_stop_s:g} s")

    def _now(self) -> float:
        """The node's clock (s); a clock that goes back (a restarted simulator under
        ``use_sim_time``) restarts the track control: the feeder on, the sensors as their next
        messages say (the controller restarts its search by itself)."""
        now = self.node.get_clock().now().nanoseconds * 1e-9
        if now < self._last_now:
            self.node.get_logger().warn(
                f"track control: the clock went back from {self._last_now:.3f} s to "
                f"{now:.3f} s (a restarted feeder): restarting track control")
            self.drive = self._new_drive(now, self.drive.track.held)
            self._heard = {name: None for name in self._heard}
            self._since_s = now
        self._last_now = now
        return now

    def _new_drive(self, now_s: float, held: bool) -> TrackDrive:
        """A track drive whose command the operator can hold (:class:`OperatorTrack`)."""
        drive = TrackDrive(self._control.track, self._soft_stop_s, now_s)
        drive.track = OperatorTrack(drive.track)
        drive.track.held = held
        return drive

    # ------------------------------------------------------------------ inputs
    def on_sensor(self, name: str, covered) -> None:
        now = self._now()
        self._heard[name] = now
        if self.silent[name]:
            self.silent[name] = False
            self.node.get_logger().info(f"{self.topics[name]}: heard again")
        self.drive.sensor(name, bool(covered), now)
        self._changed()

    def on_reset(self, _msg) -> None:
        if self.drive.reset(self._now()):
            self.node.get_logger().info(
                f"{RESET_TOPIC}: sensor time-out reset; " + (
                    "the feeder soft-starts again" if self.drive.track.feeder_on else
                    "the feeder stays off (parts at the sensor past the off-delay) until the "
                    "sensor clears"))
        self._changed()

    def on_soft_stop(self, _request, response):
        """``track_control/soft_stop`` (std_srvs/Trigger): the operator holds the feeder."""
        op = self.drive.track
        refused = self._refusal()
        if refused is None and op.held:
            refused = "already stopped by the operator"
        if refused is None:
            op.held = True
            self.operator_stops += 1
            response.message = (f"soft stop over {self._soft_stop_s:g} s at the frequency in "
                                "force" + ("" if self._driving() else "; it begins once the "
                                           "controller has an operating point"))
        return self._answer(SOFT_STOP_SERVICE, response, refused)

    def on_restart(self, _request, response):
        """``track_control/restart`` (std_srvs/Trigger): the operator releases the feeder."""
        op = self.drive.track
        refused = self._refusal()
        if refused is None and not op.held:
            refused = "not stopped by the operator"
        if refused is None:
            op.held = False
            self.operator_restarts += 1
            response.message = ("soft start at the tracked operating point" if op.feeder_on
                                else f"released; track control holds the feeder ({op.state})")
        return self._answer(RESTART_SERVICE, response, refused)

    def _refusal(self) -> Optional[str]:
        settings = getattr(self.node, "settings", None)
        if settings is not None and settings.output == "voltage":
            return "output voltage: the voltage drive has no soft stop here"
        return None

    def _driving(self) -> bool:
        controller = getattr(self.node, "controller", None)
        return controller is not None and controller.state in DRIVING

    def _answer(self, service: str, response, refused: Optional[str]):
        response.success = refused is None
        if refused is not None:
            response.message = refused
        self.node.get_logger().warn(f"{service}: " + ("accepted" if response.success
                                                       else "refused")
                                    + f" ({response.message})")
        self._changed()
        return response

    def check(self) -> None:
        """The timers due now and the sensors' silence (a steady timer)."""
        now = self._now()
        if self._since_s is None:
            self._since_s = now
        if self.silence_s > 0.0:
            for name, heard in self._heard.items():
                last = self._since_s if heard is None else heard
                if not self.silent[name] and now - last >= self.silence_s:
                    self.silent[name] = True
                    self.node.get_logger().warn(
                        f"{self.topics[name]}: no message for {now - last:.1f} s "
                        f"({SILENCE_KEY} {self.silence_s:g}): assuming no part there")
                    self.drive.sensor(name, False, now)
        self.drive.advance(now)
        self._changed()

    def _changed(self) -> None:
        t = self.drive.track
        key = (t.state, self.drive.phase, tuple(t.covered.values()), tuple(self.silent.values()))
        if key != self._key:
            self._key = key
            self._on_change()

    # ------------------------------------------------------------------ the drive
    def on_measurement(self, controller, now_s: float, amplitude: float, phase_deg: float):
        """The command for one measurement (feeder clock ``now_s``, s) under track control."""
        self.drive.advance(self._now())
        command = self.drive.on_measurement(controller, now_s, amplitude, phase_deg)
        self._changed()
        return command

    def status(self, controller_status: Status) -> Status:
        """The controller's status with the track control's and the operator's; a silent
        sensor is a WARN."""
        status = self._operator_status(controller_status)
        silent = [self.topics[name] for name, quiet in self.silent.items() if quiet]
        if not silent:
            return status
        note = (f"no message on {', '.join(silent)} for {SILENCE_KEY} {self.silence_s:g} s: "
                "assuming no part there")
        return Status(max(status.level, Level.WARN), f"{status.message}; {note}",
                      status.values + (("sensor_silent", ", ".join(silent)),))


    def _operator_status(self, controller_status: Status) -> Status:
        drive, op = self.drive, self.drive.track
        counts = (("operator_soft_stops", str(self.operator_stops)),
                  ("operator_restarts", str(self.operator_restarts)))
        if op.settings.mode == "off" and not op.held and drive.phase == RUNNING:
            # no track control, no operator stop: the controller's own status
            return Status(controller_status.level, controller_status.message,
                          controller_status.values + counts)
        status = drive.status(controller_status, self._now())
        values = dict(status.values)
        message = status.message
        if op.held and not op.error:
            if values.get("state") in ("stopping", "stopped"):
                message = (f"{values['state']} by the operator ({SOFT_STOP_SERVICE}) at "
                           f"{values.get('drive_frequency_hz', '?')} Hz; {RESTART_SERVICE} "
                           "soft-starts there")
            elif drive.phase == RUNNING:
                message = (f"{message}; soft stop by the operator pending: it begins once "
                           "the controller has an operating point")
        return Status(status.level, message, tuple(values.items()) + counts)


def attach_track_control(node, on_change: Callable[[], None]) -> TrackControlFrontEnd:
    """Declare the track-control parameters on a controller node; its front end (with
    ``track_control`` off too: the operator's soft stop and restart; no sensors then)."""
    control, soft_stop_s, silence_s = declare_track_control(node)
    return TrackControlFrontEnd(node, control, soft_stop_s, silence_s, on_change)


__all__ = ["RESET_TOPIC", "RESTART_SERVICE", "SOFT_STOP_SERVICE", "TRACK_CONTROL_PARAMETERS", "TrackControlFrontEnd",
           "attach_track_control", "declare_track_control"]
