"""The model against the paper's published numbers (Mucchi et al. 2013, Tables 4-6, section 4)."""

import math

import numpy as np
import pytest

from feeder_model.core import paper
from feeder_model.core.matrices import COORDINATES

FEEDERS = ("bft", "bfv")


@pytest.mark.parametrize("name", FEEDERS)
def test_table4_natural_frequencies_to_0_1_hz(feeders, name):
    model = feeders[name]
    for computed, published in zip(model.natural_frequencies, paper.TABLE4_NUMERICAL_HZ[name]):
        assert abs(computed - published) <= 0.1


def _printed_tolerance(published: float) -> float:
    """1 % of the value, or one unit of its last printed digit if that is coarser."""
    text = repr(float(published)).rstrip("0").rstrip(".")
    decimals = len(text.split(".")[1]) if "." in text else 0
    return max(0.01 * abs(published), 10.0 ** -decimals)


# BFT mode 2 theta_p: the paper prints -0.0062, but eq. (4) with its own zp = 1.005 (printed
# "1") gives theta_b + a (zb - zp) = 0.0387 + 19.9 x (-0.0051) = -0.063: a difference of nearly
# equal numbers, ten times the printed value. The model follows eq. (4); the entry is checked
# against eq. (4) in test_table5_theta_p_follows_eq4 instead.
INCONSISTENT_ENTRIES = {("bft", 3, 1)}


@pytest.mark.parametrize("name", FEEDERS)
def test_table5_mode_shapes_to_1_percent(feeders, name):
    shapes = feeders[name].mode_shapes
    table = paper.TABLE5_MODE_SHAPES[name]
    checked = 0
    for row, coordinate in enumerate(COORDINATES):
        for mode in range(3):
            if (name, row, mode) in INCONSISTENT_ENTRIES:
                continue
            published = table[row][mode]
            assert shapes[row, mode] == pytest.approx(
                published, abs=_printed_tolerance(published)), (coordinate, mode + 1)
            checked += 1
    assert checked >= 11


@pytest.mark.parametrize("name", FEEDERS)
def test_table5_theta_p_follows_eq4(feeders, name):
    model = feeders[name]
    p = model.params
    a = math.tan(math.radians(p.spring_angle_deg)) / (
        p.spring_radius * math.cos(math.radians(p.spring_twist_deg)))
    zb, theta_b, zp, theta_p = model.mode_shapes
    np.testing.assert_allclose(theta_p, theta_b + a * (zb - zp), rtol=1e-12)


def test_bft_mode2_theta_p_printed_value_is_inconsistent_with_eq4(bft):
    # Documented deviation: even with the paper's rounded entries (theta_b 0.038, zp 1) eq. (4)
    # cannot give -0.0062; the model's value is -0.063.
    assert bft.mode_shapes[3, 1] == pytest.approx(-0.0632, abs=5e-4)


def _pp_g(value_si: float) -> float:
    """Peak-to-peak in the paper's g from a zero-to-peak SI amplitude."""
    return 2.0 * value_si / paper.PAPER_G


def _table6_model(model, name, convention):
    p = model.predict(paper.DRIVE_FREQUENCY_HZ[name]).accelerations
    factor = 2.0 if convention == "peak_to_peak" else 1.0
    return {
        "zb": factor * p["base_vertical"] / paper.PAPER_G,
        "zp": factor * p["bowl_vertical"] / paper.PAPER_G,
        "theta_b": factor * p["base_tangential"] / paper.PAPER_G,
        "theta_p": factor * p["bowl_tangential"] / paper.PAPER_G,
    }


def test_section4_floor_forces_spring_angle_100_are_peak_to_peak(bfv):
    # The paper's Phi_z = 100 deg variant: 56 N vertical, 103 N tangential.
    modified = bfv.with_parameters(spring_angle_deg=100.0)
    forces = modified.predict(paper.DRIVE_FREQUENCY_HZ["bfv"]).floor_forces
    published = paper.FLOOR_FORCES_BFV_N[100.0]
    assert 2 * forces["vertical"] == pytest.approx(published["vertical"], rel=0.01)
    assert 2 * forces["tangential"] == pytest.approx(published["tangential"], rel=0.01)


def test_section4_floor_forces_nominal_within_7_percent(bfv):
    # Nominal BFV: 138 N and 169 N; the model gives 130.7 N and 158.9 N peak-to-peak (-5 %, -6 %).
    forces = bfv.predict(paper.DRIVE_FREQUENCY_HZ["bfv"]).floor_forces
    published = paper.FLOOR_FORCES_BFV_N[105.0]
    assert 2 * forces["vertical"] == pytest.approx(published["vertical"], rel=0.07)
    assert 2 * forces["tangential"] == pytest.approx(published["tangential"], rel=0.07)
    # Zero-to-peak would be half: far outside any reading of the paper.
    assert forces["vertical"] < 0.55 * published["vertical"]


def test_section4_spring_angle_100_reduces_floor_forces_as_the_paper_says(bfv):
    nominal = bfv.predict(49.0).floor_forces
    modified = bfv.with_parameters(spring_angle_deg=100.0).predict(49.0).floor_forces
    published = paper.FLOOR_FORCES_BFV_N
    for key in ("vertical", "tangential"):
        assert modified[key] / nominal[key] == pytest.approx(
            published[100.0][key] / published[105.0][key], rel=0.08)


def test_table6_bft_tangential_peak_to_peak_at_mount_and_spring_radii(bft):
    model = _table6_model(bft, "bft", "peak_to_peak")
    assert model["theta_b"] == pytest.approx(paper.TABLE6_NUMERICAL_G["bft"]["theta_b"], rel=0.02)
    assert model["theta_p"] == pytest.approx(paper.TABLE6_NUMERICAL_G["bft"]["theta_p"], rel=0.05)


def test_table6_bfv_vertical_peak_to_peak_within_15_percent(bfv):
    model = _table6_model(bfv, "bfv", "peak_to_peak")
    for key in ("zb", "zp"):
        assert model[key] == pytest.approx(paper.TABLE6_NUMERICAL_G["bfv"][key], rel=0.15)


@pytest.mark.parametrize("name", FEEDERS)
def test_table6_peak_to_peak_explains_the_paper_better_than_zero_to_peak(feeders, name):
    pp = _table6_model(feeders[name], name, "peak_to_peak")
    zp = _table6_model(feeders[name], name, "zero_to_peak")
    published = paper.TABLE6_NUMERICAL_G[name]
    for key, value in published.items():
        if (name, key) == ("bfv", "theta_p"):
            continue  # not reproduced at any radius near r_p, see README
        assert abs(math.log(pp[key] / value)) < abs(math.log(zp[key] / value)), key


def test_table6_bfv_bowl_tangential_needs_twice_the_spring_radius(bfv):
    # Documented non-reproduction: the model's BFV mode 3 has |theta_p| < |theta_b| (Table 5:
    # 22.2 vs 28.4), yet Table 6 has the bowl's tangential acceleration above the base's. At
    # peak-to-peak the implied bowl sensor radius is ~0.33 m, about 2 r_p.
    angular = bfv.predict(49.0).accelerations["bowl_angular"]
    implied_radius = (paper.TABLE6_NUMERICAL_G["bfv"]["theta_p"] * paper.PAPER_G
                      / (2 * angular))
    assert implied_radius == pytest.approx(2.05 * bfv.params.spring_radius, rel=0.05)


# --------------------------------------------------------------------------- eq. (12), (18)
# M, K and Q written out BY HAND from Tables 1-3 (model-reference.md), not from the code, with
# the arithmetic in comments; 6 significant digits, so rel=1e-5. Catches: the parts load left
# out of m_p, a sign of the Jp a coupling, cos instead of cos^2 in s, r_m instead of r_m^2,
# degrees fed to tan/cos, the BFT's r_e a factor missing (or applied to the BFV).
#
# BFV: a = tan(105 deg) / (r_p cos 6 deg) = -3.732051 / (0.1605 x 0.9945219)
#        = -3.732051 / 0.1596208 = -23.38074;  a^2 = 546.6588;  Jp a^2 = 0.75 x 546.6588 = 409.9941
#      M11 = m_b + Jp a^2 = 39 + 409.9941 = 448.9941      M12 = Jp a = 0.75 x -23.38074 = -17.53555
#      M22 = J_b + J_p = 0.62 + 0.75 = 1.37               M33 = (24 + 5.1) + 409.9941 = 439.0941
#      s = n_s k_s / cos^2(105 deg) = 4 x 350000 / 0.06698730 = 2.089948e7
#      K11 = s + n_m k_mv = 2.089948e7 + 3 x 180000 = 2.143948e7
#      K22 = n_m k_mh r_m^2 = 3 x 50000 x 0.155^2 = 3603.75
#      Q = n_e F_e (1, 0, -1) = 2 x 325 = 650 N (per newton of F_e: 2)
# BFT: a = tan(75 deg) / (0.188 cos 4 deg) = 3.732051 / (0.188 x 0.9975641) = 3.732051 / 0.1875420
#        = 19.89981;  a^2 = 396.0024;  Jp a^2 = 0.70 x 396.0024 = 277.2017
#      M11 = 104 + 277.2017 = 381.2017   M12 = 0.70 x 19.89981 = 13.92987   M22 = 2.15 + 0.70 = 2.85
#      M33 = (28 + 3.6) + 277.2017 = 308.8017
#      s = 3 x 566000 / 0.06698730 = 2.534809e7;  K11 = 2.534809e7 + 3 x 180000 = 2.588809e7
#      K22 = 3 x 49000 x 0.165^2 = 4002.075
#      Q = n_e F_e r_e a (1, 0, -1) = 3 x 116 x 0.150 x 19.89981 = 1038.770 N (per newton: 8.954914)
HAND_MATRICES = {
    "bfv": {
        "M": [[448.9941, -17.53555, -409.9941],
              [-17.53555, 1.37, 17.53555],
              [-409.9941, 17.53555, 439.0941]],
        "K": [[2.143948e7, 0.0, -2.089948e7],
              [0.0, 3603.75, 0.0],
              [-2.089948e7, 0.0, 2.089948e7]],
        "Q_per_newton": [2.0, 0.0, -2.0], "Q_at_Fe": 650.0,
    },
    "bft": {
        "M": [[381.2017, 13.92987, -277.2017],
              [13.92987, 2.85, -13.92987],
              [-277.2017, -13.92987, 308.8017]],
        "K": [[2.588809e7, 0.0, -2.534809e7],
              [0.0, 4002.075, 0.0],
              [-2.534809e7, 0.0, 2.534809e7]],
        "Q_per_newton": [8.954914, 0.0, -8.954914], "Q_at_Fe": 1038.770,
    },
}


@pytest.mark.parametrize("name", FEEDERS)
def test_eq12_eq18_entries_computed_by_hand(feeders, name):
    from feeder_model.core.matrices import excitation_per_newton, mass_matrix, stiffness_matrix
    params = feeders[name].params
    hand = HAND_MATRICES[name]
    for computed, expected in ((mass_matrix(params), hand["M"]),
                               (stiffness_matrix(params), hand["K"])):
        for i in range(3):
            for j in range(3):
                if expected[i][j] == 0.0:
                    assert computed[i, j] == 0.0, (i, j)
                else:
                    assert computed[i, j] == pytest.approx(expected[i][j], rel=1e-5), (i, j)
    q = excitation_per_newton(params)
    assert list(q) == pytest.approx(hand["Q_per_newton"], rel=1e-6)
    assert q[0] * params.magnet_force == pytest.approx(hand["Q_at_Fe"], rel=1e-6)
