"""The coil-driven time domain (``simulate(..., supply_voltage=...)``): rigid and flexible.

    .venv/bin/python bench/coil_time_domain_bench.py [--quick] [--json]

For ``bfv`` and ``bfv_flexible`` (``bft`` and ``bft_flexible`` unless --quick): a run from
rest of 1 s at 5 kHz on the preset's half-wave supply (50 Hz), every output; the best of
three CPU times, the RK4 steps and the integrated modes, and the flexible run over the rigid
one (the same process, the same load). With a flexible bowl the coil's RK4 integrates the
modes up to ``COIL_BAND_HZ`` and the validity limit (the rest quasi-statically); the
``all_modes`` row times the same run with every mode integrated (the step then 1/20 of the
fastest mode's period), what the band saves. To compare a tree before a change, run this
file with that tree first on ``PYTHONPATH`` (a tree without a flexible coil path prints the
rigid rows only).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from unittest import mock

BENCH = Path(__file__).resolve().parent
if str(BENCH.parent) not in sys.path:
    sys.path.append(str(BENCH.parent))

import feeder_model  # noqa: E402
from feeder_model.electromagnet import transient  # noqa: E402

DURATION_S = 1.0
RATE_HZ = 5000.0
SUPPLY_HZ = 50.0


def _time_run(model, repeats: int = 3) -> float:
    """Best CPU time (s) of a coil-driven run."""
    best = math.inf
    for _ in range(repeats):
        start = time.process_time()
        model.simulate(DURATION_S, RATE_HZ, SUPPLY_HZ, supply_voltage=model.params.supply_voltage)
        best = min(best, time.process_time() - start)
    return best


def _steps(model) -> dict:
    """The RK4 step (s), steps per simulated second and integrated modes of a model."""
    modes = getattr(transient, "modal_data")(model)
    if not hasattr(modes, "omega_n"):      # a tree before the flexible coil path
        return {"modes": 3}
    coil = transient.coil_from_parameters(model.params)
    h_out = 1.0 / RATE_HZ
    sub = max(1, math.ceil(h_out / transient.max_step_s(modes, coil, SUPPLY_HZ)))
    return {"modes": int(len(modes.b)), "step_us": 1e6 * h_out / sub,
            "steps_per_s": RATE_HZ * sub}


def bench_preset(name: str, repeats: int = 3) -> dict:
    """Rigid and flexible rows of one feeder (``name`` and ``name_flexible``)."""
    rigid = feeder_model.load(name)
    out = {"rigid_s": _time_run(rigid, repeats), **{f"rigid_{k}": v
                                                     for k, v in _steps(rigid).items()}}
    if not hasattr(transient, "COIL_BAND_HZ"):
        return out
    flexible = feeder_model.load(f"{name}_flexible")
    out["flexible_s"] = _time_run(flexible, repeats)
    out.update({f"flexible_{k}": v for k, v in _steps(flexible).items()})
    with mock.patch.object(transient, "coil_band_hz", lambda model: math.inf):
        out["all_modes_s"] = _time_run(flexible, 1)
        out.update({f"all_modes_{k}": v for k, v in _steps(flexible).items()})
    out["flexible_over_rigid"] = out["flexible_s"] / out["rigid_s"]
    out["all_modes_over_flexible"] = out["all_modes_s"] / out["flexible_s"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="bfv only, one repeat")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    names = ("bfv",) if args.quick else ("bfv", "bft")
    results = {name: bench_preset(name, 1 if args.quick else 3) for name in names}
    if args.json:
        print(json.dumps(results, indent=1))
        return 0
    for name, r in results.items():
        line = f"{name}: rigid {r['rigid_s']:.3f} s CPU for {DURATION_S:g} s at {RATE_HZ:g} Hz"
        if "flexible_s" in r:
            line += (f"; flexible {r['flexible_s']:.3f} s ({r['flexible_modes']} modes, step "
                     f"{r['flexible_step_us']:.1f} us; x{r['flexible_over_rigid']:.2f} the "
                     f"rigid); every mode {r['all_modes_s']:.3f} s ({r['all_modes_modes']} "
                     f"modes, step {r['all_modes_step_us']:.2f} us; "
                     f"x{r['all_modes_over_flexible']:.1f} the band's)")
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
