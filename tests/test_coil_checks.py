"""The coil's input checks and its time constant (feeder_model.electromagnet.coil), against
the promises of its docstrings: a value in range as float, anything else one line naming the
key, the value, the reason and the unit (survivors of electromagnet/coil's mutation sample,
issue 25 item 3). No simulation."""

import math
from fractions import Fraction

import pytest

import feeder_model
from feeder_model.core.errors import DriveCommandError, FeederConfigError
from feeder_model.electromagnet.coil import (MAX_SUPPLY_VOLTAGE_V, check_firing_angle,
                                             check_supply_voltage, check_supply_waveform,
                                             coil_from_parameters)


def test_the_limits_of_the_ranges_are_accepted():
    """0 V and the maximum amplitude are supply voltages, 0 deg a firing angle; a number
    without being an int or float (a Fraction: it has __float__) is taken as its float.
    Bugs: the range's closed ends made open (0 V or the maximum refused), a number type other
    than int/float refused."""
    assert check_supply_voltage(0) == 0.0 and isinstance(check_supply_voltage(0), float)
    assert check_supply_voltage(MAX_SUPPLY_VOLTAGE_V) == MAX_SUPPLY_VOLTAGE_V
    assert check_supply_voltage(Fraction(651, 2)) == 325.5
    assert check_firing_angle(0) == 0.0
    assert check_firing_angle(Fraction(1, 4)) == 0.25


@pytest.mark.parametrize("check, value, message", [
    (check_supply_voltage, True, "supply_voltage=True: must be a number (V)"),
    (check_supply_voltage, "325", "supply_voltage='325': must be a number (V)"),
    (check_supply_voltage, math.nan, "supply_voltage=nan: must be finite (V)"),
    (check_supply_voltage, -1.0, "supply_voltage=-1.0: must be in [0, 100000] V (an amplitude)"),
    (check_firing_angle, "90", "firing_angle_deg='90': must be a number (deg)"),
    (check_firing_angle, 180.0, "firing_angle_deg=180.0: must be in [0, 180) deg (the delay "
                                "after the rising zero crossing of the voltage)"),
    (check_supply_waveform, "halfwave", "waveform='halfwave': unknown supply, expected one of "
                                        "half_wave, full_wave"),
], ids=["bool", "text", "nan", "negative", "angle-text", "angle-180", "waveform"])
def test_a_bad_drive_value_is_one_line_naming_key_value_reason_and_unit(check, value, message):
    """Bugs: a bool taken as the number 1, the key, the unit or the reason mangled, the list of
    waveforms mangled."""
    with pytest.raises(DriveCommandError) as info:
        check(value)
    assert str(info.value) == message


def test_a_parameter_set_without_a_coil_names_every_coil_key():
    """The BFT preset without its coil group: the voltage drive's error names the first
    missing key and lists all seven. Bug: the list's separator mangled."""
    from feeder_model.core.parameters import COIL_KEYS, COIL_OPTIONAL_KEYS
    bare = feeder_model.load("bft").params.replace(
        **{k: None for k in COIL_KEYS + COIL_OPTIONAL_KEYS})
    with pytest.raises(FeederConfigError) as info:
        coil_from_parameters(bare)
    assert str(info.value) == (
        "coil_turns: missing, the supply-voltage drive needs the coil parameters (coil_turns, "
        "coil_resistance, pole_area, air_gap, iron_path_length, iron_relative_permeability, "
        "supply_voltage)")


def test_the_time_constant_is_inductance_over_resistance():
    """tau = L(u) / R (s), the coil's own inductance at the gap: for the BFV's coil at its
    nominal gap, L / R. Bug: L x R."""
    params = feeder_model.load("bfv").params
    coil = coil_from_parameters(params)
    gap = params.air_gap
    assert coil.time_constant(gap) == pytest.approx(
        coil.inductance(gap) / params.coil_resistance, rel=1e-15)


def test_eq19_at_a_closed_gap_and_a_negative_gap_refused():
    """eq. 19 at u = 0 (the armature on the pole: the iron path alone, a/mu_r) is finite,
    F = N^2 S mu0 V^2 / (2 R^2 (a/mu_r)^2) (the printed formula by hand); a negative gap is one
    line naming air_gap_m, its value and the unit. Bugs: the closed gap refused (<= 0), the
    key or the unit mangled in the message."""
    from feeder_model.electromagnet.coil import MU0, eq19_force
    p = feeder_model.load("bfv").params
    iron = p.iron_path_length / p.iron_relative_permeability
    expected = (p.coil_turns ** 2 * p.pole_area * MU0 * 100.0 ** 2
                / (2.0 * p.coil_resistance ** 2 * iron ** 2))
    assert eq19_force(p, 100.0, air_gap_m=0.0) == pytest.approx(expected, rel=1e-12)
    with pytest.raises(DriveCommandError) as info:
        eq19_force(p, 100.0, air_gap_m=-0.001)
    assert str(info.value) == "air_gap_m=-0.001: must be >= 0 m"
    with pytest.raises(DriveCommandError) as info:
        eq19_force(p, 100.0, air_gap_m="1 mm")
    assert str(info.value) == "air_gap_m='1 mm': must be a number (m)"
