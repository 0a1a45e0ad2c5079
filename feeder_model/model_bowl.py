"""The flexible bowl for :class:`~feeder_model.model.FeederModel`: the FE bowl of the
parameters, reduced once and cached, and the mode listing of ``bowl_modes``.

The reduced bowl is cached in the process (keyed by its geometry, a frozen dataclass) on top
of :func:`feeder_model.bowl.reduced_bowl`'s disk cache, so that models that differ only in
the feeder's parameters (a parts load, a spring) share one reduction.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from feeder_model.core.coupling import ModeEntry
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.modal import compute_coupled_basis
from feeder_model.core.parameters import FeederParameters


def bowl_geometry(params: FeederParameters):
    """The :class:`feeder_model.bowl.BowlGeometry` of the parameters' bowl group."""
    from feeder_model.bowl import BowlGeometry
    return BowlGeometry(
        hub_radius_m=params.bowl_hub_radius, radius_m=params.bowl_radius,
        plate_thickness_m=params.bowl_plate_thickness, wall_height_m=params.bowl_wall_height,
        wall_thickness_m=(params.bowl_wall_thickness or 0.0) if params.bowl_wall_height > 0
        else 0.0,
        youngs_modulus_pa=params.bowl_youngs_modulus, poisson_ratio=params.bowl_poisson_ratio,
        density_kg_m3=params.bowl_density, damping_ratio=params.bowl_damping_ratio,
        mode_count=params.bowl_modes_kept, track_mass_kg=params.bowl_track_mass_kg)


@functools.lru_cache(maxsize=64)
def _reduced(geometry):
    from feeder_model.bowl import reduced_bowl
    return reduced_bowl(geometry)


@functools.lru_cache(maxsize=8)
def _full(geometry):
    from feeder_model.bowl import full_bowl
    return full_bowl(geometry)


def reduced_bowl_of(params: FeederParameters):
    """The Craig-Bampton reduced bowl of ``params`` (cached in the process and on disk)."""
    return _reduced(bowl_geometry(params))


def full_bowl_of(params: FeederParameters):
    """The unreduced FE bowl of ``params`` in the same layout (cached in the process)."""
    return _full(bowl_geometry(params))


def _check_max_frequency(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0.0:
        raise FeederConfigError(f"max_frequency_hz={value!r}: must be a positive, finite "
                                "frequency (Hz)")
    return float(value)


def clamped_entries(params: FeederParameters, max_frequency_hz: float) -> list:
    """The bowl alone, hub clamped: every harmonic's fixed-interface modes (kind "bowl")."""
    from feeder_model.bowl import clamped_modes
    return [ModeEntry(float(m.frequency_hz), int(m.harmonic), int(m.multiplicity), "bowl",
                      str(m.family))
            for m in clamped_modes(bowl_geometry(params), max_frequency_hz)
            if m.frequency_hz <= max_frequency_hz]


def coupled_entries(basis, max_frequency_hz: float) -> list:
    """The n = 0 modes of a coupled basis, with their kinds."""
    flexible = basis.flexible
    return [ModeEntry(float(f), 0, 1, kind, "" if kind == "feeder" else _family(flexible, j))
            for j, (f, kind) in enumerate(zip(basis.natural_frequencies_hz, flexible.kinds))
            if f <= max_frequency_hz]


def _family(flexible, j: int) -> str:
    """The family of the clamped mode that holds most of coupled mode j's bowl strain energy
    (``K_qq`` of the reduced bowl is diagonal: one stiffness per fixed-interface mode)."""
    bowl = flexible.bowl
    q = flexible.shapes[3:, j]
    if q.size == 0:
        return ""
    strain = q * q * np.diag(np.asarray(bowl.stiffness, dtype=float))[2:]
    return str(bowl.family[int(strain.argmax())])


def bowl_modes(model, *, clamped: bool, reduced: bool, max_frequency_hz: float) -> list:
    """:meth:`FeederModel.bowl_modes <feeder_model.model.FeederModel.bowl_modes>`.

    ``clamped=False``: the coupled n = 0 modes (feeder and bowl) and the bowl's n >= 1 modes,
    which the 3-DOF feeder leaves clamped: an n >= 2 mode has no resultant force or moment at
    the hub, an n = 1 mode only a lateral force and a rocking moment, which the model's
    support (``zp``, ``theta_p`` only) does not take up.
    """
    params = model.params
    if not params.has_bowl:
        raise FeederConfigError("bowl_radius: not given, the bowl is rigid (the bowl's "
                                "parameter group gives it its modes)")
    top = _check_max_frequency(max_frequency_hz)
    if clamped:
        return clamped_entries(params, top)
    basis = model.basis if reduced else compute_coupled_basis(params, full_bowl_of(params))
    entries = coupled_entries(basis, top)
    entries += [m for m in clamped_entries(params, top) if m.harmonic >= 1]
    return sorted(entries, key=lambda m: m.frequency_hz)


def mode_fields(model, modes: list, *, clamped: bool) -> list:
    """Each listed mode's deformation along the bowl's meridian, for the 3-D figure:
    ``(mode, field)`` with ``field`` (3, points) = (U_r, U_theta, U_z) at the reduced bowl's
    ``meridian_points_m``, scaled to a largest component of 1.

    A coupled n = 0 mode's bowl coordinates are ``T psi`` (the hub's ``zp``, ``theta_p`` and
    the modal coordinates) of the reduced model (the full model's shapes below 500 Hz are the
    same to the reduction's accuracy); an n >= 1 mode, and every clamped mode, is the clamped
    shape.
    """
    from feeder_model.core.coupling import hub_map
    bowl = reduced_bowl_of(model.params)
    meridian = np.asarray(bowl.meridian_displacement())
    basis = model.basis
    hub = hub_map(basis.constraint, meridian.shape[2] - 2)
    frequencies = np.asarray(basis.natural_frequencies_hz)
    out = []
    for mode in modes:
        if mode.harmonic == 0 and not clamped:
            j = int(np.argmin(np.abs(frequencies - mode.frequency_hz)))
            field = meridian @ (hub @ basis.flexible.shapes[:, j])
        else:
            k = [i for i, m in enumerate(bowl.clamped_modes)
                 if m.harmonic == mode.harmonic
                 and abs(m.frequency_hz - mode.frequency_hz) <= 1e-6 * m.frequency_hz]
            if not k or bowl.clamped_shapes is None:
                continue
            field = np.asarray(bowl.clamped_shapes)[:, :, k[0]]
        scale = float(np.max(np.abs(field)))
        out.append((mode, field / scale if scale > 0.0 else field))
    return out


def plot_modes(model, modes: list, path: str, *, clamped: bool) -> None:
    """The 3-D mode-shape figure of the bowl modes of ``modes`` written to ``path``
    (:func:`feeder_model.bowl.plots.plot_mode_shapes`: one panel per mode, the meridian's
    deformation revolved with its harmonic; the three feeder modes, which carry the bowl
    rigidly, are left out)."""
    from feeder_model.bowl.plots import mode_title, plot_mode_shapes
    bowl = reduced_bowl_of(model.params)
    pairs = [(m, field) for m, field in mode_fields(model, modes, clamped=clamped)
             if m.kind == "bowl"]   # the feeder modes carry the bowl rigidly
    if not pairs:
        raise FeederConfigError(f"--plot: no bowl mode up to the frequency asked for to draw "
                                f"({len(modes)} listed)")
    shapes = np.stack([field for _, field in pairs], axis=2)
    titles = [mode_title(m.frequency_hz, m.harmonic, clamped=clamped,
                         detail=m.family if m.harmonic == 0 else "")
              for m, _ in pairs]
    plot_mode_shapes(bowl.meridian_points_m, shapes, [m.harmonic for m, _ in pairs], titles,
                     path)
