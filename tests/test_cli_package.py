"""The command line is a package of command modules with no import cycle (issue 9).

Each test names the regression it catches: a command module that no longer imports, a
subcommand silently dropped (the old ``try: import ... except ImportError`` turned a broken
import into "invalid choice"), and the analysis package importing the CLI again (the cycle).
"""

import importlib
import subprocess
import sys

import pytest

from feeder_model.cli.common import Command

CLI_MAIN = importlib.import_module("feeder_model.cli.main")  # the module, not main()

EXPECTED_COMMANDS = ("modes", "predict", "sweep", "validate", "compare", "sensitivity", "tune",
                     "calibrate", "impact-stiffness", "convey", "simulate", "tolerance", "retune",
                     "supply", "station", "identify", "bowl", "assembly", "view")


def test_every_command_module_imports_and_exposes_a_tuple_of_commands():
    """Catches a command module that fails to import or lacks COMMANDS (tuple of Command)."""
    for name in CLI_MAIN.COMMAND_MODULES:
        module = importlib.import_module(name)
        assert isinstance(module.COMMANDS, tuple) and module.COMMANDS, name
        assert all(isinstance(c, Command) for c in module.COMMANDS), name


def test_the_command_list_is_exactly_the_expected_names():
    """Catches a subcommand lost (or duplicated) when a module is added or split.

    Modules appended to COMMAND_MODULES by later work (simulate, convey) extend the list: their
    names must be added here too, so a missing one is noticed.
    """
    names = tuple(c.name for c in CLI_MAIN.commands())
    assert names[:len(EXPECTED_COMMANDS)] == EXPECTED_COMMANDS
    assert len(set(names)) == len(names)
    parser = CLI_MAIN.build_parser()
    choices = parser._subparsers._group_actions[0].choices  # argparse's sub-parser map
    assert tuple(choices) == names


def test_a_broken_command_module_fails_loudly(monkeypatch):
    """Catches an ImportError swallowed again: the parser must not build without a module."""
    monkeypatch.setattr(CLI_MAIN, "COMMAND_MODULES",
                        CLI_MAIN.COMMAND_MODULES + ("feeder_model.cli.no_such_module",))
    with pytest.raises(ImportError):
        CLI_MAIN.build_parser()


def test_two_modules_defining_one_name_is_an_error(monkeypatch):
    """Catches a later module silently replacing an existing command of the same name."""
    monkeypatch.setattr(CLI_MAIN, "COMMAND_MODULES",
                        CLI_MAIN.COMMAND_MODULES + ("feeder_model.cli.core_commands",))
    with pytest.raises(RuntimeError, match="defined twice"):
        CLI_MAIN.commands()


@pytest.mark.slow
def test_python_dash_m_lists_every_subcommand():
    """Catches ``python -m feeder_model.cli`` seeing fewer commands than the console script."""
    proc = subprocess.run([sys.executable, "-m", "feeder_model.cli", "--help"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for name in EXPECTED_COMMANDS:
        assert f"    {name}" in proc.stdout, name


HEAVY_TOOLKITS = ("feeder_model.analysis", "feeder_model.measurement", "feeder_model.studies",
                  "scipy.optimize", "scipy.signal", "matplotlib")


def test_a_predict_run_loads_no_other_commands_toolkit():
    """``feeder-model predict`` in a fresh interpreter loads neither the analysis toolkit nor
    lab identification, tolerance studies or matplotlib (each CLI run paid ~1 s of CPU for
    them: a command module importing an error class from a package's face, ``tune``'s
    arguments importing the tuner for their defaults). Bugs: a module-level import of
    ``feeder_model.analysis.errors`` or ``feeder_model.measurement.errors`` in a command
    module, every subcommand's arguments built for a run of one."""
    code = ("import contextlib, importlib, io, sys\n"
            "main = importlib.import_module('feeder_model.cli.main').main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    status = main(['predict', 'bfv', '--frequency', '50'])\n"
            f"heavy = {HEAVY_TOOLKITS!r}\n"
            "print(status, sorted(m for m in sys.modules if m.startswith(heavy)))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split(None, 1) == ["0", "[]\n"]


def test_the_command_run_gets_its_own_arguments_and_help_lists_all(capsys):
    """A run of ``tune`` still parses tune's own options with their documented defaults, and
    ``--help`` still lists every command. Bugs: the selected command built without its
    arguments, the others dropped from the list."""
    parser = CLI_MAIN.build_parser(only="tune")
    args = parser.parse_args(["tune", "bfv", "--band", "45", "55"])
    assert args.band == [45.0, 55.0] and args.command == "tune"
    with pytest.raises(SystemExit):
        parser.parse_args(["--help"])
    listed = capsys.readouterr().out
    assert all(f"    {name}" in listed for name in EXPECTED_COMMANDS)
