"""Conveying across a drive band: velocity, feed rate and regime over frequency and force.

:func:`conveying_map` evaluates :meth:`FeederModel.convey` on a grid of drive frequencies
(and optionally magnet forces); :func:`write_csv` and :func:`plot_map` write it out (the
``feeder-model convey --sweep`` outputs). SI units; feed rates in parts per minute.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from feeder_model.conveying.solver import REGIMES, convey_feeder, track_parameters
from feeder_model.core.errors import ConveyingError

MAX_POINTS = 100_000


@dataclass(frozen=True, eq=False)
class ConveyingMap:
    """Conveying on a grid of drives.

    Attributes
    ----------
    frequency_hz : ndarray, shape (F,)
    magnet_force_n : ndarray, shape (A,)
    mean_velocity, feed_rate, throw_number, flight_fraction, slide_fraction : ndarray (A, F)
        m/s, parts/min, -, -, -; velocity and feed rate NaN where the parts run away (regime
        ``runaway``: no mean velocity).
    regime : ndarray of str, shape (A, F)
    period_cycles : ndarray of int, shape (A, F)
    """

    frequency_hz: np.ndarray
    magnet_force_n: np.ndarray
    mean_velocity: np.ndarray
    feed_rate: np.ndarray
    throw_number: np.ndarray
    flight_fraction: np.ndarray
    slide_fraction: np.ndarray
    regime: np.ndarray
    period_cycles: np.ndarray


def _grid(name: str, start: float, stop: float, points: int) -> np.ndarray:
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not (
            1 <= points <= MAX_POINTS):
        raise ConveyingError(f"{name} points={points!r}: must be an integer in [1, "
                             f"{MAX_POINTS}]")
    for label, value in (("start", start), ("stop", stop)):
        if not np.isfinite(value) or value <= 0:
            raise ConveyingError(f"{name} {label}={value!r}: must be finite and > 0")
    if stop < start:
        raise ConveyingError(f"{name} stop={stop!r}: must be >= start ({start!r})")
    return np.linspace(float(start), float(stop), int(points))


def conveying_map(model, frequencies: tuple, forces: Optional[tuple] = None) -> ConveyingMap:
    """Conveying over ``frequencies = (start, stop, points)`` (Hz) and optionally
    ``forces = (start, stop, points)`` (N per magnet; default the parameter magnet_force).

    Raises
    ------
    ConveyingError
        For a bad grid or a missing track parameter; DriveCommandError for a bad drive.
    """
    f = _grid("--sweep", *frequencies)
    a = (np.array([model.params.magnet_force]) if forces is None
         else _grid("--amplitude-sweep", *forces))
    track = track_parameters(model.params)
    shape = (a.size, f.size)
    out = {k: np.empty(shape) for k in ("mean_velocity", "feed_rate", "throw_number",
                                         "flight_fraction", "slide_fraction")}
    regime = np.empty(shape, dtype=object)
    period = np.empty(shape, dtype=int)
    for i, force in enumerate(a):
        for j, frequency in enumerate(f):
            r = convey_feeder(model, float(frequency), float(force), track)
            out["mean_velocity"][i, j] = math.nan if r.runaway else r.mean_velocity
            out["feed_rate"][i, j] = math.nan if r.runaway else r.feed_rate
            out["throw_number"][i, j] = r.throw_number
            out["flight_fraction"][i, j] = r.flight_fraction
            out["slide_fraction"][i, j] = r.slide_fraction
            regime[i, j] = r.regime
            period[i, j] = r.period_cycles
    return ConveyingMap(frequency_hz=f, magnet_force_n=a, regime=regime, period_cycles=period,
                        **out)


def _cell(value: float) -> str:
    """A CSV number; empty for NaN (a runaway has no velocity)."""
    return "" if math.isnan(value) else f"{value:.9g}"


def write_csv(result: ConveyingMap, path) -> Path:
    """One row per drive: ``frequency [Hz], magnet_force [N], mean_velocity [m/s], ...``
    (velocity and feed rate empty where the parts run away)."""
    path = Path(path)
    try:
        with path.open("w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(["frequency [Hz]", "magnet_force [N]", "mean_velocity [m/s]",
                             "feed_rate [parts/min]", "regime", "throw_number [-]",
                             "flight_fraction [-]", "slide_fraction [-]", "period_cycles [-]"])
            for i, force in enumerate(result.magnet_force_n):
                for j, frequency in enumerate(result.frequency_hz):
                    writer.writerow([f"{frequency:.9g}", f"{force:.9g}",
                                     _cell(result.mean_velocity[i, j]),
                                     _cell(result.feed_rate[i, j]), result.regime[i, j],
                                     f"{result.throw_number[i, j]:.9g}",
                                     f"{result.flight_fraction[i, j]:.9g}",
                                     f"{result.slide_fraction[i, j]:.9g}",
                                     int(result.period_cycles[i, j])])
    except OSError as exc:
        raise ConveyingError(f"{path}: cannot write the CSV: {exc.strerror or exc}") from None
    return path


REGIME_COLOURS = {"rest": "#dddddd", "sliding": "#cfe3f7", "hopping": "#f7dcc7",
                  "runaway": "#f4b6b6"}


def plot_map(result: ConveyingMap, path, title: str = "") -> Path:
    """PNG: velocity and feed rate against frequency (one line per force), regimes shaded.

    With several forces, a second panel maps the feed rate over frequency and force.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    several = result.magnet_force_n.size > 1
    fig = Figure(figsize=(8.0, 7.0 if several else 4.5), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if several else 1, 1, squeeze=False)[:, 0]
    ax = axes[0]
    f = result.frequency_hz
    codes = np.vectorize(REGIMES.index)(result.regime)
    shade_row = codes[-1]   # regimes of the largest force (or the only one)
    edges = np.concatenate(([f[0]], 0.5 * (f[1:] + f[:-1]), [f[-1]]))
    for k in range(f.size):
        ax.axvspan(edges[k], edges[k + 1], color=REGIME_COLOURS[REGIMES[shade_row[k]]],
                   lw=0)
    for i, force in enumerate(result.magnet_force_n):
        ax.plot(f, result.mean_velocity[i] * 1e3, lw=1.4,
                label=f"{force:.4g} N" if several else None, color="black" if not several
                else None)
    ax.set_xlabel("drive frequency [Hz]")
    ax.set_ylabel("mean velocity [mm/s]")
    ax.axhline(0.0, color="grey", lw=0.6)
    twin = ax.twinx()
    lo, hi = ax.get_ylim()
    moving = np.isfinite(result.mean_velocity[-1]) & (result.mean_velocity[-1] != 0.0)
    pitch_ratio = (result.feed_rate[-1] / result.mean_velocity[-1])[moving]
    if pitch_ratio.size:
        ratio = float(pitch_ratio[0]) * 1e-3   # parts/min per mm/s
        twin.set_ylim(lo * ratio, hi * ratio)
    twin.set_ylabel("feed rate [parts/min]")
    handles = [Patch(color=c, label=r) for r, c in REGIME_COLOURS.items()]
    if several:
        handles += ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="upper left", fontsize=8)
    ax.set_title(title or "conveying across the band (regimes of the largest force shaded)")
    if several:
        ax2 = axes[1]
        mesh = ax2.pcolormesh(f, result.magnet_force_n, result.feed_rate, shading="nearest",
                              cmap="viridis")
        fig.colorbar(mesh, ax=ax2, label="feed rate [parts/min]")
        ax2.contour(f, result.magnet_force_n, codes, levels=[0.5, 1.5], colors="white",
                    linewidths=0.8)
        ax2.set_xlabel("drive frequency [Hz]")
        ax2.set_ylabel("magnet force [N]")
        ax2.set_title("feed rate; white lines: onset of sliding and of hopping")
    fig.tight_layout()
    path = Path(path)
    try:
        fig.savefig(path, format="png")
    except OSError as exc:
        raise ConveyingError(f"{path}: cannot write the figure: {exc.strerror or exc}") from None
    return path
