"""Regression tests of issue 9 for the command line: the undamped feeder, the validity limit,
the drive off. Each failed on the code before the hardening."""

import json

import numpy as np
import pytest

import feeder_model
from feeder_model.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_an_undamped_feeder_is_refused_with_one_line_not_a_traceback(capsys):
    # Before: ZeroDivisionError traceback (exit 1) at f = f3; sweep wrote NaN rows.
    f3 = feeder_model.load("bfv").natural_frequencies[2]
    for command in (["predict", "bfv", "--frequency", repr(f3)],
                    ["sweep", "bfv", "--start", "40", "--stop", "60", "--points", "11",
                     "--json"]):
        status, out, err = run(capsys, *command, "--set", "modal_damping=[0,0,0]")
        assert status == 2 and out == ""
        assert err.count("\n") == 1 and "modal_damping[0]=0: must be in [0.001, 0.999]" in err


def test_the_least_damping_at_the_exact_resonance_is_finite_json(capsys):
    f3 = feeder_model.load("bfv", {"modal_damping": [0.046, 0.048, 0.001]}).natural_frequencies[2]
    status, out, err = run(capsys, "predict", "bfv", "--frequency", repr(f3), "--set",
                           "modal_damping=[0.046,0.048,0.001]", "--json")
    assert status == 0
    data = json.loads(out)  # allow_nan=False in the CLI: a NaN would have failed here
    assert np.isfinite(list(data["acceleration"].values())).all()


def test_a_drive_above_the_validity_limit_gets_a_note(capsys):
    status, out, err = run(capsys, "predict", "bfv", "--frequency", "150", "--json")
    assert status == 0 and json.loads(out)["frequency_hz"] == 150.0  # stdout stays JSON
    assert "150 Hz is above the rigid-body validity limit 100 Hz" in err
    status, out, err = run(capsys, "predict", "bfv", "--frequency", "99")
    assert status == 0 and err == ""
    status, out, err = run(capsys, "predict", "bfv", "--frequency", "150", "--set",
                           "rigid_body_limit_hz=200")
    assert status == 0 and err == ""
    status, out, err = run(capsys, "sweep", "bfv", "--start", "1", "--stop", "150",
                           "--points", "50")
    assert status == 0 and "the band's top, 150 Hz is above" in err


def test_drive_off_is_a_valid_amplitude_with_zero_motion(capsys):
    status, out, err = run(capsys, "predict", "bfv", "--frequency", "49", "--amplitude", "0",
                           "--json")
    assert status == 0
    data = json.loads(out)
    assert set(data["acceleration"].values()) == {0.0}
    assert set(data["floor_force"].values()) == {0.0}


def test_set_errors_name_set_as_their_source_not_the_preset_file(capsys):
    # Issue 17 item 17: "--set base_mass=-1" was reported as ".../config/bfv.yaml:
    # base_mass=-1: ...", blaming the preset file for the command line's value. Bug caught:
    # every error prefixed with the file; a cross-check caused by --set blamed on the file
    # without saying which --set took part.
    import pytest
    cases = [
        (["--set", "base_mass=-1"], "feeder-model: error: --set base_mass=-1: must be in"),
        (["--set", "base_mas=3"], "feeder-model: error: --set base_mas: unknown parameter "
                                  "(did you mean 'base_mass'?)"),
        (["--set", "static_friction_coefficient=0.1"],
         "feeder-model: error: --set static_friction_coefficient=0.1: must be >= "
         "friction_coefficient (0.4)"),
    ]
    for argv, start in cases:
        status, out, err = run(capsys, "predict", "bfv", "--frequency", "49", *argv)
        assert status == 2 and out == "" and err.startswith(start), err
    # the preset's own static 0.5 becomes invalid through --set friction_coefficient=0.6
    status, _, err = run(capsys, "predict", "bfv", "--frequency", "49", "--set",
                         "friction_coefficient=0.6")
    assert status == 2 and "bfv.yaml: static_friction_coefficient=0.5" in err
    assert err.rstrip().endswith("(with --set friction_coefficient=0.6)")
    with pytest.raises(feeder_model.FeederConfigError, match="^overrides base_mass=-1.0: "):
        feeder_model.load("bfv", {"base_mass": -1.0})


def test_a_reversed_band_says_which_end_is_which(capsys):
    # Issue 17 item 17: "band: LO=51 Hz must be below HI=45 Hz" reads as a false statement.
    # Bug caught: the message naming the ends by the values' roles as if they were right.
    status, _, err = run(capsys, "tune", "bfv", "--band", "51", "45")
    assert status == 2
    assert err.strip() == ("feeder-model: error: band=[51, 45] Hz: the low end 51 Hz must be "
                           "below the high end 45 Hz")
    status, _, err = run(capsys, "sweep", "bfv", "--start", "60", "--stop", "40")
    assert status == 2
    assert err.strip() == ("feeder-model: error: sweep band [60, 40] Hz: the start 60 Hz must "
                           "be below the stop 40 Hz")


@pytest.mark.ros
def test_misspelt_node_settings_stop_the_nodes_with_a_hint(tmp_path):
    """Issue 17: `-p max_forc:=3.0` (a safety limit) and `sensor_nois` were ignored and the
    defaults (400 N, no noise) used. Now exit 1 and one FATAL line with the closest name, as
    feeder_model_node refuses a typo of its own keys. Bug: undeclared overrides dropped by
    rclpy in silence."""
    import os
    import subprocess
    import sys

    import pytest
    from feeder_model.files.config_files import resolve_config
    pytest.importorskip("rclpy", reason="the nodes need rclpy")
    from ros_support import next_domain_id
    bin_dir = os.path.dirname(sys.executable)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=str(next_domain_id()))
    cases = [("feeder_controller_node", ["-p", "max_forc:=3.0"], "max_forc", "max_force"),
             ("feeder_sim_node", ["--params-file", str(resolve_config("bfv")), "-p",
                                  "sensor_nois:=1.0"], "sensor_nois", "sensor_noise")]
    for name, args, typo, known in cases:
        proc = subprocess.run([os.path.join(bin_dir, name), "--ros-args", *args], env=env,
                              capture_output=True, text=True, timeout=60)
        output = proc.stdout + proc.stderr
        assert proc.returncode == 1, output
        assert (f"invalid parameters: {name}: {typo}: unknown setting (did you mean "
                f"'{known}'?)") in output, output
        assert "Traceback" not in output
