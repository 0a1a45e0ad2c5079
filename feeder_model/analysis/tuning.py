"""Drive tuning: the drive frequency and magnet force that reach a target bowl acceleration.

The model is linear, so at each drive frequency ``f`` the magnet force needed is
``F(f) = target / (response per newton at f)`` and every other quantity scales with it: tuning
is a one-dimensional search over the magnets' frequency band (a dense grid, then a bounded
scalar refinement around the best grid point).

Objectives
----------
``floor-force`` (default)
    Least floor force, ``sqrt(F_v^2 + F_t^2)`` of the vertical and tangential forces the paper
    reports. At a given drive frequency the floor force per unit of bowl acceleration is set by
    the momentum balance of base and bowl (base mass, inertia and mounts), and it falls as the drive
    frequency rises above the mount modes; so this objective prefers high frequencies.
``magnet-force``
    Least magnet force: the frequency closest to a resonance the constraints allow.

Constraints and robustness
--------------------------
* ``max_force``: the magnets' force amplitude limit (N, zero-to-peak).
* ``max_load_effect`` (optional): the largest allowed relative change of the target
  acceleration under the +/-X % load change below.
* ``min_margin``: the least relative distance ``|f - f_j| / f_j`` to every natural frequency.
  Near a resonance a small change of the load shifts the mode and the bowl acceleration
  changes a lot; the result reports this as the bowl acceleration's change for a +/-X %
  change of the parts mass (``load_change``), at the tuned frequency and force. The parts
  carry inertia too: a parts-mass change ``dm`` also changes the bowl inertia by
  ``dm r^2``, with ``r`` = ``load_radius`` (default the spring radius ``r_p``: parts on the
  track at the bowl wall; 0 changes the mass only).

Target quantity: by default ``bowl_vertical``, the bowl's vertical acceleration, because it
decides whether parts leave the track (throw number ``a_v / g``); near mode 3 the bowl's
tangential acceleration follows in a nearly fixed ratio. Any ``bowl_*`` acceleration can be
chosen. All amplitudes are zero-to-peak, SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import scipy.optimize

from feeder_model.analysis.errors import AnalysisError
from feeder_model.core.constants import STANDARD_GRAVITY
from feeder_model.core.drive import MAX_MAGNET_FORCE_N, MIN_MAGNET_FORCE_N, check_frequency
from feeder_model.core.errors import DriveCommandError
from feeder_model.core.outputs import ACCELERATION_KEYS, ACCELERATION_UNITS
from feeder_model.model import FeederModel

OBJECTIVES = ("floor-force", "magnet-force")
TARGET_QUANTITIES = tuple(k for k in ACCELERATION_KEYS if k.startswith("bowl_"))
DEFAULT_QUANTITY = "bowl_vertical"
#: Default target: 1 g zero-to-peak, the throw-number threshold of the vertical acceleration.
DEFAULT_TARGET = STANDARD_GRAVITY
DEFAULT_MIN_MARGIN = 0.03
DEFAULT_LOAD_CHANGE = 0.5
DEFAULT_POINTS = 4001


@dataclass(frozen=True)
class DrivePoint:
    """One candidate drive: frequency, the force reaching the target, and what it costs.

    Attributes
    ----------
    frequency_hz : float
    magnet_force_n : float
        Force amplitude of one magnet that gives exactly the target (N, zero-to-peak).
    floor_force : dict
        Zero-to-peak vertical and tangential floor forces (N) and the torque (N m).
    floor_force_total : float
        ``sqrt(vertical^2 + tangential^2)`` (N): the floor-force objective.
    nearest_mode : int
        Number (1-3) of the nearest natural frequency.
    margin : float
        ``|f - f_j| / f_j`` to the nearest natural frequency (fraction).
    margin_bandwidths : float or None
        The same distance in half-power half-bandwidths ``zeta_j f_j`` (None if ``zeta_j = 0``).
    load_effect : dict or None
        ``{"+X%": change, "-X%": change}``: relative change of the target acceleration when the
        parts mass changes by +/-X % at this frequency and force (None if the parts mass is 0).
    feasible : bool
        Meets ``max_force``, ``min_margin`` and ``max_load_effect``.
    """

    frequency_hz: float
    magnet_force_n: float
    floor_force: dict
    floor_force_total: float
    nearest_mode: int
    margin: float
    margin_bandwidths: Optional[float]
    load_effect: Optional[dict]
    feasible: bool

    @property
    def worst_load_effect(self) -> Optional[float]:
        """Largest ``|change|`` of the target acceleration over the +/- load changes."""
        if self.load_effect is None:
            return None
        return max(abs(v) for v in self.load_effect.values())

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "magnet_force_n": self.magnet_force_n,
                "floor_force": dict(self.floor_force),
                "floor_force_total": self.floor_force_total,
                "nearest_mode": self.nearest_mode, "margin": self.margin,
                "margin_bandwidths": self.margin_bandwidths,
                "load_effect": self.load_effect, "feasible": self.feasible}


@dataclass(frozen=True)
class TuningResult:
    """The tuned drive, the alternatives that show the trade-off, and an explanation.

    Attributes
    ----------
    quantity : str
        The target acceleration (a ``bowl_*`` key).
    target : float
        Its target amplitude (m/s^2 or rad/s^2, zero-to-peak).
    objective : str
    band_hz : tuple of float
    max_force_n : float or None
    min_margin : float
    max_load_effect : float or None
    load_change : float
        The parts-mass change of the robustness check (fraction).
    load_radius : float
        Radius of the parts' inertia change (m).
    natural_frequencies_hz : tuple of float
    best : DrivePoint
        The tuned drive.
    acceleration : dict
        All zero-to-peak accelerations at the tuned drive.
    alternatives : dict
        ``{label: DrivePoint}``: the other objective's optimum under the same constraints,
        and the least-force point ignoring the margin (the resonant drive).
    table : tuple of DrivePoint
        Evenly spaced points across the band, for the trade-off table.
    explanation : tuple of str
    """

    quantity: str
    target: float
    objective: str
    band_hz: tuple
    max_force_n: Optional[float]
    min_margin: float
    max_load_effect: Optional[float]
    load_change: float
    load_radius: float
    natural_frequencies_hz: tuple
    best: DrivePoint
    acceleration: dict
    alternatives: dict
    table: tuple
    explanation: tuple
    curves: dict = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return {
            "quantity": self.quantity, "target": self.target,
            "target_unit": dict(zip(ACCELERATION_KEYS, ACCELERATION_UNITS))[self.quantity],
            "objective": self.objective, "band_hz": list(self.band_hz),
            "max_force_n": self.max_force_n, "min_margin": self.min_margin,
            "max_load_effect": self.max_load_effect,
            "load_change": self.load_change, "load_radius_m": self.load_radius,
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
            "best": self.best.to_dict(), "acceleration": dict(self.acceleration),
            "alternatives": {k: v.to_dict() for k, v in self.alternatives.items()},
            "table": [p.to_dict() for p in self.table],
            "explanation": list(self.explanation),
        }


class _Evaluator:
    """Vectorized per-newton responses of a model and its load-changed variants."""

    def __init__(self, model: FeederModel, quantity: str, target: float, load_change: float,
                 load_radius: float):
        self.model = model
        self.quantity = quantity
        self.target = target
        self.load_change = load_change
        self.fn = np.array(model.natural_frequencies)
        self.zeta = np.array(model.basis.damping)
        parts = model.params.parts_mass
        self.loaded = None
        if parts > 0 and load_change > 0:
            self.loaded = {}
            for sign, label in ((1, f"+{100 * load_change:g}%"), (-1, f"-{100 * load_change:g}%")):
                dm = sign * load_change * parts
                self.loaded[label] = model.with_parameters(
                    parts_mass=parts + dm,
                    bowl_inertia=model.params.bowl_inertia + dm * load_radius ** 2)

    def arrays(self, f: np.ndarray) -> dict:
        sweep = self.model.sweep(f, 1.0)
        gain = sweep.acceleration[self.quantity]
        with np.errstate(divide="ignore"):
            force = self.target / gain
        ff = {k: force * v for k, v in sweep.floor_force.items()}
        distance = np.abs(f[:, None] - self.fn[None, :]) / self.fn[None, :]
        nearest = np.argmin(distance, axis=1)
        margin = distance[np.arange(f.size), nearest]
        load = {}
        if self.loaded is not None:
            for label, m in self.loaded.items():
                load[label] = m.sweep(f, 1.0).acceleration[self.quantity] / gain - 1.0
        return {"force": force, "floor": ff,
                "total": np.hypot(ff["vertical"], ff["tangential"]),
                "nearest": nearest, "margin": margin, "load": load}

    def point(self, f: float, feasible) -> DrivePoint:
        a = self.arrays(np.array([f]))
        j = int(a["nearest"][0])
        zeta = float(self.zeta[j])
        margin = float(a["margin"][0])
        return DrivePoint(
            frequency_hz=float(f), magnet_force_n=float(a["force"][0]),
            floor_force={k: float(v[0]) for k, v in a["floor"].items()},
            floor_force_total=float(a["total"][0]), nearest_mode=j + 1, margin=margin,
            margin_bandwidths=None if zeta == 0 else margin / zeta,
            load_effect={k: float(v[0]) for k, v in a["load"].items()} if a["load"] else None,
            feasible=bool(feasible(a)[0]))


def check_band(band) -> tuple:
    """A drive band ``(LO, HI)`` in Hz as two checked floats, LO < HI; AnalysisError naming
    it otherwise.

    Equal ends are one frequency, which the tuning by voltage takes (a mains feeder) and the
    message says so (issue 25 item 28: "the low end 50 Hz must be below the high end 50 Hz"
    read as if ``--band 50 50`` were wrong everywhere).
    """
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise AnalysisError(f"band={band!r}: must be two frequencies LO HI (Hz)") from None
    lo, hi = check_frequency(lo), check_frequency(hi)
    if lo == hi:
        raise AnalysisError(f"band=[{lo:g}, {hi:g}] Hz: one frequency; this tuning searches a "
                            "band LO < HI (one supply frequency, LO = HI, is tuned by voltage: "
                            "--by-voltage)")
    if not lo < hi:
        raise AnalysisError(f"band=[{lo:g}, {hi:g}] Hz: the low end {lo:g} Hz must be below "
                            f"the high end {hi:g} Hz")
    return lo, hi


def _check_inputs(band, target, quantity, objective, max_force, min_margin, load_change, points,
                  load_radius, max_load_effect):
    if quantity not in TARGET_QUANTITIES:
        raise AnalysisError(f"quantity={quantity!r}: must be one of {', '.join(TARGET_QUANTITIES)}")
    if objective not in OBJECTIVES:
        raise AnalysisError(f"objective={objective!r}: must be one of {', '.join(OBJECTIVES)}")
    lo, hi = check_band(band)
    if not (isinstance(target, (int, float)) and math.isfinite(target) and target > 0):
        raise AnalysisError(f"target={target!r}: the target acceleration must be a finite "
                            "positive number (zero-to-peak)")
    if max_force is not None and not (isinstance(max_force, (int, float))
                                      and math.isfinite(max_force) and max_force > 0):
        raise DriveCommandError(f"max_force={max_force!r}: must be a finite positive force (N)")
    if not (isinstance(min_margin, (int, float)) and 0 <= min_margin < 1):
        raise AnalysisError(f"min_margin={min_margin!r}: must be a fraction in [0, 1)")
    if not (isinstance(load_change, (int, float)) and 0 <= load_change <= 1):
        raise AnalysisError(f"load_change={load_change!r}: must be a fraction in [0, 1]")
    if max_load_effect is not None and not (isinstance(max_load_effect, (int, float))
                                            and max_load_effect > 0):
        raise AnalysisError(f"max_load_effect={max_load_effect!r}: must be a positive fraction")
    if not (isinstance(load_radius, (int, float)) and 0 <= load_radius <= 10):
        raise AnalysisError(f"load_radius={load_radius!r}: must be in [0, 10] m")
    if not (isinstance(points, int) and 11 <= points <= 1_000_000):
        raise AnalysisError(f"points={points!r}: must be an integer in [11, 1000000]")
    return lo, hi


def tune(model: FeederModel, band, target: float = DEFAULT_TARGET,
         quantity: str = DEFAULT_QUANTITY, objective: str = "floor-force",
         max_force: Optional[float] = None, min_margin: float = DEFAULT_MIN_MARGIN,
         load_change: float = DEFAULT_LOAD_CHANGE, load_radius: Optional[float] = None,
         max_load_effect: Optional[float] = None, points: int = DEFAULT_POINTS) -> TuningResult:
    """Tune the drive frequency and magnet force to reach a target bowl acceleration.

    Parameters
    ----------
    model : FeederModel
    band : (float, float)
        The magnets' frequency band ``(LO, HI)`` (Hz).
    target : float
        Target amplitude of ``quantity`` (m/s^2, zero-to-peak); default 1 g.
    quantity : str
        ``bowl_vertical`` (default), ``bowl_tangential`` or ``bowl_angular`` (rad/s^2).
    objective : str
        ``"floor-force"`` (least floor force) or ``"magnet-force"`` (least magnet force).
    max_force : float, optional
        Largest allowed force amplitude of one magnet (N); default no limit.
    min_margin : float
        Least relative distance to every natural frequency (fraction, default 0.03).
    load_change : float
        Parts-mass change of the robustness check (fraction, default 0.5 = +/-50 %).
    load_radius : float, optional
        Radius (m) at which the parts' mass change also changes the bowl inertia
        (``dm r^2``); default the spring radius, 0 for a mass-only change.
    max_load_effect : float, optional
        Largest allowed ``|relative change|`` of the target acceleration under the load change
        (fraction); default no limit.
    points : int
        Grid points over the band before refinement.

    Returns
    -------
    TuningResult

    Raises
    ------
    AnalysisError
        For bad inputs, or when no frequency of the band meets the constraints (the message
        says which constraint and by how much).
    """
    if load_radius is None:
        load_radius = model.params.spring_radius
    lo, hi = _check_inputs(band, target, quantity, objective, max_force, min_margin,
                           load_change, points, load_radius, max_load_effect)
    target = float(target)
    limit = MAX_MAGNET_FORCE_N if max_force is None else float(max_force)
    ev = _Evaluator(model, quantity, target, float(load_change), float(load_radius))
    grid = np.linspace(lo, hi, points)
    a = ev.arrays(grid)

    def feasible(arr, margin=min_margin):
        ok = ((arr["force"] <= limit) & (arr["force"] >= MIN_MAGNET_FORCE_N)
              & (arr["margin"] >= margin))
        if max_load_effect is not None and arr["load"]:
            worst = np.max(np.abs(np.array(list(arr["load"].values()))), axis=0)
            ok &= worst <= max_load_effect
        return ok

    def cost(arr, which):
        return arr["total"] if which == "floor-force" else arr["force"]

    ok = feasible(a)
    if not ok.any():
        raise AnalysisError(_infeasible_message(a, grid, lo, hi, limit, max_force, min_margin,
                                                quantity, target, max_load_effect))

    def optimum(which, margin=min_margin) -> DrivePoint:
        mask = feasible(a, margin)
        values = np.where(mask, cost(a, which), np.inf)
        i = int(np.argmin(values))
        best_f, best_v = float(grid[i]), float(values[i])
        left, right = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]

        finite = cost(a, which)[np.isfinite(cost(a, which))]
        penalty = 10.0 * float(finite.max()) if finite.size else 1e30

        def scalar(f):  # a finite penalty outside the constraints keeps Brent's method sane
            arr = ev.arrays(np.array([f]))
            return float(cost(arr, which)[0]) if feasible(arr, margin)[0] else penalty

        if right > left:
            res = scipy.optimize.minimize_scalar(scalar, bounds=(left, right), method="bounded",
                                                 options={"xatol": 1e-7 * best_f})
            if res.fun < best_v and feasible(ev.arrays(np.array([res.x])), margin)[0]:
                best_f = float(res.x)
        return ev.point(best_f, lambda arr: feasible(arr, margin))

    best = optimum(objective)
    other = "magnet-force" if objective == "floor-force" else "floor-force"
    alternatives = {f"least {other.replace('-', ' ')}": optimum(other)}
    if min_margin > 0:
        alternatives["least magnet force, no margin (resonant drive)"] = optimum("magnet-force",
                                                                                 0.0)
    table_f = np.linspace(lo, hi, 11)
    table = tuple(ev.point(float(f), feasible) for f in table_f)
    prediction = model.predict(best.frequency_hz, best.magnet_force_n)
    curves = {"frequency_hz": grid, "force": a["force"], "floor_total": a["total"],
              "margin": a["margin"], "feasible": ok, "load": a["load"]}
    result = TuningResult(
        quantity=quantity, target=target, objective=objective, band_hz=(lo, hi),
        max_force_n=None if max_force is None else float(max_force),
        min_margin=float(min_margin), load_change=float(load_change),
        max_load_effect=None if max_load_effect is None else float(max_load_effect),
        load_radius=float(load_radius),
        natural_frequencies_hz=tuple(model.natural_frequencies), best=best,
        acceleration=prediction.accelerations, alternatives=alternatives, table=table,
        explanation=(), curves=curves)
    return _with_explanation(result)


def _infeasible_message(a, grid, lo, hi, limit, max_force, min_margin, quantity, target,
                        max_load_effect):
    margin_ok = a["margin"] >= min_margin
    force_ok = a["force"] <= limit
    parts = [f"no drive frequency in [{lo:g}, {hi:g}] Hz reaches {quantity} = {target:g} "
             "within the constraints"]
    if not margin_ok.any():
        j = int(np.argmax(a["margin"]))
        parts.append(f"every frequency is within min_margin={min_margin:g} of a natural "
                     f"frequency (largest margin {a['margin'][j]:.3g} at {grid[j]:.4g} Hz)")
    elif not (margin_ok & force_ok).any():
        masked = np.where(margin_ok, a["force"], np.inf)
        j = int(np.argmin(masked))
        parts.append(f"the least magnet force needed outside the margin is {masked[j]:.4g} N "
                     f"at {grid[j]:.4g} Hz, above max_force={max_force:g} N")
    elif max_load_effect is not None and a["load"]:
        worst = np.max(np.abs(np.array(list(a["load"].values()))), axis=0)
        masked = np.where(margin_ok & force_ok, worst, np.inf)
        j = int(np.argmin(masked))
        parts.append(f"the smallest load effect within the other constraints is "
                     f"{masked[j]:.3g} at {grid[j]:.4g} Hz, above "
                     f"max_load_effect={max_load_effect:g}")
    return ": ".join(parts)


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _with_explanation(r: TuningResult) -> TuningResult:
    b = r.best
    lines = [
        f"Tuned drive: {b.frequency_hz:.3f} Hz with {b.magnet_force_n:.4g} N per magnet gives "
        f"{r.quantity} = {r.target:.4g} (zero-to-peak); floor forces "
        f"{b.floor_force['vertical']:.4g} N "
        f"vertical, {b.floor_force['tangential']:.4g} N tangential; {100 * b.margin:.1f} % from "
        f"mode {b.nearest_mode} ({r.natural_frequencies_hz[b.nearest_mode - 1]:.2f} Hz).",
    ]
    if b.load_effect:
        effects = ", ".join(f"{_pct(v)} for {k} parts mass" for k, v in b.load_effect.items())
        lines.append(f"Robustness: the {r.quantity} changes by {effects}.")
    for label, alt in r.alternatives.items():
        load = "" if alt.worst_load_effect is None else \
            f", load effect up to {100 * alt.worst_load_effect:.0f} %"
        lines.append(f"Alternative, {label}: {alt.frequency_hz:.3f} Hz, {alt.magnet_force_n:.4g} N "
                     f"per magnet, floor force {alt.floor_force_total:.4g} N, margin "
                     f"{100 * alt.margin:.1f} %{load}.")
    lines.append(
        "Trade-off: nearer to a resonance the magnets need less force for the same bowl "
        "acceleration, but the acceleration then depends strongly on the load (a change of "
        "parts mass shifts the mode); the floor force per unit of bowl acceleration is set by "
        "the base's mass, inertia and mounts at the drive frequency and falls as the frequency "
        "rises. Raise --min-margin for a drive that tolerates load changes, lower it (or "
        "choose --objective magnet-force) to save magnet force.")
    return TuningResult(**{**r.__dict__, "explanation": tuple(lines)})
