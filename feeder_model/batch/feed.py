"""The conveying feed rate of N feeders: the scalar event-driven solver, one feeder at a time.

:func:`feeder_model.conveying.solver.convey` (the reference) on the bowl motion of each
feeder at its track radius, as :func:`~feeder_model.conveying.solver.convey_feeder` does for
one model: ``x = r_t theta_p``, ``z = zp``, feed rate ``60 v / pitch`` (parts/min). This is the
slow part of a study (milliseconds per feeder); a Dask cluster spreads it.
"""

from __future__ import annotations

import numpy as np

from feeder_model.batch.arrays import ParameterArrays
from feeder_model.conveying.solver import MAX_CYCLES, convey, track_parameters


def feed_rates(arrays: ParameterArrays, frequency_hz: float, response: np.ndarray,
               max_cycles: int = MAX_CYCLES) -> np.ndarray:
    """Feed rate of each feeder (parts/min, negative: down the track).

    Parameters
    ----------
    arrays : ParameterArrays
        The feeders (their track parameters may be sampled).
    frequency_hz : float
        Drive frequency (Hz).
    response : ndarray, complex, shape (4, N)
        ``BatchResult.response`` of the same feeders.
    max_cycles : int
        Drive periods simulated at most per feeder (see
        :func:`~feeder_model.conveying.solver.convey`).

    Raises
    ------
    ConveyingError
        If a required track parameter is missing from the base parameters.
    """
    track = track_parameters(arrays.base)   # names a missing key; defaults applied
    v = arrays.values
    n = arrays.size

    def values(key, default):
        return np.broadcast_to(np.asarray(v.get(key, default), dtype=float), (n,))

    radius = values("track_radius", track.radius)
    angle = values("track_angle_deg", track.angle_deg)
    mu_k = values("friction_coefficient", track.friction)
    # Static friction is never below kinetic: a sampled mu_k above the base's mu_s raises it.
    mu_s = np.maximum(values("static_friction_coefficient", track.static_friction), mu_k)
    restitution = values("restitution", track.restitution)
    pitch = values("part_pitch", track.part_pitch)
    out = np.empty(n)
    zp, theta_p = response[2], response[3]
    for i in range(n):
        result = convey(frequency_hz, complex(zp[i]), complex(radius[i] * theta_p[i]),
                        track_angle_deg=float(angle[i]), friction=float(mu_k[i]),
                        static_friction=float(mu_s[i]), restitution=float(restitution[i]),
                        max_cycles=max_cycles)
        out[i] = 60.0 * result.mean_velocity / pitch[i]
    return out
