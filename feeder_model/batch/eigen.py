"""Eigenvalues and orthonormal eigenvectors of N symmetric 3x3 matrices, vectorized.

LAPACK called once per 3x3 matrix (``numpy.linalg.eigh`` on a stack) spends microseconds per
matrix in call overhead; this is the closed-form solver of D. Eberly, *A Robust Eigensolver for
3x3 Symmetric Matrices* (Geometric Tools, 2014), written on arrays:

1. scale by the largest entry; ``B = (A - q I) / p`` with ``q = tr A / 3``,
   ``p = sqrt(tr (A - q I)^2 / 6)``; the eigenvalues are ``q + 2 p cos(phi + 2 pi k / 3)``
   with ``cos 3 phi = det B / 2``;
2. the eigenvector of the *isolated* eigenvalue (the largest when ``det B >= 0``, else the
   smallest) from the longest cross product of two rows of ``A - lambda I``;
3. the other two from the symmetric 2x2 problem in the orthogonal complement of the first,
   diagonalized by a rotation (no eigenvalue enters, so a near-degenerate pair gets
   orthonormal vectors as accurate as its conditioning allows);
4. each eigenvalue recomputed as the Rayleigh quotient ``y^T A y`` of its unit vector
   (second-order accurate, so a near-degenerate pair keeps full precision where the
   trigonometric formula alone would lose half the digits). The order is known without a
   sort: the isolated eigenvalue is the top or the bottom one, and the rotation returns the
   pair in descending order.
"""

from __future__ import annotations

import math

import numpy as np

_TWO_PI_3 = 2.0 * math.pi / 3.0


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _matvec(a00, a01, a02, a11, a12, a22, x):
    return (a00 * x[0] + a01 * x[1] + a02 * x[2],
            a01 * x[0] + a11 * x[1] + a12 * x[2],
            a02 * x[0] + a12 * x[1] + a22 * x[2])


def _isolated_vector(a00, a01, a02, a11, a12, a22, value):
    """Unit null vector of ``A - value I`` from the longest cross product of two rows."""
    r0 = (a00 - value, a01, a02)
    r1 = (a01, a11 - value, a12)
    r2 = (a02, a12, a22 - value)
    c01, c02, c12 = _cross(r0, r1), _cross(r0, r2), _cross(r1, r2)
    d01, d02, d12 = _dot(c01, c01), _dot(c02, c02), _dot(c12, c12)
    use02 = d02 > d01
    best = tuple(np.where(use02, y, x) for x, y in zip(c01, c02))
    dbest = np.where(use02, d02, d01)
    use12 = d12 > dbest
    best = tuple(np.where(use12, y, x) for x, y in zip(best, c12))
    dbest = np.where(use12, d12, dbest)
    # A zero matrix (all eigenvalues equal): any unit vector, here e_x.
    degenerate = dbest <= 0.0
    inv = 1.0 / np.sqrt(np.where(degenerate, 1.0, dbest))
    return (np.where(degenerate, 1.0, best[0] * inv), np.where(degenerate, 0.0, best[1] * inv),
            np.where(degenerate, 0.0, best[2] * inv))


def _complement(w):
    """Unit vectors U, V with (U, V, w) orthonormal."""
    x_larger = np.abs(w[0]) > np.abs(w[1])
    inv_x = 1.0 / np.sqrt(np.where(x_larger, w[0] * w[0] + w[2] * w[2], 1.0))
    inv_y = 1.0 / np.sqrt(np.where(x_larger, 1.0, w[1] * w[1] + w[2] * w[2]))
    u = (np.where(x_larger, -w[2] * inv_x, 0.0), np.where(x_larger, 0.0, w[2] * inv_y),
         np.where(x_larger, w[0] * inv_x, -w[1] * inv_y))
    return u, _cross(w, u)


def _pair_vectors(a00, a01, a02, a11, a12, a22, w):
    """The two unit eigenvectors orthogonal to the eigenvector ``w``, the one of the larger
    eigenvalue first.

    ``A`` restricted to the complement (U, V) of ``w`` is the symmetric 2x2
    ``[[m00, m01], [m01, m11]]``, diagonalized by the rotation of angle
    ``0.5 atan2(2 m01, m00 - m11)``: no eigenvalue enters, so a near-degenerate pair gets
    vectors as accurate as the pair's conditioning allows (``eps / gap``).
    """
    u, v = _complement(w)
    au = _matvec(a00, a01, a02, a11, a12, a22, u)
    av = _matvec(a00, a01, a02, a11, a12, a22, v)
    m00, m01, m11 = _dot(u, au), _dot(u, av), _dot(v, av)
    angle = 0.5 * np.arctan2(2.0 * m01, m00 - m11)
    c, s = np.cos(angle), np.sin(angle)
    first = tuple(c * ui + s * vi for ui, vi in zip(u, v))
    second = tuple(c * vi - s * ui for ui, vi in zip(u, v))
    return first, second


def symmetric_eigen3(a00, a01, a02, a11, a12, a22):
    """Eigen-decomposition of symmetric 3x3 matrices given by their six distinct entries.

    Parameters
    ----------
    a00, a01, a02, a11, a12, a22 : ndarray, shape (N,)
        The upper triangle of each matrix.

    Returns
    -------
    values : ndarray, shape (3, N)
        Eigenvalues in ascending order.
    vectors : ndarray, shape (3, 3, N)
        ``vectors[:, j]`` is the unit eigenvector of ``values[j]`` (components first).
    """
    scale = np.maximum(np.maximum(np.maximum(np.abs(a00), np.abs(a01)),
                                  np.maximum(np.abs(a02), np.abs(a11))),
                       np.maximum(np.abs(a12), np.abs(a22)))
    scale = np.where(scale > 0.0, scale, 1.0)
    inv = 1.0 / scale
    a00, a01, a02, a11, a12, a22 = (x * inv for x in (a00, a01, a02, a11, a12, a22))
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22
                 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) / 6.0)
    p_safe = np.where(p > 0.0, p, 1.0)
    det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
           + a02 * (a01 * a12 - b11 * a02))
    half_det = np.clip(det / (2.0 * p_safe ** 3), -1.0, 1.0)
    angle = np.arccos(half_det) / 3.0
    beta2 = 2.0 * np.cos(angle)
    beta0 = 2.0 * np.cos(angle + _TWO_PI_3)
    # The isolated eigenvalue: the largest when det B >= 0 (the other two then lie closer
    # together), else the smallest.
    isolated = q + p * np.where(half_det >= 0.0, beta2, beta0)
    entries = (a00, a01, a02, a11, a12, a22)
    w_iso = _isolated_vector(*entries, isolated)
    w_upper, w_lower = _pair_vectors(*entries, w_iso)
    # The rotation gives the pair in descending order (its first vector has the larger
    # Rayleigh quotient), and the isolated eigenvalue is the top or the bottom one.
    top = half_det >= 0.0
    vectors = [tuple(np.where(top, lo, i) for lo, i in zip(w_lower, w_iso)),
               tuple(np.where(top, up, lo) for lo, up in zip(w_lower, w_upper)),
               tuple(np.where(top, i, up) for i, up in zip(w_iso, w_upper))]
    values = [_dot(w, _matvec(*entries, w)) for w in vectors]
    return np.stack(values) * scale, np.array(vectors).transpose(1, 0, 2)
