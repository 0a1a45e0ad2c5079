"""Modal identification from FRFs: natural frequencies, damping ratios, modal constants.

Method
------
1. **LSCF** (least-squares complex frequency domain, Guillaume et al. 2003; the
   implementation of sdypy-EMA, ``sdypy.EMA.Model.get_poles``) fits a common-denominator
   model of all the FRFs over the analysis band, at every model order from 2 to
   2 x :data:`POLYNOMIAL_ORDER` poles; the FRFs are fitted as receptances, each channel
   scaled to its maximum (:func:`lscf_weighting`), so that the low modes and the quiet
   channels weigh in.
2. **Stabilisation** (:func:`stabilisation`): a pole of one order is *stable* when the
   previous order has a pole within :data:`STABLE_FREQUENCY` in frequency and
   :data:`STABLE_DAMPING` in damping ratio (the usual chart of PolyMAX and LSCF users;
   Peeters et al. 2004). Physical poles line up as a *column* of stable poles over the
   orders; noise, leakage and the ripple of the H1 estimate give poles that wander or
   vanish from one order to the next. Stable poles closer than :data:`STABLE_FREQUENCY`
   form a column (:func:`stable_columns`); a column counts when it holds stable poles of at
   least :data:`MIN_STABLE_SHARE` of the orders. Its pole is the median frequency and
   damping ratio of its members.
3. **Selection** (:func:`select_columns`). Given a model's natural frequencies (``--config``),
   each model mode is looked for in its own window, :data:`SEARCH_WINDOW` either side of its
   predicted frequency and never past the geometric mean of it and a neighbouring mode's
   (the model's own modes separate the peaks): the counting column nearest to the predicted
   frequency is that mode; a window without one leaves the mode unidentified. Without a
   model, the :data:`MAX_MODES` most persistent columns are the modes, in ascending order.
4. **LSFD** (least-squares frequency domain, sdypy-EMA's ``get_constants``) then fits the
   modal constants ``A_ir`` of each response ``i`` and mode ``r`` with those poles (with
   lower and upper residuals). With one excitation the ratio ``A_ir / A_kr`` of two
   responses is the ratio of the mode shape at the two sensors.

A mode found counts as **resolved** when (a) its half-power band spans at least
:data:`MIN_LINES_PER_BANDWIDTH` frequency lines (coarser lines smear the peak and bias the
damping) and (b) the best coherence of the responses at the pole is at least
:data:`MIN_COHERENCE`. Unresolved modes are reported as None.

sdypy-EMA raises bare ``Exception`` on bad input and prints progress bars: every call goes
through ``_quiet``, which silences it and turns its failures into one
:class:`~feeder_model.measurement.errors.MeasurementError` line.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Optional, Sequence

import numpy as np

from feeder_model.measurement.errors import MeasurementError

#: Modes of the model (three degrees of freedom): the most a record is searched for.
MAX_MODES = 3
#: Lines the half-power band ``2 zeta f_n`` must span for the mode to count as resolved.
MIN_LINES_PER_BANDWIDTH = 4.0
#: Coherence a mode needs (best channel at the natural frequency) to count as resolved.
MIN_COHERENCE = 0.8
#: Share of a channel's response at a natural frequency that the mode must carry for a
#: mode-shape ratio with that channel.
MIN_DOMINANCE = 0.5
#: ... and the least peak (accelerance, as measured) of the mode in that channel, as a
#: fraction of the channel's largest modal peak (the BFV's base vertical sensor sees mode 1
#: at 1 %: a ratio with it came out 40 % off on a sweep). The accelerance, not the
#: receptance: on a vertical hit the base sensor sees mode 3 at 31 % of mode 2's accelerance
#: peak but 2.6 % of its receptance peak, and the zp/zb ratio of mode 3, which calibrate
#: needs to tell the spring from the bowl mass, was dropped.
MIN_VISIBILITY = 0.1
#: Highest LSCF model order (sdypy-EMA's ``pol_order_high``: up to twice as many poles).
POLYNOMIAL_ORDER = 24
#: Stabilisation: largest relative change of frequency from the previous order.
STABLE_FREQUENCY = 0.01
#: Stabilisation: largest relative change of damping ratio from the previous order.
STABLE_DAMPING = 0.05
#: Poles with a damping ratio outside (0, MAX_DAMPING) are not physical modes of a feeder.
MAX_DAMPING = 0.3
#: A column counts when it holds stable poles of at least this share of the model orders.
MIN_STABLE_SHARE = 0.25
#: Half-width of a model mode's search window, relative to its predicted frequency.
SEARCH_WINDOW = 0.25
#: Pole status in the stabilisation diagram.
NEW, STABLE_IN_FREQUENCY, STABLE = 0, 1, 2


@dataclass(frozen=True, eq=False)
class StabilisationDiagram:
    """The poles of every LSCF model order inside the band, with their stability.

    Attributes
    ----------
    order : ndarray of int
        Model order (number of poles of the fit) of each pole.
    frequency_hz, damping_ratio : ndarray
        Undamped natural frequency (Hz) and damping ratio of each pole.
    status : ndarray of int
        :data:`NEW` (no pole of the previous order near it), :data:`STABLE_IN_FREQUENCY`
        (frequency within :data:`STABLE_FREQUENCY`) or :data:`STABLE` (damping within
        :data:`STABLE_DAMPING` too).
    orders : int
        Number of model orders fitted.
    """

    order: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    status: np.ndarray
    orders: int

    def to_dict(self) -> dict:
        return {"order": self.order.tolist(), "frequency_hz": self.frequency_hz.tolist(),
                "damping_ratio": self.damping_ratio.tolist(), "status": self.status.tolist()}


@dataclass(frozen=True)
class PoleColumn:
    """A column of stable poles: median natural frequency (Hz) and damping ratio of its
    members, and the number of model orders that have a stable pole in it."""

    frequency_hz: float
    damping_ratio: float
    stable_orders: int

    @property
    def pole(self) -> complex:
        """``-zeta omega + j omega sqrt(1 - zeta^2)`` (rad/s)."""
        omega = 2 * math.pi * self.frequency_hz
        return complex(-self.damping_ratio * omega,
                       omega * math.sqrt(1 - self.damping_ratio ** 2))


@dataclass(frozen=True)
class IdentifiedMode:
    """One mode found in the FRFs.

    Attributes
    ----------
    natural_frequency_hz : float
        Undamped natural frequency of the pole (Hz).
    damping_ratio : float
        Viscous damping ratio of the pole (dimensionless).
    stable_orders : int
        Model orders with a stable pole in the mode's column (of ``StabilisationDiagram.orders``).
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
        The mode's peak in each response's accelerance (``|mode term|`` at its natural
        frequency) over the largest peak of any identified mode in that response: a channel
        that barely sees the mode has a small one.
    reason : str
        Why it is not resolved ("" when it is).
    number : int or None
        The model mode (1-3) it was looked for as, when a model's frequencies were given.
    """

    natural_frequency_hz: float
    damping_ratio: float
    stable_orders: int
    resolved: bool
    coherence: dict
    constants: dict
    dominance: dict
    visibility: dict = field(default_factory=dict)
    reason: str = ""
    number: Optional[int] = None


@dataclass(frozen=True, eq=False)
class ModalFit:
    """Outcome of :func:`identify_modes`.

    Attributes
    ----------
    modes : tuple of IdentifiedMode
        The modes found, ascending in frequency.
    missing : tuple of str
        One line per model mode that was looked for and not found (its window named).
    fitted_frequency_hz : ndarray
        The lines of the analysis band (Hz).
    fitted : dict
        Response name -> the LSFD synthesis of the FRF (modes and residuals) at those lines.
    stabilisation : StabilisationDiagram
    """

    modes: tuple
    missing: tuple
    fitted_frequency_hz: np.ndarray
    fitted: dict
    stabilisation: StabilisationDiagram


def _quiet(source, call, *args, **kwargs):
    """Run a sdypy-EMA call without its progress bars and numerical warnings; its failures
    (bare ``Exception`` among them) become one :class:`MeasurementError` line."""
    try:
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()), \
                contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            return call(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - sdypy-EMA raises bare Exception
        text = str(exc).strip().splitlines()
        raise MeasurementError(f"{source}: modal fit failed: "
                               f"{text[0] if text else type(exc).__name__}") from None


def stabilisation(poles_by_order: Sequence[np.ndarray], band: tuple) -> StabilisationDiagram:
    """Classify the physical poles (positive imaginary part, natural frequency in ``band``,
    damping ratio in (0, :data:`MAX_DAMPING`)) of each order against the previous order."""
    rows, previous = [], None
    for poles in poles_by_order:
        poles = np.asarray(poles, dtype=complex)
        with np.errstate(invalid="ignore", divide="ignore"):
            fn = np.abs(poles) / (2 * math.pi)
            zeta = -poles.real / np.abs(poles)
        keep = (poles.imag > 0) & (fn >= band[0]) & (fn <= band[1]) & (zeta > 0) \
            & (zeta < MAX_DAMPING)
        fn, zeta = fn[keep], zeta[keep]
        status = np.full(fn.size, NEW)
        if previous is not None and previous[0].size:
            for i in range(fn.size):
                j = int(np.argmin(np.abs(previous[0] - fn[i])))
                if abs(fn[i] - previous[0][j]) <= STABLE_FREQUENCY * previous[0][j]:
                    status[i] = STABLE if abs(zeta[i] - previous[1][j]) \
                        <= STABLE_DAMPING * previous[1][j] else STABLE_IN_FREQUENCY
        rows.append((np.full(fn.size, poles.size), fn, zeta, status))
        previous = (fn, zeta)
    order, fn, zeta, status = (np.concatenate([r[k] for r in rows]) for k in range(4))
    return StabilisationDiagram(order.astype(int), fn, zeta, status.astype(int),
                                len(poles_by_order))


def stable_columns(diagram: StabilisationDiagram) -> list:
    """The columns of stable poles that hold at least :data:`MIN_STABLE_SHARE` of the orders,
    ascending in frequency (see the module docstring)."""
    stable = diagram.status == STABLE
    fn, zeta, order = (diagram.frequency_hz[stable], diagram.damping_ratio[stable],
                       diagram.order[stable])
    sort = np.argsort(fn)
    fn, zeta, order = fn[sort], zeta[sort], order[sort]
    needed = max(3, math.ceil(MIN_STABLE_SHARE * diagram.orders))
    columns, start = [], 0
    for i in range(1, fn.size + 1):
        if i == fn.size or fn[i] - fn[i - 1] > STABLE_FREQUENCY * fn[i - 1]:
            count = np.unique(order[start:i]).size
            if count >= needed:
                columns.append(PoleColumn(float(np.median(fn[start:i])),
                                          float(np.median(zeta[start:i])), int(count)))
            start = i
    return columns


def search_windows(nominal_hz: Sequence[float], band: tuple) -> list:
    """``(low, high)`` (Hz) of each model mode: :data:`SEARCH_WINDOW` either side of its
    frequency, cut at the geometric mean with the neighbouring modes and at the band."""
    nominal = [float(f) for f in nominal_hz]
    windows = []
    for j, f in enumerate(nominal):
        low, high = f / (1 + SEARCH_WINDOW), f * (1 + SEARCH_WINDOW)
        if j > 0:
            low = max(low, math.sqrt(f * nominal[j - 1]))
        if j + 1 < len(nominal):
            high = min(high, math.sqrt(f * nominal[j + 1]))
        windows.append((max(low, band[0]), min(high, band[1])))
    return windows


def select_columns(columns: Sequence[PoleColumn], band: tuple,
                   nominal_hz: Optional[Sequence[float]] = None) -> tuple:
    """``(selected, missing)``: the columns taken as modes, as ``(number or None, column)``
    ascending in frequency, and one line per model mode not found (module docstring)."""
    if nominal_hz is None:
        best = sorted(columns, key=lambda c: -c.stable_orders)[:MAX_MODES]
        return [(None, c) for c in sorted(best, key=lambda c: c.frequency_hz)], ()
    selected, missing = [], []
    for j, (f, (low, high)) in enumerate(zip(nominal_hz, search_windows(nominal_hz, band))):
        if high <= low:
            continue  # the mode's window lies outside the analysis band
        inside = [c for c in columns if low <= c.frequency_hz <= high]
        if not inside:
            missing.append(f"mode {j + 1} (model {f:.4g} Hz): no stable pole between "
                           f"{low:.4g} and {high:.4g} Hz")
            continue
        selected.append((j + 1, min(inside, key=lambda c: abs(math.log(c.frequency_hz / f)))))
    return selected, tuple(missing)


#: Fewest frequency lines the analysis band must span.
MIN_BAND_LINES = 10


def _check_band(frequency_hz, band, source, given=True):
    """The band must lie within the lines and span :data:`MIN_BAND_LINES`; the message names
    ``--band`` only when the user gave it (else the record is too short for the default)."""
    low, high = band
    df = float(frequency_hz[1] - frequency_hz[0])
    if frequency_hz[0] <= low < high <= frequency_hz[-1] and high - low >= MIN_BAND_LINES * df:
        return
    if not given:
        raise MeasurementError(
            f"{source}: record too short: its lines are {df:.4g} Hz apart (the inverse of "
            f"the Welch segment) and the analysis band {low:g}-{high:g} Hz spans fewer than "
            f"{MIN_BAND_LINES} of them: record longer")
    raise MeasurementError(
        f"--band={low:g},{high:g}: must lie within the measured lines "
        f"{frequency_hz[0]:g}-{frequency_hz[-1]:g} Hz and span at least {MIN_BAND_LINES} of "
        f"them ({df:.4g} Hz apart)")


def _lscf(frequency_hz, frfs, names, band, source):
    """sdypy-EMA's model of the FRFs with its LSCF poles of every order."""
    try:
        from sdypy import EMA
    except ImportError:
        raise MeasurementError("sdypy-EMA: modal identification needs sdypy-EMA "
                               "(pip install 'feeder_model[measurement]')") from None
    low, high = band
    df = float(frequency_hz[1] - frequency_hz[0])
    keep = frequency_hz <= high + 2 * df
    matrix = np.array([frfs[n][keep] for n in names])
    model = _quiet(source, EMA.Model, lscf_weighting(frequency_hz[keep], matrix, band),
                   frequency_hz[keep], lower=low, upper=high,
                   pol_order_high=POLYNOMIAL_ORDER, frf_form="accelerance")
    kept = model.frf.shape[1]  # sdypy-EMA drops the lines above the band
    _quiet(source, model.get_poles, method="lscf", show_progress=False)
    # LSFD fits the measured accelerances (sdypy-EMA pads lines below the first with zeros)
    padding = model.frf.shape[1] - kept
    model.frf = np.hstack([np.zeros((matrix.shape[0], padding), dtype=complex),
                           matrix[:, :kept]])
    return model


def lscf_weighting(frequency_hz: np.ndarray, accelerance: np.ndarray, band: tuple
                   ) -> np.ndarray:
    """The FRFs as LSCF fits them: receptances ``-H / omega^2`` (0 at 0 Hz), each channel
    (row) scaled to its largest magnitude in ``band``.

    LSCF's least squares weighs every line by its magnitude. In accelerance the high modes
    dominate: on the BFV hit vertically, with tangential sensors, mode 3's peak stands 50 x
    above mode 1's and mode 1's damping came out 10-17 % low; a channel of large response
    outweighs the others. In receptance, each channel scaled to 1, mode 1 came within 4.5 %
    and no mode of the other records moved by more than 0.14 % in frequency. The poles do
    not depend on the form; the modal constants are fitted to the accelerances (LSFD)."""
    omega2 = (2 * math.pi * np.asarray(frequency_hz, dtype=float)) ** 2
    receptance = np.where(omega2 > 0, -accelerance / np.where(omega2 > 0, omega2, 1.0), 0.0)
    inside = (frequency_hz >= band[0]) & (frequency_hz <= band[1])
    scale = np.max(np.abs(receptance[:, inside]), axis=1, keepdims=True)
    return receptance / np.where(scale > 0, scale, 1.0)


def _lsfd(model, columns, source):
    """LSFD modal constants and synthesis with the columns' poles (added to the model as an
    order of its own, the way sdypy-EMA's ``get_constants`` looks poles up)."""
    model.all_poles = list(model.all_poles) + [np.array([c.pole for c in columns])]
    model.pole_ind = np.array([[len(model.all_poles) - 1, r] for r in range(len(columns))])
    return _quiet(source, model.get_constants, whose_poles="own")


def _mode(column, number, constants, names, frequency_hz, frfs, coherence, df):
    """The :class:`IdentifiedMode` of one column: resolution, coherence, dominance."""
    fn, zeta, pole = column.frequency_hz, column.damping_ratio, column.pole
    coh = {n: None if coherence.get(n) is None
           else float(np.interp(fn, frequency_hz, coherence[n])) for n in names}
    known = [c for c in coh.values() if c is not None]
    bandwidth = 2.0 * zeta * fn
    if bandwidth < MIN_LINES_PER_BANDWIDTH * df:
        reason = (f"half-power band {bandwidth:.3g} Hz spans fewer than "
                  f"{MIN_LINES_PER_BANDWIDTH:g} lines of {df:.3g} Hz: record too short")
    elif known and max(known) < MIN_COHERENCE:
        reason = f"coherence {max(known):.2f} below {MIN_COHERENCE:g}"
    else:
        reason = ""
    jw = 2j * math.pi * fn
    dominance, peaks = {}, {}
    for i, n in enumerate(names):
        a = complex(constants[i])
        term = jw ** 2 * (a / (jw - pole) + a.conjugate() / (jw - pole.conjugate()))
        measured = complex(np.interp(fn, frequency_hz, frfs[n].real)
                           + 1j * np.interp(fn, frequency_hz, frfs[n].imag))
        dominance[n] = abs(term) / max(abs(measured), 1e-300)
        peaks[n] = abs(term)
    return IdentifiedMode(fn, zeta, column.stable_orders, not reason, coh,
                          {n: complex(constants[i]) for i, n in enumerate(names)},
                          dominance, peaks, reason, number)


def identify_modes(frequency_hz: np.ndarray, frfs: dict, coherence: dict, band: tuple,
                   source: str = "record",
                   nominal_frequencies_hz: Optional[Sequence[float]] = None,
                   band_given: bool = True, select=None) -> ModalFit:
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
    source : str
        The record's name, for messages.
    nominal_frequencies_hz : sequence of float, optional
        A model's natural frequencies (Hz), ascending: each mode is looked for near its own.
    band_given : bool
        Whether the user chose ``band`` (``--band``), for the message of a band the lines do
        not resolve.
    select : callable, optional
        ``select(columns, band, nominal) -> (selected, missing)`` in place of
        :func:`select_columns` (the bowl modes' numbering,
        :func:`feeder_model.measurement.bowl_modes.select_scaled`).

    Returns
    -------
    ModalFit

    Raises
    ------
    MeasurementError
        For a band outside the lines, a fit that fails or no stable pole in the band.
    """
    _check_band(frequency_hz, band, source, band_given)
    names = list(frfs)
    model = _lscf(frequency_hz, frfs, names, band, source)
    diagram = stabilisation(model.all_poles, band)
    selected, missing = (select or select_columns)(stable_columns(diagram), band,
                                                   nominal_frequencies_hz)
    if not selected:
        detail = f" ({'; '.join(missing)})" if missing else ""
        raise MeasurementError(f"{source}: no stable pole between {band[0]:g} and "
                               f"{band[1]:g} Hz{detail}")
    synthesis, constants = _lsfd(model, [c for _, c in selected], source)
    df = float(frequency_hz[1] - frequency_hz[0])
    modes = [_mode(column, number, constants[:, r], names, frequency_hz, frfs, coherence, df)
             for r, (number, column) in enumerate(selected)]
    largest = {n: max(m.visibility[n] for m in modes) for n in names}
    modes = [replace(m, visibility={n: m.visibility[n] / max(largest[n], 1e-300)
                                    for n in names}) for m in modes]
    lines = np.asarray(model.freq)
    inside = (lines >= band[0]) & (lines <= band[1])
    fitted = {n: np.asarray(synthesis[i])[inside] for i, n in enumerate(names)}
    return ModalFit(tuple(modes), missing, lines[inside], fitted, diagram)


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
