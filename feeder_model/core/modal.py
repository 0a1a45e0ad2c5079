"""Modal basis of a feeder: natural frequencies, mode shapes and modal masses (eqs. 5-6).

Computed once per parameter set by solving the generalized symmetric eigenproblem
``K psi = omega^2 M psi`` and reused by every prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.linalg

from feeder_model.core.coupling import (FlexibleParts, classify, coupled_matrices,
                                        modal_damping_of, rim_recovery, solve_coupled,
                                        support_observation, validity_limit)
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.matrices import (ZB, constraint_coefficient, dependent_twist_map,
                                        excitation_per_newton, mass_matrix, stiffness_matrix)
from feeder_model.core.parameters import FeederParameters


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Modal data of one feeder, modes in ascending frequency.

    Attributes
    ----------
    natural_frequencies_hz : ndarray, shape (3,)
        Undamped natural frequencies f_n (Hz).
    omega_n : ndarray, shape (3,)
        Undamped natural angular frequencies (rad/s).
    damping : ndarray, shape (3,)
        Modal damping ratios zeta_j.
    mode_shapes : ndarray, shape (4, 3)
        Mode j in column j, rows ``(zb, theta_b, zp, theta_p)`` in m, rad, m, rad, normalized to
        ``zb = 1`` (paper Table 5); ``theta_p`` from eq. (4).
    modal_masses : ndarray, shape (3,)
        ``M_j = psi_j^T M psi_j`` for the zb-normalized shapes (kg).
    constraint : float
        ``a`` of eq. (4), rad/m.
    modal_gain : ndarray, shape (4, 3)
        ``psi_j (psi_j^T Q) / M_j`` per newton of magnet force: the response is
        ``q = F * modal_gain @ (1 / D(omega))`` with ``D_j = omega_j^2 - omega^2 + 2 i zeta_j
        omega_j omega``.
    mass, stiffness : ndarray, shape (3, 3)
        The matrices of eq. (12).
    excitation : ndarray, shape (3,)
        Q of eq. (18) per newton of one magnet's force amplitude.
    flexible : FlexibleParts or None
        With a flexible bowl (:func:`compute_coupled_basis`): its coordinates, outputs and
        kinds. The arrays above then have ``N = 3 + m`` modes; ``mass``, ``stiffness`` and
        ``excitation`` are the coupled ones (``3 + m`` coordinates); ``mode_shapes`` and
        ``modal_gain`` keep their four rows, the rigid support's ``(zb, theta_b, zp,
        theta_p)``.
    """

    natural_frequencies_hz: np.ndarray
    omega_n: np.ndarray
    damping: np.ndarray
    mode_shapes: np.ndarray
    modal_masses: np.ndarray
    constraint: float
    modal_gain: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    excitation: np.ndarray
    flexible: Optional[FlexibleParts] = None

    @property
    def coordinate_shapes(self) -> np.ndarray:
        """The modes in the model's own coordinates: ``(zb, theta_b, zp)`` rigid (3, 3), the
        coupled ``(zb, theta_b, zp, q_1 .. q_m)`` with a flexible bowl (3 + m, N)."""
        return self.mode_shapes[:3] if self.flexible is None else self.flexible.shapes

    @property
    def observation(self) -> np.ndarray:
        """``(zb, theta_b, zp, theta_p)`` per unit coordinate: eq. (4)'s (4, 3) map rigid,
        (4, 3 + m) with a flexible bowl."""
        if self.flexible is None:
            return dependent_twist_map(self.constraint)
        return self.flexible.observation

    def modal_denominators(self, omega):
        """``D_j(omega)``, complex, shape ``omega.shape + (3,)`` (rad^2/s^2)."""
        omega = np.asarray(omega, dtype=float)[..., None]
        wn = self.omega_n
        return wn ** 2 - omega ** 2 + 2j * self.damping * wn * omega

    def receptance(self, omega):
        """Receptance matrix H(omega) of eq. (6), shape ``omega.shape + (3, 3)``.

        Entry ``[k, l]`` is the displacement of coordinate k per unit generalized force on
        coordinate l (m/N, rad/N, m/(N m), ...).
        """
        psi = self.mode_shapes[:3]
        weights = 1.0 / (self.modal_masses * self.modal_denominators(omega))
        return np.einsum("kj,...j,lj->...kl", psi, weights, psi)


def compute_modal_basis(params: FeederParameters) -> ModalBasis:
    """Solve the eigenproblem of eq. (12) for ``params`` and build the :class:`ModalBasis`.

    Raises
    ------
    FeederConfigError
        If the matrices give no three distinct, finite, positive natural frequencies (a
        combination of parameters so extreme that the eigenproblem is ill-posed).
    """
    mass = mass_matrix(params)
    stiffness = stiffness_matrix(params)
    try:
        eigenvalues, vectors = scipy.linalg.eigh(stiffness, mass)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise FeederConfigError(f"the eigenproblem K psi = w^2 M psi failed: {exc}") from None
    if not (np.all(np.isfinite(eigenvalues)) and np.all(eigenvalues > 0)
            and np.all(np.isfinite(vectors))):
        raise FeederConfigError(
            "the parameters give a non-positive or non-finite natural frequency "
            f"(omega^2 = {eigenvalues.tolist()} rad^2/s^2): the stiffness and mass scales "
            "are too far apart")
    a = constraint_coefficient(params)
    shapes3 = vectors / _normalizer(vectors)
    modal_masses = np.einsum("kj,kl,lj->j", shapes3, mass, shapes3)
    q_unit = excitation_per_newton(params)
    shapes4 = dependent_twist_map(a) @ shapes3
    modal_gain = shapes4 * ((shapes3.T @ q_unit) / modal_masses)
    omega_n = np.sqrt(eigenvalues)
    return ModalBasis(
        natural_frequencies_hz=_readonly(omega_n / (2.0 * math.pi)),
        omega_n=_readonly(omega_n),
        damping=_readonly(params.modal_damping),
        mode_shapes=_readonly(shapes4),
        modal_masses=_readonly(modal_masses),
        constraint=a,
        modal_gain=_readonly(modal_gain),
        mass=_readonly(mass),
        stiffness=_readonly(stiffness),
        excitation=_readonly(q_unit),
    )


def _normalizer(vectors: np.ndarray) -> np.ndarray:
    """Per-mode scale so that zb = 1 (paper Table 5).

    A mode whose zb is negligible (< 1e-9 of its largest entry, e.g. a pure base twist) is
    scaled to make its largest entry 1 instead, since zb = 1 cannot be reached.
    """
    scale = vectors[ZB].copy()
    largest = np.abs(vectors).max(axis=0)
    weak = np.abs(scale) < 1e-9 * largest
    idx = np.abs(vectors).argmax(axis=0)
    scale[weak] = vectors[idx[weak], np.flatnonzero(weak)]
    return scale


def compute_coupled_basis(params: FeederParameters, bowl) -> ModalBasis:
    """The modal basis of the feeder with its reduced flexible ``bowl``
    (:mod:`feeder_model.core.coupling`): ``3 + m`` modes, the support's four coordinates in
    ``mode_shapes`` and ``modal_gain``, the rim and the track in ``flexible``.

    Parameters
    ----------
    params : FeederParameters
        With the bowl's group (``params.has_bowl``).
    bowl : ReducedBowl
        :func:`feeder_model.bowl.reduced_bowl` (or :func:`~feeder_model.bowl.full_bowl`)
        of ``params``' bowl, or any object with its fields.

    Raises
    ------
    FeederConfigError
        A bowl heavier than ``bowl_mass`` (or with more inertia than ``bowl_inertia``), or an
        ill-posed eigenproblem.
    """
    mass, stiffness, q_unit, hub = coupled_matrices(params, bowl)
    omega_n, vectors = solve_coupled(mass, stiffness)
    modes = mass.shape[0] - 3
    a = constraint_coefficient(params)
    shapes = vectors / _normalizer(vectors)
    modal_masses = np.einsum("kj,kl,lj->j", shapes, mass, shapes)
    kinds, share = classify(shapes, stiffness)
    participation = (shapes.T @ q_unit) / modal_masses
    observation = support_observation(a, modes)
    rim = np.asarray(bowl.displacement("rim"), dtype=float) @ hub
    track = np.asarray(bowl.displacement(params.track_height_m), dtype=float) @ hub
    shapes4 = observation @ shapes
    modal_gain = shapes4 * participation
    flexible = FlexibleParts(
        shapes=_readonly(shapes), observation=_readonly(observation),
        rim_observation=_readonly(rim), track_observation=_readonly(track),
        rim_gain=_readonly((rim @ shapes) * participation),
        track_gain=_readonly((track @ shapes) * participation),
        kinds=kinds, bowl_strain_share=_readonly(share),
        support_mass_kg=params.bowl_total_mass - float(bowl.mass_kg),
        support_inertia_kg_m2=params.bowl_inertia - float(bowl.polar_inertia_kg_m2),
        bowl=bowl, validity_limit_hz=validity_limit(bowl),
        rim_recovery=rim_recovery(bowl, modal_gain, (2, 3), omega_n))
    return ModalBasis(
        natural_frequencies_hz=_readonly(omega_n / (2.0 * math.pi)),
        omega_n=_readonly(omega_n),
        damping=_readonly(modal_damping_of(kinds, params)),
        mode_shapes=_readonly(shapes4),
        modal_masses=_readonly(modal_masses),
        constraint=a,
        modal_gain=_readonly(modal_gain),
        mass=_readonly(mass),
        stiffness=_readonly(stiffness),
        excitation=_readonly(q_unit),
        flexible=flexible,
    )
