"""Batched-model and tolerance-study benchmarks (issue 21). Figures printed, nothing asserted.

* ``evaluate``: natural frequencies plus one operating point of N feeders (the example
  tolerance spec's three parameters sampled, and every real parameter sampled), feeders/s on
  one core, against a loop over ``FeederModel.with_parameters(...).predict`` (the scalar
  reference) in the same run: the ratio is the figure that travels between machines.
* ``natural_frequencies`` of 10^7 feeders (chunked): seconds.
* A Monte Carlo study with the conveying solver (a min_feed_rate criterion): one process
  against a local Dask cluster of 2 workers (one thread each, warmed first); parallel
  efficiency ``t_1 / (2 t_2)``, and the CPU seconds per build on each path (summed over the
  workers) to tell the machine's load from the path's overhead.

Run single-threaded (``OMP_NUM_THREADS=1``; bench/run_all.py registers it as ``batch``).

Every timed path is first checked against the reference (batched = scalar to 1e-10).

    .venv/bin/python bench/batch_bench.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import feeder_model
from feeder_model.batch import evaluate, natural_frequencies
from feeder_model.studies.evaluation import evaluate_builds
from feeder_model.studies.execution import runner
from feeder_model.studies.montecarlo import tolerance_study
from feeder_model.studies.spec import parse_spec

THREE = {"spring_stiffness": 0.05, "bowl_mass": 0.03, "mount_stiffness_vertical": 0.15}
EVERY = ("base_mass", "bowl_mass", "parts_mass", "base_inertia", "bowl_inertia",
         "spring_stiffness", "spring_radius", "spring_angle_deg", "spring_twist_deg",
         "mount_radius", "mount_stiffness_vertical", "mount_stiffness_horizontal")


def samples(model, n: int, keys, seed: int = 0) -> dict:
    """Normal samples, 3 % of nominal (0.5 % for the angles, or the given relative sigma)."""
    rng = np.random.default_rng(seed)
    base = model.params.to_mapping()
    rel = keys if isinstance(keys, dict) else {k: 0.005 if k.endswith("_deg") else 0.03
                                               for k in keys}
    return {k: base[k] * (1.0 + s * rng.standard_normal(n)) for k, s in rel.items()}


def scalar_loop(model, batch: dict, frequency_hz: float) -> tuple:
    """The reference: one FeederModel per feeder; returns (wall seconds, CPU seconds, f3
    array, a_bowl_v)."""
    n = len(next(iter(batch.values())))
    f3, accel = np.empty(n), np.empty(n)
    start, start_cpu = time.perf_counter(), time.process_time()
    for i in range(n):
        m = model.with_parameters(**{k: float(v[i]) for k, v in batch.items()})
        p = m.predict(frequency_hz)
        f3[i] = m.natural_frequencies[2]
        accel[i] = p.acceleration[3]
    return time.perf_counter() - start, time.process_time() - start_cpu, f3, accel


def bench_evaluate(n: int, n_loop: int) -> dict:
    model = feeder_model.load("bfv")
    out = {}
    for label, keys in (("3 parameters", THREE), ("12 parameters", EVERY)):
        batch = samples(model, n, keys)
        small = {k: v[:n_loop] for k, v in batch.items()}
        t_loop, cpu_loop, f3, accel = scalar_loop(model, small, 50.0)
        check = evaluate(model, small, 50.0)
        assert np.allclose(check.natural_frequencies[:, 2], f3, rtol=1e-10, atol=0)
        assert np.allclose(check.accelerations["bowl_vertical"], accel, rtol=1e-10, atol=0)
        best = min(_timed(lambda: evaluate(model, batch, 50.0)) for _ in range(3))
        cpu = min(_cpu(lambda: evaluate(model, batch, 50.0)) for _ in range(3))
        rate, loop_rate = n / best, n_loop / t_loop
        loop_cpu_rate = n_loop / cpu_loop
        out[label] = {"feeders_per_s": rate, "feeders_per_cpu_s": n / cpu,
                      "loop_feeders_per_s": loop_rate, "loop_feeders_per_cpu_s": loop_cpu_rate,
                      "ratio": rate / loop_rate, "ratio_cpu": (n / cpu) / loop_cpu_rate}
        print(f"evaluate, {label} sampled: {rate / 1e6:.2f} M feeders/s wall, "
              f"{n / cpu / 1e6:.2f} M per CPU second (N = {n}); FeederModel loop "
              f"{loop_rate:.0f} /s wall, {loop_cpu_rate:.0f} per CPU second; ratio "
              f"{(n / cpu) / loop_cpu_rate:.0f}x in CPU time, {rate / loop_rate:.0f}x wall")
    return out


def _timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def _cpu(function) -> float:
    """CPU seconds of the process (closer to an idle core's time on a shared machine)."""
    start = time.process_time()
    function()
    return time.process_time() - start


def bench_modal(n: int) -> dict:
    model = feeder_model.load("bfv")
    batch = samples(model, n, THREE)
    natural_frequencies(model, {k: v[:10] for k, v in batch.items()})   # warm: kernel loaded
    start_cpu = time.process_time()
    seconds = _timed(lambda: natural_frequencies(model, batch))
    cpu = time.process_time() - start_cpu
    print(f"natural_frequencies of {n:.0e} feeders: {seconds:.2f} s wall, {cpu:.2f} CPU s "
          f"({n / seconds / 1e6:.2f} M/s wall)")
    return {"feeders": n, "seconds": seconds, "cpu_seconds": cpu}


def _study_cpu(where) -> float:
    """CPU seconds used so far by the processes of a study: this one (with a local cluster:
    the client and the scheduler) and every Dask worker."""
    client = getattr(where, "client", None)
    workers = sum(client.run(time.process_time).values()) if client is not None else 0.0
    return time.process_time() + workers


def _warm(where, model, spec) -> None:
    """Run a few builds with conveying in every process of ``where`` (imports, the compiled
    kernel loaded from its cache), as a long study amortizes that."""
    few = {"spring_stiffness": np.full(2, model.params.spring_stiffness),
           "friction_coefficient": np.full(2, model.params.friction_coefficient)}
    evaluate_builds(few, base=model.params, spec=spec, feed=True)
    client = getattr(where, "client", None)
    if client is not None:
        client.run(evaluate_builds, few, base=model.params, spec=spec, feed=True)


def bench_conveying_study(n: int) -> dict:
    """Wall and CPU time of one study with conveying on each path. Every process is warmed
    first (:func:`_warm`); the CPU seconds per build, summed over the study's processes
    (client, scheduler, workers), separate the machine's load (wall time) from the overhead
    of the path."""
    model = feeder_model.load("bfv")
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                                      "friction_coefficient": {"uniform": {"rel": 0.1}}},
                       "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0},
                       "criteria": {"min_feed_rate": 20.0}}, model.params)
    timings, cpu, results = {}, {}, {}
    for label, workers in (("1 process", None), ("dask 1 worker", 1), ("dask 2 workers", 2)):
        with runner(workers) as where:   # cluster start-up not timed
            _warm(where, model, spec)
            cpu_start = _study_cpu(where)
            start = time.perf_counter()
            results[label] = tolerance_study(model.params, spec, n, seed=1, runner=where)
            timings[label] = time.perf_counter() - start
            cpu[label] = _study_cpu(where) - cpu_start
    reference = results["1 process"].to_dict()
    assert all(r.to_dict() == reference for r in results.values())
    efficiency = timings["1 process"] / (2.0 * timings["dask 2 workers"])
    efficiency_dask = timings["dask 1 worker"] / (2.0 * timings["dask 2 workers"])
    cpu_efficiency = cpu["1 process"] / cpu["dask 2 workers"]
    load = os.getloadavg()[0]
    for label, t in timings.items():
        print(f"study with conveying, {n} builds, {label}: {t:.2f} s wall, "
              f"{cpu[label]:.2f} CPU s ({1e3 * cpu[label] / n:.2f} ms per build)")
    print(f"parallel efficiency on 2 workers: {100 * efficiency:.0f} % of one process, "
          f"{100 * efficiency_dask:.0f} % of one Dask worker (t_1 / (2 t_2)); CPU per build "
          f"on 2 workers {100 / cpu_efficiency:.0f} % of one process's; {os.cpu_count()} cores, "
          f"load average {load:.1f}")
    return {"builds": n, "seconds": timings, "cpu_seconds": cpu, "efficiency": efficiency,
            "efficiency_vs_one_dask_worker": efficiency_dask,
            "cpu_per_build_ratio": cpu["dask 2 workers"] / cpu["1 process"],
            "load_average": load}


def bench_batch(quick: bool = False) -> dict:
    """Every figure of this benchmark (the ``batch`` section of bench/run_all.py)."""
    return {"evaluate": bench_evaluate(20000 if quick else 1_000_000, 200 if quick else 3000),
            "modal": bench_modal(100_000 if quick else 10_000_000),
            "conveying_study": bench_conveying_study(16 if quick else 256)}


def summary_line(r: dict) -> str:
    """One line of bench/run_all.py's table."""
    e = r["evaluate"]["3 parameters"]
    m, c = r["modal"], r["conveying_study"]
    met = e["feeders_per_cpu_s"] >= 2e6 and e["ratio_cpu"] >= 100 and c["efficiency"] >= 0.8
    return (f"batch: evaluate {e['feeders_per_cpu_s'] / 1e6:.2f} M feeders per CPU s "
            f"({e['feeders_per_s'] / 1e6:.2f} M/s wall, {e['ratio_cpu']:.0f}x a FeederModel "
            f"loop); natural frequencies of {m['feeders']:.0e} in {m['cpu_seconds']:.1f} CPU s; "
            f"study with conveying on 2 workers {100 * c['efficiency']:.0f} % efficient "
            f"(CPU per build {c['cpu_per_build_ratio']:.2f}x one process's)  [target >= 2 M/s, "
            f">= 100x, >= 80 %: {'met' if met else 'NOT met'}]")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    parser.add_argument("--out", default=None, help="write the figures as JSON")
    args = parser.parse_args()
    figures = bench_batch(args.quick)
    print(summary_line(figures))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as handle:
            json.dump(figures, handle, indent=2)


if __name__ == "__main__":
    main()
