"""The raw stream's link, without ROS: the sim's seeded drops and stamp jitter
(control/raw_link.RawFaults), its lockstep with the consumer (Lockstep) and the accelerometer
node's stream counts and diagnostic (control/stream_health.StreamHealth), against counts and
distributions worked out by hand."""

import math

import numpy as np
import pytest

from feeder_model.control.raw_link import Lockstep, RawFaults
from feeder_model.control.stream_health import StreamHealth
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.status import Level


def test_drops_are_the_fraction_asked_and_seeded():
    """5 % of 200 000 samples dropped within 4 binomial standard deviations (0.2 %), the same
    ones for the same seed, other ones for another. Bugs: the kept fraction dropped instead
    (95 %), an unseeded generator (runs not reproducible)."""
    times = np.arange(200_000) / 2000.0
    kept, stamps = RawFaults(0.05, 0.0, seed=3).apply(times)
    dropped = 1.0 - kept.size / times.size
    sigma = math.sqrt(0.05 * 0.95 / times.size)
    assert abs(dropped - 0.05) < 4 * sigma
    np.testing.assert_array_equal(stamps, times[kept])          # no jitter asked: exact
    again, _ = RawFaults(0.05, 0.0, seed=3).apply(times)
    other, _ = RawFaults(0.05, 0.0, seed=4).apply(times)
    np.testing.assert_array_equal(kept, again)
    assert not np.array_equal(kept, other)


def test_jitter_is_uniform_over_its_peak_to_peak_width():
    """1 ms of jitter (peak to peak): every stamp error within +-0.5 ms, standard deviation
    1 ms / sqrt(12) = 0.2887 ms within 1 %, mean 0 within 4 standard errors. Bugs: the width
    taken as the standard deviation or as +-1 ms (errors past 0.5 ms), a one-sided error."""
    times = np.arange(1, 100_001) / 2000.0
    kept, stamps = RawFaults(0.0, 1e-3, seed=5).apply(times)
    assert kept.size == times.size
    error = stamps - times
    assert np.max(np.abs(error)) <= 0.5e-3
    assert np.std(error) == pytest.approx(1e-3 / math.sqrt(12.0), rel=0.01)
    assert abs(np.mean(error)) < 4 * (1e-3 / math.sqrt(12.0)) / math.sqrt(times.size)


@pytest.mark.parametrize("drop, jitter", [(1.0, 0.0), (-0.1, 0.0), (0.0, -1e-3),
                                          (0.0, math.inf), (math.nan, 0.0)])
def test_bad_fault_settings_are_refused(drop, jitter):
    """Bugs: a drop fraction of 1 (nothing ever sent) or NaN accepted, a negative jitter."""
    with pytest.raises(FeederConfigError, match="raw_"):
        RawFaults(drop, jitter)


def test_lockstep_holds_while_the_consumer_lags_and_resumes():
    """max_lag 0.02 s: free up to 0.02 s ahead of the consumer's report (0 before any),
    held beyond, free again once it reports 0.015 s. Bugs: holding at exactly the allowed
    lag, a report that only counts when newer than the sim's time."""
    lockstep = Lockstep(0.02, timeout_s=2.0)
    assert not lockstep.holding(0.02, wall_s=0.0)
    assert lockstep.holding(0.03, wall_s=0.0)
    lockstep.received(0.015, wall_s=0.1)
    assert not lockstep.holding(0.03, wall_s=0.1)
    assert lockstep.holding(0.04, wall_s=0.1)
    lockstep.received(0.010, wall_s=0.2)      # an older report does not move it back
    assert lockstep.received_s == 0.015


def test_lockstep_gives_up_on_a_silent_consumer_and_resumes_on_its_report():
    """Held 2 s of wall time without a report: the consumer is lost (the samples it missed
    are never sent again: holding longer would hold for ever), the sim runs free; a report
    makes it lockstep again. Bugs: a deadlock on a lost sample, lost for ever after one gap."""
    lockstep = Lockstep(0.02, timeout_s=2.0)
    assert lockstep.holding(0.05, wall_s=10.0)
    assert lockstep.holding(0.05, wall_s=11.9)
    assert not lockstep.holding(0.05, wall_s=12.1) and lockstep.lost
    assert not lockstep.holding(5.0, wall_s=13.0)
    lockstep.received(4.0, wall_s=13.5)
    assert not lockstep.lost and lockstep.holding(5.0, wall_s=13.6)


def test_lockstep_off_never_holds():
    """raw_max_lag_s 0 is no lockstep. Bug: a sim that stops at 0 s without a consumer."""
    assert not Lockstep(0.0).holding(100.0, wall_s=0.0)


def test_stream_counts_by_hand():
    """2000 Hz for 1 s (2001 stamps 0..1 s), every 20th sample from k = 10 on missing (100),
    the sample k = 501 sent twice, k = 700 sent after k = 701: 1901 distinct samples,
    1 duplicate, 1 out of order, 100 dropped against the nominal 2000 Hz, rate 1900.0 Hz
    (1900 intervals a second over the last second). Bugs: duplicates counted as out of order
    or as samples, drops from the received rate (never any), a rate from the arrival count
    including duplicates."""
    health = StreamHealth(nominal_rate_hz=2000.0)
    order = [k for k in range(2001) if not (k >= 10 and (k - 10) % 20 == 0)]
    i = order.index(700)
    order[i], order[i + 1] = order[i + 1], order[i]
    order.insert(order.index(501) + 1, 501)
    for k in order:
        health.sample(k / 2000.0)
    assert health.received == len(order) == 1902
    assert health.duplicates == 1
    assert health.out_of_order == 1
    assert health.distinct == 1901
    assert health.dropped == 100
    assert health.rate_hz == pytest.approx(1900.0)


def test_stream_status_stale_and_fresh():
    """WARN "stale: <reason>" while stale, OK otherwise, the counts as key-values; no
    nominal rate: drops not counted (not 0, which would claim a perfect stream). Bugs: a stale
    stream reported OK, the counts missing from the diagnostic."""
    health = StreamHealth()
    for k in range(100):
        health.sample(k / 1000.0)
    stale = health.status("no sample for 0.2 s")
    assert stale.level is Level.WARN and stale.message == "stale: no sample for 0.2 s"
    values = dict(stale.values)
    assert values["samples_received"] == "100" and values["duplicates"] == "0"
    assert values["out_of_order"] == "0" and values["dropped"].startswith("unknown")
    assert float(values["sample_rate_hz"]) == pytest.approx(1000.0)
    fresh = health.status(None)
    assert fresh.level is Level.OK
