"""The model against the paper's published numbers (Mucchi et al. 2013, Tables 4-6, section 4)."""

import math

import numpy as np
import pytest

from feeder_model import paper
from feeder_model.matrices import COORDINATES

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
    return 2.0 * value_si / paper.G


def _table6_model(model, name, convention):
    p = model.predict(paper.DRIVE_FREQUENCY_HZ[name]).accelerations
    factor = 2.0 if convention == "peak_to_peak" else 1.0
    return {
        "zb": factor * p["base_vertical"] / paper.G,
        "zp": factor * p["bowl_vertical"] / paper.G,
        "theta_b": factor * p["base_tangential"] / paper.G,
        "theta_p": factor * p["bowl_tangential"] / paper.G,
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
    implied_radius = paper.TABLE6_NUMERICAL_G["bfv"]["theta_p"] * paper.G / (2 * angular)
    assert implied_radius == pytest.approx(2.05 * bfv.params.spring_radius, rel=0.05)
