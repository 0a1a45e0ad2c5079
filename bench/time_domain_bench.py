"""Time-domain benchmark: ``model.simulate`` (every output) vs ``scipy.signal.lsim`` of the
6-state model (displacements only), 10 s at 10 kHz by default, agreement asserted first.

    .venv/bin/python bench/time_domain_bench.py [--quick]

The baseline is what a user would write: the state-space model of bench/core_bench.py
(``x = (q, q')``, ``C`` the modal damping matrix) driven by the sampled force of one magnet,
which ``lsim`` interpolates linearly between samples. Both agree to well inside the 1e-3 of the
issue at 10 kHz (lsim's first-order hold is 1 - (omega h)^2 / 12 low in amplitude); the
comparison is checked before anything is timed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
if str(BENCH.parent) not in sys.path:
    sys.path.append(str(BENCH.parent))

import feeder_model  # noqa: E402
from bench.core_bench import state_space_matrices  # noqa: E402


def lsim_displacements(model, result):
    """``scipy.signal.lsim`` of the 6-state model for the run's sampled force: (4, n)."""
    from scipy.signal import lsim
    a, b, c, d = state_space_matrices(model, 1.0)
    _, y, _ = lsim((a, b, c, d), result.drive_force, result.time)
    return np.asarray(y).T


def check_agreement(model, result, rtol: float = 1e-3) -> dict:
    """Worst ``|lsim - simulate| / peak`` per displacement; raises if above ``rtol``."""
    y = lsim_displacements(model, result)
    worst = {}
    for row, key in zip(y, ("zb", "theta_b", "zp", "theta_p")):
        ours = result.displacement[key]
        worst[key] = float(np.max(np.abs(ours - row)) / np.max(np.abs(row)))
    if max(worst.values()) > rtol:
        raise AssertionError(f"simulate and lsim disagree: {worst}")
    return worst


def _best_of(function, repeats: int) -> dict:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        function()
        times.append(time.perf_counter() - t)
    return {"best_s": min(times), "median_s": float(np.median(times)), "runs": repeats}


def bench_time_domain(duration_s: float = 10.0, rate_hz: float = 10_000.0, repeats: int = 5,
                      lsim_repeats: int = 3, frequency_hz: float = 49.0) -> dict:
    """Figures: simulate vs lsim on the same run, after their agreement is asserted."""
    model = feeder_model.load("bfv")
    result = model.simulate(duration_s, rate_hz, frequency_hz)
    agreement = check_agreement(model, result)
    ours = _best_of(lambda: model.simulate(duration_s, rate_hz, frequency_hz), repeats)
    baseline = _best_of(lambda: lsim_displacements(model, result), lsim_repeats)
    samples = len(result)
    speedup = baseline["best_s"] / ours["best_s"]   # best of: least disturbed by other load
    return {
        "duration_s": duration_s, "rate_hz": rate_hz, "samples": samples,
        "agreement_worst_relative_error": agreement,
        "model_simulate_every_output": {**ours, "samples_per_s": samples / ours["median_s"]},
        "scipy_lsim_displacements": {**baseline, "samples_per_s": samples / baseline["median_s"]},
        "speedup_vs_lsim": speedup,
        "met": bool(speedup >= 30.0),
    }


def summary_line(r: dict) -> str:
    ours, base = r["model_simulate_every_output"], r["scipy_lsim_displacements"]
    return (f"5 simulate {r['duration_s']:g} s at {r['rate_hz']:g} Hz ({r['samples']} samples, "
            f"every output): {r['speedup_vs_lsim']:.0f}x scipy.signal.lsim of the 6-state model "
            f"(displacements only); best {ours['best_s'] * 1e3:.0f} ms vs "
            f"{base['best_s'] * 1e3:.0f} ms, {ours['samples_per_s'] / 1e6:.1f} M "
            f"samples/s; agreement {max(r['agreement_worst_relative_error'].values()):.1e} "
            f"of the peak  [target >= 30x: {'met' if r['met'] else 'NOT met'}]")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1 s, one run each")
    args = parser.parse_args(argv)
    kwargs = {"duration_s": 1.0, "repeats": 1, "lsim_repeats": 1} if args.quick else {}
    r = bench_time_domain(**kwargs)
    print(json.dumps(r, indent=1))
    print(summary_line(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
