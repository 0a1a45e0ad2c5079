"""One chunk of builds: the outputs a study needs, per build (the task a Dask worker runs).

A chunk is independent of every other and of the worker it runs on: the same samples give
the same outputs, so a study's result does not depend on how many workers share it.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from feeder_model.batch import evaluate, feed_rates, natural_frequencies, parameter_arrays
from feeder_model.batch.arrays import outside_physical_range
from feeder_model.core.parameters import SPECS_BY_NAME, FeederParameters
from feeder_model.studies.spec import ToleranceSpec

#: The outputs of every build (flat names, units in :data:`OUTPUT_UNITS`).
OUTPUT_UNITS = {
    "natural_frequency_1": "Hz", "natural_frequency_2": "Hz", "natural_frequency_3": "Hz",
    "acceleration_bowl_vertical": "m/s^2", "acceleration_bowl_tangential": "m/s^2",
    "acceleration_base_vertical": "m/s^2", "acceleration_base_tangential": "m/s^2",
    "floor_force_vertical": "N", "floor_force_tangential": "N", "floor_force_torque": "N m",
    "magnet_force": "N", "feed_rate": "parts/min",
}
#: Largest spring count (the range of ``spring_count``).
MAX_SPRINGS = int(SPECS_BY_NAME["spring_count"].high)


def valid_mask(samples: Mapping) -> np.ndarray:
    """Builds whose every sampled value lies in its physical range."""
    n = len(next(iter(samples.values())))
    bad = np.zeros(n, dtype=bool)
    for key, values in samples.items():
        bad |= outside_physical_range(key, values)
    return ~bad


def evaluate_builds(samples: Mapping, *, base: FeederParameters, spec: ToleranceSpec,
                    feed: bool = False, retune: int = 0) -> dict:
    """The outputs of the builds of ``samples`` at the spec's operating point.

    Parameters
    ----------
    samples : Mapping
        ``{parameter: array of n}``.
    base : FeederParameters
        The nominal feeder.
    spec : ToleranceSpec
        Its operating point decides the drive of each build.
    feed : bool
        Also run the conveying solver (``feed_rate``, parts/min).
    retune : int
        Also compute mode 3 with 1..retune springs added to and removed from each build's
        own count (``retune_mode3_+1``, ``retune_mode3_-1``, ...; NaN where the count
        leaves 1..100).

    Returns
    -------
    dict of ndarray
        :data:`OUTPUT_UNITS` keys (``feed_rate`` only with ``feed``), each of n; NaN for a
        build outside the physical ranges (see :func:`valid_mask`), which is not evaluated.
    """
    valid = valid_mask(samples)
    n = valid.shape[0]
    good = {k: np.asarray(v, dtype=float)[valid] for k, v in samples.items()}
    op = spec.operating_point
    out = {key: np.full(n, np.nan) for key in OUTPUT_UNITS if key != "feed_rate" or feed}
    if not valid.any():
        return out
    if op.target_bowl_acceleration is None:
        result = evaluate(base, good, op.frequency_hz, op.magnet_force)
        force = result.magnet_force_n
        scale = 1.0
    else:
        # Linear model: the response per newton, times the force that reaches the target
        # (capped at the drive's limit).
        result = evaluate(base, good, op.frequency_hz, 1.0)
        per_newton = result.accelerations[op.target_output]
        force = np.minimum(op.target_bowl_acceleration / per_newton, op.max_magnet_force)
        scale = force
    for j in range(3):
        out[f"natural_frequency_{j + 1}"][valid] = result.natural_frequencies[:, j]
    for key, values in result.accelerations.items():
        if f"acceleration_{key}" in out:
            out[f"acceleration_{key}"][valid] = values * scale
    for key, values in result.floor_forces.items():
        out[f"floor_force_{key}"][valid] = values * scale
    out["magnet_force"][valid] = force
    if feed:
        # The drive of each build is known only now (a target acceleration scales it).
        arrays = parameter_arrays(base, good)
        out["feed_rate"][valid] = feed_rates(arrays, result.frequency_hz,
                                             result.response * scale)
    # Each build's own spring count (sampled or the nominal), changed by +-1..retune.
    counts = np.broadcast_to(good.get("spring_count", float(base.spring_count)),
                             (int(valid.sum()),))
    for k in range(1, retune + 1):
        for change in (k, -k):
            changed_count = counts + change
            possible = (changed_count >= 1) & (changed_count <= MAX_SPRINGS)
            mode3 = np.full(n, np.nan)
            if possible.any():
                changed = {key: v[possible] for key, v in good.items()}
                changed["spring_count"] = changed_count[possible]
                rows = np.flatnonzero(valid)[possible]
                mode3[rows] = natural_frequencies(base, changed)[:, 2]
            out[f"retune_mode3_{change:+d}"] = mode3
    return out
