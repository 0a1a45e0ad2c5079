"""The service's status checks (feeder_model.service.checks) one by one, against the model's
own numbers worked by hand: the relative distance to the nearest mode, the acceleration's
line, the stale timer; the coil's supply state, the parts' feed and the gap level on
stand-ins typed in the test (m5b). Written for the survivors of scripts/mutation.sh (issue
25); each test names the bug it catches."""

from types import SimpleNamespace

import pytest

import feeder_model
from feeder_model.core.errors import FeederModelError
from feeder_model.core.node_settings import NodeSettings
from feeder_model.core.status import Level
from feeder_model.service import FeederService
from feeder_model.service import checks


@pytest.fixture()
def service():
    return FeederService(feeder_model.load("bfv"), NodeSettings(stale_timeout=1.0))


def test_identity_names_the_feeder_and_counts_commands(service):
    """Catches the counters swapped or not counted, or the natural frequencies printed with
    another precision than 4 digits (the BFV's 8.05, 14.14, 52.03 Hz)."""
    service.frequency_command(49.0, 0.0)
    service.frequency_command(-1.0, 0.1)
    service.amplitude_command(200.0, 0.2)
    values = dict(checks.identity(service, 0.3).values)
    fn = service.model.natural_frequencies
    assert values["natural_frequencies_hz"] == ", ".join(f"{f:.4g}" for f in fn)
    assert [round(float(f), 2) for f in fn] == [8.05, 14.14, 52.03]
    assert values["architecture"] == "vertical"
    assert (values["commands_accepted"], values["commands_rejected"]) == ("2", "1")
    assert values["rigid_body_limit_hz"] == f"{service.model.validity_limit_hz:g}"
    assert checks.identity(service, 0.3).level == Level.OK


def test_drive_waits_for_a_frequency_then_reports_the_bowl_s_acceleration(service):
    """Catches the waiting line naming another topic, the acceleration's line showing another
    output, or the nearest mode and its relative distance (f / f_n - 1, signed) wrong:
    at 49 Hz the nearest mode is 3 (52.03 Hz), 5.8 % below it."""
    waiting = checks.drive(service, 0.0)
    assert (waiting.level, waiting.message) == (Level.OK, "waiting for drive/frequency")
    assert checks.FREQUENCY_TOPIC == "drive/frequency"
    service.frequency_command(49.0, 0.0)
    p = service.prediction
    found = checks.drive(service, 0.1)
    acc = p.accelerations["bowl_vertical"]
    assert found.message == f"bowl {acc:.3g} m/s^2 vertical at 49 Hz"
    values = dict(found.values)
    f3 = float(service.model.natural_frequencies[2])
    assert values["nearest_mode"] == "3"
    assert values["resonance_distance"] == f"{49.0 / f3 - 1.0:+.4f}"
    assert float(values["resonance_distance"]) == pytest.approx(-0.0582, abs=1e-4)
    assert values["drive_frequency_hz"] == "49"
    assert values["magnet_force_n"] == f"{p.magnet_force_n:.6g}"
    assert values["bowl_vertical_acceleration_m_s2"] == f"{acc:.6g}"
    assert values["bowl_tangential_acceleration_m_s2"] == \
        f"{p.accelerations['bowl_tangential']:.6g}"
    assert values["base_vertical_acceleration_m_s2"] == f"{p.accelerations['base_vertical']:.6g}"
    assert values["floor_force_vertical_n"] == f"{p.floor_forces['vertical']:.6g}"
    assert values["floor_force_tangential_n"] == f"{p.floor_forces['tangential']:.6g}"
    assert [k for k, _ in found.values][:2] == ["drive_frequency_hz", "magnet_force_n"]
    service.amplitude_command(0.0, 0.2)
    assert checks.drive(service, 0.3).message == "drive off (magnet force 0 N) at 49 Hz: no " \
                                                 "motion"


def test_the_operating_point_warns_within_the_band_of_a_mode_only(service):
    """Catches the resonance band's comparison turned (a warning far from every mode, none at
    one) or its percentage without the 100: the default band is 2 %; 51.5 Hz is 1.02 % below
    mode 3 (52.03 Hz), 49 Hz 5.8 %; above the rigid-body limit the validity warning comes
    first."""
    assert checks.operating_point(service, 0.0) is None            # no prediction yet
    service.frequency_command(49.0, 0.0)
    assert checks.operating_point(service, 0.1) is None
    service.frequency_command(51.5, 0.2)
    found = checks.operating_point(service, 0.3)
    f3 = float(service.model.natural_frequencies[2])
    assert found.level == Level.WARN
    assert found.message == (f"drive 51.5 Hz within {100 * abs(51.5 / f3 - 1):.2f} % of mode 3 "
                             f"({f3:.2f} Hz): fragile operating point")
    assert "within 1.02 % of mode 3 (52.03 Hz)" in found.message
    above = service.model.validity_limit_hz * 1.2
    service.frequency_command(above, 0.4)
    warn = checks.operating_point(service, 0.5)
    assert warn.level == Level.WARN and warn.message.startswith(f"drive {above:g} Hz is above")


def test_staleness_warns_only_after_the_timeout_and_never_without_one(service):
    """Catches the stale timer measured from the wrong time, the comparison made inclusive
    (a command exactly one timeout ago is not stale), or a zero timeout warning at once."""
    assert checks.staleness(service, 5.0) is None                  # no command yet
    service.frequency_command(49.0, 10.0)
    fresh = checks.staleness(service, 10.5)
    assert fresh.level == Level.OK and fresh.values == (("seconds_since_last_command",
                                                          "0.500"),)
    assert checks.staleness(service, 11.0).level == Level.OK
    stale = checks.staleness(service, 12.25)
    assert stale.level == Level.WARN
    assert stale.message == "stale: no drive command for 2.2 s (stale_timeout 1 s)"
    assert stale.values == (("seconds_since_last_command", "2.250"),)
    never = FeederService(feeder_model.load("bfv"))
    never.frequency_command(49.0, 0.0)
    assert checks.staleness(never, 1e6) is None


def test_a_rejected_command_overrides_every_other_reason(service):
    """Catches a rejection appended to the other lines (or lost), or not naming the command."""
    assert checks.rejection(service, 0.0) is None
    service.frequency_command(49.0, 0.0)
    service.frequency_command(-5.0, 0.1)
    found = checks.rejection(service, 0.2)
    assert found.level == Level.ERROR and found.overrides
    assert found.message == f"rejected {service.last_rejection}"
    assert found.values == (("last_rejection", service.last_rejection),)
    assert "-5" in service.last_rejection
    assert [c.__name__ for c in checks.STATUS_CHECKS] == [
        "identity", "drive", "operating_point", "supply", "conveying", "staleness", "rejection"]


def test_a_force_drive_has_no_supply_finding(service):
    """Catches the coil's check run without a voltage drive (values of no supply)."""
    assert checks.supply(service, 0.0) is None
    service.frequency_command(49.0, 0.0)
    assert checks.supply(service, 0.1) is None


# ------------------------------------------------------------------ (m5b) the coil and the track
# The supply and conveying checks on a stand-in service (types.SimpleNamespace): the coil's
# steady state and the parts' feed set by hand, so that every line and value is typed here,
# not computed by the electromagnet's transient (tests/test_electromagnet_service.py's
# hammering test searches voltages for 40 s under load).


def _coil_service(gap, saturated=False, prediction=True):
    state = SimpleNamespace(supply_voltage_v=400.0, current_rms_a=1.25, min_air_gap_m=1.5e-4,
                            equivalent_magnet_force_n=312.5, flux_density_peak_t=1.8234,
                            saturated=saturated)
    params = SimpleNamespace(gap_stop_m=2e-4)
    return SimpleNamespace(supply=state, prediction=object() if prediction else None,
                           model=SimpleNamespace(params=params), _gap_level=lambda: gap)


def test_the_supply_check_reports_the_coil_and_its_gap_by_hand():
    """Catches the armature's strike not an ERROR (or a WARN within the margin an ERROR), the
    least gap not in mm (x 1e3), the saturation reason lost or not joined with "; ", the
    coil's values renamed or printed with another precision, and a supply reported before any
    prediction."""
    values = (("supply_voltage_v", "400"), ("coil_current_rms_a", "1.25"),
              ("min_air_gap_m", "0.00015"), ("equivalent_magnet_force_n", "312.5"),
              ("flux_density_peak_t", "1.823"))
    ok = checks.supply(_coil_service("ok"), 0.0)
    assert (ok.level, ok.message, ok.values, ok.overrides) == (Level.OK, "", values, False)
    near = checks.supply(_coil_service("near"), 0.0)
    assert (near.level, near.message) == (
        Level.WARN, "least air gap 0.15 mm within the hammering margin of the stop")
    strike = checks.supply(_coil_service("contact", saturated=True), 0.0)
    assert strike.level == Level.ERROR
    assert strike.message == ("hammering: at 400 V the armature strikes its stop (gap_stop "
                              "0.0002 m); lower the voltage; flux density 1.82 T above "
                              "saturation_flux_density")
    saturated = checks.supply(_coil_service("ok", saturated=True), 0.0)
    assert (saturated.level, saturated.message) == (
        Level.WARN, "flux density 1.82 T above saturation_flux_density")
    assert checks.supply(_coil_service("contact", prediction=False), 0.0) is None


def _feed_service(feed, warning=None, same=True):
    prediction = object()
    return SimpleNamespace(prediction=prediction, feed=feed,
                           _feed_of=prediction if same else object(),
                           _conveying_warning=lambda: warning)


def test_the_conveying_check_reports_the_feed_by_hand():
    """Catches the feed of an earlier prediction reported, a moving part's velocity or feed
    rate left out (or printed with another precision), the throw number's 4 digits, and a
    conveying warning reported as OK."""
    feed = SimpleNamespace(regime="hopping", throw_number=1.234567, runaway=False,
                           mean_velocity=0.0123456789, feed_rate=29.62962962)
    found = checks.conveying(_feed_service(feed), 0.0)
    assert (found.level, found.message) == (Level.OK, "")
    assert found.values == (("conveying_regime", "hopping"), ("throw_number", "1.235"),
                            ("mean_part_velocity_m_s", "0.0123457"),
                            ("feed_rate_parts_per_min", "29.6296"))
    warned = checks.conveying(_feed_service(feed, "parts convey backwards"), 0.0)
    assert (warned.level, warned.message) == (Level.WARN, "parts convey backwards")
    assert checks.conveying(_feed_service(feed, same=False), 0.0) is None
    assert checks.conveying(_feed_service(None), 0.0) is None


def test_the_gap_level_is_measured_from_the_stop_with_the_margin_by_hand():
    """The least gap's level under a voltage drive (FeederService._gap_level), on stand-in
    steady states: "contact" whenever the armature strikes, "near" below gap_stop + margin,
    the margin 10 % of air_gap (1.5 mm: 0.15 mm) when the setting is 0, else the setting.
    With gap_stop 0.2 mm: 0.34 mm is near, 0.36 mm is not. Catches the margin measured from
    0 (not from the stop) or subtracted, the default fraction not 0.1 (or of another length),
    the setting ignored, the comparison turned, and a strike reported by its gap only."""
    service = FeederService(feeder_model.load("bfv", {"gap_stop": 2e-4}))
    assert service._gap_level() is None                                # no voltage drive
    service.supply = SimpleNamespace(hammering=False, min_air_gap_m=3.4e-4)
    assert service._gap_level() == "near"
    service.supply = SimpleNamespace(hammering=False, min_air_gap_m=3.6e-4)
    assert service._gap_level() == "ok"
    service.supply = SimpleNamespace(hammering=True, min_air_gap_m=1e-3)
    assert service._gap_level() == "contact"
    service.settings = service.settings.replace(hammering_margin=1e-3)  # 0.2 + 1 mm
    service.supply = SimpleNamespace(hammering=False, min_air_gap_m=1.19e-3)
    assert service._gap_level() == "near"
    service.supply = SimpleNamespace(hammering=False, min_air_gap_m=1.21e-3)
    assert service._gap_level() == "ok"


def test_rejection_reports_are_one_per_tenth_of_a_second_from_the_first():
    """At most REJECTION_REPORTS_PER_S = 10 per-command ERROR reports a second: garbage at
    0, 0.05, 0.1, 0.15 and 0.2 s is reported at 0, 0.1 and 0.2 s (a report exactly 1 / 10 s
    after the last one is due). Catches the first rejection not reported (the last report's
    time not -inf), the comparison made strict (0.1 s after the last: not reported), the
    interval 10 s for 0.1 s, and the last report's time not moved on."""
    service = FeederService(feeder_model.load("bfv"))
    reports = [service.frequency_command(float("nan"), t).report_rejection
               for t in (0.0, 0.05, 0.1, 0.15, 0.2)]
    assert reports == [True, False, True, False, True]
    status = service.rejection_status()
    assert (status.level, status.message) == (
        Level.ERROR, "rejected drive/frequency: frequency_hz=nan: must be finite")
    assert status.values == (("commands_rejected", "5"), ("commands_accepted", "0"))


def _fed(service, **feed):
    """The service's conveying result set by hand for its current prediction."""
    service.feed = SimpleNamespace(**dict(dict(magnet_force_n=100.0, runaway=False,
                                               regime="sliding", frequency_hz=45.0,
                                               throw_number=0.8), **feed))
    service._feed_of = service.prediction
    return service._conveying_warning()


def test_the_conveying_warnings_name_backwards_and_resting_parts_by_hand(service):
    """The conveying WARN's lines for a stand-in feed: backwards (-12.3 mm/s, -29.5 parts/min),
    at rest (by regime, or a zero mean velocity in another regime), nothing forwards, with the
    drive off, or for the feed of an earlier prediction. Catches the velocity not in mm/s
    (x 1e3), the backwards test turned (forwards parts warned), a zero velocity not a rest,
    a drive-off rest warned, and a stale feed read."""
    service.frequency_command(45.0, 0.0)
    assert _fed(service, mean_velocity=-0.0123, feed_rate=-29.5) == (
        "parts convey backwards, -12.3 mm/s (-29.5 parts/min) at 45 Hz")
    assert _fed(service, regime="rest", mean_velocity=0.0, feed_rate=0.0) == (
        "parts do not move at 45 Hz (regime rest, throw number 0.8)")
    assert _fed(service, regime="sliding", mean_velocity=0.0, feed_rate=0.0) == (
        "parts do not move at 45 Hz (regime rest, throw number 0.8)")
    assert _fed(service, mean_velocity=0.0123, feed_rate=29.5) is None
    assert _fed(service, mean_velocity=-0.0123, feed_rate=-29.5, magnet_force_n=0.0) is None
    _fed(service, mean_velocity=-0.0123, feed_rate=-29.5)
    service.frequency_command(46.0, 0.1)                 # a new prediction, no feed of it yet
    assert service._conveying_warning() is None


def test_an_inactive_node_says_so_over_every_other_reason(service):
    """Catches the inactive line reworded, or appended to a rejection's ERROR instead of
    replacing it (the managed node's diagnostics would read ERROR while it is inactive)."""
    service.frequency_command(-1.0, 0.0)
    status = service.status(0.1, inactive=True)
    assert (status.level, status.message) == (Level.WARN,
                                              "inactive: drive commands are not predicted")


def test_a_rejected_command_does_not_ask_for_a_status_publish(service):
    """A rejection's ERROR goes out as the rate-limited per-command report, not as a status
    change: 10 000 garbage commands a second must not publish 10 000 statuses. Catches
    ``status_changed`` True on a rejection (the rate limit bypassed)."""
    service.frequency_command(49.0, 0.0)
    outcome = service.frequency_command(float("nan"), 0.5)
    assert outcome.report_rejection and not outcome.status_changed
    assert not service.amplitude_command(-1.0, 0.6).status_changed


def test_the_conveying_level_changes_only_when_its_warning_does(service):
    """Forward-moving parts from the start: no change to publish; a backwards feed: a change
    once, then none while it lasts; forwards again: a change. Catches the first key differing
    from "no warning" (a spurious publish at the first conveying) and every call reported as
    a change."""
    service.frequency_command(45.0, 0.0)
    _fed(service, mean_velocity=0.0123, feed_rate=29.5)
    assert not service.conveying_level_changed()
    _fed(service, mean_velocity=-0.0123, feed_rate=-29.5)
    assert service.conveying_level_changed()
    assert not service.conveying_level_changed()
    _fed(service, mean_velocity=0.0123, feed_rate=29.5)
    assert service.conveying_level_changed()


def _steady(frequency_hz, supply_voltage):
    """A stand-in supply steady state: 0.3 N of harmonic force per volt, no strike."""
    if supply_voltage > 400.0:
        raise FeederModelError(f"supply_voltage={supply_voltage:g}: no steady state (stand-in)")
    return SimpleNamespace(vibration_frequency_hz=frequency_hz, supply_voltage_v=supply_voltage,
                           equivalent_magnet_force_n=0.3 * supply_voltage, hammering=False,
                           min_air_gap_m=1e-3)


def test_a_voltage_without_a_steady_state_keeps_the_last_voltage(monkeypatch):
    """The model's steady state replaced by a stand-in (0.3 N per V; none above 400 V): 300 V
    then 500 V: the 500 V command is rejected naming drive/voltage, the 300 V drive stays in
    force (its 90 N prediction kept). Catches the last valid voltage forgotten (None) when
    the new one has no steady state."""
    service = FeederService(feeder_model.load("bfv"))
    monkeypatch.setattr(service.model, "supply_steady_state", _steady)
    service.frequency_command(50.0, 0.0)
    assert service.voltage_command(300.0, 0.1).prediction.magnet_force_n == pytest.approx(90.0)
    kept = service.prediction
    outcome = service.voltage_command(500.0, 0.2)
    assert outcome.rejection == "drive/voltage: supply_voltage=500: no steady state (stand-in)"
    assert service.supply_voltage_v == 300.0 and service.prediction is kept


def test_an_update_that_removes_the_coil_drops_the_voltage_drive(monkeypatch):
    """Under a voltage drive, an update without the coil's parameters goes back to the
    magnet_force drive (325 N: the BFV's 65.4 N floor force at 49 Hz) instead of asking a
    coil-less model for a steady state; an update that keeps the coil keeps the voltage.
    Catches the coil test inverted (the voltage kept without a coil, dropped with one)."""
    service = FeederService(feeder_model.load("bfv"))
    monkeypatch.setattr(service.model, "supply_steady_state", _steady)
    service.frequency_command(49.0, 0.0)
    service.voltage_command(300.0, 0.1)
    mapping = dict(service.model.params.to_mapping(), base_mass=service.model.params.base_mass)
    kept = service.prepare(feeder=mapping)
    monkeypatch.setattr(kept.model, "supply_steady_state", _steady)
    assert service.apply(kept).magnet_force_n == pytest.approx(90.0)
    assert service.supply_voltage_v == 300.0
    for key in ("coil_turns", "coil_resistance", "pole_area", "air_gap", "iron_path_length",
                "iron_relative_permeability", "saturation_flux_density", "supply_voltage"):
        del mapping[key]
    prediction = service.apply(service.prepare(feeder=mapping))
    assert service.supply_voltage_v is None and service.supply is None
    assert prediction.magnet_force_n == 325.0
    assert prediction.floor_forces["vertical"] == pytest.approx(65.36, abs=0.01)
    # (m5b's fix: the update crashed with a TypeError, the level's gap test reading the new
    # model's air_gap None with the old coil's supply state.) Before any frequency, too: the
    # next frequency command predicts by the force instead of failing on the missing coil.
    idle = FeederService(feeder_model.load("bfv"))
    idle.voltage_command(300.0, 0.0)
    assert idle.apply(idle.prepare(feeder=mapping)) is None and idle.supply_voltage_v is None
    assert idle.frequency_command(49.0, 0.1).prediction.magnet_force_n == 325.0
