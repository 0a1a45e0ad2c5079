"""Lock-in demodulation of a raw, timestamped accelerometer stream on a drive sync reference.

The lock-in of the virtual feeder (:mod:`feeder_model.sensing.lockin`) on real data: samples
arrive one message each with their own stamps (jitter, dropped, duplicated and out-of-order
messages), and the drive's phase reference is a stamp at the start of each drive period
(force phase zero, ``drive/sync``). Over the last ``periods`` drive periods ending at the
newest sample,

    A e^{i theta} = 2 int w(t) a(t) e^{-i phi(t)} dt / int w(t) dt,

with ``w`` the Hann window of :class:`~feeder_model.sensing.lockin.LockIn` over the window
and the integrals taken by the trapezoidal rule on the samples as they are spaced (so a
dropped sample costs a local linear interpolation, not a bias). The drive phase ``phi(t)`` is
``2 pi (t - s_k) / (s_{k+1} - s_k)`` between sync stamps ``s_k`` (frequency changes
follow), ``2 pi f (t - s_last)`` after the last one and ``2 pi f (t - s_0)`` before the first,
``f`` the commanded drive frequency.

Samples and syncs are sorted by stamp, duplicates dropped: of the samples with one stamp, the
first received is used. The measurement is **stale**
(:meth:`StreamLockIn.measure` returns a result with ``stale`` set and no values) when the
window holds a gap between samples longer than ``stale_after_s``, the newest sample is older
than that, or no sync reference came within ``stale_after_s`` plus a drive period; it stays
stale until a whole window of samples after the gap has arrived. Timestamp jitter of standard
deviation ``sigma`` is noise on each window, about ``A omega sigma / sqrt(2 N_eff)``
(``N_eff = 2 N / 3`` for the Hann window of ``N`` samples: 0.56 % for +/-0.5 ms at 2 kHz and
50 Hz), with a small bias (``1 - sinc(omega a)`` = 0.4 % for uniform +/-``a``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from feeder_model.sensing.lockin import DEFAULT_PERIODS
from feeder_model.core.drive import check_frequency
from feeder_model.core.errors import FeederConfigError, SimulationError
from feeder_model.core.typed_settings import typed_settings
from feeder_model.dynamics.waveforms import TWO_PI

#: Default longest gap between samples (s) before the measurement turns stale.
DEFAULT_STALE_AFTER_S = 0.05
#: No sample may carry more than 1/MAX_SAMPLE_SHARE of the lock-in window's Hann weight.
MAX_SAMPLE_SHARE = 4.0
#: Samples kept (s of stream) beyond the window, for late out-of-order messages.
KEEP_S = 0.5


@dataclass(frozen=True)
class StreamMeasurement:
    """One output of :class:`StreamLockIn`.

    Attributes
    ----------
    time_s : float
        Stamp of the newest sample, the end of the window (s).
    stale : bool
        True when there is no valid measurement (see ``reason``); the values are then NaN.
    reason : str
    vertical, tangential : float
        Amplitudes (zero-to-peak, sensor unit, m/s^2).
    vertical_phase_deg, tangential_phase_deg : float
        Phases relative to the drive force ``F cos phi`` (deg, in (-180, 180]).
    samples : int
        Samples the window's sums use: those in the window and the last one before its start
        (it bounds the first sample's trapezoid interval; its Hann weight is zero).
    """

    time_s: float
    stale: bool
    reason: str = ""
    vertical: float = math.nan
    tangential: float = math.nan
    vertical_phase_deg: float = math.nan
    tangential_phase_deg: float = math.nan
    samples: int = 0


class StreamLockIn:
    """Lock-in on a timestamped stream of (vertical, tangential) samples and sync stamps.

    Parameters
    ----------
    periods : int
        Drive periods in the window (>= 1), as :class:`~feeder_model.sensing.lockin.LockIn`.
    stale_after_s : float
        Longest gap in the samples (or age of the newest one) that still gives a measurement.
    frequency_hz : float
        The drive frequency until :meth:`set_frequency` (Hz).
    """

    def __init__(self, periods: int = DEFAULT_PERIODS,
                 stale_after_s: float = DEFAULT_STALE_AFTER_S, frequency_hz: float = 50.0):
        if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
            raise SimulationError(f"lock-in periods={periods!r}: must be an integer >= 1")
        if not (isinstance(stale_after_s, (int, float)) and stale_after_s > 0
                and math.isfinite(stale_after_s)):
            raise SimulationError(f"stale_after_s={stale_after_s!r}: must be a positive time (s)")
        self.periods = int(periods)
        self.stale_after_s = float(stale_after_s)
        self.frequency_hz = check_frequency(frequency_hz)
        self._t: list = []
        self._v: list = []
        self._h: list = []
        self._sync: list = []
        self._fresh_from = -math.inf  # samples before this (the end of a gap) are not used

    # ------------------------------------------------------------------ input
    def set_frequency(self, frequency_hz: float) -> None:
        """The commanded drive frequency (Hz): the window length and the phase after the
        last sync."""
        self.frequency_hz = check_frequency(frequency_hz)

    def add_sync(self, stamp_s: float) -> None:
        """A drive period started (force phase zero) at ``stamp_s`` (s)."""
        self._sync.append(float(stamp_s))

    def add_sample(self, stamp_s: float, vertical: float, tangential: float) -> None:
        """One accelerometer sample (m/s^2) taken at ``stamp_s`` (s)."""
        self._t.append(float(stamp_s))
        self._v.append(float(vertical))
        self._h.append(float(tangential))

    @property
    def window_s(self) -> float:
        """Length of the window (s): ``periods`` drive periods."""
        return self.periods / self.frequency_hz

    # ------------------------------------------------------------------ output
    def _sorted(self):
        t = np.asarray(self._t)
        order = np.argsort(t, kind="stable")
        t, first = np.unique(t[order], return_index=True)  # sorted, exact duplicates dropped
        keep = order[first]
        v, h = np.asarray(self._v)[keep], np.asarray(self._h)[keep]
        # forget what no window can use any more
        recent = t >= t[-1] - self.window_s - KEEP_S
        self._t, self._v, self._h = list(t[recent]), list(v[recent]), list(h[recent])
        return t[recent], v[recent], h[recent]

    def _phase(self, t: np.ndarray, sync: np.ndarray) -> np.ndarray:
        k = np.searchsorted(sync, t, side="right") - 1
        phase = np.empty_like(t)
        inside = (k >= 0) & (k < sync.size - 1)
        ki = k[inside]
        phase[inside] = TWO_PI * (t[inside] - sync[ki]) / (sync[ki + 1] - sync[ki])
        after = k >= sync.size - 1
        phase[after] = TWO_PI * self.frequency_hz * (t[after] - sync[-1])
        before = k < 0
        phase[before] = TWO_PI * self.frequency_hz * (t[before] - sync[0])
        return phase

    def measure(self, now_s: Optional[float] = None) -> StreamMeasurement:
        """The lock-in over the window ending at the newest sample.

        Parameters
        ----------
        now_s : float, optional
            The current time (s): the newest sample must be at most ``stale_after_s`` old.
        """
        if not self._t:
            return StreamMeasurement(math.nan if now_s is None else now_s, True, "no samples")
        t, v, h = self._sorted()
        end = float(t[-1])
        if now_s is not None and now_s - end > self.stale_after_s:
            return StreamMeasurement(end, True, f"no sample for {now_s - end:.3g} s")
        sync = np.unique(np.asarray(self._sync))
        self._sync = list(sync[sync >= end - self.window_s - KEEP_S])
        period = 1.0 / self.frequency_hz
        if sync.size == 0 or end - sync[-1] > self.stale_after_s + period:
            return StreamMeasurement(end, True, "no drive sync reference")
        gaps = np.flatnonzero(np.diff(t) > self.stale_after_s)
        if gaps.size:
            self._fresh_from = max(self._fresh_from, float(t[gaps[-1] + 1]))
        start = end - self.window_s
        if start < self._fresh_from - 1e-12 or start < t[0] - self.stale_after_s:
            return StreamMeasurement(end, True, "gap in the samples: waiting for a whole window")
        lo = max(0, int(np.searchsorted(t, start, side="left")) - 1)
        tw, vw, hw = t[lo:], v[lo:], h[lo:]
        # trapezoidal weights of the Hann window on the actual stamps, clipped to the window
        x = np.clip((tw - start) / self.window_s, 0.0, 1.0)
        w = np.sin(np.pi * x) ** 2
        edges = np.concatenate(([start], 0.5 * (tw[1:] + tw[:-1]), [end]))
        dt = np.clip(np.diff(edges), 0.0, None)
        weight = w * dt
        total = weight.sum()
        # A hole shorter than stale_after_s can still be most of a short window (a one-period
        # window at 50 Hz is 20 ms, the default stale_after_s 50 ms): the trapezoid across it
        # would stand for motion no sample saw. With N samples evenly spread, the heaviest
        # carries 2/N of the window's weight; one carrying more than 1/MAX_SAMPLE_SHARE means
        # too few samples or a hole where the window weighs.
        if not total > 0 or weight.max() > total / MAX_SAMPLE_SHARE:
            share = 1.0 if not total > 0 else float(weight.max() / total)
            return StreamMeasurement(
                end, True, f"one sample carries {100 * share:.0f} % of the window's weight "
                f"(a hole in the samples or fewer than {2 * MAX_SAMPLE_SHARE:g} a window)")
        rotation = np.exp(-1j * self._phase(tw, sync))
        zv = 2.0 * np.dot(weight, vw * rotation) / total
        zh = 2.0 * np.dot(weight, hw * rotation) / total
        return StreamMeasurement(
            end, False, "", float(abs(zv)), float(abs(zh)),
            math.degrees(math.atan2(zv.imag, zv.real)),
            math.degrees(math.atan2(zh.imag, zh.real)), int(tw.size))


AXES = ("x", "y", "z")


@dataclass(frozen=True)
class AccelerometerSettings:
    """Settings of ``feeder_accelerometer_node`` (its ``feeder_accelerometer_node`` section).

    Attributes
    ----------
    vertical_axis, tangential_axis : str
        Which ``linear_acceleration`` axis of the IMU is the bowl's vertical and tangential
        acceleration (``x``, ``y`` or ``z``).
    vertical_sign, tangential_sign : float
        +1 or -1: the axis's direction against the model's (up; towards +theta_p).
    tangential_scale : float
        Factor on the tangential axis: the ratio of the bowl sensor radius the controller's
        model uses to the radius the IMU is mounted at (1 when they are the same).
    measurement_rate : float
        Lock-in outputs per second (Hz).
    lockin_periods : int
        Drive periods in the lock-in window.
    stale_after_s : float
        Longest gap in the samples (s) that still gives a measurement.
    initial_frequency : float
        The drive frequency before a ``drive/frequency`` message (Hz).
    nominal_rate : float
        The sensor's sample rate (Hz), for the count of dropped samples in the diagnostics;
        0 when unknown (not counted).
    """

    vertical_axis: str = "z"
    tangential_axis: str = "y"
    vertical_sign: float = 1.0
    tangential_sign: float = 1.0
    tangential_scale: float = 1.0
    measurement_rate: float = 100.0
    lockin_periods: int = DEFAULT_PERIODS
    stale_after_s: float = DEFAULT_STALE_AFTER_S
    initial_frequency: float = 50.0
    nominal_rate: float = 0.0

    @classmethod
    def from_mapping(cls, mapping) -> "AccelerometerSettings":
        """Validated settings; unknown keys and bad values raise FeederConfigError."""
        settings = typed_settings(cls, mapping, "feeder_accelerometer_node")
        settings.check()
        return settings

    def check(self) -> None:
        """Raise :class:`~feeder_model.core.errors.FeederConfigError` naming a bad value."""
        for name in ("vertical_axis", "tangential_axis"):
            if getattr(self, name) not in AXES:
                raise FeederConfigError(f"{name}={getattr(self, name)!r}: must be x, y or z")
        if self.vertical_axis == self.tangential_axis:
            raise FeederConfigError(f"tangential_axis={self.tangential_axis!r}: the same axis "
                                    "as vertical_axis")
        for name in ("vertical_sign", "tangential_sign"):
            if getattr(self, name) not in (1.0, -1.0):
                raise FeederConfigError(f"{name}={getattr(self, name)!r}: must be 1 or -1")
        for name in ("tangential_scale", "measurement_rate", "stale_after_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise FeederConfigError(f"{name}={value!r}: must be positive")
        if self.lockin_periods < 1:
            raise FeederConfigError(f"lockin_periods={self.lockin_periods!r}: must be >= 1")
        if not 0.0 <= self.nominal_rate < math.inf:
            raise FeederConfigError(f"nominal_rate={self.nominal_rate!r}: must be a rate >= 0 "
                                    "(Hz; 0 = unknown)")
        try:
            check_frequency(self.initial_frequency)
        except Exception as exc:  # DriveCommandError: name the setting
            raise FeederConfigError(f"initial_frequency: {exc}") from None

    def components(self, linear_acceleration) -> tuple:
        """``(vertical, tangential)`` (m/s^2) from an IMU's ``linear_acceleration`` vector."""
        return (self.vertical_sign * getattr(linear_acceleration, self.vertical_axis),
                self.tangential_sign * self.tangential_scale
                * getattr(linear_acceleration, self.tangential_axis))


class RawStream:
    """What a real sensor and drive would stream, from the virtual feeder's samples: the
    accelerations resampled (linear interpolation) on a uniform grid of ``raw_rate_hz`` in
    feeder time, and the instants the drive phase passes a multiple of 2 pi (force phase
    zero: ``drive/sync``), interpolated between samples.

    Parameters
    ----------
    raw_rate_hz : float
        Samples per second of the stream.
    """

    def __init__(self, raw_rate_hz: float):
        if not (isinstance(raw_rate_hz, (int, float)) and raw_rate_hz > 0
                and math.isfinite(raw_rate_hz)):
            raise FeederConfigError(f"raw_rate={raw_rate_hz!r}: must be a positive rate (Hz)")
        self.raw_rate_hz = float(raw_rate_hz)
        self._next = 0           # index of the next raw sample on the grid n / raw_rate
        self._last = None        # (time, phase, vertical, tangential) of the previous sample

    def add(self, time_s, phase_rad, vertical, tangential) -> tuple:
        """Feed consecutive samples (arrays, time ascending); returns ``(times, vertical,
        tangential, sync_times)`` of the new raw samples and period starts (s)."""
        t = np.asarray(time_s, dtype=float)
        phase = np.asarray(phase_rad, dtype=float)
        v = np.asarray(vertical, dtype=float)
        h = np.asarray(tangential, dtype=float)
        if self._last is not None:
            t, phase, v, h = (np.concatenate(([a], b)) for a, b in zip(self._last, (t, phase,
                                                                                  v, h)))
        self._last = (t[-1], phase[-1], v[-1], h[-1])
        first = max(self._next, int(math.ceil(t[0] * self.raw_rate_hz - 1e-9)))
        last = int(math.floor(t[-1] * self.raw_rate_hz + 1e-9))
        grid = np.arange(first, last + 1) / self.raw_rate_hz
        self._next = last + 1
        turns = np.floor(phase / TWO_PI)
        crossing = np.flatnonzero(np.diff(turns) > 0)
        target = TWO_PI * turns[crossing + 1]
        fraction = (target - phase[crossing]) / (phase[crossing + 1] - phase[crossing])
        sync = t[crossing] + fraction * (t[crossing + 1] - t[crossing])
        return grid, np.interp(grid, t, v), np.interp(grid, t, h), sync
