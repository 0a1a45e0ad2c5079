"""Operating-point checks shared by the node's diagnostics and the tools (pure Python)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence


@dataclass(frozen=True)
class ResonanceMargin:
    """Where a drive frequency sits relative to the nearest natural frequency.

    Attributes
    ----------
    mode : int
        1-based index of the nearest mode.
    natural_frequency_hz : float
        Its natural frequency (Hz).
    relative_distance : float
        ``(f - f_n) / f_n``: negative below resonance (dimensionless).
    """

    mode: int
    natural_frequency_hz: float
    relative_distance: float

    def within(self, band: float) -> bool:
        """True if ``|f - f_n| / f_n <= band`` (a band of 0 never matches)."""
        return band > 0.0 and abs(self.relative_distance) <= band


def resonance_margin(natural_frequencies_hz: Sequence[float], frequency_hz: float) -> ResonanceMargin:
    """The nearest natural frequency to ``frequency_hz`` in relative terms."""
    best = min(range(len(natural_frequencies_hz)),
               key=lambda j: abs(frequency_hz / natural_frequencies_hz[j] - 1.0))
    fn = natural_frequencies_hz[best]
    return ResonanceMargin(best + 1, fn, frequency_hz / fn - 1.0)


def validity_note(rigid_body_limit_hz: float, frequency_hz: float,
                  flexible: bool = False) -> Optional[str]:
    """The warning for a drive above the model's validity limit, or None.

    The paper's modal tests (Fig. 4) show the bowl's own flexible modes above ~100 Hz; the
    rigid model has none, so its predictions there are not to be trusted. With a flexible bowl
    (``flexible``) the limit is the reduced bowl's own (its highest kept clamped mode over
    ``REDUCTION_MARGIN``, :func:`feeder_model.core.coupling.validity_limit`).
    """
    if frequency_hz <= rigid_body_limit_hz:
        return None
    if flexible:
        return (f"{frequency_hz:g} Hz is above the reduced flexible bowl's validity limit "
                f"{rigid_body_limit_hz:g} Hz (its highest kept mode / 4; raise "
                "bowl_mode_count): the prediction is not trusted")
    return (f"{frequency_hz:g} Hz is above the rigid-body validity limit {rigid_body_limit_hz:g} "
            "Hz (rigid_body_limit_hz): the bowl's own modes are not modelled, the prediction "
            "is not trusted")
