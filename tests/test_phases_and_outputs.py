"""Phases of the response and the one source of the output formulas (issue 9).

Phase convention (README): the response is ``Re(q e^{i omega t})`` for the magnet force
``F_e cos(omega t)``, so a lag is a negative phase; phases are degrees in (-180, 180].
OutputGeometry is the reference for accelerations (eq. 20) and floor forces; predict and sweep
write the same formulas out for speed and are held to it here.
"""

import cmath
import math

import numpy as np
import pytest

import feeder_model
from feeder_model.core.matrices import COORDINATES, dependent_twist_map
from feeder_model.core.outputs import ACCELERATION_KEYS, FLOOR_FORCE_KEYS

TWO_PI = 2.0 * math.pi


def test_scalar_phase_is_the_angle_of_the_complex_response(bfv):
    """Catches atan2 with swapped arguments or a conjugated response (sign of the lag)."""
    for f in (3.0, 8.0, 11.0, 30.0, 49.0, 52.0, 80.0):
        p = bfv.predict(f)
        for key, value in zip(COORDINATES, p.response):
            assert p.phase_deg[key] == pytest.approx(math.degrees(cmath.phase(value)), abs=1e-12)


def test_static_limit_sign_convention(bfv):
    """Quasi-statically (K q = Q) the magnets pull the bowl down against the leaf springs:
    zp = -n_e F_e / s with s = n_s k_s / cos^2(phi_z) = 2.089948e7 N/m for the BFV, i.e.
    zp = -650 / 2.089948e7 = -3.11012e-5 m, in antiphase with the force (+-180 deg), and the
    spring deflection zb - zp in phase (0 deg). Catches a flipped sign of Q or of the phase."""
    p = bfv.predict(1e-3)
    zb, _, zp, _ = p.response
    assert abs(zp) == pytest.approx(650.0 / 2.089948e7, rel=1e-5)
    assert abs(abs(p.phase_deg["zp"]) - 180.0) < 0.01
    assert math.degrees(cmath.phase(zb - zp)) == pytest.approx(0.0, abs=0.01)
    # The net vertical magnet force on the whole feeder is zero: zb -> 0 in the static limit.
    assert abs(zb) < 1e-5 * abs(zp)


def test_below_the_first_resonance_the_base_moves_against_the_force(bfv):
    """Second order of the static expansion (K q1 = M q0): the mounts carry the bowl's
    inertia, n_m k_mv zb = omega^2 m_p zp0, so the undamped part of zb is
    omega^2 m_p zp0 / (n_m k_mv) < 0 for zp0 < 0: the base moves AGAINST the force, not with
    it. At 0.5 Hz: (2 pi 0.5)^2 x 29.1 x -3.11012e-5 / 540000 = -1.65408e-8 m. The damping
    adds a part in quadrature that grows as omega (viscous), and dominates zb below ~1 Hz."""
    zb = bfv.predict(0.5).response[0]
    assert zb.real == pytest.approx(-1.65408e-8, rel=0.02)
    quadrature = [bfv.predict(f).response[0].imag / f for f in (0.01, 0.02, 0.05)]
    assert quadrature[1] == pytest.approx(quadrature[0], rel=0.01)
    assert quadrature[2] == pytest.approx(quadrature[0], rel=0.01)


def test_lag_of_about_90_deg_at_an_isolated_lightly_damped_mode(bfv):
    """At f = f_n3 with zeta_3 = 0.2 %, mode 3 dominates: q_k = psi_k3 (psi_3 . Q) / (M_3 2 i
    zeta_3 omega_3^2), a -90 deg lag for every coordinate with psi_k3 (psi_3 . Q) > 0. For the
    BFV psi_3 = (1, 28.4, -1.16) and psi_3 . Q = 650 (1 + 1.16) > 0: zb and theta_b lag by
    90 deg, zp (psi = -1.16) leads by 90 deg. Catches a lead/lag sign error of the damping."""
    light = bfv.with_parameters(modal_damping=(0.046, 0.048, 0.002))
    p = light.predict(light.natural_frequencies[2])
    assert p.phase_deg["zb"] == pytest.approx(-90.0, abs=2.0)
    assert p.phase_deg["theta_b"] == pytest.approx(-90.0, abs=2.0)
    assert p.phase_deg["zp"] == pytest.approx(90.0, abs=2.0)
    # Through the resonance the phase falls (a growing lag): 5 % below vs 5 % above.
    below = light.predict(0.95 * light.natural_frequencies[2]).phase_deg["zb"]
    above = light.predict(1.05 * light.natural_frequencies[2]).phase_deg["zb"]
    assert below > -10.0 and (above < -170.0 or above > 170.0)


def _grid(model):
    """1-100 Hz, plus each natural frequency and its close neighbours (the resonances)."""
    extra = [f * (1 + d) for f in model.natural_frequencies for d in (-1e-3, 0.0, 1e-3)]
    return np.sort(np.concatenate([np.linspace(1.0, 100.0, 397), extra]))


@pytest.mark.parametrize("name", ["bfv", "bft"])
def test_scalar_predict_phases_equal_the_sweep_phases(feeders, name):
    """Catches the unrolled predict and the blocked sweep disagreeing on a phase."""
    model = feeders[name]
    f = _grid(model)
    sweep = model.sweep(f)
    for i in range(0, len(f), 7):
        p = model.predict(float(f[i]))
        for key in COORDINATES:
            assert p.phase_deg[key] == pytest.approx(sweep.phase_deg[key][i], abs=1e-9)


def _relative(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


@pytest.mark.parametrize("name", ["bfv", "bft"])
def test_predict_and_sweep_match_output_geometry(feeders, name):
    """OutputGeometry is the reference for eq. (20) and the floor forces: predict's and
    sweep's written-out formulas must agree with it to 1e-12 relative across the band and at
    the resonances. Catches a radius or a mount stiffness swapped in one fast path."""
    model = feeders[name]
    g = model.geometry
    f = _grid(model)
    sweep = model.sweep(f)
    for i, frequency in enumerate(f):
        omega = TWO_PI * float(frequency)
        p = model.predict(float(frequency))
        for source, response, acc, force in (
                ("predict", p.response, p.accelerations, p.floor_forces),
                ("sweep", sweep.response[:, i], {k: sweep.acceleration[k][i]
                                                  for k in ACCELERATION_KEYS},
                 {k: sweep.floor_force[k][i] for k in FLOOR_FORCE_KEYS})):
            for key, ref in zip(ACCELERATION_KEYS, g.accelerations(omega, response)):
                assert _relative(acc[key], ref) < 1e-12, (source, key, frequency)
            for key, ref in zip(FLOOR_FORCE_KEYS, g.floor_forces(response)):
                assert _relative(force[key], ref) < 1e-12, (source, key, frequency)


@pytest.mark.parametrize("name", ["bfv", "bft"])
def test_fast_path_response_matches_the_receptance_of_eq6(feeders, name):
    """The coordinates of predict and sweep equal H(omega) Q F_e (eq. 6) with theta_p of
    eq. (4): catches a fast path that drops a mode or applies the force twice."""
    model = feeders[name]
    f = _grid(model)
    force = model.params.magnet_force
    q = model.receptance(f) @ model.basis.excitation * force          # (N, 3)
    reference = q @ dependent_twist_map(model.basis.constraint).T      # (N, 4)
    sweep = model.sweep(f).response.T
    scale = np.abs(reference).max(axis=0)  # cancellations (theta_b near 0 Hz): per coordinate
    assert np.all(np.abs(sweep - reference) <= 1e-10 * scale)
    for i in range(0, len(f), 11):
        assert np.all(np.abs(np.array(model.predict(float(f[i])).response) - reference[i])
                      <= 1e-10 * scale)


def test_prediction_phase_keys_follow_the_coordinates():
    model = feeder_model.load("bfv")
    assert tuple(model.predict(49.0).phase_deg) == COORDINATES


def test_sweep_json_lists_every_quantity_by_key(bfv):
    # The JSON of a sweep (``feeder-model sweep --json``): per key one list over the
    # frequencies, equal to the displacement, phase, acceleration and floor force that the
    # independent scalar path (predict) gives at each point; len() is the number of points.
    # Bug caught: keys swapped or dropped in the JSON, a quantity serialized as another one's
    # list, the force or the natural frequencies of another model.
    frequencies = [30.0, 45.0, 49.0]
    sweep = bfv.sweep(frequencies, 200.0)
    assert len(sweep) == 3
    data = sweep.to_dict()
    assert set(data) == {"frequency_hz", "magnet_force_n", "natural_frequencies_hz",
                         "displacement", "phase_deg", "acceleration", "floor_force"}
    assert data["frequency_hz"] == frequencies and data["magnet_force_n"] == 200.0
    assert data["natural_frequencies_hz"] == pytest.approx(list(bfv.natural_frequencies))
    for i, f in enumerate(frequencies):
        p = bfv.predict(f, 200.0).to_dict()
        for group in ("displacement", "phase_deg", "acceleration", "floor_force"):
            assert set(data[group]) == set(p[group])
            for key, value in p[group].items():
                assert data[group][key][i] == pytest.approx(value, rel=1e-9, abs=1e-12), key
