"""The impact-test helper of the paper's section 3.3: mount stiffness from a known mass.

A specimen of known mass ``m`` sits on one mount fixed to the floor; in the vertical (or
horizontal) direction the pair is a single-degree-of-freedom system, so the natural frequency
``f_n`` read off the measured FRF gives the stiffness ``k = m (2 pi f_n)^2``. The paper repeats
the test with another mass and averages the results (Table 2).

The tests file (YAML) for ``feeder-model impact-stiffness --file``::

    direction: vertical          # optional: vertical or horizontal (names the parameter)
    tests:
      - {mass: 10.0, frequency_hz: 21.4}     # kg, Hz
      - {mass: 20.0, frequency_hz: 15.1}
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

from feeder_model.core.errors import FeederConfigError
from feeder_model.files.config_files import read_yaml

DIRECTIONS = {"vertical": "mount_stiffness_vertical", "horizontal": "mount_stiffness_horizontal"}
#: Relative spread of the repeated tests above which the result carries a warning.
SPREAD_WARNING = 0.10


def single_dof_stiffness(mass_kg: float, frequency_hz: float) -> float:
    """``k = m (2 pi f_n)^2`` (N/m): a mass ``m`` (kg) whose natural frequency is ``f_n`` (Hz)."""
    return mass_kg * (2.0 * math.pi * frequency_hz) ** 2


@dataclass(frozen=True)
class ImpactTest:
    """One impact test: specimen mass (kg), measured natural frequency (Hz), stiffness (N/m)."""

    mass_kg: float
    frequency_hz: float

    @property
    def stiffness(self) -> float:
        """``m (2 pi f_n)^2`` (N/m)."""
        return single_dof_stiffness(self.mass_kg, self.frequency_hz)

    def to_dict(self) -> dict:
        return {"mass_kg": self.mass_kg, "frequency_hz": self.frequency_hz,
                "stiffness_n_per_m": self.stiffness}


@dataclass(frozen=True)
class ImpactStiffness:
    """The averaged stiffness of repeated impact tests.

    Attributes
    ----------
    tests : tuple of ImpactTest
    direction : str or None
        ``vertical`` or ``horizontal``.
    """

    tests: tuple
    direction: Optional[str] = None

    @property
    def stiffness(self) -> float:
        """Mean stiffness over the tests (N/m), as the paper averages them."""
        return sum(t.stiffness for t in self.tests) / len(self.tests)

    @property
    def std(self) -> float:
        """Sample standard deviation of the stiffnesses (N/m); 0 for a single test."""
        n = len(self.tests)
        if n < 2:
            return 0.0
        mean = self.stiffness
        return math.sqrt(sum((t.stiffness - mean) ** 2 for t in self.tests) / (n - 1))

    @property
    def spread(self) -> float:
        """``(max - min) / mean`` of the stiffnesses (fraction)."""
        values = [t.stiffness for t in self.tests]
        return (max(values) - min(values)) / self.stiffness

    @property
    def parameter(self) -> Optional[str]:
        """The feeder parameter this stiffness is (one mount's), if the direction is known."""
        return DIRECTIONS.get(self.direction) if self.direction else None

    @property
    def warning(self) -> Optional[str]:
        """A note when the repeated tests disagree by more than :data:`SPREAD_WARNING`."""
        if len(self.tests) > 1 and self.spread > SPREAD_WARNING:
            return (f"the tests disagree by {100 * self.spread:.0f} % (max - min over mean): "
                    "the mount may be nonlinear (stiffness depending on the preload) or the "
                    "fixture adds mass or compliance")
        return None

    def to_dict(self) -> dict:
        return {"tests": [t.to_dict() for t in self.tests],
                "stiffness_n_per_m": self.stiffness, "std_n_per_m": self.std,
                "spread": self.spread, "direction": self.direction,
                "parameter": self.parameter, "warning": self.warning}


def _positive(name, value, source):
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise FeederConfigError(f"{source}{name}={value!r}: must be a finite positive number")
    return float(value)


def impact_stiffness(masses_kg: Sequence[float], frequencies_hz: Sequence[float],
                     direction: Optional[str] = None, source: str = "") -> ImpactStiffness:
    """Stiffness from repeated impact tests, ``k = m (2 pi f_n)^2`` averaged.

    Parameters
    ----------
    masses_kg : sequence of float
        Specimen masses (kg).
    frequencies_hz : sequence of float
        Measured natural frequencies (Hz), one per mass.
    direction : str, optional
        ``vertical`` or ``horizontal``: names the parameter in the result.
    source : str
        Prefix for error messages (a file name).

    Raises
    ------
    FeederConfigError
        For mismatched lengths, no tests, or a value that is not a finite positive number.
    """
    masses, freqs = list(masses_kg), list(frequencies_hz)
    if not masses or len(masses) != len(freqs):
        raise FeederConfigError(f"{source}impact tests: give one --mass and one --frequency per "
                                f"test (got {len(masses)} masses, {len(freqs)} frequencies)")
    if direction is not None and direction not in DIRECTIONS:
        raise FeederConfigError(f"{source}direction={direction!r}: must be vertical or horizontal")
    tests = tuple(ImpactTest(_positive(f"mass[{i}]", m, source),
                             _positive(f"frequency_hz[{i}]", f, source))
                  for i, (m, f) in enumerate(zip(masses, freqs)))
    return ImpactStiffness(tests, direction)


def read_impact_file(path) -> ImpactStiffness:
    """Read a tests file (format in the module docstring) and compute the stiffness.

    Raises
    ------
    FeederConfigError
        Naming the file and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise FeederConfigError(f"{path}: no such impact-tests file")
    document = read_yaml(path)
    source = f"{path}: "
    if not isinstance(document, dict) or "tests" not in document:
        raise FeederConfigError(f"{source}tests: missing (a list of {{mass, frequency_hz}})")
    extra = sorted(set(document) - {"tests", "direction"})
    if extra:
        raise FeederConfigError(f"{source}{extra[0]}: unknown key (allowed: direction, tests)")
    tests = document["tests"]
    if not isinstance(tests, list) or not tests:
        raise FeederConfigError(f"{source}tests: must be a non-empty list")
    masses, freqs = [], []
    for i, item in enumerate(tests):
        if not isinstance(item, dict) or set(item) != {"mass", "frequency_hz"}:
            raise FeederConfigError(f"{source}tests[{i}]: must be a mapping with exactly "
                                    "mass (kg) and frequency_hz (Hz)")
        masses.append(item["mass"])
        freqs.append(item["frequency_hz"])
    return impact_stiffness(masses, freqs, document.get("direction"), source)
