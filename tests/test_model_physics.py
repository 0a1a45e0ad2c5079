"""Laws of physics that hold for any feeder, checked on both of the paper's feeders."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from feeder_model.model import FeederModel

FEEDERS = ("bft", "bfv")


@pytest.fixture(params=FEEDERS)
def model(request, feeders):
    return feeders[request.param]


def test_receptance_is_symmetric_maxwell_betti_reciprocity(model):
    f = np.array([0.5, 5.0, 9.0, 30.0, 49.0, 52.3, 120.0])
    h = model.receptance(f)
    np.testing.assert_allclose(h, np.swapaxes(h, -1, -2), rtol=1e-12, atol=0)


def test_static_limit_equals_k_inverse_q(model):
    basis = model.basis
    static = np.linalg.solve(basis.stiffness, basis.excitation * model.params.magnet_force)
    q = model.response([1e-3])[:3, 0]
    scale = np.abs(static).max()
    np.testing.assert_allclose(q.real, static, rtol=1e-4, atol=1e-6 * scale)
    assert np.all(np.abs(q.imag) <= 1e-3 * scale)  # damping term, O(zeta omega / omega_n)
    # The base does not move under internal (magnet) forces alone: K^-1 Q has zb = theta_b = 0.
    assert abs(static[0]) <= 1e-12 * scale and static[1] == 0.0
    # The complete modal basis reproduces K^-1 exactly at omega = 0.
    np.testing.assert_allclose(basis.receptance(0.0).real, np.linalg.inv(basis.stiffness),
                               rtol=1e-9, atol=1e-9 * np.abs(np.linalg.inv(basis.stiffness)).max())


def test_magnet_forces_are_internal_so_static_floor_force_vanishes(model):
    # Magnets push base and bowl apart with equal and opposite forces: at omega -> 0 nothing
    # reaches the floor (the base does not move vertically or twist).
    force = model.params.magnet_force
    slow, slower = model.predict(1e-2).floor_forces, model.predict(1e-3).floor_forces
    for key in ("vertical", "tangential", "torque"):
        assert slower[key] < 1e-6 * force
        assert slower[key] < 0.2 * slow[key]  # and it keeps shrinking as omega -> 0


def test_response_is_linear_in_magnet_force(model):
    f = np.linspace(1.0, 100.0, 37)
    base = model.sweep(f, 100.0)
    scaled = model.sweep(f, 250.0)
    np.testing.assert_allclose(scaled.response, 2.5 * base.response, rtol=1e-13)
    for key in base.floor_force:
        np.testing.assert_allclose(scaled.floor_force[key], 2.5 * base.floor_force[key],
                                   rtol=1e-13)


def test_modal_superposition_equals_direct_solution_with_modal_damping_matrix(model):
    # Independent path: solve (K - w^2 M + i w C) q = F Q with the damping matrix C that has
    # the same modal damping, C = M Psi diag(2 zeta_j w_j / M_j) Psi^T M.
    b = model.basis
    psi = b.mode_shapes[:3]
    c = b.mass @ psi @ np.diag(2 * b.damping * b.omega_n / b.modal_masses) @ psi.T @ b.mass
    for f in (3.0, 8.0, 12.0, 49.0, 52.0, 80.0):
        w = 2 * np.pi * f
        direct = np.linalg.solve(b.stiffness - w * w * b.mass + 1j * w * c,
                                 b.excitation * model.params.magnet_force)
        np.testing.assert_allclose(model.predict(f).response[:3], direct, rtol=1e-9)


def test_eigenpairs_solve_the_generalized_problem(model):
    b = model.basis
    psi = b.mode_shapes[:3]
    np.testing.assert_allclose(b.stiffness @ psi, b.mass @ psi * b.omega_n ** 2, rtol=1e-9,
                               atol=1e-9 * np.abs(b.stiffness @ psi).max())
    modal_mass = psi.T @ b.mass @ psi
    np.testing.assert_allclose(np.diag(modal_mass), b.modal_masses, rtol=1e-12)
    off = modal_mass - np.diag(np.diag(modal_mass))
    assert np.abs(off).max() <= 1e-9 * b.modal_masses.max()
    assert list(model.natural_frequencies) == sorted(model.natural_frequencies)


def undamped_model(model):
    """The model with zeta = 0, built past the validation (which refuses zeta < 0.1 % for
    users): the identities below hold exactly only for the undamped equations."""
    return FeederModel(dataclasses.replace(model.params, modal_damping=(0.0, 0.0, 0.0)))


def test_vertical_momentum_balance_undamped(model):
    # Summing the zb and zp rows of eq. (12): mb zb'' + mp zp'' = -nm km,v zb. Without damping
    # the vertical floor force equals the vertical inertia force of the two bodies.
    undamped = undamped_model(model)
    for f in (3.0, 20.0, 49.0):
        p = undamped.predict(f)
        w2 = (2 * np.pi * f) ** 2
        zb, theta_b, zp, theta_p = p.response
        inertia = w2 * abs(undamped.params.base_mass * zb + undamped.params.bowl_total_mass * zp)
        assert p.floor_forces["vertical"] == pytest.approx(inertia, rel=1e-9)
        torque = w2 * abs(undamped.params.base_inertia * theta_b
                          + undamped.params.bowl_inertia * theta_p)
        assert p.floor_forces["torque"] == pytest.approx(torque, rel=1e-9)


def test_undamped_response_is_in_phase_or_in_antiphase(model):
    undamped = undamped_model(model)
    for value in undamped.predict(30.0).response:
        assert abs(value.imag) <= 1e-12 * abs(value)


def test_resonance_peaks_sit_at_the_natural_frequencies(model):
    # Light damping: the displacement peak of a well-separated mode lies within zeta * f_n.
    fn = model.natural_frequencies
    zeta = model.params.modal_damping
    quantity = {0: "theta_b", 1: "zb", 2: "zp"}
    for mode, key in quantity.items():
        f = np.linspace(0.8 * fn[mode], 1.2 * fn[mode], 40001)
        amplitude = model.sweep(f).displacement[key]
        peak = f[np.argmax(amplitude)]
        assert abs(peak - fn[mode]) <= zeta[mode] * fn[mode], (mode, peak, fn[mode])


def test_sweep_equals_predict_point_by_point(model):
    f = np.array([2.0, 8.0, 14.0, 49.0, 52.0, 150.0])
    sweep = model.sweep(f, 200.0)
    for i, fi in enumerate(f):
        p = model.predict(fi, 200.0)
        np.testing.assert_allclose(sweep.response[:, i], p.response, rtol=1e-12)
        for key, value in p.accelerations.items():
            assert sweep.acceleration[key][i] == pytest.approx(value, rel=1e-12)
        for key, value in p.floor_forces.items():
            assert sweep.floor_force[key][i] == pytest.approx(value, rel=1e-12)


def test_accelerations_are_omega_squared_times_displacements(model):
    f = 47.0
    p = model.predict(f)
    w2 = (2 * np.pi * f) ** 2
    d = p.displacement
    a = p.accelerations
    assert a["base_vertical"] == pytest.approx(w2 * d["zb"], rel=1e-14)
    assert a["bowl_vertical"] == pytest.approx(w2 * d["zp"], rel=1e-14)
    assert a["base_angular"] == pytest.approx(w2 * d["theta_b"], rel=1e-14)
    assert a["bowl_angular"] == pytest.approx(w2 * d["theta_p"], rel=1e-14)
    assert a["base_tangential"] == pytest.approx(a["base_angular"] * model.params.mount_radius)
    assert a["bowl_tangential"] == pytest.approx(a["bowl_angular"] * model.params.spring_radius)


def test_sensor_radii_scale_tangential_accelerations_only(model):
    moved = model.with_parameters(base_sensor_radius=0.3, bowl_sensor_radius=0.25)
    a0, a1 = model.predict(49.0).accelerations, moved.predict(49.0).accelerations
    assert a1["base_tangential"] == pytest.approx(a0["base_angular"] * 0.3)
    assert a1["bowl_tangential"] == pytest.approx(a0["bowl_angular"] * 0.25)
    assert a1["bowl_vertical"] == a0["bowl_vertical"]


def test_tangential_excitation_scales_with_magnet_radius(bft):
    wider = bft.with_parameters(magnet_radius=2 * bft.params.magnet_radius)
    np.testing.assert_allclose(wider.predict(49.3).response, 2 * np.array(bft.predict(49.3).response),
                               rtol=1e-12)


def test_mass_matrix_is_symmetric_positive_definite(model):
    m = model.basis.mass
    np.testing.assert_array_equal(m, m.T)
    assert np.all(scipy.linalg.eigvalsh(m) > 0)


def test_mode_shapes_normalized_to_zb_equal_one(model):
    np.testing.assert_array_equal(model.mode_shapes[0], [1.0, 1.0, 1.0])


def test_response_to_dependent_twist_matches_constraint(model):
    zb, theta_b, zp, theta_p = model.predict(49.0).response
    assert theta_p == pytest.approx(theta_b + model.basis.constraint * (zb - zp), rel=1e-12)


@pytest.mark.parametrize("diagonal, message", [
    ((40.0, np.inf, 12.0), "bowl_inertia, spring_angle_deg, spring_radius: the mass matrix "
                           "overflows"),
    ((40.0, 1.5, np.nan), "bowl_inertia, spring_angle_deg, spring_radius: the mass matrix "
                          "overflows"),
    ((40.0, -1.5, 12.0), "base_mass, base_inertia, bowl_mass, bowl_inertia: the mass matrix is "
                         "not positive definite"),
    ((0.0, 1.5, 12.0), "base_mass, base_inertia, bowl_mass, bowl_inertia: the mass matrix is "
                       "not positive definite"),
])
def test_a_mass_matrix_without_kinetic_energy_is_named(diagonal, message):
    # The guard behind the parameter ranges: a mass matrix with an infinite or NaN entry, or
    # one that is not positive definite (a body with no kinetic energy: no modes), is refused
    # naming the parameters that build it. Bug caught: the guard's message lost or garbled
    # (a user would see "None" instead of which keys to check), the Cholesky test dropped.
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.core.matrices import _require_positive_definite
    with pytest.raises(FeederConfigError) as error:
        _require_positive_definite(np.diag(diagonal))
    assert str(error.value) == message
    _require_positive_definite(np.diag((40.0, 1.5, 12.0)))  # a real body passes


def test_receptance_is_the_inverse_of_the_dynamic_stiffness(model):
    # Independent path: H(w) = (K - w^2 M + i w C)^-1 by a direct matrix inverse, with the
    # damping matrix C = M Psi diag(2 zeta_j w_j / M_j) Psi^T M built here, at frequencies
    # below, at, between and above the modes. Bugs caught: the damping term's sign (a response
    # leading the force), w instead of w^2, zeta / w_n, a factor 3 for 2 in the denominators.
    b = model.basis
    psi = b.mode_shapes[:3]
    c = b.mass @ psi @ np.diag(2 * b.damping * b.omega_n / b.modal_masses) @ psi.T @ b.mass
    frequencies = np.array([0.5, 3.0, *b.natural_frequencies_hz, 30.0, 49.0, 80.0])
    h = b.receptance(2 * np.pi * frequencies)
    for k, f in enumerate(frequencies):
        w = 2 * np.pi * f
        direct = np.linalg.inv(b.stiffness - w * w * b.mass + 1j * w * c)
        np.testing.assert_allclose(h[k], direct, rtol=1e-9, atol=1e-9 * np.abs(direct).max())


def test_the_modal_basis_is_read_only(model):
    # Bug caught: arrays of the basis left writable (a caller scaling ``basis.mass`` in place
    # would silently change every later prediction of a model shared by the node's threads).
    b = model.basis
    for name in ("natural_frequencies_hz", "omega_n", "damping", "mode_shapes", "modal_masses",
                 "modal_gain", "mass", "stiffness", "excitation"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(b, name)[0] = 1.0


def test_an_ill_posed_eigenproblem_is_named(monkeypatch, bfv):
    # The guard behind the parameter ranges, driven by eigenproblems of matrices scaled here:
    # -K (every w^2 negative: no oscillation), 0 K (w^2 = 0: a free body), a solver failure;
    # and 1e-5 K, a legal very soft feeder whose natural frequencies are sqrt(1e-5) x the
    # preset's (closed form: w^2 scales with K), some of them below 1 rad/s.
    # Bugs caught: a negative or zero w^2 accepted (``or``/``>=`` in the check: NaN natural
    # frequencies downstream), w^2 < 1 rad^2/s^2 refused, the messages lost.
    from feeder_model.core import modal
    from feeder_model.core.errors import FeederConfigError
    eigh = scipy.linalg.eigh
    for scale in (-1.0, 0.0):
        monkeypatch.setattr(scipy.linalg, "eigh", lambda k, m, s=scale: eigh(s * k, m))
        with pytest.raises(FeederConfigError) as error:
            modal.compute_modal_basis(bfv.params)
        assert str(error.value).startswith(
            "the parameters give a non-positive or non-finite natural frequency (omega^2 = [")
        assert str(error.value).endswith(
            "rad^2/s^2): the stiffness and mass scales are too far apart")

    def failing(k, m):
        raise np.linalg.LinAlgError("the leading minor of order 2 is not positive")
    monkeypatch.setattr(scipy.linalg, "eigh", failing)
    with pytest.raises(FeederConfigError) as error:
        modal.compute_modal_basis(bfv.params)
    assert str(error.value) == ("the eigenproblem K psi = w^2 M psi failed: the leading minor of "
                                "order 2 is not positive")
    monkeypatch.setattr(scipy.linalg, "eigh", lambda k, m: eigh(1e-5 * k, m))
    soft = modal.compute_modal_basis(bfv.params)
    np.testing.assert_allclose(soft.natural_frequencies_hz,
                               np.sqrt(1e-5) * np.asarray(bfv.natural_frequencies), rtol=1e-9)
    assert soft.omega_n.min() < 1.0
