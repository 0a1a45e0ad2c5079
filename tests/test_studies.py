"""Tolerance studies (feeder_model.studies): Monte Carlo yield, Sobol indices, re-tuning.

References: the exact yield from the normal CDF at the stiffness limits of the mode-3
window (found by root finding on the scalar model: mode 3 rises monotonically with k_s), the
closed-form Sobol indices of a linear function, and builds with a known spring stiffness.
"""

import json

import numpy as np
import pytest
import scipy.optimize
import scipy.stats

import feeder_model
from feeder_model.cli.main import main
from feeder_model.studies.montecarlo import tolerance_study
from feeder_model.studies.retune import retune
from feeder_model.studies.sobol import global_sensitivity, sobol_indices
from feeder_model.studies.spec import parse_spec

WINDOW = (50.5, 53.0)
SIGMA_REL = 0.05
#: Three chunks of the Monte Carlo (CHUNK = 65536): 2 workers really share the work.
N_BUILDS = 150_000
EXAMPLE_SPEC = {
    "parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                   "bowl_mass": {"uniform": {"rel": 0.03}},
                   "mount_stiffness_vertical": {"lognormal": {"sigma_rel": 0.15}}},
    "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0},
    "criteria": {"mode3_window_hz": list(WINDOW), "max_floor_force_n": 120.0},
}


def stiffness_spec(**extra):
    spec = {"parameters": {"spring_stiffness": {"normal": {"sigma_rel": SIGMA_REL}}},
            "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0},
            "criteria": {"mode3_window_hz": list(WINDOW)}}
    spec.update(extra)
    return spec


def mode3_stiffness(model, f3, count=None):
    """k_s that puts mode 3 at f3 (scalar model, Brent)."""
    count = count or model.params.spring_count

    def gap(k):
        return model.with_parameters(spring_stiffness=k,
                                     spring_count=count).natural_frequencies[2] - f3
    return scipy.optimize.brentq(gap, 1e4, 1e7, xtol=1e-6)


def exact_window_probability(model, lo_k, hi_k):
    k0 = model.params.spring_stiffness
    dist = scipy.stats.norm(k0, SIGMA_REL * k0)
    return dist.cdf(hi_k) - dist.cdf(lo_k)


def wilson(successes, n):
    ci = scipy.stats.binomtest(successes, n).proportion_ci(0.95, method="wilson")
    return ci.low, ci.high


@pytest.fixture(scope="module")
def yield_json(tmp_path_factory):
    """tolerance --json with --workers 1 and --workers 2 and in one process (the same seed)."""
    path = tmp_path_factory.mktemp("tol") / "tol.yaml"
    path.write_text(json.dumps(stiffness_spec()))
    out = {}
    for label, extra in (("process", []), ("w1", ["--workers", "1"]), ("w2", ["--workers", "2"])):
        import contextlib
        import io
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            assert main(["tolerance", "bfv", "--spec", str(path), "--samples", str(N_BUILDS),
                         "--seed", "7", "--json", *extra]) == 0
        out[label] = json.loads(buffer.getvalue())
    return out


@pytest.mark.slow
def test_yield_equals_the_exact_probability(yield_json, bfv):
    """Only k_s ~ N(k0, 5 % k0) and a mode-3 window: a build passes iff k_lo <= k_s <= k_hi,
    so the yield is Phi(k_hi) - Phi(k_lo) (0.6669). The estimate's 95 % Wilson interval must
    contain it. Catches sigma_rel applied to the wrong scale, a window test on the wrong
    mode, a biased sampler (e.g. u in [0, 1) mapped through a shifted inverse CDF)."""
    data = yield_json["process"]
    exact = exact_window_probability(bfv, mode3_stiffness(bfv, WINDOW[0]),
                                     mode3_stiffness(bfv, WINDOW[1]))
    assert data["samples"] == N_BUILDS
    low, high = data["yield_ci"]
    assert low <= exact <= high
    passed = round(data["yield"] * N_BUILDS)
    assert (low, high) == pytest.approx(wilson(passed, N_BUILDS), abs=1e-12)
    assert data["failures"]["mode3_window_hz"] == pytest.approx(1.0 - data["yield"], abs=1e-12)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_json_with_1_and_2_workers(yield_json):
    """Catches samples drawn per worker or per task (a different stream), results gathered
    in completion order, or chunks lost or doubled on a cluster."""
    assert yield_json["w1"] == yield_json["process"]
    assert yield_json["w2"] == yield_json["process"]


@pytest.mark.slow
def test_retune_share_equals_the_exact_probability(yield_json, bfv):
    """Mode 3 depends on n_s k_s only (s = n_s k_s / cos^2 phi_z): with one spring more a
    build lands in the window iff k_lo n/(n+1) <= k_s <= k_hi n/(n+1). The share of the
    out-of-window builds that +1 spring retunes is that probability (outside the window)
    over P(outside), within its Wilson interval. Catches a share over all builds, or the
    spring count changed in the wrong direction."""
    data = yield_json["process"]
    n = bfv.params.spring_count
    lo_k, hi_k = mode3_stiffness(bfv, WINDOW[0]), mode3_stiffness(bfv, WINDOW[1])
    k0 = bfv.params.spring_stiffness
    dist = scipy.stats.norm(k0, SIGMA_REL * k0)
    scale = n / (n + 1)
    inside_with_one_more = dist.cdf(min(hi_k * scale, lo_k)) - dist.cdf(lo_k * scale)
    outside = 1.0 - exact_window_probability(bfv, lo_k, hi_k)
    exact = inside_with_one_more / outside
    share = data["retune_share"]["+1"]
    count_outside = round(data["failures"]["mode3_window_hz"] * N_BUILDS)
    low, high = wilson(round(share * count_outside), count_outside)
    assert low <= exact <= high
    assert set(data["retune_share"]) == {"-2", "-1", "+1", "+2"}


def test_samples_outside_the_physical_range_are_counted_or_truncated(bfv):
    """sigma_rel 0.6: P(k_s < 1 N/m, the physical minimum) = Phi((1 - k0) / 0.6 k0) = 4.8 %.
    'count' reports exactly those builds as failures (within the Wilson interval) and
    evaluates none of them; 'truncate' draws from the truncated law (no sample below 1).
    Catches negative stiffnesses silently evaluated or silently clipped."""
    wide = {"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.6}}},
            "operating_point": {"frequency_hz": 50.0}}
    n = 20000
    counted = tolerance_study(bfv.params, parse_spec(wide, bfv.params), n, seed=3)
    k0 = bfv.params.spring_stiffness
    exact = scipy.stats.norm.cdf((1.0 - k0) / (0.6 * k0))
    share = counted.to_dict()["failures"]["outside_physical_range"]
    assert wilson(round(share * n), n)[0] <= exact <= wilson(round(share * n), n)[1]
    below = counted.samples["spring_stiffness"] < 1.0
    assert np.all(np.isnan(counted.outputs["natural_frequency_3"][below]))
    truncated = tolerance_study(bfv.params, parse_spec(dict(wide, out_of_range="truncate"),
                                                       bfv.params), n, seed=3)
    assert truncated.samples["spring_stiffness"].min() >= 1.0
    assert "outside_physical_range" not in truncated.to_dict()["failures"]


def test_target_acceleration_operating_point(bfv):
    """The drive raises the force until the bowl reaches 20 m/s^2, up to 400 N: builds below
    the limit reach the target exactly (the model is linear in the force), the others run at
    400 N and fall short. Catches the force not capped or the target on another output."""
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}}},
                       "operating_point": {"frequency_hz": 50.0,
                                           "target_bowl_acceleration": 20.0,
                                           "max_magnet_force": 400.0},
                       "criteria": {"min_bowl_acceleration": 19.999}}, bfv.params)
    result = tolerance_study(bfv.params, spec, 2000, seed=5)
    force = result.outputs["magnet_force"]
    accel = result.outputs["acceleration_bowl_vertical"]
    capped = force >= 400.0
    assert 0 < capped.sum() < 2000
    assert np.allclose(accel[~capped], 20.0, rtol=1e-12)
    assert np.all(accel[capped] < 20.0)
    for i in np.flatnonzero(capped)[:5]:
        k = float(result.samples["spring_stiffness"][i])
        p = bfv.with_parameters(spring_stiffness=k).predict(50.0, 400.0)
        assert accel[i] == pytest.approx(p.accelerations["bowl_vertical"], rel=1e-10)
    assert result.yield_ == pytest.approx(1.0 - capped.mean(), abs=1e-12)


def _linear(samples, *, weights):
    return {"y": sum(w * samples[name] for name, w in weights.items())}


@pytest.mark.slow
def test_sobol_indices_of_a_linear_function():
    """y = sum a_i x_i with independent x_i: S_i = S_Ti = a_i^2 Var x_i / sum a_j^2 Var x_j,
    for a normal, a uniform and a lognormal input from the spec parser, through
    sobol_indices (the code path of global_sensitivity). Catches inputs mapped through the
    wrong inverse CDF (e.g. uniform bounds as mean/sigma), a lognormal sigma_rel read as
    sigma of ln x, or columns of the Saltelli design permuted."""
    base = feeder_model.load("bfv").params
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                                      "bowl_mass": {"uniform": {"rel": 0.10}},
                                      "mount_stiffness_vertical": {"lognormal":
                                                                   {"sigma_rel": 0.15}}},
                       "operating_point": {"frequency_hz": 50.0}}, base)
    weights = {"spring_stiffness": 1.0, "bowl_mass": 2.0e4, "mount_stiffness_vertical": 0.5}
    variance = {"spring_stiffness": (0.05 * 350000.0) ** 2,
                "bowl_mass": (2 * 0.10 * 24.0) ** 2 / 12.0,
                "mount_stiffness_vertical": (0.15 * 180000.0) ** 2}
    contributions = {k: weights[k] ** 2 * variance[k] for k in weights}
    total = sum(contributions.values())
    indices = sobol_indices(spec.parameters, _linear, 4096, seed=11,
                            shared={"weights": weights})["y"]
    for name, c in contributions.items():
        assert indices[name]["first"] == pytest.approx(c / total, abs=0.02)
        assert indices[name]["total"] == pytest.approx(c / total, abs=0.02)


@pytest.mark.parametrize("preset", ["bfv", "bft"])
def test_sobol_indices_of_the_presets_are_consistent(preset):
    """For any model: 0 <= S_i <= S_Ti and sum S_i <= 1, within the bootstrap confidence.
    Catches first and total indices swapped, or outputs of different builds mixed up
    between the Saltelli matrices (which breaks these bounds)."""
    model = feeder_model.load(preset)
    spec = parse_spec(dict(EXAMPLE_SPEC, operating_point={"frequency_hz": 50.0}), model.params)
    indices = global_sensitivity(model.params, spec, 1024, seed=2, feed=False)
    assert set(indices) == {"natural_frequency_3", "acceleration_bowl_vertical",
                            "acceleration_bowl_tangential", "floor_force_vertical",
                            "floor_force_tangential"}
    for output, by_parameter in indices.items():
        first = sum(v["first"] for v in by_parameter.values())
        conf = sum(v["first_conf"] for v in by_parameter.values())
        assert first <= 1.0 + conf, output
        for name, v in by_parameter.items():
            assert v["first"] <= v["total"] + v["first_conf"] + v["total_conf"], (output, name)
    # Mode 3 is the spring mode: the spring stiffness dominates it (5 % vs 3 % on the mass).
    assert indices["natural_frequency_3"]["spring_stiffness"]["total"] > 0.8


def test_retune_recovers_a_known_spring_stiffness(bfv):
    """A build with 4 springs of 320 kN/m: its mode 3 (scalar model) gives back 320 kN/m;
    the 'new' option at 4 springs puts mode 3 on drive x 1.03 = 51.5 Hz; the 'measured'
    option at 5 springs is the scalar model with 5 springs of 320 kN/m. Catches a root found
    on the wrong mode, the margin applied below the drive, or options with the nominal
    rather than the inferred stiffness."""
    built = bfv.with_parameters(spring_stiffness=320000.0)
    result = retune(bfv, built.natural_frequencies[2], drive_frequency_hz=50.0, margin=0.03)
    assert result.spring_stiffness_inferred == pytest.approx(320000.0, rel=1e-9)
    assert result.target_f3_hz == pytest.approx(51.5, rel=1e-15)
    new4 = [o for o in result.options if o.springs == "new" and o.spring_count == 4][0]
    assert new4.mode3_hz == pytest.approx(51.5, rel=1e-9)
    five = [o for o in result.options if o.springs == "measured" and o.spring_count == 5][0]
    reference = bfv.with_parameters(spring_stiffness=320000.0, spring_count=5)
    assert five.mode3_hz == pytest.approx(reference.natural_frequencies[2], rel=1e-12)
    assert five.bowl_vertical == pytest.approx(
        reference.predict(50.0).accelerations["bowl_vertical"], rel=1e-12)


@pytest.mark.parametrize("spec_text,message", [
    ("parameters: {spring_stifness: {normal: {sigma: 1.0}}}\n"
     "operating_point: {frequency_hz: 50}\n", "spring_stifness: unknown parameter"),
    ("parameters: {spring_stiffness: {normal: {sigma: -1.0}}}\n"
     "operating_point: {frequency_hz: 50}\n",
     "parameters.spring_stiffness.normal.sigma=-1.0: must be > 0"),
    ("parameters: {spring_stiffness: {normal: {sigma_rel: 0.05}}}\n"
     "operating_point: {frequency_hz: 50}\ncriteria: {mode3_window_hz: [53, 50]}\n",
     "criteria.mode3_window_hz=[53, 50]: lo must be < hi"),
    ("parameters: {bowl_mass: {uniform: {low: 25, high: 24}}}\n"
     "operating_point: {frequency_hz: 50}\n", "lo must be < hi"),
])
def test_bad_specs_give_one_line_and_exit_2(tmp_path, capsys, spec_text, message):
    """Catches a traceback, a silently ignored key or a negative sigma accepted."""
    path = tmp_path / "tol.yaml"
    path.write_text(spec_text)
    assert main(["tolerance", "bfv", "--spec", str(path), "--samples", "10"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


@pytest.mark.slow
def test_an_unreachable_scheduler_gives_one_line_and_exit_2(tmp_path, capsys):
    """Nothing listens on port 9 of loopback: a short connect timeout, one line. Catches a
    hang, or a traceback from distributed."""
    path = tmp_path / "tol.yaml"
    path.write_text(json.dumps(stiffness_spec()))
    assert main(["tolerance", "bfv", "--spec", str(path), "--samples", "10",
                 "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler='tcp://127.0.0.1:9'" in err


@pytest.mark.slow
def test_plot_and_csv_files(tmp_path, capsys):
    """One CSV row per build with the sampled parameter and pass flag consistent with the
    window; a PNG written. Catches rows out of order with their outputs."""
    path = tmp_path / "tol.yaml"
    path.write_text(json.dumps(stiffness_spec()))
    csv_path, png = tmp_path / "builds.csv", tmp_path / "hist.png"
    assert main(["tolerance", "bfv", "--spec", str(path), "--samples", "500", "--csv",
                 str(csv_path), "--plot", str(png)]) == 0
    rows = csv_path.read_text().splitlines()
    assert len(rows) == 501
    header = rows[0].split(",")
    assert header[0] == "spring_stiffness [N/m]" and header[-1] == "pass"
    f3_col = header.index("natural_frequency_3 [Hz]")
    for row in rows[1:]:
        cells = row.split(",")
        inside = WINDOW[0] <= float(cells[f3_col]) <= WINDOW[1]
        assert cells[-1] == ("1" if inside else "0")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "yield" in capsys.readouterr().out


def test_local_sensitivity_still_needs_a_frequency(capsys):
    """The old form of `sensitivity` is unchanged; without --global it needs --frequency.
    Catches --global breaking the local command."""
    assert main(["sensitivity", "bfv", "--frequency", "49", "--json"]) == 0
    assert "parameters" in json.loads(capsys.readouterr().out)
    assert main(["sensitivity", "bfv"]) == 2
    assert "--frequency: required" in capsys.readouterr().err


def test_min_feed_rate_criterion_counts_the_slow_builds(bfv):
    """12 builds with k_s +-5 % and a 150 parts/min minimum: a build fails exactly when the
    scalar model's convey() gives less. Catches the feed rate of another build (chunks of 16
    misaligned) or the criterion's inequality reversed."""
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}}},
                       "operating_point": {"frequency_hz": 50.0, "magnet_force": 300.0},
                       "criteria": {"min_feed_rate": 150.0}}, bfv.params)
    result = tolerance_study(bfv.params, spec, 20, seed=4)
    for i in range(20):
        k = float(result.samples["spring_stiffness"][i])
        rate = bfv.with_parameters(spring_stiffness=k).convey(50.0, 300.0).feed_rate
        assert result.outputs["feed_rate"][i] == pytest.approx(rate, rel=1e-10)
        assert result.failed["min_feed_rate"][i] == (rate < 150.0)
    assert 0 < result.failed["min_feed_rate"].sum() < 20


def test_a_toleranced_magnet_force_drives_each_build(bfv):
    """Magnet force 10 % normal, operating point frequency only: each build's bowl
    acceleration is its own force times the scalar model's response to 1 N (linear model).
    Catches a sampled force silently replaced by the config's 325 N."""
    spec = parse_spec({"parameters": {"magnet_force": {"normal": {"sigma_rel": 0.1}}},
                       "operating_point": {"frequency_hz": 50.0}}, bfv.params)
    result = tolerance_study(bfv.params, spec, 500, seed=8)
    per_newton = bfv.predict(50.0, 1.0).accelerations["bowl_vertical"]
    force = result.samples["magnet_force"]
    assert np.allclose(result.outputs["acceleration_bowl_vertical"], force * per_newton,
                       rtol=1e-12, atol=0.0)
    assert np.std(force) == pytest.approx(32.5, rel=0.1)
