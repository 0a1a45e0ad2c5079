"""The tolerance studies' distributions (feeder_model.studies.distributions) against closed
forms and scipy (survivors of studies/distributions' mutation sample, issue 25 item 3)."""

import math

import pytest
import scipy.stats

from feeder_model.studies.distributions import Distribution, lognormal_from_mean


@pytest.mark.parametrize("mean, cv", [(350000.0, 0.05), (24.0, 0.3), (1.0, 1.0)])
def test_lognormal_from_mean_has_that_mean_and_coefficient_of_variation(mean, cv):
    """(median, s) of the lognormal law of a given mean and coefficient of variation: scipy's
    lognorm(s, scale=median) has that mean and std / mean = cv (closed form: median = mean /
    sqrt(1 + cv^2), s^2 = ln(1 + cv^2)). Bug: sqrt(1 - cv^2) (a mean 0.25 % high at 5 %,
    undefined at cv >= 1)."""
    median, s = lognormal_from_mean(mean, cv)
    law = scipy.stats.lognorm(s=s, scale=median)
    assert law.mean() == pytest.approx(mean, rel=1e-12)
    assert law.std() / law.mean() == pytest.approx(cv, rel=1e-12)


def test_a_choice_truncated_keeps_the_values_inside_renormalised():
    """A choice of 1, 2, 3, 4 with probabilities 0.1, 0.2, 0.3, 0.4 truncated to [2, 3]: 2 and 3
    with 0.2 / 0.5 and 0.3 / 0.5; to [2, None]: 2, 3, 4 with 0.2 / 0.9 ...; to [None, 2]: 1 and
    2. Bugs: the kept values or their probabilities lost, a side's "None" taken as a bound."""
    law = Distribution.choice([4.0, 1.0, 3.0, 2.0], [0.4, 0.1, 0.3, 0.2])
    both = law.truncated(2.0, 3.0)
    assert both.values == (2.0, 3.0)
    assert both.probabilities == pytest.approx((0.4, 0.6), rel=1e-12)
    above = law.truncated(2.0, None)
    assert above.values == (2.0, 3.0, 4.0)
    assert above.probabilities == pytest.approx((2 / 9, 3 / 9, 4 / 9), rel=1e-12)
    below = law.truncated(None, 2.0)
    assert below.values == (1.0, 2.0)
    assert below.probabilities == pytest.approx((1 / 3, 2 / 3), rel=1e-12)
    assert both.mean == pytest.approx(2.6, rel=1e-12)


def test_a_continuous_law_truncated_narrows_its_bounds():
    """A normal law truncated to [0, 10], then to [2, None], then to [None, 8] and to [-5, 20]:
    the bounds [2, 10], [2, 8], and the tighter of each pair kept. Bugs: a given bound
    ignored, the law's own bound replacing a tighter new one, min() of one value."""
    law = Distribution("normal", 5.0, 2.0).truncated(0.0, 10.0)
    assert (law.low, law.high) == (0.0, 10.0)
    law = law.truncated(2.0, None)
    assert (law.low, law.high) == (2.0, 10.0)
    law = law.truncated(None, 8.0)
    assert (law.low, law.high) == (2.0, 8.0)
    law = law.truncated(-5.0, 20.0)
    assert (law.low, law.high) == (2.0, 8.0)
    assert (law.kind, law.location, law.spread) == ("normal", 5.0, 2.0)
    assert math.isclose(law.mean, 5.0)
