"""Impact tests simulated independently of the package: repeated hammer hits, noise, leakage.

The 3-DOF equations ``M q'' + C q' + K q = Q f(t)`` of Mucchi et al. 2013 (eq. 12, coordinates
``q = (zb, theta_b, zp)``, ``theta_p = theta_b + a (zb - zp)`` by eq. 4) are built here from the
paper's parameters (Tables 1-3, restated in /work/shared/model-reference.md) and integrated
with :func:`scipy.signal.lsim` (state space, the force linear between samples): no code of
``feeder_model`` takes part, neither its matrices nor its modal integrator or FRFs. The
damping is the paper's modal damping, ``C = M Phi diag(2 zeta_j omega_j / m_j) Phi^T M``.

The reference modal values (natural frequencies, damping ratios, mode-shape ratios) come from
the same matrices by :func:`scipy.linalg.eigh`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal

#: The paper's feeders, bowl with spare parts (Tables 1-3): SI units, angles in degrees.
PAPER_FEEDERS = {
    "bfv": dict(mb=39.0, mp=24.0 + 5.1, jb=0.62, jp=0.75, ks=350e3, ns=4, nm=3, kmv=1.8e5,
                kmh=5.0e4, rm=0.155, rp=0.1605, phi_z=105.0, phi_t=6.0,
                zeta=(0.046, 0.048, 0.013)),
    "bft": dict(mb=104.0, mp=28.0 + 3.6, jb=2.15, jp=0.70, ks=566e3, ns=3, nm=3, kmv=1.8e5,
                kmh=4.9e4, rm=0.165, rp=0.188, phi_z=75.0, phi_t=4.0,
                zeta=(0.029, 0.014, 0.032)),
}


@dataclass(frozen=True)
class Reference:
    """Modal truth of a feeder: natural frequencies (Hz), damping ratios, mode shapes (rows
    zb, theta_b, zp, theta_p; columns modes 1-3, scaled to zb = 1)."""

    frequencies_hz: np.ndarray
    damping: tuple
    shapes: np.ndarray


def matrices(feeder: dict):
    """``M, K, C, a`` of eq. (12) from the paper's parameters (kg, N/m, N s/m; a in rad/m)."""
    p = feeder
    a = math.tan(math.radians(p["phi_z"])) / (p["rp"] * math.cos(math.radians(p["phi_t"])))
    jp = p["jp"]
    m = np.array([[p["mb"] + jp * a * a, jp * a, -jp * a * a],
                  [jp * a, p["jb"] + jp, -jp * a],
                  [-jp * a * a, -jp * a, p["mp"] + jp * a * a]])
    s = p["ns"] * p["ks"] / math.cos(math.radians(p["phi_z"])) ** 2
    k = np.array([[s + p["nm"] * p["kmv"], 0.0, -s],
                  [0.0, p["nm"] * p["kmh"] * p["rm"] ** 2, 0.0],
                  [-s, 0.0, s]])
    omega2, phi = scipy.linalg.eigh(k, m)
    omega = np.sqrt(omega2)
    modal_mass = np.einsum("ij,ik,kj->j", phi, m, phi)
    c = m @ phi @ np.diag(2 * np.asarray(p["zeta"]) * omega / modal_mass) @ phi.T @ m
    return m, k, c, a


def reference(feeder: dict) -> Reference:
    """The modal truth of ``feeder`` (see :class:`Reference`)."""
    m, k, _, a = matrices(feeder)
    omega2, phi = scipy.linalg.eigh(k, m)
    shapes = np.vstack([phi, phi[1] + a * (phi[0] - phi[2])])
    return Reference(np.sqrt(omega2) / (2 * math.pi), tuple(feeder["zeta"]), shapes / phi[0])


def hit_vector(feeder: dict, direction: str) -> np.ndarray:
    """Generalized force ``Q`` of a unit hammer force on the bowl: ``vertical`` (on zp),
    ``tangential`` at the spring radius (virtual work ``F rp d theta_p``, eq. 4) or
    ``oblique`` (45 deg between the two, on the bowl's rim)."""
    _, _, _, a = matrices(feeder)
    vertical = np.array([0.0, 0.0, 1.0])
    tangential = feeder["rp"] * np.array([a, 1.0, -a])
    return {"vertical": vertical, "tangential": tangential,
            "oblique": (vertical + tangential) / math.sqrt(2.0)}[direction]


def hammer_force(rate_hz, duration_s, first_s, spacing_s, hits, pulse_s, peak_n, seed):
    """Half-sine hammer pulses (N) sampled at ``rate_hz``: ``hits`` hits ``spacing_s`` apart from
    ``first_s``, each of a random height 0.7-1.3 x ``peak_n``."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * rate_hz))) / rate_hz
    force = np.zeros_like(t)
    for i in range(hits):
        t0 = first_s + i * spacing_s
        inside = (t >= t0) & (t <= t0 + pulse_s)
        force[inside] += peak_n * rng.uniform(0.7, 1.3) * np.sin(math.pi * (t[inside] - t0)
                                                                 / pulse_s)
    return t, force


def simulate(feeder: dict, t, force, direction="vertical", noise=0.005, seed=7,
             base_radius=0.155, bowl_radius=0.1605) -> dict:
    """Channels of an impact test: ``force`` (N) and the accelerations (m/s^2) base_vertical,
    bowl_vertical, base_tangential, bowl_tangential (angular acceleration times the sensor
    radius), each with Gaussian noise of ``noise`` x its RMS."""
    m, k, c, a = matrices(feeder)
    minv = np.linalg.inv(m)
    q = hit_vector(feeder, direction)
    state_a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ k, -minv @ c]])
    state_b = np.concatenate([np.zeros(3), minv @ q])[:, None]
    # outputs: q'' = -M^-1 K q - M^-1 C q' + M^-1 Q f, and theta_p'' from eq. (4)
    out_c, out_d = state_a[3:], state_b[3:]
    theta_p = np.array([[a, 1.0, -a]])
    out_c = np.vstack([out_c, theta_p @ out_c])
    out_d = np.vstack([out_d, theta_p @ out_d])
    _, y, _ = scipy.signal.lsim((state_a, state_b, out_c, out_d), force, t)
    accelerations = {"base_vertical": y[:, 0], "bowl_vertical": y[:, 2],
                     "base_tangential": base_radius * y[:, 1],
                     "bowl_tangential": bowl_radius * y[:, 3]}
    rng = np.random.default_rng(seed)
    channels = {"force": force}
    channels.update(accelerations)
    return {name: x + noise * np.sqrt(np.mean(x * x)) * rng.standard_normal(x.shape)
            for name, x in channels.items()}


def write_csv(t, channels: dict, path) -> Path:
    """``time [s]``, ``force [N]`` and the accelerations ``[m/s^2]``, as a lab's DAQ exports."""
    names = list(channels)
    header = ["time [s]"] + [f"{n} [{'N' if n == 'force' else 'm/s^2'}]" for n in names]
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(",".join(header) + "\n")
        np.savetxt(stream, np.column_stack([t] + [channels[n] for n in names]),
                   delimiter=",", fmt="%.9g")
    return Path(path)


def write_uff(t, channels: dict, path) -> Path:
    """The same channels as UFF dataset 58 time records (function type 1), ID line 1 the
    channel's name."""
    import pyuff
    path = Path(path)
    path.unlink(missing_ok=True)  # pyuff adds to an existing file
    uff = pyuff.UFF(str(path))
    dt = float(t[1] - t[0])
    for node, (name, data) in enumerate(channels.items(), start=1):
        uff.write_sets(pyuff.prepare_58(
            binary=0, id1=name, func_type=1, rsp_node=node, rsp_dir=3, ref_node=1, ref_dir=3,
            data=np.asarray(data, dtype=float), x=np.asarray(t), abscissa_spacing=1,
            abscissa_inc=dt, abscissa_spec_data_type=17,
            ordinate_spec_data_type=13 if name == "force" else 12,
            orddenom_spec_data_type=0), mode="add")
    return path
