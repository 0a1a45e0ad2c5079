"""The reference controller on a supply voltage (``feeder_controller_node``, ``output: voltage``).

Pure Python (no ROS). :class:`VoltageController` is the
:class:`~feeder_model.control.controller.Controller` (the same search, soft start, amplitude
and resonance tracking and load estimate, in the equivalent force of one magnet: the first
harmonic ``F_1`` of its force, which ``predict`` takes as ``magnet_force``) whose actuator is
the supply voltage amplitude ``U`` of a half-wave supply (V). The model check
(:class:`SupplyModelCheck`: the steady state of
:func:`~feeder_model.electromagnet.steady_state.periodic_supply_solution` at the operating
point, a few ms) translates between the two:

* ``F_1 = kappa U^2``: the force's first harmonic grows as the square of the voltage (the
  circuit is linear in the flux; the moving gap bends it by under 1 % up to the BFV's
  mains voltage); ``kappa`` from the steady state at the operating frequency and a voltage
  near the command's (recomputed past :data:`POINT_FREQUENCY_STEP_HZ` or a relative
  :data:`POINT_VOLTAGE_STEP` of the voltage, or for a new model: a new load estimate). The
  amplitude loop's integral removes what is left of the model's error.
* The measured phase is relative to the supply voltage (the lock-in's reference): the model's
  phase of ``F_1`` relative to ``U cos(2 pi f t)`` (about -86 deg for the BFV's coil) is
  subtracted before the controller sees it, so the resonance tracking and the load estimate
  work on the phase relative to the force as with a force drive.

The voltage command never exceeds the least of

* ``max_voltage`` ("voltage-limited");
* the **gap limit**: the largest voltage whose steady least air gap stays ``hammering_margin``
  away from ``gap_stop`` (a secant solve in ``log U`` on the model, recomputed when the
  frequency moves by :data:`GAP_FREQUENCY_STEP_HZ` or the model changes, only while the
  command comes within :data:`GAP_CHECK_FRACTION` of its estimate) ("gap-limited": the
  controller holds the amplitude the gap allows instead of reaching the stop);
* the **current limit**: ``max_current / r`` with ``r`` the larger of the measured
  ``I_rms / U`` (measurement/coil_current over the voltage in force) and the model's
  steady ratio (the coil's delay makes a measurement during a rise read low)
  ("current-limited");
* ``max_force`` as the equivalent force ("force-limited").

The amplitude loop clamps at the force ``kappa U_cap^2`` of the binding limit (anti-windup
as at ``max_force``) and after ``limit_hold_s`` the state says which limit holds (WARN with
the current values).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, replace
from typing import NamedTuple, Optional

from feeder_model.control.controller import Command, Controller, State
from feeder_model.sensing.lockin import wrap_deg
from feeder_model.core.status import Status

#: The operating point's steady state is reused within this drive frequency change (Hz) ...
POINT_FREQUENCY_STEP_HZ = 0.05
#: ... and this relative change of the voltage.
POINT_VOLTAGE_STEP = 0.1
#: The gap limit is recomputed past this drive frequency change (Hz): near the resonance the
#: closure's amplitude moves ~0.7 %/0.01 Hz, 0.3 % of the limit's voltage.
GAP_FREQUENCY_STEP_HZ = 0.01
#: The exact gap limit is solved for only once the command reaches this fraction of its
#: ``U^2`` estimate (far below it, the estimate caps nothing the loop asks for).
GAP_CHECK_FRACTION = 0.8
#: The secant solve stops within this relative error of the allowed closure.
GAP_TOLERANCE = 1e-3
GAP_MAX_EVALUATIONS = 12
#: Fraction of air_gap of the default hammering margin (as feeder_model_node's).
DEFAULT_HAMMERING_FRACTION = 0.1
LIMIT_STATES = ("voltage", "gap", "current", "force")


class VoltageCommand(NamedTuple):
    """A voltage drive command: frequency (Hz), the equivalent force of one magnet the
    controller asks for (N) and the supply voltage amplitude that gives it (V)."""

    frequency_hz: float
    magnet_force_n: float
    supply_voltage_v: float


@dataclass(frozen=True)
class OperatingPoint:
    """The model's steady state at one drive (half-wave supply, SI units).

    Attributes
    ----------
    frequency_hz, supply_voltage_v : float
    kappa : float
        ``F_1 / U^2`` (N/V^2).
    force_phase_deg : float
        Phase of ``F_1`` relative to the supply voltage ``U cos(2 pi f t)`` (deg).
    closure_m : float
        ``air_gap`` minus the least gap.
    current_ratio : float
        RMS current of one coil over ``U`` (A/V).
    """

    frequency_hz: float
    supply_voltage_v: float
    kappa: float
    force_phase_deg: float
    closure_m: float
    current_ratio: float


class SupplyModelCheck:
    """The model at the controller's operating point: force per volt squared, the force's
    phase, the gap limit (see the module docstring).

    Parameters
    ----------
    firing_angle_deg : float
        The supply's thyristor delay (deg).
    """

    def __init__(self, firing_angle_deg: float = 0.0):
        self.firing_angle_deg = float(firing_angle_deg)
        self._points = {}   # slot -> (model, OperatingPoint)
        self._gap = None   # (model, frequency_hz, threshold_m, voltage_v)
        #: Steady states solved so far (for the benchmark and the tests).
        self.evaluations = 0

    def evaluate(self, model, frequency_hz: float, supply_voltage_v: float) -> OperatingPoint:
        """The steady state at this drive (no cache)."""
        from feeder_model.electromagnet.steady_state import periodic_supply_solution
        import numpy as np
        self.evaluations += 1
        solution = periodic_supply_solution(model, frequency_hz, supply_voltage_v,
                                            "half_wave", self.firing_angle_deg)
        omega = 2.0 * math.pi * frequency_hz
        first = complex(solution.force_harmonics[1]) * cmath.exp(-1j * omega
                                                                 * solution.time_s[0])
        params = model.params
        return OperatingPoint(
            frequency_hz=frequency_hz, supply_voltage_v=supply_voltage_v,
            kappa=abs(first) / supply_voltage_v ** 2,
            force_phase_deg=math.degrees(cmath.phase(first)),
            closure_m=params.air_gap - float(np.min(solution.air_gap_m)),
            current_ratio=float(np.sqrt(np.mean(solution.current_a ** 2))) / supply_voltage_v)

    def point(self, model, frequency_hz: float, supply_voltage_v: float,
              slot: str = "command") -> OperatingPoint:
        """The operating point near this drive (cached within the steps of the module, one
        entry per ``slot``: the command's, the gap limit's)."""
        floor = 0.05 * (model.params.supply_voltage or 100.0)
        voltage = max(float(supply_voltage_v), floor)
        cached = self._points.get(slot)
        if (cached is None or cached[0] is not model
                or abs(cached[1].frequency_hz - frequency_hz) > POINT_FREQUENCY_STEP_HZ
                or abs(voltage / cached[1].supply_voltage_v - 1.0) > POINT_VOLTAGE_STEP):
            cached = self._points[slot] = (model, self.evaluate(model, frequency_hz, voltage))
        return cached[1]

    def gap_voltage(self, model, frequency_hz: float, threshold_m: float,
                    command_v: float) -> tuple:
        """``(U_gap, exact)``: the largest voltage whose least gap stays at or above
        ``threshold_m`` at ``frequency_hz`` (V), exact (solved) or the ``U^2`` estimate
        from an operating point while the command is far below it."""
        cached = self._gap
        if (cached is not None and cached[0] is model and cached[2] == threshold_m
                and abs(cached[1] - frequency_hz) <= GAP_FREQUENCY_STEP_HZ):
            return cached[3], True
        point = self.point(model, frequency_hz, command_v, slot="gap")
        allowed = model.params.air_gap - threshold_m
        estimate = point.supply_voltage_v * math.sqrt(allowed / max(point.closure_m, 1e-15))
        if command_v < GAP_CHECK_FRACTION * estimate:
            return estimate, False
        # the last limit is the better start (a frequency step away), unless no voltage was
        # seen safe there (0 V: no start for a secant in log U)
        start = (cached[3] if cached is not None and cached[0] is model and cached[3] > 0.0
                 else estimate)
        voltage = self._solve_gap(model, frequency_hz, allowed, start)
        self._gap = (model, frequency_hz, threshold_m, voltage)
        return voltage, True

    def _solve_gap(self, model, frequency_hz: float, allowed_m: float, start_v: float) -> float:
        """Secant in ``(log U, log closure)``; the largest evaluated voltage whose closure is
        within the allowed one (the limit is never above a voltage that was seen to close
        the gap too far)."""
        from feeder_model.electromagnet.coil import MAX_SUPPLY_VOLTAGE_V
        best_ok = 0.0
        points = []
        voltage = min(start_v, MAX_SUPPLY_VOLTAGE_V)
        for _ in range(GAP_MAX_EVALUATIONS):
            closure = self.evaluate(model, frequency_hz, voltage).closure_m
            if closure <= allowed_m:
                best_ok = max(best_ok, voltage)
                if closure >= allowed_m * (1.0 - GAP_TOLERANCE):
                    return voltage
            points.append((math.log(voltage), math.log(max(closure, 1e-15))))
            if len(points) >= 2:
                (x0, y0), (x1, y1) = points[-2], points[-1]
                slope = (y1 - y0) / (x1 - x0) if x1 != x0 else 2.0
                slope = min(max(slope, 0.5), 20.0)
            else:
                slope = 2.0   # the closure grows as U^2 at first
            step = (math.log(allowed_m) - points[-1][1]) / slope
            voltage = min(math.exp(points[-1][0] + max(min(step, 1.0), -1.0)),
                          MAX_SUPPLY_VOLTAGE_V)
        return best_ok


class VoltageController(Controller):
    """The reference controller commanding a supply voltage (see the module docstring).

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    settings : ControllerSettings
        ``output`` ``voltage``.

    Raises
    ------
    FeederConfigError
        Without the coil parameters.
    """

    def __init__(self, model, settings=None):
        from feeder_model.electromagnet.coil import coil_from_parameters
        coil_from_parameters(model.params)
        super().__init__(model, settings)
        self.check = SupplyModelCheck(self.settings.firing_angle_deg)
        #: The voltage amplitude last commanded (V) and the RMS coil current last measured (A).
        self.voltage_v = 0.0
        self.coil_current_a = math.nan
        #: The binding limit ("voltage", "gap", "current", "force") and its voltage (V).
        self.limit = "voltage"
        self.voltage_limit_v = math.inf
        self._gap_exact = False

    # ------------------------------------------------------------------ settings
    @property
    def max_voltage_v(self) -> float:
        """``max_voltage``, or the model's ``supply_voltage`` for 0 (V)."""
        return self.settings.max_voltage or float(self.model.params.supply_voltage)

    @property
    def gap_threshold_m(self) -> float:
        """The least gap the command keeps: ``gap_stop + hammering_margin`` (m)."""
        params = self.model.params
        margin = self.settings.hammering_margin or DEFAULT_HAMMERING_FRACTION * params.air_gap
        return params.gap_stop_m + margin

    # ------------------------------------------------------------------ inputs
    def on_coil_current(self, current_a: float) -> None:
        """The measured RMS current of one coil over the last drive period (A)."""
        value = float(current_a)
        if math.isfinite(value) and value >= 0.0:
            self.coil_current_a = value

    def on_measurement(self, now_s: float, amplitude: float, phase_deg: float):
        """As :meth:`Controller.on_measurement`, ``phase_deg`` relative to the supply voltage;
        the command is a :class:`VoltageCommand`."""
        if math.isfinite(phase_deg):
            point = self.check.point(self.model, self._band(self.frequency_hz), self.voltage_v)
            phase_deg = wrap_deg(phase_deg - point.force_phase_deg)
        return self._to_voltage(super().on_measurement(now_s, amplitude, phase_deg))

    def on_silence(self, silent_s: float):
        return self._to_voltage(super().on_silence(silent_s))

    # ------------------------------------------------------------------ limits
    def force_limit(self) -> float:
        """The equivalent force of the binding limit (N), ``kappa U_cap^2`` or max_force."""
        f = self._band(self.frequency_hz)
        point = self.check.point(self.model, f, self.voltage_v)
        caps = {"voltage": self.max_voltage_v}
        # the soft start moves the frequency to the operating point while the bowl's
        # amplitude builds up (time constant 1/(zeta omega)): the limit there, nearer the
        # resonance, holds from the start (the one on the way would be passed dynamically)
        f_gap = self.operating_hz if self.state is State.STARTING else f
        caps["gap"], self._gap_exact = self.check.gap_voltage(
            self.model, self._band(f_gap), self.gap_threshold_m, self.voltage_v)
        s = self.settings
        if s.max_current > 0.0:
            ratio = point.current_ratio
            if self.voltage_v > 0.0 and math.isfinite(self.coil_current_a):
                ratio = max(ratio, self.coil_current_a / self.voltage_v)
            caps["current"] = s.max_current / ratio
        self.limit = min(caps, key=caps.get)
        self.voltage_limit_v = caps[self.limit]
        force = point.kappa * self.voltage_limit_v ** 2
        if s.max_force < force:
            self.limit = "force"
            return s.max_force
        return force

    def voltage_for_force(self, frequency_hz: float, force_n: float) -> float:
        """The supply voltage amplitude (V) whose force has the first harmonic ``force_n``
        (N) at ``frequency_hz``: ``sqrt(F / kappa)``, kappa at the operating point near the
        voltage in force; not limited."""
        force = max(0.0, float(force_n))
        point = self.check.point(self.model, frequency_hz, self.voltage_v)
        return math.sqrt(force / point.kappa) if force > 0.0 else 0.0

    def _to_voltage(self, command: Optional[Command]) -> Optional[VoltageCommand]:
        if command is None:
            return None
        f = command.frequency_hz
        force = max(0.0, float(command.magnet_force_n))
        cap = min(self.max_voltage_v, self.voltage_limit_v)
        self.voltage_v = min(self.voltage_for_force(f, force), cap)
        return VoltageCommand(f, force, self.voltage_v)

    # ------------------------------------------------------------------ status
    def _force_limited_text(self) -> str:
        s = self.settings
        target = s.target_bowl_acceleration
        held = (f"holding {self.voltage_v:.1f} V ({self.last_amplitude:.2f} m/s^2, "
                f"{self.force_n:.1f} N equivalent) at {self.frequency_hz:.2f} Hz")
        if self.limit == "gap":
            return (f"gap-limited: {target:g} m/s^2 needs more than {self.voltage_limit_v:.1f} "
                    f"V, whose least air gap by the model is the "
                    f"{1e3 * self.gap_threshold_m:.3f} mm kept from the stop (gap_stop + "
                    f"hammering_margin); {held}")
        if self.limit == "current":
            return (f"current-limited: {target:g} m/s^2 needs more than max_current "
                    f"{s.max_current:g} A RMS (measured {self.coil_current_a:.3f} A); {held}")
        if self.limit == "voltage":
            return (f"voltage-limited: {target:g} m/s^2 needs more than max_voltage "
                    f"{self.max_voltage_v:g} V; {held}")
        return super()._force_limited_text()

    def status(self) -> Status:
        """:meth:`Controller.status`, the limit's name as the state and the drive's values."""
        status = super().status()
        values = list(status.values)
        if self.state is State.FORCE_LIMITED:
            values[0] = ("state", f"{self.limit}-limited")
        values += [("supply_voltage_v", f"{self.voltage_v:.6g}"),
                   ("voltage_limit_v", f"{self.voltage_limit_v:.6g}"),
                   ("limit", self.limit),
                   ("coil_current_rms_a", f"{self.coil_current_a:.6g}")]
        return replace(status, values=tuple(values))


def make_controller(model, settings=None) -> Controller:
    """The controller of ``settings.output``: force or supply voltage."""
    if settings is not None and settings.output == "voltage":
        return VoltageController(model, settings)
    return Controller(model, settings)
