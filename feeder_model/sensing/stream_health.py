"""The health of a raw sample stream, for diagnostics (pure Python).

:class:`StreamHealth` counts what arrives on ``sensor/bowl_imu`` as
``feeder_accelerometer_node`` receives it: the samples, the current rate (samples per second
of stamps over the last second), exact duplicates, samples older than the newest one
(out of order) and, given the sensor's nominal rate, the samples that never came (dropped:
the stamps' span times the nominal rate, less the distinct samples received). Its
:meth:`StreamHealth.status` is the node's diagnostic: WARN ``stale: ...`` while the
measurement is stale, OK otherwise, the counts as key-values.
"""

from __future__ import annotations

import collections
import math
from typing import Optional

from feeder_model.core.status import Level, Status

#: Span of stamps (s) over which the current sample rate is counted.
RATE_WINDOW_S = 1.0


class StreamHealth:
    """Counts of one raw stream.

    Parameters
    ----------
    nominal_rate_hz : float
        The sensor's sample rate (Hz); 0 when unknown (drops are then not counted).
    """

    def __init__(self, nominal_rate_hz: float = 0.0):
        self.nominal_rate_hz = float(nominal_rate_hz)
        self.received = 0
        self.duplicates = 0
        self.out_of_order = 0
        self.first_s = math.nan
        self.newest_s = math.nan
        self._recent = collections.deque()   # stamps of the distinct samples, last RATE_WINDOW_S
        self._recent_set = set()

    def sample(self, stamp_s: float) -> None:
        """One sample arrived, stamped ``stamp_s`` (s)."""
        self.received += 1
        if stamp_s in self._recent_set:
            self.duplicates += 1
            return
        if self.received - self.duplicates == 1:
            self.first_s = self.newest_s = stamp_s
        elif stamp_s < self.newest_s:
            self.out_of_order += 1
        else:
            self.newest_s = stamp_s
        self.first_s = min(self.first_s, stamp_s)
        self._recent.append(stamp_s)
        self._recent_set.add(stamp_s)
        while self._recent and self._recent[0] < self.newest_s - RATE_WINDOW_S:
            self._recent_set.discard(self._recent.popleft())

    @property
    def distinct(self) -> int:
        """Samples received less the duplicates."""
        return self.received - self.duplicates

    @property
    def rate_hz(self) -> float:
        """Distinct samples per second of stamps over the last :data:`RATE_WINDOW_S` (Hz)."""
        if len(self._recent) < 2:
            return 0.0
        span = self.newest_s - min(self._recent)
        return (len(self._recent) - 1) / span if span > 0 else 0.0

    @property
    def dropped(self) -> Optional[int]:
        """Samples that never came, from the nominal rate (None without one)."""
        if self.nominal_rate_hz <= 0 or not self.distinct:
            return None
        expected = round((self.newest_s - self.first_s) * self.nominal_rate_hz) + 1
        return max(0, expected - self.distinct)

    def status(self, stale_reason: Optional[str], measurement=None) -> Status:
        """The diagnostic: WARN ``stale: <reason>`` when ``stale_reason`` is given, else OK;
        ``measurement`` (a fresh :class:`~feeder_model.sensing.stream_lockin.StreamMeasurement`)
        adds the amplitudes and phases."""
        dropped = self.dropped
        values = [("sample_rate_hz", f"{self.rate_hz:.1f}"),
                  ("nominal_rate_hz", f"{self.nominal_rate_hz:g}"),
                  ("samples_received", str(self.received)),
                  ("dropped", "unknown (nominal_rate 0)" if dropped is None else str(dropped)),
                  ("duplicates", str(self.duplicates)),
                  ("out_of_order", str(self.out_of_order)),
                  ("newest_sample_s", f"{self.newest_s:.6f}")]
        if stale_reason is not None:
            return Status(Level.WARN, f"stale: {stale_reason}", tuple(values))
        if measurement is not None:
            values += [("vertical_m_s2", f"{measurement.vertical:.4g}"),
                       ("tangential_m_s2", f"{measurement.tangential:.4g}"),
                       ("vertical_phase_deg", f"{measurement.vertical_phase_deg:.2f}"),
                       ("tangential_phase_deg", f"{measurement.tangential_phase_deg:.2f}")]
        return Status(Level.OK, f"demodulating {self.rate_hz:.0f} samples/s", tuple(values))
