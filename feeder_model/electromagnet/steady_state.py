"""Periodic steady state of the feeder fed by a supply voltage (the coupled coil and mechanics).

Method: harmonic balance by alternating frequency and time (AFT), with the electrical part
solved exactly in time. One period is sampled at :data:`SAMPLES_PER_PERIOD` points from a
firing instant. Given the gap ``u(t)`` at the samples:

1. the voltage equation ``d lambda/dt = V - R (a/mu_r + u) lambda / k`` is linear in the flux
   linkage for a known gap: it is stepped exactly for a voltage linear over a step and the
   step's mean reluctance (an exponential integrator, stable for any ``L/R``); the rectifier
   starts the coil at ``lambda = 0`` at the firing, clamps ``lambda >= 0`` and keeps the coil
   off from its extinction to the next firing (which comes within the period at any ``L/R``:
   see :func:`flux_over_period`); the full-wave supply gets the periodic initial flux from
   the linear period map, ``lambda_0 = B / (1 - P)``;
2. the force ``F = lambda^2 / (2 k)`` of one magnet goes through an FFT and the receptance of
   each harmonic (eq. 6, every mode) gives the exact periodic response of the mechanics
   ``M q'' + C q' + K q = Q F``; the closure of the gap is ``Q . q / n_e``;
3. the new gap ``u = air_gap - closure``.

The map ``u -> u`` is iterated to its fixed point with Anderson acceleration (a few iterations:
the gap changes the force only through the reluctance). The mechanical part is exact for the
sampled force (no time-step error), the electrical part second-order in the step.

The powers (``int V i dt``, ``int R i^2 dt`` over the period) are integrated exactly per step
as the flux linkage is, to the extinction inside its step (:func:`period_energies`), so that
the electrical power is the copper loss plus the magnets' work at any firing angle.

After contact (the gap reaching ``gap_stop``) there is no periodic free motion: the model has
no impact law. The reluctance then uses the gap clamped at the stop, the result says
``hammering = True``, and its other values are those of a feeder passing through its stop:
indicative only, a drive engineer must lower the voltage.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from feeder_model.core.errors import SimulationError
from feeder_model.core.outputs import ACCELERATION_KEYS, FLOOR_FORCE_KEYS
from feeder_model.electromagnet.coil import (Coil, check_firing_angle, check_supply_voltage,
                                             check_supply_waveform, coil_from_parameters,
                                             vibration_frequency_hz)

TWO_PI = 2.0 * math.pi
#: Samples of one supply period (a power of two for the FFT; the electrical step error is
#: below 1e-5 of the force at this count).
SAMPLES_PER_PERIOD = 1024
#: Convergence of the fixed point: largest change of the gap between iterations, as a fraction
#: of the air gap at rest.
GAP_TOLERANCE = 1e-10
MAX_ITERATIONS = 200
ANDERSON_MEMORY = 5
@dataclass(frozen=True, eq=False)
class PeriodicSupplySolution:
    """One period of the coupled steady state at the samples (SI arrays of one length n).

    Attributes
    ----------
    time_s : ndarray
        Sample times from the firing instant (s), over one supply period.
    voltage_v, current_a, flux_linkage_wb, force_n, air_gap_m : ndarray
        Voltage across one coil (V), its current (A), flux linkage (Wb), the force of one
        magnet (N) and the gap (m).
    displacement : ndarray, shape (4, n)
        ``zb, theta_b, zp, theta_p`` (m, rad).
    velocity : ndarray, shape (4, n)
        Their rates (m/s, rad/s).
    acceleration : ndarray, shape (4, n)
        Their second derivatives (m/s^2, rad/s^2).
    force_harmonics : ndarray
        Complex amplitudes ``F_k`` of the force, ``F(t) = Re sum_k F_k exp(i k w t)`` (N).
    iterations : int
    converged : bool
    electrical_energy_j, copper_energy_j : float
        ``int V i dt`` and ``int R i^2 dt`` of one coil over the period (J), integrated exactly
        per step (:func:`period_energies`).
    """

    time_s: np.ndarray
    voltage_v: np.ndarray
    current_a: np.ndarray
    flux_linkage_wb: np.ndarray
    force_n: np.ndarray
    air_gap_m: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    force_harmonics: np.ndarray
    iterations: int
    converged: bool
    electrical_energy_j: float
    copper_energy_j: float


@dataclass(frozen=True)
class SupplySteadyState:
    """The feeder in periodic steady state under a supply voltage (SI units).

    Attributes
    ----------
    frequency_hz, supply_voltage_v, waveform, firing_angle_deg
        The supply.
    current_peak_a, current_rms_a : float
        Current of one coil.
    force_peak_n, force_mean_n : float
        Force of one magnet.
    equivalent_magnet_force_n : float
        Amplitude of the force's harmonic at the vibration frequency: the ``magnet_force`` a
        sine-force prediction (``predict``) would need.
    min_air_gap_m : float
        Least gap over the period.
    hammering : bool
        The gap reaches ``gap_stop`` in steady state or in the run from rest.
    first_contact_s : float or None
        First contact in the run from rest at t = 0, made when the steady state hammers (or
        always with ``check_startup``); None without contact.
    electrical_power_w, copper_loss_w : float
        Mean power drawn by all coils (V i) and lost in their resistance (R i^2).
    flux_density_peak_t : float
        Peak flux density in the gap, ``lambda / (N S)``.
    saturated : bool
        ``flux_density_peak_t`` above ``saturation_flux_density``.
    vibration_frequency_hz : float
        f for half-wave, 2 f for full-wave.
    accelerations : dict
        Peaks of the six accelerations of ``predict`` (m/s^2, rad/s^2).
    floor_forces : dict
        Peaks of the floor forces ``vertical`` (N), ``tangential`` (N), ``torque`` (N m).
    converged : bool
        The fixed point was reached (False only while hammering).
    """

    frequency_hz: float
    supply_voltage_v: float
    waveform: str
    firing_angle_deg: float
    current_peak_a: float
    current_rms_a: float
    force_peak_n: float
    force_mean_n: float
    equivalent_magnet_force_n: float
    min_air_gap_m: float
    hammering: bool
    first_contact_s: Optional[float]
    electrical_power_w: float
    copper_loss_w: float
    flux_density_peak_t: float
    saturated: bool
    vibration_frequency_hz: float
    accelerations: dict
    floor_forces: dict
    converged: bool

    def to_dict(self) -> dict:
        """The JSON form: the keys of the issue (SI units)."""
        return {
            "current_peak_a": self.current_peak_a,
            "current_rms_a": self.current_rms_a,
            "force_peak_n": self.force_peak_n,
            "force_mean_n": self.force_mean_n,
            "equivalent_magnet_force_n": self.equivalent_magnet_force_n,
            "min_air_gap_m": self.min_air_gap_m,
            "hammering": self.hammering,
            "first_contact_s": self.first_contact_s,
            "electrical_power_w": self.electrical_power_w,
            "copper_loss_w": self.copper_loss_w,
            "flux_density_peak_t": self.flux_density_peak_t,
            "vibration_frequency_hz": self.vibration_frequency_hz,
            "accelerations": dict(self.accelerations),
            "floor_forces": dict(self.floor_forces),
        }


def firing_phase(waveform: str, firing_angle_rad: float) -> float:
    """Phase of ``V = U cos(phase)`` at which the coil starts conducting (rad).

    Half-wave: ``alpha`` after the rising zero crossing (phase ``-pi/2``); full-wave: 0 (no
    switching, any origin).
    """
    return -0.5 * math.pi + firing_angle_rad if waveform == "half_wave" else 0.0


def _phi_weights(z: np.ndarray):
    """``exp(-z)``, ``p1 = int_0^1 e^{-z(1-s)} ds``, ``p2 = int_0^1 s e^{-z(1-s)} ds``.

    Series for small ``z``, where the closed forms cancel.
    """
    small = z < 1e-3
    zs = np.where(small, 1.0, z)
    p1 = np.where(small, 1.0 - z / 2.0 + z * z / 6.0, -np.expm1(-zs) / zs)
    p2 = np.where(small, 0.5 - z / 6.0 + z * z / 24.0, (1.0 - p1) / zs)
    return np.exp(-z), p1, p2


def step_coefficients(coil: Coil, voltage: np.ndarray, gap: np.ndarray):
    """``(beta, v_start, v_end)`` of each step m (sample m to m + 1, cyclic), arrays of n.

    ``beta = R (a/mu_r + u) / k`` (1/s) at the mean reluctance of the step's two ends (gap
    clamped at the stop), the voltage (V) at its two ends: within the step the voltage is
    linear and ``d lambda/dt = V - beta lambda``.
    """
    reluctance = coil.iron_length_m + np.maximum(gap, coil.gap_stop_m)
    beta = coil.resistance_ohm * reluctance / coil.k                    # 1/s
    return 0.5 * (beta + np.roll(beta, -1)), voltage, np.roll(voltage, -1)


def flux_within_steps(beta: np.ndarray, v_start: np.ndarray, v_end: np.ndarray,
                      step_s: float, flux_start: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """The exact flux linkage (Wb) at fractions ``fraction`` (shape (n, g)) of each step.

    ``lambda(s h) = e^{-beta s h} lambda_m + s h (V_m (p1 - p2) + V(s) p2)`` with the weights
    of ``_phi_weights`` at ``beta s h``: the step of :func:`flux_over_period` cut at s.
    """
    decay, p1, p2 = _phi_weights(beta[:, None] * step_s * fraction)
    v_s = v_start[:, None] + fraction * (v_end - v_start)[:, None]
    return (decay * flux_start[:, None]
            + step_s * fraction * (v_start[:, None] * (p1 - p2) + v_s * p2))


def flux_over_period(coil: Coil, voltage: np.ndarray, gap: np.ndarray, step_s: float,
                     rectified: bool) -> np.ndarray:
    """Periodic flux linkage of one coil at the samples for a known periodic gap (Wb).

    ``voltage`` and ``gap`` are the n samples of one period, the first at the firing instant
    (V, m). The steps use the mean reluctance of their two ends (gap clamped at the stop) and a
    voltage linear in between.

    Rectified (half-wave), the coil starts at ``lambda = 0`` at the firing instant and conducts
    until ``lambda`` returns to zero, then stays off to the next firing, at any ``L/R``: a
    switch that passes only a positive current cannot conduct through a whole period against
    a voltage of zero mean (over a period of conduction ``R mean(i) = mean(V) = 0`` with
    ``i > 0``), so the extinction comes within the period, in its last step for a very long
    ``L/R``. (Issue 25 item 16: with the extinction in the last step the periodic map of a
    continuous conduction was taken, whose flux swings negative: a coil without its diode.)
    The full-wave supply gets the periodic initial flux from the linear period map,
    ``lambda_0 = B / (1 - P)``: its DC flux decays over ``L/R``, and a coil whose decay over a
    period ``1 - P`` is below :data:`MIN_FULL_WAVE_DECAY` is refused (the map is singular to
    double precision: ``coil_resistance=1e-15`` gave NaN and a raw ValueError).

    Raises
    ------
    FeederConfigError
        For the full-wave supply and a coil of ``L/R`` beyond ``1 / MIN_FULL_WAVE_DECAY``
        periods.
    """
    beta_step, v0, v1 = step_coefficients(coil, voltage, gap)
    decay, p1, p2 = _phi_weights(beta_step * step_s)
    drive = step_s * (v0 * (p1 - p2) + v1 * p2)
    log_decay = -beta_step * step_s
    if not rectified and -float(np.sum(log_decay)) < MIN_FULL_WAVE_DECAY:
        from feeder_model.core.errors import FeederConfigError
        tau = coil.time_constant(coil.air_gap_m)
        raise FeederConfigError(
            f"coil_resistance={coil.resistance_ohm!r}: L/R = {tau:.3g} s is more than "
            f"{1.0 / MIN_FULL_WAVE_DECAY:.0e} supply periods; the full-wave steady state, whose "
            "DC flux decays over L/R, is not resolvable in double precision")
    if -float(np.sum(log_decay)) < MAX_VECTOR_DECAY:
        return _flux_vectorized(log_decay, drive, rectified)
    return _flux_stepped(decay.tolist(), drive.tolist(), rectified)


#: Largest decay exponent int beta dt over a period solved in closed form (vectorized); a
#: coil whose L/R is shorter steps sample by sample (exp would overflow).
MAX_VECTOR_DECAY = 600.0
#: Least decay exponent int beta dt over a period of a full-wave coil: below it the period
#: map's ``1 - P`` is within the rounding of its drive (~1e-15 of the flux) by a factor 1e-7.
MIN_FULL_WAVE_DECAY = 1e-8


def _flux_vectorized(log_decay: np.ndarray, drive: np.ndarray, rectified: bool) -> np.ndarray:
    """``lambda_{m+1} = a_m lambda_m + b_m`` in closed form.

    ``lambda_m = P_m (lambda_0 + sum_{j<m} b_j / P_{j+1})`` with ``P_m = prod_{j<m} a_j``.
    """
    n = drive.shape[0]
    log_p = np.concatenate(([0.0], np.cumsum(log_decay)))            # log P_m, m = 0..n
    partial = np.concatenate(([0.0], np.cumsum(drive * np.exp(-log_p[1:]))))
    p = np.exp(log_p)
    forced = p * partial                                              # lambda_m from 0
    if rectified:
        out = forced[:n].copy()
        off = np.flatnonzero(out[1:] <= 0.0)
        if off.size:
            out[off[0] + 1:] = 0.0
        return out
    lam0 = forced[n] / -math.expm1(log_p[n])
    return forced[:n] + lam0 * p[:n]


def _flux_stepped(a_list, b_list, rectified: bool) -> np.ndarray:
    """The same recursion sample by sample (any decay)."""
    n = len(a_list)
    out = [0.0] * n
    lam = 0.0
    if rectified:
        for m in range(n - 1):
            lam = a_list[m] * lam + b_list[m]
            if lam <= 0.0:
                break
            out[m + 1] = lam
        return np.array(out)
    # Full-wave: lambda_n = P lambda_0 + B is linear; the periodic lambda_0 is B / (1 - P);
    # then the period once more from it.
    product, lam = 1.0, 0.0
    for m in range(n):
        lam = a_list[m] * lam + b_list[m]
        product *= a_list[m]
    lam = lam / (1.0 - product)
    out[0] = lam
    for m in range(n - 1):
        lam = a_list[m] * lam + b_list[m]
        out[m + 1] = lam
    return np.array(out)


#: Gauss-Legendre points of the power integrals within each (sub)step.
GAUSS_POINTS = 8
#: Largest ``beta h`` of one Gauss sub-interval: steps of a coil whose L/R is shorter than a
#: quarter step are cut into sub-intervals (the integrand's exponential resolved).
MAX_SUBSTEP_DECAY = 4.0


def _extinction_fraction(beta: float, v_start: float, v_end: float, step_s: float,
                         flux_start: float) -> float:
    """The fraction of a step at which the flux linkage starting at ``flux_start`` >= 0
    returns to zero (1 when it does not within the step, a rounding of the last step).

    From ``lambda = 0`` (a firing at the step's start) the root is searched from 1e-9 of the
    step: the flux is positive just after a firing into a positive voltage (0 else).
    """
    from scipy.optimize import brentq

    def flux(s):
        decay, p1, p2 = (float(w) for w in _phi_weights(np.array(beta * step_s * s)))
        return (decay * flux_start + step_s * s * (v_start * (p1 - p2)
                                                   + (v_start + s * (v_end - v_start)) * p2))

    if flux(1.0) > 0.0:
        return 1.0
    low = 0.0 if flux_start > 0.0 else 1e-9
    if flux(low) <= 0.0:
        return 0.0
    return float(brentq(flux, low, 1.0, xtol=1e-15))


def conduction_fractions(coil: Coil, voltage: np.ndarray, gap: np.ndarray, step_s: float,
                         flux: np.ndarray, rectified: bool) -> np.ndarray:
    """The fraction of each step during which the coil conducts (n values in [0, 1]).

    Full-wave: every step whole. Half-wave: the steps up to the extinction whole, the
    extinction's step up to the zero of the flux linkage, the rest 0 (the coil off).
    """
    n = flux.shape[0]
    fractions = np.ones(n)
    if not rectified:
        return fractions
    zero = np.flatnonzero(flux[1:] <= 0.0)
    last = int(zero[0]) if zero.size else n - 1               # the step of the extinction
    beta, v0, v1 = step_coefficients(coil, voltage, gap)
    fractions[last] = _extinction_fraction(float(beta[last]), float(v0[last]),
                                           float(v1[last]), step_s, float(flux[last]))
    fractions[last + 1:] = 0.0
    return fractions


def period_energies(coil: Coil, voltage: np.ndarray, gap: np.ndarray, step_s: float,
                    flux: np.ndarray, rectified: bool):
    """``(electrical, copper)``: ``int V i dt`` and ``int R i^2 dt`` of one coil over the
    period (J), integrated exactly per step as the flux linkage is.

    Within a step (to the extinction for the half-wave supply) the flux linkage is the exact
    solution of :func:`flux_within_steps` and ``i = lambda beta / R``; Gauss-Legendre
    quadrature of those smooth integrands (:data:`GAUSS_POINTS` points, sub-intervals of
    ``beta h`` <= :data:`MAX_SUBSTEP_DECAY`) is exact to rounding. Over a step ``V i - R i^2 =
    (beta / 2R) d(lambda^2)/dt``: the difference of the two is the work of the magnet's
    force, so ``electrical >= copper`` up to the mechanics. (Issue 25 item 15: the sample
    means of ``V i`` and ``i^2`` put the electrical power below the copper loss from a
    firing angle of ~145 deg, negative from ~177 deg, where the conduction spans a few
    samples.)
    """
    ends = conduction_fractions(coil, voltage, gap, step_s, flux, rectified)
    on = ends > 0.0
    if not on.any():  # no step conducts (0 V, a firing angle of 180 deg): no current, no work
        return 0.0, 0.0
    beta, v0, v1 = (x[on] for x in step_coefficients(coil, voltage, gap))
    ends, flux = ends[on], flux[on]
    substeps = int(min(256, max(1, math.ceil(float(np.max(beta)) * step_s
                                              / MAX_SUBSTEP_DECAY))))
    nodes, weights = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    fraction = ((np.arange(substeps)[:, None] + 0.5 * (nodes + 1.0)) / substeps).ravel()
    weight = np.tile(0.5 * weights / substeps, substeps)
    s = ends[:, None] * fraction[None, :]                                  # (n, g)
    lam = flux_within_steps(beta, v0, v1, step_s, flux, s)
    current = lam * (beta / coil.resistance_ohm)[:, None]
    v_s = v0[:, None] + s * (v1 - v0)[:, None]
    dt = step_s * ends[:, None] * weight[None, :]
    return (float(np.sum(dt * v_s * current)),
            float(np.sum(dt * coil.resistance_ohm * current * current)))


class _PeriodicProblem:
    """The fixed point ``gap -> gap`` of one drive (see the module docstring)."""

    def __init__(self, model, coil: Coil, frequency_hz: float, voltage_v: float, waveform: str,
                 firing_angle_deg: float, samples: int = SAMPLES_PER_PERIOD):
        self.coil = coil
        self.n = samples
        self.rectified = waveform == "half_wave"
        omega = TWO_PI * frequency_hz
        self.step = 1.0 / (frequency_hz * samples)
        phase0 = firing_phase(waveform, math.radians(firing_angle_deg))
        self.time = (phase0 / omega) + np.arange(samples) * self.step
        self.voltage = voltage_v * np.cos(omega * self.time)
        basis = model.basis
        harmonics = np.arange(samples // 2 + 1)
        omega_k = omega * harmonics
        # Response per newton of one magnet: q = gain @ (1 / D(k w)) F_k (4 coordinates)
        inverse = 1.0 / basis.modal_denominators(omega_k)               # (nb, 3)
        self.response = basis.modal_gain @ inverse.T                    # (4, nb)
        self.response[:, -1] = 0.0   # Nyquist bin: no real harmonic
        # Q of the rigid coordinates (zb, theta_b, zp): the magnets act between base and
        # support, so a flexible bowl's coordinates (zeros in Q) do not close the gap
        direction = np.asarray(basis.excitation)[:3] / model.params.magnet_count
        self.closure = direction @ self.response[:3]                    # (nb,)
        self.omega_k = omega_k

    def force(self, gap: np.ndarray):
        flux = flux_over_period(self.coil, self.voltage, gap, self.step, self.rectified)
        return flux, flux * flux / (2.0 * self.coil.k)

    def __call__(self, gap: np.ndarray) -> np.ndarray:
        _, force = self.force(gap)
        spectrum = np.fft.rfft(force)
        return self.coil.air_gap_m - np.fft.irfft(spectrum * self.closure, n=self.n)

    def solve(self):
        """Anderson-accelerated fixed point; ``(gap, iterations, converged)``."""
        coil = self.coil
        tolerance = GAP_TOLERANCE * coil.air_gap_m
        x = np.full(self.n, coil.air_gap_m)
        g = self(x)
        xs, gs = [x], [g]
        for iteration in range(1, MAX_ITERATIONS + 1):
            residual = g - x
            if np.max(np.abs(residual)) <= tolerance:
                return g, iteration, True
            if len(xs) > 1:
                f_hist = np.array([gg - xx for xx, gg in zip(xs, gs)])   # (m, n)
                d_f = np.diff(f_hist, axis=0)
                d_g = np.diff(np.array(gs), axis=0)
                gamma, *_ = np.linalg.lstsq(d_f.T, residual, rcond=None)
                x = g - gamma @ d_g
            else:
                x = g
            if not np.all(np.isfinite(x)):
                break
            g = self(x)
            xs.append(x)
            gs.append(g)
            if len(xs) > ANDERSON_MEMORY + 1:
                xs.pop(0)
                gs.pop(0)
        return g, MAX_ITERATIONS, False

    def solution(self) -> PeriodicSupplySolution:
        gap_guess, iterations, converged = self.solve()
        flux, force = self.force(gap_guess)
        spectrum = np.fft.rfft(force)
        gap = self.coil.air_gap_m - np.fft.irfft(spectrum * self.closure, n=self.n)
        displacement = np.fft.irfft(spectrum * self.response, n=self.n, axis=-1)
        velocity = np.fft.irfft(1j * self.omega_k * spectrum * self.response, n=self.n,
                                axis=-1)
        acceleration = np.fft.irfft(-(self.omega_k ** 2) * spectrum * self.response, n=self.n,
                                    axis=-1)
        reluctance = self.coil.iron_length_m + np.maximum(gap, self.coil.gap_stop_m)
        current = flux * reluctance / self.coil.k
        harmonics = spectrum * (2.0 / self.n)
        harmonics[0] *= 0.5
        electrical, copper = period_energies(self.coil, self.voltage, gap_guess, self.step,
                                             flux, self.rectified)
        return PeriodicSupplySolution(
            time_s=self.time, voltage_v=self.voltage, current_a=current, flux_linkage_wb=flux,
            force_n=force, air_gap_m=gap, displacement=displacement, velocity=velocity,
            acceleration=acceleration,
            force_harmonics=harmonics, iterations=iterations, converged=converged,
            electrical_energy_j=electrical, copper_energy_j=copper)


def periodic_supply_solution(model, frequency_hz: float, supply_voltage: float,
                             waveform: str = "half_wave", firing_angle_deg: float = 0.0,
                             samples: int = SAMPLES_PER_PERIOD) -> PeriodicSupplySolution:
    """The sampled period of the coupled steady state (checked inputs; see the module)."""
    from feeder_model.core.drive import check_frequency
    coil = coil_from_parameters(model.params)
    problem = _PeriodicProblem(model, coil, check_frequency(frequency_hz),
                               check_supply_voltage(supply_voltage),
                               check_supply_waveform(waveform),
                               check_firing_angle(firing_angle_deg), samples)
    return problem.solution()


def supply_steady_state(model, frequency_hz: float, supply_voltage: Optional[float] = None, *,
                        waveform: str = "half_wave", firing_angle_deg: float = 0.0,
                        check_startup: bool = False) -> SupplySteadyState:
    """Periodic steady state of a feeder fed by a supply voltage ``V = U cos(2 pi f t)``.

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    frequency_hz : float
        Supply frequency f (Hz).
    supply_voltage : float, optional
        Amplitude U (V); default the ``supply_voltage`` parameter.
    waveform : {"half_wave", "full_wave"}
        Series diode / thyristor, or bipolar AC.
    firing_angle_deg : float
        Thyristor delay after the rising zero crossing, in [0, 180) deg (half-wave; 0 = diode).
    check_startup : bool
        Also run from rest when the steady state does not hammer: the start-up of a lightly
        damped feeder switched on at full voltage overshoots its steady motion (up to about
        twofold) and may strike although the steady state does not (``hammering`` then says
        so). Costs a time-domain run (0.1-3 s); the default runs it only for a steady state
        that hammers, to time the first contact.

    Returns
    -------
    SupplySteadyState

    Raises
    ------
    FeederConfigError
        Without the coil parameters.
    DriveCommandError
        For a bad frequency, voltage, waveform or firing angle.
    """
    from feeder_model.core.drive import check_frequency
    coil = coil_from_parameters(model.params)
    f = check_frequency(frequency_hz)
    voltage = check_supply_voltage(model.params.supply_voltage if supply_voltage is None
                                   else supply_voltage)
    waveform = check_supply_waveform(waveform)
    alpha = check_firing_angle(firing_angle_deg)
    if waveform == "full_wave" and alpha != 0.0:
        from feeder_model.core.errors import DriveCommandError
        raise DriveCommandError(f"firing_angle_deg={alpha!r}: the full-wave supply has no "
                                "thyristor (0 only)")
    solution = _PeriodicProblem(model, coil, f, voltage, waveform, alpha).solution()
    current, force, gap = solution.current_a, solution.force_n, solution.air_gap_m
    order = int(vibration_frequency_hz(waveform, 1.0))
    min_gap = float(np.min(gap))
    hammering = min_gap <= coil.gap_stop_m
    if not solution.converged and not hammering:
        raise SimulationError(
            f"supply_voltage={voltage!r}: no periodic steady state found at {f:g} Hz after "
            f"{solution.iterations} iterations")
    first_contact = None
    if hammering or check_startup:
        from feeder_model.electromagnet.transient import first_contact_from_rest
        first_contact = first_contact_from_rest(model, f, voltage, waveform, alpha,
                                                None if hammering else min_gap)
        hammering = hammering or first_contact is not None
    flux_density = float(np.max(np.abs(solution.flux_linkage_wb))) / (coil.turns
                                                                     * coil.pole_area_m2)
    saturated = coil.saturation_t is not None and flux_density > coil.saturation_t
    if saturated:
        warnings.warn(f"flux_density_peak_t={flux_density:.3g}: above saturation_flux_density "
                      f"({coil.saturation_t:g} T), the linear magnetic circuit does not hold",
                      RuntimeWarning, stacklevel=2)
    accelerations, floor_forces = _output_peaks(model, solution)
    n_e, period = coil.magnets, 1.0 / f
    return SupplySteadyState(
        frequency_hz=f, supply_voltage_v=voltage, waveform=waveform, firing_angle_deg=alpha,
        current_peak_a=float(np.max(current)) if waveform == "half_wave"
        else float(np.max(np.abs(current))),
        current_rms_a=math.sqrt(solution.copper_energy_j
                                / (coil.resistance_ohm * period)),
        force_peak_n=float(np.max(force)), force_mean_n=float(np.mean(force)),
        equivalent_magnet_force_n=float(abs(solution.force_harmonics[order])),
        min_air_gap_m=min_gap, hammering=bool(hammering), first_contact_s=first_contact,
        electrical_power_w=n_e * solution.electrical_energy_j / period,
        copper_loss_w=n_e * solution.copper_energy_j / period,
        flux_density_peak_t=flux_density, saturated=bool(saturated),
        vibration_frequency_hz=vibration_frequency_hz(waveform, f), accelerations=accelerations,
        floor_forces=floor_forces, converged=solution.converged)


def _output_peaks(model, solution: PeriodicSupplySolution):
    """Peaks over the period of the six accelerations and three floor forces of ``predict``."""
    g = model.geometry
    _, theta_b, _, _ = solution.displacement
    a_zb, a_tb, a_zp, a_tp = solution.acceleration
    signals = (a_zb, g.base_sensor_radius * a_tb, a_tb, a_zp, g.bowl_sensor_radius * a_tp, a_tp)
    accelerations = {key: float(np.max(np.abs(s))) for key, s in zip(ACCELERATION_KEYS, signals)}
    zb = solution.displacement[0]
    floor = (g.vertical_mount_stiffness * zb, g.tangential_mount_stiffness * theta_b,
             g.torsional_mount_stiffness * theta_b)
    floor_forces = {key: float(np.max(np.abs(s))) for key, s in zip(FLOOR_FORCE_KEYS, floor)}
    return accelerations, floor_forces
