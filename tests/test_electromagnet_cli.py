"""feeder-model supply, simulate --voltage and tune --by-voltage: the front ends translate only
(their numbers are the core's, checked against the physics in test_electromagnet.py), bad input
gives one line and exit 2."""

import csv
import json

import numpy as np
import pytest

import feeder_model
from feeder_model.cli import main

KEYS = ["current_peak_a", "current_rms_a", "force_peak_n", "force_mean_n",
        "equivalent_magnet_force_n", "min_air_gap_m", "hammering", "first_contact_s",
        "electrical_power_w", "copper_loss_w", "flux_density_peak_t", "vibration_frequency_hz",
        "accelerations", "floor_forces"]


def run_cli(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_supply_json_has_exactly_the_issue_keys(capsys):
    """Bug caught: a key renamed or missing in the JSON, the voltage or angle not passed on."""
    status, out, _ = run_cli(capsys, "supply", "bfv", "--frequency", "50", "--voltage", "250",
                             "--firing-angle", "30", "--json")
    assert status == 0
    data = json.loads(out)
    assert list(data) == KEYS
    expected = feeder_model.load("bfv").supply_steady_state(50.0, 250.0, firing_angle_deg=30.0)
    assert data == json.loads(json.dumps(expected.to_dict()))
    assert sorted(data["accelerations"]) == sorted(feeder_model.load("bfv").predict(50.0)
                                                   .accelerations)
    assert sorted(data["floor_forces"]) == ["tangential", "torque", "vertical"]


def test_supply_text_says_hammering(capsys):
    """Bug caught: an over-driven feeder reported without the warning."""
    status, out, _ = run_cli(capsys, "supply", "bfv", "--frequency", "50", "--voltage", "650")
    assert status == 0 and "HAMMERING" in out and "first contact" in out


@pytest.mark.parametrize("argv, message", [
    (["--voltage", "-3"], "supply_voltage=-3.0: must be in"),
    (["--voltage", "nan"], "supply_voltage=nan: must be finite"),
    (["--firing-angle", "180"], "firing_angle_deg=180.0: must be in [0, 180)"),
    (["--waveform", "square"], "waveform='square': unknown supply"),
    (["--set", "gap_stop=0.002"], "air_gap=0.0015: must be > gap_stop"),
    (["--set", "coil_turns=0"], "coil_turns=0: must be an integer"),
])
def test_supply_bad_input_is_one_line_exit_2(capsys, argv, message):
    """Bug caught: a traceback, a silent NaN result or a second line for bad input."""
    status, out, err = run_cli(capsys, "supply", "bfv", "--frequency", "50", *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_simulate_voltage_csv_has_the_coil_columns(capsys, tmp_path):
    """Bug caught: the current and gap series not written, the envelope labelled in N."""
    path = tmp_path / "run.csv"
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "50", "--voltage", "325.3",
                             "--duration", "0.05", "--rate", "5000", "--csv", str(path),
                             "--json")
    assert status == 0
    data = json.loads(out)
    with open(path) as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    for column in ("current [A]", "air_gap [m]", "supply_voltage [V]", "drive_envelope [V]"):
        assert column in header
    table = np.array(rows[1:], dtype=float)
    result = feeder_model.load("bfv").simulate(0.05, 5000.0, 50.0, supply_voltage=325.3)
    np.testing.assert_allclose(table[:, header.index("current [A]")], result.current,
                               rtol=1e-9, atol=1e-12)
    assert data["first_contact_s"] is None and data["waveform"] == "half_wave"


def test_tune_by_voltage_reaches_the_target(capsys):
    """Bug caught: the tuned voltage not reaching the target in the supply steady state."""
    status, out, _ = run_cli(capsys, "tune", "bfv", "--band", "50", "50", "--by-voltage",
                             "--target-bowl-accel", "15", "--json")
    assert status == 0
    best = json.loads(out)["best"]
    steady = feeder_model.load("bfv").supply_steady_state(50.0, best["supply_voltage_v"])
    assert steady.accelerations["bowl_vertical"] == pytest.approx(15.0, rel=1e-3)
    assert not steady.hammering


def test_tune_by_voltage_refuses_a_hammering_target(capsys):
    """Bug caught: a drive that strikes its stop offered as the tuned one."""
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "50", "50", "--by-voltage",
                               "--target-bowl-accel", "200")
    assert status == 2 and "hammers" in err and err.count("\n") == 1
