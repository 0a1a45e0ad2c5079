"""The builds of a study: every sample drawn from the seed, in spec order.

``u = numpy.random.default_rng(seed).random((d, n))`` then each parameter's inverse CDF:
the samples depend on the seed and n only, never on how the work is split later. A chunk of
builds ``[start, start + size)`` is drawn on its own (:func:`draw_chunk`), the generator
advanced to its numbers (PCG64 ``advance``: one 64-bit draw per double), so a study of any
size never holds more than its chunks' uniforms, with the very numbers of the whole draw.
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


def chunk_uniforms(seed: int, d: int, n: int, start: int, size: int) -> np.ndarray:
    """Columns ``[start, start + size)`` of ``default_rng(seed).random((d, n))`` (d, size),
    drawn without the others: row j's numbers are draws ``j n + start`` onwards."""
    u = np.empty((d, size))
    for j in range(d):
        bits = np.random.PCG64(seed)        # default_rng(seed)'s generator
        bits.advance(j * n + start)
        u[j] = np.random.Generator(bits).random(size)
    return u


def draw_chunk(spec: ToleranceSpec, n: int, seed: int, start: int, size: int) -> dict:
    """Builds ``[start, start + size)`` of the n of a Monte Carlo study: ``{parameter: array
    of size}``, equal to the same slice of :func:`draw_samples`."""
    u = chunk_uniforms(seed, len(spec.parameters), n, start, size)
    # random() is in [0, 1): keep 0 off the inverse CDF's -inf.
    u = np.maximum(u, np.finfo(float).tiny)
    return values_from_uniforms(physical_distributions(spec, spec.out_of_range == "truncate"),
                                u)


def draw_samples(spec: ToleranceSpec, n: int, seed: int) -> dict:
    """The n builds of a Monte Carlo study: ``{parameter: array of n}``."""
    return draw_chunk(spec, n, seed, 0, n)


def blocks(n: int, size: int) -> list:
    """``(start, size)`` of consecutive chunks of at most ``size`` of n builds."""
    return [(start, min(size, n - start)) for start in range(0, n, size)]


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
