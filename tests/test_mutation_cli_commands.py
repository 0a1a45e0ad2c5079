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


# ----------------------------------------------------------------------- modes, predict
def _header(out, first):
    """The header cells (split at runs of two or more spaces) of the table starting ``first``."""
    import re
    line = next(line for line in out.splitlines() if line.startswith(first))
    return re.split(r"\s{2,}", line.strip())


def _cells(out, label):
    """The cells of the row whose first cell is ``label``."""
    import re
    line = next(line for line in out.splitlines() if line.startswith(label + "  "))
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
