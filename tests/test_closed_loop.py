"""The plain-Python loop of the virtual feeder and the controller (feeder_model.control.
closed_loop) over short runs: one row per measurement at the feeder's 100 Hz, the columns
against the acceptance case's numbers by hand (the load draining at 0.05 kg/s from 5.1 kg, the
search at 20 N inside 45-56 Hz, the drive before the first command), carrying on with a given
feeder and controller, and the mode-3 frequency of a load. The closed-loop acceptance itself is
tests/test_controller.py (90 s runs); these take about a second."""

import math

import numpy as np
import pytest

from feeder_model.control.closed_loop import (ACCEPTANCE_CONTROLLER, ACCEPTANCE_SIM,
                                              resonance_of_load, run_closed_loop)
from feeder_model.control.controller import Controller
from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder


def test_one_row_a_measurement_with_the_acceptance_case_by_hand(bfv):
    """1 s of the acceptance case: 100 rows at t = 0.01 k s; the ground-truth load is
    5.1 - 0.05 t kg (drained within each tick); the first tick runs before any command, at the
    sim's initial 50 Hz and 0 N (the bowl at rest: a true amplitude of exactly 0); from the
    second the drive is the search's: 20 N at the search band's lower end inside 45-56 Hz;
    the estimate is still the model's 5.1 kg; the measured amplitude is the true one plus
    the 0.1 m/s^2 sensor noise. on_tick sees every measurement once, in order. Bugs caught: the loop one tick short or long, the command not
    applied (or applied as frequency <-> force), columns swapped, the default sim or
    controller not the acceptance case, on_tick skipped or given another measurement."""
    seen = []
    run, ctl = run_closed_loop(bfv, 1.0, on_tick=lambda m, c: seen.append((m.time_s, c)))
    assert isinstance(ctl, Controller) and ctl.settings == ACCEPTANCE_CONTROLLER
    k = np.arange(1, 101)
    assert run["t"] == pytest.approx(0.01 * k, abs=1e-9)
    assert [t for t, _ in seen] == pytest.approx(list(0.01 * k), abs=1e-9)
    assert all(c is ctl for _, c in seen)
    assert bfv.params.parts_mass == 5.1
    assert run["parts_mass"] == pytest.approx(5.1 - 0.05 * run["t"], abs=1e-12)
    assert (run["frequency"][0], run["force"][0]) == (50.0, 0.0)
    lo = ctl.search_band[0]
    assert 45.0 <= lo < 56.0 and lo != 50.0
    assert np.all(run["force"][1:] == 20.0)
    assert np.all(run["frequency"][1:] == lo)   # the sweep starts after 1 s of settling
    assert np.all(run["estimate"] == 5.1)
    noise = run["measured"] - run["true"]
    assert np.all(noise != 0.0) and np.max(np.abs(noise)) < 0.5   # 5 sigma of 0.1 m/s^2
    assert run["true"][0] == 0.0 and np.all(run["true"][1:] > 0.0)   # drive off in tick 1
    assert set(run["state"]) == {"searching"}
    assert set(run) == {"t", "measured", "true", "frequency", "force", "parts_mass",
                        "estimate", "state"}


def test_the_defaults_are_the_acceptance_case():
    """The issue's acceptance numbers (drain 5.1 -> 1.0 kg at 0.05 kg/s, noise 0.1 m/s^2,
    target 10 m/s^2 in 45-56 Hz at up to 400 N, 20 N search, 2 % below the resonance, 3 s soft
    start, load estimated), run for 90 s: the 82 s of the drain (4.1 kg at 0.05 kg/s) after
    the search. Bugs caught: another default duration, a default controller other than the
    acceptance case's (the plain ControllerSettings() estimates no load)."""
    import inspect
    assert inspect.signature(run_closed_loop).parameters["duration_s"].default == 90.0
    assert (5.1 - 1.0) / 0.05 == pytest.approx(82.0)
    assert (ACCEPTANCE_SIM.sensor_noise, ACCEPTANCE_SIM.parts_mass_rate,
            ACCEPTANCE_SIM.parts_mass_min) == (0.1, 0.05, 1.0)
    c = ACCEPTANCE_CONTROLLER
    assert (c.target_bowl_acceleration, c.frequency_band, c.max_force, c.search_force,
            c.resonance_offset, c.soft_start_s, c.estimate_load) == \
        (10.0, (45.0, 56.0), 400.0, 20.0, 0.02, 3.0, True)


def test_carrying_on_with_a_given_feeder_and_controller(bfv):
    """A feeder already at 0.2 s and its controller: the loop runs from the next tick to the
    duration (0.21 .. 0.30 s, 10 rows), with the given objects (no drain in their settings:
    5.1 kg throughout), and the controller it returns is the one given. Bugs caught: new
    objects made although some were given, the duration measured from the feeder's time."""
    feeder = VirtualFeeder(bfv, SimSettings(seed=1))
    ctl = Controller(bfv, ACCEPTANCE_CONTROLLER)
    for _ in range(20):
        m = feeder.tick()
        ctl.on_measurement(m.time_s, m.vertical, m.vertical_phase_deg)
    run, out = run_closed_loop(bfv, 0.3, ctl=ctl, feeder=feeder)
    assert out is ctl
    assert run["t"] == pytest.approx(0.2 + 0.01 * np.arange(1, 11), abs=1e-9)
    assert np.all(run["parts_mass"] == 5.1)
    assert np.all(run["measured"] == run["true"])   # sensor_noise 0 in these settings
    assert feeder.time_s == pytest.approx(0.3, abs=1e-9)


def test_resonance_of_a_load_is_the_mode_3_frequency_of_that_load(bfv):
    """The model's own parts mass gives its mode 3 (the Table 4 natural frequency of
    tests/test_model_paper.py); masses equal to 0.1 g share one model; a lighter load raises
    the frequency (less mass on the same springs); the shape of the input is kept. Bugs
    caught: another mode, the rounding finer than 0.1 g (5.10004 kg a model of its own), the
    cache keyed on the unrounded mass, the output flattened."""
    out = resonance_of_load(bfv, [[5.1, 5.10004], [3.0, 5.1]])
    assert out.shape == (2, 2)
    assert out[0, 0] == bfv.natural_frequencies[2]
    assert out[0, 1] == out[0, 0] and out[1, 1] == out[0, 0]
    lighter = bfv.with_parameters(parts_mass=3.0).natural_frequencies[2]
    assert out[1, 0] == lighter and lighter > out[0, 0]
    assert math.isfinite(lighter)
