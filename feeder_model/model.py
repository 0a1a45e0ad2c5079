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

from feeder_model.core.drive import (MAX_FREQUENCY_HZ, MAX_MAGNET_FORCE_N, MIN_FREQUENCY_HZ,
                                     MIN_MAGNET_FORCE_N, check_frequencies, check_frequency,
                                     check_magnet_force)
from feeder_model.core.modal import ModalBasis, compute_modal_basis
from feeder_model.core.outputs import (ACCELERATION_KEYS, FLOOR_FORCE_KEYS, OutputGeometry,
                                       Prediction, Sweep)
from feeder_model.core.parameters import FeederParameters
from feeder_model.files.config_files import PathLike, load_parameters

TWO_PI = 2.0 * math.pi
#: Points per block of a sweep: the block's temporaries (~1.4 MB) stay in a 2 MB L2 cache, so
#: a sweep reads the frequencies and writes its outputs once instead of streaming ~20
#: temporary arrays of the full length through memory (4096-16384 measure the same).
SWEEP_BLOCK = 8192
_new_object = object.__new__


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
        # Plain-Python copies of the modal data for the scalar fast path of predict(), in one
        # flat tuple that predict() unpacks in one step: omega_n^2 (3), 2 zeta omega_n (3), the
        # modal gain row by row (4 x 3), then the output geometry (5).
        wn = [float(w) for w in self.basis.omega_n]
        wn2 = [w * w for w in wn]
        two_zeta_wn = [2.0 * float(z) * w for z, w in zip(self.basis.damping, wn)]
        gain = [float(g) for row in self.basis.modal_gain for g in row]
        g = self.geometry
        self._scalar = (*wn2, *two_zeta_wn, *gain, g.base_sensor_radius, g.bowl_sensor_radius,
                        g.vertical_mount_stiffness, g.tangential_mount_stiffness,
                        g.torsional_mount_stiffness)
        # The same as arrays for the blocked sweep: columns (3, 1) and the gain (4, 3).
        self._wn2_column = np.array(wn2)[:, None]
        self._minus_two_zeta_wn_column = -np.array(two_zeta_wn)[:, None]
        self._gain_matrix = np.ascontiguousarray(self.basis.modal_gain, dtype=float)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "FeederModel":
        """Build from a flat mapping of parameter values (validated)."""
        from feeder_model.core.parameters import parameters_from_mapping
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
        # Fast paths for the common case of a plain float in range; anything else (NaN, inf,
        # numpy scalars, ints, bools, strings, out of range) goes through the full checks, so
        # the result and the errors are exactly those of check_frequency/check_magnet_force.
        if type(frequency_hz) is float and MIN_FREQUENCY_HZ <= frequency_hz <= MAX_FREQUENCY_HZ:
            f = frequency_hz
        else:
            f = check_frequency(frequency_hz)
        if magnet_force is None:
            force = self.params.magnet_force
        elif (type(magnet_force) is float
              and MIN_MAGNET_FORCE_N <= magnet_force <= MAX_MAGNET_FORCE_N):
            force = magnet_force
        else:
            force = check_magnet_force(magnet_force)
        (wn2_0, wn2_1, wn2_2, c0, c1, c2, g00, g01, g02, g10, g11, g12, g20, g21, g22,
         g30, g31, g32, base_radius, bowl_radius, k_vertical, k_tangential,
         k_torsional) = self._scalar
        omega = TWO_PI * f
        w2 = omega * omega
        # Modal superposition (eq. 6) in plain Python, unrolled: 3 modes x 4 coordinates. The
        # force multiplies each finished sum (as in sweep), so the response is linear in the
        # force to the last bit even where the modal terms cancel (e.g. theta_b near 0 Hz).
        i0 = 1.0 / complex(wn2_0 - w2, c0 * omega)
        i1 = 1.0 / complex(wn2_1 - w2, c1 * omega)
        i2 = 1.0 / complex(wn2_2 - w2, c2 * omega)
        zb = force * (g00 * i0 + g01 * i1 + g02 * i2)
        theta_b = force * (g10 * i0 + g11 * i1 + g12 * i2)
        zp = force * (g20 * i0 + g21 * i1 + g22 * i2)
        theta_p = force * (g30 * i0 + g31 * i1 + g32 * i2)
        # The outputs of OutputGeometry.accelerations and .floor_forces (the reference), each
        # |.| taken once; tests/test_phases_and_outputs.py holds this copy to it (1e-12).
        abs_zb = abs(zb)
        abs_theta_b = abs(theta_b)
        base_angular = w2 * abs_theta_b
        bowl_angular = w2 * abs(theta_p)
        # A frozen dataclass's __init__ sets each field through object.__setattr__ (about a
        # third of the cost of a prediction); Prediction has no __post_init__, so filling the
        # instance dict directly builds the same object.
        prediction = _new_object(Prediction)
        prediction.__dict__.update(
            frequency_hz=f,
            magnet_force_n=force,
            natural_frequencies_hz=self.natural_frequencies,
            response=(zb, theta_b, zp, theta_p),
            acceleration=(w2 * abs_zb, base_angular * base_radius, base_angular,
                          w2 * abs(zp), bowl_angular * bowl_radius, bowl_angular),
            floor_force=(k_vertical * abs_zb, k_tangential * abs_theta_b,
                         k_torsional * abs_theta_b),
        )
        return prediction

    def response(self, frequencies_hz, magnet_force: Optional[float] = None) -> np.ndarray:
        """Complex amplitudes of (zb, theta_b, zp, theta_p), shape (4, N) (m, rad)."""
        f = check_frequencies(frequencies_hz)
        return self._blocked(f, self._force(magnet_force), None)

    def sweep(self, frequencies_hz, magnet_force: Optional[float] = None) -> Sweep:
        """Every quantity of :meth:`predict` over an array of drive frequencies (Hz).

        Vectorized and blocked: per block of :data:`SWEEP_BLOCK` points, ``1/D`` in real
        arithmetic and one real (4, 3) x (3, 2 n) product for the coordinates.
        """
        f = check_frequencies(frequencies_hz)
        force = self._force(magnet_force)
        acceleration = {key: np.empty(f.shape[0]) for key in ACCELERATION_KEYS}
        floor_force = {key: np.empty(f.shape[0]) for key in FLOOR_FORCE_KEYS}
        response = self._blocked(f, force, (acceleration, floor_force))
        return Sweep(
            frequency_hz=f,
            magnet_force_n=force,
            natural_frequencies_hz=self.natural_frequencies,
            response=response,
            acceleration=acceleration,
            floor_force=floor_force,
        )

    def _blocked(self, f: np.ndarray, force: float, outputs) -> np.ndarray:
        """The response ``force * gain @ (1 / D)`` of checked frequencies, block by block.

        ``1 / D_j = (Re D_j - i Im D_j) / |D_j|^2`` is computed in float64, written as the
        interleaved complex array ``inverse``, whose float view (3, 2 n) times the real gain
        (4, 3) is the interleaved complex response. With ``outputs`` (the acceleration and
        floor-force dicts of preallocated arrays) the amplitudes and outputs of
        :class:`OutputGeometry` are filled too, in the same block, from the same ``|.|``
        (held to OutputGeometry, the reference, by tests/test_phases_and_outputs.py).
        """
        n = f.shape[0]
        block = min(n, SWEEP_BLOCK)
        response = np.empty((4, n), dtype=complex)
        response_flat = response.view(np.float64)  # (4, 2 n): re, im interleaved
        wn2, minus_c, gain = self._wn2_column, self._minus_two_zeta_wn_column, self._gain_matrix
        omega = np.empty(block)
        w2 = np.empty(block)
        re = np.empty((3, block))
        im = np.empty((3, block))
        scratch = np.empty((3, block))
        scratch2 = np.empty((3, block))
        inverse = np.empty((3, block), dtype=complex)
        amplitude = np.empty((4, block))
        if outputs is not None:
            acceleration, floor_force = outputs
            base_vertical, base_tangential, base_angular, bowl_vertical, bowl_tangential, \
                bowl_angular = (acceleration[key] for key in ACCELERATION_KEYS)
            force_vertical, force_tangential, torque = (floor_force[key]
                                                        for key in FLOOR_FORCE_KEYS)
            g = self.geometry
            base_radius, bowl_radius = g.base_sensor_radius, g.bowl_sensor_radius
            k_vertical, k_tangential = g.vertical_mount_stiffness, g.tangential_mount_stiffness
            k_torsional = g.torsional_mount_stiffness
        multiply = np.multiply
        for start in range(0, n, block):
            stop = min(start + block, n)
            if stop - start < block:  # the last, shorter block
                m = stop - start
                omega, w2 = omega[:m], w2[:m]
                re, im, scratch, scratch2 = re[:, :m], im[:, :m], scratch[:, :m], scratch2[:, :m]
                inverse, amplitude = inverse[:, :m], amplitude[:, :m]
            multiply(f[start:stop], TWO_PI, out=omega)
            multiply(omega, omega, out=w2)
            np.subtract(wn2, w2, out=re)            # Re D_j = omega_j^2 - omega^2
            multiply(minus_c, omega, out=im)        # -Im D_j = -2 zeta_j omega_j omega
            np.square(re, out=scratch)
            np.add(scratch, np.square(im, out=scratch2), out=scratch)
            np.reciprocal(scratch, out=scratch)     # 1 / |D_j|^2
            multiply(re, scratch, out=inverse.real)
            multiply(im, scratch, out=inverse.imag)
            block_flat = response_flat[:, 2 * start:2 * stop]
            np.matmul(gain, inverse.view(np.float64), out=block_flat)
            multiply(block_flat, force, out=block_flat)
            if outputs is None:
                continue
            np.abs(response[:, start:stop], out=amplitude)
            zb, theta_b, zp, theta_p = amplitude
            multiply(zb, w2, out=base_vertical[start:stop])
            multiply(theta_b, w2, out=base_angular[start:stop])
            multiply(base_angular[start:stop], base_radius, out=base_tangential[start:stop])
            multiply(zp, w2, out=bowl_vertical[start:stop])
            multiply(theta_p, w2, out=bowl_angular[start:stop])
            multiply(bowl_angular[start:stop], bowl_radius, out=bowl_tangential[start:stop])
            multiply(zb, k_vertical, out=force_vertical[start:stop])
            multiply(theta_b, k_tangential, out=force_tangential[start:stop])
            multiply(theta_b, k_torsional, out=torque[start:stop])
        return response

    # ------------------------------------------------------------------ time domain
    def simulate(self, duration_s: float, sample_rate_hz: float, frequency_hz=None,
                 magnet_force: Optional[float] = None, waveform: Optional[str] = None,
                 ramp_s: float = 0.0, schedule=None, progress=None, *,
                 supply_voltage: Optional[float] = None, firing_angle_deg: float = 0.0):
        """Response from rest to a drive waveform, ramp or schedule (signed signals).

        See :func:`feeder_model.dynamics.time_domain.simulate` (parameters, units, errors).
        With ``supply_voltage`` (V, amplitude) the magnets are driven by their coils fed by
        that voltage (``waveform`` ``half_wave`` or ``full_wave``, ``firing_angle_deg`` for a
        thyristor; the ramp and the schedule's third column act on the voltage): see
        :func:`feeder_model.electromagnet.transient.simulate_supply`. ``waveform`` defaults
        to ``sine`` for a force drive, ``half_wave`` for a supply.
        """
        if supply_voltage is None and firing_angle_deg != 0.0:
            from feeder_model.core.errors import SimulationError
            raise SimulationError(f"firing_angle_deg={firing_angle_deg!r}: needs supply_voltage "
                                  "(the thyristor delay of a supply; a force drive has none)")
        if supply_voltage is not None:
            if magnet_force is not None:
                from feeder_model.core.errors import SimulationError
                raise SimulationError(f"magnet_force={magnet_force!r}: give either a magnet "
                                      "force or a supply voltage, not both")
            waveform = "half_wave" if waveform is None else waveform
            from feeder_model.electromagnet.transient import simulate_supply
            return simulate_supply(self, duration_s, sample_rate_hz, frequency_hz,
                                   supply_voltage, waveform, firing_angle_deg, ramp_s, schedule,
                                   progress)
        from feeder_model.dynamics.time_domain import simulate
        return simulate(self, duration_s, sample_rate_hz, frequency_hz, magnet_force,
                        "sine" if waveform is None else waveform, ramp_s, schedule, progress)

    def periodic_steady_state(self, frequency_hz: float, magnet_force: Optional[float] = None,
                              waveform: str = "sine"):
        """Periodic steady state of a drive waveform by harmonic superposition.

        See :func:`feeder_model.dynamics.periodic.periodic_steady_state`.
        """
        from feeder_model.dynamics.periodic import periodic_steady_state
        return periodic_steady_state(self, frequency_hz, magnet_force, waveform)

    def settling_time(self, frequency_hz: float, magnet_force: Optional[float] = None,
                      waveform: str = "sine", tolerance: float = 0.02) -> float:
        """Settling time from rest (s): bowl vertical within ``tolerance`` of its steady state.

        See :func:`feeder_model.dynamics.periodic.settling_time`.
        """
        from feeder_model.dynamics.periodic import settling_time
        return settling_time(self, frequency_hz, magnet_force, waveform,
                             tolerance).settling_time_s

    def supply_steady_state(self, frequency_hz: float, supply_voltage: Optional[float] = None,
                            *, waveform: str = "half_wave", firing_angle_deg: float = 0.0,
                            check_startup: bool = False):
        """Periodic steady state with the magnets fed by a supply voltage (coil and gap).

        See :func:`feeder_model.electromagnet.steady_state.supply_steady_state`; needs the
        coil parameters. ``supply_voltage`` (V, amplitude) defaults to the parameter.
        """
        from feeder_model.electromagnet.steady_state import supply_steady_state
        return supply_steady_state(self, frequency_hz, supply_voltage, waveform=waveform,
                                   firing_angle_deg=firing_angle_deg,
                                   check_startup=check_startup)

    def convey(self, frequency_hz: float, magnet_force: Optional[float] = None):
        """Parts on the track at one drive: mean velocity, feed rate, regime, track motion.

        Uses the track parameters (``track_radius``, ``friction_coefficient``, ``part_pitch``;
        optional ``track_angle_deg``, ``static_friction_coefficient``, ``restitution``); see
        :func:`feeder_model.conveying.solver.convey_feeder`. On a track steeper than the
        friction angle the parts may run away (regime ``runaway``: mean velocity and feed
        rate None). Raises :class:`~feeder_model.core.errors.ConveyingError` naming a missing
        track key.
        """
        from feeder_model.conveying.solver import convey_feeder
        return convey_feeder(self, frequency_hz, magnet_force)

    def __repr__(self) -> str:
        fn = ", ".join(f"{f:.2f}" for f in self.natural_frequencies)
        return f"FeederModel({self.params.architecture}, natural frequencies [{fn}] Hz)"


def load(path_or_preset: PathLike, overrides: Optional[Mapping] = None,
         node: Optional[str] = None) -> FeederModel:
    """Load a feeder model from a params file or a preset name (``"bfv"``, ``"bft"``).

    Parameters
    ----------
    path_or_preset : str or path
        A ROS 2 params file / flat YAML file, or a shipped preset name.
    overrides : Mapping, optional
        Parameter values replacing the file's.
    node : str, optional
        The node of a params file with several feeder nodes: a fully qualified node name or
        a namespace (see :func:`feeder_model.files.config_files.load_parameters`).

    Raises
    ------
    FeederConfigError
        For any problem with the file or the parameters (the message names the key).
    """
    return FeederModel(load_parameters(path_or_preset, overrides, node))
