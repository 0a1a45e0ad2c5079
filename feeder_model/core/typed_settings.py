"""Typed settings dataclasses from params-file mappings (the sim and controller nodes).

A settings dataclass's defaults give each setting's type: bool, int, float, str, or a tuple
of numbers of the default's length. :func:`typed_settings` checks a mapping against them and
builds the dataclass; range checks stay with each dataclass (its ``check()``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Iterable, Mapping

from feeder_model.core.errors import FeederConfigError


def is_number(value) -> bool:
    """A finite real number (bool excluded)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _typed(name: str, value, default):
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise FeederConfigError(f"{name}={value!r}: must be true or false")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise FeederConfigError(f"{name}={value!r}: must be an integer")
        return value
    if isinstance(default, float):
        if not is_number(value):
            raise FeederConfigError(f"{name}={value!r}: must be a finite number")
        return float(value)
    if isinstance(default, tuple):
        if (not isinstance(value, (list, tuple)) or len(value) != len(default)
                or not all(is_number(v) for v in value)):
            raise FeederConfigError(f"{name}={value!r}: must be a list of {len(default)} "
                                    "finite numbers")
        return tuple(float(v) for v in value)
    if not isinstance(value, str):
        raise FeederConfigError(f"{name}={value!r}: must be a string")
    return value


def setting_names(cls) -> tuple:
    """The names of a settings dataclass's fields, in order."""
    return tuple(field.name for field in dataclasses.fields(cls))


def unknown_setting_error(unknown: Iterable[str], known: Iterable[str],
                          section: str) -> FeederConfigError:
    """The one-line error for unknown settings of ``section``: the first one with the closest
    known name (``did you mean``), the others listed.

    >>> print(unknown_setting_error(["max_forc"], ["max_force", "search_force"],
    ...                             "feeder_controller_node"))
    feeder_controller_node: max_forc: unknown setting (did you mean 'max_force'?)
    """
    unknown, known = sorted(unknown), sorted(known)
    close = difflib.get_close_matches(unknown[0], known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
    more = f"; also unknown: {', '.join(unknown[1:])}" if len(unknown) > 1 else ""
    return FeederConfigError(f"{section}: {unknown[0]}: unknown setting{hint}{more}")


def typed_settings(cls, mapping: Mapping, section: str):
    """``cls(**mapping)`` with every value checked against the type of its default.

    Raises
    ------
    FeederConfigError
        For an unknown key (listing the known ones, ``section`` named) or a value of the
        wrong type, naming it.
    """
    known = setting_names(cls)
    unknown = sorted(set(mapping) - set(known))
    if unknown:
        raise unknown_setting_error(unknown, known, section)
    return cls(**{name: _typed(name, value, getattr(cls, name))
                  for name, value in mapping.items()})
