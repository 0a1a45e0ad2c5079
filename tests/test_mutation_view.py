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
    the ramp-down shown as 'stopped' before the force is at 0, or a hold during the search
    (the drive still running) shown as 'stopped'."""
    assert snapshot_of(_stub_run(held=True, phase="stopping"), 0.0).state == "stopping"
    assert snapshot_of(_stub_run(held=True, phase="stopped"), 0.0).state == "stopped"
    assert snapshot_of(_stub_run(held=False, phase="stopping"), 0.0).state == "force-limited"
    # held while the controller still searches: TrackDrive stops only from the operating
    # point, the force is still on; the page must not say "stopped" (it did)
    assert snapshot_of(_stub_run(held=True, phase="running"), 0.0).state == "force-limited"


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


# ---------------------------------------------------------------------- the channels
def _snapshot(**changes):
    """A FeederSnapshot with every field distinct (a force feeder with a station)."""
    values = dict(
        namespace="/line1/feeder_a", stamp_s=12.25, wall_s=1.7e9, frequency_hz=51.25,
        magnet_force_n=40.0, supply_voltage_v=None, measured_vertical_m_s2=15.5,
        measured_tangential_m_s2=4.25, measured_vertical_phase_deg=-88.5,
        predicted_m_s2={"bowl_vertical": 16.0, "bowl_tangential": 4.5, "bowl_angular": 30.0},
        floor_force={"vertical": 120.0, "tangential": 35.0, "torque": 6.5},
        feed_rate_parts_per_min=12.5, regime="hopping", coil_current_rms_a=None,
        least_air_gap_m=None, strikes=None, state="tracking", controller_state="starting",
        target_acceleration_m_s2=16.0, parts_mass_estimate_kg=2.5, parts_mass_error_kg=0.125,
        parts_mass_kg=2.75, track_state="feeding", level=1, message="warned",
        station={"queue_parts": 9, "queue_capacity_parts": 25, "parts_on_track": 11,
                 "parts_in_bowl": 310, "parts_in_hopper": 1000, "parts_added": 4,
                 "parts_delivered": 33, "machine_starved": True,
                 "sensors": {"full": True, "low": False}},
        alarms={"strike": False, "starved": True, "sensor_timeout": False},
        counters={"ticks": 250, "commands_sent": 20, "operator_commands": {"soft_stop": 1}})
    values.update(changes)
    return FeederSnapshot(**values)


def _build(name, snapshot, station=True, voltage=False, flexible=False):
    channels = dict(C.channels_for(snapshot.namespace, station, voltage, flexible))
    return channels[f"{snapshot.namespace}/{name}"].build(snapshot)


_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool,
          "null": type(None)}


def _validate(schema, message, where="$"):
    """``message`` against its JSON schema, by JSON Schema 2020-12's rules for the keywords
    the view's schemas use (type, properties, required, additionalProperties, items, enum,
    anyOf), and OpenAPI's ``nullable`` (a value of the type or null: the spelling the viewer
    apps' schema reader takes, see feeder_model/view/schemas.nullable). A bool is no number
    or integer there."""
    if schema.get("nullable") is True and message is None:
        return
    if "anyOf" in schema:
        errors = []
        for option in schema["anyOf"]:
            try:
                _validate(option, message, where)
                return
            except AssertionError as exc:
                errors.append(str(exc))
        raise AssertionError(f"{where}: no anyOf matches ({errors})")
    kind = schema.get("type")
    if kind in ("number", "integer"):
        assert isinstance(message, (int, float)) and not isinstance(message, bool), where
        if kind == "integer":
            assert float(message).is_integer(), where
    elif kind is not None:
        assert isinstance(message, _TYPES[kind]), f"{where}: {message!r} is not {kind}"
    if "enum" in schema:
        assert message in schema["enum"], where
    if kind == "object":
        assert set(schema.get("required", ())) <= set(message), f"{where}: missing keys"
        props = schema.get("properties", {})
        for key, value in message.items():
            if key in props:
                _validate(props[key], value, f"{where}.{key}")
            elif "additionalProperties" in schema:
                _validate(schema["additionalProperties"], value, f"{where}.{key}")
    if kind == "array":
        for i, item in enumerate(message):
            _validate(schema["items"], item, f"{where}[{i}]")


HEADER = {"stamp": {"sec": 12, "nanosec": 250_000_000}, "frame_id": "line1_feeder_a"}


def test_a_stamp_is_builtin_interfaces_time_seconds_and_nanoseconds():
    """Catches the seconds rounded instead of floored (a negative or a .5 stamp a second
    off), the nanoseconds not scaled by 1e9, or a stamp whose fraction rounds up to a whole
    second given as that second plus 0 ns one second early (1.9999999999 s is 2 s, 0 ns)."""
    assert C._stamp(12.25) == {"sec": 12, "nanosec": 250_000_000}
    assert C._stamp(0.5) == {"sec": 0, "nanosec": 500_000_000}
    assert C._stamp(-0.25) == {"sec": -1, "nanosec": 750_000_000}
    assert C._stamp(3.000000001) == {"sec": 3, "nanosec": 1}
    assert C._stamp(1.9999999999) == {"sec": 2, "nanosec": 0}
    assert C._stamp(7.0) == {"sec": 7, "nanosec": 0}


def test_the_status_message_is_the_contracts_and_validates_against_its_schema():
    """Catches a status key filled from the wrong field (the target for the measurement,
    the delivered count for the queue), a missing station read as zeros instead of null, or
    a message its own advertised schema refuses."""
    s = _snapshot()
    message = _build("view/status", s)
    assert message == {
        "stamp_s": 12.25, "wall_time_s": 1.7e9, "feeder": "/line1/feeder_a",
        "state": "tracking", "level": 1, "message": "warned", "bowl_acceleration_m_s2": 15.5,
        "target_acceleration_m_s2": 16.0, "frequency_hz": 51.25,
        "feed_rate_parts_per_min": 12.5, "queue_parts": 9, "queue_capacity_parts": 25,
        "parts_delivered": 33,
        "alarms": {"strike": False, "starved": True, "sensor_timeout": False}}
    _validate(S.VIEW_STATUS, message)
    bare = C.status_message(_snapshot(station=None, measured_vertical_m_s2=None))
    assert (bare["queue_parts"], bare["queue_capacity_parts"], bare["parts_delivered"],
            bare["bowl_acceleration_m_s2"]) == (None, None, None, None)
    _validate(S.VIEW_STATUS, bare)


def test_the_acceleration_channels_are_accel_stamped_with_z_vertical_and_y_tangential():
    """Catches the prediction's or measurement's axes swapped (REP-103 here: z vertical, y
    tangential, the bowl's twist about z), the frame not the namespace's, or a message the
    geometry_msgs/AccelStamped schema refuses."""
    s = _snapshot()
    predicted = _build("prediction/bowl_acceleration", s)
    assert predicted == {"header": HEADER, "accel": {
        "linear": {"x": 0.0, "y": 4.5, "z": 16.0}, "angular": {"x": 0.0, "y": 0.0, "z": 30.0}}}
    _validate(S.ACCEL_STAMPED, predicted)
    measured = _build("measurement/bowl_acceleration", s)
    assert measured == {"header": HEADER, "accel": {
        "linear": {"x": 0.0, "y": 4.25, "z": 15.5}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}}
    _validate(S.ACCEL_STAMPED, measured)
    no_tangential = C._measured(_snapshot(measured_tangential_m_s2=None))
    assert no_tangential["accel"]["linear"] == {"x": 0.0, "y": 0.0, "z": 15.5}
    assert C._measured(_snapshot(measured_vertical_m_s2=None)) is None
    assert C._predicted_accel(_snapshot(predicted_m_s2={})) is None


def test_the_floor_force_is_a_wrench_and_the_phase_a_vector():
    """Catches the floor force's components swapped (z vertical, y tangential, torque about
    z) or the phase put on another axis than the vertical's z."""
    s = _snapshot()
    floor = _build("prediction/floor_force", s)
    assert floor == {"header": HEADER, "wrench": {
        "force": {"x": 0.0, "y": 35.0, "z": 120.0}, "torque": {"x": 0.0, "y": 0.0, "z": 6.5}}}
    _validate(S.WRENCH_STAMPED, floor)
    phase = _build("measurement/bowl_phase", s)
    assert phase == {"header": HEADER, "vector": {"x": 0.0, "y": 0.0, "z": -88.5}}
    _validate(S.VECTOR3_STAMPED, phase)
    assert C._floor(_snapshot(floor_force={})) is None
    assert C._phase(_snapshot(measured_vertical_phase_deg=None)) is None


def test_the_rim_is_x_radial_y_tangential_z_vertical():
    """Catches the rim's axes swapped against feeder_model_node's rim_acceleration."""
    s = _snapshot(predicted_m_s2={"bowl_vertical": 1.0, "bowl_tangential": 1.0,
                                  "bowl_angular": 1.0, "rim_vertical": 3.0,
                                  "rim_tangential": 2.0, "rim_radial": 1.0})
    rim = _build("prediction/rim_acceleration", s, flexible=True)
    assert rim == {"header": HEADER, "accel": {"linear": {"x": 1.0, "y": 2.0, "z": 3.0},
                                               "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}}
    assert C._rim(_snapshot()) is None


def test_the_scalar_channels_are_std_msgs_with_their_values():
    """Catches a Float64/UInt64/Bool channel carrying another field's value, or a value the
    feeder does not have sent as a message instead of none."""
    s = _snapshot()
    expected = {"drive/frequency": 51.25, "drive/amplitude": 40.0,
                "prediction/feed_rate": 12.5, "estimate/parts_mass": 2.5,
                "station/queue_length": 9, "station/parts_delivered": 33,
                "station/machine_starved": True}
    for name, value in expected.items():
        assert _build(name, s) == {"data": value}, name
    assert _build("prediction/feed_rate", _snapshot(feed_rate_parts_per_min=None)) is None
    assert C._station_value("queue_parts")(_snapshot(station=None)) is None
    # the channel table's builders are made at import; a new one, as a test makes it
    assert C._station_value("parts_delivered")(_snapshot()) == {"data": 33}
    volt = _snapshot(supply_voltage_v=230.0, coil_current_rms_a=1.5, least_air_gap_m=0.001,
                     strikes=2)
    assert _build("drive/voltage", volt, voltage=True) == {"data": 230.0}
    assert _build("measurement/coil_current", volt, voltage=True) == {"data": 1.5}
    assert _build("drive/voltage", _snapshot(), voltage=True) is None
    assert _build("view/coil", volt, voltage=True) == {
        "stamp_s": 12.25, "coil_current_rms_a": 1.5, "least_air_gap_m": 0.001, "strikes": 2}
    _validate(S.COIL, _build("view/coil", volt, voltage=True))
    assert _build("view/coil", _snapshot(), voltage=True) is None


def test_the_feed_controller_counts_and_counters_messages():
    """Catches a view message with a field from the wrong snapshot value (the truth for the
    estimate, the capacity for the queue, the hopper for the bowl) or one its schema
    refuses."""
    s = _snapshot()
    feed = _build("view/feed", s)
    assert feed == {"stamp_s": 12.25, "feed_rate_parts_per_min": 12.5, "regime": "hopping"}
    _validate(S.FEED, feed)
    controller = _build("view/controller", s)
    assert controller == {
        "stamp_s": 12.25, "state": "tracking", "controller_state": "starting",
        "track_state": "feeding", "target_acceleration_m_s2": 16.0, "frequency_hz": 51.25,
        "magnet_force_n": 40.0, "parts_mass_estimate_kg": 2.5, "parts_mass_error_kg": 0.125,
        "parts_mass_kg": 2.75}
    _validate(S.CONTROLLER, controller)
    counts = _build("station/counts", s)
    assert counts == {"stamp_s": 12.25, "queue_length": 9, "queue_capacity": 25,
                      "parts_on_track": 11, "parts_in_bowl": 310, "parts_added": 4,
                      "parts_delivered": 33, "parts_in_hopper": 1000, "machine_starved": True,
                      "sensors": {"full": True, "low": False}}
    _validate(S.STATION_COUNTS, counts)
    assert C._counts(_snapshot(station=None)) is None
    counters = _build("view/counters", s)
    assert counters == {"stamp_s": 12.25, "ticks": 250, "commands_sent": 20,
                        "operator_commands": {"soft_stop": 1}}


def test_the_diagnostic_status_is_the_ros_nodes_key_value_list():
    """Catches a diagnostic value formatted otherwise than the node's (6 significant digits,
    the feed rate's 4), a nested counter flattened into a value, the name or hardware id not
    the namespace's, or a message diagnostic_msgs' schema refuses."""
    s = _snapshot(frequency_hz=51.2345678, magnet_force_n=40.123456, feed_rate_parts_per_min=
                  12.34567)
    d = _build("view/diagnostics", s)
    assert d == {"level": 1, "name": "/line1/feeder_a: feeder", "message": "warned",
                 "hardware_id": "/line1/feeder_a", "values": [
                     {"key": "state", "value": "tracking"},
                     {"key": "track_state", "value": "feeding"},
                     {"key": "drive_frequency_hz", "value": "51.2346"},
                     {"key": "magnet_force_n", "value": "40.1235"},
                     {"key": "feed_rate_parts_per_min", "value": "12.35"},
                     {"key": "regime", "value": "hopping"},
                     {"key": "ticks", "value": "250"},
                     {"key": "commands_sent", "value": "20"}]}
    _validate(S.DIAGNOSTIC_STATUS, d)
    none = C.diagnostic_status(_snapshot(feed_rate_parts_per_min=None, regime=None))
    assert {v["key"]: v["value"] for v in none["values"]}["feed_rate_parts_per_min"] == ""
    assert {v["key"]: v["value"] for v in none["values"]}["regime"] == ""
    array = C.diagnostics(3.5, [s, _snapshot(namespace="/b")])
    assert array["header"] == {"stamp": {"sec": 3, "nanosec": 500_000_000}, "frame_id": ""}
    assert [st["hardware_id"] for st in array["status"]] == ["/line1/feeder_a", "/b"]
    _validate(S.DIAGNOSTIC_ARRAY, array)


def test_which_feeders_get_which_channels():
    """Catches a station channel on a feeder without a station, the force amplitude on a
    voltage feeder (or the voltage on a force feeder), the rim on a rigid bowl, or a topic
    joined with a doubled or missing slash."""
    names = {"view/status", "drive/frequency", "prediction/bowl_acceleration",
             "prediction/floor_force", "prediction/feed_rate", "view/feed",
             "measurement/bowl_acceleration", "measurement/bowl_phase", "estimate/parts_mass",
             "view/controller", "view/counters", "view/diagnostics"}
    station = {"station/queue_length", "station/parts_delivered", "station/machine_starved",
               "station/counts"}
    voltage = {"drive/voltage", "measurement/coil_current", "view/coil"}

    def got(*args, **kw):
        return {t for t, _ in C.channels_for("/ns/", *args, **kw)}
    assert got(False, False) == {f"/ns/{n}" for n in names | {"drive/amplitude"}}
    assert got(True, False) == {f"/ns/{n}" for n in names | station | {"drive/amplitude"}}
    assert got(False, True) == {f"/ns/{n}" for n in names | voltage}
    assert got(False, False, True) == {f"/ns/{n}" for n in
                                       names | {"drive/amplitude", "prediction/rim_acceleration"}}
    assert C.topic("/line1/feeder_a", "view/status") == "/line1/feeder_a/view/status"
    assert C.topic("/line1/FEEDER_X", "view/status") == "/line1/FEEDER_X/view/status"
    for _, channel in C.channels_for("/ns", True, False, True):
        assert channel.schema["type"] == "object" and channel.schema["title"]


def test_the_line_status_sums_the_feeders():
    """Catches the line's feed rate or deliveries not summed over the feeders (a feeder
    without a rate counted as NaN, one without a station counted), or the worst level taken
    as the first's or the best's."""
    a = _snapshot(feed_rate_parts_per_min=12.5, level=0)
    b = _snapshot(namespace="/b", feed_rate_parts_per_min=None, station=None, level=2)
    c = _snapshot(namespace="/c", feed_rate_parts_per_min=7.25, level=1,
                  station={**_snapshot().station, "parts_delivered": 7})
    line = C.line_status(4.0, 1.7e9, [a, b, c])
    assert line == {"stamp_s": 4.0, "wall_time_s": 1.7e9,
                    "feeders": ["/line1/feeder_a", "/b", "/c"],
                    "feed_rate_parts_per_min": 19.75, "parts_delivered": 40, "worst_level": 2}
    _validate(S.LINE_STATUS, line)
    assert C.line_status(0.0, 0.0, [])["worst_level"] == 0


def test_the_schema_helpers_build_json_schema_2020_12_objects():
    """Catches an object schema that does not require every property (a message missing a
    key would validate), a title or description dropped or put under another key, a nullable
    that is not 'that type or null' in the one-type form the viewer apps read (anyOf made
    Lichtblick refuse the channel), or a description that replaces the type."""
    assert S.obj({"a": S.NUMBER, "b": S.STRING}, "T/msg/X", "one line") == {
        "type": "object", "properties": {"a": {"type": "number"}, "b": {"type": "string"}},
        "required": ["a", "b"], "title": "T/msg/X", "description": "one line"}
    assert S.obj({"a": S.BOOLEAN}) == {"type": "object", "properties": {
        "a": {"type": "boolean"}}, "required": ["a"]}
    assert S.nullable(S.INTEGER) == {"type": "integer", "nullable": True}
    _validate(S.nullable(S.INTEGER), None)
    _validate(S.nullable(S.INTEGER), 3)
    for bad in (None, "3"):                               # null only where it is nullable
        with pytest.raises(AssertionError):
            _validate(S.INTEGER if bad is None else S.nullable(S.INTEGER), bad)
    assert S.described(S.NUMBER, "m/s^2") == {"type": "number", "description": "m/s^2"}
    assert S.NUMBER == {"type": "number"}                 # described() copies, never edits
    _validate(S.FLOAT64, {"data": 1.5})
    for bad in ({"data": "1.5"}, {"data": True}, {}):     # the validator refuses these
        with pytest.raises(AssertionError):
            _validate(S.FLOAT64, bad)
    with pytest.raises(AssertionError):
        _validate(S.VIEW_STATUS["properties"]["level"], 4)


# ---------------------------------------------------------------------- a feeder's topics
NS = "/line1/feeder_a"


def _heard_feeder(wall_s=100.0):
    """A TopicFeeder that heard one message of each kind at ``wall_s``."""
    f = TopicFeeder(NS)
    for name, value in (("drive/frequency", 51.25), ("drive/amplitude", 40.0),
                        ("drive/voltage", 182.5), ("prediction/feed_rate", 12.5),
                        ("measurement/coil_current", 1.625), ("estimate/parts_mass", 2.5)):
        f.on_value(name, value, wall_s)
    f.on_vector("measurement/bowl_acceleration", {"y": 4.25, "z": 15.5}, wall_s)
    f.on_vector("prediction/bowl_acceleration", {"y": 4.5, "z": 16.0, "angular_z": 30.0},
                wall_s)
    f.on_vector("prediction/floor_force", {"y": 35.0, "z": 120.0, "torque_z": 6.5}, wall_s)
    f.on_vector("measurement/bowl_phase", {"z": -88.5}, wall_s)
    f.on_status(f"{NS}/feeder_controller_node: controller", 1, "force-limited",
                {"state": "tracking", "target_bowl_acceleration_m_s2": "16.0",
                 "track_control_state": "feeding"}, wall_s)
    f.on_status(f"{NS}/feeder_model_node: prediction", 0, "ok", {"regime": "hopping"}, wall_s)
    return f


def test_the_topics_of_a_feeder_become_its_snapshot():
    """Catches a topic's value put into another snapshot field (tangential for vertical, the
    estimate for the truth), the prediction's or floor's axes swapped, the worst status not
    the one reported, or the counters not counting every message."""
    s = _heard_feeder().snapshot(7.5, 101.0)
    assert (s.namespace, s.stamp_s, s.wall_s) == (NS, 7.5, 101.0)
    assert (s.frequency_hz, s.magnet_force_n, s.supply_voltage_v) == (51.25, 40.0, 182.5)
    assert (s.measured_vertical_m_s2, s.measured_tangential_m_s2,
            s.measured_vertical_phase_deg) == (15.5, 4.25, -88.5)
    assert s.predicted_m_s2 == {"bowl_vertical": 16.0, "bowl_tangential": 4.5,
                                "bowl_angular": 30.0}
    assert s.floor_force == {"vertical": 120.0, "tangential": 35.0, "torque": 6.5}
    assert s.feed_rate_parts_per_min == 12.5 and s.regime is None
    assert s.coil_current_rms_a == 1.625
    assert (s.least_air_gap_m, s.strikes, s.parts_mass_error_kg) == (None, None, None)
    assert math.isnan(s.parts_mass_kg)
    assert s.state == s.controller_state == "tracking"
    assert s.target_acceleration_m_s2 == 16.0
    assert s.parts_mass_estimate_kg == 2.5
    assert s.track_state == "feeding"
    assert (s.level, s.message) == (1, "force-limited")
    assert s.station is None
    assert s.alarms == {"strike": False, "starved": False, "sensor_timeout": False}
    assert s.counters == {"messages": 12}


def test_nothing_heard_is_stale_and_unknown():
    """Catches a feeder that never reported shown OK, or its missing values shown as
    numbers other than the defaults (0 Hz, 0 N, NaN estimate), or the default angular and
    torque components not 0 when a vector lacks them."""
    f = TopicFeeder(NS)
    s = f.snapshot(0.0, 50.0)
    assert s.level == 3 and s.message == f"no diagnostics from the namespace for {STALE_S:g} s"
    assert (s.frequency_hz, s.magnet_force_n) == (0.0, 0.0)
    assert math.isnan(s.parts_mass_estimate_kg)
    assert s.state == "unknown" and s.track_state == "off"
    assert s.target_acceleration_m_s2 == 0.0
    assert s.predicted_m_s2 == {} and s.floor_force == {}
    assert (s.measured_vertical_m_s2, s.supply_voltage_v, s.feed_rate_parts_per_min) == \
        (None, None, None)
    assert s.counters == {"messages": 0} and f.heard_s == -math.inf
    f.on_vector("prediction/bowl_acceleration", {"y": 1.0, "z": 2.0}, 1.0)
    f.on_vector("prediction/floor_force", {"y": 3.0, "z": 4.0}, 1.0)
    s = f.snapshot(0.0, 1.0)
    assert s.predicted_m_s2["bowl_angular"] == 0.0 and s.floor_force["torque"] == 0.0


def test_a_status_older_than_stale_s_no_longer_counts():
    """Catches the staleness window off (a status exactly STALE_S old is still fresh, one
    older is not), the worst of the fresh statuses taken as the best or the last, or the
    values of a stale node merged in."""
    f = TopicFeeder(NS)
    f.on_status(f"{NS}/a: x", 2, "old error", {"state": "lost"}, 10.0)
    f.on_status(f"{NS}/b: y", 0, "fine", {"state": "tracking"}, 12.0)
    f.on_status(f"{NS}/c: z", 1, "warned", {}, 12.0)
    assert (f.snapshot(0.0, 10.0 + STALE_S).level, f.snapshot(0.0, 10.0 + STALE_S).message) \
        == (2, "old error")
    later = f.snapshot(0.0, 10.0 + STALE_S + 0.5)
    assert (later.level, later.message, later.state) == (1, "warned", "tracking")
    assert f.snapshot(0.0, 12.0 + STALE_S + 0.5).level == 3
    assert f.heard_s == 12.0
    f.on_value("drive/frequency", 50.0, 11.0)         # an older wall time does not go back
    assert f.heard_s == 12.0


def test_a_stopped_or_timed_out_feeder_has_no_target_and_its_alarms():
    """Catches the target shown while the track control stops the feeder or a time-out is
    latched, the time-out not raised as its alarm, or an ERROR naming strikes not raised as
    the strike alarm (and a WARN that names them raised)."""
    for state in ("stopping", "stopped"):
        f = TopicFeeder(NS)
        f.on_status(f"{NS}/c: c", 0, "ok", {"state": state,
                                             "target_bowl_acceleration_m_s2": "16"}, 1.0)
        assert f.snapshot(0.0, 1.0).target_acceleration_m_s2 == 0.0
    f = TopicFeeder(NS)
    f.on_status(f"{NS}/c: c", 2, "armature strikes its stop", {
        "state": "tracking", "target_bowl_acceleration_m_s2": "16",
        "track_control_state": "sensor-timeout"}, 1.0)
    s = f.snapshot(0.0, 1.0)
    assert s.target_acceleration_m_s2 == 0.0
    assert s.alarms == {"strike": True, "starved": False, "sensor_timeout": True}
    f.on_status(f"{NS}/c: c", 1, "strikes predicted", {"state": "tracking"}, 1.0)
    assert f.snapshot(0.0, 1.0).alarms["strike"] is False
    f.on_status(f"{NS}/c: c", 2, "lost the resonance", {"state": "tracking"}, 1.0)
    assert f.snapshot(0.0, 1.0).alarms["strike"] is False
    f.on_status(f"{NS}/c: c", 0, "ok", {"state": "tracking",
                                         "target_bowl_acceleration_m_s2": "nan"}, 1.0)
    assert f.snapshot(0.0, 1.0).target_acceleration_m_s2 == 0.0


def test_the_station_from_its_counts_or_its_scalar_topics():
    """Catches the station's counts mapped to other keys, the scalar topics not used when no
    counts message came, or a starved machine not raised as the starved alarm."""
    f = TopicFeeder(NS)
    f.on_value("station/queue_length", 7, 1.0)
    f.on_value("station/parts_delivered", 30, 1.0)
    f.on_value("station/machine_starved", True, 1.0)
    s = f.snapshot(0.0, 1.0)
    assert s.station == {"queue_parts": 7, "queue_capacity_parts": None,
                         "parts_on_track": None, "parts_in_bowl": None,
                         "parts_in_hopper": None, "parts_added": None,
                         "parts_delivered": 30, "machine_starved": True, "sensors": {}}
    assert s.alarms["starved"] is True
    f.on_counts({"queue_length": 9, "parts_on_track": 11, "parts_in_bowl": 310,
                 "parts_in_hopper": 1000, "parts_added": 4, "parts_delivered": 33,
                 "machine_starved": False}, 2.0)
    s = f.snapshot(0.0, 2.0)
    assert s.station == {"queue_parts": 9, "queue_capacity_parts": None,
                         "parts_on_track": 11, "parts_in_bowl": 310, "parts_in_hopper": 1000,
                         "parts_added": 4, "parts_delivered": 33, "machine_starved": False,
                         "sensors": {}}
    assert s.alarms["starved"] is False
    only_queue = TopicFeeder(NS)
    only_queue.on_value("station/queue_length", 3, 1.0)
    assert only_queue.snapshot(0.0, 1.0).station["machine_starved"] is False


def test_a_feeder_owns_only_the_statuses_of_its_own_nodes():
    """Catches a status of a deeper or another namespace (or a name with a colon in its
    message part) taken as this feeder's."""
    f = TopicFeeder("/line1/feeder_a")
    assert f.owns("/line1/feeder_a/feeder_controller_node: controller")
    assert f.owns("/line1/feeder_a/feeder_model_node: a: b")
    assert not f.owns("/line1/feeder_a/sub/node: x")
    assert not f.owns("/line1/feeder_ab/node: x")
    assert not f.owns("/line1/node: /line1/feeder_a/x")


def test_values_that_are_not_finite_numbers_are_none():
    """Catches a NaN, an infinity or a text value put into the snapshot as a number (JSON has
    no NaN), or an integer count left unconverted."""
    from feeder_model.view.topic_feeder import _float, _int
    assert _float("2.5") == 2.5 and _float(3) == 3.0
    assert (_float(math.nan), _float(-math.inf), _float("x"), _float(None)) == \
        (None, None, None, None)
    assert _int(None) is None and _int(4.0) == 4 and isinstance(_int(4.0), int)


# ---------------------------------------------------------------------- the operator's commands
def test_the_operator_holds_the_track_controls_command_and_nothing_else():
    """Catches the operator's hold not switching the feeder off (or switching it on against
    the track control), the held state hiding a latched time-out, or an attribute write that
    lands on the wrapper instead of the track control (its timers would fork)."""
    from feeder_model.view.operator import OperatorTrack
    track = SimpleNamespace(feeder_on=True, state="feeding", error=False)
    op = OperatorTrack(track)
    assert op.feeder_on is True and op.state == "feeding" and op.held is False
    op.held = True
    assert op.feeder_on is False and op.state == "operator-stop"
    assert track.__dict__.get("held") is None                 # the hold is the operator's
    track.state = "sensor-timeout"
    assert op.state == "sensor-timeout"
    op.error = True                                           # written through
    assert track.error is True and op.error is True
    op.held = False
    track.feeder_on = False
    assert op.feeder_on is False and op.state == "sensor-timeout"


def test_a_command_result_is_its_message():
    """Catches the command_result message with a field from another attribute."""
    from feeder_model.view.operator import COMMANDS, CommandResult
    assert COMMANDS == ("soft_stop", "restart", "reset_timeout")
    r = CommandResult("/ns", "restart", True, "soft start")
    assert r.to_message() == {"command": "restart", "accepted": True, "reason": "soft start"}


FAULTS_FILE = __import__("pathlib").Path(__file__).with_name("view_faults.yaml")


def _fault_run(namespace="/faults/starving"):
    from feeder_model.view.feeder_run import FeederRun
    from feeder_model.view.line_file import read_line
    return FeederRun(read_line(FAULTS_FILE, [namespace])[0])


def test_operator_commands_are_counted_and_refused_with_their_reason():
    """Catches an unknown command counted (or raising), a second soft stop accepted, a
    restart without a stop accepted, the counts of received and accepted commands mixed up,
    or a reason that does not say why."""
    run = _fault_run("/faults/steady")
    unknown = run.command("explode")
    assert (unknown.namespace, unknown.command, unknown.accepted) == \
        ("/faults/steady", "explode", False)
    assert unknown.reason == "unknown command 'explode' (one of soft_stop, restart, " \
                             "reset_timeout)"
    first = run.command("soft_stop")
    assert (first.command, first.accepted, first.reason) == ("soft_stop", True,
                                                             "soft stop over 0.5 s")
    assert run.operator.held is True and run.target_acceleration_m_s2 == 0.0
    again = run.command("soft_stop")
    assert (again.accepted, again.reason) == (False, "already stopped by the operator")
    restart = run.command("restart")
    assert (restart.accepted, restart.reason) == (True,
                                                  "soft start at the tracked operating point")
    assert run.operator.held is False
    assert run.target_acceleration_m_s2 == 16.0
    assert run.command("restart").reason == "not stopped by the operator"
    reset = run.command("reset_timeout")
    assert (reset.accepted, reset.reason) == (False, "no sensor time-out latched")
    assert run.operator_commands == {"soft_stop": 2, "restart": 2, "reset_timeout": 1}
    assert run.operator_accepted == {"soft_stop": 1, "restart": 1, "reset_timeout": 0}


def test_a_restart_while_the_track_control_holds_the_feeder_says_so():
    """Catches a restart under a switched-off track control reported as a soft start."""
    run = _fault_run()
    run.command("soft_stop")
    run.operator._track.feeder_on = False
    result = run.command("restart")
    assert result.accepted
    assert result.reason == f"released; track control holds the feeder ({run.operator.state})"


def test_a_sensor_time_out_fault_latches_stops_and_is_reset():
    """Catches an injected time-out that does not latch the track control's error or switch
    the feeder off, one accepted twice or on a feeder without track control, or a reset that
    does not clear it."""
    run = _fault_run()
    for _ in range(20):
        run.step()
    assert run.operator.feeder_on
    result = run.inject("sensor_timeout")
    assert (result.namespace, result.command, result.accepted, result.reason) == \
        ("/faults/starving", "fault:sensor_timeout", True, "sensor time-out latched")
    assert run.operator.error is True and run.operator.feeder_on is False
    assert run.operator.state == "sensor-timeout"
    assert run.target_acceleration_m_s2 == 0.0
    again = run.inject("sensor_timeout")
    assert (again.accepted, again.reason) == (False, "a time-out is latched already")
    reset = run.command("reset_timeout")
    assert (reset.accepted, reset.reason) == (True, "sensor time-out reset")
    assert run.operator.error is False
    assert run.operator_accepted["reset_timeout"] == 1
    steady = _fault_run("/faults/steady").inject("sensor_timeout")
    assert (steady.accepted, steady.reason) == (False, "no track control")


def test_a_starve_fault_empties_the_bowl_and_hopper():
    """Catches a starve that leaves parts in the bowl or the hopper, one accepted on a feeder
    without a station, or an unknown fault applied."""
    run = _fault_run()
    result = run.inject("starve")
    assert (result.command, result.accepted, result.reason) == \
        ("fault:starve", True, "bowl and hopper emptied")
    assert (run.station.station.bowl, run.station.station.hopper) == (0, 0)
    steady = _fault_run("/faults/steady")
    assert (steady.inject("starve").accepted, steady.inject("starve").reason) == \
        (False, "no station")
    unknown = steady.inject("flood")
    assert (unknown.accepted, unknown.reason) == \
        (False, "unknown fault 'flood' (one of starve, sensor_timeout)")


def test_a_feeder_run_steps_its_plant_and_counts_its_commands():
    """Catches a step that does not tick the plant once per measurement period, drive
    commands not sent to both the plant and the prediction (sent != applied), or a held
    operator stop reported without its phase and frequency."""
    run = _fault_run("/faults/steady")
    period = run.period_s
    for _ in range(30):
        run.step()
    assert run.ticks == 30 and run.time_s == pytest.approx(30 * period)
    assert run.commands_sent > 0 and run.commands_applied == run.commands_sent
    assert run.service.frequency_hz == run.plant.frequency_command_hz
    assert run.snapshot(5.0).wall_s == 5.0


def test_an_operator_stop_of_a_driving_feeder_says_so_in_its_status():
    """Catches a held feeder whose OK status does not say it is stopped by the operator, at
    which frequency and that a restart soft-starts there (the page shows this line)."""
    from feeder_model.control.track_drive import DRIVING
    run = _fault_run("/faults/steady")
    while run.controller.state not in DRIVING:
        assert run.time_s < 30.0, "the controller never reached its operating point"
        run.step()
    run.command("soft_stop")
    run.step()
    assert run.drive.phase == "stopping"
    status = run.status()
    assert status.level == Level.OK
    assert status.message == (f"stopping by the operator (soft_stop) at "
                              f"{run.controller.frequency_hz:.2f} Hz; restart soft-starts there")
    assert run.snapshot(0.0).state == "stopping"


def test_a_starved_machine_is_a_warning_of_the_feeder():
    """Catches the station's starved machine left out of the feeder's diagnostics."""
    run = _fault_run()
    run.station = SimpleNamespace(station=SimpleNamespace(machine_starved=True))
    status = run.status()
    assert status.level == Level.WARN
    assert status.message == "machine starved: no part at the pick point"


# ---------------------------------------------------------------------- the embedded view
def test_the_feeder_kinds_are_the_servers_channels_of_each_feeder():
    """Catches a feeder's station, voltage drive or flexible bowl read from another key, or
    the feeders out of file order."""
    from feeder_model.files.config_files import resolve_config
    from feeder_model.view.line_file import read_line
    from feeder_model.view.live import feeder_kinds
    specs = read_line(resolve_config("line_example"))
    assert feeder_kinds(specs) == [("/line1/feeder_a", True, False, False),
                                   ("/line1/feeder_b", False, False, False),
                                   ("/line1/feeder_c", False, False, False),
                                   ("/line2/feeder_a", False, False, False)]


# ---------------------------------------------------------------------- the line's clock
def _steady_runner(**kw):
    from feeder_model.view.line_file import read_line
    from feeder_model.view.line_runner import LineRunner
    return LineRunner(read_line(FAULTS_FILE, ["/faults/steady"]), **kw)


def test_a_line_refuses_a_speed_or_update_period_that_is_not_positive():
    """Catches a zero or negative speed (the line would never advance, or run backwards) or
    an update period that is zero, negative or infinite accepted, or a refusal that does not
    name the key and the value."""
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.view.line_runner import LineRunner
    for speed in (0.0, -1.0, math.nan):
        with pytest.raises(FeederConfigError) as err:
            LineRunner((), speed=speed)
        assert str(err.value) == f"speed={speed!r}: must be positive (line s per wall s)"
    for period in (0.0, -0.1, math.inf, math.nan):
        with pytest.raises(FeederConfigError) as err:
            LineRunner((), update_period_s=period)
        assert str(err.value) == f"update_period_s={period!r}: must be a positive time (s)"
    runner = LineRunner((), speed=3, update_period_s=0.25)
    assert (runner.speed, runner.update_period_s) == (3.0, 0.25)
    assert isinstance(runner.speed, float) and runner.namespaces == []


def test_the_line_publishes_one_snapshot_per_update_period_of_line_time():
    """Catches an update published at the wrong line time (the period's multiple), one
    skipped or doubled when an advance ends between updates, the line's clock not at the
    advance's end, or a snapshot without every feeder."""
    stamps = []
    runner = _steady_runner(speed=math.inf, update_period_s=0.1, on_snapshot=stamps.append)
    assert runner.namespaces == ["/faults/steady"]
    runner.advance_to(0.25)
    assert [s.stamp_s for s in stamps] == pytest.approx([0.1, 0.2])
    assert runner.time_s == 0.25 and runner.updates == 2
    runner.advance_to(0.3)
    assert [s.stamp_s for s in stamps] == pytest.approx([0.1, 0.2, 0.3])
    assert runner.latest is stamps[-1]
    assert [f.namespace for f in runner.latest.feeders] == ["/faults/steady"]
    feeder = runner.feeders[0]
    assert feeder.time_s == pytest.approx(0.3, abs=feeder.period_s)
    assert runner.latest.feeders[0].stamp_s == feeder.time_s


def test_faults_and_commands_queued_from_any_thread_apply_at_the_next_step():
    """Catches a fault applied as an operator command (or a command as a fault), a command
    applied before the line's next step, or its result not reported."""
    results = []
    runner = _steady_runner(speed=math.inf, on_command=results.append)
    runner.inject("/faults/steady", "starve")
    runner.submit("/faults/steady", "soft_stop", "client 3")
    runner.inject("/nope", "starve")
    assert results == []
    runner.advance_to(0.05)
    assert [(r.command, r.accepted) for r in results] == [
        ("fault:starve", False), ("soft_stop", True), ("starve", False)]
    assert results[0].reason == "no station"
    assert results[2].reason == "no feeder '/nope' in this line"
    assert runner.feeders[0].operator_commands["soft_stop"] == 1


def test_the_line_in_its_thread_keeps_to_its_speed_and_stops():
    """Catches a real-time line that runs ahead of the wall clock times its speed (or never
    advances), a thread that does not end on stop(), or a duration not kept."""
    import time
    runner = _steady_runner(speed=2.0, update_period_s=0.05)
    start = time.monotonic()
    runner.start()
    assert runner.running
    while runner.time_s < 0.2:
        assert time.monotonic() - start < 60.0, "the line does not advance"
        time.sleep(0.01)
        assert runner.time_s <= 2.0 * (time.monotonic() - start) + 0.05 + 1e-9
    runner.stop()
    assert not runner.running and runner.error is None
    ended = _steady_runner(speed=math.inf)
    ended.run(duration_s=0.0)
    assert ended.time_s == 0.0                       # no time to run: no step
    fast = _steady_runner(speed=math.inf, update_period_s=0.1)
    fast.start(duration_s=0.5)
    fast._thread.join(60.0)
    assert not fast.running and fast.time_s > 0.0 and fast.error is None


def test_an_error_in_the_lines_thread_is_kept_for_the_front_end():
    """Catches an exception in the line's thread lost (the view would serve a frozen line
    as if it ran)."""
    runner = _steady_runner(speed=math.inf)

    def broken():
        raise RuntimeError("plant exploded")
    runner.feeders[0].step = broken
    runner.start()
    runner._thread.join(60.0)
    assert not runner.running
    assert isinstance(runner.error, RuntimeError) and str(runner.error) == "plant exploded"


class _CountingFeeder:
    """A feeder of fixed period that sets the runner's stop after its ``stop_after``-th step
    (a stop that arrives while the line is stepping its feeders)."""

    def __init__(self, period_s, runner=None, stop_after=None):
        self.time_s, self.period_s, self.steps = 0.0, period_s, 0
        self.runner, self.stop_after = runner, stop_after

    def step(self):
        self.time_s += self.period_s
        self.steps += 1
        if self.runner is not None and self.steps == self.stop_after:
            self.runner._stop.set()


def test_a_stop_while_stepping_leaves_every_feeder_within_a_period_of_the_line():
    """Three feeders, the second stops the line at its 7th step while the line catches up on
    1 s at once: every feeder ends within one period of the line's time, which is that of
    the feeder furthest behind. Bug: feeders stepped one after the other to the update's
    end and the stop taken mid-way (the first feeder 0.02 s ahead of the line's 5.60 s in a
    full run; the test of the abusive clients failed on it)."""
    from feeder_model.view.line_runner import LineRunner
    runner = LineRunner((), update_period_s=0.5)
    runner.feeders = [_CountingFeeder(0.01), _CountingFeeder(0.01, runner, stop_after=7),
                      _CountingFeeder(0.02)]
    runner.advance_to(1.0)
    times = [f.time_s for f in runner.feeders]
    assert runner.time_s == pytest.approx(min(times))
    assert max(times) - runner.time_s <= 0.02 + 1e-12     # the slow feeder's one period
    assert runner.feeders[1].steps == 7 and runner.updates == 0
