"""Issue 18, the node half without DDS: the live supply stepper of the virtual feeder, the
controller's voltage drive and its limits (gap, current, voltage), on the BFV preset's coils.

References: the harmonic-balance steady state (FeederModel.supply_steady_state, an
independent solver of the same coupled equations), the linear model's predict, the
first-contact time of the whole run from rest (electromagnet.transient.run_from_rest, tested
against solve_ivp in tests/test_electromagnet.py), and a bisection on the steady state's
least gap.
"""

import math

import numpy as np
import pytest

import feeder_model
from feeder_model.control.closed_loop import run_closed_loop
from feeder_model.control.controller import Command, ControllerSettings
from feeder_model.control.virtual_feeder import SimSettings
from feeder_model.control.virtual_supply import VirtualSupplyFeeder, period_rms
from feeder_model.control.voltage_drive import SupplyModelCheck, VoltageController
from feeder_model.core.errors import DriveCommandError, FeederConfigError
from feeder_model.core.status import Level


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def run_supply(model, voltage, frequency, seconds, **settings):
    feeder = VirtualSupplyFeeder(model, SimSettings(drive_input="voltage", waveform="half_wave",
                                                    initial_frequency=frequency, **settings))
    feeder.command_voltage(voltage)
    gaps = []
    for _ in range(int(round(seconds * 100))):
        meas = feeder.tick()
        gaps.append(float(np.min(feeder.last_signals.air_gap)))
    return feeder, meas, np.array(gaps)


@pytest.mark.parametrize("firing_angle_deg", [0.0, 60.0])
def test_live_stepper_is_the_harmonic_balance_steady_state(bfv, firing_angle_deg):
    """At 150 V, 51.3 Hz (near the mode: slowest to settle), after 3 s: the sim's RMS coil
    current over the last period within 0.1 % of supply_steady_state's current_rms_a, its
    least gap within 0.1 % of the travel of min_air_gap_m, and the lock-in's vertical
    amplitude within 0.5 % of predict at the steady state's equivalent_magnet_force_n. With
    a diode and a thyristor (60 deg). Bugs: the firing instant missed inside a step (a
    thyristor current ~5 % high), the RMS over a whole number of samples (~1 %), the force
    taken as i^2 at the rest gap (the moving gap ignored), the lock-in referenced to the
    wrong phase."""
    feeder, meas, _ = run_supply(bfv, 150.0, 51.3, 3.0, firing_angle_deg=firing_angle_deg)
    steady = bfv.supply_steady_state(51.3, 150.0, firing_angle_deg=firing_angle_deg)
    assert feeder.coil_current_rms_a == pytest.approx(steady.current_rms_a, rel=1e-3)
    travel = bfv.params.air_gap - steady.min_air_gap_m
    assert abs(feeder.least_gap_m - steady.min_air_gap_m) < 1e-3 * travel
    predicted = bfv.predict(51.3, steady.equivalent_magnet_force_n).acceleration[3]
    assert meas.vertical == pytest.approx(predicted, rel=5e-3)
    assert feeder.strikes == 0 and feeder.status().level is Level.OK


def test_period_rms_of_a_sine_is_amplitude_over_root_two():
    """A 1 A sine at 51.3 Hz sampled at 5 kHz (97.5 samples a period): RMS 1/sqrt(2) within
    1e-4 from any end phase. Bug: a whole number of samples (a 0.5 % error here)."""
    t = np.arange(400) / 5000.0
    phase = 2 * math.pi * 51.3 * t + 0.3
    assert period_rms(t, phase, np.cos(phase)) == pytest.approx(1 / math.sqrt(2), rel=1e-4)


def test_armature_strikes_are_inelastic_and_counted(bfv):
    """At 2.2 x the mains voltage (715 V, 51 Hz) the armature strikes: the first contact at
    the time the whole run from rest reports (within 1e-4 s), the gap never below gap_stop,
    several strikes counted, an ERROR "armature strikes" status. Bugs: the gap integrated
    through the stop (negative gaps), a contact counted every step, no status."""
    from feeder_model.dynamics.waveforms import drive_program
    from feeder_model.electromagnet.transient import run_from_rest
    feeder, _, gaps = run_supply(bfv, 715.0, 51.0, 1.0)
    # the sim reaches a command linearly over a tick (10 ms): the reference's soft start
    reference = run_from_rest(bfv, 0.5, 5000.0, drive_program("sine", 51.0, 715.0, 0.01),
                              "half_wave", 0.0).first_contact_s
    assert reference is not None
    assert feeder.first_contact_s == pytest.approx(reference, abs=1e-4)
    assert gaps.min() >= bfv.params.gap_stop_m - 1e-12 * bfv.params.air_gap   # rounding
    assert 5 <= feeder.strikes <= 60   # at most one a period (51 in 1 s)
    status = feeder.status()
    assert status.level is Level.ERROR and "armature strikes its stop" in status.message


def test_bad_voltage_commands_refused_last_kept(bfv):
    """Negative, NaN and a force command: one DriveCommandError line naming the value; the
    voltage in force stays. Bug: NaN accepted (NaN for ever)."""
    feeder = VirtualSupplyFeeder(bfv, SimSettings(drive_input="voltage", waveform="half_wave"))
    feeder.command_voltage(120.0)
    for bad, words in ((-1.0, "supply_voltage=-1.0: must be in"),
                       (math.nan, "supply_voltage=nan: must be finite")):
        with pytest.raises(DriveCommandError, match=words):
            feeder.command_voltage(bad)
    with pytest.raises(DriveCommandError, match="send drive/voltage"):
        feeder.command_force(100.0)
    assert feeder.voltage_command_v == 120.0


@pytest.mark.parametrize("settings, words", [
    ({"drive_input": "voltage"}, "waveform='sine': unknown supply"),
    ({"drive_input": "volts"}, "drive_input='volts': must be force or voltage"),
    ({"drive_input": "voltage", "waveform": "half_wave", "firing_angle_deg": 180.0},
     "firing_angle_deg=180.0: must be in [0, 180)"),
])
def test_bad_sim_supply_settings(settings, words):
    """One line naming the key (bug: the sim starts on a sine 'supply')."""
    with pytest.raises(FeederConfigError, match=words.replace("[", r"\[").replace("(", r"\(")
                       .replace(")", r"\)")):
        SimSettings.from_mapping(settings)


@pytest.mark.parametrize("settings, words", [
    ({"max_voltag": 300.0}, "did you mean 'max_voltage'"),
    ({"output": "volts"}, "output='volts': must be one of force, voltage"),
    ({"max_current": -1.0}, "max_current=-1.0: must be >= 0"),
    ({"hammering_margin": 0.1}, "hammering_margin=0.1: must be in"),
    ({"max_voltage": -5.0}, "max_voltage=-5.0: must be in"),
    ({"firing_angle_deg": 200.0}, "firing_angle_deg=200.0: must be in"),
])
def test_bad_controller_voltage_keys(settings, words):
    """The voltage keys validated as the controller's others: unknown keys with did-you-mean,
    one line with the value and the reason (bug: a typo'd max_voltage ignored: no limit)."""
    with pytest.raises(FeederConfigError, match=words.replace("(", r"\(")):
        ControllerSettings.from_mapping(settings)


def test_voltage_for_a_force_is_the_steady_state_inverse(bfv):
    """The controller asks for 92 N equivalent at 51 Hz: the voltage it commands gives
    92 N +- 1 % as supply_steady_state's equivalent_magnet_force_n (the U^2 law from a
    cached point up to 10 % away in voltage). Bug: F proportional to U."""
    ctl = VoltageController(bfv, ControllerSettings(output="voltage"))
    ctl.voltage_v = 160.0   # the point cached near (but not at) the answer
    command = ctl._to_voltage(Command(51.0, 92.0))
    steady = bfv.supply_steady_state(51.0, command.supply_voltage_v)
    assert steady.equivalent_magnet_force_n == pytest.approx(92.0, rel=0.01)


def test_gap_limit_is_the_largest_safe_voltage(bfv):
    """The gap limit at 51 Hz, threshold 0.15 mm (10 % of the 1.5 mm gap): the steady least
    gap at the limit is the threshold within 0.2 % of the allowed travel, and at 1 % more
    voltage it is below it (a bisection on supply_steady_state's min_air_gap_m brackets the
    same voltage within 0.5 %). Bugs: the U^2 estimate from a low voltage used as the limit
    (0.6 % high here: the closure grows faster near the stop), a secant that stops on the
    unsafe side, the limit of the force instead of the gap."""
    check = SupplyModelCheck()
    threshold = 0.15e-3
    voltage, exact = check.gap_voltage(bfv, 51.0, threshold, 400.0)
    assert exact
    allowed = bfv.params.air_gap - threshold
    least = bfv.supply_steady_state(51.0, voltage).min_air_gap_m
    assert threshold <= least <= threshold + 2e-3 * allowed
    assert bfv.supply_steady_state(51.0, 1.01 * voltage).min_air_gap_m < threshold
    lo, hi = 300.0, 600.0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if bfv.supply_steady_state(51.0, mid).min_air_gap_m >= threshold \
            else (lo, mid)
    assert voltage == pytest.approx(lo, rel=5e-3)


#: A short run: search 3 % around the mode at 2 Hz/s, soft start 2 s, limits held 0.5 s.
FAST = dict(output="voltage", estimate_load=False, search_rate=2.0, search_margin=0.03,
            search_settle_s=0.5, soft_start_s=2.0, limit_hold_s=0.5)
SIM = SimSettings(drive_input="voltage", waveform="half_wave", sensor_noise=0.1, seed=3)


def closed_loop(model, seconds, **settings):
    feeder = VirtualSupplyFeeder(model, SIM)
    rows = []

    def on_tick(meas, ctl):
        rows.append((meas.time_s, ctl.voltage_v, feeder.coil_current_rms_a,
                     feeder.least_gap_m))
    _, ctl = run_closed_loop(model, seconds, SIM, ControllerSettings(**FAST, **settings),
                             feeder=feeder, on_tick=on_tick)
    return ctl, feeder, np.array(rows)


def test_hammering_target_ends_gap_limited(bfv):
    """80 m/s^2 (the BFV would need ~500 V and strike) with max_voltage 600 V, max_force
    1500 N: WARN gap-limited with the values in the text, no strike in the sim, every
    command <= 600 V, and over the last 2 s the sim's least gap outside the 0.15 mm margin
    (default 10 % of air_gap). Bugs: the cap ignored (a strike), the limit computed at the
    frequency on the soft start's way (the gap passed dynamically: 0.143 mm), the limit
    reported as force-limited."""
    ctl, feeder, rows = closed_loop(bfv, 10.0, target_bowl_acceleration=80.0,
                                    max_voltage=600.0, max_force=1500.0)
    status = ctl.status()
    assert status.level is Level.WARN and status.message.startswith("gap-limited: 80 m/s^2")
    assert dict(status.values)["state"] == "gap-limited"
    assert feeder.strikes == 0
    assert rows[:, 1].max() <= 600.0
    late = rows[:, 0] >= 8.0
    print(f"gap-limited at {rows[-1, 1]:.1f} V, least gap {1e3 * rows[late, 3].min():.4f} mm")
    assert rows[late, 3].min() >= 0.15e-3
    assert rows[late, 1].max() < 500.0


def test_low_max_current_ends_current_limited(bfv):
    """max_current 0.25 A RMS where 10 m/s^2 needs ~0.32 A: WARN current-limited, and the
    sim's RMS coil current over the last 2 s <= 0.25 A + 0.5 % (the measured ratio I/U taken
    at the voltage in force; the coil's 0.1 s delay makes it read low while rising, which
    the model's ratio covers). Bugs: the limit on the peak current, on the current of both
    coils, or from a stale measurement (an overshoot)."""
    ctl, feeder, rows = closed_loop(bfv, 10.0, max_current=0.25)
    status = ctl.status()
    assert status.level is Level.WARN and status.message.startswith("current-limited")
    late = rows[:, 0] >= 8.0
    print(f"current-limited at {rows[-1, 1]:.1f} V: {rows[late, 2].max():.5f} A RMS")
    assert rows[late, 2].max() <= 0.25 * 1.005
    assert rows[late, 2].min() > 0.24          # it holds the limit, not far below
    assert np.nanmax(rows[:, 2]) <= 0.25 * 1.02
