"""Status levels and the status a service or controller reports to diagnostics (pure Python).

The ROS front ends turn a :class:`Status` into a ``diagnostic_msgs/DiagnosticStatus``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Level(enum.IntEnum):
    """Status levels, with the values of ``diagnostic_msgs/DiagnosticStatus``."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class Status:
    """The service's status for diagnostics.

    Attributes
    ----------
    level : Level
    message : str
        One line for people.
    values : tuple of (str, str)
        Key/value pairs (SI units in the key names).
    """

    level: Level
    message: str
    values: tuple
