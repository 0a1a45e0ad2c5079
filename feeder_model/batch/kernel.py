"""The per-feeder arithmetic of the batch, compiled: one loop over the feeders, no temporaries.

Written on numpy arrays, each of the ~400 operations of the modal solution and the steady
response makes an array temporary per chunk, and the batch spends most of its time on
memory and per-call overhead (1.1-1.4 M feeders per CPU second measured). Here the same
algebra runs feeder by feeder in one loop compiled by numba (``@njit``, cached on disk):

1. the mass matrix of eq. (12), ``M = diag(m_b, J_b, m_p) + J_p v v^T`` with
   ``v = (a, 1, -a)``, and its Cholesky factor ``M = L L^T``; the stiffness matrix with
   ``s = n_s k_s / cos^2 phi_z`` between zb and zp, ``n_m k_m,v`` on zb, ``n_m k_m,h r_m^2`` on
   theta_b; the symmetric ``A = L^-1 K L^-T``;
2. the eigen-decomposition of ``A`` by the closed-form solver of D. Eberly, *A Robust
   Eigensolver for 3x3 Symmetric Matrices* (Geometric Tools, 2014): scale by the largest
   entry; ``B = (A - q I) / p`` with ``q = tr A / 3``, ``p = sqrt(tr (A - q I)^2 / 6)``; the
   eigenvalues ``q + 2 p cos(phi + 2 pi k / 3)`` with ``cos 3 phi = det B / 2``; the vector of
   the *isolated* eigenvalue (the largest when ``det B >= 0``, else the smallest) from the
   longest cross product of two rows of ``A - lambda I``; the other two from the 2x2 problem
   in its orthogonal complement, diagonalized by a rotation (no eigenvalue enters, so a
   near-degenerate pair gets vectors as accurate as its conditioning allows); each eigenvalue
   recomputed as the Rayleigh quotient of its unit vector (second-order accurate: a
   near-degenerate pair keeps full precision where the trigonometric formula alone loses
   half the digits);
3. the mode shapes ``psi = L^-T y`` (M-orthonormal; ``theta_p`` from eq. 4) and the modal
   superposition of eq. (6), ``q = F sum_j psi_j (psi_j . Q) / D_j`` with
   ``D_j = w_j^2 - w^2 + 2 i zeta_j w_j w`` and ``Q = c (1, 0, -1)``.

The outputs (accelerations, floor forces) stay in
:class:`~feeder_model.core.outputs.OutputGeometry`, the one source of those formulas, applied
to the amplitudes on arrays.
"""

from __future__ import annotations

import math

from numba import njit

_INV_TWO_PI = 0.5 / math.pi
_THIRD, _SIXTH = 1.0 / 3.0, 1.0 / 6.0
_TWO_PI_3 = 2.0 * math.pi / 3.0
#: Rows of the input matrix of :func:`solve_feeders`.
INPUT_ROWS = ("base_mass", "base_inertia", "bowl_total_mass", "bowl_inertia",
              "constraint_coefficient", "spring_coupling", "vertical_mount",
              "torsional_mount", "excitation", "magnet_force", "damping_1", "damping_2",
              "damping_3")
#: Status of :func:`solve_feeders`: every feeder solved, a mass matrix not positive
#: definite, a natural frequency not finite and positive.
OK, NOT_POSITIVE_DEFINITE, BAD_FREQUENCY = 0, 1, 2

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_JIT)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(**_JIT)
def _matvec(a00, a01, a02, a11, a12, a22, x0, x1, x2):
    return (a00 * x0 + a01 * x1 + a02 * x2, a01 * x0 + a11 * x1 + a12 * x2,
            a02 * x0 + a12 * x1 + a22 * x2)


@njit(**_JIT)
def _rayleigh(a00, a01, a02, a11, a12, a22, x0, x1, x2):
    y0, y1, y2 = _matvec(a00, a01, a02, a11, a12, a22, x0, x1, x2)
    return x0 * y0 + x1 * y1 + x2 * y2


@njit(**_JIT)
def _isolated_vector(a00, a01, a02, a11, a12, a22, value):
    """Unit null vector of ``A - value I`` from the longest cross product of two rows."""
    r00, r11, r22 = a00 - value, a11 - value, a22 - value
    c0, c1, c2 = _cross(r00, a01, a02, a01, r11, a12)
    d = c0 * c0 + c1 * c1 + c2 * c2
    e0, e1, e2 = _cross(r00, a01, a02, a02, a12, r22)
    d02 = e0 * e0 + e1 * e1 + e2 * e2
    if d02 > d:
        c0, c1, c2, d = e0, e1, e2, d02
    e0, e1, e2 = _cross(a01, r11, a12, a02, a12, r22)
    d12 = e0 * e0 + e1 * e1 + e2 * e2
    if d12 > d:
        c0, c1, c2, d = e0, e1, e2, d12
    if d <= 0.0:   # a zero matrix (all eigenvalues equal): any unit vector, here e_x
        return 1.0, 0.0, 0.0
    inv = 1.0 / math.sqrt(d)
    return c0 * inv, c1 * inv, c2 * inv


@njit(**_JIT)
def _pair_vectors(a00, a01, a02, a11, a12, a22, w0, w1, w2):
    """The two unit eigenvectors orthogonal to the eigenvector ``w``, the one of the larger
    eigenvalue first: ``A`` on the complement (U, V) of ``w`` is the symmetric 2x2
    ``[[m00, m01], [m01, m11]]``, diagonalized by the rotation of angle
    ``0.5 atan2(2 m01, m00 - m11)``.
    """
    if abs(w0) > abs(w1):
        inv = 1.0 / math.sqrt(w0 * w0 + w2 * w2)
        u0, u1, u2 = -w2 * inv, 0.0, w0 * inv
    else:
        inv = 1.0 / math.sqrt(w1 * w1 + w2 * w2)
        u0, u1, u2 = 0.0, w2 * inv, -w1 * inv
    v0, v1, v2 = _cross(w0, w1, w2, u0, u1, u2)
    au0, au1, au2 = _matvec(a00, a01, a02, a11, a12, a22, u0, u1, u2)
    av0, av1, av2 = _matvec(a00, a01, a02, a11, a12, a22, v0, v1, v2)
    m00 = u0 * au0 + u1 * au1 + u2 * au2
    m01 = u0 * av0 + u1 * av1 + u2 * av2
    m11 = v0 * av0 + v1 * av1 + v2 * av2
    # cos and sin of the half angle of (cos 2t, sin 2t) = (x, y) / r without trigonometry,
    # each from the larger of the two half-angle formulas (Jacobi's rotation).
    x, y = m00 - m11, 2.0 * m01
    r = math.sqrt(x * x + y * y)
    if not r > 0.0:
        c, s = 1.0, 0.0
    elif x >= 0.0:
        c = math.sqrt(0.5 * (1.0 + x / r))
        s = y / (2.0 * r * c)
    else:
        s = math.copysign(math.sqrt(0.5 * (1.0 - x / r)), y)
        c = y / (2.0 * r * s)
    return (c * u0 + s * v0, c * u1 + s * v1, c * u2 + s * v2,
            c * v0 - s * u0, c * v1 - s * u1, c * v2 - s * u2)


@njit(**_JIT)
def symmetric_eigen3(a00, a01, a02, a11, a12, a22):
    """Eigen-decomposition of one symmetric 3x3 matrix given by its upper triangle.

    Returns
    -------
    tuple
        ``(values, first, second, third)``: the eigenvalues ascending (a 3-tuple), then the
        unit eigenvector of each (3-tuples).
    """
    scale = max(abs(a00), abs(a01), abs(a02), abs(a11), abs(a12), abs(a22))
    if not scale > 0.0:
        scale = 1.0
    inv = 1.0 / scale
    a00, a01, a02, a11, a12, a22 = a00 * inv, a01 * inv, a02 * inv, a11 * inv, a12 * inv, \
        a22 * inv
    q = (a00 + a11 + a22) * _THIRD
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = math.sqrt((b00 * b00 + b11 * b11 + b22 * b22
                   + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) * _SIXTH)
    p_safe = p if p > 0.0 else 1.0
    det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
           + a02 * (a01 * a12 - b11 * a02))
    half_det = min(max(det / (2.0 * p_safe * p_safe * p_safe), -1.0), 1.0)
    angle = math.acos(half_det) * _THIRD
    top = half_det >= 0.0
    # The isolated eigenvalue: the largest when det B >= 0 (the other two then lie closer
    # together), else the smallest.
    isolated = q + p * (2.0 * math.cos(angle) if top else 2.0 * math.cos(angle + _TWO_PI_3))
    iso = _isolated_vector(a00, a01, a02, a11, a12, a22, isolated)
    u0, u1, u2, l0, l1, l2 = _pair_vectors(a00, a01, a02, a11, a12, a22, iso[0], iso[1],
                                           iso[2])
    # The rotation gives the pair in descending order, and the isolated eigenvalue is the
    # top or the bottom one: the order is known without a sort.
    if top:
        first, second, third = (l0, l1, l2), (u0, u1, u2), iso
    else:
        first, second, third = iso, (l0, l1, l2), (u0, u1, u2)
    values = (scale * _rayleigh(a00, a01, a02, a11, a12, a22, first[0], first[1], first[2]),
              scale * _rayleigh(a00, a01, a02, a11, a12, a22, second[0], second[1], second[2]),
              scale * _rayleigh(a00, a01, a02, a11, a12, a22, third[0], third[1], third[2]))
    return values, first, second, third


@njit(**_JIT)
def solve_feeders(inputs, start, omega, natural, response, amplitude, shapes, with_response,
                  with_shapes):
    """Natural frequencies, steady response and mode shapes of the feeders of ``inputs``.

    Parameters
    ----------
    inputs : ndarray, shape (13, m)
        Rows :data:`INPUT_ROWS`: base mass (kg), base inertia (kg m^2), bowl plus parts mass
        (kg), bowl inertia (kg m^2), ``a`` of eq. (4) (rad/m), ``s`` (N/m), ``n_m k_m,v``
        (N/m), ``n_m k_m,h r_m^2`` (N m/rad), the magnet force's generalized direction
        ``c`` (``Q = c (1, 0, -1)``, per newton of one magnet's force), one magnet's force (N),
        the damping ratios of modes 1-3.
    start : int
        Index of the first of these m feeders in the output arrays.
    omega : float
        Drive angular frequency (rad/s).
    natural : ndarray, shape (N, 3)
        Out: modes 1-3, ascending (Hz).
    response : ndarray, complex, shape (4, N)
        Out (with ``with_response``): complex amplitudes of ``(zb, theta_b, zp, theta_p)``
        (m, rad).
    amplitude : ndarray, shape (4, N)
        Out (with ``with_response``): their moduli (m, rad).
    shapes : ndarray, shape (N, 4, 3)
        Out (with ``with_shapes``): M-orthonormal mode shapes.

    Returns
    -------
    int
        :data:`OK`, or the first failure (:data:`NOT_POSITIVE_DEFINITE`,
        :data:`BAD_FREQUENCY`); the feeders after a failure are not solved.
    """
    w2 = omega * omega
    for i in range(inputs.shape[1]):
        k = start + i
        mb, jb, mp, jp = inputs[0, i], inputs[1, i], inputs[2, i], inputs[3, i]
        a, s, kv, kt = inputs[4, i], inputs[5, i], inputs[6, i], inputs[7, i]
        jp_a = jp * a
        jp_a2 = jp_a * a
        # Cholesky M = L L^T and the inverse of the lower triangle L, (i00, 0, 0),
        # (i10, i11, 0), (i20, i21, i22).
        l00 = math.sqrt(mb + jp_a2)
        i00 = 1.0 / l00
        l10 = jp_a * i00
        l20 = -jp_a2 * i00
        d11 = jb + jp - l10 * l10
        if not d11 > 0.0:
            return NOT_POSITIVE_DEFINITE
        l11 = math.sqrt(d11)
        i11 = 1.0 / l11
        l21 = (-jp_a - l20 * l10) * i11
        d22 = mp + jp_a2 - l20 * l20 - l21 * l21
        if not (d22 > 0.0 and d22 < math.inf):
            return NOT_POSITIVE_DEFINITE
        i22 = 1.0 / math.sqrt(d22)
        i10 = -l10 * i00 * i11
        i21 = -l21 * i11 * i22
        i20 = (l10 * l21 - l11 * l20) * i00 * i11 * i22
        # A = Li K Li^T with K = [[s + kv, 0, -s], [0, kt, 0], [-s, 0, s]]: b_r = K (row r).
        k00 = s + kv
        b00, b02 = i00 * k00, -i00 * s
        b10, b11, b12 = i10 * k00, i11 * kt, -i10 * s
        b20, b21, b22 = i20 * k00 - i22 * s, i21 * kt, i22 * s - i20 * s
        values, y0, y1, y2 = symmetric_eigen3(
            b00 * i00, b00 * i10, b00 * i20 + b02 * i22,
            b10 * i10 + b11 * i11, b10 * i20 + b11 * i21 + b12 * i22,
            b20 * i20 + b21 * i21 + b22 * i22)
        for j in range(3):
            if not (values[j] > 0.0 and values[j] < math.inf):
                return BAD_FREQUENCY
        omega_n = (math.sqrt(values[0]), math.sqrt(values[1]), math.sqrt(values[2]))
        natural[k, 0] = omega_n[0] * _INV_TWO_PI
        natural[k, 1] = omega_n[1] * _INV_TWO_PI
        natural[k, 2] = omega_n[2] * _INV_TWO_PI
        if not (with_response or with_shapes):
            continue
        q_scale, force = inputs[8, i], inputs[9, i]
        q0 = q1 = q2 = q3 = 0.0
        p0 = p1 = p2 = p3 = 0.0
        for j in range(3):
            yj = y0 if j == 0 else (y1 if j == 1 else y2)
            # psi = L^-T y (M-orthonormal), theta_p from eq. (4).
            zb = i00 * yj[0] + i10 * yj[1] + i20 * yj[2]
            tb = i11 * yj[1] + i21 * yj[2]
            zp = i22 * yj[2]
            tp = a * (zb - zp) + tb
            if with_shapes:
                shapes[k, 0, j], shapes[k, 1, j], shapes[k, 2, j], shapes[k, 3, j] = \
                    zb, tb, zp, tp
            # With M_j = 1 the gain psi_j (psi_j . Q) / D_j; 1 / D_j = (re - i im) / |D_j|^2.
            re = values[j] - w2
            im = 2.0 * inputs[10 + j, i] * omega_n[j] * omega
            norm = force * q_scale * (zb - zp) / (re * re + im * im)
            inv_re, inv_im = re * norm, -im * norm
            q0 += zb * inv_re
            q1 += tb * inv_re
            q2 += zp * inv_re
            q3 += tp * inv_re
            p0 += zb * inv_im
            p1 += tb * inv_im
            p2 += zp * inv_im
            p3 += tp * inv_im
        if with_response:
            response[0, k], response[1, k] = complex(q0, p0), complex(q1, p1)
            response[2, k], response[3, k] = complex(q2, p2), complex(q3, p3)
            amplitude[0, k] = math.sqrt(q0 * q0 + p0 * p0)
            amplitude[1, k] = math.sqrt(q1 * q1 + p1 * p1)
            amplitude[2, k] = math.sqrt(q2 * q2 + p2 * p2)
            amplitude[3, k] = math.sqrt(q3 * q3 + p3 * p3)
    return OK


def compile_kernel() -> None:
    """Compile :func:`solve_feeders` (and write numba's on-disk cache) by solving one
    feeder: about 8 CPU seconds the first time after a change of this file, a fraction of a
    second to load the cache afterwards. ``scripts/setup_venv.sh`` runs it after an install,
    so that no study (or test with a time limit) pays the compilation."""
    import numpy as np
    solve_feeders(np.ones((len(INPUT_ROWS), 1)), 0, 1.0, np.empty((1, 3)),
                  np.empty((4, 1), dtype=complex), np.empty((4, 1)), np.empty((1, 4, 3)), True,
                  True)
