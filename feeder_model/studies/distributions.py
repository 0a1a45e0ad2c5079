"""Distributions of a toleranced parameter: normal, uniform, lognormal (optionally truncated),
and choice (a discrete law over listed values, e.g. spring counts).

Each is sampled by its inverse CDF from uniform numbers ``u`` in (0, 1), so the Monte Carlo
(``u`` from the seed) and the Saltelli design (``u`` from the Sobol' sequence) go through the
same mapping, and a truncation to ``[lo, hi]`` is exact: ``x = F^-1(F(lo) + u (F(hi) -
F(lo)))``. For ``choice`` the inverse CDF is the smallest value whose cumulative probability
exceeds ``u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.stats

KINDS = ("normal", "uniform", "lognormal", "choice")


@dataclass(frozen=True)
class Distribution:
    """One parameter's build-to-build distribution (in the parameter's unit).

    Attributes
    ----------
    kind : str
        ``normal``, ``uniform``, ``lognormal`` or ``choice``.
    location, spread : float
        normal: mean and standard deviation; uniform: lower and upper bound; lognormal:
        the median ``exp(mu)`` and the standard deviation ``s`` of ``ln x``; choice: unused
        (0).
    low, high : float or None
        Truncation bounds (None: untruncated on that side).
    values, probabilities : tuple of float
        choice: the values, ascending, and the probability of each (summing to 1).
    """

    kind: str
    location: float
    spread: float
    low: Optional[float] = None
    high: Optional[float] = None
    values: tuple = ()
    probabilities: tuple = ()

    @classmethod
    def choice(cls, values, probabilities) -> "Distribution":
        """A discrete law: ``values[i]`` with probability ``probabilities[i]`` (any order)."""
        pairs = sorted(zip(values, probabilities))
        return cls("choice", 0.0, 0.0, values=tuple(float(v) for v, _ in pairs),
                   probabilities=tuple(float(p) for _, p in pairs))

    @property
    def frozen(self):
        """The scipy.stats distribution (untruncated)."""
        if self.kind == "normal":
            return scipy.stats.norm(loc=self.location, scale=self.spread)
        if self.kind == "uniform":
            return scipy.stats.uniform(loc=self.location, scale=self.spread - self.location)
        return scipy.stats.lognorm(s=self.spread, scale=self.location)

    def cdf_bounds(self) -> tuple:
        """``(F(low), F(high))``: the probability mass kept by the truncation."""
        if self.kind == "choice":
            return 0.0, 1.0   # truncated by dropping values (see truncated)
        dist = self.frozen
        lo = 0.0 if self.low is None else float(dist.cdf(self.low))
        hi = 1.0 if self.high is None else float(dist.cdf(self.high))
        return lo, hi

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values for uniform numbers ``u`` in (0, 1) (inverse CDF of the truncated law)."""
        if self.kind == "choice":
            cumulative = np.cumsum(self.probabilities)
            index = np.searchsorted(cumulative, np.asarray(u, dtype=float), side="right")
            return np.asarray(self.values)[np.minimum(index, len(self.values) - 1)]
        lo, hi = self.cdf_bounds()
        return np.asarray(self.frozen.ppf(lo + np.asarray(u) * (hi - lo)), dtype=float)

    def truncated(self, low: Optional[float], high: Optional[float]) -> "Distribution":
        """The same law truncated further to ``[low, high]`` (None: that side unchanged); a
        choice keeps the values inside, their probabilities renormalized (all of them if
        none is inside: the spec parser refuses such values)."""
        if self.kind == "choice":
            kept = [(v, p) for v, p in zip(self.values, self.probabilities)
                    if (low is None or v >= low) and (high is None or v <= high)]
            if not kept or len(kept) == len(self.values):
                return self
            total = sum(p for _, p in kept)
            return Distribution.choice([v for v, _ in kept], [p / total for _, p in kept])
        new_low = self.low if low is None else (low if self.low is None else max(low, self.low))
        new_high = (self.high if high is None
                    else (high if self.high is None else min(high, self.high)))
        return Distribution(self.kind, self.location, self.spread, new_low, new_high)

    @property
    def mean(self) -> float:
        """Mean of the untruncated law."""
        if self.kind == "choice":
            return float(np.dot(self.values, self.probabilities))
        return float(self.frozen.mean())


def lognormal_from_mean(mean: float, sigma_rel: float) -> tuple:
    """``(median, s)`` of the lognormal law with this mean and coefficient of variation."""
    s = math.sqrt(math.log1p(sigma_rel * sigma_rel))
    return mean / math.sqrt(1.0 + sigma_rel * sigma_rel), s
