"""The modal response's paths (core/response.py, issue 26 item 3) against an independent direct
solve and against each other, for the presets and for systems of any number of modes (the
flexible bowl adds modes)."""

import numpy as np
import pytest
import scipy.linalg

import feeder_model
from feeder_model.core.outputs import OutputGeometry
from feeder_model.core.response import (SWEEP_BLOCK, TWO_PI, ScalarResponse, blocked_response,
                                        modal_response)

GEOMETRY = OutputGeometry(0.2, 0.3, 1e5, 2e4, 5e3)


def random_system(modes, seed, rows=None):
    """A damped system of ``modes`` DOF with modal damping, its modal data and a direct
    solver: (K - w^2 M + i w C) q = Q with C = M Psi diag(2 zeta w_n) Psi^T M (Psi
    mass-normalised), the classical construction of a modally damped system. ``rows``: the
    observed coordinates (default four, as the feeder's zb, theta_b, zp, theta_p)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(modes, modes))
    mass = a @ a.T + modes * np.eye(modes)
    b = rng.normal(size=(modes, modes))
    stiffness = 1e4 * (b @ b.T + modes * np.eye(modes))
    q = rng.normal(size=modes)
    w2, psi = scipy.linalg.eigh(stiffness, mass)          # psi^T M psi = I
    wn, zeta = np.sqrt(w2), rng.uniform(0.005, 0.05, modes)
    damping = mass @ psi @ np.diag(2.0 * zeta * wn) @ psi.T @ mass
    if rows is None:
        rows = np.resize(np.arange(modes), 4)
    gain = psi[rows] * (psi.T @ q)

    def direct(omega, force):
        return np.array([np.linalg.solve(stiffness - w * w * mass + 1j * w * damping,
                                         force * q)[rows] for w in omega],
                        dtype=complex).reshape(-1, len(rows)).T

    return gain, wn, zeta, direct


@pytest.mark.parametrize("modes", [1, 2, 3, 5, 12])
def test_every_path_is_the_direct_solve_for_any_number_of_modes(modes):
    """Catches a path that assumes three modes (a hard-coded (3, n) buffer, an unrolled sum
    applied to five modes), a wrong sign of the damping term, or the force applied twice: the
    reference, the scalar path and the blocked path against (K - w^2 M + i w C)^-1 Q."""
    gain, wn, zeta, direct = random_system(modes, seed=modes)
    f = np.concatenate([wn / TWO_PI * s for s in (0.3, 0.999, 1.0, 1.02, 2.5)])
    expected = direct(TWO_PI * f, 3.5)
    reference = modal_response(gain, wn, zeta, TWO_PI * f, 3.5)
    np.testing.assert_allclose(reference, expected, rtol=1e-9, atol=1e-12 * abs(expected).max())
    scalar = ScalarResponse(gain, wn, zeta, GEOMETRY, ())
    by_point = np.array([scalar.prediction(float(x), 3.5).response for x in f]).T
    np.testing.assert_allclose(by_point, reference, rtol=1e-12, atol=1e-15 * abs(expected).max())
    blocked = blocked_response(f, 3.5, gain, wn, zeta, GEOMETRY)
    np.testing.assert_allclose(blocked, reference, rtol=1e-12, atol=1e-15 * abs(expected).max())


def test_the_three_mode_unrolling_is_the_general_loop_bit_for_bit(bfv):
    """Catches an index mix-up in the unrolled sums (g01 for g10, i1 for i2): the same sums in
    the same order must give the very same floats as the loop over any number of modes."""
    scalar = bfv._scalar
    assert scalar.prediction == scalar._three_modes
    for f in (0.5, 8.05, 14.14, 49.0, 52.03, 400.0):
        unrolled = scalar._three_modes(f, 92.0)
        general = scalar._any_modes(f, 92.0)
        assert unrolled.response == general.response
        assert unrolled.acceleration == general.acceleration
        assert unrolled.floor_force == general.floor_force


def test_the_blocked_sweep_across_a_block_boundary_is_the_reference(bfv):
    """Catches the last, shorter block's views (a stale tail or a shifted start) and the
    outputs filled from the wrong block: SWEEP_BLOCK + 3 points against the reference."""
    f = np.linspace(1.0, 120.0, SWEEP_BLOCK + 3)
    basis = bfv.basis
    reference = modal_response(basis.modal_gain, basis.omega_n, basis.damping, TWO_PI * f, 92.0)
    sweep = bfv.sweep(f, 92.0)
    np.testing.assert_allclose(sweep.response, reference, rtol=1e-12, atol=0)
    np.testing.assert_allclose(sweep.acceleration["bowl_vertical"],
                               (TWO_PI * f) ** 2 * abs(reference[2]), rtol=1e-12)
    np.testing.assert_allclose(sweep.floor_force["vertical"],
                               bfv.geometry.vertical_mount_stiffness * abs(reference[0]),
                               rtol=1e-12)


def test_predict_is_the_sweep_at_each_point(bft):
    """Catches the facade's two paths drifting apart (the one-drive path and the sweep give
    the same numbers to rounding)."""
    f = np.array([10.0, 49.3, 51.1, 99.0])
    sweep = bft.sweep(f, 50.0)
    for k, x in enumerate(f):
        p = bft.predict(float(x), 50.0)
        np.testing.assert_allclose(p.response, sweep.response[:, k], rtol=1e-13)
        assert p.accelerations["bowl_vertical"] == pytest.approx(
            sweep.acceleration["bowl_vertical"][k], rel=1e-13)


def test_the_model_modes_come_from_the_modal_basis():
    """Catches the scalar path built from other modal data than the model's basis."""
    model = feeder_model.load("bfv")
    assert model._scalar.natural_frequencies_hz == model.natural_frequencies


def _with_rim_rows(modes, seed):
    """A random system's 4-row gain with three rim rows stacked under it (the flexible
    bowl's rim: more observed DOFs of the same modes), its modal data and a direct solver of
    all seven rows."""
    return random_system(modes, seed, rows=np.resize(np.arange(modes), 7)[::-1])


def test_the_rim_path_is_the_direct_solve_and_follows_a_change_of_force():
    """Catches the flexible bowl's scalar path (``_with_rim``: the denominators as
    ``[w_j^2, 2 i zeta_j w_j, 1] @ (1, omega, -omega^2)``) with a term's sign or factor wrong,
    the rim rows not passed on or their accelerations not w^2 |u|, and its cached
    force-scaled gain kept after the force changes (the cache's test inverted or never
    refreshed): seven rows of a 5-mode system against (K - w^2 M + i w C)^-1 Q, at forces
    3.5, 2.0, 2.0 and 3.5 N in turn."""
    gain, wn, zeta, direct = _with_rim_rows(5, seed=7)
    scalar = ScalarResponse(gain, wn, zeta, GEOMETRY, ())
    for force, scale in ((3.5, 0.3), (2.0, 1.0), (2.0, 1.02), (3.5, 2.5)):
        for f in wn[[0, 2, 4]] / TWO_PI * scale:
            p = scalar.prediction(float(f), force)
            expected = direct([TWO_PI * f], force)[:, 0]
            got = np.array(p.response + p.rim_response)
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12 * abs(expected).max())
            w2 = (TWO_PI * f) ** 2
            np.testing.assert_allclose(p.acceleration[6:], w2 * abs(expected[4:]), rtol=1e-9)
            np.testing.assert_allclose(p.acceleration[:6], (
                w2 * abs(expected[0]), w2 * abs(expected[1]) * 0.2, w2 * abs(expected[1]),
                w2 * abs(expected[2]), w2 * abs(expected[3]) * 0.3, w2 * abs(expected[3])),
                rtol=1e-9)
            np.testing.assert_allclose(p.floor_force, (1e5 * abs(expected[0]),
                                                       2e4 * abs(expected[1]),
                                                       5e3 * abs(expected[1])), rtol=1e-9)


def test_a_blocked_sweep_with_rim_rows_fills_the_rims_accelerations():
    """Catches the blocked path's rim rows left out of the outputs (the ``> 4`` test on the
    amplitude's rows), filled from the support's rows, or not w^2 |u|: seven rows against the
    direct solve, over a block boundary."""
    from feeder_model.core.outputs import ALL_ACCELERATION_KEYS, FLOOR_FORCE_KEYS
    gain, wn, zeta, direct = _with_rim_rows(4, seed=3)
    f = np.linspace(0.2, 2.0, SWEEP_BLOCK + 2) * wn[1] / TWO_PI
    acceleration = {key: np.full(f.size, np.nan) for key in ALL_ACCELERATION_KEYS}
    floor_force = {key: np.full(f.size, np.nan) for key in FLOOR_FORCE_KEYS}
    response = blocked_response(f, 3.0, gain, wn, zeta, GEOMETRY, (acceleration, floor_force))
    picks = [0, 1, SWEEP_BLOCK - 1, SWEEP_BLOCK, SWEEP_BLOCK + 1]
    expected = direct(TWO_PI * f[picks], 3.0)
    np.testing.assert_allclose(response[:, picks], expected, rtol=1e-9,
                               atol=1e-12 * abs(expected).max())
    w2 = (TWO_PI * f[picks]) ** 2
    for key, row in zip(ALL_ACCELERATION_KEYS[6:], expected[4:]):
        np.testing.assert_allclose(acceleration[key][picks], w2 * abs(row), rtol=1e-9)
    np.testing.assert_allclose(acceleration["bowl_vertical"][picks], w2 * abs(expected[2]),
                               rtol=1e-9)


def _recovery(modes, seed, extra=2):
    """A RimRecovery of random data (``extra`` recovery modes above the system's) and the
    rim's correction written out: u += S(w) a, S(w) = static + sum_e modal_e / (w_e^2 - w^2 +
    2 i zeta w_e w), a = F (load_gain @ (1/D) + load_direct) (core/coupling's docstring)."""
    from feeder_model.core.coupling import RimRecovery
    rng = np.random.default_rng(seed)
    recovery = RimRecovery(load_gain=rng.normal(size=(2, modes)) * 1e3,
                           load_direct=rng.normal(size=2), static=rng.normal(size=(3, 2)) * 1e-6,
                           modal=rng.normal(size=(3, 2, extra)) * 1e-1,
                           omega=np.sort(rng.uniform(2e3, 5e3, extra)), damping=0.03)

    def correction(omega, force, wn, zeta):
        out = []
        for w in omega:
            inverse = 1.0 / (wn ** 2 - w ** 2 + 2j * zeta * wn * w)
            load = force * (recovery.load_gain @ inverse + recovery.load_direct)
            s = recovery.static.astype(complex)
            for e, we in enumerate(recovery.omega):
                s = s + recovery.modal[:, :, e] / (we ** 2 - w ** 2 + 2j * 0.03 * we * w)
            out.append(s @ load)
        return np.array(out).T

    return recovery, correction


def test_the_rim_recovery_is_added_on_both_paths_and_is_not_scaled_by_the_force():
    """Catches the rim's mode-acceleration correction (m5c) left out of the one-drive path
    or the sweep, its shares S scaled by the force along with the gain (the force enters once,
    through the hub's load), the load's direct part or its modal part dropped, the recovery
    modes' denominators built with a sign, factor or frequency wrong, or a row of S paired
    with another rim row: the seven rows of a 5-mode system against the direct solve plus
    S(w) a written out, at forces 3.5, 2.0, 2.0 and 3.5 N in turn (the scalar path's cached,
    force-scaled gain) and over a block boundary of the sweep."""
    gain, wn, zeta, direct = _with_rim_rows(5, seed=11)
    recovery, correction = _recovery(5, seed=12)
    scalar = ScalarResponse(gain, wn, zeta, GEOMETRY, (), rim_recovery=recovery)
    for force, scale in ((3.5, 0.3), (2.0, 1.0), (2.0, 1.02), (3.5, 2.5)):
        for f in wn[[0, 2, 4]] / TWO_PI * scale:
            p = scalar.prediction(float(f), force)
            expected = direct([TWO_PI * f], force)[:, 0]
            expected[4:] += correction([TWO_PI * f], force, wn, zeta)[:, 0]
            np.testing.assert_allclose(np.array(p.response + p.rim_response), expected,
                                       rtol=1e-9, atol=1e-12 * abs(expected).max())
            assert abs(expected[4:] - direct([TWO_PI * f], force)[4:, 0]).max() > \
                1e-3 * abs(expected[4:]).max()       # the correction is not negligible here
            np.testing.assert_allclose(p.acceleration[6:], (TWO_PI * f) ** 2 * abs(expected[4:]),
                                       rtol=1e-9)
    f = np.linspace(0.2, 2.0, SWEEP_BLOCK + 2) * wn[1] / TWO_PI
    response = blocked_response(f, 3.0, gain, wn, zeta, GEOMETRY, rim_recovery=recovery)
    picks = [0, 1, SWEEP_BLOCK - 1, SWEEP_BLOCK, SWEEP_BLOCK + 1]
    expected = direct(TWO_PI * f[picks], 3.0)
    expected[4:] += correction(TWO_PI * f[picks], 3.0, wn, zeta)
    np.testing.assert_allclose(response[:, picks], expected, rtol=1e-9,
                               atol=1e-12 * abs(expected).max())


@pytest.mark.parametrize("preset", ["bfv", "bft"])
def test_a_prediction_carries_the_feeders_natural_frequencies(preset):
    """Catches the one-drive path's prediction (``_three_modes``, the rigid feeder's) built
    without the natural frequencies (m5c: None in place of the model's), which the CLI's
    JSON and the nodes' reports print beside the response: the paper's Table 4 (numerical,
    given to 0.1 Hz) for both presets."""
    from feeder_model.core.paper import TABLE4_NUMERICAL_HZ
    model = feeder_model.load(preset)
    assert model._scalar.prediction == model._scalar._three_modes
    p = model.predict(49.0)
    assert p.natural_frequencies_hz == pytest.approx(TABLE4_NUMERICAL_HZ[preset], abs=0.1)
    assert p.to_dict()["natural_frequencies_hz"] == list(model.natural_frequencies)
