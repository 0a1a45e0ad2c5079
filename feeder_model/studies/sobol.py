"""Global sensitivity: Sobol first-order and total indices with SALib (Saltelli sampling).

The Saltelli design (``SALib.sample.sobol.sample``, scrambled Sobol' sequence, seeded) is
drawn on the unit hypercube and mapped through each parameter's inverse CDF (the same mapping
as the Monte Carlo, :mod:`feeder_model.studies.distributions`), so the indices are of the
spec's distributions, not of uniform ranges. For the Saltelli design every point must be
evaluated: the distributions are truncated to the physical ranges. Indices and their 95 %
bootstrap confidence half-widths come from ``SALib.analyze.sobol.analyze``.
"""

from __future__ import annotations

import functools
from typing import Callable, Optional

import numpy as np

from feeder_model.core.parameters import FeederParameters
from feeder_model.studies.errors import StudyError
from feeder_model.studies.evaluation import evaluate_builds
from feeder_model.studies.execution import Runner
from feeder_model.studies.sampling import chunks, physical_distributions, values_from_uniforms
from feeder_model.studies.spec import ToleranceSpec

#: The outputs of ``sensitivity --global``; the feed rate is added with a track.
OUTPUTS = ("natural_frequency_3", "acceleration_bowl_vertical", "acceleration_bowl_tangential",
           "floor_force_vertical", "floor_force_tangential")
DEFAULT_BASE_SAMPLES = 1024
CHUNK = 65536
FEED_CHUNK = 16


#: The largest Saltelli base sample count. SALib's bootstrap holds N x 100 resamples of
#: every output (``r``, ``A[r]``, ``B[r]``, ``AB[r]``: ~5 arrays of 8 N 100 bytes), so the
#: memory grows with N: 2^16 took 0.76 GB and 10-30 s (3 parameters, no feed rate), 2^20
#: more than 7 GB and 2 minutes. The 95 % half-widths at 2^16: 0.013 at most (BFV, 3
#: parameters).
MAX_BASE_SAMPLES = 2 ** 16


def check_base_samples(n) -> int:
    """A Saltelli base sample count: a power of 2 in [16, :data:`MAX_BASE_SAMPLES`]."""
    if (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 16
            or n & (n - 1)):
        raise StudyError(f"--samples={n!r}: the Saltelli base sample count must be a power "
                         "of 2 in [16, 2^16]")
    if n > MAX_BASE_SAMPLES:
        raise StudyError(f"--samples={n!r}: at most 2^16 = {MAX_BASE_SAMPLES} (SALib's "
                         "bootstrap holds 100 resamples of each output, "
                         f"~{n * 100 * 8 * 5 / 1e9:.2g} GB at {n}); the indices' 95 % "
                         "half-widths at 2^16 are about 0.01")
    return int(n)


def sobol_indices(distributions, function: Callable, n: int, seed: int = 0,
                  runner: Optional[Runner] = None, chunk: int = CHUNK,
                  progress: Optional[Callable] = None, shared: Optional[dict] = None) -> dict:
    """Sobol indices of every output of ``function`` for independent inputs.

    Parameters
    ----------
    distributions : sequence of tuple
        The inputs, as ``(name, distribution)`` pairs.
    function : callable
        ``function(samples, **shared) -> {output: array}`` with ``samples`` a
        ``{name: array}`` chunk; run by ``runner`` over chunks of ``chunk`` points.
    n : int
        Saltelli base sample count (a power of 2); ``n (d + 2)`` evaluations.
    seed : int
        Seed of the scrambled Sobol' sequence and of the bootstrap (0 included: the same
        seed gives the same indices and the same confidence half-widths).

    Returns
    -------
    dict
        ``{output: {name: {"first", "total", "first_conf", "total_conf"}}}``.
    """
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample
    n = check_base_samples(n)
    names = [name for name, _ in distributions]
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    u = sample.sample(problem, n, calc_second_order=False, seed=seed)
    tiny = np.finfo(float).eps
    u = np.clip(u, tiny, 1.0 - tiny)
    points = values_from_uniforms(distributions, u.T)
    runner = runner or Runner()
    parts = runner.map(function, chunks(points, chunk), shared or {}, progress)
    result = {}
    for key in parts[0]:
        y = np.concatenate([p[key] for p in parts])
        if not np.all(np.isfinite(y)):
            raise StudyError(f"{key}: the model gave a non-finite value on the Saltelli design")
        # SALib seeds its bootstrap only for a truthy seed (``if seed:``): 0 would draw
        # from numpy's global state, unseeded. A SeedSequence is always truthy and gives
        # default_rng(seed)'s stream, the same as SALib's for every other seed.
        indices = analyze.analyze(problem, y, calc_second_order=False, conf_level=0.95,
                                  seed=np.random.SeedSequence(seed))
        result[key] = {name: {"first": float(indices["S1"][i]),
                              "total": float(indices["ST"][i]),
                              "first_conf": float(indices["S1_conf"][i]),
                              "total_conf": float(indices["ST_conf"][i])}
                       for i, name in enumerate(names)}
    return result


def _feeder_outputs(samples, *, base, spec, feed, outputs) -> dict:
    values = evaluate_builds(samples, base=base, spec=spec, feed=feed)
    return {key: values[key] for key in outputs}


def has_track(base: FeederParameters) -> bool:
    """Whether the feeder's track is described (the conveying keys are set)."""
    from feeder_model.conveying.solver import REQUIRED_TRACK_KEYS
    return all(getattr(base, key) is not None for key in REQUIRED_TRACK_KEYS)


def global_sensitivity(base: FeederParameters, spec: ToleranceSpec,
                       n: int = DEFAULT_BASE_SAMPLES, seed: Optional[int] = None,
                       runner: Optional[Runner] = None, feed: Optional[bool] = None,
                       progress: Optional[Callable] = None) -> dict:
    """Sobol indices of mode 3, the bowl accelerations, the floor forces (and the feed rate).

    Parameters
    ----------
    base : FeederParameters
        The nominal feeder.
    spec : ToleranceSpec
        The distributions and the operating point (its criteria are not used).
    n : int
        Saltelli base sample count (power of 2).
    seed : int, optional
        Default the spec's, else 0.
    feed : bool, optional
        Include the feed rate (parts/min); default: when the feeder has a track.

    Returns
    -------
    dict
        ``{output: {parameter: {first, total, first_conf, total_conf}}}``.
    """
    if seed is None:
        seed = 0 if spec.seed is None else spec.seed
    if feed is None:
        feed = has_track(base)
    outputs = OUTPUTS + (("feed_rate",) if feed else ())
    function = functools.partial(_feeder_outputs, feed=feed, outputs=outputs)
    return sobol_indices(physical_distributions(spec, truncate=True), function, n, seed,
                         runner, FEED_CHUNK * 4 if feed else CHUNK, progress,
                         {"base": base, "spec": spec})
