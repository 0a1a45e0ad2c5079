"""Distributions of a toleranced parameter: normal, uniform, lognormal, optionally truncated.

Each is sampled by its inverse CDF from uniform numbers ``u`` in (0, 1), so the Monte Carlo
(``u`` from the seed) and the Saltelli design (``u`` from the Sobol' sequence) go through the
same mapping, and a truncation to ``[lo, hi]`` is exact: ``x = F^-1(F(lo) + u (F(hi) -
F(lo)))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.stats

KINDS = ("normal", "uniform", "lognormal")


@dataclass(frozen=True)
class Distribution:
    """One parameter's build-to-build distribution (in the parameter's unit).

    Attributes
    ----------
    kind : str
        ``normal``, ``uniform`` or ``lognormal``.
    location, spread : float
        normal: mean and standard deviation; uniform: lower and upper bound; lognormal:
        the median ``exp(mu)`` and the standard deviation ``s`` of ``ln x``.
    low, high : float or None
        Truncation bounds (None: untruncated on that side).
    """

    kind: str
    location: float
    spread: float
    low: Optional[float] = None
    high: Optional[float] = None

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
        dist = self.frozen
        lo = 0.0 if self.low is None else float(dist.cdf(self.low))
        hi = 1.0 if self.high is None else float(dist.cdf(self.high))
        return lo, hi

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values for uniform numbers ``u`` in (0, 1) (inverse CDF of the truncated law)."""
        lo, hi = self.cdf_bounds()
        return np.asarray(self.frozen.ppf(lo + np.asarray(u) * (hi - lo)), dtype=float)

    def truncated(self, low: Optional[float], high: Optional[float]) -> "Distribution":
        """The same law truncated further to ``[low, high]`` (None: that side unchanged)."""
        new_low = self.low if low is None else (low if self.low is None else max(low, self.low))
        new_high = (self.high if high is None
                    else (high if self.high is None else min(high, self.high)))
        return Distribution(self.kind, self.location, self.spread, new_low, new_high)

    @property
    def mean(self) -> float:
        """Mean of the untruncated law."""
        return float(self.frozen.mean())


def lognormal_from_mean(mean: float, sigma_rel: float) -> tuple:
    """``(median, s)`` of the lognormal law with this mean and coefficient of variation."""
    s = math.sqrt(math.log1p(sigma_rel * sigma_rel))
    return mean / math.sqrt(1.0 + sigma_rel * sigma_rel), s
