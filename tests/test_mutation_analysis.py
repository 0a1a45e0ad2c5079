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
from feeder_model.core.constants import STANDARD_GRAVITY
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
