"""The measured-data file of ``feeder-model calibrate``: format and reader.

A YAML mapping; every section is optional but at least one observation is required. SI units;
accelerations zero-to-peak unless given as ``value_pp``::

    # Natural frequencies of modes 1-3 in ascending order (Hz); null skips a mode.
    natural_frequencies_hz: [7.7, 15.3, 50.1]
    # Optional standard uncertainty of each (Hz): one number or a list; default 1 % of each.
    frequency_sigma_hz: 0.2

    # Optional mode-shape ratios (e.g. from an experimental modal analysis).
    mode_ratios:
      - mode: 3               # 1, 2 or 3
        ratio: zp/zb          # zp/zb, theta_b/zb, theta_p/zb or theta_p/theta_b
        value: -1.16          # (theta/z ratios in rad/m)
        sigma: 0.06           # optional; default 5 % of |value|

    # Optional operating accelerations.
    accelerations:
      - frequency_hz: 49.0
        quantity: bowl_vertical     # an acceleration key (bowl_tangential, base_vertical...)
        value: 21.0                 # zero-to-peak; or value_pp: 42.0 (peak-to-peak)
        unit: m/s^2                 # optional: m/s^2 (default), g, rad/s^2
        magnet_force: 325.0         # optional (N); default the parameter file's
        sigma: 2.0                  # optional, in the same unit; default 10 % of the value

    # Optional modes of a flexible bowl (Hz), numbered as the model's bowl modes ascending
    # (feeder-model bowl CONFIG lists them); null skips a mode. Written by identify --config
    # of a flexible feeder; read only by calibrate --bowl-modes (the bowl's fit).
    bowl_modes_hz: [120.6, 136.8, 179.3]

Each observation enters the least squares as ``(model - measured) / sigma``; each is given
once (two ``mode 3 zp/zb`` entries, or two accelerations of one quantity at one frequency and
force, are refused). Any problem is a
:class:`~feeder_model.core.errors.FeederConfigError` naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from feeder_model.core.constants import STANDARD_GRAVITY
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.outputs import ACCELERATION_KEYS, ACCELERATION_UNITS
from feeder_model.files.config_files import read_yaml
from feeder_model.files.measured_data import (ACCELERATION_ITEM_KEYS, BOWL_MODES_KEY,
                                              RATIO_ITEM_KEYS, RATIO_UNITS, RATIOS, TOP_KEYS)

DEFAULT_FREQUENCY_SIGMA = 0.01
DEFAULT_RATIO_SIGMA = 0.05
DEFAULT_ACCELERATION_SIGMA = 0.10


@dataclass(frozen=True)
class Observation:
    """One measured quantity.

    Attributes
    ----------
    kind : str
        ``"frequency"``, ``"ratio"`` or ``"acceleration"``.
    label : str
        For tables, e.g. ``natural_frequency_3``, ``mode3 zp/zb``.
    unit : str
    value : float
        Measured value (SI, zero-to-peak for accelerations).
    sigma : float
        Standard uncertainty (same unit), > 0.
    mode : int or None
        Mode number for frequencies and ratios.
    ratio : str or None
        One of :data:`~feeder_model.files.measured_data.RATIOS`.
    frequency_hz, magnet_force : float or None
        Operating point of an acceleration.
    quantity : str or None
        Acceleration key.
    """

    kind: str
    label: str
    unit: str
    value: float
    sigma: float
    mode: Optional[int] = None
    ratio: Optional[str] = None
    frequency_hz: Optional[float] = None
    magnet_force: Optional[float] = None
    quantity: Optional[str] = None

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if v is not None}


def _number(source, key, value, positive=True, nonzero=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise FeederConfigError(f"{source}: {key}={value!r}: must be a finite number")
    if positive and value <= 0:
        raise FeederConfigError(f"{source}: {key}={value!r}: must be positive")
    if nonzero and value == 0:
        raise FeederConfigError(f"{source}: {key}={value!r}: must be nonzero")
    return float(value)


def _mapping(source, key, item):
    if not isinstance(item, dict):
        raise FeederConfigError(f"{source}: {key}: each entry must be a mapping, "
                                f"got {type(item).__name__}")
    return item


def _unknown(source, key, item, allowed):
    extra = sorted(set(item) - set(allowed))
    if extra:
        raise FeederConfigError(f"{source}: {key}.{extra[0]}: unknown key "
                                f"(allowed: {', '.join(allowed)})")


def _once(source, seen, identity, key, what):
    """Refuse an observation given twice (two ``mode 3 zp/zb``): the fit would count it
    double, and two values of one quantity are a copy-and-paste slip, not two measurements."""
    if identity in seen:
        raise FeederConfigError(f"{source}: {key}: {what} is given twice (also "
                                f"{seen[identity]}): give each observation once")
    seen[identity] = key


def parse_measured(document, source: str = "measured data") -> tuple:
    """Validate a measured-data mapping and return its :class:`Observation` tuple.

    Raises
    ------
    FeederConfigError
        Naming ``source`` and the offending key.
    """
    if not isinstance(document, dict):
        raise FeederConfigError(f"{source}: expected a mapping with natural_frequencies_hz, "
                                f"mode_ratios and/or accelerations, got {type(document).__name__}")
    _unknown(source, "", document, TOP_KEYS)
    bowl = _bowl_modes(source, document)
    observations = _frequencies(source, document)
    seen = {}   # one identity per observation, over the ratios and the accelerations
    for i, item in enumerate(document.get("mode_ratios") or []):
        observations.append(_ratio(source, f"mode_ratios[{i}]", item, seen))
    units = dict(zip(ACCELERATION_KEYS, ACCELERATION_UNITS))
    for i, item in enumerate(document.get("accelerations") or []):
        observations.append(_acceleration(source, f"accelerations[{i}]", item, seen, units))
    if not observations:
        extra = (f" ({BOWL_MODES_KEY} is fitted by calibrate --bowl-modes, the bowl's fit)"
                 if bowl else "")
        raise FeederConfigError(f"{source}: no observations: give natural_frequencies_hz, "
                                f"mode_ratios or accelerations{extra}")
    return tuple(observations)


def _bowl_modes(source, document) -> tuple:
    """The ``bowl_modes_hz`` entry: positive frequencies or null, the given ones ascending."""
    if document.get(BOWL_MODES_KEY) is None:
        return ()
    modes = document[BOWL_MODES_KEY]
    if not isinstance(modes, list) or not modes:
        raise FeederConfigError(f"{source}: {BOWL_MODES_KEY}: must be a list of frequencies "
                                "(Hz) of the bowl modes 1, 2, ... (null skips a mode)")
    values = tuple(None if f is None else _number(source, f"{BOWL_MODES_KEY}[{j}]", f)
                   for j, f in enumerate(modes))
    given = [f for f in values if f is not None]
    if given != sorted(given):
        raise FeederConfigError(f"{source}: {BOWL_MODES_KEY}={modes!r}: must ascend in "
                                "frequency (the model's bowl modes are numbered so)")
    return values


def read_bowl_modes(path) -> tuple:
    """The bowl modes of a measured-data file (Hz, numbered; None skips one), for
    ``calibrate --bowl-modes``.

    Raises
    ------
    FeederConfigError
        For a missing or malformed file, or one without bowl modes, naming the key.
    """
    path = Path(path)
    if not path.is_file():
        raise FeederConfigError(f"{path}: no such measured-data file")
    document = read_yaml(path, nulls=True)
    if not isinstance(document, dict):
        raise FeederConfigError(f"{path}: expected a mapping with {BOWL_MODES_KEY}")
    _unknown(str(path), "", document, TOP_KEYS)
    modes = _bowl_modes(str(path), document)
    if not any(f is not None for f in modes):
        raise FeederConfigError(
            f"{path}: {BOWL_MODES_KEY}: not in the file, no bowl modes to fit (identify "
            "writes them with --config of a flexible feeder, e.g. bfv_flexible, on a record "
            "that reaches the bowl's band; or give them: --bowl-modes 110 125 163)")
    return modes


def _frequencies(source, document) -> list:
    """The natural-frequency observations (with their sigmas), modes in ascending order."""
    freqs = document.get("natural_frequencies_hz")
    if freqs is None:
        if "frequency_sigma_hz" in document:
            raise FeederConfigError(f"{source}: frequency_sigma_hz: given without "
                                    "natural_frequencies_hz")
        return []
    if not isinstance(freqs, list) or not 1 <= len(freqs) <= 3:
        raise FeederConfigError(f"{source}: natural_frequencies_hz: must be a list of 1-3 "
                                "frequencies (Hz) of modes 1, 2, 3 (null skips a mode)")
    sigmas = document.get("frequency_sigma_hz")
    if sigmas is not None and not isinstance(sigmas, list):
        sigmas = [sigmas] * len(freqs)
    if sigmas is not None and len(sigmas) != len(freqs):
        raise FeederConfigError(f"{source}: frequency_sigma_hz: needs one value per "
                                f"frequency ({len(freqs)})")
    observations = []
    for j, value in enumerate(freqs):
        if value is None:
            continue
        key = f"natural_frequencies_hz[{j}]"
        f = _number(source, key, value)
        sigma = DEFAULT_FREQUENCY_SIGMA * f if sigmas is None or sigmas[j] is None else \
            _number(source, f"frequency_sigma_hz[{j}]", sigmas[j])
        observations.append(Observation("frequency", f"natural_frequency_{j + 1}", "Hz", f,
                                        sigma, mode=j + 1))
    given = [(o.mode, o.value) for o in observations]
    for (m0, f0), (m1, f1) in zip(given, given[1:]):
        if f1 < f0:
            raise FeederConfigError(
                f"{source}: natural_frequencies_hz={freqs!r}: mode {m1} ({f1:g} Hz) is below "
                f"mode {m0} ({f0:g} Hz): give them in ascending order of frequency (the "
                "model's modes are numbered so)")
    return observations


def _ratio(source, key, item, seen) -> Observation:
    """One ``mode_ratios`` entry as an observation."""
    item = _mapping(source, key, item)
    _unknown(source, key, item, RATIO_ITEM_KEYS)
    mode = item.get("mode")
    if mode not in (1, 2, 3) or isinstance(mode, bool):
        raise FeederConfigError(f"{source}: {key}.mode={mode!r}: must be 1, 2 or 3")
    ratio = item.get("ratio")
    if ratio not in RATIOS:
        raise FeederConfigError(f"{source}: {key}.ratio={ratio!r}: must be one of "
                                f"{', '.join(RATIOS)}")
    if "value" not in item:
        raise FeederConfigError(f"{source}: {key}.value: missing")
    _once(source, seen, (mode, ratio), key, f"mode {mode} {ratio}")
    value = _number(source, f"{key}.value", item["value"], positive=False, nonzero=True)
    sigma = DEFAULT_RATIO_SIGMA * abs(value) if item.get("sigma") is None else \
        _number(source, f"{key}.sigma", item["sigma"])
    return Observation("ratio", f"mode{mode} {ratio}", RATIO_UNITS[ratio], value, sigma,
                       mode=mode, ratio=ratio)


def _acceleration(source, key, item, seen, units) -> Observation:
    """One ``accelerations`` entry as an observation (SI, zero-to-peak)."""
    item = _mapping(source, key, item)
    _unknown(source, key, item, ACCELERATION_ITEM_KEYS)
    quantity = item.get("quantity")
    if quantity not in units:
        raise FeederConfigError(f"{source}: {key}.quantity={quantity!r}: must be one of "
                                f"{', '.join(ACCELERATION_KEYS)}")
    if "frequency_hz" not in item:
        raise FeederConfigError(f"{source}: {key}.frequency_hz: missing")
    frequency = _number(source, f"{key}.frequency_hz", item["frequency_hz"])
    if ("value" in item) == ("value_pp" in item):
        raise FeederConfigError(f"{source}: {key}: give exactly one of value "
                                "(zero-to-peak) and value_pp (peak-to-peak)")
    if "value" in item:
        value = _number(source, f"{key}.value", item["value"])
    else:
        value = 0.5 * _number(source, f"{key}.value_pp", item["value_pp"])
    unit = item.get("unit", units[quantity])
    allowed_units = ("g", units[quantity]) if units[quantity] == "m/s^2" else (units[quantity],)
    if unit not in allowed_units:
        raise FeederConfigError(f"{source}: {key}.unit={unit!r}: must be one of "
                                f"{', '.join(allowed_units)} for {quantity}")
    scale = STANDARD_GRAVITY if unit == "g" else 1.0
    sigma = DEFAULT_ACCELERATION_SIGMA * value if item.get("sigma") is None else \
        _number(source, f"{key}.sigma", item["sigma"])
    force = None if item.get("magnet_force") is None else \
        _number(source, f"{key}.magnet_force", item["magnet_force"])
    _once(source, seen, (quantity, frequency, force), key,
          f"{quantity} at {frequency:g} Hz" + ("" if force is None else f", {force:g} N"))
    return Observation("acceleration", f"{quantity} at {frequency:g} Hz", units[quantity],
                       value * scale, sigma * scale, frequency_hz=frequency,
                       magnet_force=force, quantity=quantity)


def read_measured(path) -> tuple:
    """Read and validate a measured-data file (see the module docstring for the format).

    Raises
    ------
    FeederConfigError
        For a missing, unreadable or malformed file, naming the file and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise FeederConfigError(f"{path}: no such measured-data file")
    # Numbers as in a params file (35e4 is a number, "35e4" a string); null = not measured.
    document = read_yaml(path, nulls=True)
    if document is None:
        raise FeederConfigError(f"{path}: the file is empty")
    return parse_measured(document, str(path))
