"""The matrices of eq. (12), eq. (18) and the modal basis of N feeders, on arrays.

The same algebra as :mod:`feeder_model.core.matrices` and :mod:`feeder_model.core.modal`
(the reference), written entry by entry: ``M = diag(m_b, J_b, m_p) + J_p v v^T`` with
``v = (a, 1, -a)``; ``K`` with ``s = n_s k_s / cos^2 phi_z`` between zb and zp, ``n_m k_m,v``
on zb and ``n_m k_m,h r_m^2`` on theta_b; ``Q = c (1, 0, -1)``. The generalized problem
``K psi = w^2 M psi`` is reduced with the Cholesky factor ``M = L L^T`` to the symmetric
``L^-1 K L^-T`` and solved by :func:`~feeder_model.batch.eigen.symmetric_eigen3`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from feeder_model.batch.arrays import ParameterArrays
from feeder_model.batch.eigen import symmetric_eigen3
from feeder_model.core.errors import FeederConfigError

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class BatchModal:
    """Modal data of N feeders (arrays over the last axis).

    Attributes
    ----------
    omega_n : ndarray, shape (3, N)
        Undamped natural angular frequencies, ascending (rad/s).
    shapes : ndarray, shape (4, 3, N)
        Mode shapes, rows ``(zb, theta_b, zp, theta_p)``, M-orthonormal (not yet zb = 1).
    gain : ndarray, shape (4, 3, N)
        ``psi_j (psi_j^T Q) / M_j`` per newton of magnet force (m/N, rad/N), as
        :attr:`~feeder_model.core.modal.ModalBasis.modal_gain`.
    """

    omega_n: np.ndarray
    shapes: np.ndarray
    gain: np.ndarray

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """Shape (3, N), Hz."""
        return self.omega_n / TWO_PI


def constraint_coefficient(p: ParameterArrays) -> np.ndarray:
    """``a = tan(phi_z) / (r_p cos(phi_tp))`` of eq. (4), rad/m."""
    return (np.tan(np.radians(p["spring_angle_deg"]))
            / (p["spring_radius"] * np.cos(np.radians(p["spring_twist_deg"]))))


def compute_modal(p: ParameterArrays, with_gain: bool = True) -> BatchModal:
    """Natural frequencies, mode shapes and modal gains of the feeders of ``p``.

    Raises
    ------
    FeederConfigError
        If a feeder's mass matrix is not positive definite or a natural frequency is not
        finite and positive (as :func:`~feeder_model.core.modal.compute_modal_basis`).
    """
    a = constraint_coefficient(p)
    jp = p["bowl_inertia"]
    jp_a = jp * a
    jp_a2 = jp_a * a
    m00 = p["base_mass"] + jp_a2
    m01 = jp_a
    m02 = -jp_a2
    m11 = p["base_inertia"] + jp
    m12 = -jp_a
    m22 = p["bowl_mass"] + p["parts_mass"] + jp_a2
    cos_z = np.cos(np.radians(p["spring_angle_deg"]))
    s = p["spring_count"] * p["spring_stiffness"] / (cos_z * cos_z)
    kv = p["mount_count"] * p["mount_stiffness_vertical"]
    kt = p["mount_count"] * p["mount_stiffness_horizontal"] * p["mount_radius"] ** 2
    # Cholesky M = L L^T, then the inverse of the lower triangle L.
    l00 = np.sqrt(m00)
    l10 = m01 / l00
    l20 = m02 / l00
    d11 = m11 - l10 * l10
    l11 = np.sqrt(d11)
    l21 = (m12 - l20 * l10) / l11
    d22 = m22 - l20 * l20 - l21 * l21
    if not (np.all(d11 > 0.0) and np.all(d22 > 0.0) and np.all(np.isfinite(d22))):
        raise FeederConfigError(
            "base_mass, base_inertia, bowl_mass, bowl_inertia: the mass matrix is not "
            "positive definite for some of the feeders")
    l22 = np.sqrt(d22)
    i00, i11, i22 = 1.0 / l00, 1.0 / l11, 1.0 / l22
    i10 = -l10 * i00 * i11
    i21 = -l21 * i11 * i22
    i20 = (l10 * l21 - l11 * l20) * i00 * i11 * i22
    # A = Li K Li^T with K = [[s + kv, 0, -s], [0, kt, 0], [-s, 0, s]].
    k00 = s + kv
    rows = ((i00, 0.0, 0.0), (i10, i11, 0.0), (i20, i21, i22))
    b = [(li[0] * k00 - li[2] * s, li[1] * kt, li[2] * s - li[0] * s) for li in rows]

    def entry(i, j):
        lj = rows[j]
        return b[i][0] * lj[0] + b[i][1] * lj[1] + b[i][2] * lj[2]

    # Unsampled parameters are scalars up to here; the eigenproblem runs on arrays of N.
    shape = (p.size,)
    values, y = symmetric_eigen3(*(np.broadcast_to(entry(i, j), shape)
                                   for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))))
    if not (np.all(np.isfinite(values)) and np.all(values > 0.0)):
        raise FeederConfigError(
            "the parameters give a non-positive or non-finite natural frequency for some "
            "of the feeders: the stiffness and mass scales are too far apart")
    # psi = L^-T y (M-orthonormal), theta_p from eq. (4).
    y0, y1, y2 = y[0], y[1], y[2]
    zb = i00 * y0 + i10 * y1 + i20 * y2
    theta_b = i11 * y1 + i21 * y2
    zp = i22 * y2
    theta_p = a * (zb - zp) + theta_b
    shapes = np.stack(np.broadcast_arrays(zb, theta_b, zp, theta_p))
    omega_n = np.sqrt(values)
    if not with_gain:
        return BatchModal(omega_n, shapes, None)
    if p.base.architecture == "tangential":
        q_scale = p["magnet_count"] * p["magnet_radius"] * a
    else:
        q_scale = p["magnet_count"]
    # With M_j = 1 the gain is psi_j (psi_j . Q): independent of the shapes' normalization.
    gain = shapes * (q_scale * (zb - zp))
    return BatchModal(omega_n, shapes, gain)


def zb_normalized(shapes: np.ndarray) -> np.ndarray:
    """Mode shapes scaled to zb = 1 (paper Table 5), shape (4, 3, N).

    As the scalar model's normalization (``feeder_model.core.modal``): a mode whose zb is below 1e-9 of its
    largest entry is scaled to make that entry 1 instead.
    """
    scale = shapes[0].copy()
    largest_index = np.abs(shapes).argmax(axis=0)
    largest = np.take_along_axis(shapes, largest_index[None], axis=0)[0]
    weak = np.abs(scale) < 1e-9 * np.abs(largest)
    scale[weak] = largest[weak]
    return shapes / scale
