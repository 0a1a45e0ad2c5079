"""The flexible bowl's modes in lab data: the band above the rigid feeder's, and their numbers.

A feeder with a flexible bowl (``--config bfv_flexible``) has, beside its three feeder modes
below 100 Hz, bowl modes from about 100 Hz up (Table 1's modes 4-6: BFV 110, 125, 163 Hz).
:func:`identify_bowl` looks for them in a band of their own (:func:`bowl_band`: from 100 Hz,
or a fifth below the model's lowest bowl mode, to 500 Hz, never past what the excitation
excites or 0.4 x the sample rate), with the same LSCF, stabilisation and LSFD as the feeder's
modes (:func:`~feeder_model.measurement.modal_fit.identify_modes`), and numbers them by the
model's bowl modes (:func:`select_scaled`).

Numbering. The bowl modes lie close together (BFV 110, 125, 163 Hz: 13 % apart) and a model
whose plate and wall are 10 % too thin predicts all of them about 9 % low, so the window of
each model mode (the feeder's rule, cut at the geometric mean with its neighbours) would take
the neighbour's peak. What a wrong thickness or modulus does is scale the bowl's spectrum:
:func:`select_scaled` looks for the one factor ``s`` (within ``1 +- SEARCH_WINDOW``) that puts
the most model modes ``s f_j`` within :data:`MATCH_TOLERANCE` of a stable column, each column
taken once, and numbers the columns by the model modes they match. Without a model, every
column that counts is a bowl mode, numbered ascending.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.modal_fit import (SEARCH_WINDOW, StabilisationDiagram, _check_band,
                                            identify_modes)

#: Default band of the bowl modes (Hz): above the rigid feeder's band, up to 500 Hz.
DEFAULT_BOWL_BAND_HZ = (100.0, 500.0)
#: A model mode, scaled by the common factor, matches a column within this relative distance.
MATCH_TOLERANCE = 0.05


@dataclass(frozen=True, eq=False)
class BowlIdentification:
    """The bowl modes found by :func:`identify_bowl`.

    Attributes
    ----------
    band_hz : tuple of float or None
        The analysis band (Hz); None when the record does not reach the bowl's band.
    nominal_hz : tuple of float
        The model's bowl modes (Hz), ascending (empty without a model).
    modes : tuple of IdentifiedMode
        The modes found, ascending, each with its ``number`` (the model's bowl mode, 1 the
        lowest; without a model, ascending from 1).
    missing : tuple of str
        One line per model bowl mode inside the band and not found (or why the band was
        not searched).
    scale : float or None
        The common factor of measured over model frequencies (:func:`select_scaled`).
    stabilisation : StabilisationDiagram or None
    """

    band_hz: Optional[tuple]
    nominal_hz: tuple
    modes: tuple
    missing: tuple
    scale: Optional[float] = None
    stabilisation: Optional[StabilisationDiagram] = None

    @property
    def frequencies_hz(self) -> list:
        """Resolved bowl modes by number (Hz): entry j - 1 is bowl mode j, None where not
        found or not resolved; no trailing None."""
        found = {m.number: m.natural_frequency_hz for m in self.modes if m.resolved}
        if not found:
            return []
        return [found.get(j) for j in range(1, max(found) + 1)]

    def to_dict(self) -> dict:
        """JSON-ready summary (Hz)."""
        return {"band_hz": None if self.band_hz is None else list(self.band_hz),
                "model_hz": list(self.nominal_hz), "scale": self.scale,
                "modes": [{"mode": m.number, "natural_frequency_hz": m.natural_frequency_hz,
                           "damping_ratio": m.damping_ratio, "stable_orders": m.stable_orders,
                           "resolved": m.resolved, "reason": m.reason,
                           "coherence": m.coherence} for m in self.modes],
                "missing": list(self.missing)}


def bowl_band(nominal_hz: Sequence[float], excited_hz: tuple) -> tuple:
    """``(low, high)`` (Hz): from :data:`DEFAULT_BOWL_BAND_HZ`'s 100 Hz (or the lowest model
    bowl mode over ``1 + SEARCH_WINDOW``, if lower) to its 500 Hz or the excited top."""
    low = DEFAULT_BOWL_BAND_HZ[0]
    if len(nominal_hz):
        low = min(low, min(nominal_hz) / (1.0 + SEARCH_WINDOW))
    return (max(low, excited_hz[0]), min(DEFAULT_BOWL_BAND_HZ[1], excited_hz[1]))


def _assign(columns, nominal, scale):
    """Each model mode's nearest unused column to ``scale f_j`` within the tolerance:
    ``[(j, column, log deviation)]``."""
    used, pairs = set(), []
    for j, f in enumerate(nominal):
        best = None
        for i, c in enumerate(columns):
            deviation = math.log(c.frequency_hz / (scale * f))
            if i not in used and abs(deviation) <= MATCH_TOLERANCE and \
                    (best is None or abs(deviation) < abs(best[2])):
                best = (i, c, deviation)
        if best is not None:
            used.add(best[0])
            pairs.append((j, best[1], best[2]))
    return pairs


def select_scaled(columns: Sequence, band: tuple, nominal_hz: Optional[Sequence[float]] = None
                  ) -> tuple:
    """``(selected, missing, scale)``: the columns numbered by the model's bowl modes under a
    common frequency factor (module docstring), ascending; one line per model mode expected
    in the band (at the factor found) and not matched."""
    columns = sorted(columns, key=lambda c: c.frequency_hz)
    if not nominal_hz:
        return [(k + 1, c) for k, c in enumerate(columns)], (), None
    nominal = [float(f) for f in nominal_hz]
    limit = math.log(1.0 + SEARCH_WINDOW)
    candidates = {1.0}
    candidates.update(c.frequency_hz / f for c in columns for f in nominal
                      if abs(math.log(c.frequency_hz / f)) <= limit)
    best_score, best = None, (1.0, [])
    for scale in sorted(candidates):
        pairs = _assign(columns, nominal, scale)
        score = (len(pairs), -sum(d * d for _, _, d in pairs) - 1e-3 * math.log(scale) ** 2)
        if best_score is None or score > best_score:
            best_score, best = score, (scale, pairs)
    scale, pairs = best
    matched = {j for j, _, _ in pairs}
    missing = tuple(f"bowl mode {j + 1} (model {f:.4g} Hz, x {scale:.3f}: {scale * f:.4g} Hz): "
                    "no stable pole near it" for j, f in enumerate(nominal)
                    if j not in matched and band[0] <= scale * f <= band[1])
    selected = sorted(((j + 1, c) for j, c, _ in pairs), key=lambda item: item[1].frequency_hz)
    return selected, missing, (scale if pairs else None)


def identify_bowl(frequency_hz: np.ndarray, frfs: dict, coherence: dict, excited_hz: tuple,
                  source: str = "record", nominal_hz: Optional[Sequence[float]] = None,
                  band_hz: Optional[Sequence[float]] = None) -> BowlIdentification:
    """The bowl modes of FRFs of one excitation (module docstring).

    Parameters
    ----------
    frequency_hz : ndarray
        Uniformly spaced lines (Hz).
    frfs, coherence : dict
        Response name -> complex accelerance and its coherence, as for
        :func:`~feeder_model.measurement.modal_fit.identify_modes`.
    excited_hz : tuple of float
        The band the excitation excites (Hz), at most 0.4 x the sample rate.
    source : str
        The record's name, for messages.
    nominal_hz : sequence of float, optional
        The model's bowl modes (Hz), ascending.
    band_hz : (float, float), optional
        The bowl band (Hz; ``--bowl-band``); default :func:`bowl_band`.

    Raises
    ------
    MeasurementError
        For a given ``band_hz`` outside the measured lines.
    """
    nominal = tuple(float(f) for f in (nominal_hz or ()))
    band = bowl_band(nominal, excited_hz) if band_hz is None else \
        (float(band_hz[0]), float(band_hz[1]))
    try:
        _check_band(frequency_hz, band, source, given=band_hz is not None)
    except MeasurementError as exc:
        if band_hz is not None:
            raise MeasurementError(str(exc).replace("--band=", "--bowl-band=")) from None
        return BowlIdentification(None, nominal, (), (
            f"bowl modes: not searched: the record excites up to {excited_hz[1]:.4g} Hz "
            f"(0.4 x the sample rate at most), below the bowl band from {band[0]:.4g} Hz: "
            "sample faster or hit with a harder tip",))
    found = {}

    def select(columns, band_, nominal_):
        selected, missing, found["scale"] = select_scaled(columns, band_, nominal_)
        return selected, missing

    try:
        fit = identify_modes(frequency_hz, frfs, coherence, band, source, nominal or None,
                             band_given=band_hz is not None, select=select)
    except MeasurementError as exc:
        return BowlIdentification(band, nominal, (), (f"bowl modes: {exc}",))
    return BowlIdentification(band, nominal, fit.modes, fit.missing, found.get("scale"),
                              fit.stabilisation)
