"""The live view's plain-Python parts checked value by value (issue 25, mutation testing of
feeder_model.view): the snapshot of a feeder (view/snapshot) from a run whose every value is
set by hand, each channel's message (view/channels) against the ROS message it mirrors
(std_msgs, geometry_msgs, diagnostic_msgs field by field), the feeder seen through its topics
(view/topic_feeder), the operator's track commands (view/operator, view/feeder_run).

No server, no DDS, no browser: each test builds its own objects (mutmut ties a test to the
functions it calls, so nothing is shared between tests)."""

import math
from types import SimpleNamespace

import pytest

from feeder_model.core.status import Level, Status
from feeder_model.view import channels as C
from feeder_model.view import schemas as S
from feeder_model.view.snapshot import FeederSnapshot, snapshot_of
from feeder_model.view.topic_feeder import STALE_S, TopicFeeder


# ---------------------------------------------------------------------- a run set by hand
def _stub_run(voltage=False, station=True, prediction=True, held=False, phase="running",
              force=40.0, hammering=False, plant_level=0, conveying_error=False):
    """A duck-typed FeederRun whose every value is distinct and known."""
    stepper = SimpleNamespace(frequency_hz=51.25)
    if voltage:
        stepper.supply_voltage_v = 182.5
    plant = SimpleNamespace(stepper=stepper, parts_mass=2.75,
                            status=lambda: Status(Level(plant_level), "plant", ()))
    if voltage:
        plant.coil_current_rms_a = 1.625
        plant.least_gap_m = 0.00075
        plant.strikes = 7
    measurement = SimpleNamespace(magnet_force_n=force, vertical=15.5, tangential=4.25,
                                  vertical_phase_deg=-88.5)

    def conveying():
        if conveying_error:
            raise RuntimeError("no steady state")
        return SimpleNamespace(magnet_force_n=force, feed_rate=12.5, regime="hopping")
    pred = (SimpleNamespace(accelerations={"bowl_vertical": 16.0, "bowl_tangential": 4.5,
                                           "bowl_angular": 30.0},
                            floor_forces={"vertical": 120.0, "tangential": 35.0,
                                          "torque": 6.5})
            if prediction else None)
    service = SimpleNamespace(prediction=pred, conveying=conveying,
                              supply=SimpleNamespace(hammering=hammering))
    controller = SimpleNamespace(state=SimpleNamespace(value="tracking"),
                                 parts_mass_estimate=2.5, parts_mass_error=0.125)
    st = SimpleNamespace(queue=9, capacity=25, bowl=310, hopper=1000, added=4, delivered=33,
                         machine_starved=True, covered={"full": 1, "low": 0})
    return SimpleNamespace(
        namespace="/line1/feeder_a", time_s=12.5, measurement=measurement,
        controller=controller, plant=plant, service=service,
        status=lambda: Status(Level.WARN, "warned", (("state", "force-limited"),)),
        operator=SimpleNamespace(held=held, state="feeding", error=False),
        drive=SimpleNamespace(phase=phase),
        station=SimpleNamespace(station=st, parts_on_track=11) if station else None,
        target_acceleration_m_s2=16.0, ticks=250, commands_sent=20, commands_applied=19,
        operator_commands={"soft_stop": 1}, operator_accepted={"soft_stop": 1})


def test_a_snapshot_carries_every_value_of_the_run_it_reads():
    """Catches a snapshot field read from the wrong source (tangential for vertical, the
    controller's state where the diagnostics' state is, the estimate for the truth), a count
    of the station mapped to another key, or a sensor's covered flag lost."""
    s = snapshot_of(_stub_run(), wall_s=1.7e9)
    assert (s.namespace, s.stamp_s, s.wall_s) == ("/line1/feeder_a", 12.5, 1.7e9)
    assert s.frequency_hz == 51.25 and s.magnet_force_n == 40.0
    assert s.supply_voltage_v is None
    assert (s.measured_vertical_m_s2, s.measured_tangential_m_s2,
            s.measured_vertical_phase_deg) == (15.5, 4.25, -88.5)
    assert s.predicted_m_s2 == {"bowl_vertical": 16.0, "bowl_tangential": 4.5,
                                "bowl_angular": 30.0}
    assert s.floor_force == {"vertical": 120.0, "tangential": 35.0, "torque": 6.5}
    assert (s.feed_rate_parts_per_min, s.regime) == (12.5, "hopping")
    assert (s.coil_current_rms_a, s.least_air_gap_m, s.strikes) == (None, None, None)
    assert s.state == "force-limited" and s.controller_state == "tracking"
    assert s.target_acceleration_m_s2 == 16.0
    assert (s.parts_mass_estimate_kg, s.parts_mass_error_kg, s.parts_mass_kg) == \
        (2.5, 0.125, 2.75)
    assert s.track_state == "feeding" and s.level == 1 and s.message == "warned"
    assert s.station == {"queue_parts": 9, "queue_capacity_parts": 25, "parts_on_track": 11,
                         "parts_in_bowl": 310, "parts_in_hopper": 1000, "parts_added": 4,
                         "parts_delivered": 33, "machine_starved": True,
                         "sensors": {"full": True, "low": False}}
    assert s.alarms == {"strike": False, "starved": True, "sensor_timeout": False}
    assert s.counters == {"ticks": 250, "commands_sent": 20, "commands_applied": 19,
                          "operator_commands": {"soft_stop": 1},
                          "operator_accepted": {"soft_stop": 1}}


def test_a_voltage_feeder_shows_its_supply_coil_gap_and_strikes():
    """Catches the voltage drive's values (supply voltage, coil current, least air gap,
    strikes) dropped or swapped, or the plant's ERROR (the armature on its stop) not raised
    as the strike alarm of a voltage feeder."""
    s = snapshot_of(_stub_run(voltage=True, plant_level=2), wall_s=0.0)
    assert s.supply_voltage_v == 182.5
    assert (s.coil_current_rms_a, s.least_air_gap_m, s.strikes) == (1.625, 0.00075, 7)
    assert isinstance(s.strikes, int)
    assert s.alarms["strike"] is True
    calm = snapshot_of(_stub_run(voltage=True, plant_level=1), wall_s=0.0)
    assert calm.alarms["strike"] is False                     # a WARN is no strike
    force = snapshot_of(_stub_run(voltage=False, plant_level=2), wall_s=0.0)
    assert force.alarms["strike"] is False                    # a force feeder has no coil


def test_the_predictions_hammering_is_a_strike_alarm():
    """Catches the supply's hammering prediction not raised as the strike alarm."""
    assert snapshot_of(_stub_run(hammering=True), 0.0).alarms["strike"] is True


def test_a_feeder_without_station_prediction_or_measurement_has_none_for_them():
    """Catches a missing station reported as an empty one (queue 0), a missing prediction
    reported as zeros, a starved alarm without a station, or a failing conveying that stops
    the snapshot instead of leaving the feed rate unknown."""
    run = _stub_run(station=False, prediction=False, conveying_error=True)
    run.measurement = None
    s = snapshot_of(run, 0.0)
    assert s.station is None and s.predicted_m_s2 == {} and s.floor_force == {}
    assert s.feed_rate_parts_per_min is None and s.regime is None
    assert s.magnet_force_n == 0.0
    assert (s.measured_vertical_m_s2, s.measured_tangential_m_s2,
            s.measured_vertical_phase_deg) == (None, None, None)
    assert s.alarms["starved"] is False


def test_the_feed_rate_is_zero_at_zero_force_and_none_when_not_finite():
    """Catches the conveying of a stopped drive (0 N) reported at its last rate, or a NaN feed
    rate put into JSON (which has no NaN)."""
    stopped = snapshot_of(_stub_run(force=0.0), 0.0)
    assert stopped.feed_rate_parts_per_min == 0.0 and stopped.regime == "hopping"
    run = _stub_run()
    run.service.conveying = lambda: SimpleNamespace(magnet_force_n=40.0, feed_rate=math.nan,
                                                    regime="runaway")
    assert snapshot_of(run, 0.0).feed_rate_parts_per_min is None
    run.service.conveying = lambda: None
    assert snapshot_of(run, 0.0).regime is None
    run.measurement.vertical = math.inf
    run.controller.parts_mass_error = None
    s = snapshot_of(run, 0.0)
    assert s.measured_vertical_m_s2 is None and s.parts_mass_error_kg is None


def test_an_operator_stop_shows_as_stopping_then_stopped():
    """Catches the operator's hold not shown in the state (the controller's 'tracking' kept),
    or the ramp-down shown as 'stopped' before the force is at 0."""
    assert snapshot_of(_stub_run(held=True, phase="stopping"), 0.0).state == "stopping"
    assert snapshot_of(_stub_run(held=True, phase="stopped"), 0.0).state == "stopped"
    assert snapshot_of(_stub_run(held=False, phase="stopping"), 0.0).state == "force-limited"


def test_the_state_falls_back_to_the_controllers_without_one_in_the_status():
    """Catches a status without a 'state' value shown as another string than the
    controller's state."""
    run = _stub_run()
    run.status = lambda: Status(Level.OK, "ok", ())
    assert snapshot_of(run, 0.0).state == "tracking"


def test_a_latched_sensor_time_out_is_its_alarm():
    """Catches the track control's latched time-out not raised as the sensor_timeout alarm."""
    run = _stub_run()
    run.operator.error = True
    assert snapshot_of(run, 0.0).alarms["sensor_timeout"] is True
