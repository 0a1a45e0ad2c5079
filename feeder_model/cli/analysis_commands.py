"""The analysis subcommands of ``feeder-model``: sweep, validate, compare, sensitivity, tune,
calibrate, impact-stiffness.

Listed in :data:`COMMANDS` (collected by :mod:`feeder_model.cli.main`). Parsing and printing
only: the work is done by the modules of :mod:`feeder_model.analysis`, imported inside each
``run`` so that ``--help`` stays fast. ``--json`` output is SI and zero-to-peak unless a key
ends in ``_pp``; plain output is readable tables.
"""

from __future__ import annotations

import argparse
import sys
import textwrap

from feeder_model.cli.common import (PROG, Command, add_config_arguments, add_config_file_arguments,
                                     add_json_argument, analysis_error, check_output_path,
                                     format_table, model_from_args, print_json)
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.monitoring import validity_note
from feeder_model.core.outputs import (ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS,
                                       FLOOR_FORCE_UNITS)
from feeder_model.files.config_files import parse_overrides
from feeder_model.model import load

_UNITS = dict(zip(ACCELERATION_KEYS + FLOOR_FORCE_KEYS, ACCELERATION_UNITS + FLOOR_FORCE_UNITS),
              rim_vertical="m/s^2", rim_tangential="m/s^2", rim_radial="m/s^2")


def _raw(parser: argparse.ArgumentParser, *parts: str) -> None:
    """Set a pre-formatted epilog from text blocks (each dedented on its own)."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = "\n".join(textwrap.dedent(p).strip("\n") for p in parts).strip()


def _file_format(doc: str, end: str = "") -> str:
    """The example block after ``::`` in a module docstring."""
    block = doc.split("::", 1)[1]
    if end:
        block = block.split(end, 1)[0]
    return textwrap.dedent(block).strip("\n")


def _pct(value) -> str:
    if value is None:
        return ""
    return "0.0 %" if abs(value) < 5e-4 else f"{100 * value:+.1f} %"


# ----------------------------------------------------------------------- sweep
def _sweep_arguments(parser):
    add_config_arguments(parser)
    parser.add_argument("--start", type=float, required=True, metavar="HZ",
                        help="first drive frequency (Hz)")
    parser.add_argument("--stop", type=float, required=True, metavar="HZ",
                        help="last drive frequency (Hz)")
    parser.add_argument("--points", type=int, default=2001, metavar="N",
                        help="number of frequencies (default 2001)")
    parser.add_argument("--log", action="store_true", help="logarithmic spacing")
    parser.add_argument("--amplitude", type=float, default=None, metavar="N",
                        help="force amplitude of one magnet (N); default: magnet_force")
    parser.add_argument("--csv", metavar="FILE", help="write every quantity as CSV "
                                                      "(header row 'name [unit]')")
    parser.add_argument("--plot", metavar="FILE.png", help="write a PNG plot")
    _raw(parser, """
        Every response quantity across the band (zero-to-peak, SI): displacement amplitude and
        phase of zb, theta_b, zp, theta_p; the six accelerations; the floor forces. The CSV has
        one header row 'name [unit]'; its mode_marker column holds j on the row nearest to
        natural frequency j. Example:
          feeder-model sweep bfv --start 1 --stop 200 --points 20000 --log --plot sweep.png
        """)


def run_sweep_command(args) -> int:
    from feeder_model.analysis.sweep import run_sweep
    model = model_from_args(args)
    result = run_sweep(model, args.start, args.stop, args.points, args.log, args.amplitude)
    note = validity_note(model.validity_limit_hz, float(result.frequency_hz[-1]),
                         model.flexible)
    if note is not None:
        print(f"{PROG}: warning: the band's top, {note}", file=sys.stderr)
    files = {}
    if args.csv:
        files["csv"] = str(result.write_csv(args.csv))
    if args.plot:
        from feeder_model.analysis.toolkit_plots import plot_sweep
        title = f"{args.config}: {model.params.architecture} feeder"
        files["plot"] = str(plot_sweep(result, args.plot, title))
    if args.json:
        data = result.to_dict()
        data["files"] = files
        print_json(data)
        return 0
    f = result.frequency_hz
    print(f"{args.config}: {model.params.architecture} feeder, {len(f)} frequencies "
          f"{f[0]:g}-{f[-1]:g} Hz ({result.spacing}), {result.sweep.magnet_force_n:g} N per "
          "magnet (zero-to-peak amplitudes)")
    rows = [[f"mode {j + 1}", fn, "yes" if j + 1 in result.modes_in_band else "no"]
            for j, fn in enumerate(result.natural_frequencies_hz)]
    print(format_table(["", "f_n [Hz]", "in band"], rows))
    print()
    rows = []
    for key, (fp, value) in result.peaks.items():
        rows.append([key, _UNITS[key], value, fp])
    print(format_table(["quantity", "unit", "peak", "at [Hz]"], rows, "peaks over the band"))
    for kind, path in files.items():
        print(f"wrote {kind}: {path}")
    return 0


# ----------------------------------------------------------------------- validate
def _validate_arguments(parser):
    parser.add_argument("--out", metavar="DIR",
                        help="write DIR/validation.md and the PNG figures")
    parser.add_argument("--figures", metavar="DIR",
                        help="put the figures in DIR instead (linked by relative path)")
    add_json_argument(parser)
    _raw(parser, """
        Reproduces the paper's Table 4 (natural frequencies), Table 5 (mode shapes), Table 6
        (operating accelerations), the section-4 floor forces (nominal and phi_z = 100 deg) and
        both design studies, for the BFT and BFV presets, side by side with the paper's
        numbers. Accelerations and floor forces are compared peak-to-peak (the reading the
        paper's numbers support); tangential accelerations at r_m (base) and r_p (bowl).
        Without --out the Markdown is printed (without figures).
        """)


def run_validate(args) -> int:
    from feeder_model.analysis.validation import validate
    report = validate()
    files = {}
    if args.figures and not args.out:
        raise analysis_error("validate: --figures needs --out DIR for the Markdown")
    if args.out:
        files = {k: str(v) for k, v in report.write(args.out, args.figures).items()}
    if args.json:
        data = report.to_dict()
        data["files"] = files
        print_json(data)
        return 0
    if files:
        print("\n".join(f"- {line}" for line in report.findings))
        print()
        for kind, path in files.items():
            print(f"wrote {kind}: {path}")
    else:
        print(report.to_markdown())
    return 0


# ----------------------------------------------------------------------- compare
def _compare_arguments(parser):
    add_config_file_arguments(parser, "baseline params file")
    parser.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                        default=[], help="modified design: set a parameter (repeatable)")
    parser.add_argument("--scale", dest="scales", metavar="KEY=FACTOR", action="append",
                        default=[], help="modified design: multiply a parameter (repeatable), "
                                         "e.g. --scale base_mass=2 for +100 %%")
    parser.add_argument("--frequency", type=float, metavar="HZ", help="drive frequency (Hz)")
    parser.add_argument("--amplitude", type=float, default=None, metavar="N",
                        help="force amplitude of one magnet (N); default: each design's "
                             "magnet_force")
    parser.add_argument("--paper-study", choices=("spring-angle", "mass-stiffness"),
                        help="rerun one of the paper's BFV design studies (at 49 Hz) and "
                             "compare with its stated outcome")
    add_json_argument(parser)
    _raw(parser, """
        Baseline (CONFIG as is) vs modified (CONFIG with --set / --scale): natural frequencies,
        mode 3 and its ratios zp/zb and theta_p/theta_b (the paper's measure of how much the
        bowl's motion is amplified relative to the base's), accelerations and floor forces
        (zero-to-peak), and the change of each. A --scale factor multiplies the value itself
        (also for angles). Examples:
          feeder-model compare bfv --frequency 49 --set spring_angle_deg=100
          feeder-model compare bfv --frequency 49 --scale base_mass=2 --scale base_inertia=2 \\
              --scale spring_stiffness=1.5
          feeder-model compare bfv --paper-study mass-stiffness
        """)


def _print_comparison(comparison, title):
    changes = comparison.parameter_changes
    print(title)
    if changes:
        rows = [[k, v["baseline"], v["modified"]] for k, v in changes.items()]
        print(format_table(["parameter", "baseline", "modified"], rows))
    print()
    rows = [[n, u, b, m, d, _pct(r)] for n, u, b, m, d, r in comparison.rows()]
    print(format_table(["quantity", "unit", "baseline", "modified", "change", "change %"], rows,
                       f"at {comparison.baseline.frequency_hz:g} Hz (zero-to-peak amplitudes)"))


def run_compare(args) -> int:
    from feeder_model.analysis.comparison import compare_changes, parse_scales
    from feeder_model.analysis.design_studies import paper_study
    model = model_from_args(args, {})
    if args.paper_study:
        if args.overrides or args.scales or args.frequency is not None or args.amplitude:
            raise analysis_error("--paper-study: the study defines the changes and the drive "
                                "(49 Hz); do not combine it with --set, --scale, --frequency "
                                "or --amplitude")
        if model.params != load("bfv").params:
            raise analysis_error(f"--paper-study {args.paper_study}: the paper's design studies "
                                f"are on its BFV; CONFIG must be the bfv preset (got "
                                f"{args.config!r}, which differs); use --set/--scale for "
                                "what-ifs on other feeders")
        study = paper_study(args.paper_study, model)
        if args.json:
            print_json(study.to_dict())
            return 0
        _print_comparison(study.comparison, f"{args.config}: paper design study "
                                            f"'{study.name}': {study.title}")
        print()
        rows = [[c.quantity, c.unit, c.paper, c.model, _pct(c.relative_difference),
                 c.convention] for c in study.checks]
        print(format_table(["paper's stated outcome", "unit", "paper", "model", "difference",
                            "convention"], rows, "the paper vs the model"))
        print()
        for note in study.notes:
            print(textwrap.fill(note, 100, initial_indent="- ", subsequent_indent="  "))
        return 0
    if args.frequency is None:
        raise analysis_error("compare: --frequency HZ is required (or use --paper-study)")
    comparison = compare_changes(model, args.frequency, parse_overrides(args.overrides),
                                 parse_scales(args.scales), args.amplitude)
    if args.json:
        print_json(comparison.to_dict())
        return 0
    _print_comparison(comparison, f"{args.config}: baseline vs modified design")
    return 0


# ----------------------------------------------------------------------- sensitivity
def _sensitivity_arguments(parser):
    from feeder_model.cli.tolerance_commands import add_global_sensitivity_arguments
    add_config_arguments(parser)
    parser.add_argument("--frequency", type=float, default=None, metavar="HZ",
                        help="drive frequency (Hz); required without --global")
    parser.add_argument("--amplitude", type=float, default=None, metavar="N",
                        help="force amplitude of one magnet (N); default: magnet_force")
    add_global_sensitivity_arguments(parser)
    parser.add_argument("--step", type=float, default=1e-4, metavar="H",
                        help="log-space finite-difference step (default 1e-4)")
    _raw(parser, """
        Normalized sensitivities S = d ln(output) / d ln(parameter): the percentage change of
        the output per percent change of the parameter, by central finite differences in log
        space. Angles are perturbed in their value in degrees (1 % of 105 deg = 1.05 deg);
        counts are treated as continuous. Rows are ranked by their largest |S|.
        Columns: f1-f3 natural frequencies; a_bowl_v, a_bowl_t bowl vertical and tangential
        accelerations; F_floor_v, F_floor_t vertical and tangential floor forces.
        With --global --spec TOL.yaml: Sobol first-order and total indices of mode 3, the bowl
        accelerations, the floor forces (and, with a track in the config, the feed rate;
        --no-feed-rate leaves it out) over the spec's distributions at its operating point
        (docs/tolerances.md). JSON {output: {parameter: {first, total, first_conf,
        total_conf}}}.
        """)


def run_sensitivity(args) -> int:
    if args.global_:
        from feeder_model.cli.tolerance_commands import run_global_sensitivity
        return run_global_sensitivity(args)
    for option, value in (("--spec", args.spec), ("--workers", args.workers),
                          ("--scheduler", args.scheduler), ("--seed", args.seed)):
        if value is not None:
            raise analysis_error(f"{option}: only with --global")
    if args.feed_rate is not None:
        raise analysis_error(f"--{'' if args.feed_rate else 'no-'}feed-rate: only with --global")
    if args.frequency is None:
        raise analysis_error("--frequency: required (the drive frequency, Hz) unless --global")
    from feeder_model.analysis.local_sensitivity import OUTPUTS, SHORT_LABELS, sensitivity
    model = model_from_args(args)
    result = sensitivity(model, args.frequency, args.amplitude, step=args.step)
    if args.json:
        print_json(result.to_dict())
        return 0
    print(f"{args.config}: d ln(output) / d ln(parameter) at {result.frequency_hz:g} Hz, "
          f"{result.magnet_force_n:g} N per magnet")
    rows = [[p.name, f"{p.value:.6g}", p.unit,
             *(f"{p.values[k]:+.3f}" for k in OUTPUTS)] for p in result.parameters]
    print(format_table(["parameter", "value", "unit", *(SHORT_LABELS[k] for k in OUTPUTS)], rows))
    print()
    rows = [[SHORT_LABELS[k], k, v] for k, v in result.outputs.items()]
    print(format_table(["column", "output", "value (SI, zero-to-peak)"], rows))
    return 0


# ----------------------------------------------------------------------- tune --by-voltage
def run_tune_by_voltage(args) -> int:
    """``feeder-model tune --by-voltage``: the supply voltage and frequency for the target."""
    from feeder_model.analysis.voltage_tuning import DEFAULT_HAMMERING_MARGIN, tune_voltage
    if args.target_feed_rate is not None:
        raise analysis_error("--by-voltage: tunes an acceleration target "
                            "(--target-bowl-accel), not --target-feed-rate")
    model = model_from_args(args)
    result = tune_voltage(model, args.band, target=args.target_bowl_accel,
                          quantity=args.quantity, waveform=args.waveform or "half_wave",
                          firing_angle_deg=args.firing_angle or 0.0,
                          max_voltage=args.max_voltage, min_margin=args.min_margin,
                          hammering_margin=(DEFAULT_HAMMERING_MARGIN
                                            if args.hammering_margin is None
                                            else args.hammering_margin))
    if args.json:
        print_json(result.to_dict())
        return 0
    b, steady = result.best, result.best.steady
    unit = _UNITS[result.quantity]
    print(f"{args.config}: target {result.quantity} = {result.target:g} {unit} (steady peak), "
          f"{result.waveform} supply, band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz")
    rows = [["supply frequency", "Hz", b.frequency_hz],
            ["supply voltage (amplitude)", "V", b.supply_voltage_v],
            ["coil current, RMS", "A", steady.current_rms_a],
            ["force at the vibration frequency", "N", steady.equivalent_magnet_force_n],
            ["least air gap", "m", steady.min_air_gap_m],
            ["electrical power", "W", steady.electrical_power_w]]
    print(format_table(["tuned supply", "unit", "value"], rows))
    print()
    rows = [[f"{p.frequency_hz:.4g}", "-" if p.supply_voltage_v is None else p.supply_voltage_v,
             "-" if p.min_air_gap_m is None else p.min_air_gap_m, p.reason or "ok"]
            for p in result.table]
    print(format_table(["frequency [Hz]", "voltage [V]", "least gap [m]", "verdict"], rows))
    return 0


# ----------------------------------------------------------------------- tune
def _tune_arguments(parser):
    from feeder_model.analysis.tuning import (DEFAULT_LOAD_CHANGE, DEFAULT_MIN_MARGIN,
                                              DEFAULT_QUANTITY, DEFAULT_TARGET, OBJECTIVES,
                                              TARGET_QUANTITIES)
    add_config_arguments(parser)
    parser.add_argument("--band", type=float, nargs=2, required=True, metavar=("LO", "HI"),
                        help="the magnets' drive frequency band (Hz)")
    from feeder_model.cli.tune_feed import EPILOG as FEED_EPILOG
    from feeder_model.cli.tune_feed import add_feed_rate_arguments
    targets = parser.add_mutually_exclusive_group()
    targets.add_argument("--target-bowl-accel", type=float, default=DEFAULT_TARGET,
                         metavar="M_S2", help="target amplitude of --quantity, zero-to-peak "
                                              f"(default {DEFAULT_TARGET:g} m/s^2 = 1 g)")
    targets.add_argument("--target-feed-rate", type=float, metavar="PARTS_PER_MIN",
                         help="target feed rate up the track instead (needs the track "
                              "parameters; see below)")
    add_feed_rate_arguments(parser)
    parser.add_argument("--quantity", choices=TARGET_QUANTITIES, default=DEFAULT_QUANTITY,
                        help=f"the target acceleration (default {DEFAULT_QUANTITY})")
    parser.add_argument("--objective", choices=OBJECTIVES, default="floor-force",
                        help="minimize the floor force (default) or the magnet force")
    parser.add_argument("--max-force", type=float, metavar="N",
                        help="largest force amplitude of one magnet (N); default no limit")
    parser.add_argument("--min-margin", type=float, default=DEFAULT_MIN_MARGIN,
                        metavar="FRACTION", help="least relative distance to every natural "
                                                 f"frequency (default {DEFAULT_MIN_MARGIN:g})")
    parser.add_argument("--load-change", type=float, default=DEFAULT_LOAD_CHANGE,
                        metavar="FRACTION", help="parts-mass change of the robustness check "
                                                 f"(default {DEFAULT_LOAD_CHANGE:g} = +/-"
                                                 f"{100 * DEFAULT_LOAD_CHANGE:g} %%)")
    parser.add_argument("--load-radius", type=float, metavar="M",
                        help="radius of the parts' inertia change (m); default spring_radius, "
                             "0 for a mass-only change")
    parser.add_argument("--max-load-effect", type=float, metavar="FRACTION",
                        help="largest allowed relative change of the target acceleration under "
                             "the load change; default no limit")
    parser.add_argument("--plot", metavar="FILE.png", help="plot the trade-off across the band")
    voltage = parser.add_argument_group(
        "by voltage", "--by-voltage: tune the supply voltage amplitude (and the frequency in "
                      "the band; LO = HI for mains) of the coils instead of the magnet force, "
                      "refusing drives that hammer; needs the coil parameters")
    voltage.add_argument("--by-voltage", dest="by_voltage", action="store_true",
                         help="tune the supply voltage (steady-state peaks of the coupled "
                              "coil and mechanics)")
    voltage.add_argument("--waveform", default=None, metavar="W",
                         help="supply: half_wave (default) or full_wave")
    voltage.add_argument("--firing-angle", dest="firing_angle", type=float, default=None,
                         metavar="DEG", help="thyristor delay, [0, 180) deg; default 0")
    voltage.add_argument("--max-voltage", dest="max_voltage", type=float, metavar="V",
                         help="largest voltage amplitude (V); default the supply_voltage "
                              "parameter (the mains: 325.3 V for 230 V), as the controller's "
                              "max_voltage")
    voltage.add_argument("--hammering-margin", dest="hammering_margin", type=float,
                         default=None, metavar="FRACTION",
                         help="least distance of the least gap to the stop, fraction of "
                              "air_gap (default 0.1)")
    _raw(parser, """
        The drive frequency within the band and the magnet force that reach the target bowl
        acceleration with the least floor force (sqrt(F_v^2 + F_t^2)) or the least magnet
        force. Linear model: force needed = target / (response per newton), a 1-D search.
        Default target quantity: bowl_vertical, which decides whether parts leave the track
        (throw number a_v / g); near mode 3 the tangential follows in a nearly fixed ratio.
        The margin is the relative distance to the nearest natural frequency; the load effect
        is the change of the target acceleration when the parts mass changes by
        +/- --load-change (its inertia at --load-radius), at the tuned drive.
        Example: feeder-model tune bfv --band 45 55 --target-bowl-accel 12 --max-force 400
        """, FEED_EPILOG)


#: The options of the tuning by voltage only (dest, flag).
VOLTAGE_ONLY_OPTIONS = (("waveform", "--waveform"), ("firing_angle", "--firing-angle"),
                        ("max_voltage", "--max-voltage"),
                        ("hammering_margin", "--hammering-margin"))


def _force_only_options() -> tuple:
    """The options of the force (and feed-rate) tuning that the tuning by voltage has not:
    ``(dest, flag, default)``."""
    from feeder_model.analysis.tuning import DEFAULT_LOAD_CHANGE
    return (("objective", "--objective", "floor-force"), ("max_force", "--max-force", None),
            ("load_change", "--load-change", DEFAULT_LOAD_CHANGE),
            ("load_radius", "--load-radius", None),
            ("max_load_effect", "--max-load-effect", None), ("plot", "--plot", None),
            ("max_throw", "--max-throw", None), ("frequency_points", "--frequency-points", None),
            ("force_points", "--force-points", None))


def check_tune_options(args) -> None:
    """Refuse, in one line, the options the chosen tuning would ignore.

    Issue 25 item 17: ``--max-voltage``, ``--firing-angle``, ``--hammering-margin`` (and
    ``--waveform``) without ``--by-voltage`` were dropped without a word, as were the force
    tuning's options with it.
    """
    if not args.by_voltage:
        given = [flag for dest, flag in VOLTAGE_ONLY_OPTIONS if getattr(args, dest) is not None]
        if given:
            raise analysis_error(f"{', '.join(given)}: need{'s' if len(given) == 1 else ''} "
                                "--by-voltage (the supply of the tuning by voltage)")
        return
    given = [flag for dest, flag, default in _force_only_options()
             if getattr(args, dest) != default]
    if given:
        raise analysis_error(f"--by-voltage: {', '.join(given)} appl"
                            f"{'ies' if len(given) == 1 else 'y'} to the force tuning only")


def warn_band_validity(args, vibration_top_hz: float, what: str = "the band's top") -> None:
    """The rigid-body validity warning of ``predict`` for the band's top vibration frequency
    (issue 25 item 24: no tuning gave it)."""
    model = model_from_args(args)
    note = validity_note(model.validity_limit_hz, vibration_top_hz, model.flexible)
    if note is not None:
        print(f"{PROG}: warning: {what}, {note}", file=sys.stderr)


def run_tune(args) -> int:
    from feeder_model.analysis.tuning import tune
    check_tune_options(args)
    if args.by_voltage:
        status = run_tune_by_voltage(args)
        from feeder_model.electromagnet.coil import vibration_frequency_hz
        warn_band_validity(args, vibration_frequency_hz(args.waveform or "half_wave",
                                                        float(args.band[1])),
                           "the bowl's vibration at the band's top")
        return status
    if args.target_feed_rate is not None:
        from feeder_model.cli.tune_feed import run_tune_feed_rate
        status = run_tune_feed_rate(args)
        warn_band_validity(args, float(args.band[1]))
        return status
    if (args.max_throw, args.frequency_points, args.force_points) != (None, None, None):
        raise analysis_error("--max-throw, --frequency-points and --force-points need "
                            "--target-feed-rate")
    model = model_from_args(args)
    result = tune(model, args.band, target=args.target_bowl_accel, quantity=args.quantity,
                  objective=args.objective, max_force=args.max_force,
                  min_margin=args.min_margin, load_change=args.load_change,
                  load_radius=args.load_radius, max_load_effect=args.max_load_effect)
    warn_band_validity(args, float(result.band_hz[1]))
    files = {}
    if args.plot:
        from feeder_model.analysis.toolkit_plots import plot_tuning
        files["plot"] = str(plot_tuning(result, args.plot, f"{args.config}: drive tuning"))
    if args.json:
        data = result.to_dict()
        data["files"] = files
        print_json(data)
        return 0
    b = result.best
    unit = _UNITS[result.quantity]
    limit = "no limit" if result.max_force_n is None else f"<= {result.max_force_n:g} N"
    print(f"{args.config}: target {result.quantity} = {result.target:g} {unit} (zero-to-peak), "
          f"band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz, objective {result.objective}, "
          f"magnet force {limit}, margin >= {100 * result.min_margin:g} %")
    print("natural frequencies [Hz]: " + ", ".join(f"{f:.2f}" for f in
                                                   result.natural_frequencies_hz))
    print()
    rows = [["drive frequency", "Hz", b.frequency_hz],
            ["magnet force (one magnet)", "N", b.magnet_force_n]]
    rows += [[k, _UNITS[k], v] for k, v in result.acceleration.items()]
    rows += [[f"floor {k}", _UNITS[k], v] for k, v in b.floor_force.items()]
    rows += [["margin to mode %d" % b.nearest_mode, "-", _pct(b.margin).lstrip("+")]]
    if b.load_effect:
        rows += [[f"{result.quantity}, parts mass {k}", "-", _pct(v)]
                 for k, v in b.load_effect.items()]
    print(format_table(["tuned drive", "unit", "value"], rows))
    print()
    rows = []
    for p in result.table:
        load = "" if p.worst_load_effect is None else f"{100 * p.worst_load_effect:.1f} %"
        rows.append([f"{p.frequency_hz:.4g}", p.magnet_force_n, p.floor_force_total,
                     f"{100 * p.margin:.1f} % (mode {p.nearest_mode})", load,
                     "yes" if p.feasible else "no"])
    print(format_table(["f [Hz]", "force [N]", "floor [N]", "margin", "load effect",
                        "allowed"], rows, "trade-off across the band"))
    print()
    for line in result.explanation:
        print(textwrap.fill(line, 100, initial_indent="- ", subsequent_indent="  "))
    for kind, path in files.items():
        print(f"wrote {kind}: {path}")
    return 0


# ----------------------------------------------------------------------- calibrate
def _calibrate_arguments(parser):
    from feeder_model.analysis.calibration import (DEFAULT_FIT, DEFAULT_MAX_EVALUATIONS,
                                                   DEFAULT_PRIOR_WIDTH)
    add_config_arguments(parser)
    parser.add_argument("--measured", metavar="FILE",
                        help="measured data (YAML, format below); required unless --bowl-modes")
    parser.add_argument("--bowl-modes", type=float, nargs="*", metavar="HZ", default=None,
                        help="measured modes of the flexible bowl (Hz, e.g. Table 1's modes "
                             "4-6), or none with --measured: the file's bowl_modes_hz "
                             "(identify --config of a flexible feeder writes them): fit the "
                             "bowl's bowl_plate_thickness and bowl_wall_thickness (--fit: "
                             "also bowl_youngs_modulus, bowl_wall_height, bowl_radius) to them")
    parser.add_argument("--fit", nargs="+", action="extend", metavar="KEY",
                        help=f"parameters to fit (default: {' '.join(DEFAULT_FIT)})")
    parser.add_argument("--prior-width", type=float, default=DEFAULT_PRIOR_WIDTH,
                        metavar="FACTOR", help="factor that is one standard deviation of the "
                                               f"prior on each parameter (default "
                                               f"{DEFAULT_PRIOR_WIDTH:g})")
    parser.add_argument("--no-prior", action="store_true",
                        help="plain least squares, no prior toward the starting values")
    parser.add_argument("--out", metavar="FILE.yaml",
                        help="write the calibrated parameters as a ROS 2 params file")
    parser.add_argument("--max-evaluations", type=int, default=DEFAULT_MAX_EVALUATIONS,
                        metavar="N", help="model evaluations the fit may spend (default "
                                          f"{DEFAULT_MAX_EVALUATIONS})")
    parser.add_argument("--allow-unconverged", action="store_true",
                        help="print and write the params file of a fit that did not converge "
                             "(otherwise: exit 1, no file written)")
    from feeder_model.files.measured_reader import __doc__ as measured_doc
    _raw(parser, """
        Fits the chosen parameters (log space, bounds from the parameter ranges) to measured
        natural frequencies, mode-shape ratios and operating accelerations by weighted least
        squares, with a weak prior toward the starting values, as the paper tuned its model.
        Prints the fitted values, the residuals and a params file ready to use. Residuals are
        (model - measured) / sigma; modes are matched in ascending order of frequency.

        Measured-data file (YAML):
        """, _file_format(measured_doc, "Each observation"))


def run_calibrate(args) -> int:
    from feeder_model.analysis.calibration import DEFAULT_FIT, calibrate
    from feeder_model.files.measured_reader import read_measured
    from feeder_model.files.params_writer import node_settings, render_params_file, write_text
    if args.bowl_modes is not None:
        return _calibrate_bowl(args)
    if args.measured is None:
        raise analysis_error("--measured: required (a measured-data file), or --bowl-modes HZ ...")
    model = model_from_args(args)
    observations = read_measured(args.measured)
    fit = tuple(args.fit) if args.fit else DEFAULT_FIT
    if args.out:
        check_output_path("--out", args.out)
    result = calibrate(model, observations, fit, None if args.no_prior else args.prior_width,
                       max_evaluations=args.max_evaluations, source=str(args.measured))
    refused = not result.success and not args.allow_unconverged
    header = [f"Calibrated by feeder-model calibrate: {args.config} fitted to {args.measured}",
              f"Fitted: {', '.join(fit)}; RMS normalized residual {result.rms_before:.3g} -> "
              f"{result.rms_after:.3g}"]
    text = render_params_file(result.model.params, header, node_settings(args.config, args.node))
    files = {}
    if args.out and not refused:
        files["params"] = str(write_text(args.out, text))
    if args.json:
        data = result.to_dict()
        data["params_file"] = None if refused else text
        data["files"] = files
        print_json(data)
        return _unconverged(result) if refused else 0
    print(f"{args.config}: calibrated to {args.measured} ({len(observations)} observations)")
    rows = []
    for p in result.parameters:
        u = "" if p.uncertainty is None else f"{100 * p.uncertainty:.1f} %"
        rows.append([p.name, p.unit, p.initial, p.fitted, _pct(p.change), u,
                     "AT BOUND" if p.at_bound else ""])
    print(format_table(["parameter", "unit", "initial", "fitted", "change", "+/- (1 sigma)", ""],
                       rows))
    print()
    rows = [[r.observation.label, r.observation.unit, r.observation.value, r.initial, r.fitted,
             _pct(r.relative), f"{r.normalized:+.3g}"] for r in result.residuals]
    print(format_table(["observation", "unit", "measured", "initial model", "fitted model",
                        "error", "residual/sigma"], rows))
    print(f"RMS normalized residual: {result.rms_before:.4g} -> {result.rms_after:.4g}"
          f" ({'converged' if result.success else 'NOT converged'}: {result.message})")
    if result.determined < len(result.parameters):
        combo = ", ".join(f"{v:+.2f} ln {k}" for k, v in result.weakest_combination.items()
                          if abs(v) > 0.05)
        print(textwrap.fill(
            f"Note: the data determine only {result.determined} of the "
            f"{len(result.parameters)} fitted parameters' combinations; the prior fixes the "
            f"rest (least determined: {combo}). Add observations (mode ratios, accelerations) "
            "or fit fewer parameters.", 100))
    print()
    if refused:
        return _unconverged(result)
    if files:
        print(f"wrote params file: {files['params']}")
    else:
        print(text, end="")
    return 0


def _calibrate_bowl(args) -> int:
    """``calibrate --bowl-modes``: the bowl's thicknesses (and more) fitted to its modes."""
    from feeder_model.analysis.bowl_fit import DEFAULT_BOWL_FIT, fit_bowl
    from feeder_model.files.params_writer import node_settings, render_params_file, write_text
    if args.out:
        check_output_path("--out", args.out)
    measured = _bowl_modes_of(args)
    model = model_from_args(args)
    keys = tuple(args.fit) if args.fit else DEFAULT_BOWL_FIT
    fit = fit_bowl(model.params, measured, keys, max_evaluations=min(args.max_evaluations, 200))
    source = f" ({args.measured})" if args.measured else ""
    header = [f"Calibrated by feeder-model calibrate: {args.config}'s bowl fitted to its modes "
              f"{', '.join(f'{f:g}' for f in fit.measured_hz)} Hz{source}",
              f"Fitted: {', '.join(keys)}; residuals "
              f"{', '.join(f'{r:+.3g}' for r in fit.residuals_hz)} Hz"]
    text = render_params_file(fit.params, header, node_settings(args.config, args.node))
    files = {"params": str(write_text(args.out, text))} if args.out else {}
    if args.json:
        print_json({**fit.to_dict(), "params_file": text, "files": files})
        return 0
    print(f"{args.config}: the bowl fitted to {len(fit.measured_hz)} measured modes "
          f"({fit.evaluations} evaluations)")
    print(format_table(["parameter", "initial", "fitted", "change"],
                       [[k, a, b, _pct(b / a - 1.0)]
                        for k, a, b in zip(fit.keys, fit.start, fit.fitted)]))
    print()
    print(format_table(["mode", "n", "measured [Hz]", "initial model", "fitted model",
                        "residual [Hz]"],
                       [[j, n, x, a, b, b - x] for j, n, x, a, b in zip(
                           fit.mode_numbers, fit.harmonics, fit.measured_hz,
                           fit.model_start_hz, fit.model_fitted_hz)]))
    print()
    print(f"wrote params file: {files['params']}" if files else text, end="\n" if files else "")
    return 0


def _bowl_modes_of(args) -> list:
    """The measured bowl modes: ``--bowl-modes HZ ...``, or the ``--measured`` file's
    ``bowl_modes_hz`` for a bare ``--bowl-modes``."""
    from feeder_model.files.measured_reader import read_bowl_modes
    if args.bowl_modes and args.measured:
        raise analysis_error(f"--bowl-modes {' '.join(f'{f:g}' for f in args.bowl_modes)}: give "
                            "the bowl modes either as numbers or from --measured FILE "
                            "(its bowl_modes_hz), not both")
    if args.bowl_modes:
        return list(args.bowl_modes)
    if not args.measured:
        raise analysis_error("--bowl-modes: give the measured bowl modes (Hz), or --measured "
                            "FILE with bowl_modes_hz (feeder-model identify --config of a "
                            "flexible feeder writes them)")
    return list(read_bowl_modes(args.measured))


def _unconverged(result) -> int:
    """The one error line of a fit that did not converge (no params file); exit 1."""
    print(f"{PROG}: error: calibrate: the fit did not converge ({result.message}): no params "
          "file written (raise --max-evaluations, fit fewer parameters, or pass "
          "--allow-unconverged to write it anyway)", file=sys.stderr)
    return 1


# ----------------------------------------------------------------------- impact-stiffness
def _impact_arguments(parser):
    parser.add_argument("--mass", type=float, action="append", default=[], metavar="KG",
                        help="specimen mass of one test (kg), repeatable")
    parser.add_argument("--frequency", type=float, action="append", default=[], metavar="HZ",
                        help="measured natural frequency of the same test (Hz), repeatable")
    parser.add_argument("--file", metavar="FILE", help="tests from a YAML file (format below)")
    parser.add_argument("--direction", choices=("vertical", "horizontal"),
                        help="the test direction (names the mount parameter)")
    add_json_argument(parser)
    from feeder_model.analysis.impact import __doc__ as impact_doc
    _raw(parser, """
        Section 3.3 of the paper: a specimen of known mass on one mount is a 1-DOF system, so
        k = m (2 pi f_n)^2; repeated tests with other masses are averaged. Example:
          feeder-model impact-stiffness --mass 10 --frequency 21.35 --mass 20 --frequency 15.1

        Tests file (YAML):
        """, _file_format(impact_doc))


def run_impact(args) -> int:
    from feeder_model.analysis.impact import impact_stiffness, read_impact_file
    if args.file:
        if args.mass or args.frequency:
            raise FeederConfigError("impact-stiffness: give --file or --mass/--frequency pairs, "
                                    "not both")
        result = read_impact_file(args.file)
        if args.direction:
            result = type(result)(result.tests, args.direction)
    else:
        result = impact_stiffness(args.mass, args.frequency, args.direction)
    if args.json:
        print_json(result.to_dict())
        return 0
    rows = [[i + 1, t.mass_kg, t.frequency_hz, t.stiffness] for i, t in enumerate(result.tests)]
    print(format_table(["test", "mass [kg]", "f_n [Hz]", "k [N/m]"], rows,
                       "impact tests: k = m (2 pi f_n)^2"))
    print(f"mean stiffness: {result.stiffness:.6g} N/m"
          + (f" (std {result.std:.3g} N/m, spread {100 * result.spread:.1f} %)"
             if len(result.tests) > 1 else ""))
    if result.parameter:
        print(f"use as: --set {result.parameter}={result.stiffness:.6g}")
    if result.warning:
        print(f"warning: {result.warning}")
    return 0


#: The commands of this module, listed by :func:`feeder_model.cli.main.commands`.
COMMANDS = (
    Command("sweep", "frequency sweep of every response quantity (CSV, plot)",
            _sweep_arguments, run_sweep_command),
    Command("validate", "the model against the paper's tables (Markdown report, figures)",
            _validate_arguments, run_validate),
    Command("compare", "design what-if: baseline vs modified parameters side by side",
            _compare_arguments, run_compare),
    Command("sensitivity", "ranked normalized sensitivities d ln y / d ln p at a drive",
            _sensitivity_arguments, run_sensitivity),
    Command("tune", "drive frequency and magnet force for a target bowl acceleration or feed rate",
            _tune_arguments, run_tune),
    Command("calibrate", "fit parameters to measured natural frequencies (and more)",
            _calibrate_arguments, run_calibrate),
    Command("impact-stiffness", "mount stiffness from impact tests, k = m (2 pi fn)^2",
            _impact_arguments, run_impact),
)
