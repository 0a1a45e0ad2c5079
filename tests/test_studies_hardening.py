"""Tolerance studies hardened (issue 25): retune's frequencies, the global sensitivity's
bootstrap seed, spec numbers as the params files read them, distributions outside the
physical range, the memory of large studies and a Dask cluster that loses its workers."""

import json
import threading
import tracemalloc

import numpy as np
import pytest

import feeder_model
from feeder_model.cli.main import main


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def _write(tmp_path, text: str, name: str = "tol.yaml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ----------------------------------------------------------------------- retune (item 28)
@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf"])
def test_retune_refuses_a_measured_mode_that_is_no_frequency(capsys, value):
    """`retune --measured-f3 nan|-1|0|inf` is no frequency at all: the bug was the root
    finder's range message ("mode 3 ... spans only 14.97-8649 Hz"), as if 0 Hz were a mode
    too low for any spring. One line naming the option, the value and "positive"."""
    assert main(["retune", "bfv", f"--measured-f3={value}", "--drive-frequency", "50"]) == 2
    err = _one_line_error(capsys)
    assert f"--measured-f3={float(value)!r}: must be a positive, finite number (Hz)" in err
    assert "spans only" not in err


@pytest.mark.parametrize("option", ["--target-f3", "--drive-frequency"])
def test_retune_refuses_a_nan_target_or_drive(capsys, option):
    """The target's frequency and the drive's the same way (a NaN target passed on to the
    root finder's range message; an infinite drive was accepted as > 0)."""
    assert main(["retune", "bfv", "--measured-f3", "49.6", f"{option}=nan"]) == 2
    assert f"{option}=nan: must be a positive, finite number (Hz)" in _one_line_error(capsys)
    assert main(["retune", "bfv", "--measured-f3", "49.6", f"{option}=inf"]) == 2
    assert f"{option}=inf: must be a positive" in _one_line_error(capsys)


# ----------------------------------------------------------------------- Sobol seed (item 13)
def test_global_sensitivity_with_seed_0_is_reproducible(bfv):
    """SALib seeds its bootstrap only when the seed is truthy, so the default seed 0 drew the
    resamples from numpy's global state: the confidence half-widths changed from run to run.
    Two runs with seed 0 give identical half-widths; seeds 0 and 1 give different ones (the
    seed reaches the bootstrap at all)."""
    from feeder_model.studies.sobol import global_sensitivity
    from feeder_model.studies.spec import parse_spec
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                                      "bowl_mass": {"uniform": {"rel": 0.03}}},
                       "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0}},
                      bfv.params)

    def half_widths(seed):
        indices = global_sensitivity(bfv.params, spec, 256, seed=seed, feed=False)
        return [v[c] for by in indices.values() for v in by.values()
                for c in ("first_conf", "total_conf")]

    first = half_widths(0)
    np.random.seed(12345)    # the global state SALib fell back on: moved between the runs
    assert half_widths(0) == first
    assert half_widths(1) != first


# ----------------------------------------------------------------------- spec numbers (item 23)
def test_spec_numbers_without_a_dot_read_as_the_params_files_read_them(tmp_path, capsys, bfv):
    """PyYAML (YAML 1.1) reads `1e4`, `35e4` and `3.0e5` (no sign in the exponent) as
    strings, so the spec refused them as "not a number" while a params file takes
    `spring_stiffness: 35e4`. A uniform law written `{low: 33e4, high: 3.7e5}` is the same
    study as `{low: 330000.0, high: 370000.0}`: the
    same builds, the same yield to the last digit (the spec read as the params files are,
    rcl's rules, one source of truth)."""
    spec = ("parameters:\n  spring_stiffness: {{uniform: {{low: {lo}, high: {hi}}}}}\n"
            "operating_point: {{frequency_hz: 5e1, magnet_force: 325}}\n"
            "criteria: {{mode3_window_hz: [50.5, 53.0], max_floor_force_n: 1.2e2}}\n")
    yields = []
    for lo, hi, name in (("33e4", "3.7e5", "a.yaml"), ("330000.0", "370000.0", "b.yaml")):
        path = _write(tmp_path, spec.format(lo=lo, hi=hi), name)
        assert main(["tolerance", "bfv", "--spec", path, "--samples", "2000", "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["parameters"]["spring_stiffness"] == {"kind": "uniform", "low": 330000.0,
                                                          "high": 370000.0}
        yields.append(data["yield"])
    assert yields[0] == yields[1]


def test_a_key_given_twice_in_a_spec_is_refused(tmp_path, capsys):
    """A duplicated key kept only the second mapping (PyYAML), silently: refused as in the
    params files, naming the key and its line."""
    path = _write(tmp_path, "parameters:\n  bowl_mass: {uniform: {rel: 0.03}}\n"
                            "  bowl_mass: {uniform: {rel: 0.3}}\n"
                            "operating_point: {frequency_hz: 50.0}\n")
    assert main(["tolerance", "bfv", "--spec", path, "--samples", "10"]) == 2
    assert "duplicate key 'bowl_mass' (line 3)" in _one_line_error(capsys)


# ----------------------------------------------------------------------- physical range (item 20)
@pytest.mark.parametrize("entry, message", [
    ("spring_stiffness: {normal: {mean: -1.0e6, sigma: 1000.0}}",
     "parameters.spring_stiffness.normal: the distribution (mean -1e+06, sigma 1000) lies "
     "entirely outside the physical range [1, 1e+10] N/m"),
    ("modal_damping_3: {uniform: {low: 2.0, high: 3.0}}",
     "parameters.modal_damping_3.uniform: the distribution (low 2, high 3) lies entirely "
     "outside the physical range [0.001, 0.999]"),
    ("modal_damping_1: {normal: {mean: 0.5, sigma: 1.0}, truncate: [1.5, 2.0]}",
     "parameters.modal_damping_1.normal: the distribution (mean 0.5, sigma 1, truncated to "
     "[1.5, 2]) lies entirely outside the physical range [0.001, 0.999]"),
])
@pytest.mark.parametrize("mode", ["count", "truncate"])
def test_a_law_entirely_outside_the_physical_range_is_a_spec_error(tmp_path, capsys, entry,
                                                                  message, mode):
    """Every build of such a law is out of range: the study reported "yield 0 %" (count) as if
    the production failed, where the spec is wrong. One line naming the parameter, its law
    and the range, exit 2, with either out_of_range policy. (A spring stiffness of -1000 kN/m
    has probability Phi((1 - -1e6) / 1e3) - 1 = 0 to double precision of being >= 1 N/m.)"""
    path = _write(tmp_path, f"parameters:\n  {entry}\nout_of_range: {mode}\n"
                            "operating_point: {frequency_hz: 50.0, magnet_force: 325.0}\n")
    assert main(["tolerance", "bfv", "--spec", path, "--samples", "100"]) == 2
    err = _one_line_error(capsys)
    assert message in err and "yield" not in err


def test_a_law_partly_inside_the_range_still_counts_its_outside_builds(bfv):
    """The refusal is for no probability inside, not for some outside: a normal spring
    stiffness of mean 1 N/m (half its mass below the range's 1 N/m) is a study whose
    outside_physical_range share is 1/2 (Phi(0)), within 4 binomial sigmas at 4000 builds."""
    from feeder_model.studies.montecarlo import tolerance_study
    from feeder_model.studies.spec import parse_spec
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"mean": 1.0,
                                                                      "sigma": 0.5}}},
                       "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0}},
                      bfv.params)
    share = tolerance_study(bfv.params, spec, 4000, seed=3).to_dict()["failures"][
        "outside_physical_range"]
    assert share == pytest.approx(0.5, abs=4 * 0.5 / np.sqrt(4000))


# ----------------------------------------------------------------------- scale (item 9)
THREE = ("parameters:\n  spring_stiffness: {normal: {sigma_rel: 0.05}}\n"
         "  bowl_mass: {uniform: {rel: 0.03}}\n"
         "  mount_stiffness_vertical: {lognormal: {sigma_rel: 0.15}}\n"
         "operating_point: {frequency_hz: 50.0, magnet_force: 325.0}\n"
         "criteria: {mode3_window_hz: [50.5, 53.0], max_floor_force_n: 120.0}\n")


def test_each_chunk_draws_the_very_builds_of_the_whole_draw(bfv):
    """Chunks drawn on their own (the generator advanced to their numbers) are the columns of
    the whole draw: u = default_rng(seed).random((d, n)) then each inverse CDF, computed here
    with scipy.stats directly. Catches a chunk drawn from a seed of its own (results that
    change with the chunk size), rows and columns swapped in the advance (j n + start), or a
    chunk starting one number off."""
    import scipy.stats

    from feeder_model.studies.sampling import draw_chunk
    from feeder_model.studies.spec import parse_spec
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                                      "bowl_mass": {"uniform": {"rel": 0.03}}},
                       "operating_point": {"frequency_hz": 50.0}}, bfv.params)
    n, seed = 1000, 11
    u = np.random.default_rng(seed).random((2, n))
    k0, m0 = bfv.params.spring_stiffness, bfv.params.bowl_mass
    stiffness = scipy.stats.norm(k0, 0.05 * k0).ppf(u[0])
    mass = scipy.stats.uniform(0.97 * m0, 0.06 * m0).ppf(u[1])
    for start, size in ((0, n), (0, 1), (417, 250), (999, 1)):
        chunk = draw_chunk(spec, n, seed, start, size)
        np.testing.assert_allclose(chunk["spring_stiffness"], stiffness[start:start + size],
                                   rtol=1e-14)
        np.testing.assert_allclose(chunk["bowl_mass"], mass[start:start + size], rtol=1e-14)


@pytest.mark.parametrize("samples", ["100000000", "10000001"])
def test_a_study_too_large_for_memory_is_refused_in_one_line(tmp_path, capsys, monkeypatch,
                                                            samples):
    """`tolerance --samples 100000000` was allowed and drew every build up front (~29 GB, a
    traceback). The limit is 1e7 builds, ~150 B each in the result: one line naming it and
    the memory asked for (1e8 x 150 B = 15 GB), before any build is drawn."""
    from feeder_model.studies import montecarlo, sampling
    for module, name in ((sampling, "draw_chunk"), (sampling, "draw_samples"),
                         (montecarlo, "draw_samples")):
        monkeypatch.setattr(module, name, lambda *a, **k: pytest.fail("drew builds"),
                            raising=False)
    path = _write(tmp_path, THREE)
    assert main(["tolerance", "bfv", "--spec", path, "--samples", samples]) == 2
    err = _one_line_error(capsys)
    assert f"--samples={samples}: at most 10000000 builds" in err
    assert f"{int(samples) * 150 / 1e9:.3g} GB for {samples}" in err


def test_a_study_keeps_about_150_bytes_a_build(bfv, tmp_path):
    """Constant work memory: the study draws and evaluates chunk by chunk, so the peak grows
    by what the result keeps of a build (3 parameters and 15 outputs of 8 bytes, the flags:
    ~150 B), not by the whole draw too (the uniforms, the values, the list of every
    chunk's outputs and their concatenation: 227 B a build measured before the fix, plus
    the peaks of the summaries). tracemalloc's peaks at 2 and 4 chunks of 65 536 builds
    differ by at most 170 B a build (measured: 145)."""
    from feeder_model.studies.montecarlo import tolerance_study
    from feeder_model.studies.spec import load_spec
    spec = load_spec(_write(tmp_path, THREE), bfv.params)
    tolerance_study(bfv.params, spec, 100, seed=1)     # the kernel compiled or loaded
    peaks = []
    for n in (2 * 65536, 4 * 65536):
        tracemalloc.start()
        try:
            result = tolerance_study(bfv.params, spec, n, seed=1)
            result.to_dict()
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        del result
    per_build = (peaks[1] - peaks[0]) / (2 * 65536)
    assert per_build <= 170.0, per_build


def test_sensitivity_beyond_the_bootstrap_limit_is_refused(tmp_path, capsys, monkeypatch):
    """`sensitivity --global --samples 1048576` ran past 2 minutes and 7 GB (SALib's bootstrap
    holds N x 100 resamples of each output): refused in one line naming the limit 2^16,
    before the Saltelli design is drawn; 2^16 itself is a valid base count."""
    from SALib.sample import sobol as saltelli

    from feeder_model.studies.sobol import check_base_samples
    monkeypatch.setattr(saltelli, "sample", lambda *a, **k: pytest.fail("drew the design"))
    path = _write(tmp_path, THREE)
    assert main(["sensitivity", "bfv", "--global", "--spec", path, "--samples",
                 "1048576"]) == 2
    assert "--samples=1048576: at most 2^16 = 65536 (SALib's bootstrap" in \
        _one_line_error(capsys)
    assert check_base_samples(65536) == 65536


# ----------------------------------------------------------------------- lost cluster (item 10)
_STARTED = threading.Event()
_RELEASE = threading.Event()


def _blocking_chunk(block, **kwargs):
    """A study's task that waits (on an event, bounded) until the test has closed its worker."""
    _STARTED.set()
    _RELEASE.wait(30.0)
    return {}


def test_a_cluster_that_loses_its_last_worker_gives_one_line(tmp_path, capsys, monkeypatch):
    """`--scheduler` on a cluster whose last worker leaves mid-study: the scattered feeder and
    spec go with it, Dask cancels the tasks and the CLI printed a 28-line traceback
    (FutureCancelledError). An in-process LocalCluster of one worker, closed while the
    study's only task runs: one line naming the option, the chunks done (0 of 1) and the
    reason, exit 2, within seconds (every wait bounded by an event)."""
    import logging
    import time

    from distributed import LocalCluster

    from feeder_model.studies import montecarlo
    monkeypatch.setattr(montecarlo, "evaluate_chunk", _blocking_chunk, raising=False)
    monkeypatch.setattr(montecarlo, "evaluate_builds", _blocking_chunk)
    _STARTED.clear()
    _RELEASE.clear()
    path = _write(tmp_path, THREE)
    cluster = LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                           dashboard_address=None, silence_logs=logging.CRITICAL)
    try:
        address = cluster.scheduler_address
        worker = next(iter(cluster.workers.values()))

        def close_the_worker():
            if _STARTED.wait(30.0):
                cluster.sync(worker.close)

        closer = threading.Thread(target=close_the_worker, daemon=True)
        closer.start()
        start = time.monotonic()
        status = main(["tolerance", "bfv", "--spec", path, "--samples", "200",
                       "--scheduler", address])
        elapsed = time.monotonic() - start
        _RELEASE.set()
        closer.join(30.0)
        assert _STARTED.is_set() and status == 2
        err = _one_line_error(capsys)
        assert err.startswith(f"feeder-model: error: --scheduler={address!r}: the Dask "
                              "cluster lost the study's tasks after 0 of 1 chunks")
        assert "CancelledError" in err and elapsed < 30.0
    finally:
        _RELEASE.set()
        cluster.close()


def test_a_scheduler_without_workers_gives_one_line(tmp_path, capsys):
    """A scheduler that answers but has no worker: scattering the feeder to every worker
    ended in a traceback ("TimeoutError: No valid workers found"). One line naming the
    address and what to start, exit 2."""
    import logging

    from distributed import LocalCluster
    path = _write(tmp_path, THREE)
    cluster = LocalCluster(n_workers=0, processes=False, dashboard_address=None,
                           silence_logs=logging.CRITICAL)
    try:
        address = cluster.scheduler_address
        assert main(["tolerance", "bfv", "--spec", path, "--samples", "100", "--scheduler",
                     address]) == 2
        assert f"--scheduler={address!r}: the scheduler has no workers; start some" in \
            _one_line_error(capsys)
    finally:
        cluster.close()
