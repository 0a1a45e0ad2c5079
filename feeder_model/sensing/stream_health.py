"""The health of a raw sample stream, for diagnostics (pure Python).

:class:`StreamHealth` counts what arrives on ``sensor/bowl_imu`` as
``feeder_accelerometer_node`` receives it: the samples, the current rate (samples per second
of stamps over the last second), exact duplicates, samples older than the newest one
(out of order), given the sensor's nominal rate the samples that never came (dropped: the
stamps' span times the nominal rate, less the distinct samples received) and the share of
them over the last second (loss), the stamp jitter (from the intervals between the samples
in the order they came), and what was refused: non-finite samples, absurd stamps, time
bases that jumped (re-synced), bad drive messages. Its :meth:`StreamHealth.status` is the
node's diagnostic: WARN ``stale: ...`` while the measurement is stale; WARN naming the
stream's quality when the window's error bound exceeds
:data:`~feeder_model.sensing.stream_lockin.QUALITY_LIMIT` or its drive periods are off the
commanded one or it lost more than :data:`~feeder_model.sensing.stream_lockin.LOSS_LIMIT`
of its samples over the last second, and for :data:`EVENT_HOLD_S` after a refused sample or
a re-sync; ERROR for
that long after a refused drive command; OK otherwise; the counts as key-values.
"""

from __future__ import annotations

import collections
import math
from typing import Optional

import numpy as np

from feeder_model.sensing.stream_lockin import (LOSS_LIMIT, QUALITY_FLOOR_M_S2,
                                                QUALITY_LIMIT, SYNC_TOLERANCE)
from feeder_model.core.status import Level, Status

#: Span of stamps (s) over which the current sample rate, loss and jitter are counted.
RATE_WINDOW_S = 1.0
#: Wall time (s) a refused sample, a re-sync or a refused command stays in the diagnostic.
EVENT_HOLD_S = 5.0
#: MAD to standard deviation (normal), and sqrt(2) from an interval to one stamp's error.
_MAD_TO_STAMP_SIGMA = 1.4826 / math.sqrt(2.0)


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
        self.nonfinite = 0
        self.bad_stamps = 0
        self.resyncs = 0
        self.first_s = math.nan
        self.newest_s = math.nan
        self._dropped_before = 0          # dropped on the time bases before a re-sync
        self._distinct_before = 0
        self._recent = collections.deque()   # stamps of the distinct samples, last RATE_WINDOW_S
        self._recent_set = set()
        self._arrival = collections.deque()  # (stamp, interval from the one before) as they came
        self._previous = None
        self._events = {}                    # kind -> (level, message, wall s)

    def sample(self, stamp_s: float) -> None:
        """One sample arrived, stamped ``stamp_s`` (s)."""
        self.received += 1
        if stamp_s in self._recent_set:
            self.duplicates += 1
            return
        if self.received - self.duplicates - self._distinct_before == 1:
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
        if self._previous is not None:
            self._arrival.append((stamp_s, stamp_s - self._previous))
        self._previous = stamp_s
        while self._arrival and self._arrival[0][0] < self.newest_s - RATE_WINDOW_S:
            self._arrival.popleft()

    def refused(self, kind: str, message: str, wall_s: float) -> None:
        """A sample refused (``kind`` ``nonfinite``, ``stamp`` or ``behind``, as
        :meth:`~feeder_model.sensing.stream_lockin.StreamLockIn.add_sample` says) at wall time
        ``wall_s`` (s): counted, named in the diagnostic for :data:`EVENT_HOLD_S`."""
        self.received += 1
        self._distinct_before += 1      # not a sample of the stream's span
        if kind == "nonfinite":
            self.nonfinite += 1
        else:
            self.bad_stamps += 1
        count = self.nonfinite if kind == "nonfinite" else self.bad_stamps
        self._events[kind] = (Level.WARN, f"{message} ({count} so far)", wall_s)

    def resync(self, message: str, wall_s: float) -> None:
        """The stream's time base jumped and the lock-in re-synced (``message`` says how):
        the span of stamps starts again (drops so far kept), named for :data:`EVENT_HOLD_S`.
        The samples the re-sync took are counted again by :meth:`sample`."""
        dropped = self.dropped
        self._dropped_before += dropped or 0
        self._distinct_before = self.received - self.duplicates
        self.first_s = self.newest_s = math.nan
        self._recent.clear()
        self._recent_set.clear()
        self._arrival.clear()
        self._previous = None
        self.resyncs += 1
        self._events["resync"] = (Level.WARN, message, wall_s)

    def event(self, kind: str, level: Level, message: str, wall_s: float) -> None:
        """Something else to name in the diagnostic for :data:`EVENT_HOLD_S` (a refused
        drive command: ERROR)."""
        self._events[kind] = (level, message, wall_s)

    @property
    def distinct(self) -> int:
        """Samples received less the duplicates and the refused ones."""
        return self.received - self.duplicates - self.nonfinite - self.bad_stamps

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
        here = self.received - self.duplicates - self._distinct_before
        if here <= 0 or math.isnan(self.first_s):
            return self._dropped_before
        expected = round((self.newest_s - self.first_s) * self.nominal_rate_hz) + 1
        return self._dropped_before + max(0, expected - here)

    @property
    def loss(self) -> float:
        """Share of the samples that never came over the last :data:`RATE_WINDOW_S`, from
        the nominal rate (NaN without one or with fewer than two samples)."""
        if self.nominal_rate_hz <= 0 or len(self._recent) < 2:
            return math.nan
        span = self.newest_s - min(self._recent)
        expected = span * self.nominal_rate_hz + 1
        return max(0.0, 1.0 - len(self._recent) / expected) if span > 0 else math.nan

    @property
    def jitter_s(self) -> float:
        """Standard deviation of the stamps' error (s), from the intervals between samples
        in the order they came over the last :data:`RATE_WINDOW_S`: the median absolute
        deviation of the intervals from their median (robust to the few an occasional drop
        doubles), as a normal's sigma, over sqrt 2 (an interval holds two stamps' errors).
        NaN with fewer than 8 intervals."""
        if len(self._arrival) < 8:
            return math.nan
        d = np.fromiter((x[1] for x in self._arrival), float, len(self._arrival))
        return float(np.median(np.abs(d - np.median(d)))) * _MAD_TO_STAMP_SIGMA

    def _quality(self, measurement) -> str:
        """The stream's quality problem in ``measurement`` ('' for none)."""
        if measurement is None or not hasattr(measurement, "uncertainty"):
            return ""
        problems = []
        u = measurement.uncertainty()
        if u > QUALITY_LIMIT:
            problems.append(f"amplitude uncertain by {100 * u:.2g} % (more than "
                            f"{100 * QUALITY_LIMIT:g} % of it or of "
                            f"{QUALITY_FLOOR_M_S2:g} m/s^2)")
        if measurement.sync_deviation > SYNC_TOLERANCE:
            problems.append(f"a drive period {100 * measurement.sync_deviation:.2g} % off the "
                            f"commanded one (more than {100 * SYNC_TOLERANCE:g} %: stamps on "
                            "another time base than the drive's)")
        loss, jitter = self.loss, self.jitter_s
        if loss > LOSS_LIMIT:
            problems.append(f"{100 * loss:.1f} % of the samples lost over the last second "
                            f"(more than {100 * LOSS_LIMIT:g} %)")
        if not problems:
            return ""
        measured = [f"{100 * measurement.loss:.1f} % of the window's samples lost"]
        if not math.isnan(loss) and loss <= LOSS_LIMIT:
            measured.append(f"{100 * loss:.1f} % over the last second")
        if not math.isnan(jitter):
            measured.append(f"stamp jitter {1e3 * jitter:.2g} ms")
        return f"stream quality: {', '.join(problems)}; {', '.join(measured)}"

    def _held_events(self, wall_s: Optional[float]) -> list:
        """The events still named at wall time ``wall_s`` (all when None)."""
        held = [(level, message) for level, message, at in self._events.values()
                if wall_s is None or wall_s - at <= EVENT_HOLD_S]
        return sorted(held, key=lambda e: -int(e[0]))

    def status(self, stale_reason: Optional[str], measurement=None,
               wall_s: Optional[float] = None) -> Status:
        """The diagnostic: WARN ``stale: <reason>`` when ``stale_reason`` is given; WARN
        ``stream quality: ...`` when ``measurement`` (the newest fresh
        :class:`~feeder_model.sensing.stream_lockin.StreamMeasurement`) is off the promised
        accuracy; the events of the last :data:`EVENT_HOLD_S` at wall time ``wall_s`` (s)
        after those (ERROR for a refused command); OK otherwise. ``measurement`` adds the
        amplitudes and phases."""
        values = self._values(measurement if stale_reason is None else None)
        parts, level = [], Level.OK
        if stale_reason is not None:
            parts.append(f"stale: {stale_reason}")
            level = Level.WARN
        else:
            quality = self._quality(measurement)
            if quality:
                parts.append(quality)
                level = Level.WARN
        for event_level, message in self._held_events(wall_s):
            parts.append(message)
            level = max(level, event_level)
        if not parts:
            return Status(Level.OK, f"demodulating {self.rate_hz:.0f} samples/s", values)
        return Status(level, "; ".join(parts), values)

    def _values(self, measurement) -> tuple:
        dropped, loss, jitter = self.dropped, self.loss, self.jitter_s
        values = [("sample_rate_hz", f"{self.rate_hz:.1f}"),
                  ("nominal_rate_hz", f"{self.nominal_rate_hz:g}"),
                  ("samples_received", str(self.received)),
                  ("dropped", "unknown (nominal_rate 0)" if dropped is None else str(dropped)),
                  ("loss_last_second_percent", "unknown" if math.isnan(loss)
                   else f"{100 * loss:.2f}"),
                  ("stamp_jitter_ms", "unknown" if math.isnan(jitter) else f"{1e3 * jitter:.3g}"),
                  ("duplicates", str(self.duplicates)),
                  ("out_of_order", str(self.out_of_order)),
                  ("nonfinite_samples", str(self.nonfinite)),
                  ("refused_stamps", str(self.bad_stamps)),
                  ("time_base_resyncs", str(self.resyncs)),
                  ("newest_sample_s", f"{self.newest_s:.6f}")]
        if measurement is not None:
            values += [("vertical_m_s2", f"{measurement.vertical:.4g}"),
                       ("tangential_m_s2", f"{measurement.tangential:.4g}"),
                       ("vertical_phase_deg", f"{measurement.vertical_phase_deg:.2f}"),
                       ("tangential_phase_deg", f"{measurement.tangential_phase_deg:.2f}")]
            if hasattr(measurement, "uncertainty"):
                values.append(("amplitude_error_bound_percent",
                               f"{100 * measurement.uncertainty():.3g}"))
        return tuple(values)
