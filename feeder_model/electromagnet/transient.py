"""The feeder fed by a supply voltage from rest: the coupled coil and mechanics in time.

State: the mass-normalized modal coordinates ``eta_j`` and their rates (the mechanics
``M q'' + C q' + K q = Q F`` of :mod:`feeder_model.dynamics.time_domain`, decoupled) and the
flux linkage ``lambda`` of one coil (every coil sees the same voltage and gap):

    eta_j'' + 2 zeta_j w_j eta_j' + w_j^2 eta_j = b_j F,    F = lambda^2 / (2 k),
    d lambda / dt = V(t) - R (a/mu_r + u) lambda / k,       u = air_gap - c . eta - s F,

``c_j`` the closure of mode j along the magnet's line of action (``Q`` of the rigid
coordinates over ``n_e``: a flexible bowl's coordinates have zeros in ``Q`` and do not close
the gap). The rigid feeder's three modes are all integrated (``s = 0``); with a flexible bowl
the modes up to :data:`COIL_BAND_HZ` and the validity limit (:class:`CoilModes`), the faster
ones taken quasi-statically, ``eta_j = b_j F / w_j^2`` (``s`` their static closure per
newton; in the outputs their displacements are static, their accelerations zero).

Classical fourth-order Runge-Kutta in plain floats (the three modes unrolled; any number in
lists), with a step below 1/:data:`STEPS_PER_PERIOD` of the supply period, 1/20 of the
fastest integrated mode's period and half the coil's time constant. The supply
``V = A(t) cos(phi(t))`` takes the soft start and schedules of
:mod:`feeder_model.dynamics.waveforms` (the envelope is a voltage here). Half-wave: the coil
starts conducting at the firing phase (``alpha`` after the rising zero crossing, located
inside the step, where the step is split) and stops when its current returns to zero (a
diode, ``alpha = 0``, conducts at once at t = 0 where V(0) > 0). The run stops at the first
contact of the armature with its stop (the time interpolated in the step): the model has no
impact law past it.

:class:`SupplyStepper` advances the same equations chunk by chunk for a live simulation
(``feeder_sim_node`` with ``drive_input: voltage``), the supply's frequency and amplitude
commanded between chunks. It does not stop at contact: the armature's strike on its stop is
a perfectly inelastic impact (restitution 0: the closing velocity along the magnet's line of
action is removed by an impulse along it, and the gap set back to ``gap_stop``); the armature
then rests on the stop while the force holds it there, and every new contact after a
separation counts as one strike.
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass
from typing import Optional

import numpy as np

from feeder_model.electromagnet.coil import coil_from_parameters

TWO_PI = 2.0 * math.pi
#: Steps per supply period at least (RK4 error below 1e-6 of the amplitudes).
STEPS_PER_PERIOD = 200
#: The run from rest for the first contact lasts this many of the slowest modal decay times
#: 1 / (zeta_j w_j) (the start-up transient is then below e^-5 = 0.7 % of its start).
DECAY_TIMES = 5.0


@dataclass(frozen=True, eq=False)
class SupplyRun:
    """Samples of a run from rest under a supply (arrays of one length n, SI).

    Attributes
    ----------
    time_s : ndarray
    modal : ndarray
        ``2 k`` rows: ``eta_1..k`` then ``eta_1..k'`` (mass-normalized modal coordinates of
        the integrated modes, :class:`CoilModes`: the rigid feeder's three, or a flexible feeder's up to
        :func:`coil_band_hz`).
    flux_linkage_wb, current_a, voltage_v, force_n, air_gap_m : ndarray
        One coil and one magnet.
    first_contact_s : float or None
        The armature reaching the stop (the run ends there), None without contact.
    modes : CoilModes
        The modes integrated (and those taken quasi-statically).
    """

    time_s: np.ndarray
    modal: np.ndarray
    flux_linkage_wb: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray
    force_n: np.ndarray
    air_gap_m: np.ndarray
    first_contact_s: Optional[float]
    modes: "CoilModes" = None


#: The coil's time domain integrates a flexible feeder's modes up to this frequency (Hz), and
#: not above the reduced bowl's validity limit; the modes above it (the bowl's kHz modes) are
#: taken quasi-statically (their static response to the force, in the gap and the outputs).
#: 2 kHz is the 40th harmonic of a 50 Hz supply: the coil's force has little content there,
#: and a mode at a few kHz would shrink the RK4 step (1/20 of its period) tenfold.
COIL_BAND_HZ = 2000.0


@dataclass(frozen=True, eq=False)
class CoilModes:
    """The mechanics of the coil's time domain: the modes it integrates, and the rest.

    Attributes
    ----------
    phi : ndarray, shape (c, k)
        The integrated modes, mass-normalized, in the model's coordinates (c = 3, or 3 + m
        with a flexible bowl).
    b : ndarray, shape (k,)
        Modal force per newton of one magnet, ``phi^T Q``.
    omega_n, zeta : ndarray, shape (k,)
        Their natural frequencies (rad/s) and damping ratios.
    closure : ndarray, shape (k,)
        The magnet's gap closure per unit modal coordinate (m): the magnets act between the
        base and the support, so only the rigid coordinates ``(zb, theta_b, zp)`` close it.
    static_closure : float
        Gap closure per newton of one magnet of the modes taken quasi-statically (m/N).
    kept, dropped : ndarray of int
        Indices into the model's modes: integrated, and taken quasi-statically.
    """

    phi: np.ndarray
    b: np.ndarray
    omega_n: np.ndarray
    zeta: np.ndarray
    closure: np.ndarray
    static_closure: float
    kept: np.ndarray
    dropped: np.ndarray


def coil_band_hz(model) -> float:
    """The highest mode the coil's time domain integrates (Hz): every mode of a rigid feeder;
    with a flexible bowl :data:`COIL_BAND_HZ`, at most the reduced model's validity limit."""
    if model.basis.flexible is None:
        return math.inf
    return min(COIL_BAND_HZ, float(model.validity_limit_hz))


def modal_data(model) -> CoilModes:
    """The :class:`CoilModes` of a model: its modes up to :func:`coil_band_hz` (the three
    lowest always), mass-normalized, with the force and gap terms of the module docstring."""
    basis = model.basis
    shapes = basis.coordinate_shapes / np.sqrt(basis.modal_masses)
    wn = np.asarray(basis.omega_n, dtype=float)
    zeta = np.asarray(basis.damping, dtype=float)
    excitation = np.asarray(basis.excitation, dtype=float)
    b_all = shapes.T @ excitation
    closure_all = (excitation[:3] / model.params.magnet_count) @ shapes[:3]
    frequencies = wn / TWO_PI
    kept_mask = frequencies <= coil_band_hz(model)
    kept_mask[np.argsort(frequencies)[:3]] = True
    kept, dropped = np.flatnonzero(kept_mask), np.flatnonzero(~kept_mask)
    static = float(np.sum(closure_all[dropped] * b_all[dropped] / wn[dropped] ** 2))
    return CoilModes(phi=shapes[:, kept], b=b_all[kept], omega_n=wn[kept], zeta=zeta[kept],
                     closure=closure_all[kept], static_closure=static, kept=kept,
                     dropped=dropped)


def max_step_s(modes: CoilModes, coil, max_frequency_hz: float) -> float:
    """The largest integration step (s): 1/:data:`STEPS_PER_PERIOD` of the supply period,
    1/20 of the fastest integrated mode's period and half the coil's shortest time
    constant."""
    beta_max = coil.resistance_ohm * (coil.iron_length_m + 2.0 * coil.air_gap_m) / coil.k
    return min(1.0 / (STEPS_PER_PERIOD * max_frequency_hz),
               TWO_PI / float(np.max(modes.omega_n)) / 20.0, 0.5 / beta_max)


def gap_function(modes: CoilModes, coil):
    """``gap(state) -> m``: the magnet's gap of a kernel state (``eta``, ``eta'``,
    ``lambda``)."""
    gap0, inv_2k = coil.air_gap_m, 0.5 / coil.k
    if len(modes.b) == 3 and not modes.dropped.size:
        c0, c1, c2 = (float(x) for x in modes.closure)
        return lambda st: gap0 - (c0 * st[0] + c1 * st[1] + c2 * st[2])
    c, k, s = modes.closure.tolist(), len(modes.b), modes.static_closure
    return lambda st: gap0 - sum(map(operator.mul, c, st[:k])) - s * st[-1] * st[-1] * inv_2k


def rk4_kernel(modes: CoilModes, coil):
    """One classical RK4 step of the coupled system (the module docstring's equations).

    Returns ``step(state, dt, v_start, v_mid, v_end, on) -> state``: ``state`` the list
    ``eta_1..k, eta_1..k', lambda``, the voltage at the step's start, middle and end (V),
    ``on`` whether the coil conducts (off: the flux linkage holds). Three modes (the rigid
    feeder) take an unrolled kernel; any other number ``_rk4_kernel_any``."""
    if len(modes.b) != 3 or modes.dropped.size:
        return _rk4_kernel_any(modes, coil)
    b0, b1, b2 = (float(x) for x in modes.b)
    c0, c1, c2 = (float(x) for x in modes.closure)
    wn, zeta = modes.omega_n, modes.zeta
    w0, w1, w2 = (float(x) ** 2 for x in wn)
    d0, d1, d2 = (2.0 * float(z) * float(w) for z, w in zip(zeta, wn))
    k, resistance = coil.k, coil.resistance_ohm
    ell, gap0, stop = coil.iron_length_m, coil.air_gap_m, coil.gap_stop_m
    inv_2k = 0.5 / k

    r_k = resistance / k

    def rates(e0, e1, e2, v0, v1, v2, lam, volt, on):
        """Accelerations of the modal coordinates and the flux linkage's rate."""
        gap = gap0 - (c0 * e0 + c1 * e1 + c2 * e2)
        force = lam * lam * inv_2k
        dl = (volt - r_k * (ell + (gap if gap > stop else stop)) * lam) if on else 0.0
        return (b0 * force - d0 * v0 - w0 * e0, b1 * force - d1 * v1 - w1 * e1,
                b2 * force - d2 * v2 - w2 * e2, dl)

    def step(state, dt, va, vm, vb, on):
        # classical RK4, unrolled: the positions' rates are the velocities
        e0, e1, e2, v0, v1, v2, lam = state
        half = 0.5 * dt
        p0, p1, p2, pl = rates(e0, e1, e2, v0, v1, v2, lam, va, on)
        u0, u1, u2 = v0 + half * p0, v1 + half * p1, v2 + half * p2
        q0, q1, q2, ql = rates(e0 + half * v0, e1 + half * v1, e2 + half * v2,
                               u0, u1, u2, lam + half * pl, vm, on)
        x0, x1, x2 = v0 + half * q0, v1 + half * q1, v2 + half * q2
        r0, r1, r2, rl = rates(e0 + half * u0, e1 + half * u1, e2 + half * u2,
                               x0, x1, x2, lam + half * ql, vm, on)
        y0, y1, y2 = v0 + dt * r0, v1 + dt * r1, v2 + dt * r2
        s0, s1, s2, sl = rates(e0 + dt * x0, e1 + dt * x1, e2 + dt * x2,
                               y0, y1, y2, lam + dt * rl, vb, on)
        sixth = dt / 6.0
        return [e0 + sixth * (v0 + 2.0 * u0 + 2.0 * x0 + y0),
                e1 + sixth * (v1 + 2.0 * u1 + 2.0 * x1 + y1),
                e2 + sixth * (v2 + 2.0 * u2 + 2.0 * x2 + y2),
                v0 + sixth * (p0 + 2.0 * q0 + 2.0 * r0 + s0),
                v1 + sixth * (p1 + 2.0 * q1 + 2.0 * r1 + s1),
                v2 + sixth * (p2 + 2.0 * q2 + 2.0 * r2 + s2),
                lam + sixth * (pl + 2.0 * ql + 2.0 * rl + sl)]

    return step


def _rk4_kernel_any(modes: CoilModes, coil):
    """:func:`rk4_kernel` for any number k of modal coordinates (lists of floats), the
    dropped modes' static closure ``s F`` in the gap."""
    b = modes.b.tolist()
    c = modes.closure.tolist()
    w2 = (modes.omega_n ** 2).tolist()
    d = (2.0 * modes.zeta * modes.omega_n).tolist()
    s = modes.static_closure
    k_modes = len(b)
    k, resistance = coil.k, coil.resistance_ohm
    ell, gap0, stop = coil.iron_length_m, coil.air_gap_m, coil.gap_stop_m
    inv_2k, r_k = 0.5 / k, resistance / k
    mul = operator.mul
    terms = list(zip(b, d, w2))

    def rates(e, v, lam, volt, on):
        """Accelerations of the modal coordinates and the flux linkage's rate."""
        force = lam * lam * inv_2k
        gap = gap0 - sum(map(mul, c, e)) - s * force
        dl = (volt - r_k * (ell + (gap if gap > stop else stop)) * lam) if on else 0.0
        return [bj * force - dj * vj - wj * ej
                for (bj, dj, wj), ej, vj in zip(terms, e, v)], dl

    def step(state, dt, va, vm, vb, on):
        e, v, lam = state[:k_modes], state[k_modes:2 * k_modes], state[-1]
        half = 0.5 * dt
        p, pl = rates(e, v, lam, va, on)
        u = [vj + half * aj for vj, aj in zip(v, p)]
        q, ql = rates([ej + half * vj for ej, vj in zip(e, v)], u, lam + half * pl, vm, on)
        x = [vj + half * aj for vj, aj in zip(v, q)]
        r, rl = rates([ej + half * uj for ej, uj in zip(e, u)], x, lam + half * ql, vm, on)
        y = [vj + dt * aj for vj, aj in zip(v, r)]
        z, zl = rates([ej + dt * xj for ej, xj in zip(e, x)], y, lam + dt * rl, vb, on)
        sixth = dt / 6.0
        return ([ej + sixth * (vj + 2.0 * (uj + xj) + yj)
                 for ej, vj, uj, xj, yj in zip(e, v, u, x, y)]
                + [vj + sixth * (pj + 2.0 * (qj + rj) + zj)
                   for vj, pj, qj, rj, zj in zip(v, p, q, r, z)]
                + [lam + sixth * (pl + 2.0 * (ql + rl) + zl)])

    return step


def grid_stepper(kernel, phase, envelope, h: float):
    """``rk4(state, m, s0, s1, on)``: the kernel's step from fraction ``s0`` to ``s1`` of
    step ``m`` of a grid of spacing ``h`` (s) with the supply's ``phase`` (rad) and
    ``envelope`` (V) at its points (lists; both linear within a step)."""

    def voltage_at(m: int, s: float) -> float:
        """V at fraction s of step m."""
        ph = phase[m] + s * (phase[m + 1] - phase[m])
        return (envelope[m] + s * (envelope[m + 1] - envelope[m])) * math.cos(ph)

    def rk4(state, m, s0, s1, on):
        return kernel(state, (s1 - s0) * h, voltage_at(m, s0), voltage_at(m, 0.5 * (s0 + s1)),
                      voltage_at(m, s1), on)

    return rk4


def supply_step(rk4, state, m: int, phase, on: bool, next_fire: float, rectified: bool):
    """Step ``m`` with the rectifier: ``(state, on, next_fire)`` after it.

    Half-wave: the step is split at the firing phase ``next_fire`` when it falls inside (the
    firing phase then moves on a period); the coil conducts from there, its flux linkage
    starting from zero if it was off or had returned to zero before the firing, and stops
    when its flux linkage (so its current) returns to zero.

    A coil whose ``L/R`` is much longer than the period (issue 25 item 16) reaches zero only
    just before the next rising zero crossing, almost tangentially: its flux linkage dips
    below zero for a time shorter than a step, which the check at the step's end alone
    misses (the coil then conducted through the firing, its flux drifting below the diode's:
    17 % off in the force's harmonics at 0.001 ohm). Splitting the step at the firing and
    clamping there catches it."""
    fired = False
    if rectified and phase[m + 1] >= next_fire:
        s = (next_fire - phase[m]) / (phase[m + 1] - phase[m])
        next_fire += TWO_PI
        state = rk4(state, m, 0.0, s, on)
        state[-1] = max(state[-1], 0.0)
        state = rk4(state, m, s, 1.0, True)
        on = fired = True
    else:
        state = rk4(state, m, 0.0, 1.0, on)
    if rectified and on and state[-1] <= 0.0:
        # Extinct, or (the step of a firing at a zero crossing of V) a rounding below zero:
        # the diode passes no negative current either way. The coil fired in this step stays
        # on: the next step's flux from zero decides.
        state[-1] = 0.0
        on = fired
    return state, on, next_fire


def run_from_rest(model, duration_s: float, sample_rate_hz: float, program, waveform: str,
                  firing_angle_deg: float, stop_at_contact: bool = True,
                  settled_gap=None) -> SupplyRun:
    """Integrate from rest at t = 0 (checked arguments; see the module docstring).

    ``program`` is a :class:`~feeder_model.dynamics.waveforms.DriveProgram` whose envelope is
    the voltage amplitude (V). ``settled_gap = (least_gap_m, tolerance_m, periods)``: stop
    early once the least gap of each of ``periods`` consecutive supply periods is within
    ``tolerance_m`` of the steady state's ``least_gap_m``.
    """
    coil = coil_from_parameters(model.params)
    modes = modal_data(model)
    size = len(modes.b)
    gap_of = gap_function(modes, coil)
    k = coil.k
    ell, gap0, stop = coil.iron_length_m, coil.air_gap_m, coil.gap_stop_m
    inv_2k = 0.5 / k
    rectified = waveform == "half_wave"
    fire = -0.5 * math.pi + math.radians(firing_angle_deg)

    total = int(math.floor(duration_s * sample_rate_hz * (1.0 + 1e-12))) + 1
    h_out = 1.0 / sample_rate_hz
    f_max = float(program.schedule.max_frequency_hz)
    h_max = max_step_s(modes, coil, f_max)
    sub = max(1, int(math.ceil(h_out / h_max)))
    h = h_out / sub
    steps = (total - 1) * sub
    grid = np.arange(steps + 1) * h
    phase = program.phase_at(grid).tolist()
    envelope = program.envelope_at(grid).tolist()

    rk4 = grid_stepper(rk4_kernel(modes, coil), phase, envelope, h)
    state = [0.0] * (2 * size + 1)
    on = (not rectified) or (firing_angle_deg == 0.0 and envelope[0] * math.cos(phase[0]) > 0.0)
    out = np.zeros((2 * size + 1, total))
    first_contact = None
    count = total
    gap_prev = gap0
    period_min, period_index, settled_periods = gap0, 0, 0
    # the next firing phase not yet reached (the thyristor fires once a period)
    next_fire = fire + TWO_PI * (math.floor((phase[0] - fire) / TWO_PI) + 1)
    for m in range(steps):
        state, on, next_fire = supply_step(rk4, state, m, phase, on, next_fire, rectified)
        gap = gap_of(state)
        if gap <= stop:
            first_contact = (m + (gap_prev - stop) / (gap_prev - gap)) * h
            if stop_at_contact:
                count = m // sub + 1
                break
        gap_prev = gap
        if (m + 1) % sub == 0:
            out[:, (m + 1) // sub] = state
        if settled_gap is not None:
            period_min = min(period_min, gap)
            index = int(phase[m + 1] // TWO_PI)
            if index > period_index:
                period_index = index
                close = abs(period_min - settled_gap[0]) <= settled_gap[1]
                settled_periods = settled_periods + 1 if close else 0
                period_min = gap
                if settled_periods >= settled_gap[2] and (m + 1) % sub == 0:
                    count = (m + 1) // sub + 1
                    break
    out = out[:, :count]
    time = np.arange(count) * h_out
    lam = out[-1]
    force = lam * lam * inv_2k
    gap = gap0 - modes.closure @ out[:size] - modes.static_closure * force
    current = lam * (ell + np.maximum(gap, stop)) / k
    sample_phase = program.phase_at(time)
    volt = program.envelope_at(time) * np.cos(sample_phase)
    return SupplyRun(time_s=time, modal=out[:2 * size], flux_linkage_wb=lam,
                     current_a=current, voltage_v=volt, force_n=force, air_gap_m=gap,
                     first_contact_s=first_contact, modes=modes)


def first_contact_from_rest(model, frequency_hz: float, supply_voltage: float, waveform: str,
                            firing_angle_deg: float,
                            steady_min_gap: Optional[float] = None) -> Optional[float]:
    """First contact (s) of a run from rest at a constant supply, None within the start-up.

    The run lasts :data:`DECAY_TIMES` slowest modal decay times (at least 20 periods), or
    ends once settled: the least gap of every supply period within 1 % of the travel of
    ``steady_min_gap`` (the steady state's) for 1.5 periods of the slowest mode.
    """
    from feeder_model.dynamics.waveforms import drive_program
    basis = model.basis
    wn = np.asarray(basis.omega_n, dtype=float)
    zeta = np.asarray(basis.damping, dtype=float)
    duration = max(20.0 / frequency_hz, DECAY_TIMES * float(np.max(1.0 / (zeta * wn))))
    program = drive_program("sine", frequency_hz, supply_voltage)
    rate = STEPS_PER_PERIOD * frequency_hz
    settled = None
    if steady_min_gap is not None:
        coil = coil_from_parameters(model.params)
        tolerance = 0.01 * max(coil.air_gap_m - steady_min_gap, 1e-9)
        periods = max(3, int(math.ceil(1.5 * frequency_hz * TWO_PI / float(np.min(wn)))))
        settled = (steady_min_gap, tolerance, periods)
    return run_from_rest(model, duration, rate, program, waveform, firing_angle_deg,
                         settled_gap=settled).first_contact_s


def modal_parts(model, modes: CoilModes, modal: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The rows :meth:`~feeder_model.dynamics.time_domain.ModalIntegrator.outputs` takes
    (``Re y_j, Im y_j`` of every mode of the model, then the force) from the integrated
    modes' ``eta, eta'`` (``modal``, 2 k rows) and the force of one magnet (N): the modes
    taken quasi-statically at ``eta_j = b_j F / omega_j^2``, ``eta_j' = 0`` (so their
    accelerations are zero and their displacements static)."""
    basis = model.basis
    wn = np.asarray(basis.omega_n, dtype=float)
    zeta = np.asarray(basis.damping, dtype=float)
    count, n = wn.shape[0], force.shape[0]
    k = len(modes.b)
    eta, eta_dot = np.zeros((count, n)), np.zeros((count, n))
    eta[modes.kept], eta_dot[modes.kept] = modal[:k], modal[k:2 * k]
    if modes.dropped.size:
        shapes = basis.coordinate_shapes / np.sqrt(basis.modal_masses)
        b = shapes.T[modes.dropped] @ np.asarray(basis.excitation, dtype=float)
        eta[modes.dropped] = (b / wn[modes.dropped] ** 2)[:, None] * force[None, :]
    wd = wn * np.sqrt(1.0 - zeta * zeta)
    p = -zeta * wn + 1j * wd
    y = (eta_dot - np.conj(p)[:, None] * eta) / (2j * wd)[:, None]
    parts = np.empty((2 * count + 1, n))
    parts[0:2 * count:2], parts[1:2 * count:2], parts[2 * count] = y.real, y.imag, force
    return parts


@functools.lru_cache(maxsize=None)
def _supply_result_class():
    """The result class, made on first use: time_domain imports scipy.signal (seconds on a
    cold start), which the node's steady states and first contacts do not need."""
    from feeder_model.dynamics.time_domain import SimulationResult

    @dataclass(frozen=True, eq=False)
    class SupplySimulationResult(SimulationResult):
        """A run from rest under a supply voltage: :class:`SimulationResult` plus the coil.

        ``drive_force`` is the force of one magnet (N), ``drive_envelope`` the voltage
        amplitude (V) and

        Attributes
        ----------
        supply_voltage : ndarray
            Voltage across each coil (V).
        current : ndarray
            Current of one coil (A).
        air_gap : ndarray
            Gap of each magnet (m).
        first_contact_s : float or None
            The armature reaching ``gap_stop``: the run ends there (None: no contact).
        firing_angle_deg : float
        """

        supply_voltage: np.ndarray
        current: np.ndarray
        air_gap: np.ndarray
        first_contact_s: Optional[float]
        firing_angle_deg: float

    return SupplySimulationResult


def __getattr__(name):
    """``SupplySimulationResult``: the result type of :func:`simulate_supply` (a subclass of
    ``SimulationResult``), made on first access."""
    if name == "SupplySimulationResult":
        return _supply_result_class()
    raise AttributeError(name)


def simulate_supply(model, duration_s: float, sample_rate_hz: float, frequency_hz=None,
                    supply_voltage: Optional[float] = None, waveform: str = "half_wave",
                    firing_angle_deg: float = 0.0, ramp_s: float = 0.0, schedule=None,
                    progress=None):
    """Run from rest of a feeder whose coils are fed by a supply voltage.

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    duration_s, sample_rate_hz : float
        Length of the run (s) and output samples per second (the integration step is finer
        where needed: see the module docstring).
    frequency_hz : float or None
        Supply frequency (Hz); None when ``schedule`` gives it.
    supply_voltage : float, optional
        Voltage amplitude U (V); default the ``supply_voltage`` parameter. With a schedule
        its third column is the voltage amplitude (V).
    waveform : {"half_wave", "full_wave"}
    firing_angle_deg : float
        Thyristor delay after the rising zero crossing, [0, 180) deg.
    ramp_s : float
        Linear soft start of the voltage (s).
    schedule : DriveSchedule or None
        Also rows or a CSV path, as :func:`feeder_model.dynamics.waveforms.drive_program` takes them.
    progress : callable, optional
        Called once as ``progress(samples, samples)`` at the end.

    Returns
    -------
    SupplySimulationResult
        Signals up to the end of the run or the first contact.

    Raises
    ------
    FeederConfigError, DriveCommandError, SimulationError
        Without coil parameters; for a bad voltage, waveform, angle, duration, rate, ramp or
        schedule.
    """
    from feeder_model.core.errors import DriveCommandError, SimulationError
    from feeder_model.dynamics.time_domain import (MAX_DURATION_S, MAX_SAMPLES, ModalIntegrator,
                                                   _positive, _signals_from_rows,
                                                   check_sample_rate, sample_count)
    from feeder_model.dynamics.waveforms import drive_program
    from feeder_model.electromagnet.coil import (check_firing_angle, check_supply_voltage,
                                                 check_supply_waveform)
    coil_from_parameters(model.params)
    duration = _positive("duration_s", duration_s, MAX_DURATION_S, "s")
    rate = check_sample_rate(sample_rate_hz)
    try:
        voltage = check_supply_voltage(model.params.supply_voltage if supply_voltage is None
                                       else supply_voltage)
        waveform = check_supply_waveform(waveform)
        alpha = check_firing_angle(firing_angle_deg)
    except DriveCommandError as exc:
        raise SimulationError(str(exc)) from None
    if waveform == "full_wave" and alpha != 0.0:
        raise SimulationError(f"firing_angle_deg={alpha!r}: the full-wave supply has no "
                              "thyristor (0 only)")
    program = drive_program("sine", frequency_hz, voltage, ramp_s, schedule)
    if program.schedule.force_n.min() < 0:
        raise SimulationError("schedule: a supply voltage amplitude is negative")
    total = sample_count(duration, rate)
    if total > MAX_SAMPLES:
        raise SimulationError(f"duration_s={duration!r}, sample_rate_hz={rate!r}: {total} "
                              f"samples, more than {MAX_SAMPLES}")
    run = run_from_rest(model, duration, rate, program, waveform, alpha)
    if progress is not None:
        progress(len(run.time_s), total)
    integrator = ModalIntegrator(model, rate)
    rows = integrator.outputs(modal_parts(model, run.modes, run.modal, run.force_n))
    time = run.time_s
    return _signals_from_rows(
        time, rows, run.force_n, program.frequency_at(time), program.envelope_at(time),
        cls=_supply_result_class(), output_rows=integrator.output_rows,
        sample_rate_hz=rate, waveform=waveform,
        ramp_s=program.ramp_s, program=program,
        natural_frequencies_hz=tuple(model.natural_frequencies),
        supply_voltage=run.voltage_v, current=run.current_a, air_gap=run.air_gap_m,
        first_contact_s=run.first_contact_s, firing_angle_deg=alpha)


@functools.lru_cache(maxsize=None)
def _supply_signals_class():
    """:class:`~feeder_model.dynamics.time_domain.TimeSignals` plus the coil (made on first
    use, as the result class)."""
    from feeder_model.dynamics.time_domain import TimeSignals

    @dataclass(frozen=True, eq=False)
    class SupplySignals(TimeSignals):
        """Samples of a :class:`SupplyStepper` chunk: ``drive_force`` the force of one magnet
        (N), ``drive_envelope`` the voltage amplitude (V), and

        Attributes
        ----------
        phase_rad : ndarray
            Supply phase, ``V = U cos(phase)`` (rad, continuous).
        supply_voltage : ndarray
            Voltage across each coil (V).
        current : ndarray
            Current of one coil (A).
        air_gap : ndarray
            Gap of each magnet (m).
        """

        phase_rad: np.ndarray
        supply_voltage: np.ndarray
        current: np.ndarray
        air_gap: np.ndarray

    return SupplySignals


class SupplyStepper:
    """The feeder fed by a supply voltage, advancing chunk by chunk (the live simulation).

    The coupled coil and mechanics of :func:`run_from_rest` (same equations, same RK4 step)
    from rest at time 0, with the supply ``V = U cos(phase)`` whose frequency and amplitude
    move linearly over each chunk to the commanded values (phase-continuous), and an
    inelastic strike at the stop (see the module docstring).

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    sample_rate_hz : float
        Output samples per second (the integration step is finer where needed).
    frequency_hz : float
        Supply frequency at time 0 (Hz).
    supply_voltage : float
        Voltage amplitude at time 0 (V); 0 is the drive off.
    waveform : {"half_wave", "full_wave"}
    firing_angle_deg : float
        Thyristor delay after the rising zero crossing, [0, 180) deg (half-wave only).

    Raises
    ------
    FeederConfigError, DriveCommandError, SimulationError
        Without coil parameters; for a bad rate, frequency, voltage, waveform or angle.
    """

    def __init__(self, model, sample_rate_hz: float, frequency_hz: float,
                 supply_voltage: float = 0.0, waveform: str = "half_wave",
                 firing_angle_deg: float = 0.0):
        from feeder_model.core.drive import check_frequency
        from feeder_model.core.errors import DriveCommandError
        from feeder_model.dynamics.time_domain import check_sample_rate
        from feeder_model.electromagnet.coil import (check_firing_angle, check_supply_voltage,
                                                     check_supply_waveform)
        self._rate = check_sample_rate(sample_rate_hz)
        self._frequency = check_frequency(frequency_hz)
        self._voltage = check_supply_voltage(supply_voltage)
        self.waveform = check_supply_waveform(waveform)
        self.firing_angle_deg = check_firing_angle(firing_angle_deg)
        if self.waveform == "full_wave" and self.firing_angle_deg != 0.0:
            raise DriveCommandError(f"firing_angle_deg={self.firing_angle_deg!r}: the "
                                    "full-wave supply has no thyristor (0 only)")
        self._rectified = self.waveform == "half_wave"
        self._fire = -0.5 * math.pi + math.radians(self.firing_angle_deg)
        self._phase = 0.0
        self._next_fire = self._fire + TWO_PI * (math.floor(-self._fire / TWO_PI) + 1)
        self._index = 0
        self._state = None
        self._on = (not self._rectified) or self.firing_angle_deg == 0.0
        self._in_contact = False
        #: Strikes of the armature on its stop so far (contacts after a separation).
        self.strikes = 0
        #: Time of the first strike (s), None before it.
        self.first_contact_s: Optional[float] = None
        self._load(model)

    # ------------------------------------------------------------------ model
    def _load(self, model) -> None:
        from feeder_model.dynamics.time_domain import ModalIntegrator
        self._model = model
        self._coil = coil = coil_from_parameters(model.params)
        self._modes = modes = modal_data(model)
        self._kernel = rk4_kernel(modes, coil)
        self._gap_of = gap_function(modes, coil)
        self._size = size = len(modes.b)
        self._c = modes.closure.tolist()
        self._b = modes.b.tolist()
        self._cb = float(modes.closure @ modes.b)
        self._phi = modes.phi
        self._phi_t_mass = modes.phi.T @ model.basis.mass
        self._outputs = ModalIntegrator(model, self._rate)
        if self._state is None:
            self._state = [0.0] * (2 * size + 1)

    @property
    def model(self):
        """The model in force."""
        return self._model

    def set_model(self, model) -> None:
        """Swap the model (e.g. a new parts mass); ``q``, ``q'`` and the flux carry over."""
        size = self._size
        eta = np.array(self._state[:size])
        eta_dot = np.array(self._state[size:2 * size])
        q, q_dot = self._phi @ eta, self._phi @ eta_dot
        flux = self._state[-1]
        from feeder_model.dynamics.time_domain import _fit
        self._load(model)
        rows = self._phi.shape[0]
        q, q_dot = _fit(q, rows), _fit(q_dot, rows)
        self._state = ((self._phi_t_mass @ q).tolist() + (self._phi_t_mass @ q_dot).tolist()
                       + [flux])

    # ------------------------------------------------------------------ properties
    @property
    def sample_rate_hz(self) -> float:
        return self._rate

    @property
    def time_s(self) -> float:
        """Time of the current sample (s)."""
        return self._index / self._rate

    @property
    def phase_rad(self) -> float:
        """Supply phase at the current sample (rad, continuous)."""
        return self._phase

    @property
    def frequency_hz(self) -> float:
        return self._frequency

    @property
    def supply_voltage_v(self) -> float:
        """Voltage amplitude at the current sample (V)."""
        return self._voltage

    @property
    def magnet_force_n(self) -> float:
        """Force of one magnet at the current sample (N)."""
        return self._state[-1] ** 2 * 0.5 / self._coil.k

    @property
    def air_gap_m(self) -> float:
        """Gap at the current sample (m)."""
        return self._gap_of(self._state)

    # ------------------------------------------------------------------ stepping
    def advance(self, n_samples: int, frequency_hz: Optional[float] = None,
                supply_voltage: Optional[float] = None):
        """The next ``n_samples`` samples, frequency and voltage amplitude linear to the given
        end values (as :meth:`feeder_model.dynamics.time_domain.TimeStepper.advance`).

        Returns
        -------
        SupplySignals
            :class:`~feeder_model.dynamics.time_domain.TimeSignals` with the coil's
            ``phase_rad``, ``supply_voltage`` (V), ``current`` (A) and ``air_gap`` (m).

        Raises
        ------
        SimulationError, DriveCommandError
            For a bad count, frequency or voltage.
        """
        from feeder_model.core.drive import check_frequency
        from feeder_model.core.errors import SimulationError
        from feeder_model.dynamics.time_domain import MAX_SAMPLES
        from feeder_model.electromagnet.coil import check_supply_voltage
        if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) \
                or not 1 <= n_samples <= MAX_SAMPLES:
            raise SimulationError(f"n_samples={n_samples!r}: must be an integer in "
                                  f"[1, {MAX_SAMPLES}]")
        n = int(n_samples)
        f0 = self._frequency
        f1 = f0 if frequency_hz is None else check_frequency(frequency_hz)
        u0 = self._voltage
        u1 = u0 if supply_voltage is None else check_supply_voltage(supply_voltage)
        coil = self._coil
        sub = max(1, int(math.ceil((1.0 / self._rate) / max_step_s(self._modes, coil,
                                                                      max(f0, f1)))))
        steps = n * sub
        h = 1.0 / (self._rate * sub)
        span = n / self._rate
        tau = np.arange(steps + 1) * h
        frac = tau / span
        phase_grid = self._phase + TWO_PI * (f0 * tau + 0.5 * (f1 - f0) * tau * frac)
        phase = phase_grid.tolist()
        envelope = (u0 + (u1 - u0) * frac).tolist()
        gap0, stop = coil.air_gap_m, coil.gap_stop_m
        gap_of = self._gap_of
        release = stop + 1e-9 * gap0
        rectified = self._rectified
        state, on, next_fire = self._state, self._on, self._next_fire
        t_start = self._index / self._rate
        out = np.empty((len(state), n))

        rk4 = grid_stepper(self._kernel, phase, envelope, h)
        gap_prev = gap_of(state)
        for m in range(steps):
            state, on, next_fire = supply_step(rk4, state, m, phase, on, next_fire, rectified)
            gap = gap_of(state)
            if gap < stop:
                self._strike(state, gap, gap_prev, t_start, m, h)
                gap = stop
            elif self._in_contact and gap > release:
                self._in_contact = False
            gap_prev = gap
            if (m + 1) % sub == 0:
                out[:, (m + 1) // sub - 1] = state
        self._state, self._on, self._next_fire = state, on, next_fire
        self._index += n
        self._frequency, self._voltage = f1, u1
        self._phase = phase[-1]
        return self._signals(out, t_start, f0, f1, frac[sub::sub], phase_grid[sub::sub],
                             np.asarray(envelope[sub::sub]))

    def _strike(self, state: list, gap: float, gap_prev: float, t_start: float, m: int,
                h: float) -> None:
        """An inelastic strike at the stop (in place): the state back to the stop along
        ``b`` (the impulse's direction), the closing rate ``c . eta'`` removed; the first
        strike of a contact counted, the first contact's time interpolated in step ``m``
        (``h`` s long, from ``t_start`` s)."""
        c, b, k = self._c, self._b, self._size
        cb, stop = self._cb, self._coil.gap_stop_m
        shift = (gap - stop) / cb
        for j in range(k):
            state[j] += b[j] * shift
        closing = sum(c[j] * state[k + j] for j in range(k))
        if closing > 0.0:
            for j in range(k):
                state[k + j] -= b[j] * closing / cb
        if not self._in_contact:
            self._in_contact = True
            self.strikes += 1
            if self.first_contact_s is None:
                fraction = (gap_prev - stop) / (gap_prev - gap) if gap_prev > gap else 1.0
                self.first_contact_s = t_start + (m + fraction) * h

    def _signals(self, out: np.ndarray, t_start: float, f0: float, f1: float,
                 frac: np.ndarray, samples: np.ndarray, env: np.ndarray):
        """The signals of the samples ``out`` (2 k + 1 x n: the modal state and the flux)
        of a step that began at ``t_start`` s: the supply's phase ``samples``, envelope
        ``env`` and fraction ``frac`` of the ramp at each sample."""
        from feeder_model.dynamics.time_domain import _signals_from_rows
        coil, stop = self._coil, self._coil.gap_stop_m
        n = out.shape[1]
        time = t_start + np.arange(1, n + 1) / self._rate
        modes, lam = self._modes, out[-1]
        force = lam * lam * (0.5 / coil.k)
        gap = (coil.air_gap_m - modes.closure @ out[:self._size]
               - modes.static_closure * force)
        current = lam * (coil.iron_length_m + np.maximum(gap, stop)) / coil.k
        rows = self._outputs.outputs(modal_parts(self._model, modes, out[:-1], force))
        return _signals_from_rows(
            time, rows, force, f0 + (f1 - f0) * frac, env,
            cls=_supply_signals_class(), output_rows=self._outputs.output_rows,
            phase_rad=samples,
            supply_voltage=env * np.cos(samples), current=current, air_gap=gap)
