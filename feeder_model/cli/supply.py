"""``feeder-model supply``: the feeder in steady state under a supply voltage (coil, gap).

Parse, call, print: the physics is :meth:`feeder_model.model.FeederModel.supply_steady_state`.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from feeder_model.cli.common import (PROG, Command, add_config_arguments, format_table,
                                     model_from_args, print_json, warn_validity)
from feeder_model.core.outputs import (ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS,
                                       FLOOR_FORCE_UNITS)

#: The rows of the text output: (key of to_dict, unit, label).
SUMMARY_ROWS = (
    ("current_peak_a", "A", "coil current, peak"),
    ("current_rms_a", "A", "coil current, RMS"),
    ("force_peak_n", "N", "force of one magnet, peak"),
    ("force_mean_n", "N", "force of one magnet, mean"),
    ("equivalent_magnet_force_n", "N", "force at the vibration frequency (magnet_force)"),
    ("min_air_gap_m", "m", "least air gap"),
    ("flux_density_peak_t", "T", "flux density in the gap, peak"),
    ("electrical_power_w", "W", "electrical power, all coils"),
    ("copper_loss_w", "W", "copper loss, all coils"),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("--voltage", type=float, default=None, metavar="V",
                        help="supply voltage amplitude U (V) of V = U cos(2 pi f t); default: "
                             "the supply_voltage parameter (230 V mains: 325.3)")
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ",
                        help="supply frequency f (Hz)")
    parser.add_argument("--waveform", default="half_wave", metavar="W",
                        help="half_wave (series diode or thyristor: the bowl vibrates at f) or "
                             "full_wave (bipolar AC, no rectifier: at 2 f); default half_wave")
    parser.add_argument("--firing-angle", dest="firing_angle", type=float, default=0.0,
                        metavar="DEG", help="thyristor delay after the rising zero crossing "
                                            "of the voltage, [0, 180) deg; default 0 (diode)")
    parser.add_argument("--check-startup", dest="check_startup", action="store_true",
                        help="also run from rest at full voltage (no soft start) and report "
                             "a start-up strike (slower: 0.1-3 s)")


def run(args: argparse.Namespace) -> int:
    """``feeder-model supply``."""
    model = model_from_args(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = model.supply_steady_state(args.frequency, args.voltage,
                                           waveform=args.waveform,
                                           firing_angle_deg=args.firing_angle,
                                           check_startup=args.check_startup)
    for warning in caught:
        print(f"{PROG}: warning: {warning.message}", file=sys.stderr)
    # at the bowl's vibration frequency, 2 f for full_wave (issue 25 item 24: none was given)
    warn_validity(model, result.vibration_frequency_hz)
    data = result.to_dict()
    if args.json:
        print_json(data)
        return 0
    firing = (f", thyristor at {result.firing_angle_deg:g} deg"
              if result.waveform == "half_wave" and result.firing_angle_deg else "")
    print(f"{args.config}: {result.waveform} supply {result.supply_voltage_v:g} V amplitude at "
          f"{result.frequency_hz:g} Hz{firing}; the bowl vibrates at "
          f"{result.vibration_frequency_hz:g} Hz")
    if result.hammering:
        when = ("" if result.first_contact_s is None
                else f", first contact {result.first_contact_s:.4f} s after switching on")
        print(f"HAMMERING: the armature strikes its stop{when}; lower the voltage")
    print()
    rows = [[label, unit, data[key]] for key, unit, label in SUMMARY_ROWS]
    rows += [[key, unit, data["accelerations"][key]]
             for key, unit in zip(ACCELERATION_KEYS, ACCELERATION_UNITS)]
    rows += [[f"floor {key}", unit, data["floor_forces"][key]]
             for key, unit in zip(FLOOR_FORCE_KEYS, FLOOR_FORCE_UNITS)]
    print(format_table(["quantity", "unit", "steady state (peaks)"], rows))
    return 0


COMMANDS = (
    Command("supply", "steady state fed by a supply voltage: coil current, magnet force, air "
                      "gap, hammering, power", add_arguments, run),
)
