"""The flexible bowl's modes fitted to measured ones (Table 1 style, or ``identify``'s above
100 Hz): the bowl's plate and wall thickness, optionally its modulus or other dimensions.

Each evaluation of :func:`fit_bowl` builds the trial bowl's Craig-Bampton model
(:func:`feeder_model.bowl.reduced_bowl`, in a temporary cache: the trial bowls do not fill the
user's) and lists its bowl modes as :meth:`FeederModel.bowl_modes
<feeder_model.model.FeederModel.bowl_modes>` does (:func:`model_bowl_modes`): the coupled
n = 0 bowl modes and the n >= 1 modes, which the 3-DOF feeder leaves clamped, every harmonic
up to 2 kHz. The reduced feeder's bowl modes are within 2e-5 of the unreduced ones below
500 Hz (docs/bowl.md), at 0.5-1 s an evaluation instead of 10-20 s for the whole section
(:func:`bowl_frequencies`, kept as the unreduced reference); a fit of two parameters takes
about 10-15 evaluations.

Measured modes are numbered as the model's bowl modes, ascending: a Table-1-style list
``[110, 125, 163]`` is bowl modes 1, 2, 3; ``identify`` writes ``bowl_modes_hz`` numbered by the
``--config`` model's bowl modes, ``None`` where it found none (the mode is then left out of
the fit). The fit is least squares in log space (:func:`scipy.optimize.least_squares`, bounded
by the parameters' ranges).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.optimize

from feeder_model.core.coupling import ModeEntry, classify, coupled_matrices, solve_coupled
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import SPECS_BY_NAME, FeederParameters

#: Highest circumferential harmonic searched for bowl modes.
HARMONICS = 4
#: Parameters fitted by default: the bottom plate's and the wall's thickness.
DEFAULT_BOWL_FIT = ("bowl_plate_thickness", "bowl_wall_thickness")
#: Keys a bowl fit may vary.
BOWL_FIT_KEYS = ("bowl_plate_thickness", "bowl_wall_thickness", "bowl_wall_height",
                 "bowl_radius", "bowl_youngs_modulus")
#: A measured mode is matched to the model's bowl mode of its number only within this factor
#: of the starting model's frequency (a mode further off is a numbering slip, not a fit).
MATCH_FACTOR = 1.5


@dataclass(frozen=True, eq=False)
class _SectionBowl:
    """The whole n = 0 section in the ReducedBowl layout (every free DOF a coordinate)."""

    mass: np.ndarray
    stiffness: np.ndarray
    mass_kg: float
    polar_inertia_kg_m2: float


def _section_bowl(system, basis, hub_dofs) -> _SectionBowl:
    """``x = (z_hub, theta_hub, u_free)``: the hub's rigid fields, then the free DOFs."""
    ur, ut, uz = (np.asarray(d) for d in basis.split_indices())
    rigid = np.zeros((basis.N, 2))
    rigid[uz, 0] = 1.0
    rigid[ut, 1] = basis.doflocs[0, ut]
    free = np.setdiff1d(np.arange(basis.N), hub_dofs)
    select = np.zeros((basis.N, free.size))
    select[free, np.arange(free.size)] = 1.0
    b = np.hstack((rigid, select))
    mass = b.T @ (system.mass @ b)
    stiffness = b.T @ (system.stiffness @ b)
    stiffness[:2, :] = 0.0   # rigid motion of the hub strains nothing
    stiffness[:, :2] = 0.0
    return _SectionBowl(mass=0.5 * (mass + mass.T), stiffness=0.5 * (stiffness + stiffness.T),
                        mass_kg=float(mass[0, 0]), polar_inertia_kg_m2=float(mass[1, 1]))


def bowl_frequencies(params: FeederParameters, settings=None,
                     harmonics: int = HARMONICS) -> list:
    """The bowl modes (kind "bowl") of the feeder with its flexible bowl, ascending.

    Raises
    ------
    FeederConfigError
        For a rigid bowl (no bowl group) or a bowl heavier than ``bowl_mass``.
    """
    from feeder_model.bowl.mesh import DEFAULT_MESH
    from feeder_model.bowl.modes import bowl_section, family_modes
    from feeder_model.model_bowl import bowl_geometry
    if not params.has_bowl:
        raise FeederConfigError("bowl_radius: not given, the bowl is rigid (a bowl fit needs "
                                "the bowl's parameter group)")
    section = bowl_section(bowl_geometry(params), DEFAULT_MESH if settings is None else settings)
    bowl = _section_bowl(section.system(0), section.basis, section.hub_dofs)
    mass, stiffness, _, _ = coupled_matrices(params, bowl)
    omega, vectors = solve_coupled(mass, stiffness)
    kinds, _ = classify(vectors, stiffness)
    modes = [ModeEntry(float(w / (2.0 * math.pi)), 0, 1, "bowl")
             for w, kind in zip(omega, kinds) if kind == "bowl"][:2 * harmonics]
    for n in range(1, harmonics + 1):
        system = section.system(n)
        for f in family_modes(system, "coupled", count=2)[0]:
            modes.append(ModeEntry(float(f), n, 2, "bowl", "coupled"))
    return sorted(modes, key=lambda m: m.frequency_hz)


def model_bowl_modes(params: FeederParameters, settings=None, cache_dir=None) -> list:
    """The bowl modes (kind "bowl") of the feeder with its reduced flexible bowl, ascending:
    every mode up to the clamped list's 2 kHz, as :meth:`FeederModel.bowl_modes
    <feeder_model.model.FeederModel.bowl_modes>` lists them.

    Parameters
    ----------
    params : FeederParameters
        With the bowl's group.
    settings : MeshSettings, optional
        The bowl's mesh (default ``feeder_model.bowl.DEFAULT_MESH``).
    cache_dir : str or pathlib.Path, optional
        Where the reduced bowl is cached (default the user's bowl cache).

    Raises
    ------
    FeederConfigError
        For a rigid bowl or a bowl the parameters do not allow.
    """
    from feeder_model.bowl import DEFAULT_MESH, reduced_bowl
    from feeder_model.bowl.results import CLAMPED_LIST_LIMIT_HZ
    from feeder_model.model import FeederModel
    from feeder_model.model_bowl import bowl_geometry, coupled_entries
    if not params.has_bowl:
        raise FeederConfigError("bowl_radius: not given, the bowl is rigid (a bowl fit needs "
                                "the bowl's parameter group)")
    bowl = reduced_bowl(bowl_geometry(params), cache_dir=cache_dir,
                        settings=DEFAULT_MESH if settings is None else settings)
    model = FeederModel(params, bowl=bowl)
    modes = [m for m in coupled_entries(model.basis, CLAMPED_LIST_LIMIT_HZ) if m.kind == "bowl"]
    modes += [ModeEntry(float(m.frequency_hz), int(m.harmonic), int(m.multiplicity), "bowl",
                        str(m.family)) for m in bowl.clamped_modes if m.harmonic >= 1]
    return sorted(modes, key=lambda m: m.frequency_hz)


@dataclass(frozen=True)
class BowlFit:
    """The fitted bowl.

    Attributes
    ----------
    keys : tuple of str
        The fitted parameters.
    start, fitted : tuple of float
        Their values before and after (SI).
    measured_hz : tuple of float
        The measured bowl modes, ascending (Hz).
    mode_numbers : tuple of int
        The model's bowl mode (1 = the lowest) each is matched to.
    model_start_hz, model_fitted_hz : tuple of float
        The model's bowl modes matched to them, before and after (Hz).
    harmonics : tuple of int
        The matched modes' circumferential wave numbers (after the fit).
    evaluations : int
        Model evaluations spent.
    params : FeederParameters
        The parameters with the fitted values.
    """

    keys: tuple
    start: tuple
    fitted: tuple
    measured_hz: tuple
    mode_numbers: tuple
    model_start_hz: tuple
    model_fitted_hz: tuple
    harmonics: tuple
    evaluations: int
    params: FeederParameters

    @property
    def residuals_hz(self) -> tuple:
        """Model minus measured after the fit (Hz)."""
        return tuple(m - x for m, x in zip(self.model_fitted_hz, self.measured_hz))

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units, Hz)."""
        return {"fitted": dict(zip(self.keys, self.fitted)),
                "start": dict(zip(self.keys, self.start)),
                "measured_hz": list(self.measured_hz),
                "mode_numbers": list(self.mode_numbers),
                "model_start_hz": list(self.model_start_hz),
                "model_fitted_hz": list(self.model_fitted_hz),
                "residuals_hz": list(self.residuals_hz),
                "harmonics": list(self.harmonics), "evaluations": self.evaluations}


def _measured(measured: Sequence) -> tuple:
    """``(numbers, values)``: each given mode's number (1-based) and frequency (Hz).

    Without gaps (a Table-1-style list) the modes are sorted (numbers 1, 2, ...); with
    ``None`` entries (``identify``'s numbering) each keeps its place and the given ones must
    ascend."""
    items = list(measured)
    if not any(f is not None for f in items) or any(
            f is not None and (isinstance(f, bool) or not isinstance(f, (int, float))
                               or not math.isfinite(f) or f <= 0.0) for f in items):
        raise FeederConfigError(f"bowl modes={items!r}: need one or more positive, finite "
                                "frequencies (Hz)")
    if all(f is not None for f in items):
        values = tuple(sorted(float(f) for f in items))
        return tuple(range(1, len(values) + 1)), values
    numbers = tuple(j + 1 for j, f in enumerate(items) if f is not None)
    values = tuple(float(items[j - 1]) for j in numbers)
    if list(values) != sorted(values):
        raise FeederConfigError(f"bowl modes={items!r}: numbered modes must ascend in "
                                "frequency (the model's bowl modes are numbered so)")
    return numbers, values


def _check(params: FeederParameters, measured: Sequence, keys: Sequence[str]) -> tuple:
    if not params.has_bowl:
        raise FeederConfigError("bowl_radius: not given, the bowl is rigid (a bowl fit needs "
                                "the bowl's parameter group)")
    for key in keys:
        if key not in BOWL_FIT_KEYS:
            raise FeederConfigError(f"{key}: not a bowl parameter a fit can vary (one of "
                                    f"{', '.join(BOWL_FIT_KEYS)})")
    return _measured(measured)


def _check_matched(numbers: tuple, values: tuple, modes: list) -> None:
    """One line for a measured mode the starting model cannot match (see MATCH_FACTOR)."""
    listed = ", ".join(f"{m.frequency_hz:.4g}" for m in modes[:8])
    for j, f in zip(numbers, values):
        if j > len(modes):
            raise FeederConfigError(
                f"bowl modes: {f:g} Hz (bowl mode {j}) cannot be matched: the model lists "
                f"{len(modes)} bowl modes up to 2 kHz ({listed} Hz ...)")
        g = modes[j - 1].frequency_hz
        if abs(math.log(f / g)) > math.log(MATCH_FACTOR):
            raise FeederConfigError(
                f"bowl modes: {f:g} Hz (bowl mode {j}) cannot be matched: the model's bowl "
                f"mode {j} is {g:.4g} Hz, more than a factor {MATCH_FACTOR:g} away (the "
                f"model's bowl modes: {listed} Hz ...); renumber the modes or start from "
                "closer dimensions")


def fit_bowl(params: FeederParameters, measured_hz: Sequence,
             keys: Sequence[str] = DEFAULT_BOWL_FIT, settings=None,
             max_evaluations: int = 60) -> BowlFit:
    """Fit ``keys`` so that the model's bowl modes match ``measured_hz``.

    Parameters
    ----------
    params : FeederParameters
        With the bowl's group: the starting values.
    measured_hz : sequence of float or None
        Measured bowl modes (Hz), numbered as the model's bowl modes ascending (the module
        docstring): a list without ``None`` is sorted and matched to bowl modes 1, 2, ...;
        ``None`` skips a mode (``identify``'s ``bowl_modes_hz``).
    keys : sequence of str
        Parameters to fit (of :data:`BOWL_FIT_KEYS`).
    settings : MeshSettings, optional
        The bowl's mesh (default ``feeder_model.bowl.DEFAULT_MESH``).
    max_evaluations : int
        Model evaluations at most.

    Raises
    ------
    FeederConfigError
        A rigid bowl, no or bad measured modes, a key that is not a bowl parameter, a
        measured mode the starting model cannot match (:data:`MATCH_FACTOR`).
    """
    numbers, measured = _check(params, measured_hz, keys)
    keys = tuple(keys)
    start = np.array([float(getattr(params, key)) for key in keys])
    low = np.log([max(SPECS_BY_NAME[k].low or 1e-12, 1e-12, v / 20.0) for k, v in zip(keys, start)])
    high = np.log([min(SPECS_BY_NAME[k].high or math.inf, v * 20.0) for k, v in zip(keys, start)])
    target = np.array(measured)
    index = np.array(numbers) - 1
    count = [0]
    with tempfile.TemporaryDirectory(prefix="feeder-model-bowl-fit-") as cache:

        def model(x):
            count[0] += 1
            trial = params.replace(**dict(zip(keys, (float(v) for v in np.exp(x)))))
            return trial, model_bowl_modes(trial, settings, cache)

        def residuals(x):
            try:
                _, modes = model(x)
            except FeederConfigError:
                return np.full(target.size, 1e3)    # outside the feasible geometry
            got = np.array([modes[j].frequency_hz if j < len(modes) else 0.0 for j in index])
            return (got - target) / target

        _, first = model(np.log(start))
        _check_matched(numbers, measured, first)
        result = scipy.optimize.least_squares(residuals, np.log(start), bounds=(low, high),
                                              x_scale=1.0, diff_step=1e-3,
                                              max_nfev=max_evaluations)
        fitted_params, fitted = model(result.x)
    return BowlFit(keys=keys, start=tuple(start.tolist()),
                   fitted=tuple(float(v) for v in np.exp(result.x)), measured_hz=measured,
                   mode_numbers=numbers,
                   model_start_hz=tuple(first[j].frequency_hz for j in index),
                   model_fitted_hz=tuple(fitted[j].frequency_hz for j in index),
                   harmonics=tuple(fitted[j].harmonic for j in index), evaluations=count[0],
                   params=fitted_params)
