"""The lock-in on a raw timestamped stream (control/stream_lockin.py) against a closed form and
against the virtual feeder's own lock-in (control/lockin.py) on the same feeder motion."""

import math

import numpy as np
import pytest

from feeder_model.control.lockin import LockIn
from feeder_model.control.stream_lockin import StreamLockIn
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
    from feeder_model.control.stream_lockin import RawStream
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
