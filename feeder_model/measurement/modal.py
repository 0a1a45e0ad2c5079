"""Modal identification from FRFs: natural frequencies, damping ratios, modal constants.

Method
------
1. **Peak picking** locates the candidate modes: the peaks of the mean over the responses of
   ``gamma^2 |H| / omega^2`` (the receptance, in which low modes are not dwarfed by high
   ones, weighted by the coherence ``gamma^2`` so that noise makes no peaks), each channel
   scaled to its maximum, inside the analysis band; the most prominent ``MAX_MODES``
   are kept (the model has three degrees of freedom).
2. **LSCF** (least-squares complex frequency domain, Guillaume et al. 2003; the
   implementation of sdypy-EMA, ``sdypy.EMA.Model``) fits a common-denominator model
   of all the FRFs for the poles, over increasing model orders; the stable pole closest to
   each candidate peak is taken (``select_closest_poles``): its natural frequency
   ``f_n = |lambda| / 2 pi`` and damping ratio ``zeta = -Re(lambda) / |lambda|``.
3. **LSFD** (least-squares frequency domain, sdypy-EMA's ``get_constants``) then fits the
   modal constants ``A_ir`` of each response ``i`` and mode ``r`` with those poles (with
   lower and upper residuals). With one excitation the ratio ``A_ir / A_kr`` of two
   responses is the ratio of the mode shape at the two sensors.

A mode counts as **resolved** when (a) a stable pole lies within the peak's half-power
band, (b) that band spans at least :data:`MIN_LINES_PER_BANDWIDTH` frequency lines (coarser
lines smear the peak and bias the damping) and (c) the best coherence of the responses at
the pole is at least :data:`MIN_COHERENCE`. Unresolved modes are reported as None.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Optional, Sequence

import numpy as np
from scipy.signal import find_peaks

from feeder_model.measurement.errors import MeasurementError

MAX_MODES = 3
#: Lines the half-power band ``2 zeta f_n`` must span for the mode to count as resolved.
MIN_LINES_PER_BANDWIDTH = 4.0
#: Coherence a mode needs (best channel at the natural frequency) to count as resolved.
MIN_COHERENCE = 0.8
#: A peak must stand out of the mean scaled curve by this much (fraction of its maximum).
PEAK_PROMINENCE = 0.01
#: Share of a channel's response at a natural frequency that the mode must carry for a
#: mode-shape ratio with that channel.
MIN_DOMINANCE = 0.5
#: ... and the least peak (receptance) of the mode in that channel, as a fraction of the
#: channel's largest modal peak (the BFV's base vertical sensor sees mode 1 at 1 %: a ratio
#: with it came out 40 % off on a sweep).
MIN_VISIBILITY = 0.1
#: Highest LSCF model order (sdypy-EMA's ``pol_order_high``). Higher orders over-model 1 %
#: noise: at 30 and above the lightly damped mode 3 of a sweep splits into spurious poles and
#: the closest-pole selection may take one (its damping 10-60 % off); from 20 to 24 every
#: synthesized impact and sweep record of the tests kept the damping within 12 %.
POLYNOMIAL_ORDER = 24


@dataclass(frozen=True)
class IdentifiedMode:
    """One mode found in the FRFs.

    Attributes
    ----------
    natural_frequency_hz : float
        Undamped natural frequency of the pole (Hz).
    damping_ratio : float
        Viscous damping ratio of the pole (dimensionless).
    peak_hz : float
        The FRF peak it was picked from (Hz).
    resolved : bool
        Whether the record resolves it (see the module docstring).
    coherence : dict
        Coherence of each response at the natural frequency (None where unknown).
    constants : dict
        LSFD modal constant ``A`` of each response, in the accelerance form
        ``H = (j omega)^2 sum_r [A_r / (j omega - lambda_r) + conj]`` (m/N/s, rad/N/s).
    dominance : dict
        ``|mode term| / |H|`` of each response at the natural frequency: near 1 where the
        mode dominates that channel's response, small where the channel hardly moves in it
        (its constant, and a ratio with it, is then unreliable).
    visibility : dict
        The mode's peak in each response's receptance (``|mode term| / omega_n^2`` at its
        natural frequency) over the largest peak of any identified mode in that response: a
        channel that barely sees the mode has a small one.
    reason : str
        Why it is not resolved ("" when it is).
    """

    natural_frequency_hz: float
    damping_ratio: float
    peak_hz: float
    resolved: bool
    coherence: dict
    constants: dict
    dominance: dict
    visibility: dict = field(default_factory=dict)
    reason: str = ""


def _quiet(call, *args, **kwargs):
    """Run a sdypy-EMA call without its progress bars and numerical warnings."""
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()), \
            contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        return call(*args, **kwargs)


def pick_peaks(frequency_hz: np.ndarray, frfs: Sequence[np.ndarray], band: tuple,
               coherence: Sequence[Optional[np.ndarray]] = (),
               max_modes: int = MAX_MODES) -> list:
    """Frequencies (Hz) of the most prominent peaks in ``band``, ascending, of the mean over
    the responses of ``gamma^2 |H| / omega^2`` scaled to its maximum (see the module
    docstring); a peak stands at least :data:`PEAK_PROMINENCE` out."""
    inside = (frequency_hz >= band[0]) & (frequency_hz <= band[1])
    omega2 = (2 * np.pi * frequency_hz[inside]) ** 2
    curves = []
    for i, h in enumerate(frfs):
        c = coherence[i] if i < len(coherence) and coherence[i] is not None else 1.0
        curve = np.abs(h[inside]) / omega2 * (c[inside] if np.ndim(c) else c)
        curves.append(curve / max(np.max(curve), 1e-300))
    peaks, properties = find_peaks(np.mean(curves, axis=0), prominence=PEAK_PROMINENCE)
    best = peaks[np.argsort(properties["prominences"])[::-1][:max_modes]]
    return sorted(float(f) for f in frequency_hz[inside][best])


def identify_modes(frequency_hz: np.ndarray, frfs: dict, coherence: dict, band: tuple,
                   source: str = "record") -> tuple:
    """Modes of FRFs of one excitation (see the module docstring), ascending in frequency.

    Parameters
    ----------
    frequency_hz : ndarray
        Uniformly spaced frequency lines (Hz), from 0 or above.
    frfs : dict
        Response name -> complex accelerance ((m/s^2)/N or (rad/s^2)/N).
    coherence : dict
        Response name -> coherence at the same lines (a missing name: unknown).
    band : tuple of float
        ``(low, high)``: the analysis band (Hz).

    Returns
    -------
    modes : list of IdentifiedMode
    fitted_frequency_hz : ndarray
        The lines of the analysis band (Hz).
    fitted : dict
        Response name -> the LSFD synthesis of the FRF (modes and residuals) at those lines.

    Raises
    ------
    MeasurementError
        For a band outside the lines, or no peak in the band.
    """
    try:
        from sdypy import EMA
    except ImportError:
        raise MeasurementError("sdypy-EMA: modal identification needs sdypy-EMA "
                               "(pip install 'feeder_model[measurement]')") from None
    low, high = band
    df = float(frequency_hz[1] - frequency_hz[0])
    if not (frequency_hz[0] <= low < high <= frequency_hz[-1]) or high - low < 10 * df:
        raise MeasurementError(
            f"--band={low:g},{high:g}: must lie within the measured lines "
            f"{frequency_hz[0]:g}-{frequency_hz[-1]:g} Hz and span at least 10 of them "
            f"({df:.4g} Hz apart)")
    names = list(frfs)
    peaks = pick_peaks(frequency_hz, [frfs[n] for n in names], band,
                       [coherence.get(n) for n in names])
    if not peaks:
        raise MeasurementError(f"{source}: no resonance peak between {low:g} and {high:g} Hz")
    keep = frequency_hz <= high + 2 * df
    matrix = np.array([frfs[n][keep] for n in names])
    try:
        model = EMA.Model(matrix, frequency_hz[keep], lower=low, upper=high,
                          pol_order_high=POLYNOMIAL_ORDER, frf_form="accelerance")
        _quiet(model.get_poles, method="lscf", show_progress=False)
        _quiet(model.select_closest_poles, peaks, f_window=min(10.0, high - low))
        synthesis, constants = _quiet(model.get_constants, whose_poles="own")
    except (ValueError, np.linalg.LinAlgError, IndexError) as exc:
        raise MeasurementError(f"{source}: modal fit failed: {exc}") from None
    modes = []
    for r, peak in enumerate(peaks):
        fn, zeta = float(model.nat_freq[r]), float(model.nat_xi[r])
        coh = {}
        for n in names:
            c = coherence.get(n)
            coh[n] = None if c is None else float(np.interp(fn, frequency_hz, c))
        known = [c for c in coh.values() if c is not None]
        bandwidth = 2.0 * zeta * fn if math.isfinite(zeta) else 0.0
        if not (fn > 0 and zeta > 0) or abs(fn - peak) > max(bandwidth, 2 * df):
            reason = "no stable pole at the peak"
        elif any(abs(fn - m.natural_frequency_hz) < 1e-9 * fn for m in modes):
            reason = "the same pole as another peak"
        elif bandwidth < MIN_LINES_PER_BANDWIDTH * df:
            reason = (f"half-power band {bandwidth:.3g} Hz spans fewer than "
                      f"{MIN_LINES_PER_BANDWIDTH:g} lines of {df:.3g} Hz: record too short")
        elif known and max(known) < MIN_COHERENCE:
            reason = f"coherence {max(known):.2f} below {MIN_COHERENCE:g}"
        else:
            reason = ""
        pole = complex(model.all_poles[model.pole_ind[r, 0]][model.pole_ind[r, 1]])
        jw = 2j * math.pi * fn
        dominance, peaks_r = {}, {}
        for i, n in enumerate(names):
            a = complex(constants[i, r])
            term = jw ** 2 * (a / (jw - pole) + a.conjugate() / (jw - pole.conjugate()))
            measured = complex(np.interp(fn, frequency_hz, frfs[n].real)
                               + 1j * np.interp(fn, frequency_hz, frfs[n].imag))
            dominance[n] = abs(term) / max(abs(measured), 1e-300)
            peaks_r[n] = abs(term) / abs(jw) ** 2 if fn > 0 else 0.0
        modes.append(IdentifiedMode(fn, zeta, peak, not reason, coh,
                                    {n: complex(constants[i, r]) for i, n in enumerate(names)},
                                    dominance, peaks_r, reason))
    largest = {n: max(m.visibility[n] for m in modes) for n in names}
    modes = [replace(m, visibility={n: m.visibility[n] / max(largest[n], 1e-300)
                                    for n in names}) for m in modes]
    lines = model.freq
    inside = (lines >= low) & (lines <= high)
    fitted = {n: np.asarray(synthesis[i])[inside] for i, n in enumerate(names)}
    return modes, np.asarray(lines)[inside], fitted


def mode_ratio(mode: IdentifiedMode, numerator: str, denominator: str,
               scale: float = 1.0, max_phase_deg: float = 10.0) -> Optional[float]:
    """The real mode-shape ratio ``scale * A_num / A_den`` of one mode, or None when it is
    not reliable: a channel the mode does not dominate (:attr:`IdentifiedMode.dominance`
    below :data:`MIN_DOMINANCE`), that barely sees it (:attr:`IdentifiedMode.visibility`
    below :data:`MIN_VISIBILITY`) or whose coherence is below :data:`MIN_COHERENCE`, or
    constants not (nearly) in phase or counter-phase (a proportionally damped mode has real
    shapes)."""
    a, b = mode.constants[numerator], mode.constants[denominator]
    for name in (numerator, denominator):
        c = mode.coherence.get(name)
        if (c is not None and c < MIN_COHERENCE) or mode.dominance[name] < MIN_DOMINANCE \
                or mode.visibility[name] < MIN_VISIBILITY:
            return None
    if b == 0:
        return None
    ratio = a / b
    phase = math.degrees(abs(math.atan2(ratio.imag, ratio.real)))
    if min(phase, 180.0 - phase) > max_phase_deg:
        return None
    return float(scale * math.copysign(abs(ratio), ratio.real))
