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
#: the excitation's form; the damping ratios are one tuple).
FIXED_KEYS = ("architecture", "modal_damping")


@dataclass(frozen=True, eq=False)
class ParameterArrays:
    """The parameters of N feeders, each numeric parameter a 1-D float array of length N.

    Attributes
    ----------
    base : FeederParameters
        The parameter set the unsampled values come from.
    values : dict
        Every numeric parameter of ``base`` that is set, and every sampled one, in its SI unit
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
    """Mask of the values of parameter ``key`` outside its physical range (or not finite,
    within 1 deg of 90 deg for the angles, not integral for the counts)."""
    spec = SPECS_BY_NAME[key]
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
    spec = SPECS_BY_NAME[key]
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
        ``{parameter: 1-D array of N}`` in the parameter's unit; all the same length.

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
        if key not in SPECS_BY_NAME:
            raise unknown_key_error(key)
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
    for key, value in base.to_mapping().items():
        if key in arrays or key in FIXED_KEYS:
            continue
        arrays[key] = float(value)
    if base.architecture == "tangential" and "magnet_radius" not in arrays:
        raise FeederConfigError("magnet_radius: missing, required by architecture='tangential'")
    return ParameterArrays(base, arrays, size)
