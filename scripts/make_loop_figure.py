#!/usr/bin/env python3
"""The README's figure of the virtual feeder and the reference controller (issue 12).

Runs :class:`feeder_model.control.virtual_feeder.VirtualFeeder` and
:class:`feeder_model.control.controller.Controller` in closed loop, in plain Python (what
tests/test_controller.py runs, and what the three nodes do over DDS): the BFV draining from
5.1 kg to 1.0 kg at 0.05 kg/s, target 10 m/s^2, band 45-56 Hz, max force 400 N, sensor noise
0.1 m/s^2, 90 s of feeder time. Plots amplitude, frequency (with f_res(t)(1 - offset), f_res(t)
the model's mode 3 for the true parts mass), force, and the load with its estimate; prints the
acceptance numbers.

    .venv/bin/python scripts/make_loop_figure.py [--out docs/img/loop_bfv.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import feeder_model  # noqa: E402
from feeder_model.control.closed_loop import (ACCEPTANCE_CONTROLLER,  # noqa: E402
                                              resonance_of_load, run_closed_loop)

OFFSET = ACCEPTANCE_CONTROLLER.resonance_offset


def run(duration_s: float = 90.0):
    """The acceptance case of the loop, with the model's resonance for the true load."""
    model = feeder_model.load("bfv")
    out, ctl = run_closed_loop(model, duration_s)
    out["f_res"] = resonance_of_load(model, out["parts_mass"])
    return out, ctl


def numbers(out, ctl) -> str:
    t = out["t"]
    search_end = np.flatnonzero(out["state"] == "searching")[-1]
    tracking = t >= t[np.flatnonzero(out["state"] == "tracking")[0]] + 1.0
    smooth = np.convolve(out["measured"], np.ones(50) / 50, mode="valid")[tracking[49:]]
    ferr = out["frequency"][tracking] / (out["f_res"][tracking] * (1 - OFFSET)) - 1.0
    err = np.abs(out["estimate"][tracking] - out["parts_mass"][tracking])
    return "\n".join([
        f"search: {ctl.resonance_found_hz:.3f} Hz, true {out['f_res'][search_end]:.3f} Hz",
        f"amplitude (true) {out['true'][tracking].min():.3f}..{out['true'][tracking].max():.3f}"
        f" m/s^2; measured 0.5 s means {smooth.min():.3f}..{smooth.max():.3f}",
        f"frequency error max {100 * np.max(np.abs(ferr)):.4f} % (f_res moves "
        f"{100 * (out['f_res'].max() / out['f_res'].min() - 1):.3f} %)",
        f"force max {out['force'].max():.1f} N",
        f"load estimate error median {np.median(err):.3f} kg, worst {err.max():.3f} kg"])


def plot(out, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = out["t"]
    fig, ax = plt.subplots(5, 1, figsize=(8.5, 10.5), sharex=True)
    ax[0].plot(t, out["measured"], lw=0.4, color="0.6", label="measured (lock-in, noise)")
    ax[0].plot(t, out["true"], lw=1.0, label="bowl amplitude (no noise)")
    ax[0].axhspan(9.7, 10.3, color="tab:green", alpha=0.15, label="target ±3 %")
    ax[0].set_ylabel("bowl vertical\nacceleration (m/s²)")
    ax[0].set_ylim(0, 12)
    ax[0].legend(loc="lower right", fontsize=8)
    ax[1].plot(t, out["frequency"], lw=1.0, label="drive frequency")
    ax[1].plot(t, out["f_res"] * (1 - OFFSET), "--", lw=1.0,
               label="f_res(t) (1 − 0.02), model mode 3")
    ax[1].plot(t, out["f_res"], ":", lw=1.0, label="f_res(t)")
    ax[1].set_ylabel("frequency (Hz)")
    ax[1].set_ylim(49.2, 54.8)
    ax[1].legend(loc="upper right", fontsize=8)
    track = t >= t[np.flatnonzero(out["state"] == "tracking")[0]]
    error = 100 * (out["frequency"] / (out["f_res"] * (1 - OFFSET)) - 1.0)
    held = 100 * (out["frequency"][track][0] / (out["f_res"] * (1 - OFFSET)) - 1.0)
    ax[2].plot(t[track], error[track], lw=1.0, label="drive vs f_res(t) (1 − 0.02)")
    ax[2].plot(t[track], held[track], "--", lw=1.0, label="a frequency held from the start")
    ax[2].axhspan(-0.1, 0.1, color="tab:green", alpha=0.15, label="±0.1 %")
    ax[2].set_ylabel("frequency\nerror (%)")
    ax[2].set_ylim(-0.35, 0.15)
    ax[2].legend(loc="lower left", fontsize=8)
    ax[3].plot(t, out["force"], lw=1.0)
    ax[3].set_ylabel("magnet force (N)")
    ax[4].plot(t, out["parts_mass"], lw=1.5, label="parts mass (truth)")
    ax[4].plot(t, out["estimate"], lw=1.0, label="estimate (phase at the drive)")
    ax[4].set_ylabel("parts mass (kg)")
    ax[4].set_xlabel("feeder time (s)")
    ax[4].legend(loc="upper right", fontsize=8)
    state = out["state"]
    for name, color in (("searching", "tab:orange"), ("starting", "tab:purple")):
        idx = np.flatnonzero(state == name)
        if idx.size:
            for a in ax:
                a.axvspan(t[idx[0]], t[idx[-1]], color=color, alpha=0.08)
            ax[0].text(0.5 * (t[idx[0]] + t[idx[-1]]), 11.2, name, ha="center", fontsize=8)
    fig.suptitle("BFV, virtual feeder + reference controller: 10 m/s², load 5.1 → 1.0 kg")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "loop_bfv.png")
    args = parser.parse_args(argv)
    out, ctl = run()
    print(numbers(out, ctl))
    plot(out, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
