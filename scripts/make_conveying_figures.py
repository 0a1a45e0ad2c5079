"""Figures of docs/conveying.md (docs/img/conveying_*.png) and the numbers quoted there.

    .venv/bin/python scripts/make_conveying_figures.py
"""

from __future__ import annotations

import cmath
import math
import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import feeder_model  # noqa: E402
from feeder_model.conveying.maps import conveying_map, plot_map  # noqa: E402
from feeder_model.conveying.solver import convey  # noqa: E402
from feeder_model.core.constants import STANDARD_GRAVITY as G  # noqa: E402

IMG = ROOT / "docs" / "img"


def figure(w, h):
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def phase_figure():
    """Velocity against the phase of the tangential motion relative to the vertical."""
    out = {}
    fig = figure(8, 4.5)
    ax = fig.subplots()
    for name, frequency in (("bfv", 50.0), ("bft", 48.0)):
        model = feeder_model.load(name, {"track_angle_deg": 3.0 if name == "bfv" else -3.0})
        p = model.params
        motion = model.convey(frequency).track_motion
        z, x = motion.vertical_m, motion.tangential_m
        # In the frame of a helix rising towards the conveying direction (the BFT's is the
        # mirror helix): the model's own phase there.
        own = motion.phase_deg if name == "bfv" else (motion.phase_deg + 180.0 + 180) % 360 - 180
        phases = np.linspace(-180, 180, 361)
        v = [convey(frequency, z, x * cmath.exp(1j * math.radians(ph)), track_angle_deg=3.0,
                    friction=p.friction_coefficient,
                    static_friction=p.static_friction_coefficient,
                    restitution=p.restitution).mean_velocity for ph in phases]
        v = np.array(v)
        line, = ax.plot(phases, v * 1e3, label=f"{name.upper()} amplitudes at {frequency:g} Hz")
        v_own = convey(frequency, z, x * cmath.exp(1j * math.radians(own)), track_angle_deg=3.0,
                       friction=p.friction_coefficient,
                       static_friction=p.static_friction_coefficient,
                       restitution=p.restitution).mean_velocity
        ax.plot([own], [v_own * 1e3], "o", color=line.get_color())
        ax.annotate(f"model's own phase {own:.2f} deg", (own, v_own * 1e3),
                    textcoords="offset points", xytext=(8, -14), fontsize=8,
                    color=line.get_color())
        best = int(np.argmax(v))
        out[name] = dict(z=z, x=x, own=own, v_own=v_own, best=phases[best], v_best=v[best],
                         v_minus10=float(np.interp(own - 10, phases, v)),
                         v_plus10=float(np.interp(own + 10, phases, v)),
                         v_plus30=float(np.interp(own + 30, phases, v)),
                         v_minus30=float(np.interp(own - 30, phases, v)))
    ax.axhline(0, color="grey", lw=0.6)
    ax.set_xlabel("phase of the tangential motion relative to the vertical [deg]")
    ax.set_ylabel("mean velocity up the track [mm/s]")
    ax.set_title("conveying velocity against the phase (amplitudes fixed; 3 deg helix, "
                 "mu 0.4/0.5, e 0.2)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "conveying_phase.png")
    return out


def stick_hop_figure():
    """v w / (g cos a) against Gamma: the model vs the no-slip theory; psi 30, alpha 3 deg."""
    psi, alpha = math.radians(30), math.radians(3)

    def theory(gamma):
        phi0 = math.asin(1 / gamma)
        f = lambda d: 1 / gamma + d * math.cos(phi0) - d * d / (2 * gamma) - math.sin(phi0 + d)
        d = 1e-3
        while f(d + 1e-3) > 0:
            d += 1e-3
        delta = brentq(f, d, d + 1e-3)
        return delta ** 2 * (1 / math.tan(psi) - math.tan(alpha)) / (4 * math.pi)

    def amplitudes(gamma, f=50.0):
        w = 2 * math.pi * f
        a = gamma * G * math.cos(alpha) / (w * w * math.sin(psi))
        ut, un = a * math.cos(psi), a * math.sin(psi)
        return (ut * math.sin(alpha) + un * math.cos(alpha),
                ut * math.cos(alpha) - un * math.sin(alpha))

    onset = math.sqrt(1 + math.pi ** 2)
    gammas = np.linspace(1.01, 5.0, 300)
    scale = lambda v: v * 2 * math.pi * 50 / (G * math.cos(alpha))
    fig = figure(8, 4.5)
    ax = fig.subplots()
    g_theory = gammas[gammas < onset]
    ax.plot(g_theory, [theory(g) for g in g_theory], "k-", lw=3, alpha=0.3,
            label="no-slip theory, flight < 1 period")
    for mu, e, style in ((1e5, 0.0, "C0-"), (0.4, 0.0, "C1-"), (0.4, 0.2, "C2-")):
        v = [scale(convey(50.0, *amplitudes(g), track_angle_deg=3.0, friction=mu,
                          restitution=e).mean_velocity) for g in gammas]
        ax.plot(gammas, v, style, lw=1, label=f"model, mu {mu:g}, e {e:g}")
    plateau = math.pi * (1 / math.tan(psi) - math.tan(alpha))
    ax.axhline(plateau, color="grey", ls=":", lw=1)
    ax.axvline(onset, color="grey", ls="--", lw=0.8)
    ax.axvline(math.sqrt(4 + math.pi ** 2), color="grey", ls="--", lw=0.8)
    ax.text(onset, 0.2, " flight = 1 period\n sqrt(1+pi^2)", fontsize=7)
    ax.text(math.sqrt(4 + math.pi ** 2), 1.2, " period 2\n sqrt(4+pi^2)", fontsize=7)
    ax.set_xlabel("throw number Gamma")
    ax.set_ylabel("v w / (g cos alpha)")
    ax.set_title("straight-line vibration at 30 deg to a 3 deg track, 50 Hz", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(IMG / "conveying_stick_hop.png")


def sweep_figure():
    model = feeder_model.load("bfv")
    result = conveying_map(model, (46.0, 52.0, 121), (150.0, 400.0, 6))
    plot_map(result, IMG / "conveying_bfv_sweep.png",
             title="BFV preset: conveying across the band (regimes of 400 N shaded)")


if __name__ == "__main__":
    numbers = phase_figure()
    for name, n in numbers.items():
        print(name, {k: round(v, 6) if isinstance(v, float) else v for k, v in n.items()})
    stick_hop_figure()
    sweep_figure()
