"""Drive tuning by the supply voltage: the voltage and frequency that reach a target, no strike.

At each frequency of a grid over the band the supply voltage amplitude that gives the target
steady-state peak of a bowl acceleration is found by a power-law secant (the force grows about
as ``U^2``: ``U <- U sqrt(target / a(U))``, then secant steps in ``log U``), each evaluation a
:meth:`~feeder_model.model.FeederModel.supply_steady_state`. A drive is refused when it
hammers or leaves less than ``hammering_margin`` (a fraction of ``air_gap``) between the least
gap and the stop, when it needs more than ``max_voltage``, when its flux density exceeds
``saturation_flux_density``, or when it is closer than
``min_margin`` to a natural frequency (the vibration frequency: ``f`` half-wave, ``2 f``
full-wave). The tuned drive is the feasible one with the least voltage.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from feeder_model.analysis.errors import AnalysisError
from feeder_model.analysis.tuning import (DEFAULT_MIN_MARGIN, DEFAULT_QUANTITY, DEFAULT_TARGET,
                                          TARGET_QUANTITIES, check_band)
from feeder_model.core.drive import check_frequency
from feeder_model.core.errors import FeederModelError
from feeder_model.electromagnet.coil import MAX_SUPPLY_VOLTAGE_V, vibration_frequency_hz

#: Default least distance from the least gap to the stop, as a fraction of ``air_gap``.
DEFAULT_HAMMERING_MARGIN = 0.1
DEFAULT_VOLTAGE_POINTS = 41
#: Relative tolerance of the target acceleration reached.
TARGET_TOLERANCE = 1e-4
MAX_SECANT_STEPS = 30


@dataclass(frozen=True)
class VoltagePoint:
    """One candidate drive: frequency, the voltage reaching the target, and its state.

    Attributes
    ----------
    frequency_hz : float
        Supply frequency.
    supply_voltage_v : float or None
        Amplitude reaching the target (None: not reachable up to the voltage limit).
    min_air_gap_m : float or None
        Least gap at that voltage.
    hammering : bool
    margin : float
        Relative distance of the vibration frequency to the nearest natural frequency.
    feasible : bool
    reason : str
        Why a drive is refused ("" when feasible).
    steady : SupplySteadyState or None
    """

    frequency_hz: float
    supply_voltage_v: Optional[float]
    min_air_gap_m: Optional[float]
    hammering: bool
    margin: float
    feasible: bool
    reason: str
    steady: object = None

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "supply_voltage_v": self.supply_voltage_v,
                "min_air_gap_m": self.min_air_gap_m, "hammering": self.hammering,
                "margin": self.margin, "feasible": self.feasible, "reason": self.reason}


@dataclass(frozen=True)
class VoltageTuningResult:
    """The tuned supply and the points of the band.

    Attributes
    ----------
    quantity : str
    target : float
    band_hz : tuple
    waveform : str
    firing_angle_deg : float
    best : VoltagePoint
    table : tuple of VoltagePoint
    """

    quantity: str
    target: float
    band_hz: tuple
    waveform: str
    firing_angle_deg: float
    best: VoltagePoint
    table: tuple

    def to_dict(self) -> dict:
        return {"quantity": self.quantity, "target": self.target, "band_hz": list(self.band_hz),
                "waveform": self.waveform, "firing_angle_deg": self.firing_angle_deg,
                "best": {**self.best.to_dict(), "steady_state": self.best.steady.to_dict()},
                "table": [p.to_dict() for p in self.table]}


def voltage_for_target(model, frequency_hz: float, target: float, quantity: str,
                       waveform: str, firing_angle_deg: float, max_voltage: float):
    """``(U, steady)``: the voltage amplitude whose steady ``quantity`` peak is ``target``.

    ``(None, steady at max_voltage)`` when even ``max_voltage`` does not reach it.
    """
    def evaluate(voltage):
        with warnings.catch_warnings():  # saturation: a refusal of tune_voltage, not a warning
            warnings.simplefilter("ignore", RuntimeWarning)
            steady = model.supply_steady_state(frequency_hz, voltage, waveform=waveform,
                                               firing_angle_deg=firing_angle_deg)
        return steady.accelerations[quantity], steady

    top, steady_top = evaluate(max_voltage)
    if top < target * (1.0 - TARGET_TOLERANCE):
        return None, steady_top
    u_prev, a_prev = max_voltage, top
    u = max_voltage * math.sqrt(target / top)
    for _ in range(MAX_SECANT_STEPS):
        a, steady = evaluate(u)
        if abs(a / target - 1.0) <= TARGET_TOLERANCE:
            return u, steady
        slope = (math.log(a) - math.log(a_prev)) / (math.log(u) - math.log(u_prev)) \
            if u != u_prev and a > 0 and a_prev > 0 else 2.0
        slope = slope if slope > 0.2 else 2.0
        u_prev, a_prev = u, a
        u = min(max_voltage, u * math.exp((math.log(target) - math.log(a)) / slope))
    return u, steady


def _check_band(band) -> tuple:
    """The band as :func:`check_band` checks it, or one frequency given twice (mains)."""
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise AnalysisError(f"band={band!r}: must be two frequencies LO HI (Hz)") from None
    if lo == hi:
        try:
            return check_frequency(lo), check_frequency(hi)
        except FeederModelError as exc:
            raise AnalysisError(str(exc)) from None
    return check_band(band)


def tune_voltage(model, band, target: float = DEFAULT_TARGET, quantity: str = DEFAULT_QUANTITY,
                 waveform: str = "half_wave", firing_angle_deg: float = 0.0,
                 max_voltage: Optional[float] = None, min_margin: float = DEFAULT_MIN_MARGIN,
                 hammering_margin: float = DEFAULT_HAMMERING_MARGIN,
                 points: int = DEFAULT_VOLTAGE_POINTS) -> VoltageTuningResult:
    """The supply voltage and frequency in ``band`` that reach ``target`` without a strike.

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    band : (float, float)
        Supply frequency band (Hz); ``(50, 50)`` for a mains feeder.
    target : float
        Steady-state peak of ``quantity`` (m/s^2 or rad/s^2).
    quantity : str
        A ``bowl_*`` acceleration.
    waveform, firing_angle_deg
        The supply (see :meth:`FeederModel.supply_steady_state`).
    max_voltage : float, optional
        Largest voltage amplitude (V); default the feeder's ``supply_voltage``, as the
        controller's ``max_voltage`` 0: a mains controller cannot exceed its mains (issue 25
        item 25: four times it proposed 685 V on a 230 V-mains feeder). Give it to tune for an
        inverter or a transformer above the mains.
    min_margin : float
        Least relative distance of the vibration frequency to every natural frequency.
    hammering_margin : float
        Least distance from the least gap to the stop, fraction of ``air_gap``.
    points : int
        Frequencies of the grid over the band (1 when the band is one frequency).

    Raises
    ------
    AnalysisError
        For bad inputs, or when no drive of the band reaches the target safely (the message
        says why the nearest candidates were refused).
    """
    lo, hi = _check_band(band)
    if quantity not in TARGET_QUANTITIES:
        raise AnalysisError(f"quantity={quantity!r}: must be one of "
                            f"{', '.join(TARGET_QUANTITIES)}")
    if not (isinstance(target, (int, float)) and math.isfinite(target) and target > 0):
        raise AnalysisError(f"target={target!r}: must be a positive number (m/s^2)")
    if not (isinstance(hammering_margin, (int, float)) and 0 <= hammering_margin < 1):
        raise AnalysisError(f"hammering_margin={hammering_margin!r}: must be in [0, 1)")
    params = model.params
    try:
        if max_voltage is None:
            from feeder_model.electromagnet.coil import coil_from_parameters
            coil_from_parameters(params)
            max_voltage = float(params.supply_voltage)
        if not (isinstance(max_voltage, (int, float)) and math.isfinite(max_voltage)
                and 0 < max_voltage <= MAX_SUPPLY_VOLTAGE_V):
            raise AnalysisError(f"max_voltage={max_voltage!r}: must be in "
                                f"(0, {MAX_SUPPLY_VOLTAGE_V:g}] V")
        grid = np.array([lo]) if hi == lo else np.linspace(lo, hi, int(points))
        natural = np.asarray(model.natural_frequencies)
        stop_limit = params.gap_stop_m + hammering_margin * params.air_gap
        table = []
        for f in grid:
            f = float(f)
            margin = float(np.min(np.abs(vibration_frequency_hz(waveform, f) - natural)
                                  / natural))
            voltage, steady = voltage_for_target(model, f, float(target), quantity, waveform,
                                                 firing_angle_deg, float(max_voltage))
            reason = ""
            if voltage is None:
                reason = f"needs more than max_voltage {max_voltage:g} V"
            elif steady.hammering:
                reason = "hammers"
            elif steady.min_air_gap_m < stop_limit:
                reason = (f"least gap {steady.min_air_gap_m * 1e3:.3f} mm within the hammering "
                          f"margin ({stop_limit * 1e3:.3f} mm)")
            elif steady.saturated:
                reason = (f"flux density {steady.flux_density_peak_t:.2f} T above "
                          "saturation_flux_density")
            elif margin < min_margin:
                reason = f"{100 * margin:.1f} % from a natural frequency"
            table.append(VoltagePoint(
                frequency_hz=f, supply_voltage_v=voltage,
                min_air_gap_m=None if steady is None else steady.min_air_gap_m,
                hammering=bool(steady.hammering), margin=margin, feasible=not reason,
                reason=reason, steady=steady))
    except FeederModelError as exc:
        if isinstance(exc, AnalysisError):
            raise
        raise AnalysisError(str(exc)) from None
    feasible = [p for p in table if p.feasible]
    if not feasible:
        reasons = sorted({p.reason for p in table})
        raise AnalysisError(f"target={target:g}: no drive in {lo:g}-{hi:g} Hz reaches "
                            f"{quantity} = {target:g} safely: {'; '.join(reasons)}")
    best = min(feasible, key=lambda p: p.supply_voltage_v)
    return VoltageTuningResult(quantity=quantity, target=float(target), band_hz=(lo, hi),
                               waveform=waveform, firing_angle_deg=float(firing_angle_deg),
                               best=best, table=tuple(table))
