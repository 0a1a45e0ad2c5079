"""The measured-data file's keys and its writer (the file ``feeder-model calibrate`` reads).

One definition of the format's keys, shared by the reader
(:mod:`feeder_model.files.measured_reader`, which documents and validates the format) and the
writers (``feeder-model identify``, :mod:`feeder_model.measurement`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional, Sequence

import yaml

from feeder_model.core.errors import FeederConfigError

#: Top-level keys of a measured-data file.
TOP_KEYS = ("natural_frequencies_hz", "frequency_sigma_hz", "mode_ratios", "accelerations",
            "bowl_modes_hz")
#: The key of the flexible bowl's modes (``calibrate --bowl-modes`` reads it).
BOWL_MODES_KEY = "bowl_modes_hz"
#: Keys of one ``mode_ratios`` entry.
RATIO_ITEM_KEYS = ("mode", "ratio", "value", "sigma")
#: Keys of one ``accelerations`` entry.
ACCELERATION_ITEM_KEYS = ("frequency_hz", "quantity", "value", "value_pp", "unit",
                          "magnet_force", "sigma")
#: Mode-shape ratios: name -> (numerator, denominator) rows of the mode shapes
#: ``(zb, theta_b, zp, theta_p)``.
RATIOS = {"zp/zb": (2, 0), "theta_b/zb": (1, 0), "theta_p/zb": (3, 0),
          "theta_p/theta_b": (3, 1)}
RATIO_UNITS = {"zp/zb": "-", "theta_b/zb": "rad/m", "theta_p/zb": "rad/m",
               "theta_p/theta_b": "-"}


def _clean(value):
    """Plain Python floats for YAML (no numpy scalars); None stays None."""
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value):
        return None
    return value


def measured_document(natural_frequencies_hz: Sequence[Optional[float]],
                      frequency_sigma_hz: Optional[Sequence[Optional[float]]] = None,
                      mode_ratios: Sequence[dict] = (),
                      bowl_modes_hz: Sequence[Optional[float]] = ()) -> dict:
    """The mapping of a measured-data file.

    Parameters
    ----------
    natural_frequencies_hz : sequence of float or None
        Modes 1, 2, 3 in ascending order (Hz); None where a mode was not measured.
    frequency_sigma_hz : sequence of float or None, optional
        Standard uncertainty of each frequency (Hz); None entries take the reader's default.
    mode_ratios : sequence of dict
        Entries with the keys of :data:`RATIO_ITEM_KEYS` (``sigma`` optional).
    bowl_modes_hz : sequence of float or None
        The flexible bowl's modes (Hz), numbered as the model's bowl modes (None where one
        was not found); written only when one is given.

    Returns
    -------
    dict
        Only keys of :data:`TOP_KEYS`; ``frequency_sigma_hz`` only where given.
    """
    document = {"natural_frequencies_hz": [_clean(f) for f in natural_frequencies_hz]}
    if frequency_sigma_hz is not None:
        sigmas = [_clean(s) for s in frequency_sigma_hz]
        if any(s is not None for s in sigmas):
            document["frequency_sigma_hz"] = sigmas
    ratios = []
    for item in mode_ratios:
        unknown = sorted(set(item) - set(RATIO_ITEM_KEYS))
        if unknown or item.get("ratio") not in RATIOS:
            raise FeederConfigError(f"mode_ratios: {unknown or item.get('ratio')!r}: not a key "
                                    "or ratio of the measured-data format")
        entry = {"mode": int(item["mode"]), "ratio": item["ratio"],
                 "value": _clean(item["value"])}
        if item.get("sigma") is not None:
            entry["sigma"] = _clean(item["sigma"])
        ratios.append(entry)
    if ratios:
        document["mode_ratios"] = ratios
    bowl = [_clean(f) for f in bowl_modes_hz]
    if any(f is not None for f in bowl):
        document[BOWL_MODES_KEY] = bowl
    return document


def write_measured(path, document: dict, comment: str = "") -> Path:
    """Write a measured-data mapping as YAML (``comment`` lines first, as ``#`` comments).

    Raises
    ------
    FeederConfigError
        If the file cannot be written, naming it.
    """
    path = Path(path)
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    text = "\n".join(lines + [yaml.safe_dump(document, sort_keys=False,
                                             default_flow_style=None)])
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise FeederConfigError(f"--out={str(path)!r}: cannot write: "
                                f"{exc.strerror or exc}") from None
    return path
