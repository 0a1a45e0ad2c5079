"""Validation of drive commands: frequency and magnet force amplitude.

The same checks serve the Python API, the command line and the ROS node (which receives
unchecked floats from the wire: NaN, inf, subnormals and 1e308 all arrive as valid doubles).
"""

from __future__ import annotations

import math

import numpy as np

from feeder_model.core.errors import DriveCommandError

#: Accepted drive frequencies (Hz). The model is a rigid-body model valid up to the bowl's
#: own modes (~100-200 Hz); up to 10 kHz is accepted, anything beyond is a wrong unit or garbage.
MIN_FREQUENCY_HZ = 1e-3
MAX_FREQUENCY_HZ = 1e4
#: Accepted magnet force amplitudes (N), for the ``magnet_force`` parameter and the drive
#: commands alike. Real feeders use 10 N to a few kN per magnet; 0 is "drive off" (a line
#: controller switching the magnets off), which predicts zero motion.
MIN_MAGNET_FORCE_N = 0.0
MAX_MAGNET_FORCE_N = 1e6


def _check(name: str, value, low: float, high: float, unit: str, zero_ok: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise DriveCommandError(f"{name}={value!r}: must be a number ({unit})")
    number = float(value)
    if not math.isfinite(number):
        raise DriveCommandError(f"{name}={number!r}: must be finite")
    if number < 0.0 or (number == 0.0 and not zero_ok):
        raise DriveCommandError(f"{name}={number!r}: must be positive"
                                + (" or 0 (drive off)" if zero_ok else ""))
    if not low <= number <= high:
        raise DriveCommandError(f"{name}={number!r}: outside [{low:g}, {high:g}] {unit}")
    return number


def check_frequency(frequency_hz) -> float:
    """A valid drive frequency as float (Hz); :class:`DriveCommandError` otherwise."""
    return _check("frequency_hz", frequency_hz, MIN_FREQUENCY_HZ, MAX_FREQUENCY_HZ, "Hz")


def check_magnet_force(magnet_force_n) -> float:
    """A valid magnet force amplitude as float (N), 0 = drive off; :class:`DriveCommandError`
    otherwise."""
    return _check("magnet_force_n", magnet_force_n, MIN_MAGNET_FORCE_N, MAX_MAGNET_FORCE_N, "N",
                  zero_ok=True)


def check_frequencies(frequencies_hz) -> np.ndarray:
    """A 1-D float array of valid drive frequencies (Hz); the first bad entry is named."""
    try:
        array = np.asarray(frequencies_hz, dtype=float)
    except (TypeError, ValueError):
        raise DriveCommandError(f"frequencies_hz={frequencies_hz!r}: must be numbers (Hz)") from None
    array = np.atleast_1d(array)
    if array.ndim != 1 or array.size == 0:
        raise DriveCommandError(
            f"frequencies_hz: must be a non-empty 1-D array, got shape {array.shape}")
    bad = ~(np.isfinite(array) & (array >= MIN_FREQUENCY_HZ) & (array <= MAX_FREQUENCY_HZ))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        try:
            check_frequency(array[i])
        except DriveCommandError as exc:
            raise DriveCommandError(f"frequencies_hz[{i}]: {exc}") from None
    return array
