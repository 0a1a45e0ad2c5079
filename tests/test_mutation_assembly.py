"""The assembly machine's bookkeeping against hand computations: ISO 22400-2's time elements
and factors (A = APT / PBT, P = PRI x PQ / APT, Q = GQ / PQ), Nakajima's six big losses, and a
single-server machine's throughput. Written for the survivors of scripts/mutation.sh (issue 25);
each test names the bug it catches."""

import math

import pytest

from feeder_model.assembly.oee import Ledger, Oee, TimeElements, six_big_losses


def elements():
    """A hand-made run of 100 s: 80 s production, 12 s breakdown, station a starved 3 s and
    track-jammed 2 s, station b starved 1 s and pick-jammed 2 s (sum 100 s)."""
    return TimeElements(100.0, 80.0, 12.0, 0.0, starved={"a": 3.0, "b": 1.0},
                        jam_track={"a": 2.0, "b": 0.0}, jam_pick={"a": 0.0, "b": 2.0})


def test_the_factors_are_iso_22400_2_of_the_elements_by_hand():
    """Catches a factor computed from the wrong element or count (PBT for APT, produced for
    good, a ratio inverted): 80 s of 100 s, 36 cycles of 2 s, 35 good:
    A = 0.8, P = 72 / 80 = 0.9, Q = 35 / 36, OEE = 0.7 (= PRI x GQ / PBT)."""
    oee = Oee.from_elements(elements(), 2.0, 36, 35)
    assert oee.availability == pytest.approx(0.8, rel=1e-15)
    assert oee.performance == pytest.approx(0.9, rel=1e-15)
    assert oee.quality == pytest.approx(35.0 / 36.0, rel=1e-15)
    assert oee.oee == pytest.approx(2.0 * 35 / 100.0, rel=1e-14)


def test_a_run_with_nothing_produced_has_zero_factors_not_a_division_error():
    """Catches the guards of an empty run dropped or turned (a ZeroDivisionError, or 1.0 for a
    machine that never ran): no planned time, no production, no cycles -> 0, 0, 0."""
    empty = TimeElements(0.0, 0.0, 0.0, 0.0)
    assert Oee.from_elements(empty, 2.0, 0, 0) == Oee(0.0, 0.0, 0.0)
    idle = TimeElements(10.0, 0.0, 10.0, 0.0)
    assert Oee.from_elements(idle, 2.0, 0, 0) == Oee(0.0, 0.0, 0.0)
    # one cycle produced, none good: quality 0, performance PRI x PQ / APT
    assert Oee.from_elements(TimeElements(10.0, 4.0, 6.0, 0.0), 2.0, 1, 0) == Oee(0.4, 0.5, 0.0)


def test_the_six_big_losses_by_hand_sum_with_the_fully_productive_time_to_the_plan():
    """Catches a loss computed from the wrong element (the minor stops without a station's jam,
    reduced speed from the good count, defects from the produced count), a row out of its
    place or its share of another total: breakdowns 12 s, setup 0, idling and minor stops
    3 + 2 + 1 + 2 = 8 s, reduced speed 80 - 2 x 36 = 8 s, defects 2 x (36 - 35) = 2 s, yield
    0; with PRI x GQ = 70 s they sum to 100 s."""
    rows = six_big_losses(elements(), 2.0, 36, 35)
    assert [r[0] for r in rows] == ["breakdowns", "setup and adjustments",
                                    "idling and minor stops", "reduced speed",
                                    "process defects", "reduced yield"]
    assert [r[2] for r in rows] == ["availability", "availability", "availability",
                                    "performance", "quality", "quality"]
    assert [r[3] for r in rows] == pytest.approx([12.0, 0.0, 8.0, 8.0, 2.0, 0.0], abs=1e-12)
    assert [r[4] for r in rows] == pytest.approx([0.12, 0.0, 0.08, 0.08, 0.02, 0.0], abs=1e-12)
    assert sum(r[3] for r in rows) + 2.0 * 35 == pytest.approx(100.0, abs=1e-12)
    # a blocked output is a minor stop too
    blocked = TimeElements(10.0, 8.0, 0.0, 2.0, starved={"a": 0.0}, jam_track={"a": 0.0},
                           jam_pick={"a": 0.0})
    assert six_big_losses(blocked, 2.0, 4, 4)[2][3] == pytest.approx(2.0, abs=1e-12)
    # an empty plan: the shares are of 1 s, not a division by zero
    assert six_big_losses(TimeElements(0.0, 0.0, 0.0, 0.0), 2.0, 0, 0)[0][4] == 0.0


def test_the_elements_sum_and_name_the_largest_loss():
    """Catches a station's element left out of the sum (``booked`` short of PBT), track and pick
    jams not both in a station's jam, or the largest loss taken as the smallest or
    mislabelled."""
    e = elements()
    assert e.booked == pytest.approx(100.0, abs=1e-12)
    assert e.jam("a") == 2.0 and e.jam("b") == 2.0
    assert e.station_loss("a") == 5.0 and e.station_loss("b") == 3.0
    assert e.largest_loss == ("breakdown", 12.0)
    jams = TimeElements(20.0, 10.0, 1.0, 0.5, starved={"a": 2.0, "b": 0.5},
                        jam_track={"a": 0.0, "b": 4.0}, jam_pick={"a": 0.0, "b": 2.0})
    assert jams.largest_loss == ("jam: b", 6.0)
    starved = TimeElements(20.0, 10.0, 1.0, 0.0, starved={"a": 9.0},
                           jam_track={"a": 0.0}, jam_pick={"a": 0.0})
    assert starved.largest_loss == ("starved: a", 9.0)
    blocked = TimeElements(20.0, 10.0, 1.0, 9.0, starved={"a": 0.0},
                           jam_track={"a": 0.0}, jam_pick={"a": 0.0})
    assert blocked.largest_loss == ("blocked", 9.0)


def test_from_totals_reads_each_station_s_own_elements():
    """Catches an element read under another key (a station's track jam as its pick jam, the
    breakdown as production)."""
    totals = {"production": 1.0, "breakdown": 2.0, "blocked": 3.0,
              ("starved", "a"): 4.0, ("jam_track", "a"): 5.0, ("jam_pick", "a"): 6.0,
              ("starved", "b"): 7.0, ("jam_track", "b"): 8.0, ("jam_pick", "b"): 9.0}
    e = TimeElements.from_totals(totals, 45.0, ("a", "b"))
    assert (e.planned, e.production, e.breakdown, e.blocked) == (45.0, 1.0, 2.0, 3.0)
    assert e.starved == {"a": 4.0, "b": 7.0}
    assert e.jam_track == {"a": 5.0, "b": 8.0}
    assert e.jam_pick == {"a": 6.0, "b": 9.0}


def test_the_ledger_books_each_second_once_in_total_and_in_its_bucket():
    """Catches a span booked twice or to the wrong bucket (a span across a bucket's edge not
    split, the last bucket missing), an empty or reversed span booked, or the bookings of a
    station under another's key: production [0, 25] and starved a [25, 32] and a breakdown
    [32, 40] in 10 s buckets give [10 P], [10 P], [5 P + 5 S], [2 S + 8 B]."""
    ledger = Ledger(("a", "b"), bucket_s=10.0)
    assert set(ledger.total) == {"production", "breakdown", "blocked", ("starved", "a"),
                                 ("starved", "b"), ("jam_track", "a"), ("jam_track", "b"),
                                 ("jam_pick", "a"), ("jam_pick", "b")}
    assert all(v == 0.0 for v in ledger.total.values())
    ledger.book("production", 0.0, 25.0)
    ledger.book(("starved", "a"), 25.0, 32.0)
    ledger.book("breakdown", 32.0, 40.0)
    ledger.book("breakdown", 40.0, 40.0)          # empty
    ledger.book("breakdown", 41.0, 40.0)          # reversed
    assert ledger.total["production"] == 25.0
    assert ledger.total[("starved", "a")] == 7.0 and ledger.total[("starved", "b")] == 0.0
    assert ledger.total["breakdown"] == 8.0
    assert len(ledger.buckets) == 4
    expected = [{"production": 10.0}, {"production": 10.0},
                {"production": 5.0, ("starved", "a"): 5.0},
                {("starved", "a"): 2.0, "breakdown": 8.0}]
    for bucket, want in zip(ledger.buckets, expected):
        assert {k: v for k, v in bucket.items() if v} == want
    # without buckets only the totals are kept
    plain = Ledger(("a",))
    plain.book("production", 0.0, 25.0)
    assert plain.buckets == [] and plain.total["production"] == 25.0


def test_a_span_starting_in_a_later_bucket_books_there():
    """Catches the buckets before a span's start not created (the span booked in the first
    bucket) or a start exactly on a bucket's edge booked into the bucket before: [20, 25] in
    10 s buckets is all in bucket 2; [0.3, 0.5] in 0.1 s buckets is bucket 3 and 4, though
    0.3 / 0.1 rounds to 2.9999999999999996."""
    ledger = Ledger((), bucket_s=10.0)
    ledger.book("production", 20.0, 25.0)
    assert [b["production"] for b in ledger.buckets] == [0.0, 0.0, 5.0]
    fine = Ledger((), bucket_s=0.1)
    fine.book("production", 0.3, 0.5)
    booked = [b["production"] for b in fine.buckets]
    assert sum(booked) == pytest.approx(0.2, abs=1e-15)
    assert booked[:2] == [0.0, 0.0] and max(booked[2:3] + [0.0]) < 1e-15


def test_a_span_under_way_counts_up_to_the_time_asked_and_in_full_once_committed():
    """Catches the span under way counted in full before it has passed (a machine's time
    elements running ahead of its clock), not at all, or booked twice on commit:
    production [0, 10] then a breakdown [10, 15], asked at 12 s: 10 s and 2 s; at 5 s: 5 s
    and 0; committed: 10 s and 5 s, and nothing under way."""
    ledger = Ledger(("a",))
    ledger.begin([("production", 0.0, 10.0), ("breakdown", 10.0, 15.0)])
    at12 = ledger.totals_at(12.0)
    assert (at12["production"], at12["breakdown"]) == (10.0, 2.0)
    at5 = ledger.totals_at(5.0)
    assert (at5["production"], at5["breakdown"]) == (5.0, 0.0)
    assert ledger.total["production"] == 0.0        # not booked before the commit
    ledger.commit()
    assert (ledger.total["production"], ledger.total["breakdown"]) == (10.0, 5.0)
    assert ledger.current == ()
    assert ledger.totals_at(20.0)["breakdown"] == 5.0
