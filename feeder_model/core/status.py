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


@dataclass(frozen=True)
class Finding:
    """What one status check found: its level, its one-line reason and its key/values.

    Attributes
    ----------
    level : Level
    message : str
        One line for people ("" for an OK check that only adds values).
    values : tuple of (str, str)
    overrides : bool
        The finding replaces whatever the checks before it said (a rejected command, an
        inactive node), whatever their level.
    """

    level: Level = Level.OK
    message: str = ""
    values: tuple = ()
    overrides: bool = False


def merge_findings(findings) -> Status:
    """The status of several checks, in order, as diagnostic_updater merges its tasks: the
    first message stands while nothing is worse; a higher level replaces the message; a further
    non-OK finding at or below the level is appended (``"a; b"``: an operator sees every
    reason at once); an overriding finding replaces all before it. The values are concatenated
    in order. ``None`` findings (a check with nothing to say) are skipped.

    >>> merge_findings([Finding(Level.OK, "bowl 9.6 m/s^2"), Finding(Level.WARN, "near mode 3"),
    ...                 Finding(Level.WARN, "stale")]).message
    'near mode 3; stale'
    """
    level, message, values = Level.OK, "", []
    for finding in findings:
        if finding is None:
            continue
        values.extend(finding.values)
        if finding.overrides or finding.level > level or (not message and finding.message):
            level, message = finding.level, finding.message or message
        elif finding.level > Level.OK and finding.message:
            message = f"{message}; {finding.message}"
    return Status(level, message, tuple(values))
