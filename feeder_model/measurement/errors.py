"""The error type of lab-data reading and identification."""

from feeder_model.core.errors import FeederModelError


class MeasurementError(FeederModelError):
    """Lab data that cannot be read or identified: a file in a wrong format, a missing channel,
    a record too short to resolve a mode. The message is one line naming the file or channel,
    the value and the reason (the command line prints it and exits with status 2)."""
