"""The lock-in demodulator (feeder_model.sensing.lockin) and the virtual feeder (feeder_model.
virtual_feeder), without ROS: steady state against ``predict`` (acceleration = displacement
+ 180 deg), the half-wave drive's fundamental, the start-up transient of mode 3 (time constant
1/(zeta omega)), the draining load (the model really swapped), the sensor noise, and the
errors for bad settings."""

import math
import cmath

import numpy as np
import pytest

from feeder_model.core.errors import FeederConfigError, SimulationError
from feeder_model.sensing.lockin import LockIn, wrap_deg
from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder
from feeder_model.dynamics.waveforms import harmonic_coefficients


def steady(model, frequency, force, waveform="sine", seconds=6.0):
    vf = VirtualFeeder(model, SimSettings(waveform=waveform, initial_frequency=frequency))
    vf.command_force(force)
    for _ in range(int(seconds * 100)):
        meas = vf.tick()
    return meas


@pytest.mark.parametrize("frequency", [45.0, 51.0, 52.03, 56.0])
def test_steady_state_matches_predict(bfv, frequency):
    """Bugs: a missing factor 2, e^{+i phi} instead of e^{-i phi} (phase sign), the phase of
    the displacement instead of the acceleration (+180 deg), the wrong signal demodulated."""
    meas = steady(bfv, frequency, 90.0)
    p = bfv.predict(frequency, 90.0)
    assert meas.vertical == pytest.approx(p.accelerations["bowl_vertical"], rel=1e-3)
    assert meas.tangential == pytest.approx(p.accelerations["bowl_tangential"], rel=1e-3)
    phase_v = math.degrees(cmath.phase(p.response[2])) + 180.0
    phase_t = math.degrees(cmath.phase(p.response[3])) + 180.0
    assert abs(wrap_deg(meas.vertical_phase_deg - phase_v)) < 0.5
    assert abs(wrap_deg(meas.tangential_phase_deg - phase_t)) < 0.5


def test_half_wave_measures_the_fundamental(bfv):
    """A half-wave drive's force has a mean of F/4 and a 2nd harmonic of F/4: a plain mean over
    a window that is not a whole number of periods leaks them; the fundamental is
    4/(3 pi) F (waveforms), so the measured amplitude is 4/(3 pi) of predict's."""
    meas = steady(bfv, 51.0, 90.0, waveform="half_wave")
    c1 = harmonic_coefficients("half_wave", 1)[1]
    assert c1 == pytest.approx(4.0 / (3.0 * math.pi))
    assert meas.vertical == pytest.approx(c1 * bfv.predict(51.0, 90.0).accelerations[
        "bowl_vertical"], rel=1e-3)


def test_window_of_fractional_periods_has_no_leakage():
    """5 periods of 52.03 Hz at 5 kHz are 480.5 samples: a plain mean would leave the
    e^{-2 i phi} term at ~1e-3; the Hann window keeps it below 1e-5."""
    fs, f = 5000.0, 52.03
    phi = 2 * np.pi * f * np.arange(3000) / fs + 0.3
    amp, phase = LockIn(5).demodulate(2.5 * np.cos(phi + 1.0), phi, f, fs)
    assert amp == pytest.approx(2.5, rel=1e-5)
    assert phase == pytest.approx(1.0, abs=1e-5)


def test_start_up_transient_has_the_mode_time_constant(bfv):
    """At resonance from rest the bowl's amplitude rises as 1 - exp(-t / tau), tau =
    1/(zeta_3 omega_3) = 0.235 s (ζ3 = 1.3 %, Table 1), seen through the lock-in window
    (centre half a window back). Bug: a 'sim' that publishes the steady state at once."""
    f3 = bfv.natural_frequencies[2]
    tau = 1.0 / (bfv.basis.damping[2] * 2 * math.pi * f3)
    assert tau == pytest.approx(0.235, abs=0.005)
    vf = VirtualFeeder(bfv, SimSettings(initial_frequency=f3))
    vf.command_force(50.0)
    steady_amp = bfv.predict(f3, 50.0).accelerations["bowl_vertical"]
    half_window = 0.5 * 5 / f3
    out = [vf.tick() for _ in range(120)]
    for meas in out[24::24]:
        expected = 1.0 - math.exp(-(meas.time_s - half_window) / tau)
        assert meas.vertical / steady_amp == pytest.approx(expected, abs=0.03)


def test_parts_load_drains_and_the_model_follows(bfv):
    """The parts mass falls at parts_mass_rate to parts_mass_min, and the stepper's model is
    the one for the new mass (its mode 3 higher): the steady state then matches predict of
    the drained feeder, not the full one (bug: set_model never called)."""
    vf = VirtualFeeder(bfv, SimSettings(parts_mass_rate=1.0, parts_mass_min=1.0,
                                        initial_frequency=51.5))
    vf.command_force(90.0)
    masses = [vf.tick().parts_mass for _ in range(600)]
    assert masses[99] == pytest.approx(5.1 - 1.0, abs=1e-9)
    assert masses[-1] == 1.0
    drained = bfv.with_parameters(parts_mass=1.0)
    assert vf.model.natural_frequencies[2] == pytest.approx(drained.natural_frequencies[2])
    meas = vf.tick()
    assert meas.vertical == pytest.approx(drained.predict(51.5, 90.0).accelerations[
        "bowl_vertical"], rel=1e-3)
    full = bfv.predict(51.5, 90.0).accelerations["bowl_vertical"]
    assert abs(meas.vertical / full - 1.0) > 0.02


@pytest.mark.slow
def test_sensor_noise_has_the_standard_deviation_asked(bfv):
    """sensor_noise 0.1 m/s^2: the amplitudes scatter with that standard deviation around the
    noise-free value, unbiased; the phase by about noise / amplitude rad."""
    vf = VirtualFeeder(bfv, SimSettings(sensor_noise=0.1, initial_frequency=51.0, seed=3))
    vf.command_force(90.0)
    for _ in range(300):
        vf.tick()
    out = [vf.tick() for _ in range(3000)]
    err = np.array([m.vertical - m.true_vertical for m in out])
    assert np.std(err) == pytest.approx(0.1, rel=0.1)
    assert abs(np.mean(err)) < 0.01
    phases = np.array([m.vertical_phase_deg for m in out])
    assert np.std(phases) == pytest.approx(math.degrees(0.1 / out[0].true_vertical), rel=0.15)


@pytest.mark.parametrize("settings, words", [
    ({"sensor_noise": -1.0}, "sensor_noise"),
    ({"measurement_rate": 0.0}, "measurement_rate"),
    ({"waveform": "square"}, "waveform"),
    ({"measurment_rate": 10.0}, "unknown setting"),
    ({"publish_clock": "yes"}, "publish_clock"),
])
def test_bad_settings_are_named(settings, words):
    """Bad input: a one-line error naming the setting, never a traceback from deep inside."""
    with pytest.raises(FeederConfigError, match=words):
        SimSettings.from_mapping(settings)


def test_docstring_example():
    """The module's example (a 3.0 amplitude at -0.5 rad) runs as written."""
    import doctest
    import feeder_model.sensing.lockin
    assert doctest.testmod(feeder_model.sensing.lockin).failed == 0


def test_reference_phase_follows_a_frequency_sweep(bfv):
    """During a sweep of 1 Hz per tick the lock-in reference must be the drive's own phase:
    demodulating the drive force F cos(phi) against it gives F and 0 deg. The force within a
    tick runs at a frequency linear in time, so its phase is the exact integral
    f0 tau + (f1 - f0) tau^2 / (2 span); without the 1/2 the reference runs ahead by up to
    0.5 (f1 - f0) span = 0.005 cycles (1.8 deg) at each tick's end, ~0.6 deg in the window's
    mean; the bound, 0.1 deg, leaves room for the Hann taper's leakage of the 2 phi image,
    a few 1e-4 rad when a chirp's window is not a whole number of periods. Bug: a reference
    phase from the end frequency, or the ramp's term doubled."""
    vf = VirtualFeeder(bfv, SimSettings(initial_frequency=50.0))
    vf.command_force(90.0)
    forces = []
    advance = vf.stepper.advance

    def recording(*args, **kwargs):
        signals = advance(*args, **kwargs)
        forces.append(signals.drive_force)
        return signals
    vf.stepper.advance = recording
    for k in range(1, 13):
        vf.command_frequency(50.0 + k)
        vf.tick()
    force = np.concatenate(forces)
    phase = vf._buffer.get("phase")   # the reference the measurements were demodulated with
    amp, theta = LockIn(5).demodulate(force[-len(phase):], phase, 62.0, vf.sample_rate_hz)
    assert amp == pytest.approx(90.0, rel=1e-4)
    assert abs(math.degrees(theta)) < 0.1


@pytest.mark.parametrize("capacity, chunks", [
    (10, [3, 4, 5, 6, 7, 1, 9, 2, 8, 10, 3, 3, 3, 3, 3, 3, 11, 1, 1]),
    (7, [1] * 30 + [6, 6, 6, 2, 5]),
])
def test_sample_buffer_keeps_the_newest_samples_in_order_across_wraps(capacity, chunks):
    """Fed a ramp 0, 1, 2, ... in chunks of every size (below, at and above the capacity), the
    buffer always holds the newest samples in order: ``get`` equals the tail of the whole
    stream (kept here with plain lists), at least ``min(capacity, samples so far)`` of them,
    every signal aligned. The chunk sizes force a compaction after wraps at every offset.
    Bugs caught: a compaction off by one (a repeated or a skipped sample at the seam, or the
    newest sample dropped), a compaction that keeps fewer than ``capacity - k`` samples (a
    lock-in window cut short), signals shifted against each other."""
    from feeder_model.sensing.lockin import SampleBuffer
    buffer = SampleBuffer(capacity, names=("phase", "acceleration"))
    stream = []
    compactions = 0
    for k in chunks:
        start = len(stream)
        values = np.arange(start, start + k, dtype=float)
        before = len(buffer)
        buffer.extend(phase=values, acceleration=-values)
        stream.extend(values.tolist())
        compactions += len(buffer) < before + k
        n = len(buffer)
        assert min(capacity, len(stream)) <= n <= 2 * capacity
        assert buffer.get("phase").tolist() == stream[-n:]
        assert buffer.get("acceleration").tolist() == [-v for v in stream[-n:]]
    assert compactions >= 3  # the compaction branch was reached, after wraps


@pytest.mark.parametrize("angle, wrapped", [
    (0.0, 0.0), (10.0, 10.0), (370.0, 10.0), (-350.0, 10.0), (180.0, 180.0), (-180.0, 180.0),
    (540.0, 180.0), (-179.5, -179.5), (179.5, 179.5), (-0.5, -0.5), (719.25, -0.75),
    (-1e-9, -1e-9),
])
def test_wrap_deg_maps_into_the_half_open_interval(angle, wrapped):
    """wrap_deg into (-180, 180] (hand values): -180 becomes +180 (the interval is open below),
    -179.5 and -0.5 stay. Bugs caught: a period other than 360 deg (370 -> 10 fails with 361),
    the closed end at -180 instead of +180 (a < 0 instead of a <= 0), a shift applied to small
    positive remainders (a <= 1 sends -179.5 to +180.5)."""
    assert wrap_deg(angle) == pytest.approx(wrapped, abs=1e-9)


@pytest.mark.parametrize("periods", [0, -3, 2.5, True, "5", None])
def test_lock_in_periods_must_be_a_positive_integer(periods):
    """The window length is a whole number of drive periods >= 1; anything else is refused
    with a message naming the value. Bugs caught: 0 or a negative count accepted (``and``
    for ``or`` in the check), a bool taken for 1, a float window."""
    with pytest.raises(SimulationError, match=r"^lock-in periods=.*must be an integer >= 1"):
        LockIn(periods)


def test_lock_in_window_of_one_period_and_its_floor_of_four_samples():
    """LockIn(1) and LockIn(2) are valid (the least window is one drive period); the window is
    round(periods fs / f) samples, never fewer than 4: 1 period of 1 kHz at 4 kHz is 4, at
    3 kHz (3 samples) still 4, 2 periods of 50 Hz at 5 kHz are 200. Bugs caught: one period
    refused (periods <= 1 or < 2), a floor of 5, the window not rounded."""
    assert LockIn(1).window_samples(1000.0, 4000.0) == 4
    assert LockIn(1).window_samples(1000.0, 3000.0) == 4
    assert LockIn(2).window_samples(50.0, 5000.0) == 200
    assert LockIn(np.int64(3)).window_samples(49.0, 5000.0) == round(3 * 5000 / 49.0) == 306


def test_lock_in_of_the_shortest_windows_by_hand():
    """Hand values of A e^{i theta} = 2 sum w a e^{-i phi} / sum w with the Hann taper
    w_k = sin^2(pi (k + 1/2) / n): two samples (w = [1/2, 1/2]) a = [1, 0] at phi = [0, pi/2]
    give 2 x 0.5 = 1 at phase 0; three samples (w = [1/4, 1, 1/4]) a = [0, 1, 0] give
    2 x 1 / 1.5 = 4/3, and a = [1, 0, 0] at phi = [pi/2, 0, 0] give 2 x 0.25 / 1.5 = 1/3 at
    -90 deg; one sample is refused. Bugs caught: two samples refused (n <= 2), a taper shifted
    by a sample (sin^2(pi (k - 1/2) / n) weighs [1/4, 1/4, 1]: 1/3 instead of 4/3), the
    message lost."""
    demod = LockIn(1)  # 1 kHz at 4 kHz: a 4-sample window, cut to the samples given
    amp, phase = demod.demodulate([1.0, 0.0], [0.0, math.pi / 2], 1000.0, 4000.0)
    assert (amp, phase) == (pytest.approx(1.0, rel=1e-12), pytest.approx(0.0, abs=1e-12))
    amp, phase = demod.demodulate([0.0, 1.0, 0.0], [0.0, 0.0, 0.0], 1000.0, 4000.0)
    assert (amp, phase) == (pytest.approx(4 / 3, rel=1e-12), pytest.approx(0.0, abs=1e-12))
    amp, phase = demod.demodulate([1.0, 0.0, 0.0], [math.pi / 2, 0.0, 0.0], 1000.0, 4000.0)
    assert (amp, phase) == (pytest.approx(1 / 3, rel=1e-12),
                            pytest.approx(-math.pi / 2, rel=1e-12))
    with pytest.raises(SimulationError, match=r"^lock-in: need at least 2 samples$"):
        demod.demodulate([1.0], [0.0], 1000.0, 4000.0)


@pytest.mark.parametrize("settings, message", [
    ({"measurement_rate": -5.0}, "measurement_rate=-5.0: must be positive"),
    ({"real_time_factor": 0.0}, "real_time_factor=0.0: must be positive"),
    ({"sample_rate": 0.0}, "sample_rate=0.0: must be positive"),
    ({"model_update_s": -0.1}, "model_update_s=-0.1: must be positive"),
    ({"sensor_noise": -0.5}, "sensor_noise=-0.5: must be >= 0"),
    ({"parts_mass_rate": -1.0}, "parts_mass_rate=-1.0: must be >= 0"),
    ({"parts_mass_min": -1e-3}, "parts_mass_min=-0.001: must be >= 0"),
    ({"raw_noise": -2.0}, "raw_noise=-2.0: must be >= 0"),
    ({"wait_for_subscribers": -1}, "wait_for_subscribers=-1: must be >= 0"),
    ({"lockin_periods": 0}, "lockin_periods=0: must be >= 1"),
    ({"raw_rate": 6000.0}, "raw_rate=6000.0: must be positive and at most sample_rate (5000 Hz)"),
    ({"raw_rate": 0.0}, "raw_rate=0.0: must be positive and at most sample_rate (5000 Hz)"),
    ({"raw_vertical_axis": "w"}, "raw_vertical_axis, raw_tangential_axis=('w', 'y'): two "
                                 "different axes of x, y, z"),
    ({"raw_tangential_axis": "z"}, "raw_vertical_axis, raw_tangential_axis=('z', 'z'): two "
                                   "different axes of x, y, z"),
    ({"sample_rate": 1000.0, "raw_rate": 500.0, "measurement_rate": 600.0},
     "sample_rate=1000.0: must be at least twice measurement_rate (600 Hz)"),
    ({"waveform": "square"}, "waveform='square': unknown, expected one of sine, half_wave, "
                             "full_wave"),
    ({"initial_frequency": -50.0}, "frequency_hz=-50.0"),
])
def test_every_bad_sim_setting_is_refused_with_its_own_message(settings, message):
    """Each check of SimSettings names the key, the value and the limit (the brief's one-line
    error). Bugs caught: a check dropped or applied to another key, the wrong limit in the
    message, a message lost (mutmut's "XX" strings), the frequency check skipped."""
    with pytest.raises(FeederConfigError) as info:
        SimSettings.from_mapping(settings)
    assert str(info.value).startswith(message)


def test_sim_settings_at_their_limits_are_accepted():
    """The limits themselves are valid: no noise, no drain, lockin_periods 1, no subscribers
    waited for, raw_rate equal to sample_rate or below 1 Hz, sample_rate exactly twice
    measurement_rate. Bugs caught: > for >= (or < for <=) in any of those checks, a raw
    rate floored at 1 Hz."""
    s = SimSettings.from_mapping({"sensor_noise": 0.0, "parts_mass_rate": 0.0,
                                  "parts_mass_min": 0.0, "raw_noise": 0.0,
                                  "wait_for_subscribers": 0, "lockin_periods": 1,
                                  "sample_rate": 2000.0, "raw_rate": 2000.0,
                                  "measurement_rate": 1000.0, "raw_vertical_axis": "x",
                                  "raw_tangential_axis": "z"})
    assert (s.sample_rate, s.raw_rate, s.measurement_rate, s.lockin_periods) == \
        (2000.0, 2000.0, 1000.0, 1)
    assert SimSettings.from_mapping({"raw_rate": 0.5}).raw_rate == 0.5   # (0, sample_rate]


def test_sim_settings_name_their_section_and_replace_keeps_the_rest():
    """An unknown key names the params-file section it was found in, feeder_sim_node, and the
    closest known key; replace() changes the keys given and keeps every other. Bugs caught:
    the section left out of the message, replace() losing the settings it copies."""
    with pytest.raises(FeederConfigError) as info:
        SimSettings.from_mapping({"measurment_rate": 10.0})
    assert str(info.value) == ("feeder_sim_node: measurment_rate: unknown setting (did you "
                               "mean 'measurement_rate'?)")
    base = SimSettings(sensor_noise=0.2, seed=4)
    changed = base.replace(seed=9, waveform="half_wave")
    assert (changed.seed, changed.waveform, changed.sensor_noise) == (9, "half_wave", 0.2)
    assert base.seed == 4


def test_a_feeder_with_default_settings_and_without_a_drain_keeps_its_model(bfv):
    """Without settings the feeder runs SimSettings(): ticks of 1 / 100 Hz = 10 ms of 50
    samples at 5 kHz; without a drain the model it was given stays in force (no rebuild of
    an unchanged model every model_update_s). Bugs caught: the default settings not used
    (None kept), the tick period as the rate, a model swapped in although the parts mass did
    not change."""
    vf = VirtualFeeder(bfv)
    assert vf.settings == SimSettings()
    assert (vf.period_s, vf.samples_per_tick, vf.sample_rate_hz) == (0.01, 50, 5000.0)
    for _ in range(30):   # 0.3 s: three model_update_s
        m = vf.tick()
    assert vf.model is bfv and m.parts_mass == bfv.params.parts_mass
    assert VirtualFeeder(bfv, SimSettings(measurement_rate=40.0)).period_s == 0.025


@pytest.mark.slow
@pytest.mark.parametrize("frequency, periods", [(2.49, 5), (4.0, 5)])
def test_low_drive_frequencies_get_whole_lock_in_windows(bfv, frequency, periods):
    """Five periods of a slow drive are long windows: 2.0 s at 2.49 Hz (10040 samples at
    5 kHz, just within the buffer's 2 s + one tick), 1.25 s at 4 Hz. Over whole periods the
    Hann window has no leakage from the -f image (10 bins away), so the amplitude is
    predict's to 1e-5 (1e-7 measured). Bugs caught: a buffer shorter than the window (2 s
    less a tick: 3e-5 low at 2.49 Hz; 0.5 s: 3e-4 at 4 Hz): the lock-in then demodulates a
    cut window over a fractional number of periods."""
    vf = VirtualFeeder(bfv, SimSettings(initial_frequency=frequency, lockin_periods=periods))
    vf.command_force(90.0)
    for _ in range(600):
        meas = vf.tick()
    p = bfv.predict(frequency, 90.0)
    assert meas.vertical == pytest.approx(p.accelerations["bowl_vertical"], rel=1e-5)


def test_noise_follows_the_seed_and_the_model_is_swapped_every_model_update_s(bfv):
    """The same seed gives the same noisy measurements, another seed others (reproducible
    runs); a draining load (0.05 kg/s) is put into the model at the first tick at or past
    model_update_s = 0.1 s (the 10th of 10 ms), not before: the model after 9 ticks is still
    the one given, after 10 it has 5.1 - 0.05 x 0.1 = 5.095 kg, after 19 still, after 20
    5.09 kg; once the load is at its minimum no model is rebuilt; a minimum above the load
    drains nothing. Bugs caught: the seed ignored, the first swap counted from an offset (at
    the first tick), a swap at every tick after the first or every model_update_s without a
    change, the load raised to a minimum above it."""
    def amplitudes(seed):
        vf = VirtualFeeder(bfv, SimSettings(sensor_noise=0.1, seed=seed, initial_frequency=51.0))
        vf.command_force(90.0)
        return [vf.tick().vertical for _ in range(5)]
    assert amplitudes(3) == amplitudes(3)
    assert amplitudes(3) != amplitudes(4)
    vf = VirtualFeeder(bfv, SimSettings(parts_mass_rate=0.05, parts_mass_min=1.0))
    for _ in range(9):
        vf.tick()
    assert vf.model is bfv
    vf.tick()
    assert vf.model.params.parts_mass == pytest.approx(5.095, abs=1e-12)
    for _ in range(9):     # the next swap 0.1 s later, at the 20th tick
        vf.tick()
    assert vf.model.params.parts_mass == pytest.approx(5.095, abs=1e-12)
    vf.tick()
    assert vf.model.params.parts_mass == pytest.approx(5.09, abs=1e-12)
    # 1 kg/s down to 5.0 kg: empty to the minimum at 0.1 s, then no more swaps
    vf = VirtualFeeder(bfv, SimSettings(parts_mass_rate=1.0, parts_mass_min=5.0))
    for _ in range(20):
        vf.tick()
    held = vf.model
    assert held.params.parts_mass == 5.0
    for _ in range(30):
        vf.tick()
    assert vf.model is held and vf.parts_mass == 5.0
    # a minimum above the load: nothing drains (never filled up to the minimum)
    vf = VirtualFeeder(bfv, SimSettings(parts_mass_rate=0.05, parts_mass_min=6.0))
    for _ in range(20):
        m = vf.tick()
    assert m.parts_mass == 5.1 and vf.model is bfv


@pytest.mark.slow
def test_the_four_noise_components_are_independent(bfv):
    """Each measured phasor gets its own complex Gaussian noise: against a noise-free twin
    (the same drive, no controller, so the same motion) the noise on the vertical's
    and real parts of both are pairwise uncorrelated over 400 ticks (|r| < 5 / sqrt(400) =
    0.25), and each has the 0.1 m/s^2 asked. Bugs caught: a noise sample shared between two
    components (correlation 1), a phasor's imaginary noise left out (0)."""
    def phasors(noise):
        vf = VirtualFeeder(bfv, SimSettings(sensor_noise=noise, seed=11, initial_frequency=51.0))
        vf.command_force(90.0)
        out = []
        for _ in range(400):
            m = vf.tick()
            out.append((cmath.rect(m.vertical, math.radians(m.vertical_phase_deg)),
                        cmath.rect(m.tangential, math.radians(m.tangential_phase_deg))))
        return np.array(out)
    noise = phasors(0.1) - phasors(0.0)
    components = [noise[:, 0].real, noise[:, 0].imag, noise[:, 1].real, noise[:, 1].imag]
    r = np.corrcoef(components)
    assert np.max(np.abs(r - np.eye(4))) < 0.25
    for c in components:
        assert np.std(c) == pytest.approx(0.1, rel=0.2)
