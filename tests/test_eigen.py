"""``feeder_model.core.eigen.symmetric_definite_eigh`` against scipy.linalg.eigh (LAPACK's
sygvd) and the definition ``K psi = lambda M psi``, ``psi^T M psi = I``, on the sizes the
models solve (the rigid feeder's 3 coordinates, a feeder with a reduced bowl's tens)."""

import numpy as np
import pytest
import scipy.linalg

from feeder_model.core.eigen import symmetric_definite_eigh


def _pair(n, seed, spread):
    """A symmetric positive definite M and a symmetric K whose scales span ``spread``
    decades (a feeder's kg and kg m^2, N/m and N m/rad rows)."""
    rng = np.random.default_rng(seed)
    scale = np.diag(10.0 ** rng.uniform(-spread / 2, spread / 2, n))
    a, b = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    mass = scale @ (a @ a.T + n * np.eye(n)) @ scale
    stiffness = scale @ (b @ b.T + 0.1 * np.eye(n)) @ scale * 1e6
    return stiffness, mass


@pytest.mark.parametrize("n, seed, spread", [(3, 1, 2.0), (3, 2, 4.0), (12, 3, 3.0),
                                             (30, 4, 2.0)])
def test_the_eigenpairs_equal_lapacks_and_satisfy_the_definition(n, seed, spread):
    """Bug: the reduction's factor transposed (L^-T K L^-1: other eigenvalues), the vectors
    not mapped back (y instead of L^-T y: not M-orthonormal, wrong shapes), or the eigenvalues
    not ascending (modes 1-3 out of their order)."""
    stiffness, mass = _pair(n, seed, spread)
    eigenvalues, vectors = symmetric_definite_eigh(stiffness, mass)
    reference = scipy.linalg.eigh(stiffness, mass, eigvals_only=True)
    np.testing.assert_allclose(eigenvalues, reference, rtol=1e-10)
    assert np.all(np.diff(eigenvalues) > 0)
    np.testing.assert_allclose(vectors.T @ mass @ vectors, np.eye(n), atol=1e-9)
    residual = stiffness @ vectors - mass @ vectors * eigenvalues
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(stiffness))


def test_the_two_degree_of_freedom_chain_in_closed_form():
    """m1 = m2 = m, springs k (ground-m1) and k (m1-m2): omega^2 = (3 -/+ sqrt 5) k / (2 m).
    Bug: M and K swapped (the reciprocals), or a factor of the Cholesky reduction dropped."""
    m, k = 2.0, 5.0e4
    eigenvalues, vectors = symmetric_definite_eigh(np.array([[2 * k, -k], [-k, k]]),
                                                   np.diag([m, m]))
    np.testing.assert_allclose(eigenvalues, [(3 - 5 ** 0.5) * k / (2 * m),
                                             (3 + 5 ** 0.5) * k / (2 * m)], rtol=1e-14)
    # the first mode moves both masses one way, the second against each other
    assert vectors[0, 0] * vectors[1, 0] > 0 > vectors[0, 1] * vectors[1, 1]


@pytest.mark.parametrize("mass, error", [
    (np.diag([1.0, -1.0, 1.0]), np.linalg.LinAlgError),
    (np.diag([1.0, np.nan, 1.0]), ValueError),
    (np.eye(2), ValueError),
], ids=["indefinite-mass", "nan", "sizes"])
def test_a_mass_matrix_that_cannot_be_factored_is_refused(mass, error):
    """The models turn these into FeederConfigError. Bug: an indefinite M solved anyway
    (imaginary natural frequencies as NaN), a NaN passed through, mismatched sizes broadcast."""
    with pytest.raises(error):
        symmetric_definite_eigh(np.eye(3), mass)
