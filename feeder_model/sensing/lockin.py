"""Lock-in demodulation of an accelerometer signal on the drive reference (pure Python, numpy).

What a feeder controller's accelerometer channel measures: the bowl acceleration ``a(t)``
demodulated against the drive phase ``phi(t)`` (the force of one magnet is ``F cos phi``) over
the last window of an integer number of drive periods,

    A e^{i theta} = 2 sum_k w_k a_k e^{-i phi_k} / sum_k w_k,

``w`` a Hann window over the samples of the window (the window's length is an integer number
of periods only up to a sample: the Hann taper keeps the leakage of ``e^{-2 i phi}`` and of the
drive's harmonics far below 1e-4 where a plain mean would leave ~1/(2 n) of it). For
``a = A cos(phi + theta)`` it returns the amplitude ``A`` (zero-to-peak) and the phase
``theta`` of the acceleration relative to the force (``predict``'s displacement phase
+ 180 deg in steady state). Transients (a drive or a load that changes) are measured as they
are, over the window.

>>> import numpy as np
>>> phi = 2 * np.pi * 50.0 * np.arange(1000) / 5000.0
>>> demod = LockIn(periods=5)
>>> amp, phase = demod.demodulate(3.0 * np.cos(phi - 0.5), phi, 50.0, 5000.0)
>>> round(amp, 6), round(float(np.degrees(phase)), 4)
(3.0, -28.6479)
"""

from __future__ import annotations

import math

import numpy as np

from feeder_model.core.errors import SimulationError

#: Drive periods in the default window: 0.1 s at 50 Hz, about half the mode-3 time constant of
#: the BFV (1 / (zeta_3 omega_3) = 0.24 s), so the measurement follows the feeder's transients.
DEFAULT_PERIODS = 5


def wrap_deg(angle_deg: float) -> float:
    """An angle in (-180, 180] deg."""
    a = math.fmod(angle_deg + 180.0, 360.0)
    if a <= 0.0:
        a += 360.0
    return a - 180.0


class LockIn:
    """A lock-in demodulator over the last ``periods`` drive periods.

    Parameters
    ----------
    periods : int
        Drive periods in the window (>= 1).
    """

    def __init__(self, periods: int = DEFAULT_PERIODS):
        if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
            raise SimulationError(f"lock-in periods={periods!r}: must be an integer >= 1")
        self.periods = int(periods)
        self._windows = {}

    def window_samples(self, frequency_hz: float, sample_rate_hz: float) -> int:
        """Samples in the window: ``periods`` drive periods, rounded."""
        return max(4, int(round(self.periods * sample_rate_hz / frequency_hz)))

    def _hann(self, n: int) -> np.ndarray:
        w = self._windows.get(n)
        if w is None:
            # periodic-free symmetric taper over n samples, zero just outside the window
            w = np.sin(np.pi * (np.arange(n) + 0.5) / n) ** 2
            self._windows[n] = w
        return w

    def demodulate(self, acceleration, phase_rad, frequency_hz: float, sample_rate_hz: float):
        """Amplitude and phase (rad) of the last window of ``acceleration`` (arrays of one
        length, the newest sample last); the window is cut to the samples available."""
        a = np.asarray(acceleration, dtype=float)
        phi = np.asarray(phase_rad, dtype=float)
        n = min(a.shape[0], self.window_samples(frequency_hz, sample_rate_hz))
        if n < 2:
            raise SimulationError("lock-in: need at least 2 samples")
        w = self._hann(n)
        z = np.dot(w, a[-n:] * np.exp(-1j * phi[-n:])) / w.sum()
        return 2.0 * float(abs(z)), math.atan2(z.imag, z.real)


class SampleBuffer:
    """The newest samples of a few signals (ring of fixed capacity), for the lock-in window."""

    def __init__(self, capacity: int, names=("phase",)):
        self.capacity = int(capacity)
        self._data = {name: np.zeros(2 * self.capacity) for name in names}
        self._n = 0

    def extend(self, **signals) -> None:
        """Append equal-length arrays for every name."""
        k = len(next(iter(signals.values())))
        if k >= self.capacity:
            for name, values in signals.items():
                self._data[name][:self.capacity] = values[-self.capacity:]
            self._n = self.capacity
            return
        if self._n + k > 2 * self.capacity:
            keep = self.capacity - k
            for data in self._data.values():
                data[:keep] = data[self._n - keep:self._n]
            self._n = keep
        for name, values in signals.items():
            self._data[name][self._n:self._n + k] = values
        self._n += k

    def get(self, name: str) -> np.ndarray:
        return self._data[name][:self._n]

    def __len__(self) -> int:
        return self._n
