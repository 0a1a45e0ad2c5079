"""The paper's system matrices: mass and stiffness (eq. 12) and generalized excitation (eq. 18).

Generalized coordinates ``q = (zb, theta_b, zp)``: vertical displacement of the base (m), twist
of the base (rad), vertical displacement of the bowl (m). The bowl twist is dependent (eq. 4)::

    theta_p = theta_b + a (zb - zp),   a = tan(phi_z) / (r_p cos(phi_tp))

Coordinate indices are :data:`ZB`, :data:`THETA_B`, :data:`ZP`; :data:`THETA_P` indexes the
dependent twist in the 4-vector ``(zb, theta_b, zp, theta_p)``.
"""

from __future__ import annotations

import math

import numpy as np

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import FeederParameters

#: Row indices of the coordinates zb (m), theta_b (rad), zp (m), theta_p (rad).
ZB, THETA_B, ZP, THETA_P = 0, 1, 2, 3
COORDINATES = ("zb", "theta_b", "zp", "theta_p")
COORDINATE_UNITS = ("m", "rad", "m", "rad")


def constraint_coefficient(params: FeederParameters) -> float:
    """Coefficient ``a`` of the leaf-spring constraint (eq. 4), rad/m.

    ``theta_p - theta_b = a (zb - zp)`` with ``a = tan(phi_z) / (r_p cos(phi_tp))``; negative for
    an obtuse spring angle.
    """
    phi_z = math.radians(params.spring_angle_deg)
    phi_tp = math.radians(params.spring_twist_deg)
    return math.tan(phi_z) / (params.spring_radius * math.cos(phi_tp))


def dependent_twist_map(a: float) -> np.ndarray:
    """The 4x3 matrix that maps ``(zb, theta_b, zp)`` to ``(zb, theta_b, zp, theta_p)`` (eq. 4)."""
    return np.array([[1.0, 0.0, 0.0],
                     [0.0, 1.0, 0.0],
                     [0.0, 0.0, 1.0],
                     [a, 1.0, -a]])


def mass_matrix(params: FeederParameters) -> np.ndarray:
    """Mass matrix M of eq. (12), kg / kg m / kg m^2 entries, for ``q = (zb, theta_b, zp)``.

    From the kinetic energy with the bowl twist of eq. (4): ``M = diag(mb, Jb, mp) + Jp v v^T``
    with ``v = (a, 1, -a)``; ``mp`` includes the parts load.
    """
    a = constraint_coefficient(params)
    v = np.array([a, 1.0, -a])
    mass = np.diag([params.base_mass, params.base_inertia, params.bowl_total_mass])
    mass = mass + params.bowl_inertia * np.outer(v, v)
    _require_positive_definite(mass)
    return mass


def stiffness_matrix(params: FeederParameters) -> np.ndarray:
    """Stiffness matrix K of eq. (12), N/m, N (m/rad) and N m/rad entries.

    Leaf springs ``s = n_s k_s / cos^2(phi_z)`` between zb and zp; mounts ``n_m k_m,v`` on zb and
    ``n_m k_m,h r_m^2`` on theta_b.
    """
    cos_z = math.cos(math.radians(params.spring_angle_deg))
    s = params.spring_count * params.spring_stiffness / cos_z ** 2
    kv = params.mount_count * params.mount_stiffness_vertical
    kt = params.mount_count * params.mount_stiffness_horizontal * params.mount_radius ** 2
    return np.array([[s + kv, 0.0, -s],
                     [0.0, kt, 0.0],
                     [-s, 0.0, s]])


def excitation_per_newton(params: FeederParameters) -> np.ndarray:
    """Generalized excitation Q of eq. (18) per newton of one magnet's force amplitude.

    Tangential magnets: torque ``n_e F_e r_e`` between bowl and base, doing virtual work on
    ``theta_p - theta_b = a (zb - zp)``, so ``Q = n_e r_e a (1, 0, -1)`` (N/N, m) per newton.
    Vertical magnets: attraction between base and bowl, ``Q = n_e (1, 0, -1)``.
    """
    direction = np.array([1.0, 0.0, -1.0])
    if params.architecture == "tangential":
        return params.magnet_count * params.magnet_radius * constraint_coefficient(params) * direction
    return params.magnet_count * direction


def _require_positive_definite(mass: np.ndarray) -> None:
    if not np.all(np.isfinite(mass)):
        raise FeederConfigError(
            "bowl_inertia, spring_angle_deg, spring_radius: the mass matrix overflows")
    try:
        np.linalg.cholesky(mass)
    except np.linalg.LinAlgError:
        raise FeederConfigError(
            "base_mass, base_inertia, bowl_mass, bowl_inertia: the mass matrix is not "
            "positive definite") from None
