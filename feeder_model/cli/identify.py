"""``feeder-model identify``: modal parameters from lab data, the measured-data file of
``calibrate``.

Reads an impact series or a drive sweep (CSV, UFF dataset 58, ROS 2 bag) or measured FRFs
(UFF), estimates H1 FRFs with coherence, identifies the modes (sdypy-EMA's LSCF with a
stabilisation check, then LSFD), with ``--config`` of a flexible feeder its bowl modes too
(100-500 Hz, numbered as the model's: ``bowl_modes_hz``, which ``calibrate --bowl-modes``
fits), and writes, on request, the measured-data file and a figure of the stabilisation
diagram and the measured and fitted FRFs.
Parse, call, print: the work is in :mod:`feeder_model.measurement`.
"""

from __future__ import annotations

import argparse
import math
import sys

from feeder_model.cli.common import (PROG, Command, add_json_argument, format_table,
                                     measurement_error, print_json)

RESPONSE_HELP = ("QUANTITY=CHANNEL (repeatable): QUANTITY one of base_vertical, bowl_vertical, "
                 "base_tangential, bowl_tangential, rim_vertical, rim_tangential, rim_radial "
                 "(a flexible bowl's rim); CHANNEL a CSV column name, a UFF record's "
                 "ID line 1, or a bag's TOPIC/FIELD (e.g. "
                 "/simulation/bowl_acceleration/accel.linear.z)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("data", metavar="DATA",
                        help="lab data: .csv (time series, header 'name [unit]' with a time "
                             "column), .uff/.unv (dataset 58 time series or FRFs) or .mcap "
                             "(ROS 2 bag)")
    parser.add_argument("--excitation", required=True, metavar="CHANNEL",
                        help="the force channel (N); for UFF FRFs the reference node")
    parser.add_argument("--response", dest="responses", action="append", required=True,
                        metavar="QUANTITY=CHANNEL", help=RESPONSE_HELP)
    parser.add_argument("--out", metavar="FILE.yaml",
                        help="write the measured-data file that feeder-model calibrate reads")
    parser.add_argument("--plot", metavar="PATH",
                        help="write a PNG of the stabilisation diagram and the measured and "
                             "fitted FRFs with coherence")
    parser.add_argument("--segment", type=float, default=None, metavar="S",
                        help="Welch segment length (s): the line spacing is 1/S; default the "
                             "longest up to 16 s that tiles the record with 5 or more averages")
    parser.add_argument("--band", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                        help="analysis band (Hz); default the excited part of 2-100 Hz below "
                             "0.4 x the sample rate")
    parser.add_argument("--config", default=None, metavar="CONFIG",
                        help="a params file or preset of the feeder: each of its modes is "
                             "looked for among the stable poles within 25%% of its natural "
                             "frequency (default: the most persistent poles, numbered from "
                             "mode 1) and its sensor radii give the ratios with rotations; a "
                             "flexible bowl's modes (e.g. bfv_flexible) are looked for too, "
                             "100-500 Hz, and written as bowl_modes_hz")
    parser.add_argument("--bowl-band", type=float, nargs=2, default=None,
                        metavar=("LOW", "HIGH"),
                        help="band of the flexible bowl's modes (Hz); default from 100 Hz (or "
                             "below the model's lowest bowl mode) to 500 Hz, within the "
                             "excited band; without a flexible --config every stable mode in "
                             "it is a bowl mode")
    parser.add_argument("--base-sensor-radius", type=float, default=None, metavar="M",
                        help="radius of the base's tangential sensor (m), for theta_b ratios")
    parser.add_argument("--bowl-sensor-radius", type=float, default=None, metavar="M",
                        help="radius of the bowl's tangential sensor (m), for theta_p ratios")
    add_json_argument(parser)


def parse_responses(texts) -> dict:
    """``QUANTITY=CHANNEL`` texts -> ``{quantity: channel}``; one line per mistake."""
    responses = {}
    for text in texts:
        quantity, sep, channel = text.partition("=")
        quantity, channel = quantity.strip(), channel.strip()
        if not sep or not quantity or not channel:
            raise measurement_error(f"--response {text!r}: expected QUANTITY=CHANNEL, e.g. "
                                   "bowl_vertical=bowl_acc")
        if quantity in responses:
            raise measurement_error(f"--response {quantity}: given twice")
        responses[quantity] = channel
    return responses


def _format(value, spec):
    return "-" if value is None else format(value, spec)


def run(args: argparse.Namespace) -> int:
    """``feeder-model identify``."""
    from feeder_model.files.measured_data import write_measured
    from feeder_model.measurement import identify, read_data
    responses = parse_responses(args.responses)
    nominal, base_radius, bowl_radius = None, args.base_sensor_radius, args.bowl_sensor_radius
    bowl_model = []
    if args.config is not None:
        from feeder_model.model import load
        model = load(args.config)
        nominal = model.natural_frequencies[:3]
        if model.flexible:
            modes = model.bowl_modes(max_frequency_hz=1000.0)
            nominal = tuple(m.frequency_hz for m in modes if m.kind == "feeder")
            bowl_model = [m for m in modes if m.kind == "bowl"]
        base_radius = base_radius or model.params.base_sensor_radius_m
        bowl_radius = bowl_radius or model.params.bowl_sensor_radius_m
    record = read_data(args.data, [args.excitation] + list(responses.values()))
    for warning in getattr(record, "warnings", ()):
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    result = identify(record, args.excitation, responses, band_hz=args.band,
                      segment_s=args.segment, nominal_frequencies_hz=nominal,
                      base_sensor_radius=base_radius, bowl_sensor_radius=bowl_radius,
                      bowl_frequencies_hz=([m.frequency_hz for m in bowl_model]
                                           if bowl_model else None),
                      bowl_band_hz=args.bowl_band)
    found = sum(f is not None for f in result.natural_frequencies_hz)
    if nominal is None and len(result.modes) < 3:
        print(f"{PROG}: warning: {len(result.modes)} mode(s) in the band, numbered from mode 1; "
              "give --config to number them by a model's natural frequencies", file=sys.stderr)
    files = {}
    if args.out:
        comment = (f"Measured data identified by feeder-model identify from {args.data}\n"
                   f"(excitation {args.excitation}; {found} of 3 modes resolved"
                   f"{_bowl_comment(result, args.config)}).\n"
                   "Read by: feeder-model calibrate CONFIG --measured THIS_FILE"
                   + (" [--bowl-modes]" if result.bowl_modes_hz else ""))
        files["measured"] = str(write_measured(args.out, result.measured_document(), comment))
    if args.plot:
        from feeder_model.analysis.toolkit_plots import plot_identification
        files["plot"] = str(plot_identification(result, args.plot))
    if args.json:
        data = result.to_dict()
        data["files"] = files
        print_json(data)
        return 0
    rows = []
    coherence = result.coherence_at_modes()
    for j in range(3):
        fn, zeta, coh = (result.natural_frequencies_hz[j], result.damping_ratios[j],
                         coherence[j])
        known = [c for c in (coh or {}).values() if c is not None and math.isfinite(c)]
        rows.append([j + 1, _format(fn, ".4f"), _format(zeta, ".4f"),
                     _format(max(known) if known else None, ".3f")])
    print(format_table(["mode", "frequency (Hz)", "damping ratio", "best coherence"], rows,
                       title=f"Modes identified from {args.data} "
                             f"(lines {result.frequency_hz[1] - result.frequency_hz[0]:.4g} Hz"
                             f", band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz)"))
    for mode in result.modes:
        if not mode.resolved:
            print(f"not resolved: {mode.natural_frequency_hz:.4g} Hz: {mode.reason}")
    for line in result.missing:
        print(f"not found: {line}")
    if result.mode_ratios:
        print()
        print(format_table(["mode", "ratio", "value"],
                           [[r["mode"], r["ratio"], f"{r['value']:.4g}"]
                            for r in result.mode_ratios], title="Mode-shape ratios"))
    _print_bowl(result, bowl_model)
    for kind, path in files.items():
        print(f"{kind}: {path}")
    return 0


def _bowl_comment(result, config) -> str:
    """The measured file's note on its bowl modes."""
    if result.bowl is None:
        return ""
    found = sum(f is not None for f in result.bowl_modes_hz)
    return f"; {found} bowl modes, numbered as {config or 'ascending'}'s bowl modes"


def _print_bowl(result, bowl_model) -> None:
    """The bowl modes' table, numbered as the model's (with its frequency and harmonic n)."""
    bowl = result.bowl
    if bowl is None:
        return
    rows = []
    for mode in bowl.modes:
        model = bowl_model[mode.number - 1] if mode.number <= len(bowl_model) else None
        rows.append([mode.number, f"{mode.natural_frequency_hz:.4f}",
                     f"{mode.damping_ratio:.4f}", "yes" if mode.resolved else mode.reason,
                     _format(None if model is None else model.frequency_hz, ".4f"),
                     "-" if model is None else model.harmonic])
    band = "not searched" if bowl.band_hz is None else \
        f"band {bowl.band_hz[0]:.4g}-{bowl.band_hz[1]:.4g} Hz"
    scale = "" if bowl.scale is None else f", measured/model x {bowl.scale:.4f}"
    print()
    print(format_table(["bowl mode", "frequency (Hz)", "damping ratio", "resolved",
                        "model (Hz)", "n"], rows, title=f"Bowl modes ({band}{scale})"))
    for line in bowl.missing:
        print(f"not found: {line}")


COMMANDS: tuple = (
    Command("identify", "modal parameters (frequencies, damping, mode-shape ratios) from lab "
                        "data (CSV, UFF 58, ROS 2 bag); writes calibrate's measured-data file",
            add_arguments, run),
)
