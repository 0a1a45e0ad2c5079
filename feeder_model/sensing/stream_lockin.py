"""Lock-in demodulation of a raw, timestamped accelerometer stream on a drive sync reference.

The lock-in of the virtual feeder (:mod:`feeder_model.sensing.lockin`) on real data: samples
arrive one message each with their own stamps (jitter, dropped, duplicated and out-of-order
messages), and the drive's phase reference is a stamp at the start of each drive period
(force phase zero, ``drive/sync``). Over the last ``periods`` drive periods ending at the
newest sample, the amplitude and phase ``A e^{i theta}`` of the drive's tone
``a = A cos(phi + theta)`` come from a weighted least-squares fit of the tone, a constant
and (where the samples resolve them) the 2nd and 3rd harmonics, each sample weighted by
``w(t) dt``: ``w`` the Hann window of :class:`~feeder_model.sensing.lockin.LockIn` over the
window, ``dt`` the sample's trapezoid interval on the stamps as they are spaced. On whole,
evenly spaced periods that is the lock-in sum ``2 int w a e^{-i phi} dt / int w dt``; on
drops and holes it stays the tone's amplitude (the sum does not: issue 25). What the tone
leaves gives each window its error bound (:class:`StreamMeasurement`). The drive phase
``phi(t)`` is ``2 pi n (t - s_k) / (s_{k+1} - s_k)`` between sync stamps ``s_k`` (frequency
changes follow; ``n`` the whole number of commanded periods nearest to the interval, at
least 1: more than one where sync messages were lost), ``2 pi f (t - s_last)`` after the
last one and ``2 pi f (t - s_0)`` before the first, ``f`` the commanded drive frequency.

Samples and syncs are sorted by stamp, duplicates dropped: of the samples with one stamp, the
first received is used; non-finite samples, absurd stamps and a time base that jumped back
are refused or re-synced (:meth:`StreamLockIn.add_sample`). The measurement is **stale**
(:meth:`StreamLockIn.measure` returns a result with ``stale`` set and no values) when the
window holds a gap between samples longer than ``stale_after_s``, the newest sample is older
than that, no sync reference came within ``stale_after_s`` plus a drive period, the window
is not yet whole, too few samples a period (or far below the nominal rate) came, or its
samples do not fit a tone; after a gap it stays stale until a whole window of samples after
it has arrived. Timestamp jitter of standard deviation ``sigma`` is noise on each window,
about ``A omega sigma / sqrt(2 N_eff)`` (``N_eff = 2 N / 3`` for the Hann window of ``N``
samples: 0.6 % for +/-0.5 ms at 2 kHz and 50 Hz), with a bias (``1 - sinc(omega a)`` = 0.4 %
low for uniform +/-``a``): both are in the window's error bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from feeder_model.sensing.lockin import DEFAULT_PERIODS
from feeder_model.core.drive import check_frequency
from feeder_model.core.errors import DriveCommandError, FeederConfigError, SimulationError
from feeder_model.core.typed_settings import typed_settings
from feeder_model.dynamics.waveforms import TWO_PI

#: Default longest gap between samples (s) before the measurement turns stale.
DEFAULT_STALE_AFTER_S = 0.05
#: No sample may carry more than 1/MAX_SAMPLE_SHARE of the lock-in window's Hann weight.
MAX_SAMPLE_SHARE = 4.0
#: Samples kept (s of stream) beyond the window, for late out-of-order messages.
KEEP_S = 0.5
#: Fewest samples a drive period that give its tone (2 is Nyquist: the tone aliases to DC).
MIN_SAMPLES_PER_PERIOD = 2.5
#: A window sampled at less than this share of the sensor's nominal rate is no measurement.
NOMINAL_SHARE = 0.5
#: The accuracy promised at OK: the window's own error bound on the amplitude (from what the
#: fitted tone leaves, :class:`StreamMeasurement`) at most this share of the amplitude ...
QUALITY_LIMIT = 0.01
#: ... or of this amplitude (m/s^2), below which the limit is absolute (a feeder at rest).
QUALITY_FLOOR_M_S2 = 2.0
#: A stream losing more than this share of its samples over the last second is named (WARN)
#: even when its windows fit (a link or a consumer that cannot keep up).
LOSS_LIMIT = 0.1
#: A drive period (between syncs) off the commanded one by more than this share: the
#: reference phase between the syncs is not to be trusted (WARN).
SYNC_TOLERANCE = 0.005
#: An error bound beyond this share of an amplitude: no measurement at all (stale). Large: a
#: window of a feeder in a transient (a resonance sweep, the soft start) fits a steady tone
#: only within 5-13 % and is still the window's amplitude; stamps on a broken time base
#: leave 30-60 %.
UNUSABLE_LIMIT = 0.15
#: A stamp more than this ahead of the node's clock (s) is absurd: the sample is rejected.
FUTURE_TOLERANCE_S = 1.0
#: Longest window (s) the lock-in takes: a drive frequency whose window is longer is refused
#: (0.01 Hz would be a 500 s window, a million samples kept at 2 kHz; a vibratory feeder
#: runs at 25-200 Hz).
MAX_WINDOW_S = 2.0
#: A stamp more than this behind the node's clock (s) is absurd too: a message that late, or
#: a sensor's time base that jumped back while the node's clock did not (on sim time a
#: restarted simulator moves both: the lock-in then re-syncs).
BEHIND_TOLERANCE_S = 10.0
#: Consecutive samples stamped before anything the window can use that mean the stream's
#: time base jumped back (a driver restart): the lock-in re-syncs on them.
JUMP_SAMPLES = 8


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
    vertical_error, tangential_error : float
        Bounds on the amplitudes' errors (m/s^2, about 95 %): the window's confidence, from
        the scatter of its samples about the fitted tone (noise, stamp jitter, motion the
        drive reference does not explain): twice the amplitude's standard deviation plus
        the bias such scatter can cause (stamp jitter of standard deviation ``s`` reads
        ``A (1 - omega^2 s^2 / 2)``: the residual's variance over ``A`` bounds it, and ``A``
        itself).
    loss : float
        Fraction of the window's samples that never came (0 to 1).
    sync_deviation : float
        The largest relative difference between a drive period of the window (between two
        sync stamps; a whole number of them where a sync was lost) and the commanded period
        ``1 / frequency_hz``: stamps on a time base that is not the drive's (a clock that
        runs fast or jumps) show here; the reference phase is then wrong between the syncs.
    """

    time_s: float
    stale: bool
    reason: str = ""
    vertical: float = math.nan
    tangential: float = math.nan
    vertical_phase_deg: float = math.nan
    tangential_phase_deg: float = math.nan
    samples: int = 0
    vertical_error: float = math.nan
    tangential_error: float = math.nan
    loss: float = math.nan
    sync_deviation: float = math.nan

    def uncertainty(self) -> float:
        """The larger error bound of the two amplitudes relative to that amplitude or to
        :data:`QUALITY_FLOOR_M_S2`, whichever is larger (NaN when stale)."""
        return max(error / max(amplitude, QUALITY_FLOOR_M_S2)
                   for amplitude, error in ((self.vertical, self.vertical_error),
                                            (self.tangential, self.tangential_error)))

    def unusable(self) -> str:
        """Why this window is no measurement ('' when it is one): the error bound of an
        amplitude of at least :data:`QUALITY_FLOOR_M_S2` beyond :data:`UNUSABLE_LIMIT` of it
        (a smaller amplitude, a bowl at rest or barely driven, is always a measurement: the
        controller must hear it to start)."""
        for amplitude, error in ((self.vertical, self.vertical_error),
                                 (self.tangential, self.tangential_error)):
            if amplitude >= QUALITY_FLOOR_M_S2 and error > UNUSABLE_LIMIT * amplitude:
                return (f"the samples do not fit the drive's tone: amplitude uncertain by "
                        f"{100 * error / amplitude:.3g} % (more than {100 * UNUSABLE_LIMIT:g} %)")
        return ""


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
    nominal_rate_hz : float
        The sensor's sample rate (Hz; 0 = unknown): a window sampled at less than
        :data:`NOMINAL_SHARE` of it is no measurement, and the loss is counted against it.
    """

    def __init__(self, periods: int = DEFAULT_PERIODS,
                 stale_after_s: float = DEFAULT_STALE_AFTER_S, frequency_hz: float = 50.0,
                 nominal_rate_hz: float = 0.0):
        if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
            raise SimulationError(f"lock-in periods={periods!r}: must be an integer >= 1")
        if not (isinstance(stale_after_s, (int, float)) and stale_after_s > 0
                and math.isfinite(stale_after_s)):
            raise SimulationError(f"stale_after_s={stale_after_s!r}: must be a positive time (s)")
        if not 0.0 <= nominal_rate_hz < math.inf:
            raise SimulationError(f"nominal_rate_hz={nominal_rate_hz!r}: must be a rate >= 0 "
                                  "(Hz; 0 = unknown)")
        self.periods = int(periods)
        self.stale_after_s = float(stale_after_s)
        self.frequency_hz = self._checked(frequency_hz)
        self.nominal_rate_hz = float(nominal_rate_hz)
        self._t: list = []
        self._v: list = []
        self._h: list = []
        self._sync: list = []
        self._fresh_from = -math.inf  # samples before this (the end of a gap) are not used
        self._newest = -math.inf
        self._behind: list = []       # consecutive samples stamped before what is kept
        self.resyncs = 0

    # ------------------------------------------------------------------ input
    def set_frequency(self, frequency_hz: float) -> None:
        """The commanded drive frequency (Hz): the window length and the phase after the
        last sync. A frequency that is not a drive frequency, or whose window of ``periods``
        periods is longer than :data:`MAX_WINDOW_S`, raises
        :class:`~feeder_model.core.errors.DriveCommandError` (the last one kept)."""
        self.frequency_hz = self._checked(frequency_hz)

    def _checked(self, frequency_hz) -> float:
        frequency_hz = check_frequency(frequency_hz)
        if self.periods / frequency_hz > MAX_WINDOW_S:
            raise DriveCommandError(
                f"frequency_hz={frequency_hz!r}: the lock-in window of {self.periods} periods "
                f"would be {self.periods / frequency_hz:.4g} s, longer than {MAX_WINDOW_S:g} s "
                f"(at least {self.periods / MAX_WINDOW_S:g} Hz)")
        return frequency_hz

    def add_sync(self, stamp_s: float) -> str:
        """A drive period started (force phase zero) at ``stamp_s`` (s); '' when taken, else
        why not (a stamp that is not finite or negative)."""
        stamp_s = float(stamp_s)
        if not (math.isfinite(stamp_s) and stamp_s >= 0.0):
            return f"sync stamp {stamp_s!r} s: not a time >= 0"
        self._sync.append(stamp_s)
        return ""

    def add_sample(self, stamp_s: float, vertical: float, tangential: float,
                   now_s: Optional[float] = None) -> tuple:
        """One accelerometer sample (m/s^2) taken at ``stamp_s`` (s), received at the
        node's time ``now_s`` (s; None or <= 0: no clock yet, not checked).

        Returns
        -------
        (kind, message) : tuple of str
            ``("ok", "")`` when taken; ``("nonfinite", why)`` for a value that is not finite
            and ``("stamp", why)`` for a stamp that is not finite, negative, more than
            :data:`FUTURE_TOLERANCE_S` ahead of ``now_s`` or :data:`BEHIND_TOLERANCE_S`
            behind it (rejected, the stream unchanged);
            ``("behind", why)`` for a stamp before anything a window can use (held: the
            :data:`JUMP_SAMPLES`-th such sample in a row is ``("resync", why)``: the time
            base jumped back, the lock-in starts again on those samples).
        """
        stamp_s, vertical, tangential = float(stamp_s), float(vertical), float(tangential)
        if not (math.isfinite(vertical) and math.isfinite(tangential)):
            return "nonfinite", f"sample at {stamp_s:.6f} s: value not finite " \
                f"({vertical!r}, {tangential!r}), dropped"
        if not (math.isfinite(stamp_s) and stamp_s >= 0.0):
            return "stamp", f"sample stamp {stamp_s!r} s: not a time >= 0, dropped"
        if now_s is not None and now_s > 0.0 and stamp_s > now_s + FUTURE_TOLERANCE_S:
            return "stamp", (f"sample stamped {stamp_s - now_s:.4g} s ahead of the clock "
                             f"(more than {FUTURE_TOLERANCE_S:g} s), dropped")
        if now_s is not None and now_s > 0.0 and stamp_s < now_s - BEHIND_TOLERANCE_S:
            return "stamp", (f"sample stamped {now_s - stamp_s:.4g} s behind the clock "
                             f"(more than {BEHIND_TOLERANCE_S:g} s), dropped")
        if stamp_s < self._newest - self.window_s - KEEP_S:
            return self._held_behind(stamp_s, vertical, tangential)
        self._behind = []
        self._append(stamp_s, vertical, tangential)
        return "ok", ""

    def _append(self, stamp_s: float, vertical: float, tangential: float) -> None:
        self._t.append(stamp_s)
        self._v.append(vertical)
        self._h.append(tangential)
        self._newest = max(self._newest, stamp_s)

    def _held_behind(self, stamp_s: float, vertical: float, tangential: float) -> tuple:
        """A sample stamped before what the lock-in keeps: a message far too late, or the
        first of a time base that jumped back (held until :data:`JUMP_SAMPLES` in a row)."""
        self._behind.append((stamp_s, vertical, tangential))
        jump = self._behind[0][0] - self._newest
        if len(self._behind) < JUMP_SAMPLES:
            return "behind", (f"sample stamped {self._newest - stamp_s:.4g} s before the "
                              "newest, older than any window: held (a time base that jumped "
                              "back?)")
        held, self._behind = self._behind, []
        self._t, self._v, self._h = [], [], []
        self._sync = [x for x in self._sync if x <= stamp_s + self.stale_after_s]
        self._newest, self._fresh_from = -math.inf, held[0][0]
        for sample in held:
            self._append(*sample)
        self.resyncs += 1
        return "resync", (f"the stamps' time base jumped by {jump:+.6g} s: re-synced on "
                          f"{len(held)} samples from {held[0][0]:.6f} s")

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
        # whole periods between the syncs: one, or more where sync messages were lost (a busy
        # machine loses them as it loses samples: one period across two read every sample
        # of the second at half its phase)
        span = sync[ki + 1] - sync[ki]
        turns = np.maximum(1.0, np.round(span * self.frequency_hz))
        phase[inside] = TWO_PI * turns * (t[inside] - sync[ki]) / span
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
        reason = self._coverage(t, end)
        if reason:
            return StreamMeasurement(end, True, reason)
        start = end - self.window_s
        lo = max(0, int(np.searchsorted(t, start, side="left")) - 1)
        tw, vw, hw = t[lo:], v[lo:], h[lo:]
        weight = _trapezoid_hann(tw, start, end)
        reason = self._too_sparse(weight, tw, start)
        if reason:
            return StreamMeasurement(end, True, reason)
        fit = _WindowFit(self._phase(tw, sync), weight, self._harmonics(tw.size))
        (zv, sv), (zh, sh) = fit.tone(vw), fit.tone(hw)
        m = StreamMeasurement(
            end, False, "", float(abs(zv)), float(abs(zh)),
            math.degrees(math.atan2(zv.imag, zv.real)),
            math.degrees(math.atan2(zh.imag, zh.real)), int(tw.size), sv, sh,
            self._loss(tw, start), self._sync_deviation(sync, start, end))
        reason = m.unusable()
        return StreamMeasurement(end, True, reason) if reason else m

    def _coverage(self, t: np.ndarray, end: float) -> str:
        """Why the window is not covered by samples ('' when it is): a gap longer than
        ``stale_after_s``, or the stream younger than a window."""
        gaps = np.flatnonzero(np.diff(t) > self.stale_after_s)
        if gaps.size:
            self._fresh_from = max(self._fresh_from, float(t[gaps[-1] + 1]))
        start = end - self.window_s
        if start < self._fresh_from - 1e-12:
            return "gap in the samples: waiting for a whole window"
        # The first window must be whole: a window whose first 20 % are still to come (a
        # stream that started 20 ms ago into a 100 ms window) weighs the motion it has as
        # if it were the window's: 13 % high on a feeder still ringing up.
        spacing = float(np.median(np.diff(t))) if t.size > 1 else math.inf
        if start < t[0] - min(spacing, self.stale_after_s):
            return (f"waiting for a whole window: {end - t[0]:.3g} s of samples of the "
                    f"{self.window_s:.3g} s window ({self.periods} periods at "
                    f"{self.frequency_hz:g} Hz)")
        return ""

    def _too_sparse(self, weight: np.ndarray, tw: np.ndarray, start: float) -> str:
        """Why the window's samples cannot give the drive's tone ('' when they can)."""
        total = weight.sum()
        # A hole shorter than stale_after_s can still be most of a short window (a one-period
        # window at 50 Hz is 20 ms, the default stale_after_s 50 ms): the trapezoid across it
        # would stand for motion no sample saw. With N samples evenly spread, the heaviest
        # carries 2/N of the window's weight; one carrying more than 1/MAX_SAMPLE_SHARE means
        # too few samples or a hole where the window weighs.
        if not total > 0 or weight.max() > total / MAX_SAMPLE_SHARE:
            share = 1.0 if not total > 0 else float(weight.max() / total)
            return (f"one sample carries {100 * share:.0f} % of the window's weight "
                    f"(a hole in the samples or fewer than {2 * MAX_SAMPLE_SHARE:g} a window)")
        rate = (int(np.count_nonzero(tw >= start)) - 1) / self.window_s
        needed = MIN_SAMPLES_PER_PERIOD * self.frequency_hz
        if rate < needed:
            return (f"{rate:.4g} samples/s: too few for the {self.frequency_hz:g} Hz drive "
                    f"(at least {MIN_SAMPLES_PER_PERIOD:g} a period, {needed:.4g}/s)")
        if self.nominal_rate_hz > 0 and rate < NOMINAL_SHARE * self.nominal_rate_hz:
            return (f"{rate:.4g} samples/s, far below nominal_rate "
                    f"{self.nominal_rate_hz:g} Hz (at least {100 * NOMINAL_SHARE:g} % of it)")
        return ""

    def _sync_deviation(self, sync: np.ndarray, start: float, end: float) -> float:
        """The largest |interval f / n - 1| of the sync intervals that overlap the window,
        ``n`` the whole number of commanded periods nearest to ``interval f`` (at least 1:
        a lost sync message leaves two periods between syncs, and the phase across them is
        still right); 0 with fewer than two syncs there."""
        lo = max(0, int(np.searchsorted(sync, start, side="right")) - 1)
        hi = int(np.searchsorted(sync, end, side="left")) + 1
        periods = np.diff(sync[lo:hi]) * self.frequency_hz
        if periods.size == 0:
            return 0.0
        whole = np.maximum(1.0, np.round(periods))
        return float(np.max(np.abs(periods / whole - 1.0)))

    def _harmonics(self, samples: int) -> int:
        """Harmonics of the drive fitted besides its tone: 2 and 3 when the window's samples
        resolve them, so that a driven feeder's harmonics are not counted as noise."""
        per_period = samples / self.periods
        return 3 if per_period >= 2 * MIN_SAMPLES_PER_PERIOD * 3 else 1

    def _loss(self, tw: np.ndarray, start: float) -> float:
        """Fraction of the window's samples missing (against ``nominal_rate_hz``, else the
        median spacing); 0 for a whole window."""
        inside = tw[tw >= start]
        if inside.size < 2:
            return 1.0
        spacing = (1.0 / self.nominal_rate_hz if self.nominal_rate_hz > 0
                   else float(np.median(np.diff(inside))))
        expected = self.window_s / spacing
        return float(min(1.0, max(0.0, 1.0 - (inside.size - 1) / expected)))


def _trapezoid_hann(tw: np.ndarray, start: float, end: float) -> np.ndarray:
    """Trapezoidal weights of the Hann window over ``[start, end]`` on the actual stamps
    ``tw`` (the first one at or before ``start``), clipped to the window."""
    x = np.clip((tw - start) / (end - start), 0.0, 1.0)
    w = np.sin(np.pi * x) ** 2
    edges = np.concatenate(([start], 0.5 * (tw[1:] + tw[:-1]), [end]))
    return w * np.clip(np.diff(edges), 0.0, None)


class _WindowFit:
    """Weighted least squares of a window's samples on the drive's tone, a constant and
    ``harmonics`` - 1 further harmonics, with the samples' trapezoidal Hann weights ``u``.

    On whole, evenly spaced periods the columns are orthogonal under these weights and the
    tone's coefficient is the lock-in sum ``2 sum u a e^{-i phi} / sum u``; on holes, drops
    and jitter it stays the amplitude of a tone (the lock-in sum is not: a hole near the
    window's middle takes the e^{-2 i phi} term out of balance). The residual gives the
    confidence: the standard deviation of the amplitude from the scatter the tone leaves
    (noise, stamp jitter, motion the reference does not explain), by the sandwich estimate of
    the weighted fit.
    """

    def __init__(self, phase: np.ndarray, u: np.ndarray, harmonics: int):
        columns = [np.ones_like(phase)]
        for k in range(1, harmonics + 1):
            columns += [np.cos(k * phase), np.sin(k * phase)]
        self.x = np.stack(columns, axis=1)
        self.u = u / u.sum()
        xu = self.x * self.u[:, None]
        self.normal_inv = np.linalg.pinv(self.x.T @ xu)
        self.xu = xu
        self.n_eff = 1.0 / float(np.sum(self.u ** 2))

    def tone(self, a: np.ndarray) -> tuple:
        """``(A e^{i theta}, error)`` of ``a = A cos(phi + theta) + ...`` (sensor unit): the
        error bound is twice the standard deviation of ``A`` plus the residual's variance
        over ``A`` (the bias stamp jitter would cause if it were all the residual)."""
        beta = self.normal_inv @ (self.xu.T @ a)
        z = complex(beta[1], -beta[2])
        residual = a - self.x @ beta
        # sandwich, heteroscedasticity-consistent (stamp jitter scatters a sample by
        # A omega dt sin(phi + theta): in quadrature, it moves the phase more than the
        # amplitude): cov = N^-1 (X' U^2 R^2 X) N^-1, by n_eff / (n_eff - p) for the fit
        ur = self.u * residual
        meat = (self.x * (ur * ur)[:, None]).T @ self.x
        dof = self.n_eff / max(1.0, self.n_eff - self.x.shape[1])
        cov = self.normal_inv @ meat @ self.normal_inv * dof
        amplitude = abs(z)
        if amplitude > 0:
            c, s = beta[1] / amplitude, beta[2] / amplitude
            var_a = c * c * cov[1, 1] + s * s * cov[2, 2] + 2 * c * s * cov[1, 2]
        else:
            var_a = 0.5 * (cov[1, 1] + cov[2, 2])
        # (jitter's bias is at most the amplitude: a residual of noise on a bowl at rest
        # bounds nothing more)
        bias = (min(float(np.dot(self.u, residual ** 2)) / amplitude, amplitude)
                if amplitude > 0 else 0.0)
        return z, 2.0 * math.sqrt(max(0.0, var_a)) + bias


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
            StreamLockIn(self.lockin_periods, frequency_hz=self.initial_frequency)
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
