"""Figures of docs/electromagnet.md (docs/img/electromagnet_*.png) and the numbers quoted there.

    .venv/bin/python scripts/make_electromagnet_figures.py

1. ``electromagnet_periods.png``: coil current, force of one magnet and air gap over two
   supply periods of the BFV at 230 V mains, 50 Hz, half-wave (diode) and thyristor at 60 and
   90 deg (steady state).
2. ``electromagnet_eq19.png``: the force of one magnet across the supply voltage: eq. 19 as
   printed (DC current U/R at the gap at rest) against the coupled, inductive result (peak
   and the harmonic at the vibration frequency), with the voltage where the armature strikes.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import feeder_model  # noqa: E402
from feeder_model.electromagnet import eq19_force  # noqa: E402
from feeder_model.electromagnet.steady_state import periodic_supply_solution  # noqa: E402

IMG = ROOT / "docs" / "img"


def figure(w, h):
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def periods_figure(model):
    fig = figure(8, 7)
    ax_i, ax_f, ax_g = fig.subplots(3, 1, sharex=True)
    f = 50.0
    voltage = model.params.supply_voltage
    for angle, style in ((0.0, "-"), (60.0, "--"), (90.0, ":")):
        s = periodic_supply_solution(model, f, voltage, firing_angle_deg=angle)
        # two periods from t = 0 (voltage peak): the samples start at the firing instant
        t = np.concatenate((s.time_s, s.time_s + 1 / f, s.time_s + 2 / f))
        order = np.argsort(t)
        keep = (t[order] >= 0) & (t[order] <= 2 / f)
        tt = t[order][keep] * 1e3

        def two(x):
            return np.tile(x, 3)[order][keep]
        label = "diode" if angle == 0 else f"thyristor {angle:g} deg"
        ax_i.plot(tt, two(s.current_a), style, label=label)
        ax_f.plot(tt, two(s.force_n), style, label=label)
        ax_g.plot(tt, two(s.air_gap_m) * 1e3, style, label=label)
    tt = np.linspace(0, 2 / f, 400)
    ax_v = ax_i.twinx()
    ax_v.plot(tt * 1e3, voltage * np.cos(2 * np.pi * f * tt), color="0.7", linewidth=0.8)
    ax_v.set_ylabel("supply voltage [V]", color="0.5")
    ax_i.set_ylabel("coil current [A]")
    ax_f.set_ylabel("force of one magnet [N]")
    ax_g.set_ylabel("air gap [mm]")
    ax_g.axhline(model.params.air_gap * 1e3, color="0.6", linewidth=0.8)
    ax_g.set_xlabel("time [ms] (t = 0 at the voltage peak)")
    ax_i.legend(fontsize=8, loc="upper right")
    ax_i.set_title(f"BFV, {voltage:g} V amplitude (230 V mains), 50 Hz half-wave: steady state",
                   fontsize=10)
    fig.tight_layout()
    fig.savefig(IMG / "electromagnet_periods.png")


def eq19_figure(model):
    fig = figure(8, 4.5)
    ax = fig.subplots()
    voltages = np.linspace(20.0, 700.0, 35)
    static = [eq19_force(model.params, u) for u in voltages]
    peak, first, strike = [], [], None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for u in voltages:
            r = model.supply_steady_state(50.0, float(u))
            peak.append(r.force_peak_n)
            first.append(r.equivalent_magnet_force_n)
            if r.hammering and strike is None:
                strike = u
    ax.semilogy(voltages, static, label="eq. 19 as printed (DC current U/R, gap at rest)")
    ax.semilogy(voltages, peak, label="coupled model: peak force")
    ax.semilogy(voltages, first, label="coupled model: harmonic at 50 Hz (magnet_force)")
    if strike is not None:
        ax.axvline(strike, color="0.4", linestyle="--", linewidth=0.9)
        ax.annotate("hammering", xy=(strike, 0.5), xycoords=("data", "axes fraction"),
                    xytext=(4, 0), textcoords="offset points", fontsize=8)
    ax.axvline(model.params.supply_voltage, color="0.7", linewidth=0.9)
    ax.set_xlabel("supply voltage amplitude U [V], 50 Hz half-wave")
    ax.set_ylabel("force of one magnet [N]")
    ax.set_title("BFV: the static eq. 19 against the inductive coil with its moving gap",
                 fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(IMG / "electromagnet_eq19.png")
    nominal = model.supply_steady_state(50.0)
    print(f"eq. 19 at {model.params.supply_voltage} V: "
          f"{eq19_force(model.params, model.params.supply_voltage):.0f} N; coupled peak "
          f"{nominal.force_peak_n:.0f} N, harmonic {nominal.equivalent_magnet_force_n:.0f} N; "
          f"first hammering voltage on the grid {strike} V")


if __name__ == "__main__":
    IMG.mkdir(parents=True, exist_ok=True)
    bfv = feeder_model.load("bfv")
    periods_figure(bfv)
    eq19_figure(bfv)
