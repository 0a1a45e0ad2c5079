"""The command line's entry point and command modules (``cli/main``, ``cli/core_commands``,
``cli/convey``, ``cli/identify``, ``cli/simulate``), for the bugs the fifth session's mutation
runs showed their tests missed (issue 25).

Every test calls ``feeder_model.cli.main.main(argv)`` in the test's own process (mutmut sees
only what runs there, not a subprocess) and checks what a user reads against a reference that
does not go through the CLI: the paper's Table 4, a closed form, the model's own API, the
documented contract of the entry point. Each docstring names the plausible bug it catches.
"""

import importlib
import json
import sys

import pytest

import feeder_model
import feeder_model.cli.common as common
from cli_support import run_cli, run_cli_or_exit

CLI_MAIN = importlib.import_module("feeder_model.cli.main")


# ----------------------------------------------------------------------- main
def test_main_without_arguments_reads_the_command_line(monkeypatch, capsys):
    """``main()`` (the console script's call) parses ``sys.argv[1:]``: ``feeder-model modes bfv
    --json`` gives Table 4's frequencies (8.0, 14.1, 52.0 Hz). Bug: the program's name kept or
    the command dropped (``sys.argv[2:]``, ``[0:]``): a usage error instead of the run."""
    monkeypatch.setattr(sys, "argv", ["feeder-model", "modes", "bfv", "--json"])
    status = CLI_MAIN.main()
    out, err = capsys.readouterr()
    assert (status, err) == (0, "")
    assert json.loads(out)["natural_frequencies_hz"] == pytest.approx([8.0, 14.1, 52.0],
                                                                      abs=0.06)


def _recording_tune(monkeypatch):
    """Replace ``tune``'s add_arguments by one that records its calls (and adds tune's own)."""
    calls = []
    replaced = []
    for command in CLI_MAIN.commands():
        if command.name == "tune":
            def add(parser, original=command.add_arguments):
                calls.append(parser.prog)
                original(parser)
            command = common.Command(command.name, command.help, add, command.run)
        replaced.append(command)
    monkeypatch.setattr(CLI_MAIN, "commands", lambda: tuple(replaced))
    return calls


def test_a_run_of_one_command_builds_no_other_command_s_arguments(monkeypatch, capsys):
    """A run of ``predict`` does not build ``tune``'s arguments (they import the tuner and
    scipy.optimize for their defaults: a second of CPU a run); ``--help`` (no command) and a
    run of ``tune`` do. Bugs: ``main`` passing no command to ``build_parser`` (every command's
    arguments built for each run), or passing the first word whatever it is."""
    calls = _recording_tune(monkeypatch)
    status, out, _ = run_cli(capsys, "predict", "bfv", "--frequency", "49", "--json")
    assert status == 0 and json.loads(out)["frequency_hz"] == 49.0
    assert calls == []
    assert run_cli_or_exit(capsys, "--help")[0] == 0
    assert calls == ["feeder-model tune"]
    assert run_cli_or_exit(capsys, "tune", "--help")[0] == 0
    assert calls == ["feeder-model tune"] * 2


def test_help_cites_the_paper_and_each_command_describes_itself(capsys):
    """``feeder-model --help`` names the model's source (Mucchi, Di Gregorio, Dalpiaz 2013);
    ``feeder-model predict --help`` opens with what the command does (its line of the command
    list: the steady-state response at one drive frequency). Bugs: the program's description
    dropped, a subcommand's description dropped (its help then shows only the usage)."""
    status, out, _ = run_cli_or_exit(capsys, "--help")
    assert status == 0
    assert "(Mucchi, Di Gregorio, Dalpiaz 2013)" in " ".join(out.split())
    status, out, _ = run_cli_or_exit(capsys, "predict", "--help")
    assert status == 0
    paragraphs = out.split("\n\n")
    assert paragraphs[0].startswith("usage: feeder-model predict")
    assert paragraphs[1] == "steady-state response at one drive frequency"


def test_help_lists_every_command_with_its_line(monkeypatch, capsys):
    """``feeder-model --help`` lists each command with its one-line help after its name (the
    line ``Command.help`` documents as "one line for feeder-model --help"; a wide terminal,
    so that argparse does not wrap it). Bug: the sub-parsers added without their help (a
    list of bare names, the help's only guide to what each command does)."""
    monkeypatch.setenv("COLUMNS", "1000")
    status, out, _ = run_cli_or_exit(capsys, "--help")
    assert status == 0
    listing = " ".join(out.split())
    for command in CLI_MAIN.commands():
        assert f" {command.name} {' '.join(command.help.split())}" in listing, command.name


# ----------------------------------------------------------------------- modes, predict
def _header(out, first):
    """The header cells (split at runs of two or more spaces) of the table starting ``first``."""
    import re
    line = next(line for line in out.splitlines() if line.startswith(first))
    return re.split(r"\s{2,}", line.strip())


def _cells(out, label):
    """The cells of the row whose first cell is ``label`` (split at runs of two or more
    spaces; a number's cell is right-aligned)."""
    import re
    line = next(line for line in out.splitlines() if line.strip().startswith(label + "  "))
    return re.split(r"\s{2,}", line.strip())[1:]


def test_predict_text_heads_each_table_with_its_quantity_unit_and_amplitude(capsys):
    """``predict bfv --frequency 49``: the three tables' columns read coordinate / unit /
    amplitude / phase [deg], acceleration / unit / amplitude / [g] and floor force / unit /
    amplitude (the zero-to-peak amplitudes the title announces, each with its unit). Bugs: a
    column's header dropped, renamed or in another case."""
    status, out, _ = run_cli(capsys, "predict", "bfv", "--frequency", "49")
    assert status == 0
    assert _header(out, "coordinate") == ["coordinate", "unit", "amplitude", "phase [deg]"]
    assert _header(out, "acceleration") == ["acceleration", "unit", "amplitude", "[g]"]
    assert _header(out, "floor force") == ["floor force", "unit", "amplitude"]


def test_predict_of_a_flexible_bowl_gives_the_rim_in_m_s2_and_in_g(monkeypatch, capsys):
    """A flexible bowl's rim accelerations (rim_vertical, rim_tangential, rim_radial: keys
    outside the rigid model's unit table) are linear, m/s^2, and get their value in g (over
    9.80665 m/s^2) like the bowl's own; the values are the coupled model's (a lumped bowl
    in place of the FE build, as tests/test_bowl_coupling.py does). Bugs: the rim's default
    unit misspelt or dropped (no unit, no g column for the rim)."""
    from test_bowl_coupling import BOWL_GROUP, LumpedBowl
    from feeder_model import model_bowl
    bowl = LumpedBowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda params: bowl)
    monkeypatch.setattr(model_bowl, "clamped_entries", lambda params, top: [])
    settings = [t for key, value in BOWL_GROUP.items() for t in ("--set", f"{key}={value}")]
    status, out, _ = run_cli(capsys, "predict", "bfv", *settings, "--frequency", "49")
    assert status == 0
    params = feeder_model.load("bfv").params.replace(**BOWL_GROUP)
    expected = feeder_model.FeederModel(params, bowl=bowl).predict(49.0).accelerations
    for key in ("rim_vertical", "rim_tangential"):
        unit, amplitude, in_g = _cells(out, key)
        assert unit == "m/s^2", key
        assert float(amplitude) == pytest.approx(expected[key], rel=1e-5), key
        assert float(in_g) == pytest.approx(expected[key] / 9.80665, rel=1e-5), key


# ----------------------------------------------------------------------- convey
def test_convey_text_gives_a_unit_only_to_the_quantities_that_have_one(capsys):
    """``convey bfv --frequency 49.5`` (hopping) and on a 30 deg track (runaway: friction
    angle atan 0.4 = 21.8 deg): the columns quantity / value / unit; the regime, throw
    number and flight and slide fractions are pure numbers or words (no unit cell); the
    runaway's mean acceleration is -g (sin 30 - 0.4 cos 30) = -1.506 m/s^2 (the closed form
    of a block sliding down a slope); the track's motion in mm and its angles in deg. Bugs: a
    header renamed, a unit printed for a dimensionless row (a reader takes the fraction for a
    quantity in that unit), a unit misspelt."""
    import math
    status, out, _ = run_cli(capsys, "convey", "bfv", "--frequency", "49.5")
    assert status == 0
    assert _header(out, "quantity") == ["quantity", "value", "unit"]
    for label in ("throw number", "flight fraction", "slide fraction"):
        assert len(_cells(out, label)) == 1, label
    assert _cells(out, "regime") == ["hopping"]
    assert _cells(out, "mean velocity")[1] == "mm/s"
    for label in ("track vertical", "track tangential"):
        assert _cells(out, label)[1] == "mm", label
    for label in ("phase tangential - vertical", "vibration angle"):
        assert _cells(out, label)[1] == "deg", label
    status, out, _ = run_cli(capsys, "convey", "bfv", "--frequency", "50", "--set",
                             "track_angle_deg=30")
    assert status == 0
    assert _cells(out, "regime") == ["runaway: the track is steeper than the friction angle"]
    assert _cells(out, "feed rate") == ["none"]
    value, unit = _cells(out, "mean acceleration")
    expected = -9.80665 * (math.sin(math.radians(30)) - 0.4 * math.cos(math.radians(30)))
    assert unit == "m/s^2" and float(value) == pytest.approx(expected, rel=1e-5)


def test_convey_sweep_csv_holds_the_point_solver_s_drives(capsys, tmp_path):
    """``convey bfv --sweep 49 50 2 --csv c.csv`` (no figure): one row a drive, the velocity
    in m/s and the feed rate 60 v / pitch (pitch 25 mm) of ``convey`` at that one drive and
    the preset's 325 N. Bugs: the CSV not written, written from another map, or without
    its rows."""
    import csv
    path = tmp_path / "c.csv"
    status, out, _ = run_cli(capsys, "convey", "bfv", "--sweep", "49", "50", "2", "--csv",
                             str(path))
    assert status == 0
    rows = list(csv.DictReader(path.open(encoding="utf-8")))
    model = feeder_model.load("bfv")
    assert [float(r["frequency [Hz]"]) for r in rows] == [49.0, 50.0]
    for row in rows:
        point = model.convey(float(row["frequency [Hz]"]))
        assert float(row["magnet_force [N]"]) == 325.0
        velocity = float(row["mean_velocity [m/s]"])
        assert velocity == pytest.approx(point.conveying.mean_velocity, rel=1e-6)
        assert float(row["feed_rate [parts/min]"]) == pytest.approx(60.0 * velocity / 0.025,
                                                                    rel=1e-6)
        assert row["regime"] == point.conveying.regime


def test_convey_sweep_text_through_runaway_has_dashes_for_its_numbers(capsys):
    """``convey bfv --sweep 45 46 2`` on a 24 deg track (runaway at both drives: the friction
    angle is 21.8 deg): the force's row has "-" for the best drive, velocity and feed rate and
    says runaway. Bug: a dash cell misprinted (a reader cannot tell "no drive" from a
    number)."""
    status, out, _ = run_cli(capsys, "convey", "bfv", "--sweep", "45", "46", "2", "--set",
                             "track_angle_deg=24")
    assert status == 0
    assert _cells(out, "325") == ["-", "-", "-", "runaway"]


def test_convey_without_a_drive_names_the_two_ways_to_give_one(capsys):
    """``convey bfv`` with neither ``--frequency`` nor ``--sweep``: one line naming the
    option and the alternative, exit 2 (docs/input-checks.md). Bug: the message's words."""
    status, out, err = run_cli(capsys, "convey", "bfv")
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: --frequency: required (or --sweep START STOP "
                   "POINTS)\n")


def test_convey_sweep_plot_is_asked_for_with_the_map_and_its_path(monkeypatch, capsys,
                                                                  tmp_path):
    """``convey bfv --sweep 49 50 2 --plot c.png``: the figure is drawn once, of the map just
    computed (its drives 49 and 50 Hz at the preset's 325 N, the velocities convey's at each),
    into the path given, titled with the config (a recorder in place of
    ``conveying.maps.plot_map``: the figure itself is an excluded module). Bugs: the figure
    not asked for, of another map, or into another path."""
    import numpy as np
    from feeder_model.conveying import maps
    calls = []
    monkeypatch.setattr(maps, "plot_map", lambda result, path, title="": calls.append(
        (result, path, title)) or path)
    target = tmp_path / "c.png"
    status, _, _ = run_cli(capsys, "convey", "bfv", "--sweep", "49", "50", "2", "--plot",
                           str(target))
    assert status == 0 and len(calls) == 1
    result, path, title = calls[0]
    assert (str(path), title) == (str(target), "bfv: conveying across the band")
    model = feeder_model.load("bfv")
    assert list(result.frequency_hz) == [49.0, 50.0]
    assert list(result.magnet_force_n) == [325.0]
    np.testing.assert_allclose(result.mean_velocity[0], [model.convey(f).conveying.mean_velocity
                                                         for f in (49.0, 50.0)], rtol=1e-9)


# ----------------------------------------------------------------------- identify
from test_mutation_cli import FRF_RESPONSES, frf_file  # noqa: E402,F401 (bfv's UFF 58 FRFs)


def test_identify_bowl_band_without_a_config_takes_its_modes_as_the_bowl_s(frf_file, capsys,
                                                                          tmp_path):
    """``identify`` of bfv's closed-form FRFs (0-100 Hz) with ``--bowl-band 45 60`` and no
    config: the one stable mode in the band (bfv's mode 3, 52.03 Hz, Table 4's 52.0) is a
    bowl mode, numbered 1 in ascending order with no model to compare; the measured file's
    comment counts it and tells ``calibrate`` to take ``--bowl-modes``; the tables' columns
    are mode / frequency (Hz) / damping ratio / best coherence. Bugs: ``--bowl-band`` taking
    one number (its two ends not both read), the comment's count of bowl modes, a header
    renamed."""
    out_file = tmp_path / "m.yaml"
    status, out, err = run_cli(capsys, "identify", str(frf_file), "--excitation", "1",
                               *FRF_RESPONSES, "--bowl-band", "45", "60", "--out", str(out_file))
    assert (status, err) == (0, "")
    assert _header(out, "mode  frequency") == ["mode", "frequency (Hz)", "damping ratio",
                                               "best coherence"]
    assert "Bowl modes (band 45-60 Hz)" in out.splitlines()
    lines = out.splitlines()
    below = lines.index(next(line for line in lines if line.startswith("bowl mode")))
    assert _header(out, "bowl mode") == ["bowl mode", "frequency (Hz)", "damping ratio",
                                         "resolved", "model (Hz)", "n"]
    number, frequency, damping, resolved, model, harmonic = lines[below + 2].split()
    f3 = feeder_model.load("bfv").natural_frequencies[2]
    assert (number, resolved, model, harmonic) == ("1", "yes", "-", "-")
    assert float(frequency) == pytest.approx(f3, rel=0.005)
    comment = out_file.read_text(encoding="utf-8").splitlines()[1:3]
    assert comment == ["# (excitation 1; 3 of 3 modes resolved; 1 bowl modes, numbered as "
                       "ascending's bowl modes).",
                       "# Read by: feeder-model calibrate CONFIG --measured THIS_FILE "
                       "[--bowl-modes]"]


@pytest.mark.parametrize("given, missing", [
    (["--response", "bowl_vertical=acc"], "--excitation"),
    (["--excitation", "force"], "--response"),
])
def test_identify_needs_its_excitation_and_a_response(capsys, tmp_path, given, missing):
    """``identify`` without ``--excitation``, or without any ``--response``: argparse's one
    line naming it, exit 2, before any file is read. Bugs: the option not required (the run
    then fails later with a traceback on the missing list, or reads the force as a
    response)."""
    status, out, err = run_cli_or_exit(capsys, "identify", str(tmp_path / "none.csv"), *given)
    assert (status, out) == (2, "")
    assert err == ("feeder-model identify: error: the following arguments are required: "
                   f"{missing}\n")


# ----------------------------------------------------------------------- simulate
def test_simulate_text_heads_its_columns_peak_steady_peak_rms_and_g(capsys):
    """``simulate`` as text: the force drive's table reads signal / unit / peak over run /
    steady peak / steady RMS / steady peak [g], the supply's signal / unit / peak over run /
    steady peak (the column the peaks are read from). Bugs: a header renamed or in another
    case."""
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "49", "--duration",
                             "0.05")
    assert status == 0
    assert _header(out, "signal") == ["signal", "unit", "peak over run", "steady peak",
                                      "steady RMS", "steady peak [g]"]
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "50", "--voltage",
                             "200", "--duration", "0.05")
    assert status == 0
    assert _header(out, "signal") == ["signal", "unit", "peak over run", "steady peak"]


@pytest.mark.parametrize("argv, frequency, what", [
    (["--frequency", "120"], 120, ""),
    (["--frequency", "60", "--voltage", "100", "--waveform", "full_wave"], 120,
     "the bowl's vibration at twice the drive frequency, "),
])
def test_simulate_says_why_its_vibration_is_above_the_limit(capsys, argv, frequency, what):
    """Above bfv's rigid-body limit (100 Hz): a 120 Hz sine gets predict's warning at 120 Hz
    as it is; a 60 Hz full-wave supply (its force, and the bowl, at 2 x 60 = 120 Hz) gets the
    same warning said to be of the vibration at twice the drive frequency. Bug: the
    full-wave test inverted (the sine said to vibrate at twice its frequency, the supply's
    warning without its reason)."""
    status, _, predict_err = run_cli(capsys, "predict", "bfv", "--frequency", str(frequency))
    note = predict_err.strip().split("warning: ", 1)[1]
    assert f"{frequency} Hz is above the rigid-body validity limit 100 Hz" in note
    status, _, err = run_cli(capsys, "simulate", "bfv", *argv, "--duration", "0.01", "--json")
    assert status == 0
    assert err == f"feeder-model: warning: {what}{note}\n"


def test_simulate_csv_it_cannot_write_is_one_line_naming_the_file(tmp_path):
    """The CSV writer on a path it cannot open (a folder): SimulationError naming ``csv``,
    the path and the system's reason. Bug: the message lost (an empty or ``None`` error
    line)."""
    from feeder_model.cli.simulate import write_csv
    from feeder_model.core.errors import SimulationError
    run = feeder_model.load("bfv").simulate(0.01, 2000.0, 49.0)
    with pytest.raises(SimulationError) as info:
        write_csv(run, tmp_path)
    assert str(info.value) == f"csv={str(tmp_path)!r}: cannot write: Is a directory"


def test_simulate_by_voltage_text_names_the_csv_it_wrote(capsys, tmp_path):
    """``simulate --voltage 200 --csv run.csv`` as text: the summary ends with the line
    ``csv: <path>``, and the file has the supply's signals (supply_voltage [V], current [A],
    air_gap [m]) with as many rows as samples (0.02 s at 12.5 kHz: 251). Bug: the outputs'
    lines misprinted in the supply's summary."""
    import csv
    path = tmp_path / "run.csv"
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "50", "--voltage",
                             "200", "--duration", "0.02", "--csv", str(path))
    assert status == 0
    assert out.splitlines()[-1] == f"csv: {path}"
    rows = list(csv.reader(path.open(encoding="utf-8")))
    assert {"supply_voltage [V]", "current [A]", "air_gap [m]"} <= set(rows[0])
    assert len(rows) == 1 + 251


def test_simulate_whose_ramp_ends_on_its_last_sample_still_gives_the_settling(capsys):
    """``simulate --duration 0.1 --ramp 0.1``: the full drive is in force at the last sample
    (0.1 s), so the settling time is the decay's from there: the time after which a longer
    run with the same ramp stays within 2 % of the steady state (found sample by sample in
    the library's 1.05 s run, against the periodic steady state: 0.956 s), after the end of
    the run. Bug: the sample at the drive's settling time left out (the run said to end with
    the drive still changing)."""
    import numpy as np
    from feeder_model.dynamics.periodic import periodic_steady_state
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "49", "--duration",
                             "0.1", "--ramp", "0.1", "--json")
    assert status == 0
    data = json.loads(out)
    model = feeder_model.load("bfv")
    run = model.simulate(1.05, 10_000.0, 49.0, None, "sine", 0.1)
    steady = periodic_steady_state(model, 49.0, model.params.magnet_force, "sine")
    error = np.abs(run.acceleration["bowl_vertical"]
                   - steady.at("acceleration", "bowl_vertical", run.time))
    outside = np.flatnonzero(error > 0.02 * steady.peak["acceleration"]["bowl_vertical"])
    assert data["settling_time_s"] == pytest.approx(run.time[outside[-1] + 1], abs=2e-4)
    assert data["settled_within_run"] is False


def test_simulate_csv_of_a_force_drive_has_every_signal_in_si_units(capsys, tmp_path):
    """``simulate --frequency 49 --duration 0.01 --rate 5000 --csv``: the header names each
    signal with its SI unit in brackets (coordinates m and rad, their velocities, the
    accelerations, floor forces N and N m, the drive's force N, frequency Hz and envelope
    N), one row a sample (51), the time column 0, 0.2 ms, ... and the drive frequency
    49 Hz throughout; the JSON says the ramp is 0 s (switched on, the documented default).
    Bugs: a unit misspelt in the header (``[hz]``), the ramp's default."""
    import csv
    path = tmp_path / "run.csv"
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--frequency", "49", "--duration",
                             "0.01", "--rate", "5000", "--csv", str(path), "--json")
    assert status == 0 and json.loads(out)["ramp_s"] == 0.0
    rows = list(csv.reader(path.open(encoding="utf-8")))
    assert rows[0] == [
        "time [s]", "zb [m]", "theta_b [rad]", "zp [m]", "theta_p [rad]",
        "zb_velocity [m/s]", "theta_b_velocity [rad/s]", "zp_velocity [m/s]",
        "theta_p_velocity [rad/s]", "base_vertical [m/s^2]", "base_tangential [m/s^2]",
        "base_angular [rad/s^2]", "bowl_vertical [m/s^2]", "bowl_tangential [m/s^2]",
        "bowl_angular [rad/s^2]", "floor_vertical [N]", "floor_tangential [N]",
        "floor_torque [N m]", "drive_force [N]", "drive_frequency [Hz]", "drive_envelope [N]"]
    assert len(rows) == 1 + 51
    assert [float(r[0]) for r in rows[1:4]] == pytest.approx([0.0, 2e-4, 4e-4], abs=1e-12)
    assert {float(r[19]) for r in rows[1:]} == {49.0}


def test_simulate_settled_before_its_schedule_ends_looks_back_for_the_settling(capsys,
                                                                                tmp_path):
    """A schedule that holds 49 Hz and 200 N from 0 to 1.2 s (two equal rows): the drive is
    constant from the start but "settles" at the last row, by when the run from rest is
    already within 2 % of its steady state; the settling time is then the last sample
    outside the 2 % band: the run from rest's (the model's settling time, 0.943 s). Bugs:
    the look-back dropped (0 s), or the second sample outside the band taken for the last
    (0.0002 s)."""
    path = tmp_path / "schedule.csv"
    path.write_text("0,49,200\n1.2,49,200\n")
    status, out, _ = run_cli(capsys, "simulate", "bfv", "--schedule", str(path), "--duration",
                             "1.3", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["steady_from_s"] == 1.2
    assert data["settling_time_s"] == pytest.approx(
        feeder_model.load("bfv").settling_time(49.0, 200.0), abs=2e-4)
    assert data["settled_within_run"] is True


def test_simulate_full_wave_schedule_above_the_limit_gives_both_reasons(capsys, tmp_path):
    """A full-wave supply on a schedule from 40 to 60 Hz: the bowl vibrates at 2 x 60 =
    120 Hz at the schedule's top, above bfv's 100 Hz limit; the one warning gives both
    reasons, comma-separated, then predict's note at 120 Hz. Bug: the reasons run together
    or joined by another separator."""
    status, _, predict_err = run_cli(capsys, "predict", "bfv", "--frequency", "120")
    note = predict_err.strip().split("warning: ", 1)[1]
    path = tmp_path / "schedule.csv"
    path.write_text("0,40,100\n0.005,60,100\n")
    status, _, err = run_cli(capsys, "simulate", "bfv", "--voltage", "100", "--waveform",
                             "full_wave", "--schedule", str(path), "--duration", "0.01",
                             "--json")
    assert status == 0
    assert err == ("feeder-model: warning: the schedule's top, the bowl's vibration at twice "
                   f"the drive frequency, {note}\n")


def test_simulate_at_exactly_50_samples_a_period_does_not_warn(capsys):
    """``--rate 2000`` for a 40 Hz sine: 2000 / 40 = 50 samples a period, the rule's bound
    itself (docs: 50 a period keeps the signals within 1e-3): no warning; 1999 Hz (49.98)
    warns. Bug: the bound's comparison (``<=`` for ``<``)."""
    status, _, err = run_cli(capsys, "simulate", "bfv", "--frequency", "40", "--rate", "2000",
                             "--duration", "0.02", "--json")
    assert (status, err) == (0, "")
    status, _, err = run_cli(capsys, "simulate", "bfv", "--frequency", "40", "--rate", "1999",
                             "--duration", "0.02", "--json")
    assert status == 0 and err.startswith("feeder-model: warning: 50.0 samples a period")
