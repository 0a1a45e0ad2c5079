"""The controller's settings, force output and model terms against their documented rules and
the harmonic response's closed forms. Written for the survivors of scripts/mutation.sh
(issue 25); each test names the bug it catches."""

import cmath
import math

import numpy as np
import pytest

import feeder_model
from feeder_model.control.model_terms import (acceleration_phase_deg, gain, mode_tau_s,
                                              nearest_mode, phase_at, phase_slope)
from feeder_model.control.output import Command, ForceOutput
from feeder_model.control.settings import RUNTIME_SETTINGS, ControllerSettings
from feeder_model.core.errors import FeederConfigError


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


# ----------------------------------------------------------------------------- settings
POSITIVE = ("target_bowl_acceleration", "max_force", "search_force", "search_rate",
            "command_rate", "amplitude_ki", "frequency_bandwidth", "loss_timeout_s",
            "ramp_down_s", "estimate_tau_s", "estimate_period_s", "search_margin",
            "clock_timeout_s", "model_timeout_s", "max_relative_noise", "estimate_max_error")
NON_NEGATIVE = ("soft_start_s", "amplitude_kp", "limit_hold_s", "search_settle_s",
                "parameter_step")


@pytest.mark.parametrize("name", POSITIVE)
def test_a_setting_that_must_be_positive_refuses_zero_and_names_itself(name):
    """Catches one of the positive settings left out of the check (a zero command rate or
    timeout reaching the loop: a division by zero or a controller that never waits)."""
    changes = {name: 0.0}
    if name == "max_force":
        changes["search_force"] = 0.0      # else search_force > max_force is found first
    with pytest.raises(FeederConfigError) as info:
        ControllerSettings(**changes).check()
    assert str(info.value).startswith(f"{name}=0.0: must be positive")


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_a_setting_that_may_be_zero_refuses_a_negative_value_only(name):
    """Catches a setting that may be zero (no soft start, a pure I loop) refused at 0, or a
    negative one let through."""
    ControllerSettings(**{name: 0.0}).check()
    with pytest.raises(FeederConfigError, match=rf"^{name}=-1\.0: must be >= 0$"):
        ControllerSettings(**{name: -1.0}).check()


@pytest.mark.parametrize("changes, message", [
    ({"frequency_band": (0.0, 60.0)}, "frequency_band=[0.0, 60.0]: must be 0 < min < max (Hz)"),
    ({"frequency_band": (60.0, 60.0)}, "frequency_band=[60.0, 60.0]: must be 0 < min < max"),
    ({"frequency_band": (60.0, 40.0)}, "frequency_band=[60.0, 40.0]: must be 0 < min < max"),
    ({"resonance_offset": 0.5}, "resonance_offset=0.5: must be in [0, 0.5)"),
    ({"resonance_offset": -0.01}, "resonance_offset=-0.01: must be in [0, 0.5)"),
    ({"max_searches": 0}, "max_searches=0: must be >= 1"),
    ({"search_force": 150.0, "max_force": 100.0}, "search_force=150.0: above max_force (100 N)"),
    ({"output": "current"}, "output='current': must be one of force, voltage"),
    ({"max_voltage": -1.0}, "max_voltage=-1.0: must be in [0, 100000] V (0: supply_voltage)"),
    ({"max_voltage": 1.5e5}, "max_voltage=150000.0: must be in [0, 100000] V"),
    ({"max_current": -0.1}, "max_current=-0.1: must be >= 0 A RMS (0: no limit)"),
    ({"max_current": math.inf}, "max_current=inf: must be >= 0 A RMS"),
    ({"max_current": math.nan}, "max_current=nan: must be >= 0 A RMS"),
    ({"hammering_margin": -1e-4}, "hammering_margin=-0.0001: must be in [0, 0.05] m"),
    ({"hammering_margin": 0.051}, "hammering_margin=0.051: must be in [0, 0.05] m"),
    ({"firing_angle_deg": 180.0}, "firing_angle_deg=180.0: must be in [0, 180) deg"),
])
def test_every_bad_controller_setting_is_one_line(changes, message):
    """Catches a band that is empty or reversed, an offset that puts the drive past half the
    resonance's distance, no searches, a search above the force limit, an unknown output,
    or a voltage output's limit outside its range reaching the controller."""
    with pytest.raises(FeederConfigError) as info:
        ControllerSettings(**changes).check()
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_ends_of_the_ranges_are_valid_settings():
    """Catches a range's closed end refused: offset 0, one search, search force equal to the
    force limit, a 0 V (the supply's) or 1e5 V limit, no current limit, margins 0 and 5 cm,
    the firing angle 0 and the voltage output."""
    ControllerSettings(resonance_offset=0.0, max_searches=1, search_force=100.0,
                       max_force=100.0, max_voltage=0.0, max_current=0.0, hammering_margin=0.0,
                       firing_angle_deg=0.0).check()
    ControllerSettings(output="voltage", max_voltage=1e5, hammering_margin=0.05,
                       resonance_offset=0.499, frequency_band=(1e-3, 2e-3)).check()


def test_from_mapping_reads_typed_values_and_refuses_unknown_keys():
    """Catches the params file's section not checked after reading (a bad value accepted
    from the file) or typos accepted."""
    s = ControllerSettings.from_mapping({"target_bowl_acceleration": 12.0,
                                         "frequency_band": [40.0, 60.0], "max_searches": 2})
    assert (s.target_bowl_acceleration, tuple(s.frequency_band), s.max_searches) == \
        (12.0, (40.0, 60.0), 2)
    with pytest.raises(FeederConfigError, match="max_force=-1.0: must be positive"):
        ControllerSettings.from_mapping({"max_force": -1.0})
    with pytest.raises(FeederConfigError, match="max_forse"):
        ControllerSettings.from_mapping({"max_forse": 1.0})


def test_only_the_runtime_settings_change_while_running_and_are_checked():
    """Catches a setting outside RUNTIME_SETTINGS changed while running (the band, which the
    search used), or a runtime change not checked (a negative target accepted)."""
    assert RUNTIME_SETTINGS == ("target_bowl_acceleration", "max_force", "max_voltage",
                                "max_current")
    s = ControllerSettings()
    changed = s.runtime_change(target_bowl_acceleration=15.0, max_force=120.0)
    assert (changed.target_bowl_acceleration, changed.max_force) == (15.0, 120.0)
    assert s.target_bowl_acceleration == 10.0          # frozen: the old one unchanged
    with pytest.raises(FeederConfigError) as info:
        s.runtime_change(frequency_band=(40.0, 60.0))
    assert str(info.value) == ("frequency_band: cannot change while the controller runs (only "
                               "target_bowl_acceleration, max_force, max_voltage, max_current)")
    with pytest.raises(FeederConfigError, match="target_bowl_acceleration=-1.0: must be "
                                                "positive"):
        s.runtime_change(target_bowl_acceleration=-1.0)
    assert s.replace(search_rate=2.0).search_rate == 2.0


# ----------------------------------------------------------------------------- force output
def test_the_force_output_passes_the_controller_s_commands_through_unchanged():
    """Catches the force drive's output altering what the loop asks for: the phase, the
    force limit (max_force), the command and the status values go through as they are; at
    the limit it adds no text of its own (None: the force limit's)."""
    out = ForceOutput(ControllerSettings(max_force=123.0))
    assert out.measured_phase(None, 50.0, -75.0) == -75.0
    assert out.force_limit(None, 50.0, 49.0) == 123.0
    command = Command(49.5, 80.0)
    assert out.command(None, command) is command and out.command(None, None) is None
    assert command.frequency_hz == 49.5 and command.magnet_force_n == 80.0
    assert out.limited_text(None, 9.0, 123.0, 49.5) is None
    values = [("a", "1")]
    assert out.status_values(values, True) is values and out.status_values(values, False) == \
        [("a", "1")]


# ----------------------------------------------------------------------------- model terms
def test_the_gain_is_omega_squared_times_the_bowl_s_vertical_displacement(bfv):
    """Catches the gain read off another output (the base's, or the bowl's displacement) or
    at another force: a harmonic motion's acceleration is omega^2 times its displacement,
    per newton of force."""
    for f in (20.0, 49.0, 60.0):
        z = bfv.predict(f, 1.0).response[2]
        assert gain(bfv, f) == pytest.approx((2 * math.pi * f) ** 2 * abs(z), rel=1e-9)
    assert gain(bfv, 49) == gain(bfv, 49.0)


def test_the_acceleration_phase_is_the_displacement_s_plus_180_deg(bfv):
    """Catches the 180 deg of a = -omega^2 x dropped, the phase in radians, or taken from
    another output: the phase of -z (a = -omega^2 z), wrapped into [-180, 180]."""
    for f in (3.0, 20.0, 49.0, 60.0):
        p = bfv.predict(f, 1.0)
        expected = math.degrees(cmath.phase(-p.response[2]))
        got = acceleration_phase_deg(p)
        assert math.isclose(math.cos(math.radians(got - expected)), 1.0, abs_tol=1e-12)
        assert -180.0 <= got <= 180.0
        assert phase_at(bfv, f) == pytest.approx(got, abs=1e-12)


def test_the_phase_slope_is_the_derivative_of_the_phase(bfv):
    """Catches the central difference's step or its denominator wrong (a slope off by a
    factor) or its sign: against a difference of 1e-6 of the frequency either side,
    unwrapped by hand; below the resonance of mode 3 the phase falls with frequency."""
    for f in (30.0, 48.0, 55.0):
        h = 1e-6 * f
        d = phase_at(bfv, f + h) - phase_at(bfv, f - h)
        d = (d + 180.0) % 360.0 - 180.0
        assert phase_slope(bfv, f) == pytest.approx(d / (2 * h), rel=2e-3)
    assert phase_slope(bfv, 48.0) < 0.0


def test_a_mode_s_time_constant_is_one_over_zeta_omega(bfv):
    """Catches the envelope's time constant computed with f_n instead of omega_n, without the
    damping, or for another mode: tau = 1 / (zeta_i 2 pi f_i) for each mode."""
    for i in range(3):
        zeta = float(bfv.basis.damping[i])
        f = float(bfv.natural_frequencies[i])
        assert mode_tau_s(bfv, i) == pytest.approx(1.0 / (zeta * 2 * math.pi * f), rel=1e-12)
    taus = [mode_tau_s(bfv, i) for i in range(3)]
    assert len(set(taus)) == 3


def test_the_nearest_mode_is_the_one_of_least_distance(bfv):
    """Catches the nearest mode taken by the largest distance or the first below: each
    natural frequency is its own nearest, a point just past the midpoint of two goes to the
    farther one."""
    fn = [float(x) for x in bfv.natural_frequencies]
    for i, f in enumerate(fn):
        assert nearest_mode(bfv, f) == i
    mid = 0.5 * (fn[0] + fn[1])
    assert nearest_mode(bfv, mid - 0.01) == 0 and nearest_mode(bfv, mid + 0.01) == 1
    assert nearest_mode(bfv, 1e4) == 2 and nearest_mode(bfv, 0.0) == 0
    assert type(nearest_mode(bfv, 10.0)) is int


# ------------------------------------------------------------------ resonance search (m5a)
# Written for the survivors of the fifth session's sample of control/search (seed 51).
PEAK_F0, PEAK_A, PEAK_C = 52.037, 10.0, 4.0   # a parabola A - C (f - f0)^2: Hz, m/s^2, m/s^2/Hz^2


def _parabola(f, f0=PEAK_F0):
    """A sweep [(f, a)] on the parabola A - C (f - f0)^2, its vertex at ``f0`` (Hz)."""
    f = np.asarray(f, dtype=float)
    return list(zip(f, PEAK_A - PEAK_C * (f - f0) ** 2))


def test_five_points_within_0_3_hz_are_enough_for_the_parabola():
    """A 0.125 Hz grid: the smoothed maximum is the grid point 52.0 Hz and exactly five points
    (51.75 ... 52.25) lie within 0.3 Hz of it; the parabola through them is the sweep's own, its
    vertex 52.037 Hz by hand. Bug: a fit only for more than five points (`> 5`: the grid
    point 52.0, 0.037 Hz off)."""
    from feeder_model.control.search import peak_frequency
    f = 50.0 + 0.125 * np.arange(33)
    assert np.sum(np.abs(f - 52.0) <= 0.3) == 5
    assert peak_frequency(_parabola(f)) == pytest.approx(PEAK_F0, abs=1e-9)


def test_a_sweep_of_five_points_is_smoothed_and_fitted():
    """Five points 51.8 ... 52.2 Hz (a sweep of five measurements): five is enough to smooth
    and fit, the vertex 52.037 Hz by hand. Bug: the raw maximum for sweeps of fewer than six
    points (`< 6`: the grid point 52.0)."""
    from feeder_model.control.search import peak_frequency
    f = 52.0 + 0.1 * np.arange(-2, 3)
    assert peak_frequency(_parabola(f)) == pytest.approx(PEAK_F0, abs=1e-9)


def test_a_vertex_beyond_0_3_hz_of_the_maximum_is_no_peak_of_the_window():
    """A sweep 50-52 Hz still rising at its end (the parabola's vertex at 52.25 Hz, beyond
    the sweep): the largest smoothed amplitude searched is the last but k = 5 samples,
    51.75 Hz, and the fit's vertex 0.5 Hz from it is no peak inside the 0.3 Hz window: the
    grid point. Bug: the vertex accepted up to 1.3 Hz away (52.25 Hz, a frequency never
    swept)."""
    from feeder_model.control.search import peak_frequency
    f = 50.0 + 0.05 * np.arange(41)
    assert peak_frequency(_parabola(f, f0=52.25)) == pytest.approx(f[-6], abs=1e-12)


def test_a_sweep_held_at_one_frequency_peaks_there_without_a_fit():
    """Twelve measurements all at 53 Hz (a sweep held at the band's top): the peak is 53 Hz
    and no parabola is fitted through one abscissa (numpy's RankWarning in the node's log).
    Bug: the spread test `>= 0` (a fit of a degenerate window on every held sweep)."""
    import warnings
    from feeder_model.control.search import peak_frequency
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert peak_frequency([(53.0, 1.0 + 0.1 * k) for k in range(12)]) == 53.0


def test_a_new_search_has_no_peaks_and_no_peak_amplitudes():
    """Before any sweep the documented lists are empty (peaks, peak_amplitudes: a reader
    gets 0 sweeps done). Bug: None for the amplitudes (a TypeError in any len())."""
    from feeder_model.control.search import ResonanceSearch
    search = ResonanceSearch(ControllerSettings())
    assert search.peaks == [] and search.peak_amplitudes == []


def test_the_measurement_at_the_end_of_the_settle_time_belongs_to_the_sweep():
    """Band 51-53 Hz, settle 1 s, 1 Hz/s, measurements every 0.25 s, the amplitude 5 m/s^2 at
    t = 1 s (the settle time's end, the sweep's first sample at 51 Hz) and 0 elsewhere: the
    up-sweep's peak amplitude, the largest 5-point mean, is 5 / 5 = 1 m/s^2. Bug: the
    settle's end excluded (`elapsed <= 0`: that sample dropped, the peak 0)."""
    from feeder_model.control.search import ResonanceSearch
    search = ResonanceSearch(ControllerSettings(frequency_band=(51.0, 53.0)))
    f = search.begin(0.0)
    for k in range(1, 13):
        t = 0.25 * k
        f = search.step(t, f, 5.0 if t == 1.0 else 0.0)
    assert len(search.peaks) == 1
    assert search.peak_amplitudes == [pytest.approx(1.0, abs=1e-12)]


def test_peaks_exactly_two_percent_of_the_band_from_its_ends_are_at_the_edge(bfv):
    """Search band 51-53.5 Hz (2 % of it: 0.05 Hz): both peaks at 51.05 Hz, or both at
    53.45 Hz, are at the band's edge (the open interval), the amplitude the model's at
    search_force there. Bug: the edge's bound included (`<=`: a peak on the edge taken for a
    resonance)."""
    from feeder_model.control.search import ResonanceSearch
    search = ResonanceSearch(ControllerSettings())
    search.band = (51.0, 53.5)
    for p in (51.0 + 0.02 * 2.5, 53.5 - 0.02 * 2.5):
        search.peaks = [p, p]
        height = bfv.predict(p, 20.0).accelerations["bowl_vertical"]
        search.peak_amplitudes = [height, height]
        assert search.problem(bfv, None) == (f"sweep peaks {p:.3f}, {p:.3f} Hz at the band's "
                                             "edge")
    search.peaks = [52.0, 52.0]
    height = bfv.predict(52.0, 20.0).accelerations["bowl_vertical"]
    search.peak_amplitudes = [height, height]
    assert search.problem(bfv, None) == ""


# ------------------------------------------------------------------ load estimator (m5a)
# Written for the survivors of the fifth session's sample of control/load_estimator (seed 51).
def _estimator(bfv):
    from feeder_model.control.load_estimator import LoadEstimator
    return LoadEstimator(ControllerSettings(estimate_load=True), bfv)


def test_an_estimator_used_alone_averages_from_its_first_phase_and_sends_only_when_due(bfv):
    """An estimator stepped without begin() (the part alone: tracking since -inf, its settle
    long over) on the BFV's phase for 4.0 kg at 51 Hz (the model's own, by predict): nine
    steps average, the tenth (ESTIMATE_FIRST_SAMPLES) gives 4.0 kg within 2 g (brentq's 1 g
    and the 1 g model grid). The update is sent only while tracking and only for an estimate
    made since the last search (fresh). Bugs: the constructor's begin(None) (a TypeError on
    the first step), an update sent while not tracking or a stale one sent (`and` for the
    second `or`)."""
    from feeder_model.control.load_estimator import ESTIMATE_FIRST_SAMPLES
    estimator = _estimator(bfv)
    phase = phase_at(bfv.with_parameters(parts_mass=4.0), 51.0)
    results = [estimator.step(0.01 * k, phase, 0.01, 51.0, 0.2, None)
               for k in range(1, ESTIMATE_FIRST_SAMPLES + 1)]
    assert results[:-1] == [None] * (ESTIMATE_FIRST_SAMPLES - 1)
    assert results[-1].params.parts_mass == pytest.approx(4.0, abs=2e-3)
    assert estimator.parts_mass == pytest.approx(4.0, abs=2e-3) and estimator.fresh
    assert estimator.take_update(1.0, tracking=False) is None
    estimator.fresh = False                  # a search since: nothing to send
    assert estimator.take_update(1.0, tracking=True) is None
    estimator.fresh = True
    assert estimator.take_update(1.0, tracking=True) == estimator.parts_mass


def test_a_phase_that_is_the_first_brackets_end_inverts_to_it(bfv):
    """The phase of the BFV at 51 Hz for 6.1 kg, the end of the first bracket (guess 5.1 kg
    + 1 kg): the residual there is exactly 0, a root on the bracket's end: 6.1 kg (within
    brentq's 1 g and the 1 g model grid). Bug: the bracket's sign test as a quotient
    ra / rb (a ZeroDivisionError on that root: the node's measurement callback raises)."""
    estimator = _estimator(bfv)
    assert estimator.parts_mass == 5.1
    phase = phase_at(bfv.with_parameters(parts_mass=6.1), 51.0)
    assert estimator.invert_phase(51.0, phase) == pytest.approx(6.1, abs=2e-3)


def test_the_lagged_frequency_after_minutes_and_its_history_bounded(bfv):
    """The ramp of test_controller_parts (0.5 Hz/s from 48 Hz, commands every 0.01 s, tau
    0.159 s) begun at t = 100 s: the frequency the measurement reflects is still that of
    t - (tau + 0.5 DEFAULT_PERIODS / f) (a linear ramp: exact to 1e-9 Hz), and the history
    holds only the commands of the last lag (lag / dt + 3 entries at most). Bugs: the history
    pruned by its frequencies instead of its times (past t = f the lag is lost; before it the
    history grows without end)."""
    from feeder_model.sensing.lockin import DEFAULT_PERIODS
    estimator = _estimator(bfv)
    tau = 0.159
    for k in range(200):
        t = 100.0 + 0.01 * k
        f = 48.0 + 0.5 * (t - 100.0)
        lagged = estimator.lagged_frequency(t, f, tau)
        lag = tau + 0.5 * DEFAULT_PERIODS / f
        assert len(estimator._history) <= lag / 0.01 + 3
    assert lagged == pytest.approx(48.0 + 0.5 * (t - 100.0 - lag), abs=1e-9)
    estimator.begin(0.0)
    for k in range(200):
        estimator.lagged_frequency(0.01 * k, 48.0, tau)
    assert len(estimator._history) <= (tau + 0.5 * DEFAULT_PERIODS / 48.0) / 0.01 + 3


# ------------------------------------------------------------------ inputs (m5a)
def test_a_held_feeder_s_clock_is_kept_and_never_moved_back():
    """hold() (track control holding the feeder): a first hold at 1 s sets the clock, 2 s
    moves it on, a late 1.5 s does not move it back, and the next measurement at 2.5 s is
    0.5 s after it (not a restart). Bugs: a first hold ignored (`and` for `or`: the clock
    stays unknown, the next measurement a first one with dt 0), the clock moved back (the
    next measurement's dt too long)."""
    from feeder_model.control.inputs import MeasurementInput
    inputs = MeasurementInput(ControllerSettings())
    inputs.hold(1.0)
    assert inputs.last_s == 1.0
    inputs.hold(2.0)
    inputs.hold(1.5)
    assert inputs.last_s == 2.0
    assert inputs.accept(2.5, 1.0, 0.0) == (0.5, None)


# ------------------------------------------------------------------ states and texts (m5a)
# Written for the survivors of the fifth session's sample of control/states (seed 51): the
# diagnostics' lines are what an operator reads; each is checked whole, by hand.
def test_the_search_and_found_lines_name_both_ends_and_both_sweeps():
    """The search line gives the band's two ends and the force, a restart's reason only when
    there is one; the found line the resonance, the up and the down peaks and the operating
    point. Bugs: the band's top printed twice, a ': restarting; ' prefix with no reason,
    the down peak printed as the up one."""
    from feeder_model.control.states import found_text, searching_text
    assert searching_text((49.434, 54.636), 20.0, "") == (
        "searching the resonance 49.43-54.64 Hz at 20 N")
    assert searching_text((49.434, 54.636), 20.0, "the clock went back") == (
        "the clock went back: restarting; searching the resonance 49.43-54.64 Hz at 20 N")
    assert found_text(52.0312, [52.3, 51.7], 50.99) == (
        "resonance found at 52.031 Hz (sweeps up 52.300, down 51.700); soft start to "
        "50.990 Hz")


def test_the_band_line_names_the_band_and_is_empty_inside_it():
    """An operating point of 44.1 Hz held at the band's bottom 45 Hz: the line gives the
    wanted point, the band 45-56 Hz and the held point; inside the band ''. Bug: the band's
    top read from a third entry (an IndexError in the status)."""
    from feeder_model.control.states import band_text
    assert band_text(50.0, (45.0, 56.0), 50.0) == ""
    assert band_text(44.1, (45.0, 56.0), 45.0) == (
        "operating point 44.100 Hz outside frequency_band 45-56 Hz: held at 45 Hz")


def test_the_quality_line_is_for_a_noise_above_the_limit_in_per_cent():
    """A relative noise of 0.7 (sigma 0.35 m/s^2) over max_relative_noise 0.05: '70 %' of the
    amplitude and the limit '5 %'; a noise exactly at the limit, or not known, is no warning
    (the setting: 'above which measurement quality is a WARN'). Bugs: the limit itself a
    warning (`>=`), the percentage as 100 / relative (143 %) or 101 x (71 %)."""
    from types import SimpleNamespace
    from feeder_model.control.states import quality_text
    noise = SimpleNamespace(relative=lambda: 0.7, sigma=0.35)
    assert quality_text(noise, 0.05) == (
        "measurement quality: noise 0.35 m/s^2 is 70 % of the amplitude (max_relative_noise "
        "5 %); frequency and load estimate held")
    assert quality_text(SimpleNamespace(relative=lambda: 0.05, sigma=0.5), 0.05) == ""
    assert quality_text(SimpleNamespace(relative=lambda: None, sigma=None), 0.05) == ""


def test_the_status_joins_the_warnings_and_gives_the_resonance_found(bfv):
    """A controller tracking with a band warning and two measurements missing: WARN, the
    state's line, the band's and 'measurements missing: 2 not finite (NaN: missing)' joined
    by '; '; the values carry resonance_found_hz to 4 decimals. Bugs: another separator, the
    missing count's lead garbled, the resonance's key misspelt (a dashboard reads nothing)."""
    from feeder_model.control.controller import Controller
    from feeder_model.control.states import State
    from feeder_model.core.status import Level
    ctl = Controller(bfv)
    ctl.state, ctl.message = State.TRACKING, "tracking 10 m/s^2"
    ctl.band_warning = "operating point 44.100 Hz outside frequency_band 45-56 Hz: held at 45 Hz"
    ctl.input.nonfinite = 2
    ctl.resonance_found_hz = 52.03125
    status = ctl.status()
    assert status.level is Level.WARN
    assert status.message == ("tracking 10 m/s^2; operating point 44.100 Hz outside "
                              "frequency_band 45-56 Hz: held at 45 Hz; measurements missing: "
                              "2 not finite (NaN: missing)")
    assert dict(status.values)["resonance_found_hz"] == "52.0312"


def test_an_unknown_controller_setting_names_the_node_s_section():
    """A misspelt key in a params file: the one line names the section it belongs to,
    feeder_controller_node, the key and the closest setting. Bug: the error naming another
    section (the user looks for the key under the wrong node)."""
    with pytest.raises(FeederConfigError) as info:
        ControllerSettings.from_mapping({"max_forse": 1.0})
    assert str(info.value) == ("feeder_controller_node: max_forse: unknown setting (did you "
                               "mean 'max_force'?)")


# ------------------------------------------------------------------ the state machine (m5a)
# Written for the survivors of the fifth session's sample of control/controller (seed 51).
def _controller(bfv, **settings):
    from feeder_model.control.controller import Controller
    return Controller(bfv, ControllerSettings(**settings))


def _quasi_static_search(ctl, bfv):
    """Feed the model's steady bowl acceleration at search_force at each command's frequency
    every 0.01 s until the search ends (a feeder without lag); the time (s)."""
    from feeder_model.control.states import State
    force = ctl.settings.search_force
    t, command = 0.0, ctl.on_measurement(0.0, 0.0, 0.0)
    frequency = command.frequency_hz
    while ctl.state is State.SEARCHING and t < 60.0:
        t += 0.01
        a = bfv.predict(frequency, force).accelerations["bowl_vertical"]
        command = ctl.on_measurement(t, a, 0.0)
        frequency = command.frequency_hz if command else frequency
    return t


def test_a_band_without_a_mode_says_the_drive_is_off(bfv):
    """Band 40-48 Hz (no BFV mode in it): no-resonance, and the line ends in '; drive off'
    after the modes, each to 0.01 Hz. Bug: the drive's state missing from the operator's
    line (the reason alone does not say the feeder stands still)."""
    ctl = _controller(bfv, frequency_band=(40.0, 48.0))
    ctl.on_measurement(0.0, 0.05, 0.0)
    modes = ", ".join(f"{float(f):.2f}" for f in bfv.natural_frequencies)
    assert ctl.status().message == ("no natural frequency of the model in frequency_band "
                                    f"40-48 Hz (modes {modes} Hz); drive off")
    assert ctl.force_n == 0.0


def test_a_search_forgets_the_estimates_made_before_it(bfv):
    """An estimate of before (fresh, 4.0 kg against 5.1 sent) and a new search: nothing is
    sent until the tracking after it makes an estimate of its own (only estimates since the
    last search are sent). Bug: a search that leaves the old estimate fresh (sent once the new
    tracking starts, from before the restart)."""
    ctl = _controller(bfv, estimate_load=True)
    ctl.estimator.parts_mass, ctl.estimator.fresh = 4.0, True
    ctl.on_measurement(0.0, 0.05, 0.0)
    assert ctl.state.value == "searching"
    assert ctl.estimator.fresh is False


def test_an_implausible_search_is_searched_again_as_search_two(bfv):
    """Band 51-53 Hz, a feeder that does not move (1 m/s^2 at every frequency, far below the
    model's amplitude at 20 N): the first search is implausible and the next one is announced
    as search 2, with the reason. Bug: the count of the search under way off by two
    ('search 0')."""
    ctl = _controller(bfv, frequency_band=(51.0, 53.0))
    t = 0.0
    ctl.on_measurement(t, 1.0, 0.0)
    while ctl.search.failures == 0 and t < 30.0:
        t += 0.25
        ctl.on_measurement(t, 1.0, 0.0)
    message = ctl.status().message
    assert ctl.state.value == "searching" and ctl.search.failures == 1
    assert "(again: peak amplitude 1 m/s^2 where the model gives " in message
    assert message.endswith("; search 2)")


def test_the_operating_point_is_the_resonance_found_less_the_offset(bfv):
    """A quasi-static search of the BFV (default band, resonance_offset 0.02): the soft start
    goes to f_res (1 - 0.02), inside the band, with no band warning. Bug: the offset's
    factor 2 - offset (an operating point 96 % above the resonance, held at the band's top)."""
    ctl = _controller(bfv)
    _quasi_static_search(ctl, bfv)
    assert ctl.state.value == "starting"
    assert ctl.operating_hz == pytest.approx(ctl.resonance_found_hz * 0.98, rel=1e-12)
    assert ctl.band_warning == ""


def _tracking(bfv, **settings):
    """A controller resumed at 51 Hz without a soft start (tracking from the first
    measurement)."""
    ctl = _controller(bfv, soft_start_s=0.0, **settings)
    ctl.operating_hz = 51.0
    assert ctl.resume(0.0, 0.0)
    return ctl


def test_a_force_held_at_its_limit_for_limit_hold_s_is_force_limited(bfv):
    """max_force 5 N, 1 m/s^2 measured for a target of 10 (the loop wants far more): the
    first measurement ends the (zero) soft start, the loop is at the limit from the next,
    0.1 s; until limit_hold_s (1 s) after that tracking, from 1.1 s on force-limited, WARN,
    holding 5 N. Bug: the state set to nothing (None) instead of force-limited (a crash in
    the status)."""
    from feeder_model.control.states import State
    from feeder_model.core.status import Level
    ctl = _tracking(bfv, max_force=5.0, search_force=5.0, frequency_bandwidth=1e-9)
    phase = ctl.target_phase_deg()
    for k in range(0, 11):
        ctl.on_measurement(0.1 * k, 1.0, phase)
    assert ctl.state is State.TRACKING and ctl.force_n == 5.0
    ctl.on_measurement(1.1, 1.0, phase)
    status = ctl.status()
    assert ctl.state is State.FORCE_LIMITED and status.level is Level.WARN
    assert status.message == ("force-limited: 10 m/s^2 needs more than max_force 5 N at "
                              "51.00 Hz; holding 5.0 N (1.00 m/s^2)")


def test_the_controller_takes_the_model_of_its_load_estimate(bfv):
    """Tracking at 51 Hz (estimate_load, the frequency loop held) fed the BFV's phase for
    4.0 kg: once the first estimate is made (after ESTIMATE_SETTLE_S and
    ESTIMATE_FIRST_SAMPLES), the controller's model is the model for it (its parts mass the
    estimate on the estimator's 1 g grid, 4.0 kg within 2 g), so that its feed-forward and
    target phase follow the load. Bug: the estimate's model dropped (the controller keeps
    the 5.1 kg model)."""
    ctl = _tracking(bfv, estimate_load=True, frequency_bandwidth=1e-9)
    phase = ctl.phase_at(51.0, bfv.with_parameters(parts_mass=4.0))
    for k in range(0, 160):
        ctl.on_measurement(0.01 * k, 10.0, phase)
    assert ctl.parts_mass_estimate == pytest.approx(4.0, abs=2e-3)
    assert ctl.model.params.parts_mass == round(ctl.parts_mass_estimate, 3)


@pytest.mark.parametrize("mass", [10.0, 12.0, 20.0, 150.0])
def test_a_load_far_from_the_last_estimate_is_still_found(bfv, mass):
    """The BFV's phase at 51 Hz for 10 to 150 kg of parts (its own predict), the last
    estimate 5.1 kg: inverted to that mass within 2 g (brentq's 1 g and the 1 g model grid),
    as the docstring says (None only when no parts mass in [0, 10 x bowl mass] gives the
    phase). Bug (found reading the survivor `abs(ra - rb) < 91`, fixed): beyond +-4 kg the
    only bracket left was the whole range [0, 240 kg], across which the phase changes by
    109 deg, which the 90 deg wrap guard refused: a refilled bowl's load was held at the
    old estimate, 'no parts mass gives the phase'."""
    estimator = _estimator(bfv)
    assert estimator.parts_mass == 5.1
    phase = phase_at(bfv.with_parameters(parts_mass=mass), 51.0)
    assert estimator.invert_phase(51.0, phase) == pytest.approx(mass, abs=2e-3)


def test_the_brackets_cover_the_range_nearest_first():
    """From 5.1 kg in [0, 20 kg]: +-1 kg, +-4 kg, then 4 kg steps out to both ends, each end
    reached and no bracket beyond them. Bugs: a gap between brackets (a load there never
    found), a bracket past 0 kg or the top (a refused parts mass)."""
    from feeder_model.control.load_estimator import brackets
    got = list(brackets(5.1, 20.0))
    expected = [(4.1, 6.1), (1.1, 9.1), (9.1, 13.1), (0.0, 1.1), (13.1, 17.1), (17.1, 20.0)]
    assert len(got) == len(expected)
    for (a, b), (ea, eb) in zip(got, expected):
        assert (a, b) == (pytest.approx(ea, abs=1e-12), pytest.approx(eb, abs=1e-12))


def test_a_phase_that_does_not_move_with_the_load_makes_the_error_infinite():
    """A model whose phase does not depend on the parts mass (every parts mass the same
    model, its displacement -1e-6 j m/N at any frequency: the phase 90 deg): the phase
    changes by 0 deg/kg, so a load estimate is infinitely uncertain (inf: held, never sent),
    not a division by zero. Bug: the zero-slope test against another number (`== 1.0`: a
    ZeroDivisionError in the node's callback)."""
    from types import SimpleNamespace
    from feeder_model.control.load_estimator import LoadEstimator
    model = SimpleNamespace(params=SimpleNamespace(parts_mass=1.0, bowl_mass=10.0))
    model.with_parameters = lambda parts_mass: model
    model.predict = lambda f, force: SimpleNamespace(response=np.array([0.0, 0.0, -1e-6j]))
    assert phase_at(model, 50.0) == pytest.approx(90.0, abs=1e-12)
    estimator = LoadEstimator(ControllerSettings(estimate_load=True), model)
    estimator.freq_avg = 50.0
    assert estimator.estimate_error(1.0, 0.01) == math.inf
