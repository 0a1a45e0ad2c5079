"""Identification of a feeder from lab data: FRFs, modes, mode-shape ratios, measured-data file.

:func:`identify` takes a :class:`~feeder_model.measurement.records.TimeRecord` (an impact
series or a drive sweep: H1 FRFs with coherence, :mod:`feeder_model.measurement.frf_estimation`) or a
:class:`~feeder_model.measurement.records.FrfRecord` (FRFs measured elsewhere), finds the modes
(:mod:`feeder_model.measurement.modal_fit`) and numbers them 1-3, and returns an :class:`Identification`, whose
:meth:`~Identification.measured_document` is the file ``feeder-model calibrate`` reads.

Responses are named by the acceleration keys of ``predict``
(:data:`RESPONSE_QUANTITIES`); the mode-shape ratios follow from the modal constants:
``zp/zb`` = bowl_vertical / base_vertical, and, given the sensor radii (the tangential
accelerations are the radius times the angular ones), ``theta_b/zb``, ``theta_p/zb`` and
``theta_p/theta_b``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

import numpy as np

from feeder_model.files.measured_data import RATIO_UNITS, measured_document
from feeder_model.measurement.bowl_modes import BowlIdentification, identify_bowl
from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.frf_estimation import estimate_h1
from feeder_model.measurement.modal_fit import (MAX_MODES, StabilisationDiagram, identify_modes,
                                            mode_ratio)
from feeder_model.measurement.records import FrfRecord, TimeRecord

#: The response quantities identify accepts (acceleration keys of ``predict``; the rim's are
#: a flexible bowl's, on the top of its wall: they see the bowl modes the support does not).
RESPONSE_QUANTITIES = ("base_vertical", "bowl_vertical", "base_tangential", "bowl_tangential",
                       "rim_vertical", "rim_tangential", "rim_radial")
#: Widest default analysis band (Hz); see :func:`identify`.
DEFAULT_BAND_HZ = (2.0, 100.0)


@dataclass(frozen=True, eq=False)
class Identification:
    """Outcome of :func:`identify`.

    Attributes
    ----------
    source, excitation : str
        The data file and the excitation channel.
    responses : dict
        Quantity -> channel.
    band_hz : tuple of float
        The analysis band (Hz).
    frequency_hz : ndarray
        FRF lines (Hz).
    frfs, coherence : dict
        By quantity: H1 (or the file's FRFs) and their coherence.
    segment_s, averages : float or None, int or None
        Welch segment and number of averages (None for FRFs read from a file).
    modes : tuple of IdentifiedMode
        Every mode found, ascending.
    mode_numbers : tuple of int
        Number (1-3) of each entry of ``modes``.
    natural_frequencies_hz, damping_ratios : tuple of float or None
        Modes 1-3, None where the record does not resolve the mode.
    mode_ratios : tuple of dict
        Entries ``{"mode", "ratio", "value"}`` of the measured-data format.
    fitted_frequency_hz : ndarray
        Lines of the fitted FRFs (Hz).
    fitted : dict
        By quantity: the FRF synthesized from the identified modes and residuals (LSFD).
    missing : tuple of str
        One line per model mode looked for (``--config``) and not found.
    stabilisation : StabilisationDiagram
        The LSCF poles of every model order and their stability.
    bowl : BowlIdentification or None
        The flexible bowl's modes, when they were looked for (a model's bowl modes or a
        bowl band given): :mod:`feeder_model.measurement.bowl_modes`.
    """

    source: str
    excitation: str
    responses: dict
    band_hz: tuple
    frequency_hz: np.ndarray
    frfs: dict
    coherence: dict
    segment_s: Optional[float]
    averages: Optional[int]
    modes: tuple
    mode_numbers: tuple
    natural_frequencies_hz: tuple
    damping_ratios: tuple
    mode_ratios: tuple
    fitted_frequency_hz: np.ndarray
    fitted: dict
    missing: tuple = ()
    stabilisation: Optional[StabilisationDiagram] = None
    bowl: Optional[BowlIdentification] = None

    @property
    def bowl_modes_hz(self) -> list:
        """The resolved bowl modes by the model's bowl-mode number (Hz, None where not found;
        empty when none were found or looked for)."""
        return [] if self.bowl is None else self.bowl.frequencies_hz

    def coherence_at_modes(self) -> list:
        """Per mode 1-3: ``{quantity: coherence}`` at its natural frequency, None if unresolved."""
        out = [None] * MAX_MODES
        for number, mode in zip(self.mode_numbers, self.modes):
            if mode.resolved:
                out[number - 1] = dict(mode.coherence)
        return out

    def measured_document(self) -> dict:
        """The measured-data mapping (``feeder-model calibrate``'s file)."""
        return measured_document(self.natural_frequencies_hz, mode_ratios=self.mode_ratios,
                                 bowl_modes_hz=self.bowl_modes_hz)

    def to_dict(self) -> dict:
        """JSON-ready summary (SI units)."""
        modes = []
        for number, mode in zip(self.mode_numbers, self.modes):
            modes.append({"mode": number, "natural_frequency_hz": mode.natural_frequency_hz,
                          "damping_ratio": mode.damping_ratio,
                          "stable_orders": mode.stable_orders,
                          "resolved": mode.resolved, "reason": mode.reason,
                          "coherence": mode.coherence})
        return {
            "source": self.source, "excitation": self.excitation,
            "responses": dict(self.responses),
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
            "damping_ratios": list(self.damping_ratios),
            "mode_ratios": [dict(r, unit=RATIO_UNITS[r["ratio"]]) for r in self.mode_ratios],
            "coherence_at_modes": self.coherence_at_modes(),
            "band_hz": list(self.band_hz),
            "resolution_hz": float(self.frequency_hz[1] - self.frequency_hz[0]),
            "segment_s": self.segment_s, "averages": self.averages,
            "modes": modes, "missing": list(self.missing),
            "model_orders": None if self.stabilisation is None else self.stabilisation.orders,
            "bowl_modes_hz": self.bowl_modes_hz,
            "bowl": None if self.bowl is None else self.bowl.to_dict(),
        }


def _number_modes(modes):
    """Mode numbers 1-3: the model mode each was looked for as (``--config``), else ascending."""
    if all(m.number is not None for m in modes):
        return tuple(m.number for m in modes)
    return tuple(range(1, len(modes) + 1))


def _ratios(modes, numbers, available, base_radius, bowl_radius):
    """Real mode-shape ratios the channels and sensor radii allow, for resolved modes."""
    definitions = [("zp/zb", "bowl_vertical", "base_vertical", 1.0)]
    if base_radius:
        definitions.append(("theta_b/zb", "base_tangential", "base_vertical", 1.0 / base_radius))
    if bowl_radius:
        definitions.append(("theta_p/zb", "bowl_tangential", "base_vertical", 1.0 / bowl_radius))
    if base_radius and bowl_radius:
        definitions.append(("theta_p/theta_b", "bowl_tangential", "base_tangential",
                            base_radius / bowl_radius))
    out = []
    for number, mode in sorted(zip(numbers, modes), key=lambda item: item[0]):
        if not mode.resolved:
            continue
        for ratio, numerator, denominator, scale in definitions:
            if numerator in available and denominator in available:
                value = mode_ratio(mode, numerator, denominator, scale)
                if value is not None:
                    out.append({"mode": number, "ratio": ratio, "value": value})
    return tuple(out)


def _check_inputs(responses, base_sensor_radius, bowl_sensor_radius) -> None:
    """One line for no response, an unknown quantity or a bad sensor radius."""
    if not responses:
        raise MeasurementError("--response: give at least one QUANTITY=CHANNEL")
    for quantity in responses:
        if quantity not in RESPONSE_QUANTITIES:
            raise MeasurementError(f"--response {quantity}=...: unknown quantity {quantity!r} "
                                   f"(expected one of {', '.join(RESPONSE_QUANTITIES)})")
    for name, radius in (("--base-sensor-radius", base_sensor_radius),
                         ("--bowl-sensor-radius", bowl_sensor_radius)):
        if radius is not None and not (np.isfinite(radius) and radius > 0):
            raise MeasurementError(f"{name}={radius!r}: must be a positive radius (m)")


def _frfs(record, excitation, responses, segment_s) -> tuple:
    """``(lines, frfs, coherence, segment, averages, excited band)`` of a record: the file's
    FRFs, or H1 estimates of a time record (excited band at most 0.4 x its sample rate)."""
    if isinstance(record, FrfRecord):
        if str(excitation) != record.reference:
            raise MeasurementError(f"{record.source}: --excitation {excitation!r}: the FRFs "
                                   f"are referred to node {record.reference!r}")
        frequency = np.asarray(record.frequency_hz, dtype=float)
        frfs = {q: record.frf(c) for q, c in responses.items()}
        coherence = {q: record.coherence[c] for q, c in responses.items()
                     if c in record.coherence}
        segment, averages = None, None
        excited = (float(frequency[0]), float(frequency[-1]))
    elif isinstance(record, TimeRecord):
        force = record.channel(excitation, "excitation", "force")
        signals = {q: record.channel(c, "response", "acceleration")
                   for q, c in responses.items()}
        estimate = estimate_h1(force, signals, record.sample_rate_hz, segment_s, record.source)
        frequency, frfs, coherence = estimate.frequency_hz, estimate.frfs, estimate.coherence
        segment, averages = estimate.segment_s, estimate.averages
        low, high = estimate.excited_band()
        excited = (low, min(high, 0.4 * record.sample_rate_hz))
    else:
        raise TypeError(f"identify: expected a TimeRecord or FrfRecord, got {record!r}")
    return frequency, frfs, coherence, segment, averages, excited


def identify(record, excitation: str, responses: Mapping[str, str],
             band_hz: Optional[Sequence[float]] = None, segment_s: Optional[float] = None,
             nominal_frequencies_hz: Optional[Sequence[float]] = None,
             base_sensor_radius: Optional[float] = None,
             bowl_sensor_radius: Optional[float] = None,
             bowl_frequencies_hz: Optional[Sequence[float]] = None,
             bowl_band_hz: Optional[Sequence[float]] = None) -> Identification:
    """Identify the modes of a feeder from one excitation and its responses.

    Parameters
    ----------
    record : TimeRecord or FrfRecord
    excitation : str
        The force channel (N) of a time record; for an FRF record its reference.
    responses : mapping
        Quantity (one of :data:`RESPONSE_QUANTITIES`) -> channel.
    band_hz : (float, float), optional
        Analysis band (Hz); default the part of :data:`DEFAULT_BAND_HZ` that the excitation
        excites (within 20 dB of its spectral peak, e.g. a sweep's range) below 0.4 x the
        sample rate; for FRFs from a file, the part within the measured lines.
    segment_s : float, optional
        Welch segment (s) of a time record; default
        :func:`~feeder_model.measurement.frf_estimation.default_segment_s`.
    nominal_frequencies_hz : sequence of float, optional
        A model's natural frequencies (Hz): each model mode is looked for in a window around
        its own (:func:`~feeder_model.measurement.modal_fit.select_columns`) and the mode found
        takes its number (default: the most persistent stable poles, numbered ascending
        from mode 1).
    base_sensor_radius, bowl_sensor_radius : float, optional
        Radii of the tangential sensors (m), for the ratios with rotations.
    bowl_frequencies_hz : sequence of float, optional
        A flexible bowl's modes (Hz, ascending: the model's ``bowl_modes``): the bowl's band
        is searched too and the modes found are numbered by these
        (:func:`~feeder_model.measurement.bowl_modes.identify_bowl`).
    bowl_band_hz : (float, float), optional
        The bowl's band (Hz); default
        :func:`~feeder_model.measurement.bowl_modes.bowl_band`. Given without
        ``bowl_frequencies_hz``, every stable mode in it is a bowl mode, numbered ascending.

    Raises
    ------
    MeasurementError
        For an unknown quantity or channel, a record too short for the segment, or a record
        that resolves no mode.
    """
    _check_inputs(responses, base_sensor_radius, bowl_sensor_radius)
    frequency, frfs, coherence, segment, averages, excited = _frfs(record, excitation,
                                                                   responses, segment_s)
    if band_hz is None:
        band = (max(DEFAULT_BAND_HZ[0], excited[0]), min(DEFAULT_BAND_HZ[1], excited[1]))
    else:
        band = (float(band_hz[0]), float(band_hz[1]))
    fit = identify_modes(frequency, frfs, coherence, band, record.source,
                         nominal_frequencies_hz, band_given=band_hz is not None)
    modes = fit.modes
    if not any(m.resolved for m in modes):
        reasons = "; ".join(f"{m.natural_frequency_hz:.4g} Hz: {m.reason}" for m in modes)
        raise MeasurementError(f"{record.source}: the record resolves no mode ({reasons})")
    numbers = _number_modes(modes)
    frequencies, damping = [None] * MAX_MODES, [None] * MAX_MODES
    for number, mode in zip(numbers, modes):
        if mode.resolved:
            frequencies[number - 1] = mode.natural_frequency_hz
            damping[number - 1] = mode.damping_ratio
    ratios = _ratios(modes, numbers, set(responses), base_sensor_radius, bowl_sensor_radius)
    bowl = None
    if bowl_frequencies_hz is not None or bowl_band_hz is not None:
        bowl = identify_bowl(frequency, frfs, coherence, excited, record.source,
                             bowl_frequencies_hz, bowl_band_hz)
    return Identification(
        source=record.source, excitation=str(excitation), responses=dict(responses),
        band_hz=band, frequency_hz=frequency, frfs=frfs, coherence=coherence,
        segment_s=segment, averages=averages, modes=tuple(modes), mode_numbers=numbers,
        natural_frequencies_hz=tuple(frequencies), damping_ratios=tuple(damping),
        mode_ratios=ratios, fitted_frequency_hz=fit.fitted_frequency_hz, fitted=fit.fitted,
        missing=fit.missing, stabilisation=fit.stabilisation, bowl=bowl)

