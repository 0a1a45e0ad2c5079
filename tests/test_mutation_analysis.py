"""The analysis toolkit (feeder_model/analysis): the tests written for its mutation samples
(docs/mutation_testing.md, issue 25).

References: the paper's tables (feeder_model.core.paper: Table 4's frequencies, Table 5's mode
shapes), closed forms (the quasi-static compliance of a base on its mounts, a single-DOF
resonance, the sensitivity of a natural frequency ``df/dk = f / (2 k)`` to a spring-only change),
and hand computations of the documented JSON keys.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from feeder_model.core import paper
from feeder_model.core.errors import FeederConfigError
from feeder_model.analysis import frf_sum, operating_point, point_inertance
from feeder_model.analysis.inertance import point_map
from feeder_model.analysis.quantities import SCALAR_UNITS


# --------------------------------------------------------------------------- inertance
def test_quasi_static_point_compliance_is_the_mounts_alone(bfv):
    """At 0.01 Hz a force on the base or the bowl moves the whole feeder on its mounts with
    the springs unloaded: the base's vertical point compliance is ``1 / (n_m k_mv)``, the
    base's tangential one (a torque ``F r_m`` on ``n_m k_mh r_m^2``) ``1 / (n_m k_mh)``, and the
    bowl's tangential point (at ``r_p``) follows the base's twist, ``(r_p / r_m) / (n_m k_mh)``.
    Catches a wrong radius in the point map (``r_p`` for ``r_m`` or a dropped radius), a
    vertical row scaled, and the inertance's ``-omega^2`` with another power or sign."""
    p = bfv.params
    f = 0.01
    compliance = (point_inertance(bfv, [f])[0] / -(2 * math.pi * f) ** 2).real
    kv, kh = p.mount_count * p.mount_stiffness_vertical, p.mount_count * p.mount_stiffness_horizontal
    assert compliance[0, 0] == pytest.approx(1 / kv, rel=1e-4)
    assert compliance[0, 2] == pytest.approx(1 / kv, rel=1e-4)  # the bowl rides along
    assert compliance[1, 1] == pytest.approx(1 / kh, rel=1e-4)
    assert compliance[1, 3] == pytest.approx(p.spring_radius / p.mount_radius / kh, rel=1e-4)
    assert abs(compliance[0, 1]) < 1e-8 / kv  # no vertical-tangential coupling at the base


def test_point_map_gives_the_point_motions_of_the_paper_mode_shapes(bfv):
    """Each mode ``(zb, theta_b, zp)`` mapped to the four points is ``(zb, r_m theta_b, zp,
    r_p theta_p)`` with the mode's own twist ``theta_p`` (Table 5 to 2 %). Catches the radii of
    the map swapped or dropped and the dependent twist row left out."""
    p = bfv.params
    table5 = np.array(paper.TABLE5_MODE_SHAPES["bfv"], dtype=float)  # rows zb, tb, zp, tp
    for j in range(3):
        shape = bfv.mode_shapes[:, j]
        points = point_map(bfv) @ shape[:3]
        expected = np.array([1.0, p.mount_radius * table5[1, j], table5[2, j],
                             p.spring_radius * table5[3, j]])
        np.testing.assert_allclose(points, expected, rtol=0.02, atol=1e-3)


def test_the_modulus_sum_adds_the_sixteen_moduli_in_g_per_newton(bfv):
    """The default FRF-sum at 20 Hz is the sum of the 16 moduli over g (9.80665 m/s^2).
    Catches the modulus taken after the sum (the complex kind) and another unit."""
    inertance = point_inertance(bfv, [20.0])[0]
    expected = sum(abs(inertance[i, j]) for i in range(4) for j in range(4)) / 9.80665
    assert frf_sum(bfv, [20.0])[0] == pytest.approx(expected, rel=1e-12)
    assert frf_sum(bfv, [20.0])[0] > frf_sum(bfv, [20.0], kind="complex")[0]


def test_an_unknown_frf_sum_kind_is_one_line_naming_it(bfv):
    """Bad input: one line naming the key, the value and the kinds there are (m5b, the fifth
    session's sample). Catches the ValueError raised without its message."""
    with pytest.raises(ValueError) as info:
        frf_sum(bfv, [20.0], kind="other")
    assert str(info.value) == "kind='other': must be 'modulus' or 'complex'"


# --------------------------------------------------------------------------- quantities
def test_operating_point_holds_table5_mode3_and_its_ratios(bfv, bft):
    """Mode 3 normalized to zb = 1 is Table 5's (BFV: theta_b 28.4 rad/m, zp -1.16, theta_p
    -22.2 rad/m; BFT: -20.5, -3.14, 61.9) and the ratios are zp/zb and
    theta_p/theta_b of it. Catches another mode's column, a ratio of the wrong entries and the
    flat names mapped to the wrong entries."""
    for model, name, f in ((bfv, "bfv", 49.0), (bft, "bft", 49.3)):
        table = paper.TABLE5_MODE_SHAPES[name]
        zb, tb, zp, tp = (row[2] for row in table)
        point = operating_point(model, f)
        np.testing.assert_allclose(point.mode3_shape, (zb, tb, zp, tp), rtol=0.02)
        ratios = point.mode3_ratios
        assert ratios["zp/zb"] == pytest.approx(zp / zb, rel=0.02)
        assert ratios["theta_p/theta_b"] == pytest.approx(tp / tb, rel=0.02)
        scalars = point.scalars()
        assert set(scalars) == set(SCALAR_UNITS)
        assert scalars["mode3_theta_b"] == pytest.approx(tb, rel=0.02)
        assert scalars["mode3_zp"] == pytest.approx(zp, rel=0.02)
        assert scalars["mode3_theta_p"] == pytest.approx(tp, rel=0.02)
        assert scalars["mode3_zp_over_zb"] == pytest.approx(zp / zb, rel=0.02)
        assert scalars["mode3_theta_p_over_theta_b"] == pytest.approx(tp / tb, rel=0.02)
        for j, fn in enumerate(paper.TABLE4_NUMERICAL_HZ[name]):
            assert scalars[f"natural_frequency_{j + 1}"] == pytest.approx(fn, abs=0.1)


def test_operating_point_scalars_and_json_carry_the_drive(bfv):
    """At 49 Hz and 100 N the accelerations and floor forces are the prediction's, under
    ``acceleration_*`` / ``floor_force_*``, and the JSON names the drive and mode 3 by
    coordinate. Catches the drive's force or frequency dropped (the model's default used) and
    the JSON's keys mixed up."""
    point = operating_point(bfv, 49.0, 100.0)
    reference = bfv.predict(49.0, 100.0)
    assert point.frequency_hz == 49.0 and point.magnet_force_n == 100.0
    scalars = point.scalars()
    for k, v in reference.accelerations.items():
        assert scalars[f"acceleration_{k}"] == pytest.approx(v, rel=1e-12)
    for k, v in reference.floor_forces.items():
        assert scalars[f"floor_force_{k}"] == pytest.approx(v, rel=1e-12)
    # the response is linear in the force: half the force, half the acceleration
    half = operating_point(bfv, 49.0, 50.0)
    assert half.acceleration["bowl_vertical"] == pytest.approx(
        0.5 * point.acceleration["bowl_vertical"], rel=1e-12)
    data = point.to_dict()
    assert data["frequency_hz"] == 49.0 and data["magnet_force_n"] == 100.0
    assert data["mode3_shape"]["zp"] == pytest.approx(-1.16, rel=0.02)
    assert data["mode3_shape"]["theta_p"] == pytest.approx(-22.2, rel=0.02)
    assert data["mode3_ratios"] == point.mode3_ratios
    assert data["natural_frequencies_hz"] == pytest.approx([8.0, 14.1, 52.0], abs=0.1)
    assert data["acceleration"]["bowl_vertical"] == pytest.approx(
        reference.accelerations["bowl_vertical"], rel=1e-12)
    assert data["floor_force"]["vertical"] == pytest.approx(
        reference.floor_forces["vertical"], rel=1e-12)


# --------------------------------------------------------------------------- calibration
def test_bounds_are_the_physical_range_in_log_space():
    """The search range of a fitted parameter is its physical range (the spring stiffness:
    1 N/m to 1e10 N/m), a factor 1e6 below the start where the range's low end is 0 (the
    parts mass), just above that for an open low end (the coil resistance, ``> 0``), and a
    spring angle stays on its side of 90 deg by the singular margin (1 deg). Catches the 0 low
    end taken as it is (log 0), the open end moved by a factor 2 and the angle's edge on the
    wrong side of 90 deg."""
    from feeder_model.analysis.calibration import _bounds
    assert _bounds("spring_stiffness", 3.5e5) == pytest.approx((0.0, math.log(1e10)), abs=1e-12)
    assert _bounds("parts_mass", 2.0) == pytest.approx((math.log(2e-6), math.log(1e5)),
                                                       abs=1e-12)
    low, _ = _bounds("coil_resistance", 2.0)
    assert math.exp(low) > 2e-6 and low == pytest.approx(math.log(2e-6), abs=1e-9)
    assert _bounds("spring_angle_deg", 105.0) == pytest.approx(
        (math.log(91.0 + 1e-6), math.log(179.0)), abs=1e-12)
    assert _bounds("spring_angle_deg", 75.0) == pytest.approx(
        (0.0, math.log(89.0 - 1e-6)), abs=1e-12)


def _log_jacobian(model, keys, h=1e-4):
    """d ln f_j / d ln p_k of the three natural frequencies, by central differences."""
    columns = []
    for key in keys:
        value = getattr(model.params, key)
        up = model.with_parameters(**{key: value * math.exp(h)}).natural_frequencies
        down = model.with_parameters(**{key: value * math.exp(-h)}).natural_frequencies
        columns.append([(math.log(u) - math.log(d)) / (2 * h) for u, d in zip(up, down)])
    return np.array(columns).T


def test_the_weakest_combination_is_the_direction_three_frequencies_cannot_see(bfv):
    """Three natural frequencies and four fitted parameters: the data leave one direction of
    ``ln p`` undetermined, the null space of the (3 x 4) data Jacobian. The reported weakest
    combination is that unit vector: orthogonal to every row of a Jacobian computed here by
    central differences. Catches the reduced SVD (three right singular vectors only: the
    weakest *determined* one reported) and the last row replaced by the second last."""
    from feeder_model.analysis import parse_measured
    from feeder_model.analysis.calibration import calibrate
    result = calibrate(bfv, parse_measured({"natural_frequencies_hz": [7.7, 15.3, 50.1]}))
    keys = [p.name for p in result.parameters]
    w = np.array([result.weakest_combination[k] for k in keys])
    assert np.linalg.norm(w) == pytest.approx(1.0, rel=1e-9)
    jac = _log_jacobian(result.model, keys)
    rows = jac / np.linalg.norm(jac, axis=1, keepdims=True)
    assert np.max(np.abs(rows @ w)) < 1e-3
    assert result.determined == 3


def test_the_uncertainty_of_one_spring_fit_is_sigma_over_the_slope(bfv):
    """One parameter, one frequency, no prior: the 1-sigma of ``ln k`` is
    ``sigma / |d f_3 / d ln k|`` (the slope by central differences; for a spring-only change
    ``d f / d ln k = f / 2`` times the springs' share of mode 3's strain energy), reported as
    the relative ``expm1`` of it; a sigma of 1e6 Hz (log sd far above 20) is reported as None,
    not as an overflow. Catches the None cut-off dropped and the uncertainty of another
    scale."""
    from feeder_model.analysis import parse_measured
    from feeder_model.analysis.calibration import calibrate
    for sigma in (0.5, 1e6):
        obs = parse_measured({"natural_frequencies_hz": [None, None, 52.5],
                              "frequency_sigma_hz": [None, None, sigma]})
        result = calibrate(bfv, obs, fit=["spring_stiffness"], prior_width=None)
        (p,) = result.parameters
        slope = _log_jacobian(result.model, ["spring_stiffness"])[2, 0] * \
            result.model.natural_frequencies[2]
        assert 0.3 * result.model.natural_frequencies[2] < slope < \
            0.5 * result.model.natural_frequencies[2]   # at most f/2 (Rayleigh)
        if sigma < 1:
            assert p.uncertainty == pytest.approx(math.expm1(sigma / slope), rel=1e-3)
        else:
            assert p.uncertainty is None


def test_the_json_of_a_fit_names_bounds_and_the_weakest_combination(bfv):
    """The documented keys of ``calibrate --json``: each fitted parameter's ``bounds`` (its
    physical range: the spring stiffness 1 N/m to 1e10 N/m) and the result's
    ``weakest_combination`` (a unit vector by parameter name). Catches either key renamed."""
    from feeder_model.analysis import parse_measured
    from feeder_model.analysis.calibration import calibrate
    result = calibrate(bfv, parse_measured({"natural_frequencies_hz": [7.7, 15.3, 50.1]}))
    data = result.to_dict()
    spring = next(p for p in data["fitted"] if p["name"] == "spring_stiffness")
    assert spring["bounds"] == pytest.approx([1.0, 1e10])
    weakest = data["weakest_combination"]
    assert set(weakest) == set(
        ("mount_stiffness_vertical", "mount_stiffness_horizontal", "spring_stiffness",
         "bowl_mass"))
    assert math.fsum(v * v for v in weakest.values()) == pytest.approx(1.0, rel=1e-9)


# --------------------------------------------------------------------------- impact
def test_impact_statistics_of_three_tests_are_the_sample_ones():
    """Three specimens: the stiffness is the mean of ``m (2 pi f)^2``, the std the *sample*
    standard deviation (``statistics.stdev``, n - 1) and the spread ``(max - min) / mean``; the
    JSON carries them under their documented keys. Catches the population std (n), a
    one-test std that is not 0, and the JSON keys mixed up."""
    import statistics
    from feeder_model.analysis import impact_stiffness
    masses, freqs = [10.0, 20.0, 30.0], [21.0, 15.2, 12.1]
    ks = [m * (2 * math.pi * f) ** 2 for m, f in zip(masses, freqs)]
    r = impact_stiffness(masses, freqs, "vertical", "t.yaml: ")
    assert r.stiffness == pytest.approx(statistics.mean(ks), rel=1e-12)
    assert r.std == pytest.approx(statistics.stdev(ks), rel=1e-12)
    assert r.spread == pytest.approx((max(ks) - min(ks)) / statistics.mean(ks), rel=1e-12)
    data = r.to_dict()
    assert data["stiffness_n_per_m"] == pytest.approx(statistics.mean(ks), rel=1e-12)
    assert data["std_n_per_m"] == pytest.approx(statistics.stdev(ks), rel=1e-12)
    assert data["spread"] == pytest.approx(r.spread, rel=1e-12)
    assert data["direction"] == "vertical" and data["parameter"] == "mount_stiffness_vertical"
    assert [t["stiffness_n_per_m"] for t in data["tests"]] == pytest.approx(ks, rel=1e-12)
    assert [t["mass_kg"] for t in data["tests"]] == masses
    assert [t["frequency_hz"] for t in data["tests"]] == freqs
    assert data["warning"] == r.warning
    one = impact_stiffness([10.0], [20.0])
    assert one.std == 0.0 and one.spread == 0.0 and one.warning is None and one.parameter is None


def test_impact_spread_warning_sits_at_ten_percent():
    """Two tests whose stiffnesses differ by 9.9 % (of their mean) pass quietly, by 10.1 % the
    warning names the disagreement in whole percent. Catches the threshold moved or inverted
    and a warning for a single test."""
    from feeder_model.analysis import impact_stiffness

    def with_spread(s):   # k2 / k1 = (1 + s/2) / (1 - s/2): spread exactly s
        ratio = (1 + s / 2) / (1 - s / 2)
        return impact_stiffness([10.0, 10.0], [20.0, 20.0 * math.sqrt(ratio)])
    assert with_spread(0.099).warning is None
    warning = with_spread(0.101).warning
    assert warning.startswith("the tests disagree by 10 % (max - min over mean): the mount may "
                              "be nonlinear")


@pytest.mark.parametrize("masses, freqs, direction, message", [
    ([10.0], [20.0, 21.0], None, "t.yaml: impact tests: give one --mass and one --frequency "
     "per test (got 1 masses, 2 frequencies)"),
    ([10.0], [20.0], "up", "t.yaml: direction='up': must be vertical or horizontal"),
    ([10.0, 0.0], [20.0, 21.0], None, "t.yaml: mass[1]=0.0: must be a finite positive number"),
    ([True], [20.0], None, "t.yaml: mass[0]=True: must be a finite positive number"),
    ([10.0], [float("nan")], None, "t.yaml: frequency_hz[0]=nan: must be a finite positive "
     "number"),
])
def test_impact_bad_input_is_one_line_naming_the_source_and_key(masses, freqs, direction,
                                                                message):
    """Each refusal is one line: the source, the key with its index and value, the reason.
    Catches the source prefix dropped, a zero or a boolean mass accepted, and the counts in
    the length message swapped."""
    from feeder_model.analysis import impact_stiffness
    with pytest.raises(FeederConfigError) as info:
        impact_stiffness(masses, freqs, direction, "t.yaml: ")
    assert str(info.value) == message


def test_impact_file_messages_name_the_file_and_the_key(tmp_path):
    """The tests file's refusals quote the file and the key exactly (an unknown key, an
    entry that is not exactly {mass, frequency_hz}, a missing file); a file without a
    direction gives no parameter name. Catches the messages' keys or texts changed."""
    from feeder_model.analysis.impact import read_impact_file
    path = tmp_path / "t.yaml"
    cases = [
        ("tests: [{mass: 1, frequency_hz: 2}]\nunits: SI\nzeta: 1\n",
         f"{path}: units: unknown key (allowed: direction, tests)"),
        ("tests: [{mass: 1, frequency_hz: 2}, {mass: 1}]\n",
         f"{path}: tests[1]: must be a mapping with exactly mass (kg) and frequency_hz (Hz)"),
        ("[1, 2]\n", f"{path}: tests: missing (a list of {{mass, frequency_hz}})"),
        ("tests: {mass: 1}\n", f"{path}: tests: must be a non-empty list"),
    ]
    for content, message in cases:
        path.write_text(content)
        with pytest.raises(FeederConfigError) as info:
            read_impact_file(path)
        assert str(info.value) == message
    path.write_text("tests: [{mass: 10.0, frequency_hz: 20.0}]\n")
    result = read_impact_file(path)
    assert result.direction is None and result.parameter is None
    assert result.stiffness == pytest.approx(10.0 * (2 * math.pi * 20.0) ** 2, rel=1e-12)
    with pytest.raises(FeederConfigError) as info:
        read_impact_file(tmp_path / "none.yaml")
    assert str(info.value) == f"{tmp_path / 'none.yaml'}: no such impact-tests file"


# --------------------------------------------------------------------------- tuning
def test_tuning_json_names_the_target_unit_and_the_load_change(bfv):
    """``tune --json``: an angular target is in rad/s^2, a vertical one in m/s^2, and the
    robustness check's parts-mass change is under ``load_change``. Catches the unit table
    lost and the key renamed."""
    from feeder_model.analysis import tune
    angular = tune(bfv, (45.0, 55.0), target=300.0, quantity="bowl_angular", points=101,
                   load_change=0.25).to_dict()
    assert angular["target_unit"] == "rad/s^2" and angular["load_change"] == 0.25
    vertical = tune(bfv, (45.0, 55.0), points=101).to_dict()
    assert vertical["target_unit"] == "m/s^2" and vertical["load_change"] == 0.5


def test_the_other_objectives_alternative_is_the_least_floor_force(bfv):
    """Tuned for the least magnet force, the alternative "least floor force" is the least
    floor force of the allowed band (a brute-force sweep of the same constraints), and the
    curves hold the floor force per target over the band. Catches the alternative computed
    with the magnet-force cost (the other objective's name mistyped) and the curve's key
    renamed."""
    from feeder_model.analysis import tune
    target, margin = 10.0, 0.03
    r = tune(bfv, (44.0, 56.0), target=target, objective="magnet-force", min_margin=margin)
    alternative = r.alternatives["least floor force"]
    f = np.linspace(44.0, 56.0, 20001)
    s = bfv.sweep(f, 1.0)
    force = target / s.acceleration["bowl_vertical"]
    total = force * np.hypot(s.floor_force["vertical"], s.floor_force["tangential"])
    fn = np.array(bfv.natural_frequencies)
    ok = np.min(np.abs(f[:, None] - fn) / fn, axis=1) >= margin
    assert alternative.floor_force_total == pytest.approx(np.min(total[ok]), rel=1e-6)
    assert alternative.floor_force_total < r.best.floor_force_total
    grid = r.curves["frequency_hz"]
    s = bfv.sweep(grid, 1.0)
    expected = target / s.acceleration["bowl_vertical"] * np.hypot(
        s.floor_force["vertical"], s.floor_force["tangential"])
    np.testing.assert_allclose(r.curves["floor_total"], expected, rtol=1e-9)


def test_a_bad_target_is_refused_in_one_line():
    """The message of a non-positive target, whole. Catches its text changed."""
    from feeder_model.analysis import AnalysisError, tune
    import feeder_model
    with pytest.raises(AnalysisError) as info:
        tune(feeder_model.load("bfv"), (45.0, 55.0), target=-1.0)
    assert str(info.value) == ("target=-1.0: the target acceleration must be a finite positive "
                               "number (zero-to-peak)")


def test_the_explanation_quotes_the_margin_in_percent_and_the_trade_off(bfv):
    """The explanation's first line gives the tuned drive's distance to its nearest mode in
    percent (``100 |f - f_j| / f_j``, computed here from the natural frequencies) and the last
    line the trade-off advice, word for word. Catches the percentage mis-scaled and the
    advice's text changed."""
    from feeder_model.analysis import tune
    r = tune(bfv, (45.0, 55.0), points=101)
    b = r.best
    fn = bfv.natural_frequencies[b.nearest_mode - 1]
    percent = 100 * abs(b.frequency_hz - fn) / fn
    assert f"tangential; {percent:.1f} % from mode {b.nearest_mode} ({fn:.2f} Hz)." in \
        r.explanation[0]
    assert r.explanation[-1] == (
        "Trade-off: nearer to a resonance the magnets need less force for the same bowl "
        "acceleration, but the acceleration then depends strongly on the load (a change of "
        "parts mass shifts the mode); the floor force per unit of bowl acceleration is set by "
        "the base's mass, inertia and mounts at the drive frequency and falls as the frequency "
        "rises. Raise --min-margin for a drive that tolerates load changes, lower it (or "
        "choose --objective magnet-force) to save magnet force.")


# --------------------------------------------------------------------------- feed_tuning
def test_feed_tuning_json_floor_forces_are_the_force_times_the_unit_response(bfv):
    """``tune --target-feed-rate --json`` in-process (the CLI test runs a subprocess): the
    tuned drive's ``floor_force_n`` is its force times the floor force per newton of
    ``predict`` (the model is linear in the force), and a grid frequency that no force of its
    scan reaches has ``floor_force_n`` null while a reached one has both components. Catches
    the JSON keys renamed and the null of an unreachable candidate lost."""
    from feeder_model.analysis import tune_feed_rate
    r = tune_feed_rate(bfv, 30.0, (45.0, 51.0), points=5, force_points=9, max_force=400.0,
                       refine=False, verify_step=0.0)
    data = r.to_dict()
    unit = bfv.predict(r.frequency_hz, 1.0).floor_forces
    assert data["floor_force_n"]["vertical"] == pytest.approx(
        r.magnet_force_n * unit["vertical"], rel=1e-9)
    assert data["floor_force_n"]["tangential"] == pytest.approx(
        r.magnet_force_n * unit["tangential"], rel=1e-9)
    rows = data["candidates"]
    reached = [c for c in rows if c["magnet_force_n"] is not None]
    missed = [c for c in rows if c["magnet_force_n"] is None]
    assert reached and missed
    assert all(c["floor_force_n"] is None for c in missed)
    for c in reached:
        unit = bfv.predict(c["frequency_hz"], 1.0).floor_forces
        assert c["floor_force_n"]["vertical"] == pytest.approx(
            c["magnet_force_n"] * unit["vertical"], rel=1e-9)


def test_feed_tuning_refuses_a_zero_force_limit_in_one_line(bfv):
    """The message of a non-positive force limit, whole. Catches it lost."""
    from feeder_model.analysis import tune_feed_rate
    from feeder_model.core.errors import DriveCommandError
    with pytest.raises(DriveCommandError) as info:
        tune_feed_rate(bfv, 100.0, (45.0, 51.0), max_force=0.0)
    assert str(info.value) == "max_force=0.0: must be a finite positive force (N)"


# --------------------------------------------------------------------------- voltage_tuning
def test_voltage_tuning_hammering_margin_range_and_table_frequency(bfv):
    """``hammering_margin`` is a fraction in [0, 1): 1.5 is refused in one line, 0 (no margin
    beyond the stop) is accepted; the table's row is the mains frequency asked for. Catches
    the range test with ``or``, 0 refused, and the row's frequency lost."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.voltage_tuning import tune_voltage
    with pytest.raises(AnalysisError) as info:
        tune_voltage(bfv, (50.0, 50.0), target=5.0, hammering_margin=1.5)
    assert str(info.value) == "hammering_margin=1.5: must be in [0, 1)"
    r = tune_voltage(bfv, (50.0, 50.0), target=5.0, hammering_margin=0.0)
    assert [p.frequency_hz for p in r.table] == [50.0] and r.best.frequency_hz == 50.0
    assert bfv.supply_steady_state(50.0, r.best.supply_voltage_v).accelerations[
        "bowl_vertical"] == pytest.approx(5.0, rel=1e-3)


class _PowerLawFeeder:
    """A stand-in feeder whose steady bowl acceleration is exactly ``c U^p`` (m/s^2 at a
    supply amplitude U in V): the secant in ``log U`` has a closed-form answer on it."""

    def __init__(self, c, p):
        self.c, self.p, self.voltages = c, p, []

    def supply_steady_state(self, frequency_hz, voltage, waveform, firing_angle_deg):
        from types import SimpleNamespace
        self.voltages.append(voltage)
        return SimpleNamespace(accelerations={"bowl_vertical": self.c * voltage ** self.p})


@pytest.mark.parametrize("p, evaluations", [(2.0, 2), (0.7, 3), (3.0, 3)])
def test_the_voltage_secant_is_exact_on_a_power_law(p, evaluations):
    """On ``a = c U^p`` the first step ``U sqrt(target / a)`` is exact for ``p = 2`` (two
    evaluations: the limit, then the answer) and the secant in ``log U`` has the exact slope
    ``p`` after it (three evaluations for any other ``p``); the voltage is
    ``(target / c)^(1 / p)``. Catches the secant's slope fixed at 2, its guard with ``or``
    (``or True``), the slope's ``/`` as ``*``, the clamp of a shallow slope moved above 0.7,
    and a step by ``target / a`` in the wrong sense: each still converges (to 1e-4) in more
    steps, so the voltage alone does not show it."""
    from feeder_model.analysis.voltage_tuning import voltage_for_target
    target, c = 5.0, 5.0 / 162.0 ** p  # the answer 162 V, half the 325 V limit
    feeder = _PowerLawFeeder(c=c, p=p)
    u, steady = voltage_for_target(feeder, 50.0, target, "bowl_vertical", "half_wave", 0.0,
                                   325.0)
    assert u == pytest.approx((target / c) ** (1 / p), rel=1e-9)
    assert steady.accelerations["bowl_vertical"] == pytest.approx(target, rel=1e-9)
    assert len(feeder.voltages) == evaluations
    assert feeder.voltages[0] == 325.0  # the limit first: can it reach the target at all?


def test_the_voltage_secant_says_none_when_the_limit_falls_short():
    """``c U^2`` at the 325 V limit below the target by more than the 1e-4 tolerance gives
    ``(None, steady at the limit)``; within the tolerance it is the limit itself. Catches the
    tolerance's sign and a shortfall returned as a voltage."""
    from feeder_model.analysis.voltage_tuning import TARGET_TOLERANCE, voltage_for_target
    feeder = _PowerLawFeeder(c=1.0, p=2.0)
    top = 325.0 ** 2
    u, steady = voltage_for_target(feeder, 50.0, top * 1.001, "bowl_vertical", "half_wave",
                                   0.0, 325.0)
    assert u is None and steady.accelerations["bowl_vertical"] == top
    u, _ = voltage_for_target(feeder, 50.0, top * (1 + 0.5 * TARGET_TOLERANCE),
                              "bowl_vertical", "half_wave", 0.0, 325.0)
    assert u == pytest.approx(325.0, rel=1e-4)


def test_a_saturating_drive_is_refused_naming_the_flux_density(bfv):
    """The BFV's 5 m/s^2 at 50 Hz needs a peak flux density B (0.33 T); with
    ``saturation_flux_density`` set to 0.9 B the same drive is refused (no other drive in a
    one-frequency band), the message naming B. Catches the saturation refusal's reason lost
    (None or "": the drive accepted although the linear magnetic circuit does not hold)."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.voltage_tuning import tune_voltage
    b = tune_voltage(bfv, (50.0, 50.0), target=5.0).best.steady.flux_density_peak_t
    assert 0.2 < b < 0.5
    saturating = bfv.with_parameters(saturation_flux_density=0.9 * b)
    with pytest.raises(AnalysisError) as info:
        tune_voltage(saturating, (50.0, 50.0), target=5.0)
    assert str(info.value) == (f"target=5: no drive in 50-50 Hz reaches bowl_vertical = 5 "
                               f"safely: flux density {b:.2f} T above saturation_flux_density")


# --------------------------------------------------------------------------- validation
# (the report's builders called directly: the module-scoped report of
# tests/test_analysis_validation.py ties each builder to the first test using it only)
def _row(table, feeder, quantity, unit, paper_value, model, **kw):
    from feeder_model.analysis.validation import ValidationRow
    return ValidationRow(table, feeder, quantity, unit, paper_value, model, **kw)


def test_table5_rows_carry_their_units_and_the_paper_s_entries(bfv):
    """Table 5 of the BFV: nine rows (zp, theta_b, theta_p of three modes; zb is the
    normalization), zp dimensionless ("-"), the twists in rad/m, each paper entry Table 5's
    and each model entry the model's mode shape. Catches the unit test inverted or made
    constant, and rows labelled with another mode or coordinate."""
    from feeder_model.analysis.validation import _table5
    rows = _table5("bfv", bfv)
    table = paper.TABLE5_MODE_SHAPES["bfv"]
    expected = [(f"mode {j + 1} {c}", "-" if c == "zp" else "rad/m", table[i][j],
                 bfv.mode_shapes[i, j])
                for i, c in ((1, "theta_b"), (2, "zp"), (3, "theta_p")) for j in range(3)]
    assert [(r.quantity, r.unit, r.paper, r.model) for r in rows] == expected
    assert {r.convention for r in rows} == {"zb = 1"} and {r.table for r in rows} == {"table5"}


def test_table6_rows_are_peak_to_peak_in_paper_g_with_the_si_zero_to_peak_kept(bfv):
    """Table 6 of the BFV at 49 Hz: each model value is twice the zero-to-peak acceleration
    over the paper's g (9.81), ``model_si`` the zero-to-peak SI value itself, the convention
    naming the radius (r_m = 0.1 m for the base, r_p for the bowl). Catches ``model_si``
    dropped (the JSON's SI value lost) and the radius of another sensor."""
    from feeder_model.analysis.validation import _table6
    acc = bfv.predict(49.0).accelerations
    p = bfv.params
    rows = {r.quantity: r for r in _table6("bfv", bfv)}
    for direction, key in (("zb", "base_vertical"), ("zp", "bowl_vertical"),
                           ("theta_b", "base_tangential"), ("theta_p", "bowl_tangential")):
        r = rows[f"{direction} ({key})"]
        assert r.model == pytest.approx(2 * acc[key] / 9.81, rel=1e-12)
        assert r.model_si == pytest.approx(acc[key], rel=1e-12) and r.unit == "g"
        assert r.paper == paper.TABLE6_NUMERICAL_G["bfv"][direction]
    assert rows["theta_b (base_tangential)"].convention == \
        f"peak-to-peak, tangential at r_m = {p.base_sensor_radius_m:g} m, 49 Hz"
    assert rows["theta_p (bowl_tangential)"].convention == \
        f"peak-to-peak, tangential at r_p = {p.bowl_sensor_radius_m:g} m, 49 Hz"
    assert rows["zb (base_vertical)"].convention == "peak-to-peak, vertical, 49 Hz"


@pytest.mark.slow  # builds the flexible BFV's FE bowl (12 s) when the session has none
def test_flexible_table6_rows_name_the_rim_radius_and_the_rigid_bowl(bfv):
    """Table 6 with the flexible bowl: six rows in g, peak-to-peak over 9.81; the rim's
    tangential row names ``bowl_radius``; every row the rigid feeder also has carries the
    rigid bowl's value (``rigid bowl X g p-p``), the rim rows none. Catches the unit's case,
    the note dropped, and the rim's radius left out of its convention."""
    from feeder_model.analysis.validation import _table6_flexible
    flexible = feeder_model_load("bfv_flexible")
    acc = flexible.predict(49.0).accelerations
    rigid = bfv.predict(49.0).accelerations
    rows = {r.quantity: r for r in _table6_flexible("bfv", bfv, flexible)}
    assert len(rows) == 6 and {r.unit for r in rows.values()} == {"g"}
    for quantity, r in rows.items():
        key = quantity.split("(")[1].rstrip(")")
        assert r.model == pytest.approx(2 * acc[key] / 9.81, rel=1e-12)
        assert r.model_si == pytest.approx(acc[key], rel=1e-12)
        assert r.note == ("" if key.startswith("rim") else
                          f"rigid bowl {2 * rigid[key] / 9.81:.3g} g p-p")
    assert rows["theta_p (rim_tangential)"].convention == (
        f"peak-to-peak, bowl rim, tangential at bowl_radius = "
        f"{flexible.params.bowl_radius:g} m, 49 Hz")
    assert rows["zp (rim_vertical)"].convention == "peak-to-peak, bowl rim, vertical, 49 Hz"


def feeder_model_load(name):
    import feeder_model
    return feeder_model.load(name)


def _findings_rows():
    return [
        _row("table4", "bft", "f1", "Hz", 6.0, 6.05, experimental=5.0),
        _row("table4", "bft", "f3", "Hz", 50.0, 50.02, experimental=52.0),
        _row("table4", "bfv", "f2", "Hz", 14.0, 14.1, experimental=15.0),
        _row("table5", "bfv", "mode 1 zp", "-", 0.5, 0.51),
        _row("table5", "bfv", "mode 2 zp", "-", 1.0, 0.995),
        _row("table5", "bft", "mode 2 theta_p", "rad/m", 0.038, -0.06, note="printed wrong"),
        _row("table6", "bft", "zb (base_vertical)", "g", 2.0, 2.2),
        _row("table6", "bft", "zp (bowl_vertical)", "g", 3.0, 2.0),
        _row("table6", "bfv", "zp (bowl_vertical)", "g", 3.0, 3.3, note="a note"),
        _row("table6_flexible", "bft", "zp (rim_vertical)", "g", 3.0, 2.4, experimental=4.0),
        _row("floor_forces", "bfv", "vertical, phi_z = 105 deg", "N", 56.0, 57.12),
        _row("floor_forces", "bfv", "tangential, phi_z = 105 deg", "N", 100.0, 99.0),
    ]


def test_findings_of_hand_built_rows_word_for_word():
    """The summary of a hand-built set of rows, each number worked out by hand: Table 4's
    worst difference (0.10 Hz, BFV f2), the worst mount mode against the experiment
    (6.05 / 5 - 1 = +21 %, BFT f1), mode 3 (50.02 / 52 - 1: 3.8 %), Table 5's worst unflagged
    entry (+2.0 %), the flagged one's note, Table 6 per feeder with its notes, the rim against
    the rigid bowl (2.4 / 2 - 1 = +20 %), the floor forces. Catches a table's rows selected by
    a wrong name (a line lost or empty), the worst entry by another measure, and each
    number's percentage or sign."""
    from feeder_model.analysis.validation import _findings
    assert _findings(_findings_rows(), {}) == (
        "Table 4: the model reproduces the paper's numerical natural frequencies to 0.10 Hz. "
        "Against the experiment it is, like the paper's model, least accurate at the mount "
        "modes (up to +21 %, BFT f1) and within 3.8 % at mode 3 (BFT); `feeder-model "
        "calibrate` fits them.",
        "Table 5: every entry within 1 % or the printed precision except the one flagged; the "
        "largest other difference is BFV mode 1 zp (+2.0 %).",
        "Table 5, BFT mode 2 theta_p: printed wrong.",
        "Table 6, BFT (model peak-to-peak vs paper): zb +10 %, zp -33 %.",
        "Table 6, BFV (model peak-to-peak vs paper): zp +10 %.",
        "Table 6, BFV zp (bowl_vertical): a note.",
        "Table 6 with the flexible bowl, BFT zp: the rim moves 1.2 g 0-pk (2.4 p-p) against "
        "the rigid bowl's 1 g (+20 %): the paper's numerical 3 g p-p, measured 4 g 0-pk.",
        "Floor forces (section 4, BFV, peak-to-peak): vertical, phi_z = 105 deg +2.0 %, "
        "tangential, phi_z = 105 deg -1.0 %.",
    )


def test_a_row_s_json_marks_peak_to_peak_and_leaves_out_what_it_lacks():
    """A peak-to-peak row's keys end in ``_pp``; a row without experimental, SI value or
    note has none of those keys; a zero paper value has no relative difference. Catches the
    suffix on every row, ``None`` values written, and a division by zero."""
    pp = _row("floor_forces", "bfv", "vertical", "N", 56.0, 57.12,
              convention="peak-to-peak, 49 Hz", model_si=28.56, experimental=50.0, note="n")
    assert pp.to_dict() == {
        "table": "floor_forces", "feeder": "bfv", "quantity": "vertical", "unit": "N",
        "paper_pp": 56.0, "model_pp": 57.12, "difference_pp": pytest.approx(1.12),
        "relative_difference": pytest.approx(0.02), "convention": "peak-to-peak, 49 Hz",
        "experimental": 50.0, "model_si": 28.56, "note": "n"}
    plain = _row("table5", "bfv", "mode 1 theta_b", "rad/m", 0.0, 0.01, convention="zb = 1")
    assert plain.to_dict() == {
        "table": "table5", "feeder": "bfv", "quantity": "mode 1 theta_b", "unit": "rad/m",
        "paper": 0.0, "model": 0.01, "difference": 0.01, "relative_difference": None,
        "convention": "zb = 1"}


def test_the_report_s_number_formats():
    """Four significant digits, blank for a missing value, ``inf`` kept; a difference in
    per cent with its sign, one decimal, ``0.0 %`` below 0.05 %. Catches the digits, the
    sign, and the zero threshold moved."""
    from feeder_model.analysis.validation import _fmt, _pct
    assert [_fmt(None), _fmt(math.inf), _fmt(1234.5678), _fmt(0.012345678, 3)] == [
        "", "inf", "1235", "0.0123"]
    assert [_pct(None), _pct(0.0004), _pct(-0.0004), _pct(0.0123), _pct(-0.0006)] == [
        "", "0.0 %", "0.0 %", "+1.2 %", "-0.1 %"]


def _hand_report():
    from feeder_model.analysis.design_studies import PaperCheck
    from feeder_model.analysis.validation import ValidationReport
    from types import SimpleNamespace
    rows = (
        _row("table4", "bft", "f1", "Hz", 6.0, 6.05, experimental=5.0),
        _row("table5", "bfv", "mode 1 zp", "-", 0.5, 0.51, convention="zb = 1", note="n1"),
        _row("table6", "bfv", "zb (base_vertical)", "g", 2.5, 2.412,
             convention="peak-to-peak, vertical, 49 Hz", experimental=1.75, model_si=11.83),
        _row("table6_flexible", "bfv", "zp (rim_vertical)", "g", 3.0, 3.214,
             convention="peak-to-peak, bowl rim, vertical, 49 Hz", experimental=4.25),
        _row("floor_forces", "bfv", "vertical, phi_z = 105 deg", "N", 56.0, 57.12,
             convention="peak-to-peak, 49 Hz", model_si=28.56),
    )
    study = SimpleNamespace(name="spring-angle", title="Spring angle",
                            checks=(PaperCheck("mode 3 frequency", "Hz", 50.0, 51.0, "as is"),),
                            notes=("Note one.",))
    return ValidationReport(rows=rows, studies=(study,), conventions=("Convention one.",),
                            findings=("Finding one.",), models={})


def test_the_markdown_of_a_hand_built_report_word_for_word():
    """The report's Markdown (a document its readers compare with the paper) for one row
    of each table, the numbers formatted by hand (three digits in the Table 6 rows: 2.412 g
    is 2.41, its half 1.21): the headings, each table's columns, the
    rows, the figure links and captions. Catches a heading, a column or a caption changed
    or dropped, a cell in another format, and a section lost."""
    figures = {"frf_sum": "img/f.png", "mode_shapes": "img/m.png", "operating": "img/o.png"}
    lines = _hand_report().to_markdown(figures).split("\n")
    assert lines == [
        "# feeder_model validation against Mucchi, Di Gregorio, Dalpiaz (2013)", "",
        "Generated by `feeder-model validate`. Paper numbers: `feeder_model.core.paper`; model "
        "numbers: computed from the shipped presets `bft` and `bfv` when this report was "
        "built.", "",
        "## Conventions", "", "- Convention one.", "",
        "## Summary", "", "- Finding one.", "",
        "## Table 4: natural frequencies (bowl with spare parts)", "",
        "| feeder | mode | experimental [Hz] | paper model [Hz] | this model [Hz] | "
        "model - paper [Hz] | model - experimental [Hz] |",
        "|---|---|---|---|---|---|---|",
        "| BFT | f1 | 5 | 6 | 6.05 | +0.05 | +1.05 |", "",
        "![FRF-sum of the model, like the paper's Fig. 4](img/f.png)", "",
        "FRF-sum: sum of the moduli of the inertances between four points (base and bowl, "
        "vertical and tangential at r_m and r_p), g/N, the model's counterpart of the paper's "
        "Fig. 4 (a complex sum over its many measured points; with four points a complex sum "
        "depends on each direction's sign convention and cancels mode 3). Dashed lines: the "
        "model's natural frequencies; triangles: the paper's experimental ones (Table 4). The "
        "paper's Fig. 4 also shows bowl modes above 100 Hz, which a rigid-body model cannot "
        "have.", "",
        "## Table 5: mode shapes (zb = 1)", "",
        "| feeder | entry | unit | paper | model | difference | note |",
        "|---|---|---|---|---|---|---|",
        "| BFV | mode 1 zp | - | 0.5 | 0.51 | +2.0 % | n1 |", "",
        "![Mode shapes, model vs paper](img/m.png)", "",
        "## Table 6: operating accelerations (bowl with spare parts)", "",
        "| feeder | direction | paper numerical [g] | model p-p [g] | difference | "
        "model 0-pk [g] | paper experimental [g] | convention | note |",
        "|---|---|---|---|---|---|---|---|---|",
        "| BFV | zb (base_vertical) | 2.5 | 2.41 | -3.5 % | 1.21 | 1.75 | "
        "peak-to-peak, vertical, 49 Hz |  |", "",
        "## Table 6 with the flexible bowl (`bft_flexible`, `bfv_flexible`)", "",
        "The same feeders with the assumed steel bowls of docs/bowl.md (tuned to Table 1's "
        "modes 4-6), at the same drives: the support's motion (the rigid model's outputs) and "
        "the rim's (top of the wall at `bowl_radius`).", "",
        "| feeder | direction | paper numerical [g] | model p-p [g] | difference | "
        "model 0-pk [g] | paper experimental [g] | convention | rigid bowl |",
        "|---|---|---|---|---|---|---|---|---|",
        "| BFV | zp (rim_vertical) | 3 | 3.21 | +7.1 % | 1.61 | 4.25 | "
        "peak-to-peak, bowl rim, vertical, 49 Hz |  |", "",
        "## Section 4: forces into the floor (BFV)", "",
        "| force | paper [N] | model p-p [N] | difference | model 0-pk [N] | convention |",
        "|---|---|---|---|---|---|",
        "| vertical, phi_z = 105 deg | 56 | 57.12 | +2.0 % | 28.56 | peak-to-peak, 49 Hz |", "",
        "![Table 6 and floor forces, model vs paper](img/o.png)", "",
        "## Section 4: design studies (BFV)", "",
        "### Spring angle (`feeder-model compare bfv --paper-study spring-angle`)", "",
        "| quantity | unit | paper | model | difference | convention |",
        "|---|---|---|---|---|---|",
        "| mode 3 frequency | Hz | 50 | 51 | +2.0 % | as is |", "",
        "- Note one.", ""]
    bare = _hand_report().to_markdown().split("\n")
    assert not any(line.startswith("![") or line.startswith("FRF-sum:") for line in bare)


def test_the_figures_get_the_report_s_data(bfv, bft, monkeypatch, tmp_path):
    """What the figures are drawn from (the plotting functions replaced by recorders): the
    FRF-sum from 0.5 to 180 Hz on 3600 lines of each feeder with its natural and Table 4's
    experimental frequencies, the mode shapes with Table 5, the Table 6 and floor-force
    groups with their labels. Catches the frequency axis changed (another span or count),
    a feeder's curve of the other feeder, and labels of the wrong row."""
    from feeder_model.analysis import toolkit_plots
    from feeder_model.analysis.inertance import frf_sum
    from feeder_model.analysis.validation import ValidationReport, write_figures
    seen = {}

    def recorder(name):
        def record(data, path):
            seen[name] = (data, path)
            return path
        return record
    for name in ("plot_frf_sum", "plot_mode_shapes", "plot_operating"):
        monkeypatch.setattr(toolkit_plots, name, recorder(name))
    rows = (_row("table6", "bfv", "theta_b (base_tangential)", "g", 12.8, 10.2,
                 experimental=14.46),
            _row("floor_forces", "bfv", "vertical, phi_z = 105 deg", "N", 56.0, 57.1))
    report = ValidationReport(rows=rows, studies=(), conventions=(), findings=(),
                              models={"bft": bft, "bfv": bfv})
    paths = write_figures(report, tmp_path)
    assert paths == {"mode_shapes": tmp_path / "validation_mode_shapes.png",
                     "frf_sum": tmp_path / "validation_frf_sum.png",
                     "operating": tmp_path / "validation_operating.png"}
    curves = seen["plot_frf_sum"][0]
    assert list(curves) == ["BFT", "BFV"]
    for name, model in (("BFT", bft), ("BFV", bfv)):
        f, values, natural, experimental = curves[name]
        np.testing.assert_array_equal(f, np.linspace(0.5, 180.0, 3600))
        np.testing.assert_allclose(values, frf_sum(model, f), rtol=1e-12)
        np.testing.assert_array_equal(natural, model.natural_frequencies)
        np.testing.assert_array_equal(experimental, paper.TABLE4_EXPERIMENTAL_HZ[name.lower()])
    shapes = seen["plot_mode_shapes"][0]
    np.testing.assert_array_equal(shapes["bfv"][0], bfv.mode_shapes)
    assert shapes["bft"][1] == paper.TABLE5_MODE_SHAPES["bft"]
    assert seen["plot_operating"][0] == {
        "BFV accelerations [g]": [("base\ntangential", 12.8, 10.2, 14.46)],
        "BFV floor forces [N]": [("vertical\n105°", 56.0, 57.1, None)]}


def test_write_names_a_directory_or_file_it_cannot_write(monkeypatch, tmp_path):
    """A report directory where a file stands, and a ``validation.md`` that is a directory:
    one error each naming the path (the figures replaced by nothing). Catches the OSError
    escaping as a traceback and the message naming another path."""
    from feeder_model.analysis import AnalysisError, validation
    monkeypatch.setattr(validation, "write_figures", lambda report, out: {})
    (tmp_path / "taken").write_text("")
    with pytest.raises(AnalysisError) as info:
        _hand_report().write(tmp_path / "taken")
    assert str(info.value).startswith(f"{tmp_path / 'taken'}: cannot create the directory: ")
    (tmp_path / "out" / "validation.md").mkdir(parents=True)
    with pytest.raises(AnalysisError) as info:
        _hand_report().write(tmp_path / "out")
    assert str(info.value).startswith(f"{tmp_path / 'out' / 'validation.md'}: cannot write: ")
    paths = _hand_report().write(tmp_path / "fresh", tmp_path / "fresh" / "img")
    assert paths == {"markdown": tmp_path / "fresh" / "validation.md"}
    assert (tmp_path / "fresh" / "img").is_dir()


# --------------------------------------------------------------------------- sweep
def test_a_two_point_grid_is_the_band_s_ends_and_one_point_is_refused():
    """Two points are the band's two ends, linear or logarithmic; one point is refused in
    one line naming the range. Catches the lower limit moved to 3 (a two-point sweep
    refused) or to 1."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.sweep import MAX_POINTS, frequency_grid
    np.testing.assert_allclose(frequency_grid(10.0, 40.0, 2), [10.0, 40.0], rtol=1e-15)
    np.testing.assert_allclose(frequency_grid(10.0, 40.0, 3, log=True), [10.0, 20.0, 40.0],
                               rtol=1e-12)
    np.testing.assert_allclose(frequency_grid(10.0, 40.0, 2, log=True), [10.0, 40.0],
                               rtol=1e-12)
    with pytest.raises(AnalysisError) as info:
        frequency_grid(10.0, 40.0, 1)
    assert str(info.value) == f"points=1: must be in [2, {MAX_POINTS}]"


def test_the_mode_markers_are_integers_on_the_nearest_line(bfv):
    """A 10-40 Hz sweep of the BFV on 301 lines (0.1 Hz apart) holds mode 2 (14.1 Hz): its
    marker, the integer 2, sits on the line nearest it, every other marker 0, in the JSON as
    integers and in the CSV as ``%d``. Catches the marker array made float (JSON 2.0)."""
    from feeder_model.analysis.sweep import run_sweep
    result = run_sweep(bfv, 10.0, 40.0, 301)
    f2 = bfv.natural_frequencies[1]
    markers = result.to_dict()["mode_marker"]
    assert all(type(m) is int for m in markers)
    assert [i for i, m in enumerate(markers) if m] == [round((f2 - 10.0) / 0.1)]
    assert markers[round((f2 - 10.0) / 0.1)] == 2 and result.modes_in_band == (2,)


def test_a_csv_path_that_is_a_directory_is_one_line_with_the_os_reason(bfv, tmp_path):
    """Writing the CSV onto a directory: ``<path>: cannot write the CSV file: Is a
    directory`` (the OS's reason, not the exception's repr). Catches ``strerror or exc``
    turned into ``and`` (the message then holds ``[Errno 21] ...``)."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.sweep import run_sweep
    with pytest.raises(AnalysisError) as info:
        run_sweep(bfv, 10.0, 40.0, 3).write_csv(tmp_path)
    assert str(info.value) == f"{tmp_path}: cannot write the CSV file: Is a directory"


# --------------------------------------------------------------------------- local_sensitivity
def test_the_drive_force_s_sensitivity_is_one_by_a_central_difference(bfv):
    """The model is linear in the drive: every acceleration and floor force is proportional
    to the magnet force (S = 1) and the natural frequencies do not depend on it (S = 0), by
    a central difference. Catches the force's lower evaluation dropped (a forward difference:
    the same S here, the method says which)."""
    from feeder_model.analysis.local_sensitivity import sensitivity
    result = sensitivity(bfv, 49.0, parameters=["magnet_force"])
    (force,) = result.parameters
    assert force.method == "central"
    for key, s in force.values.items():
        assert s == pytest.approx(0.0 if key.startswith("natural") else 1.0, abs=1e-9), key


def test_a_zero_drive_has_no_logarithmic_sensitivity():
    """At zero magnet force every output but the natural frequencies is zero: refused in one
    line. Catches the check dropped (NaN and -inf sensitivities) and its message."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.local_sensitivity import sensitivity
    import feeder_model
    with pytest.raises(AnalysisError) as info:
        sensitivity(feeder_model.load("bfv"), 49.0, magnet_force=0.0)
    assert str(info.value) == ("an output is zero at this operating point: its logarithm is "
                               "undefined")


@pytest.mark.parametrize("ratio, method", [(1e-3, "forward"), (0.999, "backward")])
def test_a_parameter_at_its_range_end_gets_a_one_sided_difference(bfv, ratio, method):
    """Mode 1's damping ratio at the table's lower end (1e-3) or upper end (0.999): the step
    beyond is refused, so the difference is one-sided; S is the hand difference quotient of
    the operating point's outputs over the step h = 1e-4, and 0 for the natural frequencies
    (undamped). Catches the one-sided quotients' base value lost or their sign."""
    from feeder_model.analysis import operating_point
    from feeder_model.analysis.local_sensitivity import OUTPUTS, sensitivity
    from feeder_model.model import FeederModel
    damping = list(bfv.params.modal_damping)
    damping[0] = ratio
    model = FeederModel(bfv.params.replace(modal_damping=damping))
    (s,) = sensitivity(model, 49.0, parameters=["modal_damping[0]"]).parameters
    assert s.method == method
    h = 1e-4
    other = list(damping)
    other[0] = ratio * math.exp(h if method == "forward" else -h)
    y0 = operating_point(model, 49.0).scalars()
    y1 = operating_point(FeederModel(bfv.params.replace(modal_damping=other)), 49.0).scalars()
    for key in OUTPUTS:
        expected = (math.log(y1[key]) - math.log(y0[key])) / (h if method == "forward" else -h)
        assert s.values[key] == pytest.approx(expected, rel=1e-9, abs=1e-12), key
        if key.startswith("natural"):
            assert s.values[key] == pytest.approx(0.0, abs=1e-9)


# --------------------------------------------------------------------------- design_studies
def _modified_bfv(bfv):
    from feeder_model.model import FeederModel
    p = bfv.params
    return FeederModel(p.replace(base_mass=2 * p.base_mass, base_inertia=2 * p.base_inertia,
                                 spring_stiffness=1.5 * p.spring_stiffness))


def test_mass_stiffness_checks_are_section_4_s_numbers(bfv):
    """Section 4's second study (base mass and inertia x 2, springs x 1.5) as its table of
    checks, each entry worked out here: mode 3 at 50.8 Hz (Hz), its change 50.8 / Table 4's
    nominal - 1 against the model's own (relative=False), the stated eigenvector
    (1, 28, -2.5, -55) and its ratios zp/zb = -2.5 and theta_p/theta_b = -55 / 28 against the
    modified model's mode 3 normalized to zb = 1. Catches a unit's case, a ratio over the
    wrong entry, the changes' ``- 1`` as ``+ 1`` or ``- 2``, and the conventions' text."""
    from feeder_model.analysis.design_studies import paper_study
    study = paper_study("mass-stiffness", bfv)
    modified = _modified_bfv(bfv)
    f3, f3_base = modified.natural_frequencies[2], bfv.natural_frequencies[2]
    shape = modified.mode_shapes[:, 2] / modified.mode_shapes[0, 2]
    expected = [
        ("mode 3 natural frequency", "Hz", 50.8, f3, "", True),
        ("mode 3 change of natural frequency", "-", 50.8 / paper.TABLE4_NUMERICAL_HZ["bfv"][2] - 1,
         f3 / f3_base - 1, "relative to the nominal design", False),
        ("mode 3 theta_b (zb = 1)", "rad/m", 28, shape[1], "", True),
        ("mode 3 zp (zb = 1)", "-", -2.5, shape[2], "", True),
        ("mode 3 theta_p (zb = 1)", "rad/m", -55, shape[3], "", True),
        ("mode 3 ratio zp/zb", "-", -2.5, shape[2], "paper: from its stated eigenvector", True),
        ("mode 3 ratio theta_p/theta_b", "-", -55 / 28, shape[3] / shape[1],
         "paper: from its stated eigenvector", True),
    ]
    got = [(c.quantity, c.unit, c.paper, c.model, c.convention, c.relative)
           for c in study.checks]
    assert [g[:3] + g[4:] for g in got] == [e[:2] + (pytest.approx(e[2], rel=1e-12),) + e[4:]
                                             for e in expected]
    for g, e in zip(got, expected):
        assert g[3] == pytest.approx(e[3], rel=1e-6), g[0]
    assert study.name == "mass-stiffness"
    assert study.changes == {"values": {}, "factors": {"base_mass": 2.0, "base_inertia": 2.0,
                                                       "spring_stiffness": 1.5}}


def test_mass_stiffness_notes_quote_the_stiffness_factor_and_the_following_drive(bfv):
    """The notes' numbers against their definitions: the stiffness factor k quoted as
    ``+100 (k - 1) %``; at the drive that follows mode 3 (49 Hz x f3_new / f3_base) the floor
    forces change by ``F_new / F_base - 1`` (the modified model there, the nominal at
    49 Hz); the note ends on its condition. Catches ``k - 1`` as ``k + 1``, the force change's
    ``- 1`` as ``- 2`` and the closing words lost."""
    import re
    from feeder_model.analysis.design_studies import _pct, paper_study
    notes = paper_study("mass-stiffness", bfv).notes
    (k_note,) = [n for n in notes if "stiffness factor of" in n]
    k = float(re.search(r"stiffness factor of ([0-9.]+)", k_note).group(1))
    assert f"factor of {k:.3f} (+{100 * (k - 1):.0f} % instead of +50 %)" in k_note
    modified = _modified_bfv(bfv)
    follow_f = 49.0 * modified.natural_frequencies[2] / bfv.natural_frequencies[2]
    new, base = modified.predict(follow_f).floor_forces, bfv.predict(49.0).floor_forces
    change = {key: new[key] / base[key] - 1 for key in ("vertical", "tangential")}
    last = notes[-1]
    assert (f"({follow_f:.2f} Hz)" in last and f"the floor forces by {_pct(change['vertical'])} "
            f"(vertical) and {_pct(change['tangential'])} (tangential)" in last)
    assert last.endswith("provided the drive follows the mode.")


def test_spring_angle_note_quotes_the_worst_modified_floor_force(bfv):
    """The spring-angle study's first note: the worst of the two floor forces at
    phi_z = 100 deg (2 x the model's zero-to-peak against 56 and 103 N) and of the two at
    105 deg (138, 169 N), each computed here; the study's name and its change recorded; the
    second note ends on the remedy. Catches the worst taken over the ratio rows too
    (``checks[2:5]``), the name or the changes lost and the closing words changed."""
    from feeder_model.analysis.design_studies import _pct, paper_study
    study = paper_study("spring-angle", bfv)

    def worst(angle):
        forces = bfv.with_parameters(spring_angle_deg=angle).predict(49.0).floor_forces
        return max(abs(2 * forces[k] / paper.FLOOR_FORCES_BFV_N[angle][k] - 1)
                   for k in ("vertical", "tangential"))
    assert study.notes[0].startswith(
        f"The model reproduces the paper's floor forces at phi_z = 100 deg to "
        f"{100 * worst(100.0):.1f} % and the nominal ones to {100 * worst(105.0):.1f} % ")
    assert study.notes[1].endswith("restoring it with a larger magnet force brings the floor "
                                   "forces back.")
    assert study.name == "spring-angle"
    assert study.changes == {"values": {"spring_angle_deg": 100.0}, "factors": {}}
    assert study.to_dict()["name"] == "spring-angle"
    assert _pct(0.0001) == "0.0 %" and _pct(-0.0123) == "-1.2 %"


# --------------------------------------------------------------------------- comparison
def test_scaling_a_text_parameter_is_one_line(bfv):
    """``--scale architecture=2``: the architecture is a word, not a number: one line
    naming the key. Catches the message lost (an empty error)."""
    from feeder_model.analysis.comparison import apply_changes
    with pytest.raises(FeederConfigError) as info:
        apply_changes(bfv.params, factors={"architecture": 2.0})
    assert str(info.value) == "--scale architecture: not a numeric parameter"


def test_the_comparison_json_holds_both_points_and_one_row_per_quantity(bfv):
    """The JSON of a comparison (springs x 1.1 at 49 Hz): the documented keys, each point's
    own JSON, and per quantity the baseline, modified, change and relative change worked
    out from the two operating points. Catches a key renamed (``baseline``, ``quantities``)."""
    from feeder_model.analysis import operating_point
    from feeder_model.analysis.comparison import compare
    from feeder_model.analysis.quantities import SCALAR_UNITS
    stiffer = bfv.with_parameters(spring_stiffness=1.1 * bfv.params.spring_stiffness)
    data = compare(bfv, stiffer, 49.0).to_dict()
    assert set(data) == {"frequency_hz", "parameter_changes", "baseline", "modified",
                         "quantities"}
    a, b = operating_point(bfv, 49.0), operating_point(stiffer, 49.0)
    assert data["baseline"] == a.to_dict() and data["modified"] == b.to_dict()
    assert data["frequency_hz"] == 49.0
    rows = {q["name"]: q for q in data["quantities"]}
    assert set(rows) == set(a.scalars())
    for name, value in a.scalars().items():
        new = b.scalars()[name]
        assert rows[name]["unit"] == SCALAR_UNITS[name]
        assert rows[name]["baseline"] == value and rows[name]["modified"] == new
        assert rows[name]["change"] == pytest.approx(new - value, rel=1e-12, abs=1e-15)


def test_voltage_tuning_json_keys_and_a_feasible_row_s_empty_reason(bfv):
    """The tuned mains drive's JSON: the documented keys of the result and of each row, a
    feasible row's reason the empty string (not null). Catches a key's spelling and the
    feasible reason None."""
    from feeder_model.analysis.voltage_tuning import tune_voltage
    data = tune_voltage(bfv, (50.0, 50.0), target=5.0).to_dict()
    assert set(data) == {"quantity", "target", "band_hz", "waveform", "firing_angle_deg",
                         "best", "table"}
    assert data["quantity"] == "bowl_vertical" and data["firing_angle_deg"] == 0.0
    (row,) = data["table"]
    assert set(row) == {"frequency_hz", "supply_voltage_v", "min_air_gap_m", "hammering",
                        "margin", "feasible", "reason"}
    assert row["frequency_hz"] == 50.0 and row["feasible"] is True and row["reason"] == ""


def test_a_drive_within_the_hammering_margin_is_refused_naming_the_gap(bfv):
    """With a margin of 0.95 air gaps the 5 m/s^2 drive's least gap (1.40 mm of the BFV's
    air gap) falls inside ``gap_stop + 0.95 air_gap`` (1.425 mm) without a strike: refused, the message
    giving both in mm. Catches the margin's refusal reason lost (the drive accepted)."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.voltage_tuning import tune_voltage
    best = tune_voltage(bfv, (50.0, 50.0), target=5.0).best
    p = bfv.params
    limit = p.gap_stop_m + 0.95 * p.air_gap
    assert best.min_air_gap_m < limit and not best.hammering
    with pytest.raises(AnalysisError) as info:
        tune_voltage(bfv, (50.0, 50.0), target=5.0, hammering_margin=0.95)
    assert str(info.value) == (
        f"target=5: no drive in 50-50 Hz reaches bowl_vertical = 5 safely: least gap "
        f"{best.min_air_gap_m * 1e3:.3f} mm within the hammering margin ({limit * 1e3:.3f} mm)")


def test_a_model_error_inside_the_voltage_search_keeps_its_message(bfv):
    """A firing angle the supply refuses: the supply's own one-line message, as an
    AnalysisError. Catches the message replaced by None."""
    from feeder_model.analysis import AnalysisError
    from feeder_model.analysis.voltage_tuning import tune_voltage
    from feeder_model.core.errors import FeederModelError
    with pytest.raises(FeederModelError) as direct:
        bfv.supply_steady_state(50.0, 325.3, firing_angle_deg=200.0)
    with pytest.raises(AnalysisError) as info:
        tune_voltage(bfv, (50.0, 50.0), target=5.0, firing_angle_deg=200.0)
    assert str(info.value) == str(direct.value) != "None"
