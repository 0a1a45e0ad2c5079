"""Independent conveying expectations for the service and node tests: the fixed-step
(Moreau-Jean) reference of feeder_model.conveying.fixed_step, fed with the bowl's motion at the
track radius from ``predict`` (z_p and r_t theta_p), never the event-driven solver under test.

At 10^4 steps per period the reference agrees with the converged solution to ~0.3 % on the
BFV's track (first order in the step), so expectations built on it are compared at 5e-3: far
tighter than the difference between any two drives these tests use (49 vs 51 Hz: x47).
"""

import functools

import feeder_model
from feeder_model.conveying.fixed_step import fixed_step_velocity

#: Relative agreement of the fixed-step reference at 10^4 steps per period.
REFERENCE_REL = 5e-3


def reference_velocity(preset: str, frequency_hz: float, magnet_force=None) -> float:
    """Mean part velocity up the track (m/s) of a preset's feeder at one drive, by fixed
    steps: 20 transient periods, then 12 measured (a whole number of steady-state periods
    of 1, 2, 3, 4 or 6 drive periods). Computed once per drive in a test run."""
    return _reference_velocity(preset, float(frequency_hz), magnet_force)


@functools.lru_cache(maxsize=None)
def _reference_velocity(preset: str, frequency_hz: float, magnet_force) -> float:
    model = feeder_model.load(preset)
    p = model.params
    _, _, zp, theta_p = model.predict(frequency_hz, magnet_force).response
    return fixed_step_velocity(frequency_hz, zp, p.track_radius * theta_p,
                               track_angle_deg=p.track_angle_deg, friction=p.friction_coefficient,
                               static_friction=p.static_friction_coefficient,
                               restitution=p.restitution, steps_per_period=10_000,
                               transient_periods=20, measured_periods=12)


def reference_feed_rate(preset: str, frequency_hz: float, magnet_force=None) -> float:
    """Parts per minute: 60 v / pitch, with the reference velocity."""
    pitch = feeder_model.load(preset).params.part_pitch
    return 60.0 * reference_velocity(preset, frequency_hz, magnet_force) / pitch
