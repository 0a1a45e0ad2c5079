"""Issue 25, the raw-stream path without DDS: what a busy machine, a bad sample, a slow or
restarted stream and a bad drive command did to the stream lock-in
(control/stream_lockin.py), its health (control/stream_health.py), the sim's raw stream
(control/raw_link.py StampBase) and the controller (control/controller.py), each against a
closed form or the virtual feeder's own lock-in on the same motion."""

import math

import numpy as np
import pytest

from feeder_model.plant.raw_link import REBASE_S, StampBase
from feeder_model.sensing.stream_health import EVENT_HOLD_S, StreamHealth
from feeder_model.sensing.stream_lockin import (FUTURE_TOLERANCE_S, JUMP_SAMPLES,
                                                QUALITY_LIMIT, SYNC_TOLERANCE, RawStream,
                                                StreamLockIn)
from feeder_model.core.errors import DriveCommandError
from feeder_model.core.status import Level

F = 50.0


def _tone(t, amplitude=10.0, theta=-1.0, frequency=F):
    return amplitude * np.cos(2 * np.pi * frequency * t + theta)


def _lockin_on(t, values, periods=5, frequency=F, syncs=None, nominal=0.0, **kwargs):
    demod = StreamLockIn(periods=periods, frequency_hz=frequency, nominal_rate_hz=nominal,
                         **kwargs)
    for s in (np.arange(0, int(t.max() * frequency) + 2) / frequency if syncs is None
              else syncs):
        demod.add_sync(s)
    for ti, v in zip(t, values):
        demod.add_sample(ti, v, 0.0)
    return demod


# ------------------------------------------------------------------ item 2: unbiased, honest
def _busy_sim_stream(feeder, late_s, stamp_base, ticks=200):
    """The sim node's raw stream over ``ticks`` ticks whose timer fires late by
    ``late_s[k]`` (s): what feeder_sim_node published on the wall clock (stamps = feeder time
    + the node clock less feeder time at the tick, through ``stamp_base`` when given).
    Returns the lock-in's outputs at each tick and the virtual feeder's own ones."""
    stream, demod = RawStream(2000.0), StreamLockIn(5, 0.05, F)
    wall, outputs = feeder.time_s, []
    for k in range(ticks):
        m = feeder.tick()
        wall += 0.01 + late_s[k]
        offset = wall - m.time_s
        if stamp_base is not None:
            offset = stamp_base.offset(offset)
        t, v, h, syncs = stream.add(*feeder.last_samples)
        for s in syncs:
            demod.add_sync(s + offset)
        for ti, vi in zip(t, v):
            demod.add_sample(ti + offset, vi, 0.0)
        outputs.append((demod.measure(), m.vertical))
    return outputs


@pytest.fixture(scope="module")
def steady_feeder(bfv):
    """The virtual BFV driven at 50 Hz, 100 N, in steady state (3 s)."""
    from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder
    feeder = VirtualFeeder(bfv, SimSettings(initial_frequency=F))
    feeder.command_frequency(F)
    feeder.command_force(100.0)
    for _ in range(300):
        m = feeder.tick()
    assert m.vertical == pytest.approx(6.067, rel=1e-3)   # the steady state
    return feeder


def test_a_busy_sims_stamps_jump_each_tick_and_the_lockin_says_so(steady_feeder):
    """The sim's stream as it was: each tick's samples and syncs stamped with the node clock
    at the tick, so a timer late by 0-2 ms (exponential, mean 0.5 ms: a busy machine) moves
    every tick's stamps by its lateness; the stamps run fast against the samples' content.
    The Hann lock-in read the steady 6.07 m/s^2 as 5.75-6.39 at OK (issue 25: 1.6-9 % low,
    the more the busier the machine). Now no window is within the promised accuracy at OK
    unless it is within 1 % of the truth: the drive periods between the syncs are 0.5-5 %
    longer than the commanded 20 ms, which the window's sync_deviation shows (a WARN). Catches
    a window whose periods are not checked against the drive's."""
    rng = np.random.default_rng(0)
    outputs = _busy_sim_stream(steady_feeder, rng.exponential(0.5e-3, 200), None)
    fresh = [(m, truth) for m, truth in outputs if not m.stale]
    assert len(fresh) > 150
    biased = [m for m, truth in fresh if abs(m.vertical / truth - 1) > QUALITY_LIMIT]
    assert len(biased) > 50        # the stamps are wrong: many windows are off
    for m in biased:
        assert m.uncertainty() > QUALITY_LIMIT or m.sync_deviation > SYNC_TOLERANCE


def test_the_sims_stamps_keep_one_time_base_on_a_busy_machine(steady_feeder):
    """The same late ticks through StampBase (the stamps feeder time plus the first tick's
    offset, moved only when the node clock drifted more than REBASE_S from it): every
    window the lock-in gives is within 0.1 % of the virtual feeder's own lock-in, at the
    promised accuracy, except around a re-base (a gap: stale, or flagged). Catches the
    offset taken afresh each tick again (see the test above)."""
    rng = np.random.default_rng(0)
    base = StampBase()
    late = np.minimum(rng.exponential(0.5e-3, 200), 4e-3)
    late[::7] -= late[::7]          # the timer catches up now and then: offset noise only
    outputs = _busy_sim_stream(steady_feeder, late - late.mean(), base)
    ok = [(m, truth) for m, truth in outputs
          if not m.stale and m.uncertainty() <= QUALITY_LIMIT
          and m.sync_deviation <= SYNC_TOLERANCE]
    assert len(ok) > 150
    for m, truth in ok:
        assert m.vertical == pytest.approx(truth, rel=1e-3)


def test_stamp_base_keeps_the_first_offset_and_jumps_past_rebase_s():
    """Offsets 5.000, 5.001, 4.999, 5.0199 s: the first kept (drift within REBASE_S = 0.02 s);
    5.0201 s: one jump of +0.0201 s, counted; then kept again. Catches the offset taken each
    tick, a jump never made (stamps trailing the clock for ever), a strict limit."""
    assert REBASE_S == 0.02
    base = StampBase()
    assert [base.offset(x) for x in (5.0, 5.001, 4.999, 5.0199)] == [5.0] * 4
    assert base.jumps == 0
    assert base.offset(5.0201) == 5.0201 and base.jumps == 1
    assert base.last_jump_s == pytest.approx(0.0201, abs=1e-12)
    assert base.offset(5.03) == 5.0201 and base.jumps == 1


@pytest.mark.parametrize("rate", [1000.0, 2000.0])
def test_drops_cost_no_bias(rate):
    """5 % of the samples dropped (seeded), a 10 m/s^2 tone at 50 Hz, 100 windows at random
    phases: every window is 10 m/s^2 within 1e-6 and its error bound below 1e-6 (a tone fits
    exactly on the samples there are). The Hann sum bridged each hole by a trapezoid and
    scattered 0.47 % at 1 kHz (9.64-10.17 m/s^2), 0.08 % at 2 kHz (issue 25, items 2 and 29).
    The window's loss is the share missing (5 % on average). Catches the weights' sum in
    place of the fit, a loss not counted."""
    rng, losses = np.random.default_rng(3), []
    for _ in range(100):
        t = np.arange(0, 0.2, 1 / rate) + rng.uniform(0, 1 / F)
        t = t[rng.random(t.size) >= 0.05]
        m = _lockin_on(t, _tone(t)).measure()
        assert not m.stale
        assert m.vertical == pytest.approx(10.0, rel=1e-6)
        assert m.vertical_phase_deg == pytest.approx(math.degrees(-1.0), abs=1e-4)
        assert m.vertical_error < 1e-5 and 0.0 <= m.loss < 0.15
        losses.append(m.loss)
    assert np.mean(losses) == pytest.approx(0.05, abs=0.01)


@pytest.mark.parametrize("rate", [1000.0, 2000.0, 10000.0])
def test_jitters_error_bound_covers_the_windows(rate):
    """Stamps off uniformly by +/-0.5 ms (sigma 0.289 ms), 5 % drops, 200 windows: the windows
    scatter by A omega sigma / sqrt(2 N_eff) about a bias 1 - sinc(omega a) = 0.41 % low
    (N_eff = 2 N / 3 for the Hann window of N samples); the error bound each window gives
    (twice its standard deviation plus the residual's bias term) covers at least 90 % of
    them, and its median is that theory's 2 sigma + bias within 15 % (2.03 % at 1 kHz,
    1.55 % at 2 kHz, 0.92 % at 10 kHz; above QUALITY_LIMIT, a WARN, below 10 kHz). Catches
    an error bound from the homoscedastic sandwich (it overstates jitter's amplitude scatter
    1.5 x), the bias term left out (coverage ~80 %)."""
    rng = np.random.default_rng(5)
    omega, a = 2 * np.pi * F, 0.5e-3
    n_eff = 2.0 / 3.0 * rate * 0.1 * 0.95
    theory = 2 * omega * a / math.sqrt(3) / math.sqrt(2 * n_eff) + 1 - math.sin(omega * a) / (
        omega * a)
    errors, bounds = [], []
    for _ in range(200):
        t = np.arange(0, 0.2, 1 / rate) + rng.uniform(0, 1 / F)
        t = t[rng.random(t.size) >= 0.05]
        m = _lockin_on(t + rng.uniform(-a, a, t.size), _tone(t)).measure()
        errors.append(abs(m.vertical / 10.0 - 1))
        bounds.append(m.uncertainty())
    errors, bounds = np.array(errors), np.array(bounds)
    assert np.mean(errors <= bounds) >= 0.9
    assert np.median(bounds) == pytest.approx(theory, rel=0.15)
    assert np.median(bounds) > QUALITY_LIMIT or rate == 10000.0


def test_health_measures_loss_and_jitter_and_warns_naming_them():
    """2 kHz, 5 % dropped, stamps +/-0.5 ms (sigma 0.289 ms) in arrival order: the health's
    loss over the last second is 5 % (within 1 %), its jitter 0.29 ms (within 15 %); with a
    window whose error bound is 1.5 % the status is WARN "stream quality: amplitude uncertain
    by 1.5 % ..." naming the loss and the jitter, the error bound among the values. Catches
    loss counted from the received rate, jitter from the sorted stamps (it then reads the
    sample spacing, not the stamps' error), a quality problem reported at OK."""
    rng = np.random.default_rng(11)
    t = np.arange(0, 2.0, 1 / 2000.0)
    t = t[rng.random(t.size) >= 0.05]
    stamps = t + rng.uniform(-0.5e-3, 0.5e-3, t.size)
    health = StreamHealth(nominal_rate_hz=2000.0)
    for s in stamps:
        health.sample(s)
    assert health.loss == pytest.approx(0.05, abs=0.01)
    assert health.jitter_s == pytest.approx(0.5e-3 / math.sqrt(3), rel=0.15)
    demod = _lockin_on(stamps, _tone(t), nominal=2000.0)
    m = demod.measure()
    assert not m.stale and m.uncertainty() > QUALITY_LIMIT
    status = health.status(None, m)
    assert status.level is Level.WARN
    assert status.message.startswith(f"stream quality: amplitude uncertain by "
                                     f"{100 * m.uncertainty():.2g} % (more than 1 %")
    assert "% over the last second" in status.message and "stamp jitter 0.3 ms" in status.message
    assert dict(status.values)["amplitude_error_bound_percent"] == f"{100 * m.uncertainty():.3g}"
    clean = _lockin_on(t, _tone(t), nominal=2000.0).measure()
    assert health.status(None, clean).level is Level.OK


# ------------------------------------------------------------------ item 4: non-finite samples
def test_a_nan_sample_is_dropped_and_counted():
    """StreamLockIn(periods=5, frequency_hz=50), a 10 m/s^2 cosine at 2 kHz with one NaN:
    measured every 20 ms, every window is 10 m/s^2 (the NaN dropped: its hole costs
    nothing); the sample is refused as "nonfinite" and the health counts it and names it
    (WARN) for EVENT_HOLD_S of wall time. Issue 25: measure().vertical was NaN (196 of 200
    node outputs NaN at OK). Catches the NaN kept, and a refusal not counted."""
    t = np.arange(0, 0.5, 1 / 2000.0)
    v = _tone(t)
    v[400] = math.nan
    demod = StreamLockIn(periods=5, frequency_hz=F)
    health = StreamHealth(nominal_rate_hz=2000.0)
    for s in np.arange(26) / F:
        demod.add_sync(s)
    outputs = []
    for k, (ti, vi) in enumerate(zip(t, v)):
        kind, why = demod.add_sample(ti, vi, 0.0)
        if kind == "ok":
            health.sample(ti)
        else:
            assert kind == "nonfinite" and k == 400
            assert why == "sample at 0.200000 s: value not finite (nan, 0.0), dropped"
            health.refused(kind, why, wall_s=100.0)
        if k % 40 == 39:
            outputs.append(demod.measure())
    valid = [m for m in outputs if not m.stale]
    assert len(valid) >= 10
    for m in valid:
        assert m.vertical == pytest.approx(10.0, rel=1e-9)
    assert health.nonfinite == 1 and health.distinct == t.size - 1 and health.dropped == 1
    status = health.status(None, valid[-1], wall_s=100.0 + EVENT_HOLD_S)
    assert status.level is Level.WARN
    assert status.message == ("sample at 0.200000 s: value not finite (nan, 0.0), dropped "
                              "(1 so far)")
    assert dict(status.values)["nonfinite_samples"] == "1"
    assert health.status(None, valid[-1], wall_s=100.1 + EVENT_HOLD_S).level is Level.OK


def test_controller_treats_a_nan_measurement_as_missing_and_names_it(bfv):
    """The loop tracking 10 m/s^2; then NaN measurements: no command, the state and the last
    finite measurement unchanged, the status WARN "...; measurements missing: 5 not finite
    (NaN: missing)"; the silence past loss_timeout_s (the node's watchdog is not fed by a
    NaN) turns it lost, the message naming the NaNs; a finite one clears the count. Issue 25:
    8 s of NaN samples and the controller sent nothing, held 92 N and said OK "tracking"."""
    from feeder_model.control.closed_loop import run_closed_loop
    _, ctl = run_closed_loop(bfv, 20.0)
    assert ctl.state.value == "tracking" and ctl.status().level is Level.OK
    held, amplitude = ctl.force_n, ctl.last_amplitude
    for k in range(5):
        assert ctl.on_measurement(20.0 + 0.01 * k, math.nan, -120.0) is None
    assert ctl.state.value == "tracking" and ctl.force_n == held
    assert ctl.last_amplitude == amplitude
    status = ctl.status()
    assert status.level is Level.WARN
    assert status.message.endswith("; measurements missing: 5 not finite (NaN: missing)")
    command = ctl.on_silence(ctl.settings.loss_timeout_s + 0.01)
    assert ctl.state.value == "lost" and command is not None
    assert "the last 5 not finite (NaN: missing)" in ctl.status().message
    ctl.on_measurement(20.2, 9.9, -120.0)
    assert ctl.nonfinite_in_a_row == 0


# ------------------------------------------------------------------ item 5: a stream too slow
def test_a_stream_too_slow_for_the_drive_is_stale():
    """100 samples/s against a 50 Hz drive (2 a period: the tone aliases), a 10 m/s^2 tone at
    -60 deg: stale "100 samples/s: too few for the 50 Hz drive (at least 2.5 a period,
    125/s)". Issue 25: 11.3 m/s^2 at -5 deg at OK. 150 samples/s (3 a period) is a
    measurement, and exact; 150/s against a nominal 1000 Hz is stale, far below it. Catches
    no rate check, the limit at Nyquist, nominal_rate not used."""
    t = np.arange(0, 0.3, 1 / 100.0)
    m = _lockin_on(t, _tone(t, theta=math.radians(-60))).measure()
    assert m.stale and m.reason == ("100 samples/s: too few for the 50 Hz drive (at least "
                                    "2.5 a period, 125/s)")
    t = np.arange(0, 0.3, 1 / 150.0)
    m = _lockin_on(t, _tone(t, theta=math.radians(-60))).measure()
    assert not m.stale and m.vertical == pytest.approx(10.0, rel=1e-9)
    assert m.vertical_phase_deg == pytest.approx(-60.0, abs=1e-6)
    m = _lockin_on(t, _tone(t), nominal=1000.0).measure()
    assert m.stale and m.reason == ("150 samples/s, far below nominal_rate 1000 Hz (at least "
                                    "50 % of it)")


# ------------------------------------------------------------------ item 6: bad stamps
def _stream(demod, t, now=None):
    kinds = []
    for ti in t:
        kinds.append(demod.add_sample(ti, float(_tone(np.array([ti]))[0]), 0.0,
                                      None if now is None else ti + now)[0])
    return kinds


def test_a_stamp_far_ahead_of_the_clock_is_refused():
    """A 2 kHz stream on the node clock; one sample stamped 1000 s ahead: refused ("stamp",
    naming how far ahead), and the stream goes on: the next windows are the tone. A stamp 0.9
    s ahead (within FUTURE_TOLERANCE_S) is taken. Issue 25: one sample 1000 s ahead blocked
    every later one (outputs stopped, dropped 984 531). Catches no clock check."""
    demod = StreamLockIn(periods=5, frequency_hz=F)
    for s in np.arange(60) / F:
        demod.add_sync(s)
    t = np.arange(0, 1.0, 1 / 2000.0)
    _stream(demod, t[:1000], now=0.0)
    kind, why = demod.add_sample(1000.5, 1.0, 0.0, now_s=0.5)
    assert kind == "stamp"
    assert why == "sample stamped 1000 s ahead of the clock (more than 1 s), dropped"
    _stream(demod, t[1000:], now=0.0)
    m = demod.measure()
    assert not m.stale and m.time_s == t[-1] and m.vertical == pytest.approx(10.0, rel=1e-9)
    assert demod.add_sample(1.0 + FUTURE_TOLERANCE_S - 0.1, 0.0, 0.0, now_s=1.0)[0] == "ok"


def test_a_negative_or_nonfinite_stamp_is_refused_and_not_counted_as_span():
    """A stamp wrapped negative (-4.29 s) and a NaN stamp: refused ("stamp"); the health's
    dropped count stays 0. Issue 25: a negative stamp left dropped at 3.29e12 for good.
    Catches the stamp taken, or counted in the span."""
    demod, health = StreamLockIn(), StreamHealth(nominal_rate_hz=2000.0)
    for ti in np.arange(0, 0.2, 1 / 2000.0):
        assert demod.add_sample(ti, 0.0, 0.0)[0] == "ok"
        health.sample(ti)
    for bad in (-4.294967296, math.nan):
        kind, why = demod.add_sample(bad, 0.0, 0.0)
        assert kind == "stamp" and why == f"sample stamp {bad!r} s: not a time >= 0, dropped"
        health.refused(kind, why, 0.0)
    assert health.dropped == 0 and health.bad_stamps == 2


def test_a_time_base_that_jumps_back_is_re_synced():
    """A 2 kHz stream to 1.0 s, then the driver restarts: stamps from 0.0 s again (100 s back
    in the issue; 1 s here), and drive syncs on the new base. The first JUMP_SAMPLES - 1 are
    held ("behind"), the JUMP_SAMPLES-th re-syncs naming the jump; the health's span starts
    again (dropped 0); a whole window later the tone is measured again. Issue 25: stale for
    the whole phase. Catches no re-sync, the syncs of the old base kept (the phase would run
    from them), the output instants of the old base kept."""
    demod, health = StreamLockIn(periods=5, frequency_hz=F), StreamHealth(2000.0)
    t = np.arange(0, 1.0, 1 / 2000.0)
    for s in np.arange(51) / F:
        demod.add_sync(s)
    for ti in t:
        demod.add_sample(ti, float(_tone(np.array([ti]))[0]), 0.0)
        health.sample(ti)
    kinds = []
    for k, ti in enumerate(t[:400]):
        if k % 40 == 0:
            demod.add_sync(ti)
        kind, why = demod.add_sample(ti, float(_tone(np.array([ti]))[0]), 0.0)
        kinds.append(kind)
        if kind == "resync":
            health.resync(why, 0.0)
            assert why == ("the stamps' time base jumped by -0.9995 s: re-synced on 8 "
                           "samples from 0.000000 s")
        if kind in ("ok", "resync"):
            health.sample(ti)
    assert kinds[:JUMP_SAMPLES - 1] == ["behind"] * (JUMP_SAMPLES - 1)
    assert kinds[JUMP_SAMPLES - 1] == "resync" and set(kinds[JUMP_SAMPLES:]) == {"ok"}
    assert demod.resyncs == 1 and health.resyncs == 1 and health.dropped == 0
    m = demod.measure()
    assert not m.stale and m.vertical == pytest.approx(10.0, rel=1e-9)


def test_a_single_late_message_is_held_not_re_synced():
    """One sample from 2 s before the newest (a message far too late), then the stream goes
    on: "behind", no re-sync, the windows unchanged. Catches a re-sync on one late message."""
    demod = _lockin_on(np.arange(0, 3.0, 1 / 2000.0), _tone(np.arange(0, 3.0, 1 / 2000.0)))
    assert demod.add_sample(1.0, 0.0, 0.0)[0] == "behind"
    assert demod.add_sample(3.0, float(_tone(np.array([3.0]))[0]), 0.0)[0] == "ok"
    assert demod.resyncs == 0 and demod.measure().vertical == pytest.approx(10.0, rel=1e-9)


# ------------------------------------------------------------------ item 7: drive messages
def test_bad_drive_frequencies_are_refused_naming_the_value():
    """NaN, -5 and 0.01 Hz refused, each naming the value and the reason, the last frequency
    kept; 0.01 Hz because its 5-period window would be 500 s (more than 2 s kept), not a
    "gap in the samples" as it said. A refused command is an ERROR in the health's status for
    EVENT_HOLD_S. Catches a silent refusal, the window limit missing."""
    demod = StreamLockIn(periods=5, frequency_hz=F)
    for bad, text in ((math.nan, "frequency_hz=nan: must be finite"),
                      (-5.0, "frequency_hz=-5.0: must be positive"),
                      (0.01, "frequency_hz=0.01: the lock-in window of 5 periods would be "
                             "500 s, longer than 2 s (at least 2.5 Hz)")):
        with pytest.raises(DriveCommandError) as error:
            demod.set_frequency(bad)
        assert str(error.value) == text
        assert demod.frequency_hz == F
    health = StreamHealth()
    health.event("frequency", Level.ERROR, "rejected command on drive/frequency: x", 10.0)
    status = health.status(None, None, wall_s=12.0)
    assert status.level is Level.ERROR
    assert status.message == "rejected command on drive/frequency: x"
    assert health.status(None, None, wall_s=10.1 + EVENT_HOLD_S).level is Level.OK


def test_a_bad_sync_stamp_is_refused():
    """A sync stamped NaN or negative: refused, naming it; a good one taken."""
    demod = StreamLockIn()
    assert demod.add_sync(math.nan) == "sync stamp nan s: not a time >= 0"
    assert demod.add_sync(-1.0) == "sync stamp -1.0 s: not a time >= 0"
    assert demod.add_sync(0.5) == "" and demod._sync == [0.5]


def test_the_first_windows_wait_is_named_not_a_gap():
    """40 ms of a stream into a 100 ms window: "waiting for a whole window: 0.0395 s of samples
    of the 0.1 s window (5 periods at 50 Hz)", not "gap in the samples" (there is none)."""
    t = np.arange(0, 0.04, 1 / 2000.0)
    m = _lockin_on(t, _tone(t)).measure()
    assert m.stale and m.reason == ("waiting for a whole window: 0.0395 s of samples of the "
                                    "0.1 s window (5 periods at 50 Hz)")


def test_a_lost_sync_is_no_time_base_problem_but_a_stretched_period_is():
    """Syncs every 20 ms with one lost (a 40 ms interval): sync_deviation 0 and the tone
    exact (the phase runs two turns across the two periods; it ran one, every sample there
    at half its phase, and on a busy machine that lost sync messages the window read wrong
    or "do not fit"). A period of 20.2 ms (1 % long, a
    time base that ran fast or jumped, or a drive off its command): sync_deviation 0.01 >
    SYNC_TOLERANCE, WARN naming it (the fit is exact here: the signal follows the syncs; where
    it does not, the window is no measurement, see the busy sim's test). Catches a lost
    sync flagged as a time-base problem (issue 25 over DDS: "a drive period 120 % off" on a
    busy machine that lost messages), a stretched period not flagged."""
    t = np.arange(0, 0.3, 1 / 2000.0)
    syncs = np.arange(16) / F
    m = _lockin_on(t, _tone(t), syncs=np.delete(syncs, 12)).measure()
    assert not m.stale and m.sync_deviation < 1e-12
    assert m.vertical == pytest.approx(10.0, rel=1e-9)
    stretched = syncs.copy()
    stretched[13:] += 0.0002          # the drive's phase through these syncs, linear between
    phase = np.interp(t, stretched, 2 * np.pi * np.arange(16))
    m = _lockin_on(t, 10.0 * np.cos(phase - 1.0), syncs=stretched).measure()
    assert not m.stale and m.vertical == pytest.approx(10.0, rel=1e-9)
    assert m.sync_deviation == pytest.approx(0.01, rel=1e-6) and m.sync_deviation > SYNC_TOLERANCE
    status = StreamHealth().status(None, m)
    assert status.level is Level.WARN and status.message.startswith(
        "stream quality: a drive period 1 % off the commanded one (more than 0.5 %: stamps on "
        "another time base than the drive's); 0.0 % of the window's samples lost")


def test_a_stream_losing_more_than_a_tenth_is_named_even_when_its_windows_fit():
    """2 kHz with 30 % of the samples lost (seeded): every window still fits the tone exactly
    (no bias), but the health says WARN "stream quality: 30.x % of the samples lost over the
    last second (more than 10 %)". Issue 25 over DDS: a starved node took half of a 2 kHz
    stream and said OK "demodulating 1026 samples/s". Catches loss not judged."""
    rng = np.random.default_rng(2)
    t = np.arange(0, 1.5, 1 / 2000.0)
    t = t[rng.random(t.size) >= 0.3]
    health = StreamHealth(nominal_rate_hz=2000.0)
    for s in t:
        health.sample(s)
    m = _lockin_on(t, _tone(t), nominal=2000.0).measure()
    assert not m.stale and m.vertical == pytest.approx(10.0, rel=1e-9)
    status = health.status(None, m)
    assert status.level is Level.WARN
    assert status.message.startswith(f"stream quality: {100 * health.loss:.1f} % of the "
                                     "samples lost over the last second (more than 10 %); ")
    assert health.loss == pytest.approx(0.3, abs=0.02)


def test_a_noisy_bowl_at_rest_is_still_a_measurement():
    """A bowl at rest (0.03 m/s^2 of tone) under 0.5 m/s^2 of noise a sample at 2 kHz: the
    window is a measurement (the controller must hear it to start its search), its error
    bound relative to QUALITY_FLOOR_M_S2 and finite. Issue 25 while fixing it: the jitter
    term (residual variance / amplitude) grew without bound as the amplitude went to 0 and
    every window at rest was refused ("the controller never started its search")."""
    rng = np.random.default_rng(4)
    t = np.arange(0, 0.3, 1 / 2000.0)
    m = _lockin_on(t, _tone(t, amplitude=0.03) + 0.5 * rng.standard_normal(t.size)).measure()
    assert not m.stale, m.reason
    assert m.vertical < 0.2 and 0.0 < m.uncertainty() < 0.2


def test_a_stamp_far_behind_the_clock_is_refused():
    """On the node clock at 200 s, a sample stamped 100 s (a sensor whose time base jumped
    back while the node's clock did not): refused, "sample stamped 100 s behind the clock
    (more than 10 s), dropped"; 9.9 s behind is taken. (Taken, it could never be fresh: the
    node clock would find it 100 s old for ever.) Catches no check behind the clock."""
    demod = StreamLockIn()
    assert demod.add_sample(100.0, 0.0, 0.0, now_s=200.0) == (
        "stamp", "sample stamped 100 s behind the clock (more than 10 s), dropped")
    assert demod.add_sample(190.1, 0.0, 0.0, now_s=200.0)[0] == "ok"
