"""Drive tuning for a target feed rate: the drive (frequency in the band, magnet force) that
conveys a target number of parts per minute up the track with the least floor force.

Method
------
The vibration model is linear in the magnet force ``F``, so at a drive frequency ``f`` the track
motion, the bowl accelerations and the floor forces are ``F`` times their values per newton.
The feed rate (:func:`feeder_model.conveying.solver.convey_feeder`) is not: it is 0 below the slip
onset, grows through sliding, jumps in slope at the hop onset and is not monotonic in ``F``
when hopping (period doubling, landings that skip cycles, irregular bouncing). So, at each
frequency of a grid over the band (``points``, default 41):

1. The force at which the part first moves, ``F_0`` (the least of the forward-slip,
   backward-slip and hop onsets, :func:`feeder_model.conveying.track.onsets`, exact: below it the part
   rests and the feed rate is exactly 0).
2. A log grid of ``force_points`` forces (default 25) from ``F_0`` up to the least of
   ``max_force`` and the force giving the throw number ``max_throw`` (default 5: beyond
   ``Gamma ~ 3.7`` hopping doubles its period and turns irregular), scanned upwards until the
   feed rate first reaches the target. That brackets the **first** crossing: the smallest
   force on the grid that reaches the target.
3. Brent's method on ``feed_rate(F) - target`` inside the bracket. The feed rate is continuous
   within a regime; if it jumps across the target inside the bracket (a regime change),
   bisection narrows the jump to ``1e-6`` relative and the drive is the bracket's upper end,
   reporting the rate it achieves (``exact`` False).

Because the floor forces are proportional to ``F``, the least-floor-force drive at one
frequency is the smallest force that reaches the target. Across the band the objective is the
existing :func:`~feeder_model.analysis.tuning.tune`'s: ``floor-force`` (default) minimizes
``sqrt(F_v^2 + F_t^2)`` of the zero-to-peak vertical and tangential floor forces;
``magnet-force`` minimizes ``F``. Frequencies closer than ``min_margin`` (relative) to a
natural frequency are not allowed (default 0.03, as in ``tune``). The best grid frequency is
then refined by a bounded scalar search between its neighbours (kept only if it improves).

Drives at which the parts run away down the track (regime ``runaway``: a track steeper than
the friction angle, :mod:`feeder_model.conveying.solver`) have no feed rate: they never reach
the target and are skipped (below the target for the bracketing). On such a track the force
scan starts at the lower bound from the target velocity (the onset of motion is zero).

Limitation: a crossing that rises above the target and falls back between two grid forces is
not seen; raise ``force_points`` to resolve narrow windows. Cost: one conveying run is 0.1-3 ms;
the default grid with refinement is about 41 x (<= 25 + ~10) runs, 1-3 s for the BFV preset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.optimize

from feeder_model.analysis.errors import AnalysisError
from feeder_model.analysis.tuning import DEFAULT_MIN_MARGIN, OBJECTIVES, check_band
from feeder_model.conveying.solver import convey_feeder, track_parameters
from feeder_model.conveying.track import onsets, track_axes
from feeder_model.core.drive import MAX_MAGNET_FORCE_N
from feeder_model.core.errors import DriveCommandError
from feeder_model.core.monitoring import ResonanceMargin, resonance_margin
from feeder_model.model import FeederModel

DEFAULT_POINTS = 41
DEFAULT_FORCE_POINTS = 25
#: Default upper end of the force scan as a throw number Gamma (beyond ~3.7 hopping turns
#: period-doubled and then irregular).
DEFAULT_MAX_THROW = 5.0
#: Relative force step of the rescan below the chosen drive's force.
DEFAULT_VERIFY_STEP = 0.005
#: Relative agreement of the achieved feed rate with the target for an exact crossing.
RATE_TOLERANCE = 1e-4
#: Relative width to which a jump of the feed rate across the target is narrowed.
JUMP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class FeedCandidate:
    """The least force reaching the target feed rate at one grid frequency.

    Attributes
    ----------
    frequency_hz : float
        Drive frequency (Hz).
    magnet_force_n : float or None
        Smallest force amplitude of one magnet reaching the target (N, zero-to-peak); None if
        no force of the scan reaches it.
    feed_rate : float or None
        The feed rate at that force (parts/min); if unreachable, the largest rate of the scan
        (None if the parts run away at every force of the scan).
    regime : str
        ``rest``, ``sliding`` or ``hopping`` at that force (``runaway`` if every force of
        the scan runs away).
    floor_force : dict or None
        Zero-to-peak ``vertical`` and ``tangential`` floor forces (N) and ``torque`` (N m);
        None if unreachable.
    floor_force_total : float or None
        ``sqrt(vertical^2 + tangential^2)`` (N).
    resonance : ResonanceMargin
        Nearest natural frequency and the signed relative distance ``(f - f_n) / f_n``.
    allowed : bool
        Outside ``min_margin`` of every natural frequency.
    exact : bool
        The feed rate equals the target (within :data:`RATE_TOLERANCE`); False after a jump
        across the target (the rate is then above it).
    best_force_n : float or None
        If unreachable: the force of the largest rate seen (N).
    """

    frequency_hz: float
    magnet_force_n: Optional[float]
    feed_rate: Optional[float]
    regime: str
    floor_force: Optional[dict]
    floor_force_total: Optional[float]
    resonance: ResonanceMargin
    allowed: bool
    exact: bool
    best_force_n: Optional[float] = None

    @property
    def reachable(self) -> bool:
        """A force of the scan reaches the target."""
        return self.magnet_force_n is not None

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "magnet_force_n": self.magnet_force_n,
                "feed_rate_parts_per_min": self.feed_rate, "regime": self.regime,
                "floor_force_n": None if self.floor_force is None else {
                    "vertical": self.floor_force["vertical"],
                    "tangential": self.floor_force["tangential"]},
                "floor_force_total_n": self.floor_force_total,
                "relative_distance_to_resonance": self.resonance.relative_distance,
                "allowed": self.allowed, "exact": self.exact,
                "best_force_n": self.best_force_n}


@dataclass(frozen=True)
class FeedTuning:
    """The drive that reaches a target feed rate with the least floor (or magnet) force.

    Attributes
    ----------
    target_feed_rate : float
        Parts/min.
    objective : str
        ``floor-force`` or ``magnet-force``.
    band_hz : tuple of float
    max_force_n : float or None
        The magnets' force limit (N, zero-to-peak); None: no limit.
    max_throw : float
        Upper end of the force scan as a throw number.
    min_margin : float
        Least allowed relative distance to a natural frequency.
    frequency_hz, magnet_force_n : float
        The tuned drive (Hz; N zero-to-peak per magnet).
    feed_rate : float
        The feed rate it achieves (parts/min).
    exact : bool
        ``feed_rate`` equals the target; False when the rate jumps across the target.
    regime : str
    throw_number : float
    mean_velocity : float
        Mean part velocity up the track (m/s).
    floor_force : dict
        Zero-to-peak ``vertical``, ``tangential`` (N) and ``torque`` (N m).
    floor_force_total : float
        ``sqrt(vertical^2 + tangential^2)`` (N).
    acceleration : dict
        Zero-to-peak accelerations by name (m/s^2, rad/s^2), e.g. ``bowl_vertical``.
    resonance : ResonanceMargin
        Nearest natural frequency of the tuned drive and ``(f - f_n) / f_n``.
    natural_frequencies_hz : tuple of float
    candidates : tuple of FeedCandidate
        One per grid frequency, for a table or plot.
    conveying_runs : int
        Conveying evaluations spent.
    """

    target_feed_rate: float
    objective: str
    band_hz: tuple
    max_force_n: Optional[float]
    max_throw: float
    min_margin: float
    frequency_hz: float
    magnet_force_n: float
    feed_rate: float
    exact: bool
    regime: str
    throw_number: float
    mean_velocity: float
    floor_force: dict
    floor_force_total: float
    acceleration: dict
    resonance: ResonanceMargin
    natural_frequencies_hz: tuple
    candidates: tuple
    conveying_runs: int

    def to_dict(self) -> dict:
        r = self.resonance
        return {
            "target_feed_rate_parts_per_min": self.target_feed_rate,
            "objective": self.objective, "band_hz": list(self.band_hz),
            "max_force_n": self.max_force_n, "max_throw": self.max_throw,
            "min_margin": self.min_margin,
            "frequency_hz": self.frequency_hz, "magnet_force_n": self.magnet_force_n,
            "feed_rate_parts_per_min": self.feed_rate, "exact": self.exact,
            "regime": self.regime, "throw_number": self.throw_number,
            "mean_velocity_m_s": self.mean_velocity,
            "floor_force_n": {"vertical": self.floor_force["vertical"],
                              "tangential": self.floor_force["tangential"]},
            "floor_torque_n_m": self.floor_force["torque"],
            "floor_force_total_n": self.floor_force_total,
            "bowl_acceleration_m_s2": {"vertical": self.acceleration["bowl_vertical"],
                                       "tangential": self.acceleration["bowl_tangential"]},
            "resonance": {"mode": r.mode, "natural_frequency_hz": r.natural_frequency_hz,
                          "relative_distance": r.relative_distance},
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
            "candidates": [c.to_dict() for c in self.candidates],
            "conveying_runs": self.conveying_runs,
        }


def _positive(name, value, unit):
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or not math.isfinite(value) or value <= 0):
        raise AnalysisError(f"{name}={value!r}: must be a finite positive number{unit}")
    return float(value)


def _check_inputs(target, band, objective, max_force, max_throw, min_margin, points,
                  force_points, verify_step):
    target = _positive("target_feed_rate", target, " (parts/min, up the track)")
    if objective not in OBJECTIVES:
        raise AnalysisError(f"objective={objective!r}: must be one of {', '.join(OBJECTIVES)}")
    lo, hi = check_band(band)
    if max_force is not None and not (isinstance(max_force, (int, float))
                                      and math.isfinite(max_force) and max_force > 0):
        raise DriveCommandError(f"max_force={max_force!r}: must be a finite positive force (N)")
    max_throw = _positive("max_throw", max_throw, " (throw number)")
    if max_throw > 100:
        raise AnalysisError(f"max_throw={max_throw!r}: must be at most 100")
    if not (isinstance(min_margin, (int, float)) and 0 <= min_margin < 1):
        raise AnalysisError(f"min_margin={min_margin!r}: must be a fraction in [0, 1)")
    if not (isinstance(points, int) and 2 <= points <= 10_001):
        raise AnalysisError(f"points={points!r}: must be an integer in [2, 10001]")
    if not (isinstance(force_points, int) and 3 <= force_points <= 10_001):
        raise AnalysisError(f"force_points={force_points!r}: must be an integer in [3, 10001]")
    if not (isinstance(verify_step, (int, float)) and (verify_step == 0
                                                       or 1e-5 <= verify_step <= 0.5)):
        raise AnalysisError(f"verify_step={verify_step!r}: must be 0 or in [1e-5, 0.5]")
    return target, lo, hi, max_throw


class _Search:
    """The first-crossing search at one frequency, with a count of conveying runs."""

    def __init__(self, model, target, limit, max_throw, force_points, min_margin):
        self.model = model
        self.track = track_parameters(model.params)   # ConveyingError for a missing key
        self.target = target
        self.limit = limit
        self.max_throw = max_throw
        self.force_points = force_points
        self.min_margin = min_margin
        self.fn = tuple(model.natural_frequencies)
        self.runs = 0

    def rate(self, f, force):
        self.runs += 1
        return convey_feeder(self.model, f, float(force), self.track)

    def reaches(self, result) -> bool:
        """Whether a conveying result reaches the target (a runaway never does)."""
        return not result.runaway and result.feed_rate >= self.target

    def force_range(self, f):
        """``(F_start, F_max, unit prediction)`` of the scan at ``f`` (N).

        ``F_start`` is the larger of two exact lower bounds on a force reaching the target:
        the onset of motion (below it the part rests) and the force whose peak track velocity
        along the track, ``w |u_t|``, equals the target velocity (friction and landing
        impulses pull the part towards the track's velocity and gravity slows it, so the part
        never moves up the track faster than the track does). ``F_max`` is the least of the
        force limit and the force at ``max_throw`` (``Gamma`` is linear in ``F``).
        """
        unit = self.model.predict(f, 1.0)
        _, _, zp, theta_p = unit.response
        along, normal = track_axes(zp, self.track.radius * theta_p, self.track.angle_deg)
        o = onsets(f, along, normal, self.track.angle_deg, self.track.static_friction)
        onset = min(o.forward_slip, o.backward_slip, o.hop)
        speed = 2.0 * math.pi * f * abs(along)   # peak track velocity per newton (m/s/N)
        velocity = self.target * self.track.part_pitch / 60.0
        start = max(onset, velocity / speed if speed > 0.0 else math.inf)
        top = min(self.limit, self.max_throw * o.hop)
        self.onset = onset
        return start, top, unit

    def best_rate(self, f) -> tuple:
        """``(feed rate, force)``: the largest feed rate of a log scan of ``force_points``
        forces from the onset of motion (if it is 0, the scan's lower bound) to the scan's
        upper end (``(0, None)``: no motion; ``(None, None)``: the parts run away at every
        force of the scan)."""
        start, top, _ = self.force_range(f)
        low = self.onset if self.onset > 0.0 else start
        if not (math.isfinite(low) and top > low):
            return 0.0, None
        best = (-math.inf, None)
        for force in np.geomspace(low, top, self.force_points)[1:]:
            r = self.rate(f, force)
            if not r.runaway and r.feed_rate > best[0]:
                best = (r.feed_rate, float(force))
        return best if best[1] is not None else (None, None)

    def candidate(self, f) -> FeedCandidate:
        f = float(f)
        margin = resonance_margin(self.fn, f)
        allowed = abs(margin.relative_distance) >= self.min_margin
        start, top, unit = self.force_range(f)
        best_rate, best_force, best_regime = 0.0, None, "rest"
        if math.isfinite(start) and top > start:
            forces = np.geomspace(start, top, self.force_points)
            lower = start   # the feed rate is exactly 0 below the onset
            runaways = 0
            for force in forces[1:]:
                r = self.rate(f, force)
                if self.reaches(r):
                    return self._refine(f, lower, float(force), r, unit, margin, allowed)
                if r.runaway:
                    runaways += 1
                elif r.feed_rate > best_rate or best_force is None:
                    best_rate, best_force, best_regime = r.feed_rate, float(force), r.regime
                lower = float(force)
            if runaways == forces.size - 1:
                best_rate, best_regime = None, "runaway"
        return FeedCandidate(f, None, best_rate, best_regime, None, None, margin, allowed,
                             False, best_force)

    def verify(self, c: FeedCandidate, step: float) -> FeedCandidate:
        """Rescan ``c``'s frequency below its force with relative steps ``step``; the first
        crossing found there (a window of the non-monotonic feed rate that the coarse grid
        stepped over) replaces it."""
        start, _, unit = self.force_range(c.frequency_hz)
        if not c.reachable or not c.magnet_force_n > start * (1.0 + step):
            return c
        n = int(math.ceil(math.log(c.magnet_force_n / start) / math.log1p(step)))
        lower = start
        for force in np.geomspace(start, c.magnet_force_n, n + 1)[1:-1]:
            r = self.rate(c.frequency_hz, force)
            if self.reaches(r):
                return self._refine(c.frequency_hz, lower, float(force), r, unit, c.resonance,
                                    c.allowed)
            lower = float(force)
        return c

    def _refine(self, f, lower, upper, upper_result, unit, margin, allowed) -> FeedCandidate:
        target = self.target
        cache = {upper: upper_result}

        def g(force):
            if force not in cache:
                cache[force] = self.rate(f, force)
            r = cache[force]
            # a runaway has no feed rate: below the target (as if at rest) for the bracket
            return -target if r.runaway else r.feed_rate - target

        result = upper_result
        if g(lower) < 0.0:
            root = scipy.optimize.brentq(g, lower, upper, xtol=1e-9 * upper, rtol=1e-12,
                                         maxiter=100)
            if abs(g(root)) <= RATE_TOLERANCE * target:
                force, result = root, cache[root]
            else:   # a jump across the target: narrow it, keep the side above
                a, b = lower, upper
                if g(root) < 0.0:
                    a = root
                else:
                    b = root
                while b - a > JUMP_TOLERANCE * b:
                    mid = 0.5 * (a + b)
                    if g(mid) < 0.0:
                        a = mid
                    else:
                        b = mid
                force, result = b, cache[b]
        else:
            force = lower
            result = cache[lower]
        floor = {k: force * v for k, v in unit.floor_forces.items()}
        return FeedCandidate(
            frequency_hz=f, magnet_force_n=float(force), feed_rate=result.feed_rate,
            regime=result.regime, floor_force=floor,
            floor_force_total=math.hypot(floor["vertical"], floor["tangential"]),
            resonance=margin, allowed=allowed,
            exact=abs(result.feed_rate - target) <= RATE_TOLERANCE * target)


def _cost(c: FeedCandidate, objective: str) -> float:
    if not (c.allowed and c.reachable):
        return math.inf
    return c.floor_force_total if objective == "floor-force" else c.magnet_force_n


def tune_feed_rate(model: FeederModel, target_feed_rate: float, band,
                   objective: str = "floor-force", max_force: Optional[float] = None,
                   max_throw: float = DEFAULT_MAX_THROW,
                   min_margin: float = DEFAULT_MIN_MARGIN, points: int = DEFAULT_POINTS,
                   force_points: int = DEFAULT_FORCE_POINTS, refine: bool = True,
                   verify_step: float = DEFAULT_VERIFY_STEP) -> FeedTuning:
    """The drive that reaches a target feed rate with the least floor force.

    Parameters
    ----------
    model : FeederModel
        With the track parameters (``track_radius``, ``friction_coefficient``,
        ``part_pitch``; optional angle, static friction, restitution).
    target_feed_rate : float
        Parts per minute up the track (> 0).
    band : (float, float)
        The magnets' drive frequency band ``(LO, HI)`` (Hz).
    objective : str
        ``"floor-force"`` (default: least ``sqrt(F_v^2 + F_t^2)``, N) or ``"magnet-force"``.
    max_force : float, optional
        Largest force amplitude of one magnet (N, zero-to-peak); default no limit.
    max_throw : float
        Upper end of the force scan as the throw number ``Gamma`` (default 5; 1 or less:
        sliding only).
    min_margin : float
        Least relative distance ``|f - f_n| / f_n`` to every natural frequency (default 0.03).
    points : int
        Frequencies of the grid over the band (default 41, band ends included).
    force_points : int
        Forces of the log scan at each frequency, from the onset of motion (default 25).
    refine : bool
        Refine the best grid frequency between its neighbours (default True).
    verify_step : float
        Relative force step of the rescan below the chosen drive's force (default 0.005;
        0: no rescan).

    Returns
    -------
    FeedTuning

    Raises
    ------
    ConveyingError
        A required track parameter is missing.
    AnalysisError
        Bad inputs, or no allowed drive reaches the target ("unreachable: the best is ...").
    """
    target, lo, hi, max_throw = _check_inputs(target_feed_rate, band, objective, max_force,
                                              max_throw, min_margin, points, force_points,
                                              verify_step)
    limit = MAX_MAGNET_FORCE_N if max_force is None else float(max_force)
    search = _Search(model, target, limit, max_throw, force_points, float(min_margin))
    grid = np.linspace(lo, hi, points)
    candidates = tuple(search.candidate(f) for f in grid)
    costs = np.array([_cost(c, objective) for c in candidates])
    if not np.isfinite(costs).any():
        allowed = [c.frequency_hz for c in candidates if c.allowed]
        best = max(((search.best_rate(f), f) for f in allowed), default=None,
                   key=lambda item: -math.inf if item[0][0] is None else item[0][0])
        raise AnalysisError(_unreachable(best, target, lo, hi, max_force, max_throw,
                                         min_margin))
    i = int(np.argmin(costs))
    best = candidates[i]
    if refine and points > 1:
        left, right = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        tried = {}

        def scalar(f):
            c = search.candidate(f)
            tried[f] = c
            cost = _cost(c, objective)
            return cost if math.isfinite(cost) else 10.0 * float(costs[i])

        # every point it tries is kept in ``tried``: the best of them is the refinement
        scipy.optimize.minimize_scalar(scalar, bounds=(left, right), method="bounded",
                                       options={"xatol": 1e-5 * best.frequency_hz,
                                                "maxiter": 25})
        for c in tried.values():
            if _cost(c, objective) < _cost(best, objective):
                best = c
    if verify_step > 0:
        best = search.verify(best, verify_step)
        candidates = tuple(best if c.frequency_hz == best.frequency_hz else c
                           for c in candidates)
    force = best.magnet_force_n
    feed = search.rate(best.frequency_hz, force)
    prediction = model.predict(best.frequency_hz, force)
    return FeedTuning(
        target_feed_rate=target, objective=objective, band_hz=(lo, hi),
        max_force_n=None if max_force is None else float(max_force), max_throw=max_throw,
        min_margin=float(min_margin), frequency_hz=best.frequency_hz, magnet_force_n=force,
        feed_rate=feed.feed_rate, exact=best.exact, regime=feed.regime,
        throw_number=feed.throw_number, mean_velocity=feed.mean_velocity,
        floor_force=prediction.floor_forces,
        floor_force_total=math.hypot(prediction.floor_forces["vertical"],
                                     prediction.floor_forces["tangential"]),
        acceleration=prediction.accelerations, resonance=best.resonance,
        natural_frequencies_hz=tuple(model.natural_frequencies), candidates=candidates,
        conveying_runs=search.runs)


def _unreachable(best, target, lo, hi, max_force, max_throw, min_margin) -> str:
    limit = "no force limit" if max_force is None else f"force <= {max_force:g} N"
    head = (f"unreachable: no drive in [{lo:g}, {hi:g}] Hz ({limit}, throw number <= "
            f"{max_throw:g}, margin >= {min_margin:g}) reaches {target:g} parts/min")
    if best is None:
        return (f"{head}: every grid frequency is within min_margin={min_margin:g} of a "
                "natural frequency")
    (rate, force), f = best
    if force is None and rate is None:
        return (f"{head}: the parts run away down the track at every allowed drive (the track "
                "is steeper than the friction angle: regime runaway)")
    if force is None:
        return f"{head}: the parts do not move at any allowed frequency"
    return f"{head}: the best is {rate:.4g} parts/min at {f:.4g} Hz, {force:.4g} N"
