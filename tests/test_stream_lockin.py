"""The lock-in on a raw timestamped stream (sensing/stream_lockin.py) against a closed form and
against the virtual feeder's own lock-in (sensing/lockin.py) on the same feeder motion."""

import math

import numpy as np
import pytest

from feeder_model.sensing.lockin import LockIn
from feeder_model.sensing.stream_lockin import StreamLockIn
from feeder_model.dynamics.time_domain import TimeStepper

RATE = 2000.0
F = 50.0


def _feed(demod, t, vertical, tangential, sync):
    for s in sync:
        demod.add_sync(s)
    for ti, v, h in zip(t, vertical, tangential):
        demod.add_sample(ti, v, h)


def test_a_sinusoid_gives_its_amplitude_and_phase():
    """a = 3 cos(phi - 0.5), 2 cos(phi + 2.0): the closed form. Catches the phase sign
    (e^{+i phi}), the factor 2, a window not of whole periods and sync stamps taken as the
    force's zero crossings instead of its peaks."""
    t = np.arange(0.0, 0.3, 1.0 / RATE)
    phi = 2 * np.pi * F * t
    demod = StreamLockIn(periods=5, frequency_hz=F)
    _feed(demod, t, 3.0 * np.cos(phi - 0.5), 2.0 * np.cos(phi + 2.0), np.arange(16) / F)
    m = demod.measure()
    assert not m.stale
    assert m.vertical == pytest.approx(3.0, rel=1e-6)
    assert m.vertical_phase_deg == pytest.approx(math.degrees(-0.5), abs=1e-4)
    assert m.tangential == pytest.approx(2.0, rel=1e-6)
    assert m.tangential_phase_deg == pytest.approx(math.degrees(2.0), abs=1e-4)


@pytest.fixture(scope="module")
def feeder_motion(bfv):
    """0.6 s of the BFV starting at 49 Hz from rest (a transient: the amplitude still grows),
    sampled at 2 kHz, with the drive phase of the stepper."""
    stepper = TimeStepper(bfv, RATE, 49.0, 325.0)
    s = stepper.advance(int(0.6 * RATE))
    phase = 2 * np.pi * 49.0 * s.time
    return s.time, phase, s.acceleration["bowl_vertical"], s.acceleration["bowl_tangential"]


def _reference(motion):
    t, phase, v, h = motion
    lockin = LockIn(5)
    av, pv = lockin.demodulate(v, phase, 49.0, RATE)
    ah, ph = lockin.demodulate(h, phase, 49.0, RATE)
    return av, math.degrees(pv), ah, math.degrees(ph)


def test_a_clean_stream_equals_the_virtual_feeders_lockin(feeder_motion):
    """Uniform stamps, every sample: within 0.1 % and 0.1 deg of LockIn.demodulate on the
    same samples. Catches a window of another length or weights that are not Hann."""
    t, phase, v, h = feeder_motion
    demod = StreamLockIn(periods=5, frequency_hz=49.0)
    _feed(demod, t, v, h, np.arange(0, 31) / 49.0)
    m = demod.measure()
    av, pv, ah, ph = _reference(feeder_motion)
    assert m.vertical == pytest.approx(av, rel=1e-3)
    assert m.vertical_phase_deg == pytest.approx(pv, abs=0.1)
    assert m.tangential == pytest.approx(ah, rel=1e-3)
    assert m.tangential_phase_deg == pytest.approx(ph, abs=0.1)


def _demodulate(motion, rng, jitter_s=0.0, drop=0.05, duplicate=0.02):
    """One window of the feeder motion with drops, duplicates, shuffled order and stamps
    jittered uniformly by +/-jitter_s."""
    t, phase, v, h = motion
    index = np.flatnonzero(rng.random(t.size) >= drop)
    index = np.concatenate([index, rng.choice(index, size=int(duplicate * index.size))])
    rng.shuffle(index)
    stamps = t + rng.uniform(-jitter_s, jitter_s, t.size) if jitter_s else t
    demod = StreamLockIn(periods=5, frequency_hz=49.0)
    _feed(demod, stamps[index], v[index], h[index], np.arange(0, 31) / 49.0)
    return demod.measure()


def test_dropped_duplicated_out_of_order_samples_match_in_every_window(feeder_motion):
    """5 % of the samples dropped, 2 % sent twice, delivered in shuffled order, 20 draws:
    every window within 0.5 % and 0.5 deg of the virtual feeder's lock-in on the clean
    samples (the worst is 0.3 %, 0.13 deg). Catches samples used in arrival order,
    duplicates counted twice and equal weights on unequal spacing (a dropped sample then
    biases the window by ~1/N)."""
    av, pv, ah, ph = _reference(feeder_motion)
    for seed in range(20):
        m = _demodulate(feeder_motion, np.random.default_rng(seed))
        assert m.vertical == pytest.approx(av, rel=0.005), seed
        assert m.vertical_phase_deg == pytest.approx(pv, abs=0.5), seed
        assert m.tangential == pytest.approx(ah, rel=0.005), seed
        assert m.tangential_phase_deg == pytest.approx(ph, abs=0.5), seed


def test_one_ms_of_stamp_jitter_is_unbiased_and_scatters_as_theory_says(feeder_motion):
    """Stamps jittered uniformly by +/-0.5 ms (1 ms peak to peak, sigma_t = 0.29 ms) on top
    of the drops: 40 windows. Their mean is within 0.5 % and 0.5 deg of the clean lock-in
    (the jitter's bias is 1 - sinc(omega a) = 0.4 %), and their scatter is what the stamp
    noise must give on one window, A omega sigma_t / sqrt(2 N_eff) = 0.56 % (N_eff = 2 N / 3
    for the Hann window, N = 200 samples): between 0.3 % and 0.9 %. A single 0.1 s window at
    2 kHz cannot do better than that. Catches jittered stamps sorted wrongly or dropped as
    duplicates (a larger scatter) and a phase bias from the jitter."""
    av, pv, _, _ = _reference(feeder_motion)
    draws = [_demodulate(feeder_motion, np.random.default_rng(100 + k), jitter_s=0.5e-3)
             for k in range(40)]
    amplitude = np.array([m.vertical / av - 1 for m in draws])
    phase = np.array([m.vertical_phase_deg - pv for m in draws])
    assert abs(amplitude.mean()) < 0.005 and abs(phase.mean()) < 0.5
    assert 0.003 < amplitude.std() < 0.009


def test_a_gap_turns_the_measurement_stale_until_a_whole_window_follows():
    """A 60 ms gap (stale after 50 ms): stale right after it and until 5 periods of samples
    have come, then the closed-form value again. Catches a window that spans the gap (its
    Hann weights then average over missing motion) and a stale state that never ends."""
    demod = StreamLockIn(periods=5, stale_after_s=0.05, frequency_hz=F)
    t = np.arange(0.0, 0.5, 1.0 / RATE)
    t = t[(t < 0.2) | (t >= 0.26)]
    phi = 2 * np.pi * F * t
    _feed(demod, t, 3.0 * np.cos(phi), np.zeros_like(t), np.arange(26) / F)
    assert demod.measure(now_s=0.5).stale is False
    demod2 = StreamLockIn(periods=5, stale_after_s=0.05, frequency_hz=F)
    early = t < 0.3   # 40 ms of samples after the gap: less than the 100 ms window
    _feed(demod2, t[early], 3.0 * np.cos(phi[early]), np.zeros(early.sum()), np.arange(16) / F)
    m = demod2.measure(now_s=0.3)
    assert m.stale and "gap" in m.reason and math.isnan(m.vertical)
    late = demod.measure()
    assert late.vertical == pytest.approx(3.0, rel=1e-6)
    # The newest sample too old for the present time: stale.
    assert demod.measure(now_s=0.5 + 0.051).stale


def test_no_sync_reference_is_stale():
    """Catches demodulating on an extrapolated phase long after the drive reference stopped."""
    demod = StreamLockIn(periods=5, stale_after_s=0.05, frequency_hz=F)
    t = np.arange(0.0, 0.5, 1.0 / RATE)
    _feed(demod, t, np.cos(2 * np.pi * F * t), np.zeros_like(t), np.arange(10) / F)  # to 0.18 s
    m = demod.measure()
    assert m.stale and "sync" in m.reason


def test_raw_stream_resamples_and_marks_every_period_start():
    """The sim node's raw stand-in: a 50 Hz phase fed in 7 uneven chunks at 5 kHz gives sync
    stamps at k / 50 s and samples on the 2 kHz grid with no sample lost or repeated at chunk
    joints. Catches a sync at the force's zero crossing instead of its peak and an
    off-by-one at the joints."""
    from feeder_model.sensing.stream_lockin import RawStream
    t = np.arange(0, 5001) / 5000.0
    phase = 2 * np.pi * F * t + 0.3
    raw = RawStream(2000.0)
    times, values, syncs = [], [], []
    for chunk in np.array_split(np.arange(t.size), 7):
        grid, v, _, sync = raw.add(t[chunk], phase[chunk], np.cos(phase[chunk]),
                                   np.zeros(chunk.size))
        times += list(grid)
        values += list(v)
        syncs += list(sync)
    assert np.allclose(times, np.arange(0, 2001) / 2000.0, atol=1e-12)
    assert np.allclose(values, np.cos(2 * np.pi * F * np.array(times) + 0.3), atol=2e-3)
    expected = (np.arange(1, 51) - 0.3 / (2 * np.pi)) / F
    assert np.allclose(syncs, expected, atol=1e-9)


# ------------------------------------------------------------------ exact checks (issue 17)
# Most checks below use the analytic-signal identity: with vertical = A cos(phi + theta) and
# tangential = -A sin(phi + theta), (z_v - i z_h) / 2 is the lock-in of A e^{i(phi + theta)},
# 2 sum W_n A e^{i theta} / sum W_n = 2 A e^{i theta} for ANY weights W_n, provided the reference
# phase the lock-in uses equals the drive phase phi at every weighted sample. The result is
# then A e^{i theta} to rounding (1e-9 here), whatever the window, the spacing or the holes,
# and any error of the reference phase shows. Stamps k / 1024 s, a 64 Hz drive and windows of
# 1/64 s multiples are binary fractions: window edges, gaps and ages compare exactly.

A_TRUE, THETA_TRUE = 2.0, 0.7
BIN_RATE, BIN_F = 1024.0, 64.0


def _analytic_signal(phase, amplitude=A_TRUE, theta=THETA_TRUE):
    return amplitude * np.cos(phase + theta), -amplitude * np.sin(phase + theta)


def _analytic_value(m):
    """(z_v - i z_h) / 2 from a measurement's amplitudes and phases."""
    zv = m.vertical * np.exp(1j * np.radians(m.vertical_phase_deg))
    zh = m.tangential * np.exp(1j * np.radians(m.tangential_phase_deg))
    return (zv - 1j * zh) / 2


def _assert_exact(m, amplitude=A_TRUE, theta=THETA_TRUE):
    assert not m.stale, m.reason
    assert m.reason == ""
    assert abs(_analytic_value(m) - amplitude * np.exp(1j * theta)) < 1e-9 * amplitude


def _binary_lockin(n, syncs, periods=4, stale_after_s=0.0625):
    """A 64 Hz lock-in fed the samples k / 1024 s for k in ``n`` of the analytic signal on the
    drive phase 2 pi 64 t (drive periods starting at multiples of 1/64 s) and ``syncs``."""
    demod = StreamLockIn(periods=periods, stale_after_s=stale_after_s, frequency_hz=BIN_F)
    t = np.asarray(n, dtype=float) / BIN_RATE
    v, h = _analytic_signal(2 * np.pi * BIN_F * t)
    _feed(demod, t, v, h, syncs)
    return demod


def _drive_phase(t, first_sync_s, periods_hz, before_hz, after_hz):
    """A drive that runs at ``before_hz`` until ``first_sync_s``, then one period at each
    frequency of ``periods_hz`` (the frequency changes at a period start), then at
    ``after_hz``: its phase at ``t`` (rad) and its period starts (s)."""
    starts = first_sync_s + np.concatenate(([0.0], np.cumsum(1.0 / np.asarray(periods_hz))))
    phase = 2 * np.pi * before_hz * (t - starts[0])
    for k, f in enumerate(periods_hz):
        inside = (t >= starts[k]) & (t < starts[k + 1])
        phase[inside] = 2 * np.pi * (k + f * (t[inside] - starts[k]))
    late = t >= starts[-1]
    phase[late] = 2 * np.pi * (len(periods_hz) + after_hz * (t[late] - starts[-1]))
    return phase, starts


def test_defaults_and_refused_arguments():
    """Defaults: 5 periods of the 50 Hz drive (a 0.1 s window), stale after 50 ms; one period
    and numpy integers are valid; a period count that is not an integer >= 1 and a stale time
    that is not a positive finite time are refused, naming the value. Catches another default
    frequency, a check that lets 0, True or 2.5 periods through or refuses 1, a stale time of
    0 or inf accepted, and an error without the value."""
    from feeder_model.core.errors import SimulationError
    default = StreamLockIn()
    assert default.window_s == pytest.approx(0.1, rel=1e-12)
    assert default.stale_after_s == 0.05
    assert StreamLockIn(periods=1).window_s == pytest.approx(0.02, rel=1e-12)
    assert StreamLockIn(periods=np.int64(3), frequency_hz=60.0).window_s == pytest.approx(0.05)
    assert StreamLockIn(stale_after_s=1e-6).stale_after_s == 1e-6
    for periods in (0, -1, True, 2.5, "5"):
        with pytest.raises(SimulationError) as error:
            StreamLockIn(periods=periods)
        assert str(error.value) == f"lock-in periods={periods!r}: must be an integer >= 1"
    for stale in (0, 0.0, -0.01, math.inf, math.nan, "0.05"):
        with pytest.raises(SimulationError) as error:
            StreamLockIn(stale_after_s=stale)
        assert str(error.value) == f"stale_after_s={stale!r}: must be a positive time (s)"


def test_no_samples_is_stale_at_the_time_asked():
    """Nothing received: stale, reason "no samples", no values, stamped with the time asked
    (NaN when none). Catches a measurement claimed without samples, a lost reason or time."""
    demod = StreamLockIn()
    m = demod.measure()
    assert m.stale is True and m.reason == "no samples" and m.samples == 0
    assert math.isnan(m.time_s) and math.isnan(m.vertical) and math.isnan(m.tangential_phase_deg)
    m = demod.measure(now_s=1.5)
    assert m.stale is True and m.reason == "no samples" and m.time_s == 1.5


def test_the_newest_sample_may_be_stale_after_s_old_and_no_older():
    """Samples to 0.25 s, stale after 0.0625 s: asked at 0.3125 s (exactly that age) the
    window is valid, the closed form, stamped 0.25 s, with the 65 samples of the window's
    1/16 s at 1024 Hz (both ends on the grid) and the one before its start that bounds the
    first trapezoid interval; asked 2^-20 s later it is stale and says how old the newest
    sample is. Catches a strict age limit, a wrong age in the reason, a lost time stamp or
    sample count."""
    demod = _binary_lockin(np.arange(0, 257), np.arange(0, 17) / BIN_F)
    m = demod.measure(now_s=0.3125)
    _assert_exact(m)
    assert m.time_s == 0.25 and m.samples == 66
    m = demod.measure(now_s=0.3125 + 2.0 ** -20)
    assert m.stale is True and m.time_s == 0.25 and math.isnan(m.vertical)
    assert m.reason == "no sample for 0.0625 s"


def test_the_sync_reference_lasts_stale_after_s_plus_one_period():
    """Stale after 1/16 s at 64 Hz: the newest sync may be 1/16 + 1/64 s older than the newest
    sample, not 2^-10 s more. With no sync at all the window is stale ("no drive sync
    reference"); with a single sync in the window the phase runs at the commanded frequency
    through it, before and after (the closed form). Catches the period left out of or doubled
    in the limit, a strict limit, the limit taken from the second newest sync, a single sync
    refused or a crash without one, and a phase outside the syncs extrapolated wrongly."""
    syncs = np.arange(0, 12) / BIN_F             # the newest at 11/64 = 0.25 - 0.078125 s
    _assert_exact(_binary_lockin(np.arange(0, 257), syncs).measure())
    late = _binary_lockin(np.arange(0, 258), syncs).measure()
    assert late.stale is True and late.reason == "no drive sync reference"
    assert late.time_s == 257 / BIN_RATE
    none = _binary_lockin(np.arange(0, 257), []).measure()
    assert none.stale is True and none.reason == "no drive sync reference" and none.time_s == 0.25
    # one sync at 0.2 s, inside the window [0.1875, 0.25] s, not on the period grid: the
    # signal is built on the phase 2 pi 64 (t - 0.2)
    demod = StreamLockIn(periods=4, stale_after_s=0.0625, frequency_hz=BIN_F)
    t = np.arange(0, 257) / BIN_RATE
    v, h = _analytic_signal(2 * np.pi * BIN_F * (t - 0.2))
    _feed(demod, t, v, h, [0.2])
    _assert_exact(demod.measure())


def test_a_gap_of_exactly_stale_after_s_is_not_a_gap():
    """No sample from 0.125 to 0.140625 s, a gap of exactly stale_after_s = 1/64 s, at the
    start of a 1/8 s window (where the Hann window weighs little): still valid, and the closed
    form (the trapezoid bridges the hole). Catches a gap counted from stale_after_s itself
    instead of beyond it."""
    n = np.concatenate([np.arange(0, 129), np.arange(144, 257)])
    demod = _binary_lockin(n, np.arange(0, 17) / BIN_F, periods=8, stale_after_s=1 / 64)
    _assert_exact(demod.measure())


def test_a_hole_shorter_than_stale_after_s_but_where_the_window_weighs_is_a_gap():
    """A one-period window (16 samples of 1/1024 s) with stale_after_s = 1/16 s: a hole of
    24/1024 s, longer than the window and shorter than stale_after_s, left only the newest
    sample with weight, and the lock-in of that one sample was returned as valid (a 50 Hz
    cosine of amplitude 1 measured as 2.0). Now stale. At the window's middle (its Hann peak),
    one sample missing leaves its neighbours 1.5/8 of the weight each: valid and exact; three
    missing, 28 % > 1/4: stale. Catches the window's coverage unchecked, or a share compared
    with the wrong limit."""
    syncs = np.arange(0, 17) / BIN_F
    demod = _binary_lockin(np.concatenate([np.arange(0, 129), [152]]), syncs, periods=1)
    m = demod.measure()
    assert m.stale is True and m.time_s == 152 / BIN_RATE
    assert m.reason == ("one sample carries 100 % of the window's weight (a hole in the "
                        "samples or fewer than 8 a window)")
    whole = np.arange(0, 161)                    # window [144, 160] / 1024 s, its middle 152
    _assert_exact(_binary_lockin(whole[whole != 152], syncs, periods=1).measure())
    # samples 150 and 154 (x = 3/8, 5/8, Hann weight sin^2(3 pi / 8) = 0.854) each bridge
    # 2.5 samples: 2.134 of the window's 7.637 (sample units, the 16 of a whole window's
    # 8 less the three missing) = 28 %
    m = _binary_lockin(whole[(whole < 151) | (whole > 153)], syncs, periods=1).measure()
    assert m.stale is True and m.reason.startswith("one sample carries 28 %")


def test_after_a_gap_the_first_whole_window_is_valid():
    """A gap of 65/1024 s (> 1/16 s) before the sample at 193/1024 s, a 1/32 s window: with
    samples to 224/1024 s the window still reaches into the gap: stale ("gap in the samples:
    waiting for a whole window"); the sample at 225/1024 s makes the window start exactly on
    the first sample after the gap: valid, the closed form, 32 + 1 samples and the one before
    the gap. A window whose start is 1e-12 s (stamp rounding) before that sample is valid too.
    Catches the fresh window counted from the second sample after the gap, the rounding
    slack dropped or turned against the window, a lost reason or time."""
    n = np.concatenate([np.arange(0, 129), np.arange(193, 225)])
    syncs = np.arange(0, 16) / BIN_F
    demod = _binary_lockin(n, syncs, periods=2)
    m = demod.measure()
    assert m.stale is True and m.time_s == 224 / BIN_RATE
    assert m.reason == "gap in the samples: waiting for a whole window"
    t = 225 / BIN_RATE
    v, h = _analytic_signal(2 * np.pi * BIN_F * t)
    demod.add_sample(t, v, h)
    m = demod.measure()
    _assert_exact(m)
    assert m.time_s == t and m.samples == 34
    # the end 1e-12 s short of 225/1024 s: start = 193/1024 - 1e-12 s exactly (one binade)
    demod = _binary_lockin(n, syncs, periods=2)
    t = (193 / BIN_RATE - 1e-12) + 2 / BIN_F
    assert t - 2 / BIN_F == 193 / BIN_RATE - 1e-12
    demod.measure()
    v, h = _analytic_signal(2 * np.pi * BIN_F * t)
    demod.add_sample(t, v, h)
    _assert_exact(demod.measure())


def test_the_first_window_must_be_whole():
    """Samples from 0.125 s, a 1/8 s window, stale after 1/64 s: a window that starts on the
    first sample is valid (129 samples), and so is one that starts a sample spacing before it
    (the Hann weight there is 6e-4 of its peak); two spacings before it is stale and says how
    much of the window has come. Issue 25: the first window could start
    up to stale_after_s before the first sample (with the default 50 ms, half of a 100 ms
    window), and on the BFV ringing up a window of which 20 ms had not come yet read 6.86
    m/s^2 at OK against the true 6.07 (13 % high: the motion it had was weighed as the
    window's). Catches that limit back, and a start counted from the second sample."""
    syncs = np.arange(0, 17) / BIN_F
    m = _binary_lockin(np.arange(128, 257), syncs, periods=8, stale_after_s=1 / 64).measure()
    _assert_exact(m)
    assert m.samples == 129
    _assert_exact(_binary_lockin(np.arange(128, 256), syncs, periods=8,
                                 stale_after_s=1 / 64).measure())
    m = _binary_lockin(np.arange(128, 255), syncs, periods=8, stale_after_s=1 / 64).measure()
    assert m.stale is True
    assert m.reason == ("waiting for a whole window: 0.123 s of samples of the 0.125 s "
                        "window (8 periods at 64 Hz)")
    m = _binary_lockin(np.arange(128, 241), syncs, periods=8, stale_after_s=1 / 64).measure()
    assert m.stale is True and m.reason.startswith("waiting for a whole window: 0.109 s")


def test_a_ringing_up_feeder_reads_true_from_the_first_window(bfv):
    """The BFV driven from rest at 50 Hz, 100 N, sampled at 2 kHz from 0.5 s on (a sensor
    that came up late): every window the lock-in calls valid is within 0.5 % of the virtual
    feeder's lock-in on the same samples. Issue 25: the first windows reached up to 50 ms
    before the first sample and read up to 13 % high at OK."""
    stepper = TimeStepper(bfv, RATE, 50.0, 100.0)
    s = stepper.advance(int(1.0 * RATE))
    t, v = s.time, s.acceleration["bowl_vertical"]
    demod = StreamLockIn(periods=5, frequency_hz=50.0)
    for sync in np.arange(0, 51) / 50.0:
        demod.add_sync(sync)
    lockin, checked = LockIn(5), 0
    for k in np.flatnonzero(t >= 0.5):
        demod.add_sample(t[k], v[k], 0.0)
        if k % 20 == 0:
            m = demod.measure()
            if not m.stale:
                window = slice(k - 199, k + 1)
                ref, _ = lockin.demodulate(v[window], 2 * np.pi * 50.0 * t[window], 50.0, RATE)
                assert m.vertical == pytest.approx(ref, rel=0.005), t[k]
                checked += 1
    assert checked >= 20


def test_a_first_window_half_a_sample_before_the_first_sample():
    """Start-up at 10000/200.5 = 49.875 Hz, 5 periods = 200.5 samples at 2 kHz, the first
    sample at 1 s (a sensor switched on late): the first window ends on the 201st sample and starts half a sample before the first one, which then carries the
    trapezoid interval from the window's start. 3 cos(phi - 0.5) gives amplitude 3 and phase
    -0.5 rad to 1e-6: the window misses only a half sample where the Hann weight is ~6e-5,
    and as the weight and its slope vanish at both ends the sampled sum's error is of order
    f''(0) dx^3 / 24 ~ 1e-7 of the total. Catches the first sample's interval reaching past
    its neighbour (trapezoid edges off the midpoints: the first sample then outweighs the
    window)."""
    f = 10000.0 / 200.5
    t = 1.0 + np.arange(0, 201) / RATE
    phi = 2 * np.pi * f * t
    demod = StreamLockIn(periods=5, frequency_hz=f)
    assert t[0] - (t[-1] - demod.window_s) == pytest.approx(0.5 / RATE, rel=1e-9)
    _feed(demod, t, 3.0 * np.cos(phi - 0.5), np.zeros_like(t), np.arange(49, 57) / f)
    m = demod.measure()
    assert not m.stale and m.samples == 201
    assert m.vertical == pytest.approx(3.0, rel=1e-6)
    assert math.radians(m.vertical_phase_deg) == pytest.approx(-0.5, abs=1e-6)


def test_motion_before_the_window_has_no_weight():
    """The motion changes at the window start (amplitude 3 at -1 rad before, 2 at 0.7 rad
    from then on) and the 10 samples from the start on are missing: exactly the new motion.
    The sample 1/1024 s before the start is nearer to it than the next one, so its trapezoid
    interval reaches into the window: a Hann weight not clipped to zero before the start
    gives it ~3e-4 of the total. Catches that."""
    n = np.concatenate([np.arange(0, 192), np.arange(202, 257)])   # window [192, 256] / 1024 s
    t = n / BIN_RATE
    phase = 2 * np.pi * BIN_F * t
    v, h = _analytic_signal(phase)
    before = t < 0.1875
    v[before], h[before] = _analytic_signal(phase[before], 3.0, -1.0)
    demod = StreamLockIn(periods=4, stale_after_s=0.0625, frequency_hz=BIN_F)
    _feed(demod, t, v, h, np.arange(0, 17) / BIN_F)
    _assert_exact(demod.measure())


def test_gravity_is_rejected_over_two_periods_and_over_one():
    """The vertical axis carries gravity, g + 3 cos(phi - 0.5): z = 3 e^{-0.5 i} over 5 periods
    and over one. (The Hann lock-in sum leaked gravity over one period: its Fourier
    coefficients are 1/2 at 0 and -1/4 at +/-1/W, so it gave 3 e^{-0.5 i} - g; the fit of
    the tone with a constant takes gravity out.) Catches the constant left out of the fit,
    one period refused, a window of a fraction of a period more or less."""
    g = 9.81
    t = np.arange(0, 601) / RATE                 # to 0.3 s, a sync every 1/50 s
    phi = 2 * np.pi * F * t
    for periods in (5, 1):
        demod = StreamLockIn(periods=periods, frequency_hz=F)
        _feed(demod, t, g + 3 * np.cos(phi - 0.5), np.zeros_like(t), np.arange(16) / F)
        m = demod.measure()
        assert not m.stale
        z = m.vertical * np.exp(1j * np.radians(m.vertical_phase_deg))
        assert abs(z - 3 * np.exp(-0.5j)) < 1e-9, periods


def test_the_reference_phase_follows_each_sync_period_from_start_up():
    """Start-up during a sweep: the drive runs at the commanded 50 Hz, its first sync comes
    at 12.3 ms (not on a sample nor on the 50 Hz grid), then its periods are 47, 53, 45, 56
    and 50 Hz long; samples from t = 0, the first window [0, 0.1] s. The reference phase must
    be the drive's in every part: before the first sync (at the commanded frequency, from
    that sync), in each period (linear over its own length), and the closed form follows.
    Catches a phase before the first sync taken from the second sync, with the time plus the
    stamp or at a wrong frequency; the first period treated as before the first sync or not
    at all; a period counted from the sync before (k - 2) or after its own; and the whole
    window extrapolated from one sync."""
    t = np.arange(0, 201) / RATE
    phase, syncs = _drive_phase(t, 0.0123, [47.0, 53.0, 45.0, 56.0, 50.0], F, F)
    assert syncs[0] > t[0] and syncs[-1] > t[-1]
    demod = StreamLockIn(periods=5, frequency_hz=F)
    v, h = _analytic_signal(phase)
    _feed(demod, t, v, h, syncs)
    _assert_exact(demod.measure())


def test_the_reference_phase_after_the_last_sync_follows_a_frequency_step():
    """Live: a 50 Hz drive whose periods start at 12.3 ms + k/50 s steps to 55 Hz at its
    15th period start, 7.7 ms before the newest sample; set_frequency(55) at the step. The
    window (5 periods of 55 Hz) holds four 50 Hz periods and 7.7 ms at 55 Hz after the last
    sync: the phase there is 2 pi 55 (t - s_last) on top of the whole turns. Catches the phase
    after the last sync at a wrong frequency or from the wrong sync (the second newest, the
    second one, the time plus the stamp), samples after the last sync left without a phase
    or indexed past the syncs (a crash), the last 50 Hz period extrapolated at 55 Hz from the
    last sync, and set_frequency not taking the new frequency."""
    t = np.arange(0, 601) / RATE
    phase, syncs = _drive_phase(t, 0.0123, [F] * 14, F, 55.0)
    assert 0.0 < t[-1] - syncs[-1] < 0.01
    demod = StreamLockIn(periods=5, frequency_hz=F)
    v, h = _analytic_signal(phase)
    _feed(demod, t, v, h, syncs)
    demod.set_frequency(55.0)
    assert demod.window_s == pytest.approx(5 / 55.0, rel=1e-12)
    _assert_exact(demod.measure())


def test_a_stamp_received_twice_keeps_the_first_sample():
    """Every sample of 0.3 s arrives twice with the same stamp, in shuffled order, the second
    copy carrying other values (a retransmission of an older reading): the samples received
    first are the ones used, the closed form. Catches an unstable sort of the stamps (numpy's
    default quicksort keeps one copy or the other at random)."""
    rng = np.random.default_rng(7)
    t = np.arange(0, 601) / RATE
    v, h = _analytic_signal(2 * np.pi * F * t)
    first, second = rng.permutation(t.size), rng.permutation(t.size)
    demod = StreamLockIn(periods=5, frequency_hz=F)
    _feed(demod, t[first], v[first], h[first], np.arange(16) / F)
    _feed(demod, t[second], -3 * v[second], h[second] + 1.0, [])
    _assert_exact(demod.measure())


def test_the_lockin_keeps_window_plus_keep_s_of_stream():
    """An 8 Hz drive, 5 periods (0.625 s, longer than KEEP_S = 0.5 s), 2 s at 1024 Hz fed in
    1/8 s chunks with a measurement after each: stale until the window fits (its start on the
    first sample), then every window is the closed form with its 641
    samples (both ends on the grid) plus the one before its start. What is kept is window_s +
    KEEP_S = 1.125 s of stream: 1153 samples and 10 syncs at the end. Catches a memory that
    grows without bound (a node running for days), one that forgets what the window needs
    (crash or stale with a window longer than KEEP_S) and off-by-ones at its edge."""
    from feeder_model.sensing.stream_lockin import KEEP_S
    f = 8.0
    demod = StreamLockIn(periods=5, stale_after_s=0.05, frequency_hz=f)
    assert demod.window_s + KEEP_S == 1.125
    t = np.arange(0, 2049) / BIN_RATE
    v, h = _analytic_signal(2 * np.pi * f * t)
    for j in range(1, 17):
        chunk = slice(0 if j == 1 else 128 * (j - 1) + 1, 128 * j + 1)
        _feed(demod, t[chunk], v[chunk], h[chunk], [0.0, 1 / f] if j == 1 else [j / f])
        m = demod.measure()
        assert m.time_s == j / f
        if j < 5:
            assert m.stale and m.reason.startswith("waiting for a whole window: "), j
        else:
            _assert_exact(m)
            assert m.samples == (641 if j == 5 else 642), j
    assert len(demod._t) == 1153 and len(demod._v) == 1153 and len(demod._h) == 1153
    assert demod._t[0] == 0.875 and len(demod._sync) == 10 and demod._sync[0] == 0.875


# ------------------------------------------------------------------ RawStream (the sim's stand-in)
def test_raw_stream_rate_must_be_positive_and_finite():
    """Refused: 0, a negative rate, inf, NaN, a string, each named; accepted: any positive
    rate, 0.5 Hz included. Catches a check that lets 0 or inf through or refuses rates below
    1 Hz, and an error without the value."""
    from feeder_model.sensing.stream_lockin import RawStream
    from feeder_model.core.errors import FeederConfigError
    for rate in (0, 0.0, -2000.0, math.inf, math.nan, "2000"):
        with pytest.raises(FeederConfigError) as error:
            RawStream(rate)
        assert str(error.value) == f"raw_rate={rate!r}: must be a positive rate (Hz)"
    assert RawStream(0.5).raw_rate_hz == 0.5
    grid, _, _, _ = RawStream(0.5).add([0.0, 4.0], [0.0, 1.0], [0.0, 4.0], [0.0, 0.0])
    assert np.allclose(grid, [0.0, 2.0, 4.0], atol=1e-12)


def test_raw_stream_in_small_chunks_from_a_later_start():
    """A stream that starts at 0.3 s (a restarted sim, a sensor switched on later), 5 kHz,
    the phase 2 pi 50 t + 0.3, vertical cos(phase) and tangential sin(phase), fed in chunks of
    1 to 7 samples (the first one alone): the 2 kHz grid from 0.3 s with no sample before the
    data and none repeated or lost at the joints, both axes within the linear interpolation
    bound (omega dt)^2 / 8 = 4.9e-4, every period start exact. The chunks end on grid points
    and period starts fall in the last interval of chunks. Catches the first grid point
    computed with t / rate or one sample early, the joint's next index off by two, the carried
    last sample taking the wrong phase or tangential value, the crossing's turn count taken
    two samples on, and the tangential axis not interpolated."""
    from feeder_model.sensing.stream_lockin import RawStream
    t = 0.3 + np.arange(0, 2501) / 5000.0
    phase = 2 * np.pi * F * t + 0.3
    sizes = np.resize([1, 2, 3, 7, 5, 4, 6], t.size)
    ends = np.cumsum(sizes)
    ends = ends[ends < t.size].tolist() + [t.size]
    starts = [0] + ends[:-1]
    turns = np.floor(phase / (2 * np.pi))
    crossing_last = {e - 2 for e in ends} & set(np.flatnonzero(np.diff(turns) > 0))
    assert any((e - 1) % 5 == 0 for e in ends) and crossing_last
    raw = RawStream(2000.0)
    times, vertical, tangential, syncs = [], [], [], []
    for a, b in zip(starts, ends):
        grid, v, h, sync = raw.add(t[a:b], phase[a:b], np.cos(phase[a:b]), np.sin(phase[a:b]))
        times += list(grid)
        vertical += list(v)
        tangential += list(h)
        syncs += list(sync)
    expected = np.arange(600, 1601) / 2000.0
    assert len(times) == expected.size and np.allclose(times, expected, atol=1e-12)
    true_phase = 2 * np.pi * F * expected + 0.3
    assert np.max(np.abs(np.array(vertical) - np.cos(true_phase))) < 4.9e-4
    assert np.max(np.abs(np.array(tangential) - np.sin(true_phase))) < 4.9e-4
    m = np.arange(16, 41)
    assert np.allclose(syncs, (m - 0.3 / (2 * np.pi)) / F, atol=1e-9)


def test_raw_stream_of_single_precision_input_works_in_double():
    """Stamps and phases as float32 arrays (a sensor driver's native type) from
    t0 = 512 + 21/1024 s, every stamp exact in float32: the 2 kHz grid starts at the first
    point after t0, ceil(2000 t0) = 1024042 (2000 t0 = 1024041.015625, which float32 rounds to
    1024041, a point before the data), and the period starts are the exact crossings of the
    piecewise-linear phase through the given points (numpy's inverse interpolation, to
    1e-9 s). Catches the arithmetic left in single precision (a float32 stamp at 512 s has a
    61 us step: ~1 deg at 50 Hz)."""
    from feeder_model.sensing.stream_lockin import RawStream
    t32 = (512.0 + (21.0 + 0.25 * np.arange(0, 1025)) / 1024.0).astype(np.float32)
    assert np.all(t32.astype(float) == 512.0 + (21.0 + 0.25 * np.arange(0, 1025)) / 1024.0)
    phase32 = (2 * np.pi * F * (t32.astype(float) - 512.0) + 0.3).astype(np.float32)
    grid, v, _, sync = RawStream(2000.0).add(t32, phase32, np.ones(t32.size), np.zeros(t32.size))
    t64, phase64 = t32.astype(float), phase32.astype(float)
    targets = 2 * np.pi * np.arange(2, 14)
    assert np.allclose(sync, np.interp(targets, phase64, t64), rtol=0, atol=1e-9)
    assert np.allclose(grid, np.arange(1024042, 1024542) / 2000.0, rtol=0, atol=1e-9)
    assert np.all(v == 1.0)


# ------------------------------------------------------------------ AccelerometerSettings
_BAD_SETTINGS = [
    ({"vertical_axis": "w"}, "vertical_axis='w': must be x, y or z"),
    ({"tangential_axis": "Y"}, "tangential_axis='Y': must be x, y or z"),
    ({"vertical_axis": "y"}, "tangential_axis='y': the same axis as vertical_axis"),
    ({"vertical_sign": 0.5}, "vertical_sign=0.5: must be 1 or -1"),
    ({"tangential_sign": -2.0}, "tangential_sign=-2.0: must be 1 or -1"),
    ({"tangential_scale": 0.0}, "tangential_scale=0.0: must be positive"),
    ({"tangential_scale": math.inf}, "tangential_scale=inf: must be positive"),
    ({"measurement_rate": -100.0}, "measurement_rate=-100.0: must be positive"),
    ({"measurement_rate": math.nan}, "measurement_rate=nan: must be positive"),
    ({"stale_after_s": 0.0}, "stale_after_s=0.0: must be positive"),
    ({"lockin_periods": 0}, "lockin_periods=0: must be >= 1"),
    ({"nominal_rate": -1.0}, "nominal_rate=-1.0: must be a rate >= 0 (Hz; 0 = unknown)"),
    ({"nominal_rate": math.inf}, "nominal_rate=inf: must be a rate >= 0 (Hz; 0 = unknown)"),
    ({"initial_frequency": 0.0}, "initial_frequency: frequency_hz=0.0: must be positive"),
    ({"initial_frequency": 2e4},
     "initial_frequency: frequency_hz=20000.0: outside [0.001, 10000] Hz"),
    # issue 25: a 0.01 Hz drive made a 500 s window, reported as "gap in the samples"
    ({"initial_frequency": 2.4}, "initial_frequency: frequency_hz=2.4: the lock-in window of "
     "5 periods would be 2.083 s, longer than 2 s (at least 2.5 Hz)"),
]


@pytest.mark.parametrize("values, message", _BAD_SETTINGS)
def test_accelerometer_settings_refuse_a_bad_value_naming_it(values, message):
    """Each bad value of feeder_accelerometer_node is refused with one line naming the key,
    the value and the reason. Catches a check that lets it through (an axis outside x/y/z,
    both axes the same, a sign other than +/-1, a zero or infinite scale, rate or stale
    time, zero lock-in periods, a negative or infinite nominal rate, a drive frequency out of
    range) and a message that loses the key, the value or the reason."""
    from feeder_model.sensing.stream_lockin import AccelerometerSettings
    from feeder_model.core.errors import FeederConfigError
    with pytest.raises(FeederConfigError) as error:
        AccelerometerSettings(**values).check()
    assert str(error.value) == message


def test_accelerometer_settings_accept_each_boundary():
    """Accepted: the defaults, every pair of distinct axes, signs -1 and +1, a scale, rate and
    stale time of 0.5 (below 1), one lock-in period, a nominal rate of 0 (unknown) and the
    drive frequency limits: 1e4 Hz, and at the low end the one whose window is MAX_WINDOW_S
    (2.5 Hz for 5 periods, 0.5 Hz for one). Catches limits one step too strict."""
    from feeder_model.sensing.stream_lockin import AccelerometerSettings
    AccelerometerSettings().check()
    for vertical in "xyz":
        for tangential in "xyz".replace(vertical, ""):
            AccelerometerSettings(vertical_axis=vertical, tangential_axis=tangential).check()
    AccelerometerSettings(vertical_sign=-1.0, tangential_sign=-1.0).check()
    AccelerometerSettings(tangential_scale=0.5, measurement_rate=0.5, stale_after_s=0.5,
                          lockin_periods=1, nominal_rate=0.0).check()
    AccelerometerSettings(initial_frequency=2.5).check()
    AccelerometerSettings(initial_frequency=0.5, lockin_periods=1).check()
    AccelerometerSettings(initial_frequency=1e4).check()


def test_accelerometer_components_map_the_imu_axes():
    """An IMU mounted with x along the bowl's vertical pointing down and z along its
    tangential direction reversed, at twice the model's radius (scale 0.5): linear
    acceleration (2, 3, 5) m/s^2 is vertical -2 and tangential -0.5 * 5 = -2.5. Catches a
    sign or scale dividing instead of multiplying."""
    from types import SimpleNamespace

    from feeder_model.sensing.stream_lockin import AccelerometerSettings
    settings = AccelerometerSettings(vertical_axis="x", tangential_axis="z", vertical_sign=-1.0,
                                     tangential_sign=-1.0, tangential_scale=0.5)
    assert settings.components(SimpleNamespace(x=2.0, y=3.0, z=5.0)) == (-2.0, -2.5)
    assert AccelerometerSettings().components(SimpleNamespace(x=2.0, y=3.0, z=5.0)) == (5.0, 3.0)


def test_accelerometer_settings_from_a_params_mapping():
    """The node's section as read from a params file: the defaults for an empty one, the
    values given, an unknown key refused naming the section and the closest key, a value of
    the wrong type refused, and the range checks applied. Catches the section's name lost
    from the error and the checks skipped."""
    from feeder_model.sensing.stream_lockin import AccelerometerSettings
    from feeder_model.core.errors import FeederConfigError
    assert AccelerometerSettings.from_mapping({}) == AccelerometerSettings()
    s = AccelerometerSettings.from_mapping({"vertical_axis": "x", "tangential_axis": "z",
                                            "lockin_periods": 3, "tangential_scale": 2})
    assert (s.vertical_axis, s.tangential_axis, s.lockin_periods, s.tangential_scale) == \
        ("x", "z", 3, 2.0)
    for mapping, message in (
            ({"vertical_axes": "z"}, "feeder_accelerometer_node: vertical_axes: unknown "
             "setting (did you mean 'vertical_axis'?)"),
            ({"lockin_periods": 2.5}, "lockin_periods=2.5: must be an integer"),
            ({"vertical_sign": 0.5}, "vertical_sign=0.5: must be 1 or -1")):
        with pytest.raises(FeederConfigError) as error:
            AccelerometerSettings.from_mapping(mapping)
        assert str(error.value) == message
