"""Electromagnet drive waveforms, drive phase, soft-start ramp and drive schedules.

The force of one magnet is ``f(t) = A(t) w(phi(t))`` with the envelope ``A`` (N, the peak force),
the drive phase ``phi(t) = 2 pi int_0^t f_drive dt`` (rad) and the waveform ``w``:

=============  ======================  =====================================================
name           ``w(phi)``              what produces it
=============  ======================  =====================================================
``sine``       ``cos phi``             a biased or permanent-magnet drive: the model's steady
                                       state (``predict``) at the drive frequency
``half_wave``  ``max(0, cos phi)^2``   a half-wave rectified current, force ~ i^2: mean 1/4,
                                       fundamental 4/(3 pi), 2nd harmonic 1/4, odd n >= 3:
                                       4 / (pi n (n^2 - 4))
``full_wave``  ``cos^2 phi``           unrectified AC, force ~ i^2: mean 1/2, 2nd harmonic 1/2
                                       (the bowl vibrates at twice the supply frequency)
=============  ======================  =====================================================

All waveforms are even in ``phi``, so their Fourier series are cosine series
``w = sum_n c_n cos(n phi)`` with real coefficients (:func:`harmonic_coefficients`).

The envelope is the product of a linear soft start (``ramp_s``: 0 -> 1 over the ramp, as
feeder controllers do) and either a constant force or a :class:`DriveSchedule`, piecewise
linear in time through (time, frequency, force) rows, held constant before the first row and
after the last. The phase of a piecewise-linear frequency is integrated exactly.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from feeder_model.core.drive import check_frequency, check_magnet_force
from feeder_model.core.errors import SimulationError

TWO_PI = 2.0 * math.pi
WAVEFORMS = ("sine", "half_wave", "full_wave")
#: A harmonic is "significant" when its amplitude is at least this fraction of the peak force
#: (sets the Nyquist check of a sample rate: half_wave's 5th harmonic is 1.2 %, its 7th 0.4 %).
SIGNIFICANT_HARMONIC = 0.01
#: The longest soft start accepted (s); controllers offer 0.1-10 s.
MAX_RAMP_S = 600.0


def check_waveform(waveform) -> str:
    """The waveform name, or :class:`SimulationError` naming the accepted ones."""
    if not isinstance(waveform, str) or waveform not in WAVEFORMS:
        raise SimulationError(f"waveform={waveform!r}: unknown, expected one of "
                              f"{', '.join(WAVEFORMS)}")
    return waveform


def waveform_values(waveform: str, phase_rad) -> np.ndarray:
    """``w(phi)`` of a waveform at drive phases (rad), dimensionless, in [-1, 1]."""
    c = np.cos(phase_rad)
    if waveform == "sine":
        return c
    if waveform == "full_wave":
        return c * c
    if waveform == "half_wave":
        c = np.maximum(c, 0.0)
        return c * c
    check_waveform(waveform)
    raise AssertionError("unreachable")


def harmonic_coefficients(waveform: str, max_order: int) -> np.ndarray:
    """Cosine-series coefficients ``c_0 .. c_max_order`` of a waveform (per unit peak force).

    ``w(phi) = sum_n c_n cos(n phi)`` exactly (closed forms, see the module docstring).
    """
    check_waveform(waveform)
    c = np.zeros(max_order + 1)
    if waveform == "sine":
        if max_order >= 1:
            c[1] = 1.0
    elif waveform == "full_wave":
        c[0] = 0.5
        if max_order >= 2:
            c[2] = 0.5
    else:
        c[0] = 0.25
        if max_order >= 2:
            c[2] = 0.25
        n = np.arange(1, max_order + 1, 2)
        # (1/pi) int_{-pi/2}^{pi/2} cos^2 phi cos(n phi) dphi = -4 sin(n pi/2) / (pi n (n^2 - 4))
        c[n] = -4.0 * np.sin(n * math.pi / 2) / (math.pi * n * (n * n - 4.0))
    return c


def highest_significant_harmonic(waveform: str) -> int:
    """Highest harmonic order with ``|c_n| >= SIGNIFICANT_HARMONIC`` (1, 5 or 2)."""
    c = np.abs(harmonic_coefficients(waveform, 15))
    return int(np.flatnonzero(c >= SIGNIFICANT_HARMONIC).max())


def check_ramp(ramp_s) -> float:
    """A soft-start duration (s), 0 for none; :class:`SimulationError` otherwise."""
    if isinstance(ramp_s, bool) or not isinstance(ramp_s, (int, float, np.integer, np.floating)):
        raise SimulationError(f"ramp_s={ramp_s!r}: must be a number of seconds")
    value = float(ramp_s)
    if not (math.isfinite(value) and 0.0 <= value <= MAX_RAMP_S):
        raise SimulationError(f"ramp_s={value!r}: must be within [0, {MAX_RAMP_S:g}] s")
    return value


def ramp_factor(ramp_s: float, t) -> np.ndarray:
    """The soft-start factor at times ``t`` (s): ``min(1, t / ramp_s)``, 1 without a ramp."""
    t = np.asarray(t, dtype=float)
    if ramp_s <= 0.0:
        return np.ones_like(t)
    return np.clip(t / ramp_s, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class DriveSchedule:
    """A drive program: frequency and force piecewise linear in time.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing row times (s), the first >= 0.
    frequency_hz : ndarray, shape (n,)
        Drive frequency at each row (Hz).
    force_n : ndarray, shape (n,)
        Peak force of one magnet at each row (N); 0 switches the drive off.
    """

    time_s: np.ndarray
    frequency_hz: np.ndarray
    force_n: np.ndarray

    @classmethod
    def from_rows(cls, rows: Sequence[Sequence[float]], source: str = "schedule",
                  labels: Optional[Sequence[str]] = None) -> "DriveSchedule":
        """Validate ``(time s, frequency Hz, force N)`` rows.

        ``labels`` name the rows in messages (default ``row 1``, ``row 2``, ...).

        Raises
        ------
        SimulationError
            For no rows, a row without three finite numbers, times not strictly increasing or
            negative, a frequency outside [1e-3, 1e4] Hz or a force outside [0, 1e6] N; the
            message names the row.
        """
        rows = list(rows)
        if labels is None:
            labels = [f"row {i}" for i in range(1, len(rows) + 1)]
        if not rows:
            raise SimulationError(f"{source}: no rows (expected time_s, frequency_hz, force_n)")
        table = np.empty((len(rows), 3))
        for i, row in enumerate(rows, start=1):
            where = f"{source} {labels[i - 1]}"
            try:
                values = [float(v) for v in row]
            except (TypeError, ValueError):
                raise SimulationError(f"{where}: {list(row)!r}: expected three numbers "
                                      "time_s, frequency_hz, force_n") from None
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise SimulationError(f"{where}: {list(row)!r}: expected three finite "
                                      "numbers time_s, frequency_hz, force_n")
            t, f, force = values
            if t < 0.0:
                raise SimulationError(f"{where}: time_s={t!r}: must not be negative")
            if i > 1 and t <= table[i - 2, 0]:
                raise SimulationError(
                    f"{where}: time_s={t!r}: times must increase strictly (for a step, "
                    "give two rows a short time apart, e.g. 1 ms)")
            try:
                check_frequency(f)
                check_magnet_force(force)
            except Exception as exc:  # DriveCommandError: name the row
                raise SimulationError(f"{where}: {exc}") from None
            table[i - 1] = values
        columns = [table[:, j].copy() for j in range(3)]
        for column in columns:   # read-only: the schedule is validated once
            column.setflags(write=False)
        return cls(time_s=columns[0], frequency_hz=columns[1], force_n=columns[2])

    def frequency_at(self, t) -> np.ndarray:
        """Drive frequency at times ``t`` (Hz)."""
        return np.interp(t, self.time_s, self.frequency_hz)

    def force_at(self, t) -> np.ndarray:
        """Peak force of one magnet at times ``t`` (N), before any soft start."""
        return np.interp(t, self.time_s, self.force_n)

    def phase_at(self, t) -> np.ndarray:
        """``2 pi int_0^t f dt`` (rad), exact for the piecewise-linear frequency."""
        t = np.asarray(t, dtype=float)
        knots = np.concatenate(([0.0], self.time_s)) if self.time_s[0] > 0 else self.time_s
        freqs = self.frequency_at(knots)
        cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (freqs[1:] + freqs[:-1])
                                                      * np.diff(knots))))
        i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 1)
        dt = t - knots[i]
        f0 = freqs[i]
        slope = np.zeros_like(dt)
        inside = i < len(knots) - 1
        slope[inside] = ((freqs[i[inside] + 1] - f0[inside])
                         / (knots[i[inside] + 1] - knots[i[inside]]))
        return TWO_PI * (cumulative[i] + f0 * dt + 0.5 * slope * dt * dt)

    @property
    def max_frequency_hz(self) -> float:
        """The highest drive frequency of the program (Hz)."""
        return float(self.frequency_hz.max())

    def held_before_first_row(self) -> Optional[str]:
        """What the drive is before the first row's time, if that is after 0 (else None):
        the first row's frequency and force, held from t = 0."""
        t0 = float(self.time_s[0])
        if t0 <= 0.0:
            return None
        return (f"the schedule starts at t = {t0:g} s: its first row ({self.frequency_hz[0]:g} "
                f"Hz, {self.force_n[0]:g} N) is held from t = 0")


#: The columns of a schedule CSV, in the order of a file without a header row.
SCHEDULE_COLUMNS = ("time_s", "frequency_hz", "force_n")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_schedule(path) -> DriveSchedule:
    """Read a schedule CSV: rows ``time_s, frequency_hz, force_n`` (s, Hz, N).

    Comma-separated; ``#`` comment lines and blank lines are skipped. An optional header row
    (the first line that is not a comment, if its first field is not a number) names the
    columns ``time_s``, ``frequency_hz`` and ``force_n`` in any order, and the columns are
    read by those names; without one they are in that order. Every other line must be three
    numbers. Before the first row's time the first row's frequency and force are held (see
    :meth:`DriveSchedule.held_before_first_row`), after the last row the last's.

    Raises
    ------
    SimulationError
        For an unreadable file, a ``;``-separated one, a header that does not name the three
        columns (each once), or a line that is not three numbers (named by its line number).
    """
    path = Path(path)
    source = f"schedule={str(path)!r}"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise SimulationError(f"{source}: cannot read: {reason}") from None
    rows, labels = [], []
    order = None   # column index of each of SCHEDULE_COLUMNS
    for line_number, fields in enumerate(csv.reader(text.splitlines()), start=1):
        fields = [f.strip() for f in fields]
        if not fields or not any(fields) or fields[0].startswith("#"):
            continue
        where = f"{source} line {line_number}"
        if len(fields) == 1 and ";" in fields[0]:
            raise SimulationError(f"{where}: {fields[0]!r}: fields separated by ';': a schedule "
                                  "is comma-separated (time_s,frequency_hz,force_n)")
        if order is None and not rows and not _is_number(fields[0]):
            order = _header_order(fields, where)
            continue
        if not all(_is_number(f) for f in fields) or len(fields) != 3:
            raise SimulationError(f"{where}: {fields!r}: expected three numbers "
                                  + ",".join(SCHEDULE_COLUMNS)
                                  + (" (only the first line may be a header)"
                                     if not _is_number(fields[0]) else ""))
        rows.append(fields if order is None else [fields[i] for i in order])
        labels.append(f"line {line_number}")
    if not rows:
        raise SimulationError(f"{source}: no rows (expected time_s, frequency_hz, force_n)")
    return DriveSchedule.from_rows(rows, source=source, labels=labels)


def _header_order(fields: Sequence[str], where: str) -> list:
    """The column index of each of :data:`SCHEDULE_COLUMNS` in a header row."""
    names = [f.lower() for f in fields]
    unknown = [f for f in names if f not in SCHEDULE_COLUMNS]
    missing = [c for c in SCHEDULE_COLUMNS if c not in names]
    repeated = sorted({f for f in names if names.count(f) > 1})
    if unknown or missing or repeated:
        problems = [f"unknown {', '.join(map(repr, unknown))}" if unknown else "",
                    f"missing {', '.join(missing)}" if missing else "",
                    f"repeated {', '.join(repeated)}" if repeated else ""]
        raise SimulationError(f"{where}: header {list(fields)!r}: "
                              + "; ".join(p for p in problems if p)
                              + " (the columns are " + ",".join(SCHEDULE_COLUMNS)
                              + ", in any order)")
    return [names.index(c) for c in SCHEDULE_COLUMNS]


@dataclass(frozen=True, eq=False)
class DriveProgram:
    """The drive of a run: waveform, envelope and phase as functions of time.

    Built by :func:`drive_program` from either a constant frequency and force or a schedule,
    with an optional soft start.
    """

    waveform: str
    ramp_s: float
    schedule: DriveSchedule

    def frequency_at(self, t) -> np.ndarray:
        """Drive frequency (Hz) at times ``t`` (s)."""
        if len(self.schedule.time_s) == 1:
            return np.full(np.shape(t), float(self.schedule.frequency_hz[0]))
        return self.schedule.frequency_at(t)

    def envelope_at(self, t) -> np.ndarray:
        """Peak force of one magnet (N) at times ``t``, soft start included."""
        if len(self.schedule.time_s) == 1:  # constant force: no interpolation
            force = float(self.schedule.force_n[0])
            if self.ramp_s <= 0.0:
                return np.full(np.shape(t), force)
            return force * ramp_factor(self.ramp_s, t)
        return self.schedule.force_at(t) * ramp_factor(self.ramp_s, t)

    def phase_at(self, t) -> np.ndarray:
        """Drive phase (rad) at times ``t``."""
        if len(self.schedule.time_s) == 1:  # constant frequency
            return (TWO_PI * float(self.schedule.frequency_hz[0])) * np.asarray(t, dtype=float)
        return self.schedule.phase_at(t)

    def force_at(self, t) -> np.ndarray:
        """Force of one magnet (N) at times ``t``: ``A(t) w(phi(t))``."""
        return self.envelope_at(t) * waveform_values(self.waveform, self.phase_at(t))

    @property
    def highest_harmonic_hz(self) -> float:
        """The highest significant frequency of the force (Hz) over the program."""
        return highest_significant_harmonic(self.waveform) * self.schedule.max_frequency_hz

    @property
    def settled_from_s(self) -> float:
        """Time from which the drive is constant (s): end of the ramp and of the schedule."""
        last_change = float(self.schedule.time_s[-1]) if len(self.schedule.time_s) > 1 else 0.0
        return max(self.ramp_s, last_change)


def drive_program(waveform: str, frequency_hz: Optional[float], magnet_force: float,
                  ramp_s: float = 0.0, schedule=None) -> DriveProgram:
    """Validated drive program of a run.

    Parameters
    ----------
    waveform : {"sine", "half_wave", "full_wave"}
    frequency_hz : float or None
        Constant drive frequency (Hz); None when a schedule gives it.
    magnet_force : float
        Constant peak force of one magnet (N); ignored with a schedule.
    ramp_s : float
        Linear soft start (s), 0 for none.
    schedule : DriveSchedule, sequence of rows, path or None

    Raises
    ------
    SimulationError
        For an unknown waveform, a bad ramp, a bad schedule, neither or both of a frequency and
        a schedule.
    """
    waveform = check_waveform(waveform)
    ramp_s = check_ramp(ramp_s)
    if schedule is None:
        if frequency_hz is None:
            raise SimulationError("frequency_hz: required unless a schedule gives the drive")
        try:
            f = check_frequency(frequency_hz)
        except Exception as exc:
            raise SimulationError(str(exc)) from None
        schedule = DriveSchedule(time_s=np.array([0.0]), frequency_hz=np.array([f]),
                                 force_n=np.array([float(magnet_force)]))
    else:
        if frequency_hz is not None:
            raise SimulationError(f"frequency_hz={frequency_hz!r}: give either a frequency or a "
                                  "schedule, not both")
        if isinstance(schedule, (str, Path)):
            schedule = read_schedule(schedule)
        elif not isinstance(schedule, DriveSchedule):
            schedule = DriveSchedule.from_rows(schedule)
    return DriveProgram(waveform=waveform, ramp_s=ramp_s, schedule=schedule)
