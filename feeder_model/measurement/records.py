"""Lab data in memory: sampled time series and measured FRFs, SI units.

Readers (:mod:`feeder_model.measurement.readers`) return one of these;
:mod:`feeder_model.measurement.identify` takes either.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from feeder_model.measurement.errors import MeasurementError

#: Largest relative spread of the sampling interval accepted as "uniformly sampled".
SAMPLING_TOLERANCE = 0.01


def _missing(source: str, kind: str, name: str, available) -> MeasurementError:
    names = ", ".join(sorted(available)) or "none"
    return MeasurementError(f"{source}: {kind} {name!r}: no such channel (available: {names})")


@dataclass(frozen=True, eq=False)
class TimeRecord:
    """Uniformly sampled time series of several channels.

    Attributes
    ----------
    source : str
        Where the data came from (file name), for messages.
    sample_rate_hz : float
        Samples per second.
    channels : mapping
        Channel name -> samples (one length), in SI units (m/s^2, N, ...).
    units : mapping
        Channel name -> unit after conversion to SI ("" when the file gave none).
    """

    source: str
    sample_rate_hz: float
    channels: Mapping[str, np.ndarray]
    units: Mapping[str, str] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Length of the record (s): samples / sample rate."""
        return len(next(iter(self.channels.values()))) / self.sample_rate_hz

    def channel(self, name: str, kind: str = "channel") -> np.ndarray:
        """The samples of a channel, or :class:`MeasurementError` naming the ones there are."""
        if name not in self.channels:
            raise _missing(self.source, kind, name, self.channels)
        return self.channels[name]


@dataclass(frozen=True, eq=False)
class FrfRecord:
    """Measured frequency response functions (accelerance per unit force), one reference.

    Attributes
    ----------
    source : str
    reference : str
        The excitation the FRFs are referred to (e.g. a UFF reference node).
    frequency_hz : ndarray
        Frequency lines (Hz), ascending, uniformly spaced.
    frfs : mapping
        Response channel -> complex FRF ((m/s^2)/N or (rad/s^2)/N) at ``frequency_hz``.
    coherence : mapping
        Response channel -> ordinary coherence (0-1), where the file had it.
    """

    source: str
    reference: str
    frequency_hz: np.ndarray
    frfs: Mapping[str, np.ndarray]
    coherence: Mapping[str, np.ndarray] = field(default_factory=dict)

    def frf(self, name: str) -> np.ndarray:
        """The FRF of a response channel, or :class:`MeasurementError` naming the ones there are."""
        if name not in self.frfs:
            raise _missing(self.source, "response", name, self.frfs)
        return self.frfs[name]


def uniform_rate(source: str, time_s: np.ndarray) -> float:
    """The sample rate (Hz) of sample times, or :class:`MeasurementError` if not uniform."""
    time_s = np.asarray(time_s, dtype=float)
    if time_s.size < 2:
        raise MeasurementError(f"{source}: {time_s.size} sample(s): a record needs many")
    steps = np.diff(time_s)
    step = float(np.median(steps))
    if not step > 0 or np.max(np.abs(steps - step)) > SAMPLING_TOLERANCE * step:
        raise MeasurementError(f"{source}: time: not uniformly sampled (steps from "
                               f"{steps.min():.6g} to {steps.max():.6g} s); resample first")
    return 1.0 / step
