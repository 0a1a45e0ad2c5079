"""Track kinematics: the bowl's motion at the track, in track axes, and the onset criteria.

A part rides a helical track of radius ``r_t`` inclined at the helix angle ``alpha``. The track
moves with the bowl: tangential ``X(t) = Re(x e^{i w t})`` with ``x = r_t theta_p`` and vertical
``Z(t) = Re(z e^{i w t})`` with ``z = z_p``, the complex amplitudes of the model's response
(same phase reference, the magnet force). In track axes (along the track, normal to it):

    u_t = X cos(alpha) + Z sin(alpha)        u_n = -X sin(alpha) + Z cos(alpha)

Sign convention: the track rises towards ``+theta_p`` for ``alpha > 0``. A negative ``alpha``
is the mirror-image helix, rising towards ``-theta_p`` (the BFT's springs lean the other way
and throw parts towards ``-theta_p``): it is computed as ``|alpha|`` with ``x -> -x``, so a
velocity "up the track" is positive for either winding (for a level track, towards
``+theta_p``).

Onset criteria for sinusoidal motion (Redford and Boothroyd 1967; Boothroyd, *Assembly
Automation and Product Design*, ch. 3), with ``X`` and ``N`` the complex amplitudes along and
normal to the track:

* forward slip when ``w^2 |X + mu_s N| > g (mu_s cos a + sin a)``;
* backward slip when ``w^2 |X - mu_s N| > g (mu_s cos a - sin a)``;
* hop when ``w^2 |N| > g cos a`` (throw number ``Gamma = w^2 |N| / (g cos a) > 1``).

All quantities SI: m, rad, s; angles in degrees only where the name ends in ``_deg``.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from feeder_model.core.constants import STANDARD_GRAVITY


@dataclass(frozen=True)
class TrackMotion:
    """The track point's motion in bowl axes (zero-to-peak amplitudes, SI).

    Attributes
    ----------
    vertical_m : float
        ``|z|``, vertical displacement amplitude of the track (m).
    tangential_m : float
        ``|x| = r_t |theta_p|``, tangential displacement amplitude at the track radius (m).
    phase_deg : float
        Phase of the tangential motion relative to the vertical, ``arg(x / z)`` in degrees,
        (-180, 180]; 0 = straight-line vibration rising towards ``+theta_p``.
    vibration_angle_deg : float
        Angle of the major axis of the track point's motion ellipse to the horizontal
        (``+theta_p`` direction), degrees in (-90, 90]: for straight-line vibration,
        ``atan(|z| / |x|)`` with the sign of ``cos(phase)``.
    """

    vertical_m: float
    tangential_m: float
    phase_deg: float
    vibration_angle_deg: float

    def to_dict(self) -> dict:
        """JSON keys ``vertical_m``, ``tangential_m``, ``phase_deg``, ``vibration_angle_deg``."""
        return {"vertical_m": self.vertical_m, "tangential_m": self.tangential_m,
                "phase_deg": self.phase_deg, "vibration_angle_deg": self.vibration_angle_deg}


def track_motion(vertical: complex, tangential: complex) -> TrackMotion:
    """Amplitudes, relative phase and vibration angle of the track motion.

    Parameters
    ----------
    vertical, tangential : complex
        Complex displacement amplitudes ``z`` and ``x`` of the track point (m).
    """
    z, x = complex(vertical), complex(tangential)
    if z == 0 or x == 0:
        phase = 0.0
    else:
        phase = math.degrees(cmath.phase(x / z))
        if phase == -180.0:
            phase = 180.0
    # Major axis of the ellipse (Re(x e^{iwt}), Re(z e^{iwt})): the angle b maximizing
    # |x cos b + z sin b|, i.e. tan 2b = 2 Re(x conj z) / (|x|^2 - |z|^2).
    angle = 0.5 * math.degrees(math.atan2(2.0 * (x * z.conjugate()).real,
                                          abs(x) ** 2 - abs(z) ** 2))
    if angle <= -90.0:
        angle += 180.0
    return TrackMotion(vertical_m=abs(z), tangential_m=abs(x), phase_deg=phase,
                       vibration_angle_deg=angle)


def track_axes(vertical: complex, tangential: complex, track_angle_deg: float) -> tuple:
    """Complex amplitudes ``(u_t, u_n)`` along and normal to the track (m).

    For ``track_angle_deg < 0`` the mirror-image helix: ``alpha -> |alpha|``, ``x -> -x``
    (see the module docstring), so ``u_t`` points up the track.
    """
    alpha = math.radians(track_angle_deg)
    x = complex(tangential)
    if alpha < 0.0:
        alpha, x = -alpha, -x
    z = complex(vertical)
    c, s = math.cos(alpha), math.sin(alpha)
    return x * c + z * s, -x * s + z * c


def throw_number(frequency_hz: float, normal: complex, track_angle_deg: float) -> float:
    """``Gamma = w^2 |u_n| / (g cos alpha)`` of a normal amplitude ``u_n`` (m); hop above 1."""
    omega = 2.0 * math.pi * frequency_hz
    return omega * omega * abs(normal) / (STANDARD_GRAVITY *
                                          math.cos(math.radians(track_angle_deg)))


@dataclass(frozen=True)
class Onsets:
    """Amplitude factors at which each motion starts: scale the track motion by the factor.

    Attributes
    ----------
    forward_slip, backward_slip, hop : float
        The factor ``k`` such that the motion ``k (u_t, u_n)`` is on the onset of forward
        slip, backward slip and hopping; ``inf`` where it never starts (e.g. backward slip
        when ``mu_s < tan alpha`` is immediate: then the factor is 0).
    """

    forward_slip: float
    backward_slip: float
    hop: float


def onsets(frequency_hz: float, along: complex, normal: complex, track_angle_deg: float,
           static_friction: float) -> Onsets:
    """The onset criteria of the module docstring as amplitude factors.

    Parameters
    ----------
    frequency_hz : float
        Drive frequency (Hz).
    along, normal : complex
        Track amplitudes ``u_t``, ``u_n`` (m), e.g. from :func:`track_axes`.
    track_angle_deg : float
        ``|alpha|`` of the track (deg; the mirror convention is applied by :func:`track_axes`).
    static_friction : float
        ``mu_s``.
    """
    omega2 = (2.0 * math.pi * frequency_hz) ** 2
    a = math.radians(abs(track_angle_deg))
    g = STANDARD_GRAVITY
    mu = static_friction

    def factor(amplitude: float, limit: float) -> float:
        if limit <= 0.0:
            return 0.0
        return limit / amplitude if amplitude > 0.0 else math.inf

    return Onsets(
        forward_slip=factor(omega2 * abs(along + mu * normal), g * (mu * math.cos(a) + math.sin(a))),
        backward_slip=factor(omega2 * abs(along - mu * normal),
                             g * (mu * math.cos(a) - math.sin(a))),
        hop=factor(omega2 * abs(normal), g * math.cos(a)),
    )
