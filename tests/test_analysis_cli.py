"""The analysis subcommands: --help, --json against the API, tables, errors with exit 2."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import feeder_model
from feeder_model.analysis import paper_study, sensitivity
from feeder_model.cli import main

COMMANDS = ("sweep", "validate", "compare", "sensitivity", "tune", "calibrate",
            "impact-stiffness")


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("name", COMMANDS)
def test_every_command_has_help_and_json(capsys, name):
    with pytest.raises(SystemExit) as info:
        main([name, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert f"feeder-model {name}" in out and "--json" in out


@pytest.mark.slow
def test_sweep_json_csv_and_plot(capsys, tmp_path):
    csv_path, png = tmp_path / "s.csv", tmp_path / "s.png"
    status, out, _ = run(capsys, "sweep", "bfv", "--start", "40", "--stop", "60", "--points",
                         "201", "--amplitude", "100", "--csv", str(csv_path), "--plot", str(png),
                         "--json")
    assert status == 0
    data = json.loads(out)
    api = feeder_model.load("bfv").sweep(np.linspace(40, 60, 201), 100.0)
    np.testing.assert_allclose(data["acceleration"]["bowl_vertical"],
                               api.acceleration["bowl_vertical"], rtol=1e-12)
    assert data["files"] == {"csv": str(csv_path), "plot": str(png)}
    with csv_path.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0][0] == "frequency [Hz]" and len(rows) == 202
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_sweep_table(capsys):
    status, out, _ = run(capsys, "sweep", "bft", "--start", "1", "--stop", "100", "--points",
                         "5000", "--log", "--set", "parts_mass=0")
    assert status == 0
    assert "(log)" in out and "peaks over the band" in out and "bowl_vertical" in out
    f3 = feeder_model.load("bft", {"parts_mass": 0}).natural_frequencies[2]
    assert f"{f3:.6g}" in out


@pytest.mark.slow
def test_validate_writes_the_report(capsys, tmp_path):
    status, out, _ = run(capsys, "validate", "--out", str(tmp_path / "v"))
    assert status == 0
    assert (tmp_path / "v" / "validation.md").is_file()
    assert len(list((tmp_path / "v").glob("*.png"))) == 3
    assert "wrote markdown" in out
    status, out, _ = run(capsys, "validate", "--json")
    assert status == 0 and "table4" in json.loads(out)["tables"]


def test_compare_json_and_paper_study(capsys):
    status, out, _ = run(capsys, "compare", "bfv", "--frequency", "49", "--scale",
                         "base_mass=2", "--set", "spring_angle_deg=100", "--json")
    assert status == 0
    data = json.loads(out)
    modified = feeder_model.load("bfv", {"base_mass": 78.0, "spring_angle_deg": 100.0})
    assert data["modified"]["natural_frequencies_hz"] == pytest.approx(
        list(modified.natural_frequencies))
    assert data["modified"]["floor_force"]["vertical"] == pytest.approx(
        modified.predict(49.0).floor_forces["vertical"])
    status, out, _ = run(capsys, "compare", "bfv", "--paper-study", "spring-angle", "--json")
    assert json.loads(out)["paper_checks"] == [c.to_dict() for c in
                                               paper_study("spring-angle").checks]
    status, out, _ = run(capsys, "compare", "bfv", "--paper-study", "mass-stiffness")
    assert status == 0 and "the paper vs the model" in out and "50.8" in out


def test_sensitivity_json_matches_the_api(capsys):
    status, out, _ = run(capsys, "sensitivity", "bft", "--frequency", "49.3", "--json")
    assert status == 0
    data = json.loads(out)
    api = sensitivity(feeder_model.load("bft"), 49.3)
    assert [p["name"] for p in data["parameters"]] == [p.name for p in api.parameters]
    status, out, _ = run(capsys, "sensitivity", "bfv", "--frequency", "49")
    assert "spring_stiffness" in out and "a_bowl_v" in out


@pytest.mark.slow
def test_tune_json_reaches_the_target(capsys, tmp_path):
    status, out, _ = run(capsys, "tune", "bfv", "--band", "45", "55", "--target-bowl-accel",
                         "12", "--max-force", "400", "--objective", "magnet-force",
                         "--plot", str(tmp_path / "t.png"), "--json")
    assert status == 0
    data = json.loads(out)
    f, force = data["best"]["frequency_hz"], data["best"]["magnet_force_n"]
    assert force <= 400 and 45 <= f <= 55
    accel = feeder_model.load("bfv").predict(f, force).accelerations["bowl_vertical"]
    assert accel == pytest.approx(12.0, rel=1e-9)
    status, out, _ = run(capsys, "tune", "bfv", "--band", "45", "55")
    assert status == 0 and "Trade-off" in out and "margin to mode 3" in out


def test_calibrate_prints_and_writes_a_params_file(capsys, tmp_path):
    measured = tmp_path / "m.yaml"
    measured.write_text("natural_frequencies_hz: [4.8, 8.2, 52.0]\n")
    out_file = tmp_path / "bft_calibrated.yaml"
    status, out, _ = run(capsys, "calibrate", "bft", "--measured", str(measured), "--fit",
                         "mount_stiffness_vertical", "mount_stiffness_horizontal",
                         "--fit", "spring_stiffness", "--out", str(out_file))
    assert status == 0 and "wrote params file" in out and "RMS normalized residual" in out
    calibrated = feeder_model.load(str(out_file))
    for j, target in enumerate((4.8, 8.2, 52.0)):
        assert calibrated.natural_frequencies[j] == pytest.approx(target, rel=0.01)
    status, out, _ = run(capsys, "calibrate", "bfv", "--measured", str(measured), "--json",
                         "--no-prior")
    data = json.loads(out)
    assert "ros__parameters" in data["params_file"] and data["prior_width"] is None
    status, out, _ = run(capsys, "calibrate", "bfv", "--measured", str(measured))
    assert "feeder_model_node:" in out and "ros__parameters:" in out


def test_impact_stiffness_cli(capsys):
    status, out, _ = run(capsys, "impact-stiffness", "--mass", "10", "--frequency", "21.35",
                         "--mass", "20", "--frequency", "15.1", "--direction", "vertical",
                         "--json")
    assert status == 0
    data = json.loads(out)
    expected = (10 * (2 * np.pi * 21.35) ** 2 + 20 * (2 * np.pi * 15.1) ** 2) / 2
    assert data["stiffness_n_per_m"] == pytest.approx(expected)
    status, out, _ = run(capsys, "impact-stiffness", "--mass", "10", "--frequency", "21.35",
                         "--direction", "horizontal")
    assert "--set mount_stiffness_horizontal=" in out


@pytest.mark.parametrize("argv, fragment", [
    (["sweep", "bfv", "--start", "60", "--stop", "40"], "must be below"),
    (["sweep", "bfv", "--start", "1", "--stop", "40", "--points", "1"], "points=1"),
    (["sweep", "bfv", "--start", "1", "--stop", "40", "--csv", "/nonexistent/dir/s.csv"],
     "cannot write"),
    (["compare", "bfv", "--frequency", "49"], "at least one change"),
    (["compare", "bfv", "--scale", "base_mass=-1", "--frequency", "49"], "base_mass=-1"),
    (["compare", "bfv", "--scale", "spring_count=1.1", "--frequency", "49"], "whole number"),
    (["compare", "bfv", "--set", "base_mass=1"], "--frequency HZ is required"),
    (["compare", "bfv", "--paper-study", "spring-angle", "--set", "base_mass=1"],
     "do not combine"),
    (["compare", "bft", "--paper-study", "spring-angle"], "CONFIG must be the bfv preset"),
    (["sensitivity", "bfv", "--frequency", "nan"], "frequency_hz=nan"),
    (["tune", "bfv", "--band", "45", "55", "--max-force", "5"], "above max_force=5 N"),
    (["tune", "bfv", "--band", "55", "45"], "must be below"),
    (["calibrate", "bfv", "--measured", "/nonexistent.yaml"], "no such measured-data file"),
    (["calibrate", "bfv", "--measured", "/nonexistent.yaml", "--fit", "spring_count"],
     "no such measured-data file"),
    (["impact-stiffness", "--mass", "10"], "one --mass and one --frequency"),
    (["impact-stiffness", "--mass", "-10", "--frequency", "3"], "mass[0]=-10.0"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, fragment):
    status, out, err = run(capsys, *argv)
    assert status == 2, out
    assert err.startswith("feeder-model: error: ") and fragment in err
    assert len(err.strip().splitlines()) == 1


def test_calibrate_bad_fit_key_exit_2(capsys, tmp_path):
    measured = tmp_path / "m.yaml"
    measured.write_text("natural_frequencies_hz: [7.7]\n")
    status, _, err = run(capsys, "calibrate", "bfv", "--measured", str(measured), "--fit",
                         "spring_count")
    assert status == 2 and "only scalar real" in err


@pytest.mark.slow
def test_matplotlib_is_imported_only_for_plots():
    script = (
        "import sys\n"
        "import feeder_model.analysis\n"
        "from feeder_model.cli import main\n"
        "assert main(['sweep', 'bfv', '--start', '40', '--stop', '60', '--json']) == 0\n"
        "assert main(['tune', 'bfv', '--band', '45', '55', '--json']) == 0\n"
        "assert 'matplotlib' not in sys.modules, 'imported without a plot'\n"
        "assert 'rclpy' not in sys.modules\n"
        "assert main(['sweep', 'bfv', '--start', '40', '--stop', '60', '--plot', "
        "sys.argv[1]]) == 0\n"
        "import matplotlib\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
        "print('LAZY-OK', matplotlib.get_backend())\n")
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, "-c", script, f"{tmp}/s.png"],
                              capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "LAZY-OK" in proc.stdout
