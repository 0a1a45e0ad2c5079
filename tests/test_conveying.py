"""Parts on the track (feeder_model.conveying.solver): limits, onsets, closed forms, convergence.

Every expected number comes from published theory or a closed form computed here, never from
what the code printed: the onset criteria of Redford and Boothroyd (1967) / Boothroyd,
*Assembly Automation and Product Design* ch. 3; the no-slip hopping solution (take-off at
sin(phi0) = 1/Gamma, Delta from the landing equation solved with scipy's brentq); the
one-period flight of the plastic bouncing ball; dimensional analysis; mirror symmetry.
"""

from __future__ import annotations

import cmath
import dataclasses
import json
import math
from fractions import Fraction

import pytest
from scipy.optimize import brentq

import feeder_model
from feeder_model.conveying import solver as conveying
from feeder_model.core.constants import STANDARD_GRAVITY as G
from feeder_model.conveying.solver import convey
from feeder_model.conveying.fixed_step import fixed_step_velocity
from feeder_model.core.errors import ConveyingError, FeederConfigError, FeederModelError
from feeder_model.conveying.track import onsets, track_axes


def straight_line(gamma, psi_deg, alpha_deg, frequency_hz):
    """Bowl-axes amplitudes (vertical, tangential) of straight-line vibration at psi to the
    track with throw number gamma (written out here, independently of track.py)."""
    omega = 2 * math.pi * frequency_hz
    psi, alpha = math.radians(psi_deg), math.radians(alpha_deg)
    amplitude = gamma * G * math.cos(alpha) / (omega ** 2 * math.sin(psi))
    along, normal = amplitude * math.cos(psi), amplitude * math.sin(psi)
    tangential = along * math.cos(alpha) - normal * math.sin(alpha)
    vertical = along * math.sin(alpha) + normal * math.cos(alpha)
    return vertical, tangential


def from_track_axes(along, normal, alpha_deg):
    """Bowl-axes (vertical, tangential) of track-axes amplitudes (alpha >= 0)."""
    a = math.radians(alpha_deg)
    return along * math.sin(a) + normal * math.cos(a), along * math.cos(a) - normal * math.sin(a)


def stick_hop_velocity(gamma, psi_deg, alpha_deg, frequency_hz):
    """No-slip, plastic hopping (mu -> inf, e = 0): v = Delta^2 (cot psi - tan alpha)
    g cos(alpha) / (4 pi omega), Delta the first positive root of
    1/Gamma + Delta cos(phi0) - Delta^2 / (2 Gamma) = sin(phi0 + Delta), sin(phi0) = 1/Gamma."""
    phi0 = math.asin(1.0 / gamma)

    def landing(d):
        return 1.0 / gamma + d * math.cos(phi0) - d * d / (2 * gamma) - math.sin(phi0 + d)

    # landing(d) ~ d^3 cos(phi0) / 6 > 0 just after take-off; bracket its first sign change.
    d = 1e-3
    while landing(d + 1e-3) > 0:
        d += 1e-3
    delta = brentq(landing, d, d + 1e-3, xtol=1e-15)
    omega = 2 * math.pi * frequency_hz
    psi, alpha = math.radians(psi_deg), math.radians(alpha_deg)
    velocity = (delta ** 2 * (1 / math.tan(psi) - math.tan(alpha)) / (4 * math.pi)
                * G * math.cos(alpha) / omega)
    return velocity, delta


TEXTBOOK = dict(psi_deg=30.0, alpha_deg=3.0, mu=0.8)   # Boothroyd's exercise case


# ----------------------------------------------------------------------------- onsets
def test_textbook_onset_throw_numbers_from_the_general_criteria():
    # Bug caught: the complex criteria w^2 |X +- mu N| > g (mu cos a +- sin a) coded with a
    # sign slip (X - mu N forward) or without the gravity term: they would not reduce to
    # Gamma > (mu + tan a)/(cot psi + mu) = 0.337 and (mu - tan a)/(cot psi - mu) = 0.802.
    psi, alpha, mu = math.radians(30.0), math.radians(3.0), 0.8
    forward = (mu + math.tan(alpha)) / (1 / math.tan(psi) + mu)
    backward = (mu - math.tan(alpha)) / (1 / math.tan(psi) - mu)
    assert round(forward, 3) == 0.337 and round(backward, 3) == 0.802
    vertical, tangential = straight_line(1.0, 30.0, 3.0, 50.0)
    along, normal = track_axes(vertical, tangential, 3.0)
    factors = onsets(50.0, along, normal, 3.0, mu)
    assert factors.forward_slip == pytest.approx(forward, rel=1e-12)
    assert factors.backward_slip == pytest.approx(backward, rel=1e-12)
    assert factors.hop == pytest.approx(1.0, rel=1e-12)


def test_no_slip_below_the_forward_onset_is_exactly_zero_and_slides_forward_above():
    # Bug caught: a stick test with mu_k instead of mu_s, or friction that creeps (a part
    # that never slips must have exactly zero velocity, not a small drift).
    onset = (0.8 + math.tan(math.radians(3))) / (1 / math.tan(math.radians(30)) + 0.8)
    below = convey(50.0, *straight_line(0.999 * onset, 30.0, 3.0, 50.0), track_angle_deg=3.0,
                   friction=0.6, static_friction=0.8, restitution=0.3)
    assert below.mean_velocity == 0.0
    assert below.regime == "rest" and below.slide_fraction == 0.0
    above = convey(50.0, *straight_line(1.001 * onset, 30.0, 3.0, 50.0), track_angle_deg=3.0,
                   friction=0.6, static_friction=0.8, restitution=0.3)
    assert above.regime == "sliding"
    assert above.mean_velocity > 0.0 and above.backward_slide_fraction == 0.0


def test_backward_onset_of_pure_tangential_vibration_on_an_incline():
    # Track-parallel vibration (N = 0): backward slip once w^2 |X| > g (mu_s cos a - sin a),
    # before forward slip (g (mu_s cos a + sin a)). Bug caught: gravity's along-track
    # component with the wrong sign (the part would slip forward first).
    omega = 2 * math.pi * 50.0
    a, mu = math.radians(3.0), 0.5
    threshold = G * (mu * math.cos(a) - math.sin(a)) / omega ** 2   # |X| (m)
    for factor, regime in ((0.999, "rest"), (1.001, "sliding")):
        result = convey(50.0, *from_track_axes(factor * threshold, 0.0, 3.0),
                        track_angle_deg=3.0, friction=mu)
        assert result.regime == regime
        if regime == "rest":
            assert result.mean_velocity == 0.0
        else:
            assert result.mean_velocity < 0.0
            assert result.backward_slide_fraction == result.slide_fraction > 0.0


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_elliptical_motion_onsets_follow_the_complex_criteria(direction):
    # Out-of-phase motion: |X + mu N| != |X| + mu |N|, so only the complex criterion gives
    # the onset. Bug caught: criteria on the amplitudes alone, ignoring the phase.
    mu, alpha = 0.5, 2.0
    a = math.radians(alpha)
    omega = 2 * math.pi * 60.0
    along = 1.0 if direction == "forward" else -1.0
    normal = 0.35 * cmath.exp(1j * math.radians(50.0))
    sign = 1.0 if direction == "forward" else -1.0
    limit = G * (mu * math.cos(a) + sign * math.sin(a))
    scale = limit / (omega ** 2 * abs(along + sign * mu * normal))   # m per unit shape
    other = G * (mu * math.cos(a) - sign * math.sin(a)) / (
        omega ** 2 * abs(along - sign * mu * normal))
    assert other > 1.01 * scale                  # the other direction slips later
    assert omega ** 2 * abs(normal) * scale < G * math.cos(a)   # and no hop
    for factor, regime in ((0.999, "rest"), (1.001, "sliding")):
        vertical, tangential = from_track_axes(factor * scale * along,
                                               factor * scale * normal, alpha)
        result = convey(60.0, vertical, tangential, track_angle_deg=alpha, friction=mu)
        assert result.regime == regime
        if regime == "sliding":
            assert math.copysign(1.0, result.mean_velocity) == sign
            fraction = (result.backward_slide_fraction if sign < 0 else
                        result.slide_fraction - result.backward_slide_fraction)
            assert fraction == result.slide_fraction


def test_hop_onset_at_throw_number_one():
    # Pure normal vibration of a level track: the part leaves it exactly when Gamma > 1.
    # Bug caught: N = m (g cos a + u_n'') with the wrong sign of the track acceleration, or
    # lift-off tested on the displacement.
    omega = 2 * math.pi * 50.0
    for gamma, regime in ((0.999, "rest"), (1.001, "hopping")):
        result = convey(50.0, gamma * G / omega ** 2, 0.0, track_angle_deg=0.0, friction=0.5)
        assert result.regime == regime
        assert result.throw_number == pytest.approx(gamma, rel=1e-12)
        assert (result.flight_fraction > 0.0) == (regime == "hopping")


# ----------------------------------------------------------------------------- symmetry
def test_pure_normal_vibration_of_a_level_track_conveys_nothing():
    # Bug caught: coupling of the normal motion into the along-track equation (e.g. the
    # landing impulse pushing the part one way, gravity's sin(alpha) at alpha = 0 != 0).
    omega = 2 * math.pi * 50.0
    result = convey(50.0, 2.5 * G / omega ** 2, 0.0, track_angle_deg=0.0, friction=0.4,
                    static_friction=0.6, restitution=0.3)
    assert result.regime == "hopping"
    assert result.mean_velocity == 0.0


@pytest.mark.parametrize("gamma", [0.7, 3.0])
def test_mirror_symmetry_on_a_level_track(gamma):
    # Reversing the tangential motion of a level track mirrors the part's motion: the
    # velocity changes sign, forward and backward sliding swap. Bug caught: friction that
    # does not oppose the relative velocity in one direction, a landing impulse with a sign.
    omega = 2 * math.pi * 50.0
    vertical = gamma * G / omega ** 2 * cmath.exp(0.4j)
    tangential = 2.0 * abs(vertical)
    kw = dict(track_angle_deg=0.0, friction=0.3, static_friction=0.5, restitution=0.3)
    plus = convey(50.0, vertical, tangential, **kw)
    minus = convey(50.0, vertical, -tangential, **kw)
    assert plus.mean_velocity != 0.0
    assert minus.mean_velocity == pytest.approx(-plus.mean_velocity, rel=1e-9)
    assert minus.flight_fraction == pytest.approx(plus.flight_fraction, rel=1e-9, abs=1e-12)
    assert minus.backward_slide_fraction == pytest.approx(
        plus.slide_fraction - plus.backward_slide_fraction, rel=1e-9, abs=1e-12)


def test_negative_track_angle_is_the_mirror_helix():
    # track_angle_deg < 0: the helix rises towards -theta_p; up the track is then -x.
    # Bug caught: a negative angle taken as a descending track (parts "up" = +theta_p).
    vertical, tangential = straight_line(1.6, 25.0, 3.0, 50.0)
    kw = dict(friction=0.4, static_friction=0.5, restitution=0.2)
    rising_plus = convey(50.0, vertical, tangential, track_angle_deg=3.0, **kw)
    rising_minus = convey(50.0, vertical, -tangential, track_angle_deg=-3.0, **kw)
    assert rising_plus.mean_velocity > 0.0
    assert rising_minus.mean_velocity == rising_plus.mean_velocity


# ----------------------------------------------------------------------------- hopping
@pytest.mark.parametrize("gamma, published_mm_s", [(1.2, 24.05), (2.0, 90.44)])
def test_no_slip_hopping_limit(gamma, published_mm_s):
    # mu -> inf, e = 0, straight-line vibration at psi = 30 deg, alpha = 3 deg, 50 Hz: the
    # semi-analytic solution (brentq on the landing equation here). Bug caught: flight
    # integrated in the track's frame without its acceleration, landing at the wrong root,
    # the mean taken between event times instead of identical phases.
    velocity, delta = stick_hop_velocity(gamma, 30.0, 3.0, 50.0)
    assert velocity * 1e3 == pytest.approx(published_mm_s, abs=0.005)
    result = convey(50.0, *straight_line(gamma, 30.0, 3.0, 50.0), track_angle_deg=3.0,
                    friction=1e5, restitution=0.0)
    assert result.regime == "hopping" and result.period_cycles == 1
    assert result.mean_velocity == pytest.approx(velocity, rel=1e-4)
    # mu = 1e5 still slips for ~1e-5 rad before each take-off (N -> 0): flight within 1e-4.
    assert result.flight_fraction == pytest.approx(delta / (2 * math.pi), rel=1e-4)


def test_one_period_flight_plateau_and_period_doubling():
    # Plastic bouncing (e = 0, mu -> inf): the flight lasts exactly one period from
    # Gamma = sqrt(1 + pi^2) = 3.30; above it the part lands while the track falls faster
    # than g and leaves at once, at the phase where Gamma cos(phi) = pi: the velocity is
    # v w / (g cos a) = pi (cot psi - tan a) whatever Gamma. That orbit's multiplier is
    # 1 - sqrt(Gamma^2 - pi^2): stable up to Gamma = sqrt(4 + pi^2) = 3.72, then period 2.
    # Bug caught: a landing during downward track acceleration > g treated as contact.
    velocity_at_onset, delta = stick_hop_velocity(math.sqrt(1 + math.pi ** 2) - 1e-9,
                                                  30.0, 3.0, 50.0)
    assert delta == pytest.approx(2 * math.pi, rel=1e-4)
    assert velocity_at_onset == pytest.approx(plateau_velocity(1), rel=1e-4)
    check_flight_plateau(1, (3.4, 3.65), 3.8)


def plateau_velocity(n):
    """v = n pi (cot psi - tan a) g cos a / w of plastic no-slip bouncing with flights of n
    periods (psi = 30 deg, alpha = 3 deg, 50 Hz)."""
    psi, alpha = math.radians(30.0), math.radians(3.0)
    omega = 2 * math.pi * 50.0
    return n * math.pi * (1 / math.tan(psi) - math.tan(alpha)) * G * math.cos(alpha) / omega


def check_flight_plateau(n, plateau_gammas, doubling_gamma):
    """On the n-period plateau the state repeats after n periods, the part is always in
    flight at the plateau velocity; at doubling_gamma the period doubles to 2 n."""
    for gamma in plateau_gammas:
        result = convey(50.0, *straight_line(gamma, 30.0, 3.0, 50.0), track_angle_deg=3.0,
                        friction=1e5)
        assert result.period_cycles == n
        assert result.flight_fraction == pytest.approx(1.0, abs=1e-4)
        assert result.mean_velocity == pytest.approx(plateau_velocity(n), rel=1e-4)
    doubled = convey(50.0, *straight_line(doubling_gamma, 30.0, 3.0, 50.0),
                     track_angle_deg=3.0, friction=1e5)
    assert doubled.period_cycles == 2 * n


def test_velocity_scales_with_frequency_through_the_dimensionless_groups():
    # v w / (g cos a) depends only on Gamma, the amplitude ratio and phase, mu, alpha, e:
    # the same case at 100 Hz (amplitudes / 4) has half the velocity. Bug caught: a
    # frequency in Hz where rad/s belongs, a time step or tolerance in seconds.
    vertical = 1.3e-4 * cmath.exp(0.3j)
    tangential = 3.1e-4
    kw = dict(track_angle_deg=2.5, friction=0.35, static_friction=0.45, restitution=0.25)
    low = convey(50.0, vertical, tangential, **kw)
    high = convey(100.0, vertical / 4, tangential / 4, **kw)
    assert low.regime == "hopping"
    assert high.mean_velocity == pytest.approx(low.mean_velocity / 2, rel=1e-9)
    assert high.throw_number == pytest.approx(low.throw_number, rel=1e-12)
    assert high.flight_fraction == pytest.approx(low.flight_fraction, rel=1e-9)


# ----------------------------------------------------------------------------- convergence
CONVERGENCE_CASES = {
    # hopping with bounces (e > 0) and sliding, mu_s = mu_k (the fixed-step stick test)
    "hopping": (straight_line(1.5, 30.0, 3.0, 50.0),
                dict(track_angle_deg=3.0, friction=0.4, restitution=0.2)),
    "sliding": (straight_line(0.8, 30.0, 3.0, 50.0),
                dict(track_angle_deg=3.0, friction=0.4)),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CONVERGENCE_CASES))
def test_converged_to_a_tenth_of_a_percent(case, monkeypatch):
    # 1. The event-driven solution moves by < 1e-5 when its tolerances shrink 100-fold
    #    (root, steady-state, chatter). 2. An independent fixed-step (Moreau-Jean) run with
    #    10^5 steps per period agrees to 1e-4 (it is first order: 10^4 steps miss by ~0.2 %).
    # Bug caught: an event located loosely, a steady state declared before it is reached,
    # the chatter cut off too early, a mean over a non-integer number of periods.
    (vertical, tangential), kw = CONVERGENCE_CASES[case]
    reference = convey(50.0, vertical, tangential, **kw).mean_velocity
    monkeypatch.setattr(conveying, "ROOT_TOLERANCE", conveying.ROOT_TOLERANCE / 100)
    monkeypatch.setattr(conveying, "STATE_TOLERANCE", conveying.STATE_TOLERANCE / 100)
    monkeypatch.setattr(conveying, "CHATTER_PHASE", conveying.CHATTER_PHASE / 100)
    tight = convey(50.0, vertical, tangential, **kw).mean_velocity
    # (the root and state tolerances move it by < 1e-12; ending the chatter of ever smaller
    # bounces at a 1e-5 rad flight instead of 1e-7 rad costs 2e-6 in the hopping case)
    assert tight == pytest.approx(reference, rel=1e-5)
    stepped = fixed_step_velocity(50.0, vertical, tangential, steps_per_period=100_000,
                                  transient_periods=20, measured_periods=2, **kw)
    assert stepped == pytest.approx(reference, rel=1e-4)


# ----------------------------------------------------------------------------- inputs
@pytest.mark.parametrize("argument, value", [
    ("frequency_hz", 0.0), ("frequency_hz", math.nan), ("vertical", math.inf),
    ("vertical", "1e-4"), ("tangential", complex(math.nan, 0)), ("track_angle_deg", 31.0),
    ("track_angle_deg", True), ("friction", 0.0), ("friction", -0.3), ("friction", 2e6),
    ("static_friction", 0.2), ("restitution", 1.0), ("restitution", -0.1),
    ("tangential", 1.0),   # 1 m at 50 Hz: 10^4 g, beyond the model
])
def test_bad_values_raise_conveying_error_naming_the_argument(argument, value):
    # Bug caught: a numpy/math exception (or a silent NaN) instead of a message for people.
    kw = dict(frequency_hz=50.0, vertical=1e-4, tangential=3e-4, track_angle_deg=3.0,
              friction=0.4)
    kw[argument] = value
    with pytest.raises(ConveyingError) as error:
        convey(kw.pop("frequency_hz"), kw.pop("vertical"), kw.pop("tangential"), **kw)
    assert str(error.value).startswith(f"{argument}=")
    assert isinstance(error.value, FeederModelError) and isinstance(error.value, ValueError)


# ----------------------------------------------------------------------------- the feeder
def test_feeder_convey_uses_the_bowl_motion_at_the_track_radius():
    # x = r_t theta_p and z = z_p of the model's own response; feed rate = 60 v / pitch.
    # Bug caught: the sensor radius or theta_b used, z_b for the bowl, pitch in mm.
    model = feeder_model.load("bfv")
    result = model.convey(49.5)
    prediction = model.predict(49.5)
    _, _, zp, theta_p = prediction.response
    p = model.params
    assert result.track_motion.vertical_m == abs(zp)
    assert result.track_motion.tangential_m == pytest.approx(p.track_radius * abs(theta_p),
                                                             rel=1e-15)
    expected = convey(49.5, zp, p.track_radius * theta_p, track_angle_deg=p.track_angle_deg,
                      friction=p.friction_coefficient,
                      static_friction=p.static_friction_coefficient,
                      restitution=p.restitution)
    assert result.mean_velocity == expected.mean_velocity
    assert result.feed_rate == pytest.approx(60.0 * expected.mean_velocity / p.part_pitch,
                                             rel=1e-15)
    data = result.to_dict()
    assert set(data) == {"frequency_hz", "magnet_force_n", "mean_velocity_m_s",
                         "feed_rate_parts_per_min", "regime", "throw_number",
                         "flight_fraction", "slide_fraction", "track_motion"}
    assert set(data["track_motion"]) == {"vertical_m", "tangential_m", "phase_deg",
                                         "vibration_angle_deg"}


def test_feeder_convey_sticks_with_the_static_friction_of_the_preset():
    # BFV at 45 Hz, 100 N: Gamma < 1, the part slides and sticks in every period (a fifth of
    # the period sliding), so mu_s matters: with the preset's mu_s = 0.5 it creeps up the
    # track at +0.22 mm/s, with mu_s = mu_k = 0.4 it slides down at -0.10 mm/s. Expected: the
    # independent fixed-step (Moreau-Jean) reference on the bowl's motion at the track radius,
    # with the preset's mu_s, to 2e-3 (10^4 steps per period miss by ~7e-4 here).
    # Bug caught: the feeder-level path dropping static_friction_coefficient (mu_s = mu_k, the
    # hopping test above cannot tell), or passing mu_k as mu_s.
    model = feeder_model.load("bfv")
    p = model.params
    assert (p.friction_coefficient, p.static_friction_coefficient) == (0.4, 0.5)
    _, _, zp, theta_p = model.predict(45.0, 100.0).response
    kw = dict(track_angle_deg=p.track_angle_deg, friction=0.4, restitution=p.restitution,
              steps_per_period=10_000, transient_periods=10, measured_periods=2)
    stick = fixed_step_velocity(45.0, zp, p.track_radius * theta_p, static_friction=0.5, **kw)
    slip = fixed_step_velocity(45.0, zp, p.track_radius * theta_p, static_friction=0.4, **kw)
    assert stick > 1e-4 and slip < -5e-5   # the two frictions give opposite directions
    result = model.convey(45.0, 100.0)
    assert result.regime == "sliding" and result.flight_fraction == 0.0
    assert result.mean_velocity == pytest.approx(stick, rel=2e-3)
    assert result.feed_rate == pytest.approx(60.0 * stick / p.part_pitch, rel=2e-3)


def test_track_motion_angle_and_phase_of_straight_line_vibration():
    # In-phase x = 3 z: straight line at atan(1/3) = 18.43 deg, phase 0; anti-phase: -18.43
    # deg, phase 180. Bug caught: the angle of the amplitudes without the phase's sign.
    from feeder_model.conveying.track import track_motion
    inphase = track_motion(1e-4 * cmath.exp(0.7j), 3e-4 * cmath.exp(0.7j))
    assert inphase.vibration_angle_deg == pytest.approx(math.degrees(math.atan(1 / 3)),
                                                        abs=1e-12)
    assert inphase.phase_deg == pytest.approx(0.0, abs=1e-12)
    anti = track_motion(1e-4, -3e-4)
    assert anti.vibration_angle_deg == pytest.approx(-math.degrees(math.atan(1 / 3)),
                                                     abs=1e-12)
    assert anti.phase_deg == 180.0


def test_missing_track_parameter_is_named():
    # Without the track keys the vibration predictions work as before; conveying names the
    # first missing key. Bug caught: an AttributeError/TypeError on None.
    mapping = feeder_model.load("bfv").params.to_mapping()
    del mapping["part_pitch"]
    model = feeder_model.FeederModel.from_mapping(mapping)
    assert model.predict(49.0).accelerations["bowl_vertical"] > 0
    with pytest.raises(ConveyingError, match=r"^part_pitch: missing"):
        model.convey(49.0)


@pytest.mark.parametrize("key, value, fragment", [
    ("static_friction_coefficient", 0.3, "must be >= friction_coefficient"),
    ("restitution", 1.0, "must be in"),
    ("track_angle_deg", -31.0, "must be in"),
    ("friction_coefficient", 0.0, "must be > 0"),
    ("track_radius", -0.1, "must be in"),
])
def test_track_parameters_are_validated_naming_the_key(key, value, fragment):
    # Bug caught: a new key without its ParameterSpec range, or mu_s < mu_k accepted.
    mapping = feeder_model.load("bfv").params.to_mapping()
    mapping[key] = value
    with pytest.raises(FeederConfigError) as error:
        feeder_model.parameters_from_mapping(mapping)
    assert str(error.value).startswith(f"{key}=") and fragment in str(error.value)


@pytest.mark.parametrize("bad", [3, 0, -1, 2.5, True, "200"])
def test_max_cycles_must_be_an_integer_of_at_least_4(bad):
    with pytest.raises(ConveyingError, match="^max_cycles="):
        convey(50.0, 1e-4, 3e-4, track_angle_deg=3.0, friction=0.4, max_cycles=bad)


# ----------------------------------------------------------------------------- runaway
def friction_angle_deg(mu):
    return math.degrees(math.atan(mu))


def test_runaway_just_above_the_friction_angle_with_the_drive_off():
    # No vibration, mu_s = mu_k = 0.4, track 0.05 deg steeper than atan(0.4): a part released
    # at rest slides down for ever at the constant acceleration g (sin a - mu cos a) (closed
    # form of a block on an incline). Bugs caught: no runaway detection (a mean velocity that
    # grows with the run is reported); the criterion against mu_s or with a wrong sign; the
    # acceleration with mu_s, or sin/cos swapped.
    alpha = friction_angle_deg(0.4) + 0.05
    result = convey(50.0, 0.0, 0.0, track_angle_deg=alpha, friction=0.4)
    a = math.radians(alpha)
    assert result.regime == "runaway" and result.runaway
    assert result.mean_velocity is None and result.dimensionless_velocity is None
    assert result.mean_acceleration == pytest.approx(
        -G * (math.sin(a) - 0.4 * math.cos(a)), rel=1e-12)
    assert result.to_dict()["mean_velocity_m_s"] is None
    mirror = convey(50.0, 0.0, 0.0, track_angle_deg=-alpha, friction=0.4)
    assert mirror.regime == "runaway"


def test_no_runaway_just_below_the_friction_angle_or_on_a_steep_track_that_holds():
    # 0.05 deg below atan(mu_k) the part at rest stays at rest (|g sin a| < mu g cos a); with
    # mu_k = 0.4 < tan(25 deg) < mu_s = 0.5 and the drive off static friction holds it: rest,
    # velocity exactly 0. Bugs caught: a runaway flagged from tan a > mu_k alone (the part
    # must be sliding), or from tan a >= mu_k, or a velocity threshold that fires at rest.
    below = convey(50.0, 0.0, 0.0, track_angle_deg=friction_angle_deg(0.4) - 0.05,
                   friction=0.4)
    assert below.regime == "rest" and below.mean_velocity == 0.0
    assert below.mean_acceleration is None
    held = convey(50.0, 0.0, 0.0, track_angle_deg=25.0, friction=0.4, static_friction=0.5)
    assert held.regime == "rest" and held.mean_velocity == 0.0


def test_runaway_of_a_vibrated_part_agrees_with_the_fixed_step_reference():
    # BFV at 50 Hz on a 25 deg track (mu_k 0.4 < tan 25 deg, throw number 0.86: always in
    # contact). The independent Moreau-Jean stepper's mean velocity over periods 30-42 and
    # 60-72 differs by the closed-form mean acceleration -g (sin a - mu_k cos a) times the
    # 30 periods between them (the vibration only adds a bounded oscillation), and the solver
    # says runaway with that acceleration. Bugs caught: the vibration's mean friction taken
    # as mu_s or as anything but mu_k g cos a; a bound B too large to be reached (never
    # detected) or a detection on a part that still stops.
    model = feeder_model.load("bfv", {"track_angle_deg": 25.0})
    p = model.params
    prediction = model.predict(50.0)
    _, _, zp, theta_p = prediction.response
    kwargs = dict(track_angle_deg=25.0, friction=p.friction_coefficient,
                  static_friction=p.static_friction_coefficient, restitution=p.restitution)
    result = convey(50.0, zp, p.track_radius * theta_p, **kwargs)
    a = math.radians(25.0)
    closed_form = -G * (math.sin(a) - p.friction_coefficient * math.cos(a))
    assert result.regime == "runaway" and result.mean_velocity is None
    assert result.mean_acceleration == pytest.approx(closed_form, rel=1e-12)
    early = fixed_step_velocity(50.0, zp, p.track_radius * theta_p, steps_per_period=4000,
                                transient_periods=30, measured_periods=12, **kwargs)
    late = fixed_step_velocity(50.0, zp, p.track_radius * theta_p, steps_per_period=4000,
                               transient_periods=60, measured_periods=12, **kwargs)
    assert (late - early) / (30 / 50.0) == pytest.approx(closed_form, rel=1e-6)


@pytest.mark.parametrize("alpha", [30.0, -30.0, 27.0, 26.0])
def test_hopping_and_sliding_runaways_of_the_issue_are_recognised(alpha):
    # The issue's cases (BFV 50 Hz, 325 N; at -30 deg the part hops, throw number 5.6): no
    # number for the velocity or the feed rate, in the API and in the JSON. Bug caught: the
    # bound on the landing speed missing, so a hopping runaway is never proven and a
    # growing "mean velocity" is reported (-45331.9 mm/s before the fix).
    feed = feeder_model.load("bfv", {"track_angle_deg": alpha}).convey(50.0)
    assert feed.regime == "runaway"
    assert feed.mean_velocity is None and feed.feed_rate is None
    data = feed.to_dict()
    assert data["mean_velocity_m_s"] is None and data["feed_rate_parts_per_min"] is None


# ----------------------------------------------------------------------------- edge cases by hand
def test_track_motion_of_one_axis_and_of_signed_zeros():
    # Hand values. Pure tangential (z = 0): phase 0 (undefined, reported 0), angle 0; pure
    # vertical (x = 0): angle 90 deg; x = 2i z: x leads by 90 deg; x = -i z: lags by 90; the
    # anti-phase x = -3 z written with negative zero imaginary parts (cmath.phase gives
    # -180) is reported +180, and x = -0.0 - 0.0i (atan2 gives -180 deg, half: -90) is 90 deg.
    # Bugs caught: a zero test with ``and`` (a division by zero) or against 1, the -180 deg
    # phase kept, the -90 deg vibration angle not folded into (-90, 90] or folded wrongly.
    from feeder_model.conveying.track import track_motion
    tangential_only = track_motion(0.0, 3e-4)
    assert (tangential_only.phase_deg, tangential_only.vibration_angle_deg) == (0.0, 0.0)
    assert tangential_only.tangential_m == 3e-4 and tangential_only.vertical_m == 0.0
    vertical_only = track_motion(2e-4, 0.0)
    assert (vertical_only.phase_deg, vertical_only.vibration_angle_deg) == (0.0, 90.0)
    assert track_motion(1.0, 2j).phase_deg == pytest.approx(90.0, abs=1e-12)
    assert track_motion(1j, 1.0).phase_deg == pytest.approx(-90.0, abs=1e-12)
    assert track_motion(complex(1e-4, -0.0), complex(-3e-4, -0.0)).phase_deg == 180.0
    assert track_motion(2e-4, complex(-0.0, -0.0)).vibration_angle_deg == 90.0


def test_track_axes_of_a_level_track_and_the_throw_number_by_hand():
    # Level track (alpha = 0, not the mirror helix): u_t = x, u_n = z. Throw number at 50 Hz,
    # |u_n| = 1e-4 m on a 30 deg track: (2 pi 50)^2 1e-4 / (9.80665 cos 30 deg) = 1.16212.
    # Bugs caught: the mirror (x -> -x) applied at alpha = 0, g / cos instead of g cos.
    from feeder_model.conveying.track import throw_number
    assert track_axes(1e-4, 3e-4, 0.0) == (3e-4, 1e-4)
    assert throw_number(50.0, 1e-4, 30.0) == pytest.approx(
        (2 * math.pi * 50.0) ** 2 * 1e-4 / (9.80665 * math.cos(math.radians(30.0))), rel=1e-12)
    assert throw_number(50.0, 1e-4, 30.0) == pytest.approx(1.16212, rel=1e-5)


def test_onset_factors_of_small_limits_and_amplitudes():
    # The factor k = limit / amplitude (hand): backward slip with mu_s = 0.1 on 3 deg has a
    # small positive limit g (0.1 cos 3 - sin 3) = 0.4661 m/s^2; with mu_s = 0.04 < tan 3 deg
    # the part slides back at once (factor 0); a tiny normal motion (w^2 |u_n| = 0.0987 m/s^2)
    # hops at k = g cos 3 / 0.0987 = 99.25; no normal motion never hops (inf).
    # Bugs caught: limits below 1 m/s^2 or amplitudes below 1 m/s^2 treated as zero, the
    # immediate onset reported as 1, a division by a zero amplitude.
    a = math.radians(3.0)
    w2 = (2 * math.pi * 50.0) ** 2
    slow = onsets(50.0, 1e-6, 0.0, 3.0, 0.1)
    assert slow.backward_slip == pytest.approx(G * (0.1 * math.cos(a) - math.sin(a)) / (w2 * 1e-6),
                                               rel=1e-12)
    assert slow.backward_slip == pytest.approx(0.46608 / 0.098696, rel=1e-4)
    assert slow.hop == math.inf
    assert onsets(50.0, 1e-6, 0.0, 3.0, 0.04).backward_slip == 0.0
    tiny = onsets(50.0, 0.0, 1e-6, 3.0, 0.5)
    assert tiny.hop == pytest.approx(G * math.cos(a) / (w2 * 1e-6), rel=1e-12)
    assert tiny.hop == pytest.approx(99.25, rel=1e-3)


# ----------------------------------------------------------------------------- the solver's parts
# The helpers of the event-driven solver against hand values and closed forms: each of them
# is exact by construction, so a plausible slip in one (an operator, a coefficient, an index)
# moves the velocities above by less than their tolerances but fails here.
def exact_series(d):
    """``(d^2/2 - 1 + cos d, d - sin d, 1 - cos d, sin d)`` from their Taylor series summed in
    exact rational arithmetic (the float ``d`` taken exactly), rounded once at the end."""
    x = Fraction(d)
    c4 = s3 = c2 = sd = Fraction(0)
    term = x   # x^n / n!, n = 1, 2, ...
    for n in range(1, 80):
        sign = -1 if (n // 2) % 2 else 1   # (-1)^k of the term x^(2k) or x^(2k+1)
        if n % 2:   # sin x = sum (-1)^k x^(2k+1) / (2k+1)!; x - sin x from k = 1
            sd += sign * term
            if n >= 3:
                s3 -= sign * term
        else:       # 1 - cos x = -sum_{k>=1} (-1)^k x^(2k) / (2k)!; the c4 form from k = 2
            c2 -= sign * term
            if n >= 4:
                c4 += sign * term
        term = term * x / (n + 1)
    return float(c4), float(s3), float(c2), float(sd)


def assert_relative(got, expected, rel):
    assert abs(got - expected) <= rel * abs(expected), (got, expected)


@pytest.mark.parametrize("d", [0.0, 1e-8, 1e-4, 0.01, 0.1, 0.15, 0.19, 0.199, 0.1999999, 0.2,
                               math.nextafter(0.2, 1.0), 0.201, 0.25, 0.5, 0.9, 1.0, 1.19,
                               1.2, 1.21, 2.0, 3.0, 5.0])
def test_closed_form_terms_match_their_exact_series(d):
    # The phases' closed form uses (d^2/2 - 1 + cos d, d - sin d, 1 - cos d, sin d); below
    # d = 0.2 the first two come from a truncated series (no cancellation), above it from
    # sin/cos. Both must agree with the exact series to 1e-12 relative on either side of the
    # branch point and at the series' edge. Bugs caught: a wrong series coefficient (1/25,
    # 1/721, 1/40321, ... or a + for a -), the branch point moved up (the truncated series at
    # d = 1 is 5e-8 off), a term dropped from the direct form.
    got = conveying._c4_s3(d)
    expected = exact_series(d)
    for value, reference in zip(got, expected):
        assert_relative(value, reference, 1e-12)


def test_normal_force_of_a_part_in_contact():
    # N = m (g cos a + u_n''), u_n = Re(n e^{i tau}) g / w^2, so N / (m g) = cos a - Re(n e^{i tau})
    # (hand values at four phases of an out-of-phase normal motion). Bugs caught: the track's
    # acceleration added instead of subtracted, the phase with the wrong sign or doubled.
    a = math.radians(3.0)
    n = 0.8 * cmath.exp(0.6j)
    track = conveying._Track(0.3, n, math.sin(a), math.cos(a), 0.4, 0.5, 0.2)
    for phase in (0.5, 1.1, 2.5, 4.0):
        assert track.normal_force(phase) == pytest.approx(
            math.cos(a) - 0.8 * math.cos(phase + 0.6), rel=1e-14, abs=1e-15)


def section(v, h=0.0, h1=0.0, s=0.0, times=(0.0, 0.0, 0.0), mode=conveying._FLIGHT):
    """A Poincare-section record (mode, sigma, s, s', h, h', t_flight, t_slide, t_back)."""
    return (mode, 0, s, v, h, h1) + tuple(times)


def test_section_distance_is_the_sum_of_the_state_differences():
    # |ds'| + |dh| + |dh'| by hand (0.5 + 0.25 + 2.0). Bug caught: a difference subtracted
    # (states differing only in their normal velocity called a repeat).
    assert conveying._distance(section(1.0, 2.0, 3.0), section(0.5, 2.25, 1.0)) == 2.75
    assert conveying._distance(section(1.0, 2.0, 3.0), section(1.0, 2.0, 5.0)) == 2.0


def test_averages_over_a_two_period_orbit_by_hand():
    # Section k holds the part's position at it and the times spent in flight, sliding and
    # sliding back in the period ending there; from section 1 to section 3 (two periods,
    # 4 pi): velocity (4 - 1) / 4 pi, fractions of sections 2 and 3 only. Bugs caught: the
    # span starting a section early or ending one late, the period multiplied where it
    # divides.
    records = [section(0.0, s=0.0, times=(0.1, 0.2, 0.05)),
               section(0.0, s=1.0, times=(0.3, 0.4, 0.1)),
               section(0.0, s=2.5, times=(0.5, 0.25, 0.125)),
               section(0.0, s=4.0, times=(0.75, 0.5, 0.25)),
               section(0.0, s=9.0, times=(1.0, 1.0, 1.0))]
    total = 4 * math.pi
    assert conveying._averages(records, 1, 2) == pytest.approx(
        (3.0 / total, 1.25 / total, 0.75 / total, 0.375 / total, 2, 1), rel=1e-15)


def converging(*values):
    return [section(v) for v in values]


def test_a_repeat_still_closing_in_on_a_shorter_period_is_recognised():
    # _still_converging(records, k, p): a repeat after p periods is a transient if, for a q
    # dividing p, the q-distance at k shrank below half of what it was p periods earlier.
    # Oscillating approach to a period-1 orbit with multiplier -0.6 (1-distance shrinks by
    # 0.36 every 2 periods): a 2-repeat at k = 4 (and already at k = 3, the first k with
    # p + q records before it) is still converging. Bugs caught: q = 1 left out of the
    # divisors, every q skipped, the earlier distance taken one section later (ratio 0.6 >
    # 1/2: missed), a comparison needing one record more than there is, the answer inverted.
    records = converging(*[(-0.6) ** i for i in range(5)])
    assert conveying._still_converging(records, 4, 2) is True
    assert conveying._still_converging(records[:4], 3, 2) is True
    # Closing in on period 3 over a 9-repeat: 3 divides 9, 2 (between them) does not.
    # Bug caught: the search stopping at the first non-divisor.
    phases = {1: 3.0, 2: 5.0}
    records = converging(*[phases.get(i % 3, 0.5 ** (i // 3)) for i in range(13)])
    assert conveying._still_converging(records, 12, 9) is True


def test_a_true_or_an_untestable_repeat_is_not_still_converging():
    # A period-2 orbit keeps its 1-distance (0.25 then 0.25); a standstill keeps a zero
    # distance (nothing shrank); a 3-repeat whose 2-distance shrank is not closing in on
    # period 2 (2 does not divide 3); a 4-repeat at k = 4 has no record p + q sections back
    # to compare with. Bugs caught: 0.5 / before for 0.5 * before, <= (a standstill called
    # converging: a steady state of zero distances never accepted), non-divisors tested,
    # records read from the end of the list by a negative index.
    period_two = converging(0.25, 0.5, 0.25, 0.5, 0.25)
    assert conveying._still_converging(period_two, 4, 2) is False
    standstill = converging(0.5, 0.5, 0.5, 0.5, 0.5)
    assert conveying._still_converging(standstill, 4, 2) is False
    not_a_divisor = converging(0.0, 1.0, 2.0, 1.9, 1.0, 2.0)
    assert conveying._still_converging(not_a_divisor, 5, 3) is False
    too_early = converging(0.0, 5.0, 0.125, 1.0, 0.0)
    assert conveying._still_converging(too_early, 4, 4) is False


def still_track(alpha_deg=0.0, n=0.0, mu=0.5, e=0.5):
    """A track (units g / w^2) with no tangential motion and normal motion ``n`` at angle
    alpha, mu_s = mu_k = mu."""
    a = math.radians(alpha_deg)
    return conveying._Track(0.0, n, math.sin(a), math.cos(a), mu, mu, e)


def test_landing_impulse_by_hand():
    # Newton: rebound h' = -e v_n; Coulomb-bounded tangential impulse mu_k (1 + e) |v_n|,
    # never reversing the slide. Level still track, mu_k = 0.5:
    # e = 0.5, s' = 1.0, v_n = -0.5: rebound 0.25 (a flight of 0.5 rad), s' = 1 - 0.375;
    # e = 0, s' = +-0.5, v_n = -0.25: slide on at s' = +-0.375 in contact (h = h' = 0);
    # e = 0, s' = 0.1, v_n = -0.5: the impulse 0.25 stops the part: stuck, at rest;
    # a touch while moving away from the track (h' = +0.25) exchanges no impulse.
    # Bugs caught: the approach velocity clipped at 1 instead of 0, a part at s' = 1 exactly
    # taken as at rest, the slide's sign from s' > 1, a part in contact left with h or h' of
    # 1 (its runaway test and section states shifted).
    bouncy, plastic = still_track(e=0.5), still_track(e=0.0)
    mode, _, s1, h, h1 = conveying._land(bouncy, 0.3, 1.0, -0.5)
    assert (mode, s1, h, h1) == (conveying._FLIGHT, 0.625, 0.0, 0.25)
    assert conveying._land(plastic, 0.3, 0.5, -0.25) == (conveying._SLIDE, 1, 0.375, 0.0, 0.0)
    assert conveying._land(plastic, 0.3, -0.5, -0.25) == (conveying._SLIDE, -1, -0.375, 0.0,
                                                          0.0)
    assert conveying._land(plastic, 0.3, 0.1, -0.5) == (conveying._STICK, 0, 0.0, 0.0, 0.0)
    assert conveying._land(bouncy, 0.3, 0.5, 0.25) == (conveying._SLIDE, 1, 0.5, 0.0, 0.0)


def test_chatter_ends_below_the_chatter_phase():
    # On a track without normal motion a rebound at h' = r flies for exactly 2 r / cos(a)
    # (ballistic under g cos a). A rebound that would fly for less than CHATTER_PHASE ends
    # the chatter (the part slides on in contact), one that flies for 1.1 CHATTER_PHASE (or
    # exactly CHATTER_PHASE: "less than") flies. Bugs caught: the flight time from 3 r, from
    # 2 / r, or with N in the denominator; the test made only above N = m g; <= for <.
    chatter = conveying.CHATTER_PHASE
    incline = still_track(alpha_deg=30.0, e=0.5)
    ca = math.cos(math.radians(30.0))
    for flight, expected in ((0.9, conveying._SLIDE), (1.1, conveying._FLIGHT)):
        v_normal = -flight * chatter * ca   # rebound e |v| = flight * chatter * ca / 2
        mode, _, s1, h, h1 = conveying._land(incline, 1.0, 0.25, v_normal)
        assert mode == expected, flight
        assert h1 == (0.0 if expected == conveying._SLIDE else pytest.approx(-0.5 * v_normal))
    level = still_track(e=0.5)
    assert conveying._land(level, 1.0, 0.25, -chatter)[0] == conveying._FLIGHT


def test_plastic_landing_at_zero_and_at_negative_normal_force():
    # Gamma = 1 exactly (n = 1, level track): at phase 0 N = m g (1 - cos tau) touches 0 and
    # is positive on both sides: a plastic landing then stays on the track, sliding on. At
    # Gamma = 2, phase 0, N = -m g: the track falls away faster than g and the part leaves it
    # at once, keeping its tangential velocity after the impulse (0.75 - 0.5 * 0.5).
    # Bugs caught: a landing with no rebound sent into flight when N = 0 (an endless loop of
    # zero-length flights), the falling track missed when the part still slides.
    touching = still_track(n=1.0, e=0.0)
    assert conveying._land(touching, 0.0, 0.5, -0.25) == (conveying._SLIDE, 1, 0.375, 0.0, 0.0)
    falling = still_track(n=2.0, e=0.0)
    mode, _, s1, h, h1 = conveying._land(falling, 0.0, 0.75, -0.5)
    assert (mode, s1, h, h1) == (conveying._FLIGHT, 0.5, 0.0, 0.0)


# ----------------------------------------------------------------------------- the feeder's track
def without(*keys):
    """BFV's parameters without the given keys."""
    mapping = feeder_model.load("bfv").params.to_mapping()
    for key in keys:
        del mapping[key]
    return feeder_model.FeederModel.from_mapping(mapping).params


def test_track_parameters_defaults_of_the_params_reference():
    # The params reference: track_angle_deg "default 0, level", static_friction_coefficient
    # "default friction_coefficient", restitution "(default 0)"; given values pass through.
    # Bugs caught: a default of 1 (a 1 deg track, a fully elastic landing), None passed on
    # (convey then refuses track_angle_deg=None), mu_s left unset.
    bare = conveying.track_parameters(
        without("track_angle_deg", "static_friction_coefficient", "restitution"))
    assert bare == conveying.TrackParameters(radius=0.1605, angle_deg=0.0, friction=0.4,
                                             static_friction=0.4, restitution=0.0,
                                             part_pitch=0.025)
    p = feeder_model.load("bfv").params
    given = conveying.track_parameters(p)
    assert (given.angle_deg, given.static_friction, given.restitution) == (
        p.track_angle_deg, p.static_friction_coefficient, p.restitution) == (3.0, 0.5, 0.2)


@pytest.mark.parametrize("key, unit", [("part_pitch", ", m"), ("friction_coefficient", "")])
def test_missing_track_key_message_names_key_description_and_unit(key, unit):
    # One line: the key, what it is with its unit (none for a dimensionless coefficient), how
    # to set it. Bugs caught: the unit dropped, "None" or a stray ", " in the text.
    from feeder_model.core.parameters import SPECS_BY_NAME
    with pytest.raises(ConveyingError) as error:
        conveying.track_parameters(without(key))
    assert str(error.value) == (
        f"{key}: missing, required for conveying ({SPECS_BY_NAME[key].description}{unit}); "
        f"set it in the params file or with --set {key}=VALUE")


def test_convey_feeder_reports_its_drive_and_passes_max_cycles_on():
    # The FeedResult names the drive it was computed at (the requested frequency and force,
    # the preset's 325 N by default), and max_cycles bounds the periods simulated: transient
    # plus period cycles of a run capped at 4 cannot exceed 4 (BFV at 52 Hz hops for 30
    # cycles before a period-7 orbit at the default cap). Bugs caught: the drive fields left
    # empty, max_cycles dropped on the way to convey (the node's bounded answer time lost).
    model = feeder_model.load("bfv")
    feed = conveying.convey_feeder(model, 45.0, 100.0)
    assert (feed.frequency_hz, feed.magnet_force_n) == (45.0, 100.0)
    assert (feed.to_dict()["frequency_hz"], feed.to_dict()["magnet_force_n"]) == (45.0, 100.0)
    assert conveying.convey_feeder(model, 45.0).magnet_force_n == 325.0
    capped = conveying.convey_feeder(model, 52.0, max_cycles=4).conveying
    assert capped.transient_cycles + capped.period_cycles <= 4


def test_conveying_result_json_has_every_field_with_its_unit():
    # The JSON form: one key per dataclass field, named with its SI unit where it has one
    # (mean_velocity_m_s, mean_acceleration_m_s2), the values unchanged; a runaway's velocity
    # is JSON null and its acceleration a number. Bugs caught: a key misspelt or renamed
    # (the CLI's and the node's consumers read these names).
    result = conveying.ConveyingResult(
        frequency_hz=50.0, mean_velocity=0.0125, regime="hopping", throw_number=1.5,
        flight_fraction=0.25, slide_fraction=0.5, backward_slide_fraction=0.125,
        period_cycles=2, transient_cycles=7)
    units = {"mean_velocity": "mean_velocity_m_s", "mean_acceleration": "mean_acceleration_m_s2"}
    expected = {units.get(f.name, f.name): getattr(result, f.name)
                for f in dataclasses.fields(result)}
    assert result.to_dict() == expected
    assert expected == {"frequency_hz": 50.0, "mean_velocity_m_s": 0.0125, "regime": "hopping",
                        "throw_number": 1.5, "flight_fraction": 0.25, "slide_fraction": 0.5,
                        "backward_slide_fraction": 0.125, "period_cycles": 2,
                        "transient_cycles": 7, "mean_acceleration_m_s2": None}
    runaway = dataclasses.replace(result, mean_velocity=None, regime="runaway",
                                  period_cycles=0, mean_acceleration=-1.25)
    text = json.loads(json.dumps(runaway.to_dict()))
    assert text["mean_velocity_m_s"] is None and text["mean_acceleration_m_s2"] == -1.25
    assert text["regime"] == "runaway"


# ----------------------------------------------------------------------------- messages and limits
@pytest.mark.parametrize("changes, message", [
    (dict(track_angle_deg="3"), "track_angle_deg='3': must be a number, got str"),
    (dict(friction=10 ** 400), f"friction={10 ** 400!r}: too large to be a number"),
    (dict(frequency_hz=math.nan), "frequency_hz=nan: must be finite"),
    (dict(track_angle_deg=31.0), "track_angle_deg=31.0: must be in [-30, 30]"),
    (dict(friction=0.0), "friction=0.0: must be in (0, 1e+06]"),
    (dict(restitution=1.0), "restitution=1.0: must be in [0, 1)"),
    (dict(static_friction=0.0), "static_friction=0.0: must be in (0, 1e+06]"),
    (dict(vertical="1e-4"), "vertical='1e-4': must be a complex amplitude (m), got str"),
    (dict(vertical=10 ** 400), f"vertical={10 ** 400!r}: must be a complex amplitude (m)"),
    (dict(tangential=complex(math.nan, 0)), "tangential=(nan+0j): must be finite"),
    # (2 pi 50 Hz)^2 * 1 m / g = 1.01e4 g on a level track (along = x, normal = z)
    (dict(tangential=1.0), "tangential=1.0: track acceleration 1.01e+04 g is beyond the "
                           "model's range (<= 1000 g)"),
    (dict(vertical=1.0), "vertical=1.0: track acceleration 1.01e+04 g is beyond the model's "
                         "range (<= 1000 g)"),
])
def test_bad_value_messages_name_the_value_and_the_reason(changes, message):
    # The whole one-line message: the argument, the value given, the reason with the range in
    # interval notation (open or closed ends). Bugs caught: the value or the reason lost
    # (None in the text), a reason in capitals or a mangled bracket, the other amplitude's
    # value in the message, a TypeError instead of the message.
    kw = dict(frequency_hz=50.0, vertical=1e-4, tangential=3e-4, track_angle_deg=0.0,
              friction=0.4)
    kw.update(changes)
    with pytest.raises(ConveyingError) as error:
        convey(kw.pop("frequency_hz"), kw.pop("vertical"), kw.pop("tangential"), **kw)
    assert str(error.value) == message


@pytest.mark.parametrize("c1, c2, c3, m4", [
    (1.0, -1.0, 0.0, 24.0), (1e-3, 2.0, -3.0, 0.5), (2.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, -2.0, 5.0), (0.0, 0.5, 0.0, 1e-3), (0.0, 0.0, 1.0, 3.0),
    # t^2 - t^3 - t^4 > 0 only below t = 0.618 (a delay 0.25 x c2 x (...) would be 1.0);
    # c3 t^3 / 6 - t^4 / 24 with 2 c3 / m4 = 2: the delay capped at 1 rad (the m4 bound's range)
    (0.0, 2.0, -6.0, 24.0), (0.0, 0.0, 1.0, 1.0)])
def test_safe_start_is_a_delay_on_which_the_lower_bound_stays_positive(c1, c2, c3, m4):
    # _safe_start(c1, c2, c3, m4): a delay 0 < d <= 1 on which
    # c1 t + c2 t^2/2 + c3 t^3/6 - m4 t^4/24 > 0 (checked on 200 points of (0, d]), the
    # first non-zero coefficient positive. Bug caught: the m4 term added with the wrong sign
    # (a step beyond the root: a missed landing or slide stop; here a negative delay).
    d = conveying._safe_start(c1, c2, c3, m4)
    assert 0.0 < d <= 1.0
    for j in range(1, 201):
        t = d * j / 200
        assert c1 * t + c2 * t * t / 2 + c3 * t ** 3 / 6 - m4 * t ** 4 / 24 > 0.0


@pytest.mark.parametrize("c1, c2, c3", [(-1.0, 5.0, 5.0), (0.0, -1.0, 5.0), (0.0, 0.0, -1.0),
                                        (0.0, 0.0, 0.0)])
def test_safe_start_is_zero_when_the_function_does_not_become_positive(c1, c2, c3):
    # First non-zero coefficient negative (or none): no phase starts. Bug caught: a default
    # delay returned (a flight or slide started that the part never makes).
    assert conveying._safe_start(c1, c2, c3, 1.0) == 0.0


def test_contact_mode_of_a_part_at_rest():
    # By hand (units g): level still track: stuck. Tangential amplitude 2 at phase 0: the
    # track accelerates by -2 g (towards -s), the part's inertia 2 m g beats friction
    # 0.5 m g: it slides forward; with -2 backward; on a still 30 deg track with
    # mu_s = 0.5 < tan 30 deg it slides back at once; Gamma = 2 at phase 0 (N = -m g) it flies.
    # Bugs caught: a slip test read at the wrong delay (backward slip never found: the part
    # left stuck), forward and backward swapped.
    level = still_track()
    assert level.contact_mode(0.0) == (conveying._STICK, 0)
    forward = conveying._Track(2.0, 0.0, 0.0, 1.0, 0.5, 0.5, 0.0)
    assert forward.contact_mode(0.0) == (conveying._SLIDE, 1)
    backward = conveying._Track(-2.0, 0.0, 0.0, 1.0, 0.5, 0.5, 0.0)
    assert backward.contact_mode(0.0) == (conveying._SLIDE, -1)
    assert still_track(alpha_deg=30.0).contact_mode(1.0) == (conveying._SLIDE, -1)
    assert still_track(n=2.0).contact_mode(0.0)[0] == conveying._FLIGHT


@pytest.mark.parametrize("e", [0.0, 0.3])
def test_runaway_bound_from_its_energy_argument(e):
    # runaway_speed: B0 = |W| - Im W + mu_k H, W = x - mu_k n, H = 2 |n| + e L, L the
    # landing speed solving L = |n| + sqrt((|n| + e L)^2 + 4 ca |n|) (energy of a flight;
    # solved here with brentq, not the quadratic the code uses). Without lift-off
    # (|n| <= cos a) H = 0; not steeper than the friction angle: None.
    # Bugs caught: a wrong coefficient in the quadratic's root (2 + e, / (1 + e), 5 ca), the
    # normal term subtracted (a bound too small: a part that still stops called a runaway).
    a = math.radians(30.0)
    sa, ca, mu = math.sin(a), math.cos(a), 0.4
    x, n = 0.3 + 0.2j, 1.8 * cmath.exp(0.5j)
    w = x - mu * n
    r = abs(n)
    landing = brentq(lambda v: v - r - math.sqrt((r + e * v) ** 2 + 4 * ca * r), 0.0, 1e3,
                     xtol=1e-15)
    expected = abs(w) - w.imag + mu * (2 * r + e * landing)
    assert conveying.runaway_speed(x, n, sa, ca, mu, e) == pytest.approx(expected, rel=1e-12)
    low = 0.5 * ca * cmath.exp(0.5j)
    w_low = x - mu * low
    assert conveying.runaway_speed(x, low, sa, ca, mu, e) == pytest.approx(
        abs(w_low) - w_low.imag, rel=1e-12)
    assert conveying.runaway_speed(x, n, sa, ca, 0.6, e) is None   # tan 30 deg < 0.6


def test_runaway_of_a_still_part_is_proven_at_the_first_section():
    # Drive off, 0.05 deg steeper than atan(mu_k): the part released at rest slides down the
    # whole first period; without vibration the bound B is 0, so the first section proves
    # the runaway: transient 0, the period's fractions all sliding down, no flight, throw
    # number 0, no period. Bugs caught: the part not starting at rest (proof a period late),
    # None for the throw number or the fractions of a runaway.
    alpha = friction_angle_deg(0.4) + 0.05
    result = convey(50.0, 0.0, 0.0, track_angle_deg=alpha, friction=0.4)
    assert result.regime == "runaway"
    assert (result.throw_number, result.flight_fraction, result.period_cycles,
            result.transient_cycles) == (0.0, 0.0, 0, 0)
    assert result.slide_fraction == pytest.approx(1.0, rel=1e-12)
    assert result.backward_slide_fraction == pytest.approx(1.0, rel=1e-12)


# ----------------------------------------------------------------------------- runs cut short
def bfv_track_motion(frequency_hz):
    """BFV's track motion at a frequency (325 N) and its track keywords for convey."""
    model = feeder_model.load("bfv")
    p = model.params
    _, _, zp, theta_p = model.predict(frequency_hz).response
    kw = dict(track_angle_deg=p.track_angle_deg, friction=p.friction_coefficient,
              static_friction=p.static_friction_coefficient, restitution=p.restitution)
    return zp, p.track_radius * theta_p, kw


@pytest.mark.parametrize("max_cycles", [4, 8])
def test_a_capped_run_reports_the_mean_of_the_second_half_of_its_periods(max_cycles):
    # BFV at 52 Hz (throw number 5.7, bouncing): capped at 4 or 8 periods from rest, the
    # velocity is the mean over the last half of them (convey's max_cycles): the independent
    # fixed-step (Moreau-Jean) run from rest over the same periods agrees to 1e-3 (2e-5 and
    # 5e-5 at 10^4 steps per period). Bugs caught: periods counted twice (the mean of the
    # wrong periods), the mean over the last two thirds, max_cycles not reaching the run.
    zp, tangential, kw = bfv_track_motion(52.0)
    result = convey(52.0, zp, tangential, max_cycles=max_cycles, **kw)
    half = max_cycles // 2
    reference = fixed_step_velocity(52.0, zp, tangential, steps_per_period=10_000,
                                    transient_periods=max_cycles - half,
                                    measured_periods=half, **kw)
    assert result.mean_velocity == pytest.approx(reference, rel=1e-3)


def test_a_capped_run_ending_on_an_extrapolation_still_reports_the_part_sliding():
    # The sliding case of the convergence tests (the part slides all the time) capped at 5
    # periods: the last one used to extrapolate the state (Aitken) and empty the records,
    # so the run reported "rest" at 0 m/s (and the same at 7 periods at BFV 49.5 Hz).
    # Expected: sliding the whole period, up the track at the fixed-step (Moreau-Jean)
    # steady velocity to 1e-3 (the extrapolated state is within 2e-5 of the steady state).
    (vertical, tangential), kw = CONVERGENCE_CASES["sliding"]
    result = convey(50.0, vertical, tangential, max_cycles=5, **kw)
    assert result.regime == "sliding"
    assert result.slide_fraction == pytest.approx(1.0, rel=1e-12)
    reference = fixed_step_velocity(50.0, vertical, tangential, steps_per_period=10_000,
                                    transient_periods=20, measured_periods=1, **kw)
    assert result.mean_velocity == pytest.approx(reference, rel=1e-3)


def test_the_event_guard_ends_a_run(monkeypatch):
    # MAX_EVENTS guards against a grazing loop: past it the run ends at the next section
    # with the mean of what was run. With 30 events BFV at 52 Hz (several events a period)
    # can simulate at most 31 periods, so transient plus period cycles <= 31 (its steady
    # state is found only after 37). Bug caught: the event count reset or counted down (the
    # guard never fires: a grazing case hangs a node that must answer).
    monkeypatch.setattr(conveying, "MAX_EVENTS", 30)
    zp, tangential, kw = bfv_track_motion(52.0)
    result = convey(52.0, zp, tangential, **kw)
    assert result.period_cycles + result.transient_cycles <= 31
    assert result.mean_velocity is not None


# ----------------------------------------------------------------------------- long flights
def test_two_period_flight_plateau_and_its_period_doubling():
    # Plastic bouncing (e = 0, mu -> inf) with flights of n periods: take-off where
    # Gamma cos(phi) = n pi (the part returns to the track n periods later), landing while
    # the track falls faster than g (Gamma sin(phi) > 1, from Gamma > sqrt(1 + n^2 pi^2)),
    # velocity v w / (g cos a) = n pi (cot psi - tan a), multiplier 1 - sqrt(Gamma^2 -
    # n^2 pi^2): for n = 2 stable from Gamma = 6.36 to sqrt(4 + 4 pi^2) = 6.59, then period
    # doubling (a period of 4). Bug caught: the height of a flight that spans a whole period
    # restarted from 0 at the section (the flight state across two sections lost).
    check_flight_plateau(2, (6.4, 6.5), 6.6)


def test_a_grazing_touch_of_the_slip_limit_starts_no_slide():
    # Level track, pure tangential vibration of 0.51 g (units g / w^2: x = 0.5 + 1.5e-14
    # + 0.1 i), mu = 0.5: at phase 0 the forward slip function is +1.5e-14 (rounding level)
    # and falling, so the part must not slide then (it slides later in the period, forward
    # and back). By the mirror symmetry of the motion (x e^{i(tau + pi)} = -x e^{i tau}) the
    # steady state slides as long forward as back and conveys nothing.
    # Bugs caught: the grazing branch failing (a TypeError) or leaving the run (None).
    x = complex(0.5 + 1.5e-14, 0.1)
    track = conveying._Track(x, 0.0, 0.0, 1.0, 0.5, 0.5, 0.0)
    assert track.contact_mode(0.0) == (conveying._SLIDE, 1)   # by the rounding-level margin
    velocity, flight, slide, backward, period, _ = conveying._steady_state(track, 200)
    assert abs(velocity) < 1e-12 and flight == 0.0 and period == 1
    assert slide > 0.1 and backward == pytest.approx(slide / 2, rel=1e-9)


# ----------------------------------------------------------------------------- roots
def test_next_upcrossing_by_hand():
    # c + Re(w e^{i tau}) with c = -0.5, w = e^{0.4 i}: cos(tau + 0.4) = 0.5 rising at
    # tau + 0.4 = -pi/3 (mod 2 pi), i.e. tau = 5 pi / 3 - 0.4; from phase 1.0 (or 2.0) the
    # delay is 5 pi / 3 - 1.4 (- 2.4). Positive already (phases 0 and 5.5: cos(0.4) and
    # cos(5.9) > 0.5): 0; exactly at the rising zero: 0; never above the constant
    # (c = -1.5): inf; no sinusoid, c < 0: inf.
    # Bugs caught: the falling zero (+acos) taken, the phase not subtracted, a delay not
    # wrapped into [0, 2 pi), a rising zero counted as not yet positive.
    w = cmath.exp(0.4j)
    rising = 5 * math.pi / 3 - 0.4
    assert conveying._next_upcrossing(-0.5, w, 1.0) == pytest.approx(rising - 1.0, rel=1e-13)
    assert conveying._next_upcrossing(-0.5, w, 2.0) == pytest.approx(rising - 2.0, rel=1e-13)
    assert conveying._next_upcrossing(-0.5, w, 0.0) == 0.0
    assert conveying._next_upcrossing(-0.5, w, 5.5) == 0.0
    assert conveying._next_upcrossing(-0.5, w, rising) == 0.0
    assert conveying._next_upcrossing(-1.5, w, 1.0) == math.inf
    assert conveying._next_upcrossing(-0.5, 0j, 1.0) == math.inf


def closed_form(y0, y1, a0, r, i, d):
    """y(d) = y0 + y1 d + a0 d^2/2 - r (d^2/2 - 1 + cos d) - i (d - sin d), written out."""
    return y0 + y1 * d + a0 * d * d / 2 - r * (d * d / 2 - 1 + math.cos(d)) - i * (d - math.sin(d))


def closed_form_slope(y1, a0, r, i, d):
    return y1 + a0 * d - r * (d - math.sin(d)) - i * (1 - math.cos(d))


def test_first_root_of_a_flight_and_of_a_slide_against_brentq():
    # A flight from the track at h' = 0.3 under -1 + Re(0.6 e^{i(tau + 0.5)}) (units g / w^2)
    # lands at the first root of h; a slide at s' = 0.4 decelerating under
    # -0.7 + Re(0.5 e^{i(tau + 1)}) stops at the first root of s'. Expected: brentq on the
    # written-out closed form, bracketed by a scan, to 1e-12. Bugs caught: a safeguarded step
    # that jumps over the root (a later root) or falls short, the final Newton step with the
    # wrong sign (visible at a loose tolerance), the terms of the function or its slope with
    # a wrong sign.
    w = 0.6 * cmath.exp(0.5j)
    r, i = w.real, w.imag
    a0 = -1.0 + r
    bound = 1.0 + abs(w)
    start = conveying._safe_start(0.3, a0, -i, abs(w))
    landing = conveying._first_root(0.0, 0.3, a0, r, i, 1.0, 0, start, 2 * math.pi, bound,
                                    1e-15)
    t = 1e-3
    while closed_form(0.0, 0.3, a0, r, i, t + 1e-3) > 0:
        t += 1e-3
    root = brentq(lambda d: closed_form(0.0, 0.3, a0, r, i, d), t, t + 1e-3, xtol=1e-15)
    assert landing == pytest.approx(root, rel=1e-12)
    # Stopped at a loose tolerance (f <= 1e-6, ~1e-6 rad before the root), the last Newton
    # step from the safe side still lands within ~1e-12 of it.
    loose = conveying._first_root(0.0, 0.3, a0, r, i, 1.0, 0, start, 2 * math.pi, bound, 1e-6)
    assert loose == pytest.approx(root, rel=1e-9)
    w = 0.5 * cmath.exp(1j)
    r, i = w.real, w.imag
    a0 = -0.7 + r
    stop = conveying._first_root(0.0, 0.4, a0, r, i, 1.0, 1, 0.0, 2 * math.pi, abs(w) + 1e-300,
                                 1e-15)
    t = 0.0
    while closed_form_slope(0.4, a0, r, i, t + 1e-3) > 0:
        t += 1e-3
    assert stop == pytest.approx(
        brentq(lambda d: closed_form_slope(0.4, a0, r, i, d), t, t + 1e-3, xtol=1e-15),
        rel=1e-12)
    # No root before the limit: None.
    assert conveying._first_root(0.0, 0.4, a0, r, i, 1.0, 1, 0.0, 0.1, abs(w), 1e-15) is None


# ------------------------------------------------------- the fixed-step reference itself
def _slide_down_mean(frequency_hz, alpha_deg, mu_k, transient, measured, steps):
    """Mean velocity (m/s) of the stepped slide down an undriven track steeper than its
    friction angle, by hand: each step adds -a dt (a = sin - mu_k cos, in g) to the velocity
    and then dt times the new velocity to the position, so after K steps s = -a dt^2 K(K+1)/2
    and the mean over periods P..P+M is -g a (2P + M + 1/T) / (2 f): the continuous
    -g a (t1 + t2) / 2 plus the half step the position leads by (first order)."""
    alpha = math.radians(alpha_deg)
    a = math.sin(alpha) - mu_k * math.cos(alpha)
    return -G * a * (2 * transient + measured + 1 / steps) / (2 * frequency_hz)


def test_the_stepped_slide_down_a_steep_undriven_track_is_the_hand_computed_one():
    # 30 deg, mu 0.5 < tan 30 deg, no vibration: the part slides from rest with the uniform
    # acceleration -g (sin a - mu cos a). With the documented defaults (10 000 steps per
    # period, 40 transient and 12 measured periods) the mean is the hand-computed discrete
    # one to 1e-9; from rest over one period (0 transient) to 1e-11, where one step more per
    # period moves it by 1e-8 and a resting part falling freely for its first step (a strict
    # contact test at zero height) by 1e-7. Bugs caught: a default of 41 transient or 13
    # measured periods, 10 001 steps per period; the contact test missing a part on the track.
    kw = dict(track_angle_deg=30.0, friction=0.5)
    default = fixed_step_velocity(50.0, 0j, 0j, **kw)
    assert default == pytest.approx(_slide_down_mean(50.0, 30.0, 0.5, 40, 12, 10_000),
                                    rel=1e-9)
    first = fixed_step_velocity(50.0, 0j, 0j, transient_periods=0, measured_periods=1, **kw)
    assert first == pytest.approx(_slide_down_mean(50.0, 30.0, 0.5, 0, 1, 10_000), rel=1e-11)


def test_a_part_at_rest_below_its_friction_angle_never_moves_from_the_first_step():
    # 20 deg, mu 0.5 > tan 20 deg, no vibration, measured from rest (0 transient periods):
    # static friction holds the part at every step, so it never moves (exactly 0, as every
    # step sets the velocity to 0). Bug caught: a strict contact test (mid-step height < 0)
    # lets the resting part fall freely through the track for its first step (-sin a dt^2).
    stepped = fixed_step_velocity(50.0, 0j, 0j, track_angle_deg=20.0, friction=0.5,
                                  steps_per_period=1000, transient_periods=0,
                                  measured_periods=1)
    assert stepped == 0.0


def test_the_default_restitution_is_a_plastic_landing():
    # The hopping convergence case (throw number 1.5) with restitution left out: the
    # fixed-step reference must land plastically (e = 0, as convey's default), so it agrees
    # with the event-driven solver at e = 0 to 1e-3 (first order at 10^4 steps per period).
    # Bug caught: a default of e = 1 (elastic bounces, a different motion).
    (vertical, tangential), kw = CONVERGENCE_CASES["hopping"]
    kw = dict(kw, restitution=0.0)
    reference = convey(50.0, vertical, tangential, **kw).mean_velocity
    del kw["restitution"]
    stepped = fixed_step_velocity(50.0, vertical, tangential, transient_periods=20,
                                  measured_periods=2, **kw)
    assert stepped == pytest.approx(reference, rel=1e-3)


def test_four_stepped_half_periods_follow_the_impulse_rules_by_hand():
    # Two steps per period (dt = pi in w t): over each half period the exact free motion of a
    # sinusoidal drive is a kick of -+2 Im(u) (g/w units) plus gravity's -pi (sin a, cos a).
    # 30 deg, mu 0.5, e 0.1; along and normal amplitudes Im(u_t) = -3 pi / 4, Im(u_n) =
    # -c pi (c = cos 30 deg, s = 1/2), from rest. By hand, step by step (velocity, then height):
    #   1. kicks +c pi (normal), +pi (along): the part lifts off, no impulse; height c pi^2;
    #   2. in flight (mid-step height > 0): normal velocity -2 c pi, along -pi; height -c pi^2;
    #   3. lands (mid-step height < 0, approaching): bounce to +2 e c pi with the impulse
    #      P = 1.2 c pi; the along velocity -pi + pi = 0 sticks; height -0.8 c pi^2;
    #   4. still below the track (mid-step -0.7 c pi^2) but moving away (+2 e c pi = 0.54):
    #      the free normal velocity -2.8 c pi is stopped at 0 (P = 2.8 c pi, not at -2 e^2 c pi),
    #      the along velocity -2 pi slides to -2 pi + mu P.
    # The along position is then pi times that last velocity; the mean over the two periods
    # is g (-2 + 1.4 c) / (8 f). Bug caught: the restitution target -e v_n applied to a part
    # moving away from the track (it is pushed back in: P smaller by 2 e^2 c pi, so the
    # friction at step 4 is too small), and any other rule of the impulse law broken.
    f, alpha = 50.0, math.radians(30.0)
    unit = G / (2 * math.pi * f) ** 2
    along, normal = -0.75j * math.pi * unit, -1j * math.cos(alpha) * math.pi * unit
    vertical = along * math.sin(alpha) + normal * math.cos(alpha)
    tangential = along * math.cos(alpha) - normal * math.sin(alpha)
    stepped = fixed_step_velocity(f, vertical, tangential, track_angle_deg=30.0, friction=0.5,
                                  restitution=0.1, steps_per_period=2, transient_periods=0,
                                  measured_periods=2)
    assert stepped == pytest.approx(G * (-2 + 1.4 * math.cos(alpha)) / (8 * f), rel=1e-10)


def test_a_part_exactly_at_its_static_friction_angle_stays_at_rest():
    # 45 deg, mu_s = tan 45 deg, mu_k 0.5, no vibration: the along force equals the static
    # friction bound exactly (in floating point too: tan 45 deg times the step's normal
    # impulse cos a dt rounds to the along impulse sin a dt), and Coulomb's law sticks on the
    # bound (|F_t| <= mu_s F_n), so the part never moves (exactly 0). Bug caught: a strict
    # stick test (|v_t| < mu_s P_n) that lets the part slide at mu_k (a runaway at
    # -g (sin a - mu_k cos a)).
    stepped = fixed_step_velocity(50.0, 0j, 0j, track_angle_deg=45.0, friction=0.5,
                                  static_friction=math.tan(math.radians(45.0)),
                                  steps_per_period=1000, transient_periods=0,
                                  measured_periods=1)
    assert stepped == 0.0
