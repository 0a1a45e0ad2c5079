"""The symmetric-definite eigenproblem ``K psi = omega^2 M psi`` with numpy alone.

The reduction LAPACK's ``sygv`` makes (Golub & Van Loan, *Matrix Computations*, 4th ed.,
§8.7.2): with the Cholesky factor ``M = L L^T``, ``C = L^-1 K L^-T`` is symmetric with the same
eigenvalues, and ``psi = L^-T y`` for its eigenvectors ``y``, so that ``psi^T M psi = I``.
Written here rather than called from ``scipy.linalg.eigh`` so that building a model does not
import scipy.linalg (a quarter of a second of CPU at every start of a node or a command, for
matrices of 3 to a few tens of rows).
"""
from __future__ import annotations

import numpy as np


def symmetric_definite_eigh(stiffness: np.ndarray, mass: np.ndarray) -> tuple:
    """Eigenvalues (ascending) and M-orthonormal eigenvectors of ``K psi = lambda M psi``.

    Parameters
    ----------
    stiffness : numpy.ndarray
        ``K`` (n, n), symmetric (N/m, N m/rad, ...).
    mass : numpy.ndarray
        ``M`` (n, n), symmetric positive definite (kg, kg m^2, ...).

    Returns
    -------
    eigenvalues : numpy.ndarray
        ``lambda = omega^2`` (rad^2/s^2), shape (n,), ascending.
    vectors : numpy.ndarray
        Columns ``psi_j`` (n, n) with ``psi^T M psi = I``.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``mass`` is not positive definite.
    ValueError
        If the matrices are not square and of one size, or not finite.
    """
    stiffness = np.asarray(stiffness, dtype=float)
    mass = np.asarray(mass, dtype=float)
    n = mass.shape[0] if mass.ndim == 2 else -1
    if mass.shape != (n, n) or stiffness.shape != (n, n):
        raise ValueError(f"K {stiffness.shape} and M {mass.shape} are not square and of one size")
    if not (np.all(np.isfinite(stiffness)) and np.all(np.isfinite(mass))):
        raise ValueError("K or M has a non-finite entry")
    factor = np.linalg.cholesky(mass)
    inverse = np.linalg.solve(factor, np.eye(n))
    reduced = inverse @ stiffness @ inverse.T
    eigenvalues, vectors = np.linalg.eigh(0.5 * (reduced + reduced.T))
    return eigenvalues, inverse.T @ vectors
