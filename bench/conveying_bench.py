"""Conveying speed: one operating point (hopping) by the event-driven solver vs fixed steps.

    .venv/bin/python bench/conveying_bench.py [--quick]

Operating point: the BFV preset at 50 Hz, 325 N (hopping, throw number 1.69, with bounces:
e = 0.2). Baseline: the Moreau-Jean fixed-step simulation
(:mod:`feeder_model.conveying.fixed_step`) at 10^4 steps per period, 30 transient + 6
measured periods. Agreement is asserted first: the first-order baseline is within 0.5 % at
10^4 steps (it converges to the event-driven solution as the step shrinks; see
tests/test_conveying.py). Timed: ``FeederModel.convey`` (prediction, track motion, steady
state), median and p99 of repeated calls; the baseline's median of a few runs.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.append(str(ROOT))

import feeder_model  # noqa: E402
from feeder_model.conveying.fixed_step import fixed_step_velocity  # noqa: E402

FREQUENCY_HZ = 50.0
TARGET_MEDIAN_S = 2e-3
AGREEMENT = 5e-3


def bench_conveying(repeats: int = 300, baseline_repeats: int = 3,
                    steps_per_period: int = 10_000) -> dict:
    """Median/p99 of ``FeederModel.convey`` and the fixed-step baseline; agreement first."""
    model = feeder_model.load("bfv")
    result = model.convey(FREQUENCY_HZ)
    assert result.regime == "hopping", result
    p = model.params
    _, _, zp, theta_p = model.predict(FREQUENCY_HZ).response
    kwargs = dict(track_angle_deg=p.track_angle_deg, friction=p.friction_coefficient,
                  static_friction=p.static_friction_coefficient, restitution=p.restitution)
    baseline_times, velocity = [], None
    for _ in range(baseline_repeats):
        t = time.perf_counter()
        velocity = fixed_step_velocity(FREQUENCY_HZ, zp, p.track_radius * theta_p,
                                       steps_per_period=steps_per_period,
                                       transient_periods=30, measured_periods=6, **kwargs)
        baseline_times.append(time.perf_counter() - t)
    error = velocity / result.mean_velocity - 1.0
    assert abs(error) < AGREEMENT, f"fixed-step baseline disagrees by {error:.2%}"
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        model.convey(FREQUENCY_HZ)
        times.append(time.perf_counter() - t)
    times.sort()
    median = statistics.median(times)
    baseline = statistics.median(baseline_times)
    return {"operating_point": {"preset": "bfv", "frequency_hz": FREQUENCY_HZ,
                                "magnet_force_n": p.magnet_force, "regime": result.regime,
                                "throw_number": result.throw_number,
                                "mean_velocity_m_s": result.mean_velocity,
                                "period_cycles": result.period_cycles,
                                "transient_cycles": result.conveying.transient_cycles},
            "median_s": median, "p99_s": times[min(len(times) - 1, int(0.99 * len(times)))],
            "baseline": {"steps_per_period": steps_per_period, "median_s": baseline,
                         "mean_velocity_m_s": velocity, "relative_difference": error},
            "speedup_vs_fixed_step": baseline / median,
            "met": median <= TARGET_MEDIAN_S}


def summary_line(r: dict) -> str:
    """One line for bench/run_all.py's summary."""
    op, b = r["operating_point"], r["baseline"]
    return (f"6 conveying (bfv {op['frequency_hz']:g} Hz, {op['regime']}, Gamma "
            f"{op['throw_number']:.2f}): {r['median_s'] * 1e3:.2f} ms median, "
            f"{r['p99_s'] * 1e3:.2f} ms p99; {r['speedup_vs_fixed_step']:.0f}x a fixed-step "
            f"run at {b['steps_per_period']:.0e} steps/period ({b['median_s']:.2f} s, agrees "
            f"to {100 * abs(b['relative_difference']):.2f} %)  [target <= 2 ms: "
            f"{'met' if r['met'] else 'NOT met'}]")


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    figures = bench_conveying(**({"repeats": 30, "baseline_repeats": 1} if quick else {}))
    print(summary_line(figures))
