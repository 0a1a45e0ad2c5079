"""An independent reference of the feeder fed by a supply voltage: scipy's solve_ivp.

Written from the equations of the issue (not from feeder_model.electromagnet): the physical
coordinates q = (zb, theta_b, zp) with M, K of eq. 12 and C = M Phi diag(2 zeta w) Phi^T M,
the flux linkage lam of one coil, u = air_gap - Q.q / n_e, F = lam^2 / (2 mu0 N^2 S),
i = lam (a/mu_r + u) / (mu0 N^2 S), dlam/dt = V - R i, V = U cos(2 pi f t). Half-wave:
conduction from each firing instant (phase -pi/2 + alpha) to the zero of the current (an
event), the mechanics alone in between. Tight tolerances (rtol 1e-10).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

MU0 = 4e-7 * math.pi * (1.0 + 5.5e-10)   # CODATA 2018: 1.25663706212e-6 H/m


class Reference:
    def __init__(self, model, frequency_hz, voltage, waveform="half_wave", firing_angle_deg=0.0):
        p = model.params
        basis = model.basis
        self.M, self.K = np.array(basis.mass), np.array(basis.stiffness)
        # mass-normalized modes from the eigenproblem, here solved again with numpy
        w2, vecs = np.linalg.eig(np.linalg.solve(self.M, self.K))
        order = np.argsort(w2.real)
        w2, vecs = w2.real[order], vecs.real[:, order]
        vecs = vecs / np.sqrt(np.einsum("kj,kl,lj->j", vecs, self.M, vecs))
        wn = np.sqrt(w2)
        zeta = np.array(p.modal_damping)
        self.C = self.M @ vecs @ np.diag(2 * zeta * wn) @ vecs.T @ self.M
        self.Minv = np.linalg.inv(self.M)
        self.Q = np.array(basis.excitation)         # per newton of one magnet
        self.n_e = p.magnet_count
        self.k = MU0 * p.coil_turns ** 2 * p.pole_area
        self.ell = p.iron_path_length / p.iron_relative_permeability
        self.gap0, self.R = p.air_gap, p.coil_resistance
        self.stop = p.gap_stop or 0.0
        self.f, self.U = frequency_hz, voltage
        self.omega = 2 * math.pi * frequency_hz
        self.waveform = waveform
        self.fire_phase = -math.pi / 2 + math.radians(firing_angle_deg)
        self.alpha = firing_angle_deg

    def gap(self, q):
        return self.gap0 - self.Q @ q / self.n_e

    def rhs(self, t, y, on):
        q, v, lam = y[:3], y[3:6], y[6]
        force = lam * lam / (2 * self.k)
        acc = self.Minv @ (self.Q * force - self.C @ v - self.K @ q)
        dlam = 0.0
        if on:
            current = lam * (self.ell + self.gap(q)) / self.k
            dlam = self.U * math.cos(self.omega * t) - self.R * current
        return np.concatenate((v, acc, [dlam]))

    def run(self, t_end, t_eval_step=None, stop_at_contact=False, t0=0.0, y0=None, on=None):
        """Integrate from rest at t = 0, or from the state y0 = (q, q', lam) at t0 (conducting
        if ``on``); returns (t, y, first_contact or None)."""
        opts = getattr(self, "options", None) or dict(method="DOP853", rtol=1e-10, atol=1e-13)
        y0 = np.zeros(7) if y0 is None else np.asarray(y0, float)
        ts, ys = [np.array([t0])], [y0[:, None]]
        contact = lambda t, y, on: self.gap(y[:3]) - self.stop  # noqa: E731
        contact.terminal = stop_at_contact
        contact.direction = -1
        extinct = lambda t, y, on: y[6]  # noqa: E731
        extinct.terminal = True
        extinct.direction = -1
        first = None
        if on is None:
            on = self.waveform == "full_wave" or (self.alpha == 0.0)
        while t0 < t_end - 1e-15:
            if self.waveform == "full_wave":
                t1 = t_end
            elif on:
                t1 = t_end
            else:
                # next firing instant after t0
                n = math.floor((self.omega * t0 - self.fire_phase) / (2 * math.pi)) + 1
                t1 = min(t_end, (self.fire_phase + 2 * math.pi * n) / self.omega)
            events = [contact, extinct] if (on and self.waveform == "half_wave") else [contact]
            teval = None
            if t_eval_step:
                k0 = math.floor(t0 / t_eval_step) + 1
                k1 = math.floor(t1 / t_eval_step)
                teval = np.arange(k0, k1 + 1) * t_eval_step
                teval = np.append(teval[(teval > t0) & (teval < t1)], t1)
            sol = solve_ivp(self.rhs, (t0, t1), y0, args=(on,), events=events,
                            t_eval=teval, **opts)
            if sol.t_events[0].size and first is None:
                first = float(sol.t_events[0][0])
                if stop_at_contact:
                    ts.append(sol.t)
                    ys.append(sol.y)
                    return np.concatenate(ts), np.concatenate(ys, axis=1), first
            ts.append(sol.t)
            ys.append(sol.y)
            y0 = sol.y[:, -1].copy() if sol.t.size else y0
            if sol.status == 1 and len(sol.t_events) > 1 and sol.t_events[1].size:
                te = float(sol.t_events[1][0])
                y0 = sol.y_events[1][0].copy()
                y0[6] = 0.0
                t0, on = te, False
                continue
            t0 = t1 if sol.status != 1 else float(sol.t_events[0][0])
            y0 = sol.y[:, -1].copy() if sol.status != 1 else sol.y_events[0][0].copy()
            if self.waveform == "half_wave" and not on:
                on = True
        return np.concatenate(ts), np.concatenate(ys, axis=1), first


def period_energies(ref, t0, mechanical_state, options=None):
    """``(electrical, copper, damping)`` of one coil over one supply period from the firing
    instant ``t0`` (J): ``int V i dt``, ``int R i^2 dt`` and the mechanics' ``int v^T C v dt``
    (all magnets' force: divide by n_e for one coil's share), integrated as extra states of
    the ODE with the coil from ``lam = 0`` at ``t0`` to the zero of its current (an event),
    then off (half-wave), or over the whole period (full-wave, ``lam`` from the state).

    ``mechanical_state`` = (q, q') at ``t0`` (6 values), or 7 with ``lam`` for full-wave.
    """
    period = 1.0 / ref.f
    # a first step of 1e-7 of the period: a conduction shorter than the solver's first guess
    # (10 us at 179.9 deg) would else end below zero, the event then found at t0 itself
    opts = options or dict(method="DOP853", rtol=1e-11, atol=1e-16, first_step=1e-7 * period)

    def rhs(t, y, on):
        base = ref.rhs(t, y[:7], on)
        q, v, lam = y[:3], y[3:6], y[6]
        current = lam * (ref.ell + ref.gap(q)) / ref.k if on else 0.0
        volt = ref.U * math.cos(ref.omega * t)
        return np.concatenate((base, [volt * current, ref.R * current * current,
                                      v @ ref.C @ v]))

    y0 = np.concatenate((np.asarray(mechanical_state, float)[:6],
                         [mechanical_state[6] if len(mechanical_state) > 6 else 0.0],
                         [0.0, 0.0, 0.0]))
    extinct = lambda t, y, on: y[6]  # noqa: E731
    extinct.terminal = True
    extinct.direction = -1
    events = [extinct] if ref.waveform == "half_wave" else None
    sol = solve_ivp(rhs, (t0, t0 + period), y0, args=(True,), events=events, **opts)
    y = sol.y[:, -1]
    if sol.status == 1:   # extinct: the mechanics alone to the period's end
        y = sol.y_events[0][0].copy()
        y[6] = 0.0
        sol = solve_ivp(rhs, (float(sol.t_events[0][0]), t0 + period), y, args=(False,),
                        **opts)
        y = sol.y[:, -1]
    return float(y[7]), float(y[8]), float(y[9])
