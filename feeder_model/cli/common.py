"""Pieces shared by every ``feeder-model`` command module: arguments, loading, printing.

A command module exposes ``COMMANDS: tuple[Command, ...]`` and builds its arguments from the
helpers here (CONFIG, ``--set``, ``--json``); :mod:`feeder_model.cli.main` collects them. This
module imports nothing from the command modules, so there is no import cycle.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping, Optional, Sequence

from feeder_model.core.errors import FeederModelError
from feeder_model.files.config_files import (LoadedFile, parameters_from_file, parse_overrides,
                                             preset_names, read_node_parameters)
from feeder_model.model import FeederModel

PROG = "feeder-model"
#: Exit status for bad input (argparse's own status for usage errors).
EXIT_BAD_INPUT = 2


@dataclass(frozen=True)
class Command:
    """One subcommand of ``feeder-model``.

    Attributes
    ----------
    name : str
        The subcommand's name on the command line (``predict``).
    help : str
        One line for ``feeder-model --help`` (also the subcommand's description).
    add_arguments : callable
        ``add_arguments(parser)`` adds the subcommand's arguments to its sub-parser.
    run : callable
        ``run(args) -> int`` does the work and returns the exit status; it raises
        :class:`~feeder_model.core.errors.FeederModelError` for bad input (printed as one line,
        exit :data:`EXIT_BAD_INPUT`).
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def add_config_file_arguments(parser: argparse.ArgumentParser,
                              baseline: str = "params file") -> None:
    """CONFIG and ``--node``: which feeder of which params file."""
    presets = ", ".join(preset_names()) or "bfv, bft"
    parser.add_argument("config", metavar="CONFIG",
                        help=f"{baseline} (YAML) or preset name ({presets})")
    parser.add_argument("--node", metavar="NAME", default=None,
                        help="the feeder node of a params file with several: its fully "
                             "qualified name (/line1/feeder_a/feeder_model_node) or its "
                             "namespace (/line1/feeder_a); sections apply as ROS applies them "
                             "to that node")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG, ``--node``, ``--set`` and ``--json``, common to every subcommand on one feeder."""
    add_config_file_arguments(parser)
    parser.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                        default=[], help="override a parameter (repeatable), e.g. "
                                         "--set spring_angle_deg=100 --set spring_stiffness=35e4")
    add_json_argument(parser)


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json``: machine-readable output."""
    parser.add_argument("--json", action="store_true",
                        help="machine-readable JSON (SI units, zero-to-peak amplitudes)")


def add_predict_arguments(parser: argparse.ArgumentParser) -> None:
    """The config arguments plus ``--frequency HZ`` and ``--amplitude N``."""
    add_config_arguments(parser)
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ",
                        help="drive frequency (Hz)")
    parser.add_argument("--amplitude", type=float, default=None, metavar="N",
                        help="force amplitude of one magnet (N); default: magnet_force")


_warned: set = set()


def read_config(args: argparse.Namespace) -> LoadedFile:
    """The params file CONFIG read for the ``--node`` feeder (see
    :func:`~feeder_model.files.config_files.read_node_parameters`).

    Unknown keys that only sections for every node (``/**``) set belong to other nodes of a
    launch: one warning on stderr names them (once per file and node); an unknown key in
    the feeder's own section is an error.
    """
    loaded = read_node_parameters(args.config, getattr(args, "node", None))
    unknown = loaded.split.unknown_from_wildcard
    if unknown and (loaded.path, loaded.node) not in _warned:
        _warned.add((loaded.path, loaded.node))
        print(f"{PROG}: warning: {loaded.path}: ignoring keys for other nodes in sections for "
              f"every node: {', '.join(unknown)}", file=sys.stderr)
    return loaded


def model_from_args(args: argparse.Namespace,
                    overrides: Optional[Mapping] = None) -> FeederModel:
    """The model named by CONFIG (and ``--node``) with the overrides applied.

    Parameters
    ----------
    args : argparse.Namespace
        With ``config``, optionally ``node`` and ``overrides`` (``--set`` texts).
    overrides : Mapping, optional
        Parsed overrides to use instead of ``args.overrides`` (``{}`` for none).
    """
    if overrides is None:
        overrides = parse_overrides(getattr(args, "overrides", []))
    return FeederModel(parameters_from_file(read_config(args), overrides, "--set"))


def analysis_error(message: str) -> FeederModelError:
    """An :class:`~feeder_model.analysis.errors.AnalysisError` with ``message``, for a command's
    own argument checks. Imported when raised: a command module that imported it at the top
    would load the analysis toolkit (scipy.optimize, the face's every module) into every
    ``feeder-model`` run, ``predict`` included (0.5-1 s of each start-up)."""
    from feeder_model.analysis.errors import AnalysisError
    return AnalysisError(message)


def measurement_error(message: str) -> FeederModelError:
    """A :class:`~feeder_model.measurement.errors.MeasurementError` with ``message``, imported
    when raised (see :func:`analysis_error`: the measurement face loads scipy.signal)."""
    from feeder_model.measurement.errors import MeasurementError
    return MeasurementError(message)


def check_output_path(option: str, path: Optional[str]) -> None:
    """Refuse an output path that cannot be written, before any computing (one line naming
    the option, the path and the reason). None: no output asked for.

    Raises
    ------
    FeederModelError
        The directory does not exist or is not writable, or the path is a directory.
    """
    if path is None:
        return
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    reason = None
    if target.is_dir():
        reason = "is a directory"
    elif not directory.is_dir():
        reason = f"directory {str(directory)!r} does not exist"
    elif not os.access(directory, os.W_OK | os.X_OK) or (target.exists()
                                                          and not os.access(target, os.W_OK)):
        reason = "permission denied"
    if reason is not None:
        raise FeederModelError(f"{option}={str(path)!r}: cannot write: {reason}")


def warn_validity(model: FeederModel, frequency_hz: float) -> None:
    """The one warning (stderr) of a drive above the model's rigid-body validity limit, as
    every command that predicts at a drive frequency prints it."""
    from feeder_model.core.monitoring import validity_note
    note = validity_note(model.validity_limit_hz, frequency_hz, model.flexible)
    if note is not None:
        print(f"{PROG}: warning: {note}", file=sys.stderr)


class Progress:
    """A tqdm bar on stderr, shown only on a terminal (and only if tqdm is installed).

    Parameters
    ----------
    total : int
        Units of work.
    label : str
        The bar's description.
    wanted : bool
        False: no bar at all (e.g. a run too short to need one).
    unit : str
        What one unit of work is (``sample``, ``chunk``).
    """

    def __init__(self, total: int, label: str, wanted: bool, unit: str = "sample"):
        self._bar = None
        if not wanted:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            return
        self._bar = tqdm(total=total, desc=label, unit=unit, unit_scale=True,
                         file=sys.stderr, disable=None, leave=False)
        self._done = 0

    def __call__(self, done: int, total: int) -> None:
        if self._bar is not None:
            self._bar.update(done - self._done)
            self._done = done

    def close(self) -> None:
        """Remove the bar."""
        if self._bar is not None:
            self._bar.close()


def print_json(data) -> None:
    """Print ``data`` as indented JSON; NaN or infinity is a bug, so it raises."""
    print(json.dumps(data, indent=2, allow_nan=False))


def _is_number(text: str) -> bool:
    """Whether a table cell reads as a number (``%`` and spaces aside); empty counts too."""
    if text == "":
        return True
    try:
        float(text.replace("%", "").replace(" ", ""))
    except ValueError:
        return False
    return True


def format_table(headers: Sequence[str], rows: Sequence[Sequence], title: str = "") -> str:
    """A plain text table: text columns left-aligned, number columns right-aligned.

    Parameters
    ----------
    headers : sequence of str
        Column headers (a number column's header is right-aligned too).
    rows : sequence of sequences
        Cells; floats print as ``%.6g``, anything else with ``str``. A column is a number
        column when every cell in it reads as a number (or is empty).
    title : str, optional
        A line above the table.
    """
    def cell(value):
        return f"{value:.6g}" if isinstance(value, float) else str(value)

    text_rows = [[cell(v) for v in row] for row in rows]
    widths = [max([len(h)] + [len(r[i]) for r in text_rows]) for i, h in enumerate(headers)]
    right = [bool(text_rows) and all(_is_number(r[i]) for r in text_rows)
             for i in range(len(headers))]

    def line(cells):
        return "  ".join(c.rjust(w) if a else c.ljust(w)
                         for c, w, a in zip(cells, widths, right)).rstrip()

    lines = [title] if title else []
    lines.append(line(headers))
    lines.append("  ".join("-" * w for w in widths))
    lines.extend(line(r) for r in text_rows)
    return "\n".join(lines)
