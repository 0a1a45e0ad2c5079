"""The benchmarks' own code (bench/core_bench.py) on tiny sizes: the baselines agree with the
model, so the benchmark scripts cannot rot. Numbers only, no timing asserted."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import feeder_model

BENCH = Path(__file__).resolve().parents[1] / "bench" / "core_bench.py"
pytestmark = pytest.mark.skipif(not BENCH.is_file(), reason="bench/ not in this tree")


@pytest.fixture(scope="module")
def core_bench():
    spec = importlib.util.spec_from_file_location("feeder_model_core_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("preset", ["bfv", "bft"])
def test_naive_eigh_per_call_baseline_equals_predict(core_bench, preset):
    model = feeder_model.load(preset)
    worst = core_bench.check_predict_agreement(model, [0.5, 8.0, 14.1, 49.0, 52.0, 300.0])
    assert worst["relative_to_modal_terms"] <= 1e-12


@pytest.mark.parametrize("preset", ["bfv", "bft"])
def test_state_space_and_direct_solve_baselines_equal_sweep(core_bench, preset):
    pytest.importorskip("control")
    model = feeder_model.load(preset)
    worst = core_bench.check_sweep_agreement(model, np.geomspace(0.5, 500.0, 300))
    assert worst["python_control"] <= 1e-9 and worst["numpy_direct_solve"] <= 1e-9


@pytest.mark.slow
def test_bench_sections_run_tiny(core_bench):
    pytest.importorskip("control")
    predict = core_bench.bench_predict(repeats=200, naive_repeats=20, check_points=5)
    assert predict["agreement_worst_error"]["relative_to_modal_terms"] <= 1e-12
    assert predict["model_predict"]["samples"] == 200
    sweep = core_bench.bench_sweep(points=3000, repeats=1, control_points=300, control_repeats=1,
                                   check_points=50)
    assert max(sweep["agreement_worst_relative_error"].values()) <= 1e-9
    assert sweep["model_sweep"]["points_per_s"] > 0
