"""The ``feeder-model`` command line: the parser and :func:`main`. No physics here.

Every subcommand takes CONFIG (a params file or a preset name: ``bfv``, ``bft``), repeatable
``--set KEY=VALUE`` overrides and ``--json``. Bad input prints one line
``feeder-model: error: ...`` naming the key and value, and exits with status 2.

Adding commands
---------------
Subcommands live in command modules, one per command group, listed in
:data:`COMMAND_MODULES`. To add a group:

1. Create ``feeder_model/cli/<group>.py``. Import shared helpers from
   :mod:`feeder_model.cli.common` only (``Command``, ``add_config_arguments``,
   ``model_from_args``, ``print_json``, ``format_table``, ...); never from this module or from
   another command module, and nothing under :mod:`feeder_model.analysis` (or any other core
   module) may import :mod:`feeder_model.cli`.
2. End it with ``COMMANDS: tuple[Command, ...] = (Command(name, help, add_arguments, run),
   ...)``; ``run(args) -> int`` raises :class:`~feeder_model.core.errors.FeederModelError` for
   bad input. Import heavy dependencies (matplotlib, scipy.optimize) inside ``run``.
3. Append ``"feeder_model.cli.<group>"`` to :data:`COMMAND_MODULES` below and its command
   names to the expected list in ``tests/test_cli_package.py``.

The modules are imported unconditionally: a broken import fails loudly (an ImportError
traceback), it never silently removes a subcommand. Names must be unique across modules.

(The package :mod:`feeder_model.cli` re-exports :func:`main`, which shadows this submodule's
name as an attribute of the package: reach the module with
``importlib.import_module("feeder_model.cli.main")``.)
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Optional, Sequence

from feeder_model import __version__
from feeder_model.cli.common import EXIT_BAD_INPUT, PROG, Command
from feeder_model.core.errors import FeederModelError

#: The command modules, in the order their subcommands appear in ``--help``.
COMMAND_MODULES: tuple = (
    "feeder_model.cli.core_commands",
    "feeder_model.cli.analysis_commands",
    "feeder_model.cli.convey",
    "feeder_model.cli.simulate",
    "feeder_model.cli.tolerance_commands",
    "feeder_model.cli.supply",
    "feeder_model.cli.station",
    "feeder_model.cli.identify",
    "feeder_model.cli.bowl",
    "feeder_model.cli.assembly",
    "feeder_model.cli.view",
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def commands() -> tuple:
    """Every :class:`~feeder_model.cli.common.Command`, in :data:`COMMAND_MODULES` order.

    Raises
    ------
    ImportError
        If a command module does not import (deliberately not caught).
    RuntimeError
        If two modules define the same command name, or a module has no ``COMMANDS``.
    """
    found: dict = {}
    for module_name in COMMAND_MODULES:
        module = importlib.import_module(module_name)
        module_commands = getattr(module, "COMMANDS", None)
        if not isinstance(module_commands, tuple) or not all(
                isinstance(c, Command) for c in module_commands):
            raise RuntimeError(f"{module_name}.COMMANDS must be a tuple of Command")
        for command in module_commands:
            if command.name in found:
                raise RuntimeError(f"{module_name}: command {command.name!r} is defined twice")
            found[command.name] = command
    return tuple(found.values())


def build_parser(only: Optional[str] = None) -> argparse.ArgumentParser:
    """The argument parser with every subcommand of :func:`commands`.

    Parameters
    ----------
    only : str, optional
        A command's name: only that subcommand gets its arguments, the others their name and
        help (what ``feeder-model --help`` lists). Some commands' arguments import their
        toolkit for the defaults they show (``tune``: the analysis toolkit, scipy.optimize);
        a run of one command need not pay for every other's (``main`` passes the command
        it runs).
    """
    parser = _Parser(prog=PROG, description="Elastodynamic model of vibratory bowl feeders "
                                            "(Mucchi, Di Gregorio, Dalpiaz 2013).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for command in commands():
        sub_parser = sub.add_parser(command.name, help=command.help, description=command.help)
        if only is None or command.name == only:
            command.add_arguments(sub_parser)
        sub_parser.set_defaults(_run=command.run)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``feeder-model`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    names = {command.name for command in commands()}
    parser = build_parser(only=argv[0] if argv and argv[0] in names else None)
    args = parser.parse_args(argv)
    try:
        return args._run(args)
    except FeederModelError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # Output piped into `head` and closed early: stop quietly (Python docs' recipe).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
