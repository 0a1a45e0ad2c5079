"""The flexible bowl coupled to the 3-DOF feeder: coupled M, K, Q, modes and their kinds.

The bowl arrives reduced (Craig-Bampton at the hub, :mod:`feeder_model.bowl`): coordinates
``x = (z_hub, theta_hub, q_1 .. q_m)``, the hub's rigid axial translation and twist followed
by the fixed-interface (hub clamped) modal coordinates, with its mass matrix ``M_b`` (whose
``[0:2, 0:2]`` block is the bowl's rigid ``diag(m_bowl, J_bowl)``) and its stiffness ``K_b``
(zero on the hub's rows and columns). The hub is bolted to the bowl support, so

    z_hub = zp,    theta_hub = theta_p = theta_b + a (zb - zp)           (eq. 4)

i.e. ``x = T r`` for the coupled coordinates ``r = (zb, theta_b, zp, q_1 .. q_m)``. The
3-DOF model's matrices (eqs. 12, 18) stay the rigid part, with the bowl's own mass and polar
inertia taken out of ``m_p`` and ``J_p`` (which keep meaning the whole upper body):

    M = M_12(m_p - m_bowl, J_p - J_bowl) (+) 0  +  T^T M_b T
    K = K_12 (+) 0                             +  T^T K_b T
    Q = (Q_18, 0, .., 0)

In the rigid limit (``K_b`` -> infinity, ``q`` -> 0) ``T^T M_b T`` restores exactly the bowl's
``m_bowl`` on ``zp`` and ``J_bowl`` on ``theta_p``, so the coupled model becomes eq. (12)
again. The parts load stays on the rigid support (``parts_mass`` on ``zp``, its inertia in
``bowl_inertia``): the bowl's modes are those of the empty bowl with its track.

The rim's outputs add the truncated fixed-interface modes' share (:class:`RimRecovery`, the
mode-acceleration method): the hub's load ``a = M^-1 (Q F - K r)`` restricted to the hub,
which is its acceleration plus the modal damping's share, per coupled mode
``a = sum_j g_j (1 - omega_j^2 / D_j)`` (``g_j`` the hub's rows of ``modal_gain``), drives the
modes the reduction left out, statically (their residual flexibility) or, for the next few,
with their own dynamics, one way.

Modes are classified by where their strain energy is: ``K`` is block-diagonal (leaf springs
and mounts on ``(zb, theta_b, zp)``, the bowl on ``q``), so the share
``q^T K_qq q / psi^T K psi`` is unambiguous; the three modes with the smallest share are the
"feeder" modes (they take ``modal_damping`` in ascending order), the others "bowl" modes
(``bowl_damping``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.matrices import (constraint_coefficient, excitation_per_newton,
                                        stiffness_matrix)
from feeder_model.core.parameters import FeederParameters

#: Modes of the 3-DOF feeder in the coupled model ("feeder" kind).
FEEDER_MODES = 3
#: The reduced model is trusted up to its highest kept fixed-interface mode over this factor.
#: Measured (``scripts/bowl_validity.py``, docs/bowl.md "validity limit"): the presets' rim
#: response per newton first departs by 1 % from the unreduced FE bowl on the feeder at
#: 1955 Hz (BFV, highest kept mode 5994 Hz: a ratio of 3.07) and 1411 Hz (BFT, 4998 Hz: 3.54),
#: while the default mesh keeps the clamped n = 0 frequencies within 1 % of a finer mesh up to
#: ~8 kHz (the reduction, not the mesh, binds). 4 puts the limit below both departures
#: (BFV 1498 Hz, BFT 1249 Hz). The textbook 1.5 (keep modes to 1.5 x the band) gave 3-4 kHz,
#: where the reduced rim response is already 5-20 % off.
REDUCTION_MARGIN = 4.0


def _readonly(array) -> np.ndarray:
    array = np.array(array)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class RimRecovery:
    """The truncated fixed-interface modes' share of the rim's displacement (mode acceleration).

    The rim's complex displacement per newton at a drive ``omega`` is

        u = rim_gain @ (1/D) + S(omega) a,    a = load_direct + load_gain @ (1/D),
        S(omega) = static + sum_e modal_e / (omega_e^2 - omega^2 + 2 i zeta omega_e omega)

    (``a`` the hub's load per newton, rows axial m/s^2 and angular rad/s^2;
    :meth:`ReducedBowl.recovery <feeder_model.bowl.ReducedBowl.recovery>` for
    ``static`` and ``modal``).

    Attributes
    ----------
    load_gain : ndarray
        (2, modes): ``-omega_j^2 g_j``, the hub's rows of ``modal_gain`` times ``-omega_j^2``.
    load_direct : ndarray
        (2,): ``sum_j g_j``, the hub's acceleration per newton that the force gives at once
        (``M^-1 Q`` on the hub).
    static : ndarray
        (3, 2): rim (vertical, tangential, radial; m) per unit hub load, the residual
        flexibility.
    modal : ndarray
        (3, 2, e): the recovery modes' shares (m rad^2/s^2 per unit load).
    omega : ndarray
        (e,): the recovery modes' angular frequencies (rad/s).
    damping : float
        Their modal damping ratio (the bowl's).
    """

    load_gain: np.ndarray
    load_direct: np.ndarray
    static: np.ndarray
    modal: np.ndarray
    omega: np.ndarray
    damping: float

    def shares(self, omega) -> np.ndarray:
        """``S(omega)``, complex, (3, 2, n) for the n drives ``omega`` (rad/s)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        we = self.omega[:, None]
        inverse = 1.0 / (we ** 2 - omega ** 2 + 2j * self.damping * we * omega)
        return self.static[:, :, None] + self.modal @ inverse

    def correction(self, load, omega) -> np.ndarray:
        """The rim's added displacement (3, n), complex, for the hub loads ``load`` (2, n)
        at the drives ``omega`` (n,) (rad/s)."""
        return np.einsum("kcn,cn->kn", self.shares(omega), load)


def rim_recovery(bowl, modal_gain: np.ndarray, hub_rows: np.ndarray, omega_n: np.ndarray):
    """The :class:`RimRecovery` of a reduced ``bowl`` (None for a bowl without recovery data:
    the full model, or a hand-made bowl object).

    Parameters
    ----------
    bowl : object
        The reduced bowl; its ``recovery("rim")`` and ``recovery_frequencies_hz`` if any.
    modal_gain : ndarray
        (rows, modes) per-mode gains; ``hub_rows`` of them are the hub's (zp, theta_p).
    hub_rows : ndarray
        The two row indices of ``zp`` and ``theta_p`` in ``modal_gain``.
    omega_n : ndarray
        The coupled modes' angular frequencies (rad/s).
    """
    recover = getattr(bowl, "recovery", None)
    if not callable(recover) or getattr(bowl, "recovery_frequencies_hz", None) is None:
        return None
    static, modal = (np.asarray(x, dtype=float) for x in recover("rim"))
    hub = np.asarray(modal_gain, dtype=float)[list(hub_rows)]
    return RimRecovery(
        load_gain=_readonly(-(np.asarray(omega_n) ** 2) * hub), load_direct=_readonly(hub.sum(1)),
        static=_readonly(static), modal=_readonly(modal),
        omega=_readonly(2.0 * math.pi * np.asarray(bowl.recovery_frequencies_hz, dtype=float)),
        damping=float(bowl.damping_ratio))


@dataclass(frozen=True, eq=False)
class FlexibleParts:
    """What the flexible bowl adds to a :class:`~feeder_model.core.modal.ModalBasis`.

    Attributes
    ----------
    shapes : ndarray
        The modes (columns) in the coupled coordinates ``(zb, theta_b, zp, q_1 .. q_m)``, same scale as
        the basis' ``mode_shapes`` (whose rows are ``observation @ shapes``).
    observation : ndarray
        ``(zb, theta_b, zp, theta_p)`` per unit coupled coordinate (eq. 4 for ``theta_p``),
        four rows.
    rim_observation, track_observation : ndarray
        Absolute (vertical, tangential, radial) displacement of the rim's point and of the
        track's point (m) per unit coupled coordinate, three rows.
    rim_gain, track_gain : ndarray
        Their displacement per newton of magnet force and unit ``1/D_j`` (as ``modal_gain``).
    kinds : tuple of str
        ``"feeder"`` or ``"bowl"`` per mode.
    bowl_strain_share : ndarray
        Share of each mode's strain energy in the bowl.
    support_mass_kg, support_inertia_kg_m2 : float
        What stays rigid: ``m_p + parts - m_bowl`` and ``J_p - J_bowl``.
    bowl : object
        The reduced bowl (``feeder_model.bowl.ReducedBowl``).
    validity_limit_hz : float
        Highest drive the reduced model is trusted at (Hz): the highest kept fixed-interface
        mode over :data:`REDUCTION_MARGIN`.
    rim_recovery : RimRecovery or None
        The truncated modes' share of the rim's outputs (added to ``rim_gain``'s in every
        frequency-domain output); None without recovery data (the unreduced bowl).
    """

    shapes: np.ndarray
    observation: np.ndarray
    rim_observation: np.ndarray
    track_observation: np.ndarray
    rim_gain: np.ndarray
    track_gain: np.ndarray
    kinds: tuple
    bowl_strain_share: np.ndarray
    support_mass_kg: float
    support_inertia_kg_m2: float
    bowl: Any
    validity_limit_hz: float
    rim_recovery: Any = None


def hub_map(a: float, modes: int) -> np.ndarray:
    """``T``, shape (2 + m, 3 + m): the bowl's ``(z_hub, theta_hub, q)`` from the coupled
    ``(zb, theta_b, zp, q)`` (the hub moves with ``zp`` and ``theta_p`` of eq. 4)."""
    t = np.zeros((2 + modes, 3 + modes))
    t[0, 2] = 1.0
    t[1, :3] = (a, 1.0, -a)
    t[2:, 3:] = np.eye(modes)
    return t


def support_observation(a: float, modes: int) -> np.ndarray:
    """(4, 3 + m): ``(zb, theta_b, zp, theta_p)`` of the coupled coordinates."""
    o = np.zeros((4, 3 + modes))
    o[:3, :3] = np.eye(3)
    o[3, :3] = (a, 1.0, -a)
    return o


def coupled_matrices(params: FeederParameters, bowl) -> tuple:
    """``(M, K, Q, T)`` of the feeder with the reduced ``bowl`` (module docstring).

    Raises
    ------
    FeederConfigError
        If the bowl (as reduced) is heavier than ``bowl_mass`` or has more polar inertia than
        ``bowl_inertia``.
    """
    mb_bowl = np.asarray(bowl.mass, dtype=float)
    kb_bowl = np.asarray(bowl.stiffness, dtype=float)
    modes = mb_bowl.shape[0] - 2
    support_mass = params.bowl_mass - float(bowl.mass_kg)
    support_inertia = params.bowl_inertia - float(bowl.polar_inertia_kg_m2)
    if support_mass <= 0.0:
        raise FeederConfigError(
            f"bowl_mass={params.bowl_mass!r}: must be > the bowl's own mass "
            f"({float(bowl.mass_kg):.4g} kg, its finite-element model): bowl_mass is the whole "
            "upper body, the bowl included")
    if support_inertia <= 0.0:
        raise FeederConfigError(
            f"bowl_inertia={params.bowl_inertia!r}: must be > the bowl's own polar inertia "
            f"({float(bowl.polar_inertia_kg_m2):.4g} kg m^2, its finite-element model)")
    a = constraint_coefficient(params)
    v = np.array([a, 1.0, -a])
    rigid_mass = np.diag([params.base_mass, params.base_inertia,
                          support_mass + params.parts_mass])
    rigid_mass = rigid_mass + support_inertia * np.outer(v, v)
    t = hub_map(a, modes)
    mass = t.T @ mb_bowl @ t
    mass[:3, :3] += rigid_mass
    stiffness = t.T @ kb_bowl @ t
    stiffness[:3, :3] += stiffness_matrix(params)
    excitation = np.zeros(3 + modes)
    excitation[:3] = excitation_per_newton(params)
    return 0.5 * (mass + mass.T), 0.5 * (stiffness + stiffness.T), excitation, t


def classify(shapes: np.ndarray, stiffness: np.ndarray) -> tuple:
    """``(kinds, share)``: the bowl's share of each mode's strain energy and the kinds (the
    :data:`FEEDER_MODES` smallest shares are ``"feeder"``)."""
    bowl_part = shapes.copy()
    bowl_part[:3] = 0.0
    total = np.einsum("kj,kl,lj->j", shapes, stiffness, shapes)
    share = np.einsum("kj,kl,lj->j", bowl_part, stiffness, bowl_part) / total
    feeder = set(np.argsort(share, kind="stable")[:FEEDER_MODES].tolist())
    kinds = tuple("feeder" if j in feeder else "bowl" for j in range(shapes.shape[1]))
    return kinds, share


def modal_damping_of(kinds: tuple, params: FeederParameters) -> np.ndarray:
    """``modal_damping`` for the feeder modes in ascending order, ``bowl_damping`` else."""
    feeder = iter(params.modal_damping)
    return np.array([next(feeder) if kind == "feeder" else params.bowl_damping_ratio
                     for kind in kinds])


def solve_coupled(mass: np.ndarray, stiffness: np.ndarray) -> tuple:
    """``(omega_n, shapes)`` of ``K psi = omega^2 M psi``, ascending; FeederConfigError if the
    problem has a non-positive or non-finite eigenvalue."""
    try:
        eigenvalues, vectors = scipy.linalg.eigh(stiffness, mass)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise FeederConfigError(f"the coupled eigenproblem K psi = w^2 M psi failed: {exc}") \
            from None
    if not (np.all(np.isfinite(eigenvalues)) and np.all(eigenvalues > 0)):
        raise FeederConfigError(
            "the feeder with its flexible bowl gives a non-positive or non-finite natural "
            f"frequency (omega^2 = {eigenvalues.tolist()} rad^2/s^2): bowl_youngs_modulus and "
            "the feeder's stiffnesses are too far apart")
    return np.sqrt(eigenvalues), vectors


def validity_limit(bowl) -> float:
    """The reduced model's own validity limit (Hz), see :data:`REDUCTION_MARGIN`."""
    kept = np.asarray(bowl.frequencies_hz, dtype=float)
    return float(kept.max()) / REDUCTION_MARGIN if kept.size else math.inf


@dataclass(frozen=True)
class ModeEntry:
    """One mode of :meth:`FeederModel.bowl_modes <feeder_model.model.FeederModel.bowl_modes>`.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency (Hz).
    harmonic : int
        Circumferential wave number n of the bowl's deformation (0 for the feeder modes).
    multiplicity : int
        2 for n >= 1 (a pair of orthogonal modes, listed once), 1 for n = 0.
    kind : str
        ``"feeder"`` for the three rigid-body-like modes of the 3-DOF feeder, ``"bowl"``
        for the others.
    family : str
        ``"bending"`` or ``"torsion"`` for a bowl mode of n = 0 (from the FE bowl), ``""``
        for a feeder mode.
    """

    frequency_hz: float
    harmonic: int
    multiplicity: int
    kind: str
    family: str = ""

    def to_dict(self) -> dict:
        """``{frequency_hz, harmonic, multiplicity, kind}`` (the JSON of ``feeder-model
        bowl``)."""
        return {"frequency_hz": self.frequency_hz, "harmonic": self.harmonic,
                "multiplicity": self.multiplicity, "kind": self.kind}
