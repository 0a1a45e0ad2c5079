"""The builds of a study: every sample drawn from the seed, up front, in spec order.

``u = numpy.random.default_rng(seed).random((d, n))`` then each parameter's inverse CDF:
the samples depend on the seed and n only, never on how the work is split later.
"""

from __future__ import annotations

import numpy as np

from feeder_model.batch.arrays import sample_spec
from feeder_model.studies.distributions import Distribution
from feeder_model.studies.spec import ToleranceSpec


def physical_distributions(spec: ToleranceSpec, truncate: bool) -> tuple:
    """``(name, Distribution)`` pairs, truncated to the physical ranges if ``truncate``."""
    if not truncate:
        return spec.parameters
    out = []
    for name, dist in spec.parameters:
        meta = sample_spec(name)
        out.append((name, dist.truncated(meta.low, meta.high)))
    return tuple(out)


def values_from_uniforms(distributions, u: np.ndarray) -> dict:
    """``{name: values}`` for uniform numbers ``u`` of shape (d, n)."""
    return {name: dist.ppf(row) for (name, dist), row in zip(distributions, u)}


def draw_samples(spec: ToleranceSpec, n: int, seed: int) -> dict:
    """The n builds of a Monte Carlo study: ``{parameter: array of n}``."""
    u = np.random.default_rng(seed).random((len(spec.parameters), n))
    # random() is in [0, 1): keep 0 off the inverse CDF's -inf.
    u = np.maximum(u, np.finfo(float).tiny)
    return values_from_uniforms(physical_distributions(spec, spec.out_of_range == "truncate"),
                                u)


def chunks(samples: dict, size: int) -> list:
    """Consecutive chunks of at most ``size`` builds (views)."""
    n = len(next(iter(samples.values())))
    return [{k: v[start:start + size] for k, v in samples.items()} for start in range(0, n, size)]


def distribution_summary(dist: Distribution) -> dict:
    """JSON description of a distribution (kind, parameters, truncation)."""
    if dist.kind == "choice":
        return {"kind": "choice", "values": list(dist.values), "p": list(dist.probabilities)}
    names = {"normal": ("mean", "sigma"), "uniform": ("low", "high"),
             "lognormal": ("median", "sigma_log")}[dist.kind]
    out = {"kind": dist.kind, names[0]: dist.location, names[1]: dist.spread}
    if dist.low is not None or dist.high is not None:
        out["truncate"] = [dist.low, dist.high]
    return out
