"""Time domain: start-up, ramps and drive waveforms by exact modal integration.

The model ``M q'' + C q' + K q = Q u(t)`` (eq. 12, 18; ``q = (zb, theta_b, zp)``, ``u`` the force
of one magnet, N) with the damping matrix of the modal damping ratios,
``C = M Phi diag(2 zeta_j omega_j) Phi^T M`` for the mass-normalized modes ``Phi``, decouples
into three damped oscillators ``eta_j'' + 2 zeta_j omega_j eta_j' + omega_j^2 eta_j = b_j u``
with ``b = Phi^T Q``. Each is integrated exactly for a force that is **piecewise quadratic**
between samples (through the force at each sample and at each midpoint): in the complex modal
coordinate ``y_j`` (``eta_j = 2 Re y_j``, ``eta_j' = 2 Re(p_j y_j)``, ``p_j`` the pole),

    y[k+1] = lambda y[k] + g0 u[k] + gm u[k+1/2] + g1 u[k+1],     lambda = exp(p h),

a first-order recursion run by :func:`scipy.signal.lfilter`. Its only error is the force's
interpolation error: fourth order in the step for smooth forces (a first-order hold would be
second order, and 1.3e-3 low in amplitude at 50 samples per period). Accelerations come from
the equations of motion at each sample (``eta'' = b u + 2 Re(p^2 y)``), not from
differentiation; ``theta_p = theta_b + a (zb - zp)`` (eq. 4); floor forces from the mounts.

API
---
``TimeStepper(model, sample_rate_hz, frequency_hz, magnet_force=None, waveform="sine",
phase_rad=0.0)``
    A stateful stepper holding the physical state ``(q, q')``, the drive phase, frequency and
    force, for a live virtual feeder. Between calls the drive may change (phase-continuous) and
    the model may be swapped:

    - ``advance(n_samples, frequency_hz=None, magnet_force=None) -> TimeSignals``: the next
      ``n_samples`` samples; frequency and force go linearly from their current values to the
      given ones (None: unchanged) at the last new sample, the phase is their exact integral.
    - ``advance_program(n_samples, program) -> TimeSignals``: the same, driven by a
      :class:`~feeder_model.waveforms.DriveProgram` evaluated at absolute time.
    - ``sample() -> TimeSignals``: the current sample alone (e.g. sample 0 of a run).
    - ``set_model(model)``: a new model (e.g. another parts mass); ``q`` and ``q'`` carry
      over in physical coordinates.
    - ``set_waveform(waveform)``; properties ``time_s``, ``phase_rad``, ``frequency_hz``,
      ``magnet_force_n``, ``waveform``, ``model``, ``sample_rate_hz``, ``state`` (q, q').

``simulate(model, duration_s, sample_rate_hz, frequency_hz, magnet_force=None,
waveform="sine", ramp_s=0.0, schedule=None, progress=None) -> SimulationResult``
    A run from rest, built on the stepper (also ``FeederModel.simulate``).

Signals are signed and SI (m, rad, m/s, rad/s, m/s^2, rad/s^2, N, N m); the keys are those of
``predict``: ``displacement``/``velocity`` {zb, theta_b, zp, theta_p}, ``acceleration``
{base_vertical, base_tangential, base_angular, bowl_vertical, bowl_tangential, bowl_angular}
(tangential = sensor radius x angular), ``floor_force`` {vertical = n_m k_m,v zb, tangential =
n_m k_m,h r_m theta_b, torque = n_m k_m,h r_m^2 theta_b}, and ``drive_force`` (one magnet, N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
from scipy.signal import lfilter

from .drive import check_frequency, check_magnet_force
from .errors import SimulationError
from .matrices import COORDINATES, dependent_twist_map
from .outputs import ACCELERATION_KEYS, FLOOR_FORCE_KEYS
from .waveforms import (TWO_PI, DriveProgram, check_waveform, drive_program,
                        highest_significant_harmonic, waveform_values)

#: Largest run accepted (samples): its signals take ~170 bytes a sample.
MAX_SAMPLES = 20_000_000
#: Samples per chunk of a run (progress granularity; bounds the temporaries).
CHUNK = 1 << 16
MAX_SAMPLE_RATE_HZ = 1e7
MAX_DURATION_S = 1e6


@dataclass(frozen=True, eq=False)
class TimeSignals:
    """Signals at consecutive samples (arrays of one length n).

    Attributes
    ----------
    time : ndarray
        Sample times (s).
    displacement, velocity : dict of ndarray
        ``zb, theta_b, zp, theta_p`` (m, rad; m/s, rad/s).
    acceleration : dict of ndarray
        The six keys of :data:`~feeder_model.outputs.ACCELERATION_KEYS` (m/s^2, rad/s^2).
    floor_force : dict of ndarray
        ``vertical`` (N), ``tangential`` (N, summed over the mounts), ``torque`` (N m).
    drive_force : ndarray
        Force of one magnet (N).
    drive_frequency : ndarray
        Drive frequency (Hz).
    drive_envelope : ndarray
        Peak force of one magnet (N), soft start included.
    """

    time: np.ndarray
    displacement: dict
    velocity: dict
    acceleration: dict
    floor_force: dict
    drive_force: np.ndarray
    drive_frequency: np.ndarray
    drive_envelope: np.ndarray

    def __len__(self) -> int:
        return self.time.shape[0]


@dataclass(frozen=True, eq=False)
class SimulationResult(TimeSignals):
    """A run from rest: the signals of :class:`TimeSignals` and how they were made.

    Attributes
    ----------
    sample_rate_hz : float
    waveform : str
    ramp_s : float
    program : DriveProgram
        The drive of the run (waveform, envelope, phase as functions of time).
    natural_frequencies_hz : tuple of float
    """

    sample_rate_hz: float
    waveform: str
    ramp_s: float
    program: DriveProgram
    natural_frequencies_hz: tuple

    def peaks(self, start_s: float = 0.0) -> dict:
        """Largest ``|value|`` of every signal from ``start_s`` on, nested like the signals."""
        keep = self.time >= start_s
        if not keep.any():
            keep = np.zeros_like(keep)
            keep[-1] = True

        def peak(group):
            return {k: float(np.max(np.abs(v[keep]))) for k, v in group.items()}
        return {"displacement": peak(self.displacement), "acceleration": peak(self.acceleration),
                "floor_force": peak(self.floor_force),
                "drive_force": float(np.max(np.abs(self.drive_force[keep])))}


def _quadratic_hold_weights(z: np.ndarray):
    """Weights of ``u(0), u(h/2), u(h)`` in ``int_0^1 exp(z (1 - s)) u(s h) ds``.

    With ``J_n = int_0^1 exp(z (1 - s)) s^n ds = n! (e^z - sum_{k<=n} z^k/k!) / z^(n+1)``
    (a series for small ``|z|``, where the closed form cancels) and the Lagrange basis of the
    three points.
    """
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 0.5
    j = np.empty((3,) + z.shape, dtype=complex)
    zs = np.where(small, z, 0.0)
    for n in range(3):
        # n! sum_k z^k / (k + n + 1)!, 25 terms: |z|^25/25! < 1e-32 for |z| < 0.5
        term = np.full(z.shape, math.factorial(n) / math.factorial(n + 1), dtype=complex)
        total = term.copy()
        for k in range(1, 25):
            term = term * zs / (k + n + 1)
            total = total + term
        j[n] = total
    zl = np.where(small, 1.0, z)
    em1 = np.expm1(zl)
    closed = (em1 / zl, (em1 - zl) / zl ** 2, 2.0 * (em1 - zl - zl * zl / 2.0) / zl ** 3)
    for n in range(3):
        j[n] = np.where(small, j[n], closed[n])
    j0, j1, j2 = j
    # L0 = 2 s^2 - 3 s + 1, Lm = 4 s - 4 s^2, L1 = 2 s^2 - s
    return 2 * j2 - 3 * j1 + j0, 4 * j1 - 4 * j2, 2 * j2 - j1


class ModalIntegrator:
    """The mechanics of the stepper: exact modal integration of a sampled force.

    Parameters
    ----------
    model : FeederModel
    sample_rate_hz : float
        Samples per second (> 0).
    """

    def __init__(self, model, sample_rate_hz: float):
        self.sample_rate_hz = float(sample_rate_hz)
        self._y = np.zeros(3, dtype=complex)
        self.force = 0.0  # force of one magnet at the current sample (N)
        self._load(model)

    def _load(self, model) -> None:
        basis = model.basis
        self.model = model
        h = 1.0 / self.sample_rate_hz
        phi = basis.mode_shapes[:3] / np.sqrt(basis.modal_masses)     # mass-normalized (3, 3)
        self._phi = phi
        self._phi_t_mass = phi.T @ basis.mass                           # eta = Phi^T M q
        self._phi4 = dependent_twist_map(basis.constraint) @ phi        # (4, 3)
        b = phi.T @ basis.excitation                                    # modal force per N
        wn = np.asarray(basis.omega_n, dtype=float)
        zeta = np.asarray(basis.damping, dtype=float)
        wd = wn * np.sqrt(1.0 - zeta * zeta)
        p = -zeta * wn + 1j * wd
        self._p = p
        self._p2 = p * p
        self._two_i_wd = 2j * wd
        self._b = b
        w0, wm, w1 = _quadratic_hold_weights(p * h)
        c = b / self._two_i_wd * h
        self._lam = np.exp(p * h)
        self._g = (c * w0, c * wm, c * w1)
        g = model.geometry
        self._radii = (g.base_sensor_radius, g.bowl_sensor_radius)
        self._mounts = (g.vertical_mount_stiffness, g.tangential_mount_stiffness,
                        g.torsional_mount_stiffness)

    # ------------------------------------------------------------------ state
    @property
    def state(self):
        """``(q, q')`` in physical coordinates ``(zb, theta_b, zp)``: m, rad; m/s, rad/s."""
        eta = 2.0 * self._y.real
        eta_dot = 2.0 * (self._p * self._y).real
        return self._phi @ eta, self._phi @ eta_dot

    def set_state(self, q, q_dot) -> None:
        """Set ``(q, q')`` in physical coordinates (arrays of 3)."""
        eta = self._phi_t_mass @ np.asarray(q, dtype=float)
        eta_dot = self._phi_t_mass @ np.asarray(q_dot, dtype=float)
        self._y = (eta_dot - np.conj(self._p) * eta) / self._two_i_wd

    def set_model(self, model) -> None:
        """Swap the model, carrying ``q`` and ``q'`` over in physical coordinates."""
        q, q_dot = self.state
        self._load(model)
        self.set_state(q, q_dot)

    # ------------------------------------------------------------------ integration
    def advance(self, force_mid: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Integrate n steps; returns the complex modal coordinates (3, n) at the new samples.

        ``force_mid[k]`` is the force at the midpoint before new sample k, ``force[k]`` at the
        sample (N); the force at the current sample is :attr:`force`.
        """
        n = force.shape[0]
        y = np.empty((3, n), dtype=complex)
        previous = np.empty(n)
        previous[0] = self.force
        previous[1:] = force[:-1]
        g0, gm, g1 = self._g
        for j in range(3):
            drive = g0[j] * previous + gm[j] * force_mid + g1[j] * force
            # w[k] = drive[k] + lambda w[k-1], w[-1] = y_now: w[k] is y at new sample k
            y[j], _ = lfilter([1.0], [1.0, -self._lam[j]], drive, zi=[self._lam[j] * self._y[j]])
        self._y = y[:, -1].copy()
        self.force = float(force[-1])
        return y

    def current(self) -> np.ndarray:
        """The complex modal coordinates at the current sample, shape (3, 1)."""
        return self._y[:, None].copy()

    def signals(self, y: np.ndarray, force: np.ndarray) -> tuple:
        """Displacements, velocities, accelerations and floor forces of modal states.

        Returns dicts keyed like :class:`TimeSignals` (arrays of ``force``'s length).
        """
        eta = 2.0 * y.real
        eta_dot = 2.0 * (self._p[:, None] * y).real
        eta_ddot = self._b[:, None] * force + 2.0 * (self._p2[:, None] * y).real
        q4 = self._phi4 @ eta
        v4 = self._phi4 @ eta_dot
        a4 = self._phi4 @ eta_ddot
        base_radius, bowl_radius = self._radii
        kv, kt, ktor = self._mounts
        displacement = dict(zip(COORDINATES, q4))
        velocity = dict(zip(COORDINATES, v4))
        acceleration = dict(zip(ACCELERATION_KEYS, (a4[0], base_radius * a4[1], a4[1],
                                                    a4[2], bowl_radius * a4[3], a4[3])))
        floor_force = dict(zip(FLOOR_FORCE_KEYS, (kv * q4[0], kt * q4[1], ktor * q4[1])))
        return displacement, velocity, acceleration, floor_force


def check_sample_rate(sample_rate_hz) -> float:
    """A sample rate (Hz) as float, or :class:`SimulationError`."""
    return _positive("sample_rate_hz", sample_rate_hz, MAX_SAMPLE_RATE_HZ, "Hz")


def _positive(name: str, value, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SimulationError(f"{name}={value!r}: must be a number ({unit})")
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise SimulationError(f"{name}={number!r}: must be positive and finite ({unit})")
    if number > high:
        raise SimulationError(f"{name}={number!r}: above {high:g} {unit}")
    return number


def _check_nyquist(sample_rate_hz: float, waveform: str, frequency_hz: float) -> None:
    order = highest_significant_harmonic(waveform)
    highest = order * frequency_hz
    if sample_rate_hz < 2.0 * highest:
        which = "the drive frequency" if order == 1 else f"harmonic {order} of {frequency_hz:g} Hz"
        raise SimulationError(
            f"sample_rate_hz={sample_rate_hz!r}: below twice the highest significant harmonic "
            f"of the {waveform} drive ({highest:g} Hz, {which}); use at least "
            f"{50 * highest:g} Hz (50 samples a period) for 1e-3 accuracy")


class TimeStepper:
    """A feeder advancing in time, chunk by chunk, with a phase-continuous drive.

    Parameters
    ----------
    model : FeederModel
    sample_rate_hz : float
        Samples per second.
    frequency_hz : float
        Drive frequency at the current sample (Hz).
    magnet_force : float, optional
        Peak force of one magnet at the current sample (N); default the model's
        ``magnet_force``; 0 is the drive off.
    waveform : {"sine", "half_wave", "full_wave"}
    phase_rad : float
        Drive phase at the current sample (rad).

    The stepper starts at rest at time 0. See the module docstring for the API.
    """

    def __init__(self, model, sample_rate_hz: float, frequency_hz: float,
                 magnet_force: Optional[float] = None, waveform: str = "sine",
                 phase_rad: float = 0.0):
        self._rate = check_sample_rate(sample_rate_hz)
        self._waveform = check_waveform(waveform)
        self._frequency = check_frequency(frequency_hz)
        self._force = (model.params.magnet_force if magnet_force is None
                       else check_magnet_force(magnet_force))
        self._phase = float(phase_rad)
        self._index = 0
        self._integrator = ModalIntegrator(model, self._rate)
        self._integrator.force = self._current_force()

    # ------------------------------------------------------------------ properties
    @property
    def model(self):
        """The model in force."""
        return self._integrator.model

    @property
    def sample_rate_hz(self) -> float:
        return self._rate

    @property
    def time_s(self) -> float:
        """Time of the current sample (s)."""
        return self._index / self._rate

    @property
    def phase_rad(self) -> float:
        """Drive phase at the current sample (rad, in [0, 2 pi))."""
        return self._phase

    @property
    def frequency_hz(self) -> float:
        return self._frequency

    @property
    def magnet_force_n(self) -> float:
        return self._force

    @property
    def waveform(self) -> str:
        return self._waveform

    @property
    def state(self):
        """``(q, q')``, physical coordinates ``(zb, theta_b, zp)`` (m, rad; m/s, rad/s)."""
        return self._integrator.state

    # ------------------------------------------------------------------ changes
    def set_model(self, model) -> None:
        """Swap the model (e.g. a new parts mass); ``q`` and ``q'`` carry over."""
        self._integrator.set_model(model)

    def set_waveform(self, waveform: str) -> None:
        """Change the waveform from the current sample on."""
        self._waveform = check_waveform(waveform)
        self._integrator.force = self._current_force()

    def _current_force(self) -> float:
        return float(self._force * waveform_values(self._waveform, self._phase))

    # ------------------------------------------------------------------ stepping
    def sample(self) -> TimeSignals:
        """The current sample as one-sample signals."""
        force = np.array([self._integrator.force])
        return self._signals(np.array([self.time_s]), self._integrator.current(), force,
                             np.array([self._frequency]), np.array([self._force]))

    def advance(self, n_samples: int, frequency_hz: Optional[float] = None,
                magnet_force: Optional[float] = None) -> TimeSignals:
        """The next ``n_samples`` samples, frequency and force linear to the given end values.

        Parameters
        ----------
        n_samples : int
            Samples to advance (>= 1).
        frequency_hz : float, optional
            Drive frequency at the last new sample (Hz); default unchanged.
        magnet_force : float, optional
            Peak force of one magnet at the last new sample (N); default unchanged.

        Raises
        ------
        SimulationError, DriveCommandError
            For a bad count, frequency or force, or a sample rate below twice the drive's
            highest significant harmonic.
        """
        n = self._check_count(n_samples)
        f0, f1 = self._frequency, (self._frequency if frequency_hz is None
                                   else check_frequency(frequency_hz))
        a0, a1 = self._force, (self._force if magnet_force is None
                               else check_magnet_force(magnet_force))
        _check_nyquist(self._rate, self._waveform, max(f0, f1))
        h = 1.0 / self._rate
        span = n * h
        k = np.arange(1, n + 1, dtype=float)
        tau = np.concatenate((k - 0.5, k)) * h             # midpoints, then samples
        frac = tau / span
        frequency = f0 + (f1 - f0) * frac
        envelope = a0 + (a1 - a0) * frac
        phase = self._phase + TWO_PI * (f0 * tau + 0.5 * (f1 - f0) * tau * frac)
        forces = envelope * waveform_values(self._waveform, phase)
        signals = self._step(n, forces[:n], forces[n:], frequency[n:], envelope[n:])
        self._frequency, self._force = f1, a1
        self._phase = float(math.fmod(phase[-1], TWO_PI))
        return signals

    def advance_program(self, n_samples: int, program: DriveProgram) -> TimeSignals:
        """The next ``n_samples`` samples driven by ``program`` at absolute time.

        The program's phase replaces the stepper's (use it from time 0 for a whole run).
        """
        n = self._check_count(n_samples)
        if program.waveform != self._waveform:
            self.set_waveform(program.waveform)
        h = 1.0 / self._rate
        k = np.arange(self._index + 1, self._index + n + 1, dtype=float)
        tau = np.concatenate((k - 0.5, k)) * h
        envelope = program.envelope_at(tau)
        phase = program.phase_at(tau)
        forces = envelope * waveform_values(self._waveform, phase)
        frequency = program.frequency_at(tau[n:])
        signals = self._step(n, forces[:n], forces[n:], frequency, envelope[n:])
        self._frequency, self._force = float(frequency[-1]), float(envelope[-1])
        self._phase = float(math.fmod(phase[-1], TWO_PI))
        return signals

    def _check_count(self, n_samples) -> int:
        if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) \
                or n_samples < 1 or n_samples > MAX_SAMPLES:
            raise SimulationError(f"n_samples={n_samples!r}: must be an integer in "
                                  f"[1, {MAX_SAMPLES}]")
        return int(n_samples)

    def _step(self, n, force_mid, force, frequency, envelope) -> TimeSignals:
        y = self._integrator.advance(force_mid, force)
        time = np.arange(self._index + 1, self._index + n + 1) / self._rate
        self._index += n
        return self._signals(time, y, force, frequency, envelope)

    def _signals(self, time, y, force, frequency, envelope) -> TimeSignals:
        displacement, velocity, acceleration, floor_force = self._integrator.signals(y, force)
        return TimeSignals(time=time, displacement=displacement, velocity=velocity,
                           acceleration=acceleration, floor_force=floor_force,
                           drive_force=force, drive_frequency=frequency,
                           drive_envelope=envelope)


def sample_count(duration_s: float, sample_rate_hz: float) -> int:
    """Samples of a run of ``duration_s`` at ``sample_rate_hz``: times 0, h, ..., <= duration."""
    return int(math.floor(duration_s * sample_rate_hz * (1.0 + 1e-12))) + 1


def simulate(model, duration_s: float, sample_rate_hz: float, frequency_hz=None,
             magnet_force: Optional[float] = None, waveform: str = "sine", ramp_s: float = 0.0,
             schedule=None, progress: Optional[Callable[[int, int], None]] = None
             ) -> SimulationResult:
    """Response of a feeder from rest to a drive waveform.

    Parameters
    ----------
    model : FeederModel
    duration_s : float
        Length of the run (s); samples at ``0, 1/sample_rate_hz, ...`` up to ``duration_s``.
    sample_rate_hz : float
        Samples per second; at least twice the highest significant harmonic of the drive, and
        50 samples per period of it for signals within 1e-3 of the exact solution.
    frequency_hz : float or None
        Drive frequency (Hz); None when ``schedule`` gives it.
    magnet_force : float, optional
        Peak force of one magnet (N); default the model's ``magnet_force``.
    waveform : {"sine", "half_wave", "full_wave"}
        See :mod:`feeder_model.waveforms`.
    ramp_s : float
        Linear soft start of the force envelope (s), 0 for none.
    schedule : DriveSchedule, rows ``(time s, frequency Hz, force N)``, CSV path, or None
        A piecewise-linear drive program (replaces ``frequency_hz`` and ``magnet_force``).
    progress : callable, optional
        Called as ``progress(samples_done, samples_total)`` after each chunk.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        For a non-positive or absurd duration or rate, a rate below twice the highest
        significant harmonic, an unknown waveform, a bad ramp or a malformed schedule.
    """
    duration = _positive("duration_s", duration_s, MAX_DURATION_S, "s")
    rate = check_sample_rate(sample_rate_hz)
    force = model.params.magnet_force if magnet_force is None else magnet_force
    try:
        force = check_magnet_force(force)
    except SimulationError:
        raise
    except Exception as exc:  # DriveCommandError: one type for a bad run
        raise SimulationError(str(exc)) from None
    program = drive_program(waveform, frequency_hz, force, ramp_s, schedule)
    _check_nyquist(rate, program.waveform, program.schedule.max_frequency_hz)
    total = sample_count(duration, rate)
    if total > MAX_SAMPLES:
        raise SimulationError(f"duration_s={duration!r}, sample_rate_hz={rate!r}: {total} "
                              f"samples, more than {MAX_SAMPLES}; shorten the run or lower "
                              "the rate")
    stepper = TimeStepper(model, rate, float(program.frequency_at(0.0)),
                          float(program.envelope_at(0.0)), program.waveform, phase_rad=0.0)
    chunks = [stepper.sample()]
    done = 1
    while done < total:
        n = min(CHUNK, total - done)
        chunks.append(stepper.advance_program(n, program))
        done += n
        if progress is not None:
            progress(done, total)

    def join(name):
        return np.concatenate([getattr(c, name) for c in chunks])

    def join_dict(name):
        return {k: np.concatenate([getattr(c, name)[k] for c in chunks])
                for k in getattr(chunks[0], name)}
    return SimulationResult(
        time=np.arange(total) / rate,
        displacement=join_dict("displacement"), velocity=join_dict("velocity"),
        acceleration=join_dict("acceleration"), floor_force=join_dict("floor_force"),
        drive_force=join("drive_force"), drive_frequency=join("drive_frequency"),
        drive_envelope=join("drive_envelope"),
        sample_rate_hz=rate, waveform=program.waveform, ramp_s=program.ramp_s, program=program,
        natural_frequencies_hz=tuple(model.natural_frequencies))
