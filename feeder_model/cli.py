"""The ``feeder-model`` command line: parse, call the core, print. No physics here.

Every subcommand takes CONFIG (a params file or a preset name: ``bfv``, ``bft``), repeatable
``--set KEY=VALUE`` overrides and ``--json``. Bad input prints one line
``feeder-model: error: ...`` naming the key and value, and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Callable, Optional, Sequence

from . import __version__
from .config_files import parse_overrides, preset_names
from .errors import FeederModelError
from .matrices import COORDINATE_UNITS, COORDINATES
from .model import FeederModel, load
from .outputs import ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS, FLOOR_FORCE_UNITS

PROG = "feeder-model"
EXIT_BAD_INPUT = 2

#: Subcommand registry: name -> (help, add_arguments(parser), run(args) -> int).
COMMANDS: dict = {}


def command(name: str, help_text: str, add_arguments: Callable[[argparse.ArgumentParser], None]):
    """Register ``run(args)`` as subcommand ``name``."""
    def register(run):
        COMMANDS[name] = (help_text, add_arguments, run)
        return run
    return register


# ----------------------------------------------------------------------- shared pieces
def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG, ``--set`` and ``--json``, common to every subcommand on one feeder."""
    presets = ", ".join(preset_names()) or "bfv, bft"
    parser.add_argument("config", metavar="CONFIG",
                        help=f"params file (YAML) or preset name ({presets})")
    parser.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                        default=[], help="override a parameter (repeatable), e.g. "
                                         "--set spring_angle_deg=100")
    add_json_argument(parser)


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true",
                        help="machine-readable JSON (SI units, zero-to-peak amplitudes)")


def model_from_args(args: argparse.Namespace) -> FeederModel:
    """The model named by CONFIG with the ``--set`` overrides applied."""
    return load(args.config, parse_overrides(args.overrides))


def print_json(data) -> None:
    print(json.dumps(data, indent=2, allow_nan=False))


def format_table(headers: Sequence[str], rows: Sequence[Sequence], title: str = "") -> str:
    """A plain text table; floats in ``%.6g``."""
    def cell(value):
        if isinstance(value, float):
            return f"{value:.6g}"
        return str(value)
    text_rows = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in text_rows)) if text_rows else len(h)
              for i, h in enumerate(headers)]
    lines = [title] if title else []
    lines.append("  ".join(h.ljust(w) for h, w in zip(headers, widths)))
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in text_rows)
    return "\n".join(lines)


# ----------------------------------------------------------------------- modes
def modes_data(model: FeederModel) -> dict:
    """The JSON shape of ``feeder-model modes --json``."""
    shapes = model.mode_shapes
    return {
        "natural_frequencies_hz": list(model.natural_frequencies),
        "mode_shapes": [{k: float(shapes[i, j]) for i, k in enumerate(COORDINATES)}
                        for j in range(shapes.shape[1])],
        "modal_masses": [float(m) for m in model.modal_masses],
    }


@command("modes", "natural frequencies, mode shapes (zb = 1) and modal masses",
         add_config_arguments)
def run_modes(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    data = modes_data(model)
    if args.json:
        print_json(data)
        return 0
    headers = ["", *(f"mode {j + 1}" for j in range(3))]
    rows = [["f_n [Hz]", *data["natural_frequencies_hz"]]]
    rows += [[f"{k} [{u}]", *(float(model.mode_shapes[i, j]) for j in range(3))]
             for i, (k, u) in enumerate(zip(COORDINATES, COORDINATE_UNITS))]
    rows.append(["M_j [kg]", *data["modal_masses"]])
    print(format_table(headers, rows, f"{args.config}: {model.params.architecture} feeder, "
                                      "mode shapes normalized to zb = 1"))
    return 0


# ----------------------------------------------------------------------- predict
def add_predict_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ",
                        help="drive frequency (Hz)")
    parser.add_argument("--amplitude", type=float, default=None, metavar="N",
                        help="force amplitude of one magnet (N); default: magnet_force")


@command("predict", "steady-state response at one drive frequency", add_predict_arguments)
def run_predict(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    prediction = model.predict(args.frequency, args.amplitude)
    data = prediction.to_dict()
    if args.json:
        print_json(data)
        return 0
    g = 9.80665
    print(f"{args.config}: {model.params.architecture} feeder at {prediction.frequency_hz:g} Hz, "
          f"{prediction.magnet_force_n:g} N per magnet (zero-to-peak amplitudes)")
    print("natural frequencies [Hz]: " + ", ".join(f"{f:.2f}" for f in model.natural_frequencies))
    print()
    rows = [[k, u, data["displacement"][k], data["phase_deg"][k]]
            for k, u in zip(COORDINATES, COORDINATE_UNITS)]
    print(format_table(["coordinate", "unit", "amplitude", "phase [deg]"], rows))
    print()
    rows = [[k, u, data["acceleration"][k],
             f"{data['acceleration'][k] / g:.3g} g" if u == "m/s^2" else ""]
            for k, u in zip(ACCELERATION_KEYS, ACCELERATION_UNITS)]
    print(format_table(["acceleration", "unit", "amplitude", ""], rows))
    print()
    rows = [[k, u, data["floor_force"][k]] for k, u in zip(FLOOR_FORCE_KEYS, FLOOR_FORCE_UNITS)]
    print(format_table(["floor force", "unit", "amplitude"], rows))
    return 0


# ----------------------------------------------------------------------- entry point
class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    _load_optional_commands()
    parser = _Parser(prog=PROG, description="Elastodynamic model of vibratory bowl feeders "
                                            "(Mucchi, Di Gregorio, Dalpiaz 2013).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, (help_text, add_arguments, _run) in COMMANDS.items():
        add_arguments(sub.add_parser(name, help=help_text, description=help_text))
    return parser


def _load_optional_commands() -> None:
    """Import modules that register further subcommands (analysis tools), if present."""
    try:
        from .analysis import cli_commands  # noqa: F401  (registers on import)
    except ImportError as exc:
        if "cli_commands" not in str(exc) and "analysis" not in str(exc):
            raise


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``feeder-model`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _help, _add, run = COMMANDS[args.command]
    try:
        return run(args)
    except FeederModelError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # Output piped into `head` and closed early: stop quietly (Python docs' recipe).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    # Run as `python -m feeder_model.cli`, this file is `__main__`, a second copy of the module:
    # the analysis commands register in `feeder_model.cli`, so run that one's main.
    from feeder_model.cli import main as _package_main
    sys.exit(_package_main())
