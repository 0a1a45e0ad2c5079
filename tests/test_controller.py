"""The reference controller (feeder_model.control.controller) in closed loop with the virtual feeder
(feeder_model.control.virtual_feeder), in a plain Python loop, no ROS: the acceptance numbers of
issue 12 on the BFV (config/bfv.yaml) with its parts load draining from 5.1 kg to 1.0 kg at
0.05 kg/s, target 10 m/s^2, band 45-56 Hz, max_force 400 N, sensor noise 0.1 m/s^2.

The reference for the frequency is f_res(t) = the model's mode-3 natural frequency for the
ground-truth parts mass at time t, times (1 - offset); for the load, the ground truth."""

import math

import numpy as np
import pytest

from feeder_model.control.closed_loop import resonance_of_load, run_closed_loop
from feeder_model.control.controller import Controller, ControllerSettings, State
from feeder_model.core.errors import FeederConfigError
from feeder_model.service import Level
from feeder_model.control.virtual_feeder import SimSettings

OFFSET = 0.02  # the resonance_offset, independent of the loop's settings
SETTLE_S = 1.0  # after the soft start: one second for the amplitude loop to take over


def run_loop(model, duration_s=90.0, settings=None, sim=None):
    return run_closed_loop(model, duration_s, sim, settings)


@pytest.fixture(scope="module")
def loop(bfv):
    return run_loop(bfv)


def f_res(model, parts_mass):
    return resonance_of_load(model, parts_mass)


def after_start(run):
    tracking = np.flatnonzero(run["state"] == "tracking")
    return run["t"] >= run["t"][tracking[0]] + SETTLE_S


def test_search_finds_the_resonance(loop, bfv):
    """Within 0.3 Hz of mode 3 for the parts mass at the end of the search. Bugs: the peak
    of one sweep only (late by the mode's time constant x sweep rate), the wrong mode."""
    run, ctl = loop
    end = np.flatnonzero(run["state"] == "searching")[-1]
    truth = f_res(bfv, run["parts_mass"][end:end + 1])[0]
    assert abs(ctl.resonance_found_hz - truth) < 0.3


def test_amplitude_held_within_3_percent(loop):
    """Bowl amplitude within +-3 % of 10 m/s^2 from the soft start's end (+1 s) to the end:
    the true amplitude, and the measured one averaged over 0.5 s (one noisy sample has
    sigma 1 %). Bugs: no integral action (the feed-forward's model differs from the feeder),
    a gain in the wrong units, windup during the start."""
    run, _ = loop
    keep = after_start(run)
    assert keep.sum() > 5000                       # > 50 s of tracking
    assert np.all(np.abs(run["true"][keep] / 10.0 - 1.0) < 0.03)
    smooth = np.convolve(run["measured"], np.ones(50) / 50, mode="valid")[keep[49:]]
    assert np.all(np.abs(smooth / 10.0 - 1.0) < 0.03)


def test_frequency_follows_the_moving_resonance(loop, bfv):
    """Drive within 0.1 % of f_res(t) (1 - offset). Mode 3 moves 0.3 % over the drain, so a
    controller that holds the frequency found by the search fails this."""
    run, _ = loop
    keep = after_start(run)
    target = f_res(bfv, run["parts_mass"][keep]) * (1.0 - OFFSET)
    error = run["frequency"][keep] / target - 1.0
    assert np.max(np.abs(error)) < 1e-3
    assert target.max() / target.min() - 1.0 > 2.5e-3   # the criterion discriminates
    held = run["frequency"][keep][0]
    assert np.max(np.abs(held / target - 1.0)) > 1e-3


def test_force_within_limit(loop):
    run, _ = loop
    assert run["force"].max() <= 400.0
    assert run["force"][after_start(run)].max() < 150.0   # ~ 10 / 0.11 m/s^2/N = 90 N


def test_load_estimate_follows_the_drain(loop):
    """Median error within 0.5 kg, worst 1 kg, from the soft start's end on. Bug: the
    estimate from the resonance frequency alone (0.04 Hz/kg, the search's 0.05 Hz error
    would be 1 kg), or a phase without the +180 deg."""
    run, _ = loop
    keep = after_start(run)
    err = np.abs(run["estimate"][keep] - run["parts_mass"][keep])
    assert np.median(err) < 0.5
    assert err.max() < 1.0
    assert run["parts_mass"][-1] == 1.0 and run["estimate"][-1] == pytest.approx(1.0, abs=0.5)


def test_predictions_for_the_estimate_match_the_measurement(loop, bfv):
    """What the prediction node predicts once the controller keeps its parts_mass in step:
    predict(f, F) for the estimated load within 5 % of the measured amplitude (0.5 s means).
    Without the estimate (parts_mass 5.1 kg for ever) it is off by ~15 % at the end."""
    run, _ = loop
    keep = np.flatnonzero(after_start(run))[::50]
    worst_est, worst_fixed = 0.0, 0.0
    for i in keep[1:]:
        measured = np.mean(run["measured"][i - 50:i])
        f, force = run["frequency"][i], run["force"][i]
        est = bfv.with_parameters(parts_mass=float(run["estimate"][i]))
        worst_est = max(worst_est, abs(est.predict(f, force).accelerations["bowl_vertical"]
                                       / measured - 1.0))
        worst_fixed = max(worst_fixed, abs(bfv.predict(f, force).accelerations["bowl_vertical"]
                                           / measured - 1.0))
    assert worst_est < 0.05
    assert worst_fixed > 0.05


def test_unreachable_target_is_force_limited_not_oscillating(bfv):
    """30 m/s^2 with max_force 200 N (the BFV gives ~0.11 m/s^2/N at the offset): the force
    sits at the limit, state force-limited (WARN), the amplitude steady (no limit cycle
    from a wound-up integrator), the frequency still at the offset point."""
    settings = ControllerSettings(target_bowl_acceleration=30.0, max_force=200.0,
                                  estimate_load=False)
    run, ctl = run_loop(bfv, 40.0, settings,
                        SimSettings(sensor_noise=0.1, initial_frequency=50.0, seed=2))
    assert ctl.state is State.FORCE_LIMITED
    assert ctl.status().level is Level.WARN and "force-limited" in ctl.status().message
    late = run["t"] > 30.0
    assert np.all(run["force"][late] == 200.0)
    assert np.std(run["true"][late]) / np.mean(run["true"][late]) < 0.005
    expected = bfv.predict(float(np.mean(run["frequency"][late])), 200.0)
    assert np.mean(run["true"][late]) == pytest.approx(
        expected.accelerations["bowl_vertical"], rel=0.01)
    f_op = bfv.natural_frequencies[2] * (1 - OFFSET)
    assert np.mean(run["frequency"][late]) == pytest.approx(f_op, rel=1e-3)


def test_lost_measurement_ramps_the_force_down(loop):
    """No measurement for loss_timeout_s: ERROR 'lost' and the force ramps to 0 over
    ramp_down_s, monotonically (bug: holding full force on a feeder nobody watches)."""
    _, ctl = loop
    s = ctl.settings
    force0 = ctl.force_n
    assert force0 > 50.0
    assert ctl.on_silence(0.5 * s.loss_timeout_s) is None
    forces = [ctl.on_silence(s.loss_timeout_s + k * 0.1).magnet_force_n for k in range(30)]
    assert ctl.state is State.LOST and ctl.status().level is Level.ERROR
    assert forces[0] == pytest.approx(force0)
    assert np.all(np.diff(forces) <= 0.0)
    assert forces[int(s.ramp_down_s / 0.1)] == 0.0 and forces[-1] == 0.0
    # the feeder comes back: a new search
    ctl.on_measurement(ctl._last_t + 10.0, 1.0, 0.0)
    assert ctl.state is State.SEARCHING


@pytest.mark.parametrize("settings, words", [
    ({"frequency_band": [56.0, 45.0]}, "frequency_band"),
    ({"frequency_band": 50.0}, "frequency_band"),
    ({"max_force": -1.0}, "max_force"),
    ({"search_force": 500.0}, "search_force"),
    ({"resonance_offset": 0.7}, "resonance_offset"),
    ({"target_acceleration": 10.0}, "unknown setting"),
    ({"estimate_load": 1}, "estimate_load"),
])
def test_bad_settings_are_named(settings, words):
    with pytest.raises(FeederConfigError, match=words):
        ControllerSettings.from_mapping(settings)


def test_frequency_tracking_does_not_need_the_load_estimate(bfv):
    """Without estimate_load the controller keeps the prediction node's 5.1 kg, and still
    follows the resonance within 0.1 %: at a fixed offset the phase phi* hardly depends on the
    load (147.130 deg at 5.1 kg, 147.140 deg at 1.0 kg for the displacement), so the phase
    loop tracks the real resonance, not the model's."""
    phi = [bfv.with_parameters(parts_mass=m).predict(
        bfv.with_parameters(parts_mass=m).natural_frequencies[2] * (1 - OFFSET), 1.0)
        for m in (5.1, 1.0)]
    assert abs(math.degrees(np.angle(phi[0].response[2]) - np.angle(phi[1].response[2]))) < 0.05
    settings = ControllerSettings(estimate_load=False)
    run, ctl = run_loop(bfv, 90.0, settings)
    keep = after_start(run)
    target = f_res(bfv, run["parts_mass"][keep]) * (1.0 - OFFSET)
    assert np.max(np.abs(run["frequency"][keep] / target - 1.0)) < 1e-3
    assert np.all(np.abs(run["true"][keep] / 10.0 - 1.0) < 0.03)
    assert ctl.parts_mass_estimate == 5.1 and ctl.take_parameter_update(100.0) is None


def test_search_band_narrowed_by_the_natural_frequencies(bfv):
    """The band narrows to search_margin around the modes inside it: the model's (52.03 Hz)
    or, when the prediction node's topic gave them, those."""
    ctl = Controller(bfv, ControllerSettings())
    ctl.on_measurement(0.0, 0.0, 0.0)
    f3 = bfv.natural_frequencies[2]
    assert ctl.search_band == pytest.approx((f3 * 0.95, f3 * 1.05))
    ctl = Controller(bfv, ControllerSettings())
    ctl.natural_frequencies = [8.0, 14.0, 55.0]
    ctl.on_measurement(0.0, 0.0, 0.0)
    assert ctl.search_band == pytest.approx((55.0 * 0.95, 56.0))
    ctl = Controller(bfv, ControllerSettings(frequency_band=(20.0, 40.0)))
    ctl.on_measurement(0.0, 0.0, 0.0)
    assert ctl.search_band == (20.0, 40.0)   # no mode in the band: all of it
