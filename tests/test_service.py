"""The prediction service without ROS: what a command or an update produces, and the status.

Every front end (the node, the managed node, the line process) delegates to this class, so
the rules are tested here once, without DDS; the node tests check the translation.
"""

import math

import pytest

from conveying_reference import REFERENCE_REL, reference_feed_rate

import feeder_model
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.node_settings import NodeSettings
from feeder_model.core.status import Level
from feeder_model.service import REJECTION_REPORTS_PER_S, FeederService


@pytest.fixture()
def service():
    return FeederService(feeder_model.load("bfv"))


def test_a_frequency_command_predicts_what_the_core_predicts(service, bfv):
    # Bug caught: the service predicting with a stale force or the wrong model.
    outcome = service.frequency_command(49.0, now_s=1.0)
    assert outcome.rejection is None and outcome.prediction is service.prediction
    assert outcome.prediction.floor_force == bfv.predict(49.0).floor_force
    # Paper section 4: the nominal BFV sends 2 x 65.4 = 131 N peak-to-peak vertical... of
    # which the model gives 65.4 N zero-to-peak (see README, "Reading the paper").
    assert outcome.prediction.floor_forces["vertical"] == pytest.approx(65.36, abs=0.01)
    outcome = service.amplitude_command(650.0, now_s=1.1)
    assert outcome.prediction.floor_forces["vertical"] == pytest.approx(2 * 65.36, abs=0.02)


def test_amplitude_before_any_frequency_predicts_nothing_but_counts(service):
    outcome = service.amplitude_command(200.0, now_s=0.0)
    assert outcome.prediction is None and outcome.rejection is None
    assert service.accepted == 1 and service.magnet_force_n == 200.0
    assert service.frequency_command(49.0, 0.1).prediction.magnet_force_n == 200.0


def test_drive_off_predicts_zero_motion_and_zero_floor_force_with_ok_status(service):
    # Issue 9, item 7: amplitude 0 was an ERROR that kept the last non-zero prediction.
    service.frequency_command(49.0, now_s=0.0)
    outcome = service.amplitude_command(0.0, now_s=0.1)
    assert outcome.rejection is None
    assert outcome.prediction.acceleration == (0.0,) * 6
    assert outcome.prediction.floor_force == (0.0,) * 3
    assert outcome.status_changed  # the level's reason changed: publish at once
    status = service.status(now_s=0.2)
    assert status.level is Level.OK and "drive off" in status.message
    # and back on: motion again, the OK message is the acceleration again
    outcome = service.amplitude_command(325.0, now_s=0.3)
    assert outcome.prediction.floor_forces["vertical"] == pytest.approx(65.36, abs=0.01)
    assert "drive off" not in service.status(now_s=0.4).message


@pytest.mark.parametrize("topic, value, fragment", [
    ("frequency", math.nan, "frequency_hz=nan: must be finite"),
    ("frequency", 0.0, "frequency_hz=0.0: must be positive"),
    ("frequency", 1e5, "outside [0.001, 10000] Hz"),
    ("amplitude", -1.0, "magnet_force_n=-1.0: must be positive or 0 (drive off)"),
    ("amplitude", math.inf, "magnet_force_n=inf: must be finite"),
])
def test_a_bad_command_is_rejected_and_the_last_prediction_kept(service, topic, value,
                                                                fragment):
    # Bug caught: a rejected command that overwrites the drive state or the prediction.
    service.frequency_command(49.0, now_s=0.0)
    kept = service.prediction
    command = getattr(service, f"{topic}_command")
    outcome = command(value, now_s=1.0)
    assert outcome.prediction is None and fragment in outcome.rejection
    assert outcome.rejection.startswith(f"drive/{topic}: ")
    assert service.prediction is kept and service.frequency_hz == 49.0
    assert (service.accepted, service.rejected) == (1, 1)
    status = service.status(now_s=1.0)
    assert status.level is Level.ERROR and fragment in status.message
    # recovery: the next valid command clears the ERROR and says so at once
    outcome = service.frequency_command(50.0, now_s=2.0)
    assert outcome.status_changed and service.status(now_s=2.0).level is Level.OK


def test_rejection_reports_are_rate_limited_and_the_counters_exact(service):
    # Issue 9, item 8: one ERROR diagnostic per garbage command floods every aggregator.
    reports = sum(service.frequency_command(math.nan, now_s=i * 1e-4).report_rejection
                  for i in range(10_000))  # 10 000 commands in 1 s
    assert reports == pytest.approx(REJECTION_REPORTS_PER_S, abs=1)
    assert service.rejected == 10_000 and service.accepted == 0
    values = dict(service.rejection_status().values)
    assert values["commands_rejected"] == "10000"


def test_entering_and_leaving_the_resonance_band_changes_the_status_at_once(service):
    # BFV mode 3 is at 52.03 Hz; the default band is 2 %.
    assert service.frequency_command(49.0, 0.0).status_changed      # waiting -> operating
    assert not service.frequency_command(49.0, 0.05).status_changed      # 5.8 % below: OK
    outcome = service.frequency_command(51.5, 0.1)                        # 1.0 % below
    assert outcome.status_changed
    status = service.status(0.1)
    assert status.level is Level.WARN and "mode 3" in status.message
    assert not service.frequency_command(51.8, 0.2).status_changed       # still inside
    assert service.frequency_command(49.0, 0.3).status_changed           # out again
    assert service.status(0.3).level is Level.OK


def test_resonance_band_setting_applies_after_an_update(service):
    # Bug caught: a runtime change of resonance_warning_band that is ignored (or applied to
    # the status but not to the "changed at once" decision).
    service.frequency_command(49.0, 0.0)                                 # 5.8 % below mode 3
    update = service.prepare(settings={"resonance_warning_band": 0.1})
    service.apply(update)
    assert service.settings.resonance_warning_band == 0.1
    assert service.status(0.1).level is Level.WARN
    assert not service.frequency_command(49.5, 0.2).status_changed       # still within 10 %


def test_above_the_rigid_body_limit_is_a_warn_not_ok(service):
    # Issue 9, item 9: bowl modes (paper Fig. 4) are above 100 Hz; the model has none.
    service.frequency_command(99.0, 0.0)
    assert service.status(0.0).level is Level.OK
    outcome = service.frequency_command(150.0, 0.1)
    assert outcome.status_changed
    status = service.status(0.1)
    assert status.level is Level.WARN and "validity limit 100 Hz" in status.message
    update = service.prepare(feeder=dict(service.model.params.to_mapping(),
                                         rigid_body_limit_hz=200.0))
    service.apply(update)
    assert service.status(0.2).level is Level.OK


def test_stale_commands_warn_after_the_timeout():
    service = FeederService(feeder_model.load("bft"), NodeSettings(stale_timeout=0.2))
    service.frequency_command(45.0, now_s=10.0)
    assert service.status(now_s=10.1).level is Level.OK
    status = service.status(now_s=10.5)
    assert status.level is Level.WARN and "stale: no drive command for 0.5 s" in status.message


def test_a_refused_update_changes_nothing(service):
    # Issue 9, item 1: an update to zeta = 0 while driven at the resonance killed the node.
    f3 = service.model.natural_frequencies[2]
    service.frequency_command(f3, 0.0)
    model, prediction = service.model, service.prediction
    with pytest.raises(FeederConfigError, match=r"^modal_damping\[0\]=0"):
        service.prepare(feeder=dict(model.params.to_mapping(), modal_damping=[0.0, 0.0, 0.0]))
    assert service.model is model and service.prediction is prediction
    with pytest.raises(FeederConfigError, match="publish_rate"):
        service.prepare(settings={"publish_rate": -1.0})
    assert service.settings == NodeSettings()


def test_an_accepted_update_predicts_from_the_new_model(service):
    # Paper section 4: with Phi_z = 100 deg the BFV sends 56 N peak-to-peak into the floor.
    service.frequency_command(49.0, 0.0)
    update = service.prepare(feeder=dict(service.model.params.to_mapping(),
                                         spring_angle_deg=100.0))
    assert update.changed == ("spring_angle_deg",)
    assert service.prediction.floor_forces["vertical"] == pytest.approx(65.36, abs=0.01)
    prediction = service.apply(update)
    assert service.model is update.model and prediction is service.prediction
    assert 2 * prediction.floor_forces["vertical"] == pytest.approx(56.0, rel=0.01)


def test_the_exact_resonance_with_the_least_damping_is_finite_and_scales_as_one_over_zeta():
    # Issue 9, item 1: zeta = 0 divided by zero at f = f_n. With the smallest accepted damping
    # the answer is finite, and at an isolated mode the resonant amplitude is ~ 1 / zeta.
    mapping = feeder_model.load("bfv").params.to_mapping()
    amplitudes = []
    for zeta3 in (0.001, 0.002):
        service = FeederService.from_mappings(dict(mapping, modal_damping=[0.046, 0.048, zeta3]))
        f3 = service.model.natural_frequencies[2]
        prediction = service.frequency_command(f3, 0.0).prediction
        assert all(math.isfinite(a) for a in prediction.acceleration)
        amplitudes.append(prediction.accelerations["bowl_vertical"])
    assert amplitudes[0] / amplitudes[1] == pytest.approx(2.0, rel=0.01)


def test_status_values_carry_units_and_counters(service):
    service.frequency_command(49.0, 0.0)
    values = dict(service.status(0.0).values)
    assert values["architecture"] == "vertical" and values["nearest_mode"] == "3"
    assert float(values["drive_frequency_hz"]) == 49.0
    assert float(values["floor_force_vertical_n"]) == pytest.approx(65.36, abs=0.01)
    assert values["commands_accepted"] == "1" and values["rigid_body_limit_hz"] == "100"


def test_inactive_status_says_so(service):
    service.frequency_command(49.0, 0.0)
    status = service.status(0.0, inactive=True)
    assert status.level is Level.WARN and status.message.startswith("inactive")


# ----------------------------------------------------------------------------- conveying
def test_conveying_of_the_current_prediction_is_the_core_and_computed_once(service, bfv):
    # Expected feed rates: the fixed-step reference (tests/conveying_reference.py) on the
    # bowl's motion at the track radius, 662 parts/min at 51 Hz, 14 at 49 Hz (x47 apart).
    # Bug caught: conveying of a stale prediction, or recomputed (1 ms) for every status, or
    # of another track or drive (the default force not applied, the pitch in mm).
    assert service.conveying() is None  # no frequency yet
    service.frequency_command(51.0, 0.0)
    feed = service.conveying()
    assert feed.feed_rate == pytest.approx(reference_feed_rate("bfv", 51.0), rel=REFERENCE_REL)
    assert feed.feed_rate == pytest.approx(60.0 * feed.mean_velocity / 0.025, rel=1e-12)
    assert service.conveying() is feed
    service.frequency_command(49.0, 0.1)
    assert service.conveying() is not feed
    assert service.conveying().feed_rate == pytest.approx(reference_feed_rate("bfv", 49.0),
                                                          rel=REFERENCE_REL)


def test_the_parts_angular_velocity_is_the_horizontal_track_velocity_over_the_radius():
    # r_t = 0.1605 m, alpha = +3 deg: omega_z = v cos(alpha) / r_t, positive along +theta_p;
    # on the mirror helix (alpha = -3 deg, rising towards -theta_p) up the track is -theta_p.
    for alpha, sign in ((3.0, 1.0), (-3.0, -1.0)):
        service = FeederService(feeder_model.load("bfv", {"track_angle_deg": alpha}))
        service.frequency_command(51.0, 0.0)
        feed = service.conveying()
        assert service.parts_angular_velocity(feed) == pytest.approx(
            sign * feed.mean_velocity * math.cos(math.radians(3.0)) / 0.1605, rel=1e-12)


def test_no_track_no_conveying():
    mapping = feeder_model.load("bfv").params.to_mapping()
    del mapping["track_radius"]
    service = FeederService.from_mappings(mapping)
    service.frequency_command(49.0, 0.0)
    assert not service.conveys and service.conveying() is None
    assert "conveying_regime" not in dict(service.status(0.0).values)


def test_conveying_warnings_join_the_other_reasons():
    # BFV at 30 Hz: 0.5 g, the parts rest (Gamma < 1, no slip); a stale drive too. Both
    # reasons in one message (an operator sees every reason at once).
    service = FeederService(feeder_model.load("bfv"), NodeSettings(stale_timeout=1.0))
    service.frequency_command(30.0, 0.0)
    service.conveying()
    assert service.conveying_level_changed()
    status = service.status(5.0)
    assert status.level is Level.WARN
    assert status.message.startswith("parts do not move at 30 Hz (regime rest")
    assert "; stale: no drive command for 5.0 s" in status.message
    assert dict(status.values)["conveying_regime"] == "rest"
    service.amplitude_command(0.0, 5.1)  # drive off: not moving is intended, no WARN
    service.conveying()
    assert service.status(5.2).level is Level.OK


def test_the_parameter_and_the_command_accept_the_same_forces(service):
    # Issue 9, item 7: 1e-7 N was a valid magnet_force parameter but an invalid command.
    from feeder_model.core.parameters import parameters_from_mapping
    for force in (0.0, 1e-7, 1e6):
        assert service.amplitude_command(force, 0.0).rejection is None
        mapping = dict(service.model.params.to_mapping(), magnet_force=force)
        assert parameters_from_mapping(mapping).magnet_force == force
    for force in (-1e-7, 1.000001e6):
        assert service.amplitude_command(force, 0.0).rejection is not None
        with pytest.raises(FeederConfigError, match="^magnet_force"):
            parameters_from_mapping(dict(service.model.params.to_mapping(), magnet_force=force))


def test_an_update_names_what_changes_including_a_key_that_is_unset(service):
    # Bug caught: a removed optional key (track_radius unset) reported as no change.
    mapping = dict(service.model.params.to_mapping())
    del mapping["track_radius"]
    mapping["base_mass"] = 40.0
    update = service.prepare(feeder=mapping, settings={"frame_id": "a"})
    assert update.changed == ("frame_id", "base_mass", "track_radius")


@pytest.mark.slow
def test_a_chaotic_part_motion_is_bounded_in_the_service():
    # BFT at 49.98 Hz: the part's bouncing has no periodic steady state (period 0); offline
    # convey runs 2000 drive periods (140 ms), which stalled a node's command stream past its
    # queue of 100. The service stops at CONVEYING_MAX_CYCLES = 200 (mean of the second half),
    # and the chaotic mean agrees with the long run to 0.1 %.
    from feeder_model.service import CONVEYING_MAX_CYCLES
    model = feeder_model.load("bft")
    service = FeederService(model)
    service.frequency_command(49.98, 0.0)
    feed = service.conveying()
    offline = model.convey(49.98)
    assert (offline.conveying.period_cycles, offline.conveying.transient_cycles) == (0, 1000)
    assert feed.conveying.period_cycles == 0
    assert feed.conveying.transient_cycles == CONVEYING_MAX_CYCLES // 2 == 100
    assert feed.feed_rate == pytest.approx(offline.feed_rate, rel=1e-3)


def test_runaway_parts_are_a_warn_with_no_velocity_or_feed_rate():
    # Issue 17 item 8: BFV at 50 Hz on a 30 deg track (mu_k 0.4: friction angle 21.8 deg):
    # the node published -11195 parts/min. Expected: WARN naming the runaway and the friction
    # angle atan(0.4) = 21.8 deg, the mean acceleration -g (sin 30 - 0.4 cos 30) = -1.506
    # m/s^2 (closed form), and no velocity or feed rate value. Bug caught: the runaway
    # reported as a (growing) number, or only as "parts convey backwards".
    service = FeederService(feeder_model.load("bfv", {"track_angle_deg": 30.0}))
    service.frequency_command(50.0, 0.0)
    feed = service.conveying()
    assert feed.runaway and feed.feed_rate is None
    assert service.conveying_level_changed()
    status = service.status(0.1)
    assert status.level is Level.WARN
    assert status.message.startswith("parts run away down the track at 50 Hz")
    assert "friction angle atan(friction_coefficient=0.4) = 21.8 deg" in status.message
    values = dict(status.values)
    assert values["conveying_regime"] == "runaway"
    expected = -9.80665 * (math.sin(math.radians(30)) - 0.4 * math.cos(math.radians(30)))
    assert float(values["mean_part_acceleration_m_s2"]) == pytest.approx(expected, rel=1e-5)
    assert "mean_part_velocity_m_s" not in values and "feed_rate_parts_per_min" not in values
