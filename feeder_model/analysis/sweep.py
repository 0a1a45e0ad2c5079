"""Frequency sweeps: every response quantity across a band, the natural frequencies marked.

>>> import feeder_model
>>> from feeder_model.analysis import run_sweep
>>> result = run_sweep(feeder_model.load("bfv"), 40.0, 60.0, 2001)
>>> round(result.peaks["bowl_vertical"][0], 1)      # Hz: the peak sits at mode 3
52.0

The computation is the core's vectorized :meth:`~feeder_model.model.FeederModel.sweep` (one complex
(4, 3) x (3, N) product); a 100 000-point sweep takes a few milliseconds.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from feeder_model.analysis.errors import AnalysisError
from feeder_model.core.drive import check_frequency
from feeder_model.core.matrices import COORDINATE_UNITS, COORDINATES
from feeder_model.core.outputs import (ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS,
                                       FLOOR_FORCE_UNITS, Sweep)
from feeder_model.model import FeederModel

#: Largest number of points a sweep accepts (memory: ~200 bytes per point).
MAX_POINTS = 10_000_000


def frequency_grid(start_hz: float, stop_hz: float, points: int, log: bool = False) -> np.ndarray:
    """Drive frequencies from ``start_hz`` to ``stop_hz`` inclusive (Hz).

    Parameters
    ----------
    start_hz, stop_hz : float
        Band edges (Hz), valid drive frequencies with ``start_hz < stop_hz``.
    points : int
        Number of frequencies, >= 2.
    log : bool
        Logarithmic (geometric) spacing instead of linear.

    Raises
    ------
    DriveCommandError
        For an invalid band edge.
    AnalysisError
        For ``start_hz >= stop_hz`` or a bad number of points.
    """
    start = check_frequency(start_hz)
    stop = check_frequency(stop_hz)
    if not start < stop:
        raise AnalysisError(f"sweep band [{start:g}, {stop:g}] Hz: the start {start:g} Hz must "
                            f"be below the stop {stop:g} Hz")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)):
        raise AnalysisError(f"points={points!r}: must be an integer >= 2")
    if not 2 <= points <= MAX_POINTS:
        raise AnalysisError(f"points={points}: must be in [2, {MAX_POINTS}]")
    if log:
        grid = np.geomspace(start, stop, int(points))
    else:
        grid = np.linspace(start, stop, int(points))
    grid[0], grid[-1] = start, stop  # exact edges despite rounding
    return grid


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A sweep with its band, spacing, natural frequencies and peaks.

    Attributes
    ----------
    sweep : Sweep
        The core result: complex coordinates, zero-to-peak accelerations and floor forces.
    spacing : str
        ``"linear"`` or ``"log"``.
    modes_in_band : tuple of int
        Numbers (1-3) of the modes whose natural frequency lies in the band.
    mode_marker : ndarray of int, shape (N,)
        ``j`` on the row nearest to the natural frequency of mode ``j`` (for modes in the band),
        0 elsewhere.
    peaks : dict
        For each acceleration and floor-force key, ``(frequency_hz, value)`` of its largest
        value over the band.
    """

    sweep: Sweep
    spacing: str
    modes_in_band: tuple
    mode_marker: np.ndarray
    peaks: dict

    @property
    def frequency_hz(self) -> np.ndarray:
        """Drive frequencies (Hz)."""
        return self.sweep.frequency_hz

    @property
    def natural_frequencies_hz(self) -> tuple:
        """Natural frequencies of the model, all three (Hz)."""
        return self.sweep.natural_frequencies_hz

    def columns(self) -> list:
        """The table of the sweep: a list of ``(name, unit, array)`` in CSV column order.

        Frequency, the mode marker, amplitude and phase of each coordinate, the six
        accelerations and the three floor forces; amplitudes zero-to-peak, SI.
        """
        s = self.sweep
        cols = [("frequency", "Hz", s.frequency_hz), ("mode_marker", "-", self.mode_marker)]
        displacement, phase = s.displacement, s.phase_deg
        for key, unit in zip(COORDINATES, COORDINATE_UNITS):
            cols.append((f"{key}_amplitude", unit, displacement[key]))
            cols.append((f"{key}_phase", "deg", phase[key]))
        for key, unit in zip(ACCELERATION_KEYS, ACCELERATION_UNITS):
            cols.append((f"{key}_acceleration", unit, s.acceleration[key]))
        for key, unit in zip(FLOOR_FORCE_KEYS, FLOOR_FORCE_UNITS):
            cols.append((f"floor_{key}", unit, s.floor_force[key]))
        return cols

    def csv_header(self) -> list:
        """Column titles ``name [unit]``."""
        return [f"{name} [{unit}]" for name, unit, _ in self.columns()]

    def write_csv(self, path) -> Path:
        """Write the sweep as CSV: one header row ``name [unit]``, then one row per frequency.

        Raises
        ------
        AnalysisError
            If the file cannot be written.
        """
        path = Path(path)
        columns = self.columns()
        table = np.column_stack([np.asarray(a, dtype=float) for _, _, a in columns])
        try:
            with path.open("w", newline="", encoding="utf-8") as handle:
                csv.writer(handle).writerow(self.csv_header())
                fmt = ["%.10g", "%d"] + ["%.10g"] * (table.shape[1] - 2)
                np.savetxt(handle, table, delimiter=",", fmt=fmt)
        except OSError as exc:
            raise AnalysisError(f"{path}: cannot write the CSV file: {exc.strerror or exc}") \
                from None
        return path

    def to_dict(self) -> dict:
        """JSON-ready mapping: the core sweep's keys plus spacing, modes in band and peaks."""
        data = self.sweep.to_dict()
        data["spacing"] = self.spacing
        data["modes_in_band"] = list(self.modes_in_band)
        data["mode_marker"] = self.mode_marker.tolist()
        data["peaks"] = {k: {"frequency_hz": f, "value": v} for k, (f, v) in self.peaks.items()}
        return data


def run_sweep(model: FeederModel, start_hz: float, stop_hz: float, points: int,
              log: bool = False, magnet_force: Optional[float] = None) -> SweepResult:
    """Sweep ``model`` over a band.

    Parameters
    ----------
    model : FeederModel
    start_hz, stop_hz : float
        Band edges (Hz).
    points : int
        Number of frequencies.
    log : bool
        Logarithmic spacing.
    magnet_force : float, optional
        Force amplitude of one magnet (N); default the model's ``magnet_force``.

    Returns
    -------
    SweepResult
    """
    grid = frequency_grid(start_hz, stop_hz, points, log)
    sweep = model.sweep(grid, magnet_force)
    return result_from_sweep(sweep, "log" if log else "linear")


def result_from_sweep(sweep: Sweep, spacing: str) -> SweepResult:
    """Wrap a core :class:`~feeder_model.core.outputs.Sweep` with its mode markers and peaks."""
    f = sweep.frequency_hz
    marker = np.zeros(f.shape, dtype=int)
    in_band = []
    for j, fn in enumerate(sweep.natural_frequencies_hz):
        if f.min() <= fn <= f.max():
            in_band.append(j + 1)
            marker[int(np.argmin(np.abs(f - fn)))] = j + 1
    peaks = {}
    for group in (sweep.acceleration, sweep.floor_force):
        for key, values in group.items():
            i = int(np.argmax(values))
            peaks[key] = (float(f[i]), float(values[i]))
    return SweepResult(sweep=sweep, spacing=spacing, modes_in_band=tuple(in_band),
                       mode_marker=marker, peaks=peaks)

