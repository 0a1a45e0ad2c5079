#!/usr/bin/env python3
"""Choose the presets' coil parameters (assumptions: the paper does not give the coils).

For each preset the turns, the coil resistance, the air gap at rest, the iron path and its
permeability are set to values of a mains-fed bowl feeder of that size (see the comments of
config/bfv.yaml and config/bft.yaml); the pole area S is then solved (Brent's method) so that
at the preset's supply, 50 Hz half-wave from 230 V mains (U = 230 sqrt(2) = 325.3 V), the
harmonic of one magnet's force at the vibration frequency is Table 3's force (BFV 325 N, BFT
116 N). Prints the area (rounded to 4 significant digits), the force it gives, the least gap
and the peak current.

    .venv/bin/python scripts/choose_coil_parameters.py
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

import feeder_model

MAINS_V = round(230.0 * math.sqrt(2.0), 1)
CHOICES = {
    # preset: (target force N, fixed coil parameters)
    "bfv": (325.0, dict(coil_turns=800, coil_resistance=18.0, air_gap=0.0015,
                        iron_path_length=0.25, iron_relative_permeability=2000.0,
                        supply_voltage=MAINS_V, gap_stop=0.0, saturation_flux_density=1.5)),
    "bft": (116.0, dict(coil_turns=1300, coil_resistance=40.0, air_gap=0.0015,
                        iron_path_length=0.2, iron_relative_permeability=2000.0,
                        supply_voltage=MAINS_V, gap_stop=0.0, saturation_flux_density=1.5)),
}


def solve(preset: str):
    target, fixed = CHOICES[preset]
    base = feeder_model.load(preset).params.to_mapping()
    base.update(fixed)

    def force(area):
        base["pole_area"] = area
        model = feeder_model.FeederModel.from_mapping(base)
        return model.supply_steady_state(50.0, MAINS_V).equivalent_magnet_force_n

    area = brentq(lambda s: force(s) - target, 5e-4, 0.05, xtol=1e-9)
    area = float(f"{area:.4g}")
    base["pole_area"] = area
    result = feeder_model.FeederModel.from_mapping(base).supply_steady_state(50.0, MAINS_V)
    return area, result


if __name__ == "__main__":
    for name in CHOICES:
        area, result = solve(name)
        print(f"{name}: pole_area {area:g} m^2 -> {result.equivalent_magnet_force_n:.2f} N at "
              f"{MAINS_V} V 50 Hz half-wave; least gap {result.min_air_gap_m * 1e3:.3f} mm, "
              f"peak current {result.current_peak_a:.3f} A, B peak "
              f"{result.flux_density_peak_t:.2f} T, hammering {result.hammering}")
