"""The parameters of N feeders as arrays: a base parameter set plus sampled values.

Every sampled value is checked against the physical range of its
:class:`~feeder_model.core.parameters.ParameterSpec` (the ranges that keep the eigenproblem
well-posed); a value outside it is an error naming the key, never silently used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import (SINGULAR_ANGLE_MARGIN_DEG, SPECS_BY_NAME,
                                          FeederParameters, unknown_key_error)

#: Parameters that may not vary from feeder to feeder in one batch (the architecture decides
#: the excitation's form; the damping ratios vary as :data:`DAMPING_KEYS`).
FIXED_KEYS = ("architecture", "modal_damping")
#: The modal damping ratio of each mode (ascending frequency) as a sample key: element j of
#: ``modal_damping``, with its range.
DAMPING_KEYS = ("modal_damping_1", "modal_damping_2", "modal_damping_3")


def sample_spec(key: str):
    """The :class:`~feeder_model.core.parameters.ParameterSpec` of a sample key (a parameter
    name or one of :data:`DAMPING_KEYS`, whose range is that of ``modal_damping``'s elements);
    None for an unknown key."""
    return SPECS_BY_NAME["modal_damping"] if key in DAMPING_KEYS else SPECS_BY_NAME.get(key)


def nominal_values(base: FeederParameters) -> dict:
    """Every numeric value of ``base`` by sample key (``modal_damping`` as its three
    :data:`DAMPING_KEYS`); unset optional parameters left out."""
    values = {key: float(value) for key, value in base.to_mapping().items()
              if key not in FIXED_KEYS and value is not None}
    values.update(zip(DAMPING_KEYS, (float(z) for z in base.modal_damping)))
    return values


@dataclass(frozen=True, eq=False)
class ParameterArrays:
    """The parameters of N feeders, each numeric parameter a 1-D float array of length N.

    Attributes
    ----------
    base : FeederParameters
        The parameter set the unsampled values come from.
    values : dict
        Every numeric parameter of ``base`` that is set (the damping ratios as
        :data:`DAMPING_KEYS`), and every sampled one, in its SI unit
        (degrees for ``_deg`` keys): a 1-D array of N for a sampled parameter, a float for
        the others (numpy broadcasts it, so a constant is computed once, not N times).
    size : int
        N.
    """

    base: FeederParameters
    values: dict
    size: int

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]

    def chunk(self, start: int, stop: int) -> "ParameterArrays":
        """The feeders ``start:stop`` (views, no copy)."""
        return ParameterArrays(self.base,
                               {k: v[start:stop] if isinstance(v, np.ndarray) else v
                                for k, v in self.values.items()},
                               max(0, min(stop, self.size) - start))

    def full(self, key: str) -> np.ndarray:
        """The values of ``key`` as an array of N (a broadcast view for a constant)."""
        return np.broadcast_to(np.asarray(self.values[key], dtype=float), (self.size,))

    @property
    def base_sensor_radius(self) -> np.ndarray:
        """Radius of the base tangential acceleration (m): default ``mount_radius``."""
        return self.values.get("base_sensor_radius", self.values["mount_radius"])

    @property
    def bowl_sensor_radius(self) -> np.ndarray:
        """Radius of the bowl tangential acceleration (m): default ``spring_radius``."""
        return self.values.get("bowl_sensor_radius", self.values["spring_radius"])


def outside_physical_range(key: str, values: np.ndarray) -> np.ndarray:
    """Mask of the values of sample key ``key`` (see :func:`sample_spec`) outside its physical
    range (or not finite, within 1 deg of 90 deg for the angles, not integral for the
    counts)."""
    spec = sample_spec(key)
    values = np.asarray(values, dtype=float)
    bad = ~np.isfinite(values)
    if spec.low is not None:
        bad |= (values <= spec.low) if spec.low_open else (values < spec.low)
    if spec.high is not None:
        bad |= values > spec.high
    if key in ("spring_angle_deg", "spring_twist_deg"):
        bad |= np.abs(np.abs(values) - 90.0) <= SINGULAR_ANGLE_MARGIN_DEG
    if spec.kind == "int":
        bad |= values != np.round(values)
    return bad


def _check_range(key: str, values: np.ndarray) -> None:
    spec = sample_spec(key)
    bad = outside_physical_range(key, values)
    count = int(np.count_nonzero(bad))
    if count:
        first = float(values[np.flatnonzero(bad)[0]])
        kind = "integers" if spec.kind == "int" else "values"
        raise FeederConfigError(
            f"{key}={first!r}: {count} of {values.size} sampled {kind} outside the physical "
            f"range {spec.range_text} {spec.unit}".rstrip())


def parameter_arrays(base: FeederParameters, samples: Mapping) -> ParameterArrays:
    """Broadcast ``base`` to the N feeders of ``samples`` and validate the samples.

    Parameters
    ----------
    base : FeederParameters
        The values of every parameter that is not sampled.
    samples : Mapping
        ``{parameter: 1-D array of N}`` in the parameter's unit; all the same length. The
        damping ratio of mode j is the key ``modal_damping_j`` (:data:`DAMPING_KEYS`).

    Returns
    -------
    ParameterArrays

    Raises
    ------
    FeederConfigError
        For an unknown or non-numeric key, arrays of different lengths, or a value outside the
        physical range (naming the key, the count and the first offending value).
    """
    arrays = {}
    size = None
    for key, raw in samples.items():
        if sample_spec(key) is None:
            raise unknown_key_error(key)
        if key == "modal_damping":
            raise FeederConfigError(f"{key}: vary the ratio of each mode as "
                                    f"{', '.join(DAMPING_KEYS)}")
        if key in FIXED_KEYS:
            raise FeederConfigError(f"{key}: cannot vary across a batch of feeders")
        values = np.asarray(raw, dtype=float)
        if values.ndim != 1:
            raise FeederConfigError(f"{key}: samples must be a 1-D array, got shape "
                                    f"{values.shape}")
        if size is None:
            size = values.shape[0]
        elif values.shape[0] != size:
            raise FeederConfigError(f"{key}: {values.shape[0]} samples, the others have {size}")
        _check_range(key, values)
        arrays[key] = values
    if size is None:
        size = 1
    for key, value in nominal_values(base).items():
        arrays.setdefault(key, value)
    if base.architecture == "tangential" and "magnet_radius" not in arrays:
        raise FeederConfigError("magnet_radius: missing, required by architecture='tangential'")
    return ParameterArrays(base, arrays, size)
