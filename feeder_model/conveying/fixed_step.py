"""A fixed-step reference for :mod:`feeder_model.conveying.solver`: Moreau-Jean time stepping.

Independent of the event-driven solver (no closed forms, no event times): every step of
``2 pi / steps_per_period`` in ``tau = w t`` integrates the free relative velocity exactly over
the step, then applies one contact impulse if the part is on (or in) the track at mid-step:

* normal: the least impulse ``P_n >= 0`` with ``v_n+ >= -e v_n-`` for a part approaching the
  track (``v_n- < 0``: Newton's law, Moreau's impulse form), else ``v_n+ >= 0`` (in persistent
  contact ``v_n- = 0``; a part moving away is not pushed back in);
* tangential: stick if ``|v_t free| <= mu_s P_n``, else ``v_t free - mu_k P_n sign(v_t free)``
  (Coulomb on impulses).

Positions follow the new velocities (first order). The method converges to the event-driven
solution as ``1 / steps_per_period`` and is the baseline of ``bench/conveying_bench.py``.
The mean velocity is measured between identical phases (whole periods), like the solver's.
"""

from __future__ import annotations

import math

from feeder_model.conveying.track import track_axes
from feeder_model.core.constants import STANDARD_GRAVITY

TWO_PI = 2.0 * math.pi


def fixed_step_velocity(frequency_hz: float, vertical: complex, tangential: complex, *,
                        track_angle_deg: float, friction: float, static_friction=None,
                        restitution: float = 0.0, steps_per_period: int = 10_000,
                        transient_periods: int = 40, measured_periods: int = 12) -> float:
    """Mean velocity up the track (m/s) by fixed-step simulation from rest at phase 0.

    Parameters
    ----------
    frequency_hz, vertical, tangential, track_angle_deg, friction, static_friction, restitution
        As :func:`feeder_model.conveying.solver.convey` (not validated here: a reference for tests
        and benchmarks).
    steps_per_period : int
        Time steps per drive period.
    transient_periods, measured_periods : int
        Periods simulated before measuring, and measured (the mean is over whole periods:
        use a multiple of the steady state's period).
    """
    along, normal = track_axes(vertical, tangential, track_angle_deg)
    omega = TWO_PI * frequency_hz
    unit = STANDARD_GRAVITY / (omega * omega)
    x, n = along / unit, normal / unit
    a = math.radians(abs(track_angle_deg))
    sa, ca = math.sin(a), math.cos(a)
    mu_k = friction
    mu_s = friction if static_friction is None else static_friction
    e = restitution
    dt = TWO_PI / steps_per_period
    # Exact velocity increments of the free motion over each step of one period (they repeat).
    dv_t, dv_n = [], []
    for j in range(steps_per_period):
        rotation = (complex(math.cos((j + 1) * dt), math.sin((j + 1) * dt))
                    - complex(math.cos(j * dt), math.sin(j * dt))) / 1j
        dv_t.append(-sa * dt + (x * rotation).real)
        dv_n.append(-ca * dt + (n * rotation).real)
    s = s1 = h = h1 = 0.0
    s_start = 0.0
    for period in range(transient_periods + measured_periods):
        if period == transient_periods:
            s_start = s
        for j in range(steps_per_period):
            vt = s1 + dv_t[j]
            vn = h1 + dv_n[j]
            if h + 0.5 * dt * h1 <= 0.0:   # on or in the track at mid-step
                target = -e * h1 if h1 < 0.0 else 0.0
                impulse = target - vn
                if impulse > 0.0:
                    vn = target
                    if abs(vt) <= mu_s * impulse:
                        vt = 0.0
                    else:
                        vt -= math.copysign(mu_k * impulse, vt)
            s1, h1 = vt, vn
            s += dt * s1
            h += dt * h1
    return (s - s_start) / (TWO_PI * measured_periods) * STANDARD_GRAVITY / omega
