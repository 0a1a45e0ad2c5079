"""JSON schemas of the live view's channels (JSON Schema draft 2020-12, ``jsonschema``
encoding of the Foxglove protocol), with ROS message names where a message has the shape of
the ROS message the graph publishes (``std_msgs/msg/Float64`` is ``{"data": number}``).
"""

from __future__ import annotations

NUMBER = {"type": "number"}
INTEGER = {"type": "integer"}
STRING = {"type": "string"}
BOOLEAN = {"type": "boolean"}


def nullable(schema: dict) -> dict:
    """``schema`` for a value that may be null (a value the feeder does not have).

    Declared by the value's own ``type`` with ``"nullable": true`` (OpenAPI's keyword; JSON
    Schema validators ignore it), not as ``anyOf: [schema, null]`` or ``type: [.., "null"]``:
    Lichtblick's and Foxglove's JSON-schema reader (``parseJsonSchema``) takes one ``type``
    string per field and refuses the whole channel otherwise ("Failed to parse channel
    schema"), which left every panel on ``NS/view/status`` empty.
    """
    return {**schema, "nullable": True}


def obj(properties: dict, title: str = "", description: str = "") -> dict:
    """An object schema; every property required."""
    out = {"type": "object", "properties": properties, "required": list(properties)}
    if title:
        out["title"] = title
    if description:
        out["description"] = description
    return out


def described(schema: dict, text: str) -> dict:
    """``schema`` with a description (the unit)."""
    return {**schema, "description": text}


TIME = obj({"sec": INTEGER, "nanosec": INTEGER})
HEADER = obj({"stamp": TIME, "frame_id": STRING})
VECTOR3 = obj({"x": NUMBER, "y": NUMBER, "z": NUMBER})

FLOAT64 = obj({"data": NUMBER}, "std_msgs/msg/Float64")
UINT = obj({"data": INTEGER}, "std_msgs/msg/UInt64")
BOOL = obj({"data": BOOLEAN}, "std_msgs/msg/Bool")
ACCEL_STAMPED = obj({"header": HEADER, "accel": obj({"linear": VECTOR3, "angular": VECTOR3})},
                    "geometry_msgs/msg/AccelStamped")
WRENCH_STAMPED = obj({"header": HEADER, "wrench": obj({"force": VECTOR3, "torque": VECTOR3})},
                     "geometry_msgs/msg/WrenchStamped")
VECTOR3_STAMPED = obj({"header": HEADER, "vector": VECTOR3}, "geometry_msgs/msg/Vector3Stamped")
KEY_VALUE = obj({"key": STRING, "value": STRING})
DIAGNOSTIC_STATUS = obj({"level": described(INTEGER, "0 OK, 1 WARN, 2 ERROR, 3 STALE"),
                         "name": STRING, "message": STRING, "hardware_id": STRING,
                         "values": {"type": "array", "items": KEY_VALUE}},
                        "diagnostic_msgs/msg/DiagnosticStatus")
DIAGNOSTIC_ARRAY = obj({"header": HEADER,
                        "status": {"type": "array", "items": DIAGNOSTIC_STATUS}},
                       "diagnostic_msgs/msg/DiagnosticArray")

LEVEL = described({"type": "integer", "enum": [0, 1, 2, 3]},
                  "diagnostic_msgs/DiagnosticStatus level: 0 OK, 1 WARN, 2 ERROR, 3 STALE")
VIEW_STATUS = obj({
    "stamp_s": described(NUMBER, "s, the line's clock"),
    "wall_time_s": described(NUMBER, "s since 1970 (time.time()) when the line computed it"),
    "feeder": described(STRING, "the feeder's namespace"),
    "state": described(STRING, "the controller's state (searching, starting, tracking, "
                               "force-limited, lost, no-resonance) or the track control's "
                               "(stopping, stopped)"),
    "level": LEVEL, "message": STRING,
    "bowl_acceleration_m_s2": described(nullable(NUMBER), "m/s^2, measured bowl vertical "
                                                          "acceleration amplitude"),
    "target_acceleration_m_s2": described(NUMBER, "m/s^2, the amplitude target in force "
                                                  "(0 while stopped)"),
    "frequency_hz": described(NUMBER, "Hz, the drive frequency in force"),
    "feed_rate_parts_per_min": described(nullable(NUMBER), "parts/min, predicted"),
    "queue_parts": described(nullable(INTEGER), "parts at the pick point (null: no station)"),
    "queue_capacity_parts": described(nullable(INTEGER), "parts the track holds"),
    "parts_delivered": described(nullable(INTEGER), "parts the machine took so far"),
    "alarms": obj({"strike": BOOLEAN, "starved": BOOLEAN, "sensor_timeout": BOOLEAN}),
}, "feeder_model/ViewStatus", "One feeder of the line, every update period")
LINE_STATUS = obj({
    "stamp_s": described(NUMBER, "s, the line's clock"),
    "wall_time_s": described(NUMBER, "s since 1970 when the line computed it"),
    "feeders": {"type": "array", "items": STRING},
    "feed_rate_parts_per_min": described(NUMBER, "parts/min, the sum over the feeders"),
    "parts_delivered": described(INTEGER, "parts, the sum over the stations"),
    "worst_level": LEVEL,
}, "feeder_model/LineStatus", "The line total, every update period")
COMMAND = obj({"command": {"type": "string", "enum": ["soft_stop", "restart",
                                                      "reset_timeout"]}},
              "feeder_model/ViewCommand")
COMMAND_RESULT = obj({"command": STRING, "accepted": BOOLEAN, "reason": STRING},
                     "feeder_model/ViewCommandResult")
FEED = obj({"stamp_s": NUMBER,
            "feed_rate_parts_per_min": described(nullable(NUMBER), "parts/min, predicted"),
            "regime": described(nullable(STRING), "rest, sliding, hopping or runaway")},
           "feeder_model/ViewFeed")
CONTROLLER = obj({
    "stamp_s": NUMBER, "state": STRING, "controller_state": STRING, "track_state": STRING,
    "target_acceleration_m_s2": described(NUMBER, "m/s^2 (0 while stopped)"),
    "frequency_hz": described(NUMBER, "Hz"), "magnet_force_n": described(NUMBER, "N"),
    "parts_mass_estimate_kg": described(NUMBER, "kg, the controller's load estimate"),
    "parts_mass_error_kg": described(nullable(NUMBER), "kg, its standard error"),
    "parts_mass_kg": described(NUMBER, "kg, the virtual feeder's load (truth)"),
}, "feeder_model/ViewController")
COIL = obj({"stamp_s": NUMBER,
            "coil_current_rms_a": described(nullable(NUMBER), "A RMS of one coil"),
            "least_air_gap_m": described(nullable(NUMBER), "m, over the last drive period"),
            "strikes": described(INTEGER, "armature strikes on its stop so far")},
           "feeder_model/ViewCoil")
STATION_COUNTS = obj({
    "stamp_s": NUMBER, "queue_length": INTEGER, "queue_capacity": INTEGER,
    "parts_on_track": INTEGER, "parts_in_bowl": INTEGER, "parts_added": INTEGER,
    "parts_delivered": INTEGER, "parts_in_hopper": INTEGER, "machine_starved": BOOLEAN,
    "sensors": {"type": "object", "additionalProperties": BOOLEAN,
                "description": "sensor name -> covered (a part is there)"},
}, "feeder_model/StationCounts")
COUNTERS = obj({"stamp_s": NUMBER, "ticks": INTEGER, "commands_sent": INTEGER,
                "commands_applied": INTEGER,
                "operator_commands": {"type": "object", "additionalProperties": INTEGER},
                "operator_accepted": {"type": "object", "additionalProperties": INTEGER}},
               "feeder_model/ViewCounters")
