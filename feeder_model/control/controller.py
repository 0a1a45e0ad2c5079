"""A reference feeder controller: resonance search, soft start, amplitude and resonance tracking.

Pure Python (no ROS): :class:`Controller` receives lock-in measurements of the bowl's vertical
acceleration (amplitude m/s^2, phase deg relative to the drive force) and returns drive
commands (frequency Hz, peak force of one magnet N), as a frequency inverter with an
accelerometer does. ``feeder_controller_node`` (:mod:`feeder_model.ros.controller_node`) is its
ROS translation. States (``diagnostics``):

``searching`` (OK)
    A sweep up and then down across the band at ``search_force`` (the band narrowed to
    ``search_margin`` around the model's natural frequencies inside it). The measured
    amplitude peaks late on a sweep (the mode's time constant ``1/(zeta omega)`` and the
    lock-in window): the peak of the up-sweep is high by as much as the down-sweep's is low,
    so the resonance is their mean.
``starting`` (OK)
    A soft start over ``soft_start_s``: the frequency goes linearly to
    ``f_res (1 - resonance_offset)``, the amplitude set-point from the search's last
    measured amplitude to the target; the feed-forward leads the ramp by the resonant mode's
    envelope time constant ``1/(zeta omega)``, without integral action (the integral would
    wind up on the ramp's lag and overshoot).
``tracking`` (OK) / ``force-limited`` (WARN)
    Amplitude loop: ``F = (A_set + kp e + I) / g(f)``, ``e = A_set - A_meas``,
    ``I' = ki e``, ``g(f)`` the model's bowl acceleration per newton at ``f`` (the
    feed-forward), ``F`` clamped to ``[0, max_force]``; while clamped the integrator only
    unwinds (anti-windup) and after ``limit_hold_s`` at the limit the state is
    ``force-limited``: the force stays at the limit, no oscillation.
    Frequency loop: the phase of the bowl acceleration relative to the force is, at
    ``f = f_res (1 - offset)``, the model's ``phi*`` (from ``predict`` for the current
    parts-mass estimate); the phase falls through resonance with slope ``s = dphi/df``, so
    ``f' = -w_f (phi_meas - phi*) / s`` moves the drive to the offset point, within the band.
``lost`` (ERROR)
    No measurement for ``loss_timeout_s`` (:meth:`Controller.on_silence`; the node counts it
    on its own clock, sim time under ``use_sim_time``, see
    :class:`~feeder_model.control.supervision.Watchdog`): the force ramps down to 0 over
    ``ramp_down_s``. The next measurement starts a new search.
``no-resonance`` (ERROR)
    No natural frequency of the model lies in ``frequency_band`` (known before any search),
    or ``max_searches`` searches in a row found no plausible resonance: the drive is off
    (0 N, the frequency inside the band). A new model, new natural frequencies or a restarted
    feeder start a new search.

Faults it recognises:

* a feeder clock that goes back (a restarted feeder or simulator): a clean restart, a new
  search whose commands are sent at once, then the soft start;
* an implausible search: sweep peaks at the band's edge, up and down sweeps that disagree by
  more than the mode's half-power bandwidth ``2 zeta f_n`` plus ``4 search_rate / (zeta
  omega_n)`` (each sweep's peak is late by about the sweep's travel in one time constant), a
  peak amplitude below ``SEARCH_MIN_SNR`` times the measured noise, or outside a factor
  ``SEARCH_GAIN_FACTOR`` of the model's amplitude at ``search_force``: the search again;
* poor measurements: the sensor noise (:class:`~feeder_model.control.supervision.NoiseMeter`)
  above ``max_relative_noise`` of the amplitude while driving is a WARN, and the frequency
  loop and the load estimate hold while it lasts;
* a load estimate whose standard error (the phase noise through the low-pass, divided by
  the model's phase change per kilogram) is above ``estimate_max_error``: held at the last
  good estimate (a WARN), never sent to the prediction node.

Commands never leave ``frequency_band``. The target and the force limit may change while
running (:meth:`Controller.update_settings`): while the force is clamped the integrator is
held at the feed-forward's measured error ``F g(f) - A_meas``, so a lower target takes over
from the limit without a dip (bumpless).

With ``estimate_load``, the parts mass is estimated from the measured phase at the drive
frequency (low-passed over ``estimate_tau_s``) by inverting the model's phase as a function
of the parts mass (:func:`scipy.optimize.brentq`): near resonance the phase moves about
1 deg per kg for the BFV, where its resonance moves only 0.07 % per kg.

Times are seconds on the caller's clocks; the controller never reads a clock.
"""

from __future__ import annotations

import cmath
import collections
import enum
import math
from dataclasses import dataclass, replace
from typing import ClassVar, Mapping, NamedTuple, Optional

import numpy as np
from scipy.optimize import brentq

from feeder_model.sensing.lockin import DEFAULT_PERIODS, wrap_deg
from feeder_model.control.supervision import NoiseMeter
from feeder_model.core.errors import FeederConfigError, FeederModelError
from feeder_model.core.status import Level, Status
from feeder_model.core.typed_settings import typed_settings
from feeder_model.station.settings import DriveSettings

#: The drive's defaults (target, band, force limit, offset, soft start and stop), shared
#: with the station's simulation (:class:`~feeder_model.station.settings.DriveSettings`).
DRIVE = DriveSettings()

#: Seconds of tracking before the load estimate starts averaging the phase (about four time
#: constants 1/(zeta omega) of the BFV's mode 3).
ESTIMATE_SETTLE_S = 1.0
#: Measurements averaged for the first estimate (at 100 Hz and 0.1 m/s^2 noise on 10 m/s^2:
#: 0.18 deg of phase, 0.2 kg); then every estimate_period_s.
ESTIMATE_FIRST_SAMPLES = 10
BOWL_VERTICAL = 3  # index of the bowl's vertical acceleration in Prediction.acceleration
#: A search's peak amplitude must be at least this many times the noise's standard deviation.
SEARCH_MIN_SNR = 10.0
#: ... and within this factor of the model's amplitude at the peak for ``search_force``.
SEARCH_GAIN_FACTOR = 3.0


class State(enum.Enum):
    WAITING = "waiting"
    SEARCHING = "searching"
    STARTING = "starting"
    TRACKING = "tracking"
    FORCE_LIMITED = "force-limited"
    LOST = "lost"
    NO_RESONANCE = "no-resonance"


LEVELS = {State.WAITING: Level.OK, State.SEARCHING: Level.OK, State.STARTING: Level.OK,
          State.TRACKING: Level.OK, State.FORCE_LIMITED: Level.WARN, State.LOST: Level.ERROR,
          State.NO_RESONANCE: Level.ERROR}
#: Settings that may change while the controller runs (:meth:`Controller.update_settings`).
RUNTIME_SETTINGS = ("target_bowl_acceleration", "max_force", "max_voltage", "max_current")


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the controller (the ``feeder_controller_node`` section of a params file)."""

    # The drive's defaults have one definition, the station's (DRIVE, DriveSettings).
    target_bowl_acceleration: float = DRIVE.target_bowl_acceleration  # m/s^2, vertical, 0-peak
    frequency_band: tuple = DRIVE.frequency_band                      # Hz [min, max]
    max_force: float = DRIVE.max_force                                # N, one magnet
    search_force: float = 20.0               # N
    resonance_offset: float = DRIVE.resonance_offset  # relative distance below the resonance
    soft_start_s: float = DRIVE.soft_start_s                          # s
    estimate_load: bool = False
    search_rate: float = 1.0                 # Hz/s, sweep speed
    search_margin: float = 0.05              # relative half-width around the model's modes
    search_settle_s: float = 1.0             # s at the sweep's start before sweeping
    command_rate: float = 20.0               # Hz, drive commands per second
    amplitude_kp: float = 0.2                # (m/s^2)/(m/s^2)
    amplitude_ki: float = 1.0                # 1/s (stable with up to ~1 s of loop delay)
    frequency_bandwidth: float = 1.0         # rad/s, phase loop
    limit_hold_s: float = 1.0                # s at the force limit before "force-limited"
    loss_timeout_s: float = 0.5              # s without a measurement before "lost"
                                             # (node clock: sim time with use_sim_time)
    clock_timeout_s: float = 2.0             # wall s of a node clock standing still = lost
    model_timeout_s: float = 10.0            # wall s waiting for the prediction node: WARN
    max_searches: int = 3                    # implausible searches in a row: no-resonance
    max_relative_noise: float = 0.05         # sensor noise / amplitude above this: WARN
    estimate_max_error: float = 0.25         # kg: load estimates less certain are held
    ramp_down_s: float = 2.0                 # s, force to 0 when lost
    estimate_tau_s: float = 2.0              # s, low-pass of the phase for the load estimate
    estimate_period_s: float = 0.5           # s between load estimates
    parameter_step: float = 0.02             # kg: update the prediction node past this change
    output: str = "force"                    # "force" (drive/amplitude) or "voltage"
    max_voltage: float = 0.0                 # V amplitude, voltage output (0: supply_voltage)
    max_current: float = 0.0                 # A RMS of one coil, voltage output (0: none)
    hammering_margin: float = 0.0            # m, least gap to the stop (0: 10 % of air_gap)
    firing_angle_deg: float = 0.0            # deg, the voltage drive's thyristor delay

    #: Parameter descriptions of the node (``ros2 param describe``), by setting.
    DESCRIPTIONS: ClassVar[dict] = {
        "target_bowl_acceleration": "m/s^2, vertical bowl acceleration, zero-to-peak "
                                    "(may change while running)",
        "frequency_band": "Hz [min, max]: no drive command leaves it",
        "max_force": "N, peak force of one magnet (may change while running)",
        "search_force": "N, peak force of one magnet during the resonance search",
        "loss_timeout_s": "s without a measurement before 'lost', on the node's clock: the "
                          "feeder's time (/clock) with use_sim_time, else the system time",
        "clock_timeout_s": "s of wall time the node's clock may stand still (use_sim_time, "
                           "no /clock) before the feeder is lost",
        "model_timeout_s": "s of wall time waiting for the prediction node before a WARN",
        "max_searches": "searches in a row without a plausible resonance before "
                        "'no-resonance' (ERROR, drive off)",
        "max_relative_noise": "sensor noise / measured amplitude above which measurement "
                              "quality is a WARN (frequency loop and load estimate held)",
        "estimate_max_error": "kg, standard error above which a load estimate is held and "
                              "not sent to the prediction node",
        "output": "force: commands drive/amplitude (N); voltage: commands drive/voltage (V "
                  "amplitude of a half-wave supply) within max_voltage, max_current and the "
                  "hammering margin (needs the coil parameters)",
        "max_voltage": "V, largest supply voltage amplitude commanded (output voltage; 0 = "
                       "the prediction node's supply_voltage; may change while running)",
        "max_current": "A RMS of one coil over a drive period, from measurement/coil_current "
                       "(output voltage; 0 = no limit; may change while running)",
        "hammering_margin": "m, least distance the model's least air gap keeps from gap_stop "
                            "(output voltage; 0 = 10 % of air_gap)",
        "firing_angle_deg": "deg, thyristor delay of the voltage drive, [0, 180): the supply "
                            "the model check assumes (output voltage)",
    }

    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "ControllerSettings":
        """Validated settings; unknown keys and bad values raise :class:`FeederConfigError`."""
        settings = typed_settings(cls, mapping, "feeder_controller_node")
        settings.check()
        return settings

    def check(self) -> None:
        lo, hi = self.frequency_band
        if not 0.0 < lo < hi:
            raise FeederConfigError(f"frequency_band={list(self.frequency_band)!r}: must be "
                                    "0 < min < max (Hz)")
        for name in ("target_bowl_acceleration", "max_force", "search_force", "search_rate",
                     "command_rate", "amplitude_ki", "frequency_bandwidth", "loss_timeout_s",
                     "ramp_down_s", "estimate_tau_s", "estimate_period_s", "search_margin",
                     "clock_timeout_s", "model_timeout_s", "max_relative_noise",
                     "estimate_max_error"):
            if not getattr(self, name) > 0.0:
                raise FeederConfigError(f"{name}={getattr(self, name)!r}: must be positive")
        for name in ("soft_start_s", "amplitude_kp", "limit_hold_s", "search_settle_s",
                     "parameter_step"):
            if getattr(self, name) < 0.0:
                raise FeederConfigError(f"{name}={getattr(self, name)!r}: must be >= 0")
        if not 0.0 <= self.resonance_offset < 0.5:
            raise FeederConfigError(f"resonance_offset={self.resonance_offset!r}: must be in "
                                    "[0, 0.5)")
        if self.max_searches < 1:
            raise FeederConfigError(f"max_searches={self.max_searches!r}: must be >= 1")
        if self.search_force > self.max_force:
            raise FeederConfigError(f"search_force={self.search_force!r}: above max_force "
                                    f"({self.max_force:g} N)")
        check_voltage_settings(self)

    def replace(self, **changes) -> "ControllerSettings":
        return replace(self, **changes)


class Command(NamedTuple):
    """A drive command: frequency (Hz) and peak force of one magnet (N)."""

    frequency_hz: float
    magnet_force_n: float


def acceleration_phase_deg(prediction) -> float:
    """The phase of the bowl's vertical acceleration relative to the force (deg): the
    displacement's phase + 180 deg."""
    return wrap_deg(math.degrees(cmath.phase(prediction.response[2])) + 180.0)


class Controller:
    """The reference controller (see the module docstring).

    Parameters
    ----------
    model : FeederModel
        The feeder model (the prediction node's); its parts mass is the initial estimate.
    settings : ControllerSettings, optional
    """

    def __init__(self, model, settings: Optional[ControllerSettings] = None):
        self.settings = ControllerSettings() if settings is None else settings
        self.settings.check()
        self._base_model = model
        self.parts_mass_estimate = float(model.params.parts_mass)
        #: Standard error of the last load estimate (kg); None before the first.
        self.parts_mass_error: Optional[float] = None
        self._sent_parts_mass = self.parts_mass_estimate
        self._last_sent_s = -math.inf
        self.model = model
        self.state = State.WAITING
        self.message = "waiting for measurements"
        self.frequency_hz = float(self.settings.frequency_band[0])
        self.force_n = 0.0
        self.resonance_found_hz: Optional[float] = None
        self.operating_hz: Optional[float] = None
        self._mode = 2
        self._natural_frequencies = None
        self._last_command_s = -math.inf
        self._last_t: Optional[float] = None
        self.last_amplitude = math.nan
        self.last_phase_deg = math.nan
        self.nonfinite_in_a_row = 0      # measurements not finite since the last finite one
        self.noise = NoiseMeter()
        self._searches = 0
        self._restart_reason = ""
        self._integral = 0.0
        self._limited_since = None
        self._ramp = None
        self._fresh_estimate = False
        #: Why the measurements or the estimate are doubtful now ('' when they are not).
        self.quality_warning = ""
        self._estimate_warning = ""
        self._band_warning = ""
        self._start_search_range()

    # ------------------------------------------------------------------ model
    def set_model(self, model) -> None:
        """The model changed outside (the prediction node's parameters)."""
        self._base_model = model
        self.__dict__.pop("_models", None)
        self.model = model
        if not self.settings.estimate_load:
            self.parts_mass_estimate = float(model.params.parts_mass)
        self._retry_after_no_resonance()

    @property
    def natural_frequencies(self):
        """Natural frequencies to narrow the search with (Hz; the prediction node's topic);
        None: the model's."""
        return self._natural_frequencies

    @natural_frequencies.setter
    def natural_frequencies(self, frequencies) -> None:
        self._natural_frequencies = None if frequencies is None else list(frequencies)
        self._retry_after_no_resonance()

    def _retry_after_no_resonance(self) -> None:
        if self.state is State.NO_RESONANCE:
            self._searches = 0
            self.state = State.WAITING
            self.message = "new model: waiting for measurements to search again"

    def _modes(self):
        return list(self.model.natural_frequencies if self._natural_frequencies is None
                    else self._natural_frequencies)

    def _start_search_range(self) -> None:
        lo, hi = self.settings.frequency_band
        inside = [f for f in self._modes() if lo <= f <= hi]
        if inside:
            m = self.settings.search_margin
            lo, hi = max(lo, min(inside) * (1 - m)), min(hi, max(inside) * (1 + m))
        self.search_band = (lo, hi)
        return inside

    def update_settings(self, **changes) -> None:
        """Change :data:`RUNTIME_SETTINGS` while running (validated first; bumpless: the
        integrator already holds the feed-forward's measured error).

        Raises
        ------
        FeederConfigError
            For a setting that cannot change while running, or a bad value (nothing changes).
        """
        for name in changes:
            if name not in RUNTIME_SETTINGS:
                raise FeederConfigError(f"{name}: cannot change while the controller runs "
                                        f"(only {', '.join(RUNTIME_SETTINGS)})")
        settings = self.settings.replace(**changes)
        settings.check()
        self.settings = settings
        if self.state in (State.TRACKING, State.FORCE_LIMITED):
            self.message = f"tracking {settings.target_bowl_acceleration:g} m/s^2"
            if math.isfinite(self.last_amplitude):
                self._begin_ramp(self._last_t, self.last_amplitude)

    def _begin_ramp(self, now_s: float, from_amplitude: float) -> None:
        """Ramp the amplitude set-point from ``from_amplitude`` to the target at the soft
        start's mean rate (target / soft_start_s), with the soft start's feed-forward lead
        and no integration: a step of the target or of the force limit would overshoot (the
        proportional and integral terms on a large error) or dip (the bowl's decay pulls the
        phase, and the frequency, along)."""
        s = self.settings
        rise = s.target_bowl_acceleration - from_amplitude
        duration = s.soft_start_s * abs(rise) / s.target_bowl_acceleration
        self._ramp = (now_s, from_amplitude, duration) if duration > 0.0 else None

    def _band(self, frequency_hz: float) -> float:
        lo, hi = self.settings.frequency_band
        return min(max(float(frequency_hz), lo), hi)

    def gain(self, frequency_hz: float) -> float:
        """The model's bowl vertical acceleration per newton at ``frequency_hz`` (m/s^2/N)."""
        return self.model.predict(float(frequency_hz), 1.0).acceleration[BOWL_VERTICAL]

    def phase_at(self, frequency_hz: float, model=None) -> float:
        """The model's phase of the bowl's vertical acceleration at ``frequency_hz`` (deg)."""
        return acceleration_phase_deg((model or self.model).predict(float(frequency_hz), 1.0))

    @property
    def model_resonance_hz(self) -> float:
        return float(self.model.natural_frequencies[self._mode])

    def target_phase_deg(self) -> float:
        """``phi*``: the phase at ``f_res (1 - offset)`` for the current model."""
        return self.phase_at(self.model_resonance_hz * (1.0 - self.settings.resonance_offset))

    def _mode_tau_s(self, mode: Optional[int] = None) -> float:
        """Time constant of a mode's envelope, ``1 / (zeta omega_n)`` (s); default the
        resonant one."""
        mode = self._mode if mode is None else mode
        zeta = float(self.model.basis.damping[mode])
        return 1.0 / (zeta * 2.0 * math.pi * float(self.model.natural_frequencies[mode]))

    def _phase_slope(self, frequency_hz: float) -> float:
        df = 1e-3 * frequency_hz
        return wrap_deg(self.phase_at(frequency_hz + df) - self.phase_at(frequency_hz - df)) \
            / (2 * df)

    # ------------------------------------------------------------------ measurements
    def on_measurement(self, now_s: float, amplitude: float, phase_deg: float
                       ) -> Optional[Command]:
        """One lock-in measurement at ``now_s`` (feeder clock, s): the command to send now,
        or None (commands go out at ``command_rate``). A ``now_s`` earlier than the last
        measurement's is a restarted feeder: the controller restarts (a new search). A
        measurement that is not finite (a NaN amplitude or phase) is missing: counted and
        named in the status, nothing else changes (issue 25: 8 s of NaN held 92 N at OK
        "tracking"; the front end counts no measurement for the loss timeout either)."""
        if not (math.isfinite(amplitude) and math.isfinite(phase_deg)):
            self.nonfinite_in_a_row += 1
            return None
        self.nonfinite_in_a_row = 0
        if self._last_t is not None and now_s < self._last_t:
            self._restart(f"the feeder's clock went back from {self._last_t:.3f} s to "
                          f"{now_s:.3f} s (a restarted feeder)")
        dt = 0.0 if self._last_t is None else now_s - self._last_t
        self._last_t = now_s
        self.last_amplitude, self.last_phase_deg = float(amplitude), float(phase_deg)
        self.noise.add(amplitude, phase_deg)
        if self.state in (State.WAITING, State.LOST):
            self._begin_search(now_s)
        elif self.state is State.SEARCHING:
            self._search(now_s, amplitude)
        elif self.state is State.STARTING:
            self._start(now_s, amplitude, dt)
        elif self.state is not State.NO_RESONANCE:
            self._track(now_s, amplitude, phase_deg, dt)
        if now_s - self._last_command_s >= 1.0 / self.settings.command_rate - 1e-9:
            self._last_command_s = now_s
            return Command(self._band(self.frequency_hz), self.force_n)
        return None

    def _restart(self, reason: str) -> None:
        """Forget the feeder's time and what was measured: the next measurement starts a
        new search (its commands sent at once), then the soft start."""
        self._last_t = None
        self._last_command_s = -math.inf
        self._last_sent_s = -math.inf
        self._searches = 0
        self.noise.reset()
        self.resonance_found_hz = None
        self.state = State.WAITING
        self._restart_reason = reason

    def on_silence(self, silent_s: float) -> Optional[Command]:
        """``silent_s`` seconds since the last measurement (a clock that runs when the
        feeder's stops): past ``loss_timeout_s`` the state is ``lost`` and the force ramps
        down; the command to send (None: nothing to do)."""
        s = self.settings
        if (self.state in (State.WAITING, State.NO_RESONANCE)
                or silent_s < s.loss_timeout_s):
            return None
        if self.state is not State.LOST:
            self._force_at_loss = self.force_n
            self.state = State.LOST
            self.message = (f"measurement lost: none for {silent_s:.2f} s "
                            f"(loss_timeout_s {s.loss_timeout_s:g}"
                            f"{self._nonfinite_text(', the last ')}); ramping the force down "
                            f"from {self.force_n:.1f} N")
        fraction = max(0.0, 1.0 - (silent_s - s.loss_timeout_s) / s.ramp_down_s)
        self.force_n = self._force_at_loss * fraction
        return Command(self._band(self.frequency_hz), self.force_n)

    # ------------------------------------------------------------------ search
    def _no_resonance(self, reason: str) -> None:
        self.state = State.NO_RESONANCE
        self.message = reason + "; drive off"
        self.force_n = 0.0
        self.frequency_hz = self._band(self.frequency_hz)

    def _begin_search(self, now_s: float) -> None:
        lo, hi = self.settings.frequency_band
        if not self._start_search_range():
            self._no_resonance(
                f"no natural frequency of the model in frequency_band {lo:g}-{hi:g} Hz "
                f"(modes {', '.join(f'{f:.2f}' for f in self._modes())} Hz)")
            return
        self.state = State.SEARCHING
        lo, hi = self.search_band
        self.message = (f"searching the resonance {lo:.2f}-{hi:.2f} Hz at "
                        f"{self.settings.search_force:g} N")
        if self._restart_reason:
            self.message = f"{self._restart_reason}: restarting; {self.message}"
            self._restart_reason = ""
        self.quality_warning = self._estimate_warning = self._band_warning = ""
        self._fresh_estimate = False   # none since this search: nothing to send
        self._search_t0 = now_s
        self._sweep = []          # (frequency, amplitude), up then down
        self._peaks = []
        self._direction = +1
        self.frequency_hz = lo
        self.force_n = self.settings.search_force

    def _search(self, now_s: float, amplitude: float) -> None:
        s = self.settings
        lo, hi = self.search_band
        elapsed = now_s - self._search_t0 - s.search_settle_s
        if elapsed < 0.0:
            return
        # Record the frequency this measurement belongs to: the command in force.
        self._sweep.append((self.frequency_hz, amplitude))
        if self._direction > 0:
            f = lo + s.search_rate * elapsed
            if f >= hi:
                self._peaks.append(_peak(self._sweep))
                self._peak_amplitudes = [_peak_amplitude(self._sweep)]
                self._sweep, self._direction = [], -1
                self._search_t0 = now_s - s.search_settle_s
                f = hi
        else:
            f = hi - s.search_rate * elapsed
            if f <= lo:
                self._peaks.append(_peak(self._sweep))
                self._peak_amplitudes.append(_peak_amplitude(self._sweep))
                self._finish_search(now_s)
                return
        self.frequency_hz = min(max(f, lo), hi)

    def search_problem(self) -> str:
        """Why the last search's sweeps are no resonance ('' when they are plausible)."""
        s = self.settings
        lo, hi = self.search_band
        edge = 0.02 * (hi - lo)
        up, down = self._peaks
        peak = min(self._peak_amplitudes)
        sigma = self.noise.sigma
        if sigma is not None and peak < SEARCH_MIN_SNR * sigma:
            # first: in noise like this the peaks' frequencies mean nothing
            return (f"peak amplitude {peak:.3g} m/s^2 below {SEARCH_MIN_SNR:g} x the "
                    f"measurement noise {sigma:.3g} m/s^2")
        if any(not (lo + edge < p < hi - edge) for p in self._peaks):
            return f"sweep peaks {up:.3f}, {down:.3f} Hz at the band's edge"
        f_mid = 0.5 * (up + down)
        mode = int(np.argmin(np.abs(np.asarray(self.model.natural_frequencies) - f_mid)))
        f_n = float(self.model.natural_frequencies[mode])
        zeta = float(self.model.basis.damping[mode])
        tolerance = 2.0 * zeta * f_n + 4.0 * s.search_rate * self._mode_tau_s(mode)
        if abs(up - down) > tolerance:
            return (f"sweep peaks {up:.3f}, {down:.3f} Hz disagree by more than "
                    f"{tolerance:.2f} Hz")
        expected = self.gain(f_mid) * s.search_force
        if not expected / SEARCH_GAIN_FACTOR <= peak <= expected * SEARCH_GAIN_FACTOR:
            return (f"peak amplitude {peak:.3g} m/s^2 where the model gives {expected:.3g} "
                    f"m/s^2 at {s.search_force:g} N (no drive? a wrong sensor scale?)")
        return ""

    def _finish_search(self, now_s: float) -> None:
        self._last_peaks = list(self._peaks)
        problem = self.search_problem()
        if problem:
            self._searches += 1
            if self._searches >= self.settings.max_searches:
                self._no_resonance(f"no plausible resonance in {self._searches} searches "
                                   f"(last: {problem})")
                return
            self._begin_search(now_s)
            self.message += f" (again: {problem}; search {self._searches + 1})"
            return
        self._searches = 0
        f_res = 0.5 * (self._peaks[0] + self._peaks[1])
        self.resonance_found_hz = f_res
        modes = np.asarray(self.model.natural_frequencies)
        self._mode = int(np.argmin(np.abs(modes - f_res)))
        wanted = f_res * (1.0 - self.settings.resonance_offset)
        self.operating_hz = self._band(wanted)
        self.state = State.STARTING
        self.message = (f"resonance found at {f_res:.3f} Hz (sweeps up {self._peaks[0]:.3f}, "
                        f"down {self._peaks[1]:.3f}); soft start to {self.operating_hz:.3f} Hz")
        if self.operating_hz != wanted:
            lo, hi = self.settings.frequency_band
            self._band_warning = (f"operating point {wanted:.3f} Hz outside frequency_band "
                                  f"{lo:g}-{hi:g} Hz: held at {self.operating_hz:g} Hz")
        self._start_t0 = now_s
        self._start_f0 = self.frequency_hz
        self._start_a0 = min(self.last_amplitude, self.settings.target_bowl_acceleration)
        self._integral = 0.0
        self._limited_since = None
        self._ramp = None

    def resume(self, now_s: float, amplitude: float) -> bool:
        """Soft-start again at the tracked operating point after a stop (track control).

        No new search: the frequency is held at ``operating_hz``, the amplitude
        set-point ramps over ``soft_start_s`` from ``amplitude`` (the bowl's, measured now)
        to the target, as the soft start after a search does. The measurements of before the
        stop are forgotten (their noise estimate and time).

        Parameters
        ----------
        now_s : float
            The feeder clock (s).
        amplitude : float
            The bowl's vertical acceleration measured now (m/s^2).

        Returns
        -------
        bool
            False (nothing done) when no search has found an operating point yet.
        """
        if self.operating_hz is None:
            return False
        self.noise.reset()
        self._last_t = None
        self._last_command_s = -math.inf
        self.state = State.STARTING
        self.message = (f"soft start at the tracked operating point {self.operating_hz:.3f} Hz "
                        "(no search)")
        self.frequency_hz = self.operating_hz
        self.last_amplitude = float(amplitude)
        self._start_t0 = now_s
        self._start_f0 = self.operating_hz
        self._start_a0 = min(max(float(amplitude), 0.0), self.settings.target_bowl_acceleration)
        self._integral = 0.0
        self._limited_since = None
        self._ramp = None
        return True

    def _peaks_text(self) -> str:
        return ", ".join(f"{p:.3f}" for p in self._last_peaks)

    # ------------------------------------------------------------------ soft start
    def _start(self, now_s: float, amplitude: float, dt: float) -> None:
        s = self.settings
        x = 1.0 if s.soft_start_s == 0 else min(1.0, (now_s - self._start_t0) / s.soft_start_s)
        self.frequency_hz = self._start_f0 + (self.operating_hz - self._start_f0) * x
        rise = s.target_bowl_acceleration - self._start_a0
        setpoint = self._start_a0 + rise * x
        # The bowl's amplitude follows the force with the resonant mode's time constant
        # tau = 1 / (zeta omega): the feed-forward of a ramp leads by tau (A + tau A'), and
        # there is no integration (integrating the ramp's lag would overshoot at its end).
        lead = 0.0 if x >= 1.0 or s.soft_start_s == 0 else self._mode_tau_s() * rise / s.soft_start_s
        self._amplitude_loop(setpoint, amplitude, dt, now_s, integrate=False, lead=lead)
        if x >= 1.0:
            self.state = State.TRACKING
            self.message = f"tracking {s.target_bowl_acceleration:g} m/s^2"
            self._phase_avg = None
            self._last_estimate_s = now_s
            self._tracking_since = now_s
            self._frequency_history = collections.deque()

    # ------------------------------------------------------------------ tracking
    def _amplitude_loop(self, setpoint: float, amplitude: float, dt: float, now_s: float,
                        integrate: bool = True, lead: float = 0.0) -> bool:
        s = self.settings
        g = self.gain(self.frequency_hz)
        error = setpoint - amplitude
        if integrate:
            self._integral += s.amplitude_ki * error * dt
        demand = (setpoint + lead + s.amplitude_kp * error + self._integral) / g
        max_force = self.force_limit()
        limited = demand > max_force
        if limited:
            # anti-windup: at the limit the integrator holds the feed-forward's measured
            # error, F g - A_meas (what it would converge to at that force): the force stays
            # at the limit while the target is out of reach (demand = F_max + (1 + kp) e / g),
            # and a lower target or a higher limit takes over without a dip or a wound-up
            # integral to unwind
            self._integral = min(self._integral, max_force * g - amplitude)
        elif demand < 0.0:
            self._integral = max(self._integral, -setpoint - s.amplitude_kp * error)
        self.force_n = min(max(demand, 0.0), max_force)
        return limited

    def force_limit(self) -> float:
        """The largest force of one magnet the amplitude loop may command now (N):
        ``max_force`` (a voltage drive's limits lower it)."""
        return self.settings.max_force

    def _ramp_setpoint(self, now_s: float) -> tuple:
        """(set-point, feed-forward lead, integrate?) of the amplitude loop now."""
        s = self.settings
        if self._ramp is not None:
            t0, a0, duration = self._ramp
            x = (now_s - t0) / duration
            if x < 1.0:
                # a smooth step (3 x^2 - 2 x^3): its rate, and with it the feed-forward's
                # lead tau A', starts and ends at 0 (a linear ramp's lead would jump)
                rise = s.target_bowl_acceleration - a0
                rate = 6.0 * x * (1.0 - x) * rise / duration
                return (a0 + rise * x * x * (3.0 - 2.0 * x), self._mode_tau_s() * rate, False)
            self._ramp = None
        return s.target_bowl_acceleration, 0.0, True

    def _track(self, now_s: float, amplitude: float, phase_deg: float, dt: float) -> None:
        s = self.settings
        setpoint, lead, integrate = self._ramp_setpoint(now_s)
        limited = self._amplitude_loop(setpoint, amplitude, dt, now_s, integrate, lead)
        if limited:
            if self._limited_since is None:
                self._limited_since = now_s
            if (self.state is State.TRACKING and now_s - self._limited_since >= s.limit_hold_s):
                self.state = State.FORCE_LIMITED
        else:
            self._limited_since = None
            if self.state is State.FORCE_LIMITED:
                self.state = State.TRACKING
                self.message = f"tracking {s.target_bowl_acceleration:g} m/s^2"
        relative = self.noise.relative()
        if relative is not None and relative > s.max_relative_noise:
            self.quality_warning = (
                f"measurement quality: noise {self.noise.sigma:.3g} m/s^2 is "
                f"{100 * relative:.0f} % of the amplitude (max_relative_noise "
                f"{100 * s.max_relative_noise:g} %); frequency and load estimate held")
            return
        self.quality_warning = ""
        if not integrate:
            return   # ramping: the phase of a transient is not the operating point's; hold
        # frequency: integral action on the phase error, within the band
        target = self.target_phase_deg()
        error = wrap_deg(phase_deg - target)
        slope = self._phase_slope(self.frequency_hz)
        if slope < 0.0:
            f = self.frequency_hz - s.frequency_bandwidth * error / slope * dt
            self.frequency_hz = self._band(f)
        self.operating_hz = self.frequency_hz
        if s.estimate_load:
            self._estimate(now_s, phase_deg, dt, error)

    # ------------------------------------------------------------------ load estimate
    def _lagged_frequency(self, now_s: float) -> float:
        """The drive frequency the measurement at ``now_s`` reflects: the command of
        ``1/(zeta omega) + half a lock-in window`` ago (the bowl's envelope and the window
        lag the drive; while the phase loop moves the frequency, pairing the measured phase
        with the frequency now would read the lag as a load)."""
        history = self._frequency_history
        history.append((now_s, self.frequency_hz))
        lag = self._mode_tau_s() + 0.5 * DEFAULT_PERIODS / self.frequency_hz
        while len(history) > 2 and history[1][0] <= now_s - lag:
            history.popleft()
        t = now_s - lag
        if t <= history[0][0]:
            return history[0][1]
        times = [h[0] for h in history]
        return float(np.interp(t, times, [h[1] for h in history]))

    def _estimate(self, now_s: float, phase_deg: float, dt: float, phase_error: float) -> None:
        s = self.settings
        frequency = self._lagged_frequency(now_s)
        if now_s - self._tracking_since < ESTIMATE_SETTLE_S:
            return  # the frequency has just stopped ramping: the mode's transient is in it
        unit = cmath.exp(1j * math.radians(phase_deg))
        if self._phase_avg is None:
            self._phase_avg, self._freq_avg, self._averaged = unit, frequency, 1
            self._variance_factor = 1.0
        else:
            # a running mean until estimate_tau_s is covered, then a first-order low-pass: the
            # first estimate comes after ESTIMATE_SETTLE_S + estimate_period_s, not 2 tau
            self._averaged += 1
            a = max(min(1.0, dt / s.estimate_tau_s), 1.0 / self._averaged)
            self._phase_avg += a * (unit - self._phase_avg)
            self._freq_avg += a * (frequency - self._freq_avg)
            # variance of the mean of independent samples: 1/n for the running mean
            self._variance_factor = (1.0 - a) ** 2 * self._variance_factor + a * a
        first = self._averaged == ESTIMATE_FIRST_SAMPLES
        if not first and (self._averaged < ESTIMATE_FIRST_SAMPLES
                          or now_s - self._last_estimate_s < s.estimate_period_s):
            return
        self._last_estimate_s = now_s
        measured = math.degrees(cmath.phase(self._phase_avg))
        estimate = self.invert_phase(self._freq_avg, measured)
        if estimate is None:
            self._estimate_warning = (f"load estimate held at {self.parts_mass_estimate:.3f} "
                                      f"kg: no parts mass gives the phase {measured:.2f} deg")
            return
        error = self.estimate_error(estimate)
        if error is not None and error > s.estimate_max_error:
            self._estimate_warning = (
                f"load estimate held at {self.parts_mass_estimate:.3f} kg: {estimate:.3f} kg "
                f"+- {error:.2f} kg is less certain than estimate_max_error "
                f"{s.estimate_max_error:g} kg")
            return
        self._estimate_warning = ""
        self._fresh_estimate = True
        self.parts_mass_estimate = estimate
        self.parts_mass_error = error
        self.model = self._model_for(estimate)

    def estimate_error(self, parts_mass: float) -> Optional[float]:
        """The standard error of a load estimate at ``parts_mass`` (kg): the measured phase
        noise (the noise over the amplitude, rad) through the average, over the model's
        phase change per kilogram at the averaged frequency; None before the noise is known."""
        relative = self.noise.relative()
        if relative is None:
            return None
        phase_sigma = math.degrees(relative) * math.sqrt(self._variance_factor)
        dm = 0.05
        low, high = max(0.0, parts_mass - dm), parts_mass + dm
        slope = wrap_deg(self.phase_at(self._freq_avg, self._model_for(high))
                         - self.phase_at(self._freq_avg, self._model_for(low))) / (high - low)
        return math.inf if slope == 0.0 else phase_sigma / abs(slope)

    def invert_phase(self, frequency_hz: float, phase_deg: float) -> Optional[float]:
        """The parts mass (kg) for which the model's acceleration phase at ``frequency_hz`` is
        ``phase_deg``, or None when no parts mass in [0, 10 x bowl mass] gives it."""
        base = self._base_model

        def residual(mass):
            return wrap_deg(self.phase_at(frequency_hz, self._model_for(mass)) - phase_deg)
        guess = self.parts_mass_estimate
        high = 10.0 * base.params.bowl_mass
        for width in (1.0, 4.0, high):
            a, b = max(0.0, guess - width), min(high, guess + width)
            try:
                ra, rb = residual(a), residual(b)
            except Exception:  # noqa: BLE001 - a parts mass the parameters refuse
                continue
            if ra * rb <= 0.0 and abs(ra - rb) < 90.0:
                return float(brentq(residual, a, b, xtol=1e-3))
        return None

    def _model_for(self, parts_mass: float):
        """The model for a parts mass, on a 1 g grid, cached (a model costs ~0.5 ms; an
        estimate evaluates ~10, mostly the same ones as the last estimate's)."""
        key = round(parts_mass, 3)
        cache = self.__dict__.setdefault("_models", {})
        model = cache.get(key)
        if model is None:
            if len(cache) > 2000:
                cache.clear()
            model = cache[key] = self._base_model.with_parameters(parts_mass=key)
        return model

    def take_parameter_update(self, now_s: float) -> Optional[float]:
        """The parts mass to set on the prediction node now (None: in step already, or no
        estimate good enough)."""
        if (not self.settings.estimate_load or not self._fresh_estimate
                or self.state not in (State.TRACKING, State.FORCE_LIMITED)):
            return None
        if (abs(self.parts_mass_estimate - self._sent_parts_mass) >= self.settings.parameter_step
                and now_s - self._last_sent_s >= self.settings.estimate_period_s):
            self._sent_parts_mass = self.parts_mass_estimate
            self._last_sent_s = now_s
            return self.parts_mass_estimate
        return None

    # ------------------------------------------------------------------ status
    def _force_limited_text(self) -> str:
        s = self.settings
        return (f"force-limited: {s.target_bowl_acceleration:g} m/s^2 needs more than "
                f"max_force {s.max_force:g} N at {self.frequency_hz:.2f} Hz; holding "
                f"{self.force_n:.1f} N ({self.last_amplitude:.2f} m/s^2)")

    def _nonfinite_text(self, lead: str) -> str:
        """``lead`` + how many measurements in a row were not finite ('' for none)."""
        n = self.nonfinite_in_a_row
        return f"{lead}{n} not finite (NaN: missing)" if n else ""

    def status(self) -> Status:
        """The level, one line for people (current values) and the key values."""
        s = self.settings
        message = (self._force_limited_text() if self.state is State.FORCE_LIMITED
                   else self.message)
        level = LEVELS[self.state]
        if self.state is State.SEARCHING and self._searches > 0:
            level = Level.WARN   # the last search was implausible (the message says why)
        warnings = [w for w in (self._band_warning, self.quality_warning,
                                self._estimate_warning,
                                self._nonfinite_text("measurements missing: ")) if w]
        if warnings and self.state not in (State.LOST, State.NO_RESONANCE, State.WAITING):
            message = "; ".join([message] + warnings)
            level = max(level, Level.WARN)
        values = [("state", self.state.value),
                  ("drive_frequency_hz", f"{self.frequency_hz:.6g}"),
                  ("magnet_force_n", f"{self.force_n:.6g}"),
                  ("target_bowl_acceleration_m_s2", f"{s.target_bowl_acceleration:g}"),
                  ("measured_bowl_acceleration_m_s2", f"{self.last_amplitude:.6g}"),
                  ("measured_phase_deg", f"{self.last_phase_deg:.4f}"),
                  ("parts_mass_estimate_kg", f"{self.parts_mass_estimate:.4f}")]
        if self.parts_mass_error is not None:
            values.append(("parts_mass_error_kg", f"{self.parts_mass_error:.4f}"))
        if self.noise.sigma is not None:
            values.append(("measurement_noise_m_s2", f"{self.noise.sigma:.4g}"))
        if self.resonance_found_hz is not None:
            values.append(("resonance_found_hz", f"{self.resonance_found_hz:.4f}"))
        return Status(Level(level), message, tuple(values))


def _peak_amplitude(sweep) -> float:
    """The largest 5-point moving average of a sweep's amplitudes (m/s^2)."""
    a = np.array([p[1] for p in sweep])
    if a.size < 5:
        return float(a.max()) if a.size else math.nan
    return float(np.max(np.convolve(a, np.ones(5) / 5, mode="valid")))


def _peak(sweep) -> float:
    """The frequency of the largest amplitude of a sweep: a parabola through the moving
    average's points within 0.3 Hz of its maximum."""
    f = np.array([p[0] for p in sweep])
    a = np.array([p[1] for p in sweep])
    if f.size < 5:
        return float(f[np.argmax(a)]) if f.size else math.nan
    k = 5
    smooth = np.convolve(a, np.ones(k) / k, mode="same")
    i = int(np.argmax(smooth[k:-k])) + k if f.size > 2 * k + 1 else int(np.argmax(smooth))
    near = np.abs(f - f[i]) <= 0.3
    if near.sum() >= 5 and np.ptp(f[near]) > 0:
        c2, c1, _ = np.polyfit(f[near] - f[i], a[near], 2)
        if c2 < 0:
            offset = -c1 / (2 * c2)
            if abs(offset) <= 0.3:
                return float(f[i] + offset)
    return float(f[i])


#: The controller's actuators (``output``): the magnet force or the supply voltage.
OUTPUTS = ("force", "voltage")


def check_voltage_settings(settings) -> None:
    """The voltage output's keys of :class:`~feeder_model.control.controller.ControllerSettings`.

    Raises
    ------
    FeederConfigError
        One line naming the key, its value and the reason.
    """
    from feeder_model.electromagnet.coil import MAX_SUPPLY_VOLTAGE_V, check_firing_angle
    if settings.output not in OUTPUTS:
        raise FeederConfigError(f"output={settings.output!r}: must be one of "
                                f"{', '.join(OUTPUTS)}")
    if not 0.0 <= settings.max_voltage <= MAX_SUPPLY_VOLTAGE_V:
        raise FeederConfigError(f"max_voltage={settings.max_voltage!r}: must be in "
                                f"[0, {MAX_SUPPLY_VOLTAGE_V:g}] V (0: supply_voltage)")
    if not (settings.max_current >= 0.0 and math.isfinite(settings.max_current)):
        raise FeederConfigError(f"max_current={settings.max_current!r}: must be >= 0 A RMS "
                                "(0: no limit)")
    if not 0.0 <= settings.hammering_margin <= 0.05:
        raise FeederConfigError(f"hammering_margin={settings.hammering_margin!r}: must be in "
                                "[0, 0.05] m (0: 10 % of air_gap)")
    try:
        check_firing_angle(settings.firing_angle_deg)
    except FeederModelError as exc:
        raise FeederConfigError(str(exc)) from None
