"""Conveying: the track's kinematics, the event-driven part motion, its fixed-step reference
and maps over drive frequency and force."""
