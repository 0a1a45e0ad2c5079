"""The feeder model: parameters -> modal basis (once) -> steady-state predictions.

>>> import feeder_model
>>> model = feeder_model.load("bfv")
>>> [round(f, 1) for f in model.natural_frequencies]
[8.0, 14.1, 52.0]
>>> p = model.predict(49.0)
>>> round(p.floor_forces["vertical"], 1)     # zero-to-peak, N
65.4
"""

from __future__ import annotations

import math
from typing import Mapping, Optional

import numpy as np

from .config_files import PathLike, load_parameters
from .drive import check_frequencies, check_frequency, check_magnet_force
from .modal import ModalBasis, compute_modal_basis
from .outputs import ACCELERATION_KEYS, FLOOR_FORCE_KEYS, OutputGeometry, Prediction, Sweep
from .parameters import FeederParameters

TWO_PI = 2.0 * math.pi


class FeederModel:
    """A feeder's elastodynamic model with its modal basis computed once.

    Parameters
    ----------
    params : FeederParameters
        Validated parameters (see :func:`feeder_model.load`).

    Raises
    ------
    FeederConfigError
        If the parameter set gives an ill-posed eigenproblem.
    """

    def __init__(self, params: FeederParameters):
        self.params = params
        self.basis: ModalBasis = compute_modal_basis(params)
        self.geometry = OutputGeometry(
            base_sensor_radius=params.base_sensor_radius_m,
            bowl_sensor_radius=params.bowl_sensor_radius_m,
            vertical_mount_stiffness=params.mount_count * params.mount_stiffness_vertical,
            tangential_mount_stiffness=(params.mount_count * params.mount_stiffness_horizontal
                                        * params.mount_radius),
            torsional_mount_stiffness=(params.mount_count * params.mount_stiffness_horizontal
                                       * params.mount_radius ** 2),
        )
        self.natural_frequencies: tuple = tuple(float(f) for f in
                                                self.basis.natural_frequencies_hz)
        # Plain-Python copies of the modal data for the scalar fast path of predict().
        self._wn = tuple(float(w) for w in self.basis.omega_n)
        self._wn2 = tuple(w * w for w in self._wn)
        self._two_zeta_wn = tuple(2.0 * float(z) * w for z, w in zip(self.basis.damping, self._wn))
        self._gain = tuple(tuple(float(g) for g in row) for row in self.basis.modal_gain)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "FeederModel":
        """Build from a flat mapping of parameter values (validated)."""
        from .parameters import parameters_from_mapping
        return cls(parameters_from_mapping(mapping))

    def with_parameters(self, **changes) -> "FeederModel":
        """A new model with some parameters changed (validated; this model is unchanged)."""
        return FeederModel(self.params.replace(**changes))

    # ------------------------------------------------------------------ modal data
    @property
    def mode_shapes(self) -> np.ndarray:
        """Mode shapes, shape (4, 3): rows (zb, theta_b, zp, theta_p), zb = 1 (Table 5)."""
        return self.basis.mode_shapes

    @property
    def modal_masses(self) -> np.ndarray:
        """Modal masses of the zb-normalized modes (kg)."""
        return self.basis.modal_masses

    def receptance(self, frequency_hz) -> np.ndarray:
        """Receptance H (eq. 6) at drive frequencies (Hz), shape ``f.shape + (3, 3)``."""
        return self.basis.receptance(TWO_PI * np.asarray(frequency_hz, dtype=float))

    # ------------------------------------------------------------------ predictions
    def _force(self, magnet_force: Optional[float]) -> float:
        if magnet_force is None:
            return self.params.magnet_force
        return check_magnet_force(magnet_force)

    def predict(self, frequency_hz: float, magnet_force: Optional[float] = None) -> Prediction:
        """Steady-state response at one drive frequency.

        Parameters
        ----------
        frequency_hz : float
            Drive frequency (Hz), finite and in [1e-3, 1e4].
        magnet_force : float, optional
            Force amplitude of one magnet (N); default ``params.magnet_force``.

        Returns
        -------
        Prediction
            Complex coordinates, zero-to-peak accelerations and floor forces.

        Raises
        ------
        DriveCommandError
            For a frequency or force that is not finite, not positive or absurd.
        """
        f = check_frequency(frequency_hz)
        force = self._force(magnet_force)
        omega = TWO_PI * f
        w2 = omega * omega
        # Modal superposition (eq. 6) in plain Python: 3 modes x 4 coordinates.
        inv = [force / complex(wn2 - w2, c * omega) for wn2, c in zip(self._wn2, self._two_zeta_wn)]
        response = tuple(g0 * inv[0] + g1 * inv[1] + g2 * inv[2] for g0, g1, g2 in self._gain)
        return Prediction(
            frequency_hz=f,
            magnet_force_n=force,
            natural_frequencies_hz=self.natural_frequencies,
            response=response,
            acceleration=self.geometry.accelerations(omega, response),
            floor_force=self.geometry.floor_forces(response),
        )

    def response(self, frequencies_hz, magnet_force: Optional[float] = None) -> np.ndarray:
        """Complex amplitudes of (zb, theta_b, zp, theta_p), shape (4, N) (m, rad)."""
        f = check_frequencies(frequencies_hz)
        force = self._force(magnet_force)
        inverse = 1.0 / self.basis.modal_denominators(TWO_PI * f)  # (N, 3)
        return force * (self.basis.modal_gain @ inverse.T)

    def sweep(self, frequencies_hz, magnet_force: Optional[float] = None) -> Sweep:
        """Every quantity of :meth:`predict` over an array of drive frequencies (Hz).

        Vectorized: one complex (4, 3) x (3, N) product for the coordinates.
        """
        f = check_frequencies(frequencies_hz)
        force = self._force(magnet_force)
        omega = TWO_PI * f
        response = self.response(f, force)
        return Sweep(
            frequency_hz=f,
            magnet_force_n=force,
            natural_frequencies_hz=self.natural_frequencies,
            response=response,
            acceleration=dict(zip(ACCELERATION_KEYS,
                                  self.geometry.accelerations(omega, response))),
            floor_force=dict(zip(FLOOR_FORCE_KEYS, self.geometry.floor_forces(response))),
        )

    def __repr__(self) -> str:
        fn = ", ".join(f"{f:.2f}" for f in self.natural_frequencies)
        return f"FeederModel({self.params.architecture}, natural frequencies [{fn}] Hz)"


def load(path_or_preset: PathLike, overrides: Optional[Mapping] = None) -> FeederModel:
    """Load a feeder model from a params file or a preset name (``"bfv"``, ``"bft"``).

    Parameters
    ----------
    path_or_preset : str or path
        A ROS 2 params file / flat YAML file, or a shipped preset name.
    overrides : Mapping, optional
        Parameter values replacing the file's.

    Raises
    ------
    FeederConfigError
        For any problem with the file or the parameters (the message names the key).
    """
    return FeederModel(load_parameters(path_or_preset, overrides))
