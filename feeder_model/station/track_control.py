"""Track control: the feeder controller's on/off logic from the outlet track's part sensors.

A state machine fed sensor edges and times, as the makers' controllers (REOVIB, CUH SDVC)
define track control. It never reads a clock and knows nothing of the track: the station
simulation (:mod:`feeder_model.station.simulation`) feeds it the edges of its simulated
sensors, a controller node will feed it the edges of ``station/track_sensor`` messages.

Modes (:attr:`TrackControlSettings.mode`):

``off``
    The feeder runs all the time (no sensor; no time-out).
``single``
    One sensor. Running, the feeder switches **off** once parts have stood at the sensor
    for ``off_delay_s``, timed from the first part (the covering edge); a gap (an uncovering
    edge) resets the delay. Stopped, it switches **on** once the sensor has seen a gap for
    ``on_delay_s``, timed from the last part (the uncovering edge); a part resets the delay.
``min_max``
    Two sensors. Running, **off** once the ``max`` sensor has been covered for
    ``off_delay_s``; stopped, **on** once the ``min`` sensor has been free for ``on_delay_s``
    (the same timing and resets, each on its own sensor), and the ``max`` sensor too: a part
    passing the ``max`` sensor holds the feeder off, so the two rules never fight.

Sensor time-out (``sensor_timeout_s`` > 0, modes ``single`` and ``min_max``): while the feeder
is switched on, no part at the sensor (``single``) or at the ``min`` sensor (``min_max``) for
``sensor_timeout_s``, timed from the later of the last part and the switch-on, raises the
error state: the feeder is switched off and stays off (latched, as the controllers do until
an operator resets them; :meth:`TrackControl.reset`). A reset with parts standing at the (max)
sensor for ``off_delay_s`` already (timed from the first part, not from the reset) leaves the
feeder off until the sensor clears and the on-delay has run.

Usage: call :meth:`TrackControl.sensor` at every sensor edge and :meth:`TrackControl.advance`
at every time (at least at :meth:`TrackControl.next_deadline`); read
``TrackControl.feeder_on``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

#: The modes of :class:`TrackControlSettings` (``off`` is also what YAML's bare ``off``, false,
#: means).
MODES = ("off", "single", "min_max")
#: The sensor names each mode listens to.
SENSORS = {"off": (), "single": ("single",), "min_max": ("min", "max")}
INF = math.inf


@dataclass(frozen=True)
class TrackControlSettings:
    """Track-control settings (keys of the ``feeder_controller_node`` section).

    Attributes
    ----------
    mode : str
        ``off``, ``single`` or ``min_max``.
    on_delay_s, off_delay_s : float
        Delays before switching on / off (s, >= 0).
    sensor_timeout_s : float
        Time-out without a part at the (min) sensor while on (s); 0 = none.
    """

    mode: str = "off"
    on_delay_s: float = 0.0
    off_delay_s: float = 0.0
    sensor_timeout_s: float = 0.0


@dataclass(frozen=True)
class Switch:
    """One change of the feeder command.

    Attributes
    ----------
    time_s : float
        When (s).
    feeder_on : bool
        The new command.
    reason : str
        ``off-delay``, ``on-delay`` or ``sensor-timeout``.
    """

    time_s: float
    feeder_on: bool
    reason: str


class TrackControl:
    """The on/off state machine of track control.

    Parameters
    ----------
    settings : TrackControlSettings
    start_s : float
        The time the controller starts (s); the feeder starts switched on.
    covered : dict, optional
        The sensors' states at the start (name -> covered); default every sensor free.
    keep_switches : bool
        Keep every :class:`Switch` in :attr:`switches` (default); False keeps only the
        counts (``switch_count``, ``timeout_count``): constant memory however long
        the run (about 230 switches an hour in the shipped example).
    """

    def __init__(self, settings: TrackControlSettings, start_s: float = 0.0,
                 covered: Optional[dict] = None, keep_switches: bool = True):
        self.settings = settings
        self.sensor_names = SENSORS[settings.mode]
        self.covered = {name: False for name in self.sensor_names}
        if covered:
            self.covered.update({k: bool(v) for k, v in covered.items() if k in self.covered})
        #: Time of each sensor's last edge (s): the first part of a covered sensor, the last
        #: part of a free one.
        self.since = {name: start_s for name in self.sensor_names}
        self.feeder_on = True
        self.error = False
        self.on_since_s = start_s
        self.off_since_s = start_s
        self.switches: list = []
        self.keep_switches = bool(keep_switches)
        #: Changes of the feeder command so far, and the sensor time-outs among them.
        self.switch_count = 0
        self.timeout_count = 0

    # ------------------------------------------------------------------ inputs
    def sensor(self, name: str, covered: bool, now_s: float) -> None:
        """A sensor edge (or a repeated state, ignored) at ``now_s``; fires due timers first."""
        if name not in self.covered:
            raise KeyError(f"track control {self.settings.mode!r} has no sensor {name!r} "
                           f"(sensors: {', '.join(self.sensor_names) or 'none'})")
        self.advance(now_s)
        covered = bool(covered)
        if covered != self.covered[name]:
            self.covered[name] = covered
            self.since[name] = now_s
        self.advance(now_s)

    def reset(self, now_s: float) -> None:
        """Clear a latched time-out (the operator's reset): the feeder switches on, unless
        parts have stood at the (max) sensor for ``off_delay_s`` already (timed from when they
        arrived, not from the reset): then it stays off until the sensor clears and the
        on-delay has run, as after an off-delay (a reset onto a full track would feed parts
        onto it)."""
        if not self.error:
            return
        self.error = False
        off = self._off_sensor()
        if self.covered[off] and self.since[off] + self.settings.off_delay_s <= now_s:
            return
        self._switch(True, now_s, "reset")

    # ------------------------------------------------------------------ timers
    def _off_sensor(self) -> Optional[str]:
        return {"single": "single", "min_max": "max"}.get(self.settings.mode)

    def _on_sensor(self) -> Optional[str]:
        return {"single": "single", "min_max": "min"}.get(self.settings.mode)

    def _due(self) -> tuple:
        """(time, action) of the next timer; (inf, None) if none runs."""
        mode = self.settings.mode
        if mode == "off" or self.error:
            return INF, None
        s = self.settings
        if self.feeder_on:
            best = (INF, None)
            off = self._off_sensor()
            if self.covered[off]:
                # from the first part, also when that was before a switch-on (a reset)
                best = (self.since[off] + s.off_delay_s, "off-delay")
            watched = self._on_sensor()
            if s.sensor_timeout_s > 0.0 and not self.covered[watched]:
                t = max(self.since[watched], self.on_since_s) + s.sensor_timeout_s
                if t < best[0]:
                    best = (t, "sensor-timeout")
            return best
        on, off = self._on_sensor(), self._off_sensor()
        if not self.covered[on] and not self.covered[off]:
            # min_max: a part passing the max sensor holds the feeder off.
            return max(self.since[on], self.since[off], self.off_since_s) + s.on_delay_s, \
                "on-delay"
        return INF, None

    def next_deadline(self) -> float:
        """When the next timer fires, if no sensor changes before (s; inf: none runs)."""
        return self._due()[0]

    def next_timer(self) -> tuple:
        """``(time_s, reason)`` of the next timer if no sensor changes before: reason
        ``off-delay``, ``on-delay`` or ``sensor-timeout``; ``(inf, None)`` if none runs."""
        return self._due()

    def advance(self, now_s: float) -> None:
        """Fire every timer due at or before ``now_s`` (each at its own time)."""
        while True:
            due, action = self._due()
            if action is None or due > now_s:
                return
            if action == "sensor-timeout":
                self.error = True
                self._switch(False, due, action)
            else:
                self._switch(action == "on-delay", due, action)

    def _switch(self, on: bool, time_s: float, reason: str) -> None:
        self.feeder_on = on
        if on:
            self.on_since_s = time_s
        else:
            self.off_since_s = time_s
        self.switch_count += 1
        if reason == "sensor-timeout":
            self.timeout_count += 1
        if self.keep_switches:
            self.switches.append(Switch(time_s, on, reason))

    # ------------------------------------------------------------------ reporting
    @property
    def state(self) -> str:
        """``running``, ``stopped`` or ``sensor-timeout`` (the error state)."""
        if self.error:
            return "sensor-timeout"
        return "running" if self.feeder_on else "stopped"
