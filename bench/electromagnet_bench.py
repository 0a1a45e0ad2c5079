"""Supply-voltage benchmark: ``supply_steady_state`` vs scipy's ``solve_ivp`` of the same system.

    .venv/bin/python bench/electromagnet_bench.py [--quick]

For each preset at its supply (230 V mains, 50 Hz half-wave):

1. the exact periodic orbit: the independent reference of tests/electromagnet_reference.py
   (DOP853, rtol 1e-10) started on ``supply_steady_state``'s orbit and run 12 periods (errors of
   the start decay with the damping); its last period is the truth;
2. the accuracy of ``supply_steady_state``: the worst relative error of the force harmonics
   0-2, the least gap and the peak current against the truth;
3. the baseline a user would write: ``solve_ivp`` (LSODA, rtol 0.1 x that error) of the same
   7-state system from rest, run until the slowest modal transient has decayed below the same
   error (``ln(1/error)`` decay times), its last period evaluated the same way;
4. the median time of ``supply_steady_state`` (20 runs) and the time of the baseline, both as
   wall-clock and as CPU time of this process (on a shared machine the wall clock includes
   the wait for a core); the CPU ratio is the figure to quote (target: <= 20 ms median and
   >= 50x).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
if str(BENCH.parent) not in sys.path:
    sys.path.append(str(BENCH.parent))

import feeder_model  # noqa: E402
from feeder_model.electromagnet.steady_state import periodic_supply_solution  # noqa: E402

REFERENCE = BENCH.parent / "tests" / "electromagnet_reference.py"


def _reference_module():
    spec = importlib.util.spec_from_file_location("feeder_model_supply_reference", REFERENCE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _figures(ref, t, y, frequency_hz):
    """Force harmonics 0-2 (N), least gap (m) and peak current (A) of one sampled period."""
    q, lam = y[:3], y[6]
    gap = ref.gap(q)
    force = lam ** 2 / (2 * ref.k)
    w = 2 * math.pi * frequency_hz
    span = t[-1] - t[0]
    harmonics = [np.trapezoid(force, t) / span]
    harmonics += [abs(np.trapezoid(force * np.exp(-1j * k * w * t), t)) * 2 / span
                  for k in (1, 2)]
    current = lam * (ref.ell + gap) / ref.k
    return np.array([*harmonics, gap.min(), current.max()])


def _ours(solution):
    h = np.abs(solution.force_harmonics[:3])
    return np.array([*h, solution.air_gap_m.min(), solution.current_a.max()])


def _error(figures, truth):
    return float(np.max(np.abs(figures - truth) / np.abs(truth)))


def bench_preset(name: str, repeats: int = 20, quick: bool = False) -> dict:
    module = _reference_module()
    model = feeder_model.load(name)
    f, voltage = 50.0, model.params.supply_voltage
    solution = periodic_supply_solution(model, f, voltage)
    ref = module.Reference(model, f, voltage)
    step = 1.0 / (f * 1024)
    y0 = np.concatenate((solution.displacement[:3, 0], solution.velocity[:3, 0],
                         [solution.flux_linkage_wb[0]]))
    t0 = float(solution.time_s[0])
    t, y, _ = ref.run(t0 + 12 / f, t_eval_step=step, t0=t0, y0=y0, on=True)
    last = t >= t0 + 11 / f - 1e-12
    truth = _figures(ref, t[last], y[:, last], f)
    accuracy = _error(_ours(solution), truth)

    times, cpu = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            model.supply_steady_state(f, voltage)
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
    median, median_cpu = float(np.median(times)), float(np.median(cpu))

    basis = model.basis
    tau = float(np.max(1.0 / (np.asarray(basis.damping) * np.asarray(basis.omega_n))))
    decay_times = math.log(1.0 / max(accuracy, 1e-9))
    duration = decay_times * tau if not quick else 0.2
    periods = math.ceil(duration * f)
    baseline_ref = module.Reference(model, f, voltage)
    baseline_ref.options = dict(method="LSODA", rtol=max(0.1 * accuracy, 1e-12), atol=1e-14)
    start, start_cpu = time.perf_counter(), time.process_time()
    tb, yb, _ = baseline_ref.run(periods / f, t_eval_step=step)
    baseline_s = time.perf_counter() - start
    baseline_cpu = time.process_time() - start_cpu
    keep = tb >= (periods - 1) / f - 1e-12
    baseline_accuracy = _error(_figures(ref, tb[keep], yb[:, keep], f), truth)
    ratio = baseline_cpu / median_cpu
    return {
        "preset": name, "frequency_hz": f, "supply_voltage_v": voltage,
        "accuracy_worst_relative_error": accuracy,
        "supply_steady_state": {"median_s": median, "best_s": min(times),
                                "median_cpu_s": median_cpu, "runs": repeats},
        "baseline_solve_ivp_from_rest": {"seconds": baseline_s, "cpu_s": baseline_cpu,
                                         "simulated_s": periods / f,
                                         "method": "LSODA",
                                         "rtol": baseline_ref.options["rtol"],
                                         "accuracy_worst_relative_error": baseline_accuracy},
        "speedup_vs_solve_ivp": ratio,
        "met": bool(median_cpu <= 0.020 and ratio >= 50.0),
    }


def bench_service_voltage_command(repeats: int = 50) -> dict:
    """The node's work for one ``drive/voltage`` command without DDS: the service's
    ``voltage_command`` (steady state + prediction), alternating two voltages so that each
    command is computed afresh (the node adds its DDS transport, bench/ros_bench.py)."""
    from feeder_model.service import FeederService
    service = FeederService(feeder_model.load("bfv"))
    service.frequency_command(50.0, now_s=0.0)
    times, cpu = [], []
    for i in range(repeats):
        voltage = 325.3 if i % 2 else 300.0
        start, start_cpu = time.perf_counter(), time.process_time()
        service.voltage_command(voltage, now_s=float(i))
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    median_cpu = float(np.median(cpu))
    return {"median_s": float(np.median(times)), "median_cpu_s": median_cpu, "runs": repeats,
            "met": bool(median_cpu <= 0.025)}


def bench_electromagnet(repeats: int = 20, quick: bool = False) -> dict:
    return {"presets": [bench_preset(name, repeats, quick) for name in ("bfv", "bft")],
            "service_voltage_command": bench_service_voltage_command(5 if quick else 50)}


def summary_line(r: dict) -> str:
    parts = []
    for p in r["presets"]:
        ours, base = p["supply_steady_state"], p["baseline_solve_ivp_from_rest"]
        parts.append(f"{p['preset']} median {ours['median_cpu_s'] * 1e3:.1f} ms CPU "
                     f"({ours['median_s'] * 1e3:.1f} ms wall, "
                     f"{p['accuracy_worst_relative_error']:.1e} accurate), "
                     f"{p['speedup_vs_solve_ivp']:.0f}x solve_ivp from rest "
                     f"({base['cpu_s']:.1f} s CPU, "
                     f"{p['baseline_solve_ivp_from_rest']['accuracy_worst_relative_error']:.1e})")
    met = all(p["met"] for p in r["presets"])
    command = r["service_voltage_command"]
    return (f"6 supply_steady_state: {'; '.join(parts)}  "
            f"[target <= 20 ms and >= 50x: {'met' if met else 'NOT met'}]; the service's "
            f"drive/voltage command {command['median_cpu_s'] * 1e3:.1f} ms CPU median "
            f"({command['median_s'] * 1e3:.1f} ms wall) [target <= 25 ms: "
            f"{'met' if command['met'] else 'NOT met'}]")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="3 runs, a 0.2 s baseline: a check that it runs, not the figures")
    args = parser.parse_args(argv)
    r = bench_electromagnet(repeats=3 if args.quick else 20, quick=args.quick)
    print(json.dumps(r, indent=1))
    print(summary_line(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
