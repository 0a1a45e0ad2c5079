"""The error types of feeder_model.

Every invalid input that reaches the core ends in one of these, with a message meant for a
person: it names the offending key (or command) and value, and says what is wrong. No numpy or
scipy exception escapes the core for bad input.
"""


class FeederModelError(ValueError):
    """Base class of every error raised by feeder_model for bad input."""


class FeederConfigError(FeederModelError):
    """A feeder parameter set (file, mapping or override) is invalid.

    The message starts with ``key=value:`` whenever a single key is at fault, e.g.
    ``spring_angle_deg=90.0: within 1 deg of 90 deg, tan(phi_z) is singular``.
    """


class DriveCommandError(FeederModelError):
    """A drive command (frequency or magnet force) is not finite, not positive or absurd."""


class SimulationError(FeederModelError):
    """A time-domain run is ill-posed: duration, sample rate, waveform, ramp or schedule.

    The message starts with the argument and its value, e.g. ``sample_rate_hz=50.0: below twice
    the highest significant harmonic of the drive (98 Hz)``.
    """


class ConveyingError(FeederModelError):
    """A conveying input (track geometry, friction, restitution, part pitch) is invalid.

    The message starts with the argument or key and its value, e.g.
    ``restitution=1.0: must be in [0, 1)``; a missing track parameter is named with its key.
    """
