"""Spring re-tuning of one build: the spring stiffness its measured mode 3 reveals, then the
spring counts that bring mode 3 to the target.

Every eigenvalue of ``K psi = w^2 M psi`` is non-decreasing in the leaf-spring stiffness
(``K`` grows by a positive semi-definite matrix, ``M`` is fixed), so mode 3 is monotonic in
``k_s`` and in ``n_s k_s``: the stiffness that explains a measured mode 3 is the one root of
``f3(k_s) = f3_measured`` (Brent's method on the scalar model). The options: the build's own
springs at other counts (what the bench fitter can do today) and, per count, the stiffness per
spring a supplier would have to deliver to hit the target exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import scipy.optimize

from feeder_model.core.parameters import SPECS_BY_NAME
from feeder_model.model import FeederModel
from feeder_model.studies.errors import StudyError

_K_RANGE = (SPECS_BY_NAME["spring_stiffness"].low, SPECS_BY_NAME["spring_stiffness"].high)
_COUNT_RANGE = (int(SPECS_BY_NAME["spring_count"].low), int(SPECS_BY_NAME["spring_count"].high))
#: Spring counts tried on each side of the build's.
COUNT_SPAN = 3


@dataclass(frozen=True)
class RetuneOption:
    """One way to re-tune the build.

    Attributes
    ----------
    spring_count : int
    spring_stiffness : float
        Per spring (N/m).
    springs : str
        ``measured`` (the build's own springs, as inferred) or ``new`` (a stiffness chosen so
        that mode 3 is on the target).
    mode3_hz : float
    bowl_vertical, bowl_tangential : float
        Zero-to-peak bowl accelerations at the drive (m/s^2).
    """

    spring_count: int
    spring_stiffness: float
    springs: str
    mode3_hz: float
    bowl_vertical: float
    bowl_tangential: float

    def to_dict(self) -> dict:
        """JSON mapping."""
        return dict(vars(self))


@dataclass(frozen=True)
class RetuneResult:
    """What the measured mode 3 says and the options to reach the target.

    Attributes
    ----------
    measured_f3_hz, target_f3_hz : float
        Mode 3 of the build and where it should be (Hz).
    drive_frequency_hz, magnet_force_n : float
        The drive of the options' predicted accelerations (Hz, N per magnet).
    spring_stiffness_nominal, spring_stiffness_inferred : float
        Per spring (N/m): the config's, and the one that explains the measured mode 3.
    options : tuple of RetuneOption
        The build's own springs at other counts first, then new springs per count, each
        group by distance to the target.
    """

    measured_f3_hz: float
    target_f3_hz: float
    drive_frequency_hz: float
    magnet_force_n: float
    spring_stiffness_nominal: float
    spring_stiffness_inferred: float
    options: tuple

    def to_dict(self) -> dict:
        """The JSON of ``feeder-model retune --json``."""
        return {"measured_f3_hz": self.measured_f3_hz, "target_f3_hz": self.target_f3_hz,
                "drive_frequency_hz": self.drive_frequency_hz,
                "magnet_force_n": self.magnet_force_n,
                "spring_stiffness_nominal": self.spring_stiffness_nominal,
                "spring_stiffness_inferred": self.spring_stiffness_inferred,
                "options": [o.to_dict() for o in self.options]}


def positive_frequency(option: str, value) -> float:
    """``value`` as a frequency (Hz): a positive, finite number, else one line naming the
    option (a NaN, negative or zero frequency is not a mode no spring stiffness reaches: it is
    no frequency at all)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not value > 0.0:
        raise StudyError(f"{option}={value!r}: must be a positive, finite number (Hz)")
    return float(value)


def _mode3(model: FeederModel, count: int, stiffness: float) -> float:
    return model.with_parameters(spring_count=count, spring_stiffness=stiffness) \
        .natural_frequencies[2]


def stiffness_for_mode3(model: FeederModel, count: int, f3_hz: float, name: str) -> float:
    """The per-spring stiffness (N/m) that puts mode 3 at ``f3_hz`` with ``count`` springs.

    Raises
    ------
    StudyError
        If no stiffness in the physical range reaches it (``name`` is the option at fault).
    """
    lo, hi = _K_RANGE
    f_lo, f_hi = _mode3(model, count, lo), _mode3(model, count, hi)
    if not f_lo <= f3_hz <= f_hi:
        raise StudyError(f"{name}={f3_hz!r}: mode 3 with {count} springs spans only "
                         f"{f_lo:.4g}-{f_hi:.4g} Hz over the spring stiffness range "
                         f"[{lo:g}, {hi:g}] N/m")
    return scipy.optimize.brentq(lambda k: _mode3(model, count, k) - f3_hz, lo, hi,
                                 xtol=1e-9, rtol=1e-13, maxiter=200)


def retune(model: FeederModel, measured_f3_hz: float, target_f3_hz: Optional[float] = None,
           drive_frequency_hz: Optional[float] = None, margin: Optional[float] = None,
           frequency_hz: Optional[float] = None,
           magnet_force: Optional[float] = None) -> RetuneResult:
    """Infer the build's spring stiffness from its mode 3 and list the re-tuning options.

    Parameters
    ----------
    model : FeederModel
        The nominal feeder (its spring count is the build's).
    measured_f3_hz : float
        Mode 3 measured on the build (Hz).
    target_f3_hz : float, optional
        Where mode 3 should be (Hz). Or:
    drive_frequency_hz, margin : float, optional
        The target is ``drive (1 + margin)``: mode 3 just above the drive (a mains
        half-wave feeder runs below its resonance).
    frequency_hz : float, optional
        Drive of the predicted accelerations (Hz); default the drive frequency, else 50.
    magnet_force : float, optional
        Per magnet (N); default the parameter ``magnet_force``.

    Raises
    ------
    StudyError
        For a missing or doubled target, a margin outside (-0.5, 0.5), a frequency that is
        not a positive, finite number, or one that no spring stiffness reaches.
    """
    if (target_f3_hz is None) == (drive_frequency_hz is None):
        raise StudyError("retune: give --target-f3 HZ or --drive-frequency HZ --margin M")
    measured_f3_hz = positive_frequency("--measured-f3", measured_f3_hz)
    if target_f3_hz is None:
        margin = 0.03 if margin is None else margin
        if not -0.5 < margin < 0.5:
            raise StudyError(f"--margin={margin!r}: must be in (-0.5, 0.5)")
        drive_frequency_hz = positive_frequency("--drive-frequency", drive_frequency_hz)
        target_f3_hz = drive_frequency_hz * (1.0 + margin)
    elif margin is not None:
        raise StudyError("--margin: only with --drive-frequency")
    else:
        target_f3_hz = positive_frequency("--target-f3", target_f3_hz)
    if frequency_hz is None:
        frequency_hz = drive_frequency_hz if drive_frequency_hz is not None else 50.0
    params = model.params
    count = params.spring_count
    inferred = stiffness_for_mode3(model, count, measured_f3_hz, "--measured-f3")
    stiffness_for_mode3(model, count, target_f3_hz, "--target-f3")  # reachable at all?
    options = []
    lo_count = max(_COUNT_RANGE[0], count - COUNT_SPAN)
    hi_count = min(_COUNT_RANGE[1], count + COUNT_SPAN)
    for n in range(lo_count, hi_count + 1):
        candidates = [("measured", inferred)]
        try:
            candidates.append(("new", stiffness_for_mode3(model, n, target_f3_hz,
                                                          "--target-f3")))
        except StudyError:
            pass
        for springs, k in candidates:
            build = model.with_parameters(spring_count=n, spring_stiffness=k)
            p = build.predict(frequency_hz, magnet_force)
            options.append(RetuneOption(n, k, springs, build.natural_frequencies[2],
                                        p.accelerations["bowl_vertical"],
                                        p.accelerations["bowl_tangential"]))
    options.sort(key=lambda o: (o.springs != "measured", abs(o.mode3_hz - target_f3_hz)))
    force = params.magnet_force if magnet_force is None else magnet_force
    return RetuneResult(measured_f3_hz, target_f3_hz, frequency_hz, force,
                        params.spring_stiffness, inferred, tuple(options))
