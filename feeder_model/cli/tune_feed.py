"""``feeder-model tune --target-feed-rate PARTS_PER_MIN``: the feed-rate mode of ``tune``.

Argument definitions and printing only; the search is
:func:`feeder_model.analysis.feed_tuning.tune_feed_rate`. Imported by
:mod:`feeder_model.cli.analysis_commands` (the ``tune`` subcommand).
"""

from __future__ import annotations

import textwrap

from feeder_model.cli.common import analysis_error, format_table, model_from_args, print_json

EPILOG = """
    With --target-feed-rate PARTS_PER_MIN (instead of --target-bowl-accel): the drive
    frequency in the band and the magnet force that convey that many parts per minute up the
    track (the track parameters are required) with the least floor force
    sqrt(F_v^2 + F_t^2) (or, --objective magnet-force, the least magnet force), at least
    --min-margin from every natural frequency. At each of --frequency-points frequencies
    (default 41) the force is scanned on a log grid of --force-points forces (default 25)
    from the onset of motion up to --max-force or the throw number --max-throw (default 5),
    the first crossing of the target is refined by Brent's method, and the chosen drive is
    rescanned below its force in 0.5 % steps (the feed rate is not monotonic in the force
    when the parts hop). Example:
      feeder-model tune bfv --band 45 51 --target-feed-rate 300 [--json]
    """


def add_feed_rate_arguments(parser) -> None:
    """The feed-rate options of ``tune`` (``--target-feed-rate`` itself is added by ``tune``,
    in a group exclusive with ``--target-bowl-accel``)."""
    from feeder_model.analysis.feed_tuning import (DEFAULT_FORCE_POINTS, DEFAULT_MAX_THROW,
                                                   DEFAULT_POINTS)
    parser.add_argument("--max-throw", type=float, metavar="GAMMA",
                        help="with --target-feed-rate: largest throw number of the force scan "
                             f"(default {DEFAULT_MAX_THROW:g}; 1: sliding only)")
    parser.add_argument("--frequency-points", type=int, metavar="N",
                        help="with --target-feed-rate: frequencies of the grid over the band "
                             f"(default {DEFAULT_POINTS})")
    parser.add_argument("--force-points", type=int, metavar="N",
                        help="with --target-feed-rate: forces of the log scan at each "
                             f"frequency (default {DEFAULT_FORCE_POINTS})")


def run_tune_feed_rate(args) -> int:
    """Run ``tune`` in feed-rate mode; returns the exit status."""
    from feeder_model.analysis.feed_tuning import (DEFAULT_FORCE_POINTS, DEFAULT_MAX_THROW,
                                                   DEFAULT_POINTS, tune_feed_rate)
    from feeder_model.analysis.tuning import DEFAULT_LOAD_CHANGE, DEFAULT_QUANTITY
    unused = [name for name, used in (
        ("--quantity", args.quantity != DEFAULT_QUANTITY),
        ("--load-change", args.load_change != DEFAULT_LOAD_CHANGE),
        ("--load-radius", args.load_radius is not None),
        ("--max-load-effect", args.max_load_effect is not None),
        ("--plot", args.plot is not None)) if used]
    if unused:
        raise analysis_error(f"--target-feed-rate: {', '.join(unused)} apply to the acceleration "
                            "target only")
    model = model_from_args(args)
    r = tune_feed_rate(
        model, args.target_feed_rate, args.band, objective=args.objective,
        max_force=args.max_force, min_margin=args.min_margin,
        max_throw=DEFAULT_MAX_THROW if args.max_throw is None else args.max_throw,
        points=DEFAULT_POINTS if args.frequency_points is None else args.frequency_points,
        force_points=(DEFAULT_FORCE_POINTS if args.force_points is None
                      else args.force_points))
    if args.json:
        print_json(r.to_dict())
        return 0
    limit = "no limit" if r.max_force_n is None else f"<= {r.max_force_n:g} N"
    print(f"{args.config}: target feed rate {r.target_feed_rate:g} parts/min, band "
          f"{r.band_hz[0]:g}-{r.band_hz[1]:g} Hz, objective {r.objective}, magnet force "
          f"{limit}, throw number <= {r.max_throw:g}, margin >= {100 * r.min_margin:g} %")
    print("natural frequencies [Hz]: " + ", ".join(f"{f:.2f}" for f in
                                                   r.natural_frequencies_hz))
    print()
    m = r.resonance
    rate = f"{r.feed_rate:.6g}" + ("" if r.exact else " (jump across the target)")
    rows = [["drive frequency", "Hz", r.frequency_hz],
            ["magnet force (one magnet)", "N", r.magnet_force_n],
            ["feed rate", "parts/min", rate],
            ["regime", "-", r.regime],
            ["throw number", "-", r.throw_number],
            ["mean velocity", "m/s", r.mean_velocity],
            ["bowl_vertical", "m/s^2", r.acceleration["bowl_vertical"]],
            ["bowl_tangential", "m/s^2", r.acceleration["bowl_tangential"]],
            ["floor vertical", "N", r.floor_force["vertical"]],
            ["floor tangential", "N", r.floor_force["tangential"]],
            [f"margin to mode {m.mode} ({m.natural_frequency_hz:.2f} Hz)", "-",
             f"{100 * m.relative_distance:+.1f} %"]]
    print(format_table(["tuned drive", "unit", "value"], rows))
    print()
    step = max(1, len(r.candidates) // 10)
    shown = list(r.candidates[::step])
    if r.candidates[-1] is not shown[-1]:
        shown.append(r.candidates[-1])
    rows = []
    for c in shown:
        rows.append([f"{c.frequency_hz:.4g}",
                     "" if c.magnet_force_n is None else c.magnet_force_n,
                     "" if c.floor_force_total is None else c.floor_force_total,
                     ("none (runaway)" if c.feed_rate is None else
                      f"{c.feed_rate:.4g}" + ("" if c.reachable else " (max)")), c.regime,
                     f"{100 * c.resonance.relative_distance:+.1f} %",
                     "yes" if c.allowed and c.reachable else "no"])
    print(format_table(["f [Hz]", "force [N]", "floor [N]", "feed [parts/min]", "regime",
                        "to mode", "allowed"], rows,
                       "least force reaching the target across the band (coarse scan)"))
    print()
    print(textwrap.fill(
        "The floor forces are proportional to the magnet force, so at each frequency the "
        "least-floor-force drive is the smallest force reaching the target; nearer to the "
        "resonance less force is needed, but the motion depends more on the load.", 100,
        initial_indent="- ", subsequent_indent="  "))
    return 0
