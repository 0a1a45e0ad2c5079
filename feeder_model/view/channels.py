"""The live view's channels: topic names, schemas, and a feeder's snapshot as messages.

Per feeder, under its namespace ``NS`` (``/line1/feeder_a``), with the ROS graph's topic names
and message shapes where the graph has the topic (``NS/drive/frequency`` is the
``std_msgs/msg/Float64`` the controller publishes, as JSON), and ``NS/view/...`` for what the
view adds; one line status ``/line/view/status`` and the line's ``/diagnostics``. Every topic,
its fields and units: docs/view.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

from feeder_model.view import schemas as S
from feeder_model.view.snapshot import FeederSnapshot

LINE_STATUS_TOPIC = "/line/view/status"
DIAGNOSTICS_TOPIC = "/diagnostics"
STATUS = "view/status"
COMMAND = "view/command"
COMMAND_RESULT = "view/command_result"


@dataclass(frozen=True)
class ChannelDef:
    """One per-feeder channel.

    Attributes
    ----------
    name : str
        The topic relative to the feeder's namespace.
    schema : dict
        Its JSON schema (``title``: the schema name).
    build : callable
        ``build(snapshot)`` -> the message (dict), or None when the feeder has no such value.
    needs : str
        ``""`` (every feeder), ``station``, ``force``, ``voltage`` or ``flexible`` (a
        flexible bowl's rim): the feeders that have it.
    """

    name: str
    schema: dict
    build: Callable
    needs: str = ""


def _stamp(stamp_s: float) -> dict:
    """``builtin_interfaces/Time`` of ``stamp_s`` (s): whole seconds (floored) and 0 to
    999 999 999 ns; a fraction that rounds to a whole second carries into the seconds."""
    sec = math.floor(stamp_s)
    nanosec = int(round((stamp_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return {"sec": int(sec), "nanosec": nanosec}


def _header(s: FeederSnapshot) -> dict:
    return {"stamp": _stamp(s.stamp_s), "frame_id": s.namespace.strip("/").replace("/", "_")}


def _vector(x=0.0, y=0.0, z=0.0) -> dict:
    return {"x": x, "y": y, "z": z}


def _data(value) -> Optional[dict]:
    return None if value is None else {"data": value}


def status_message(s: FeederSnapshot) -> dict:
    """``NS/view/status`` (the page's channel)."""
    st = s.station or {}
    return {"stamp_s": s.stamp_s, "wall_time_s": s.wall_s, "feeder": s.namespace,
            "state": s.state, "level": s.level, "message": s.message,
            "bowl_acceleration_m_s2": s.measured_vertical_m_s2,
            "target_acceleration_m_s2": s.target_acceleration_m_s2,
            "frequency_hz": s.frequency_hz,
            "feed_rate_parts_per_min": s.feed_rate_parts_per_min,
            "queue_parts": st.get("queue_parts"),
            "queue_capacity_parts": st.get("queue_capacity_parts"),
            "parts_delivered": st.get("parts_delivered"), "alarms": dict(s.alarms)}


def _predicted_accel(s: FeederSnapshot) -> Optional[dict]:
    p = s.predicted_m_s2
    if not p:
        return None
    return {"header": _header(s), "accel": {
        "linear": _vector(0.0, p["bowl_tangential"], p["bowl_vertical"]),
        "angular": _vector(0.0, 0.0, p["bowl_angular"])}}


def _rim(s: FeederSnapshot) -> Optional[dict]:
    """The flexible bowl's rim, laid out as ``feeder_model_node`` publishes it: linear.z
    vertical, linear.y tangential, linear.x radial (m/s^2)."""
    p = s.predicted_m_s2
    if "rim_vertical" not in p:
        return None
    return {"header": _header(s), "accel": {
        "linear": _vector(p["rim_radial"], p["rim_tangential"], p["rim_vertical"]),
        "angular": _vector()}}


def _floor(s: FeederSnapshot) -> Optional[dict]:
    f = s.floor_force
    if not f:
        return None
    return {"header": _header(s), "wrench": {"force": _vector(0.0, f["tangential"],
                                                              f["vertical"]),
                                             "torque": _vector(0.0, 0.0, f["torque"])}}


def _measured(s: FeederSnapshot) -> Optional[dict]:
    if s.measured_vertical_m_s2 is None:
        return None
    return {"header": _header(s), "accel": {
        "linear": _vector(0.0, s.measured_tangential_m_s2 or 0.0, s.measured_vertical_m_s2),
        "angular": _vector()}}


def _phase(s: FeederSnapshot) -> Optional[dict]:
    if s.measured_vertical_phase_deg is None:
        return None
    return {"header": _header(s), "vector": _vector(0.0, 0.0, s.measured_vertical_phase_deg)}


def _controller(s: FeederSnapshot) -> dict:
    return {"stamp_s": s.stamp_s, "state": s.state, "controller_state": s.controller_state,
            "track_state": s.track_state, "target_acceleration_m_s2": s.target_acceleration_m_s2,
            "frequency_hz": s.frequency_hz, "magnet_force_n": s.magnet_force_n,
            "parts_mass_estimate_kg": s.parts_mass_estimate_kg,
            "parts_mass_error_kg": s.parts_mass_error_kg, "parts_mass_kg": s.parts_mass_kg}


def _counts(s: FeederSnapshot) -> Optional[dict]:
    st = s.station
    if st is None:
        return None
    return {"stamp_s": s.stamp_s, "queue_length": st["queue_parts"],
            "queue_capacity": st["queue_capacity_parts"], "parts_on_track": st["parts_on_track"],
            "parts_in_bowl": st["parts_in_bowl"], "parts_added": st["parts_added"],
            "parts_delivered": st["parts_delivered"], "parts_in_hopper": st["parts_in_hopper"],
            "machine_starved": st["machine_starved"], "sensors": dict(st["sensors"])}


def diagnostic_status(s: FeederSnapshot) -> dict:
    """The feeder's ``diagnostic_msgs/DiagnosticStatus`` (as the ROS nodes name theirs)."""
    values = [("state", s.state), ("track_state", s.track_state),
              ("drive_frequency_hz", f"{s.frequency_hz:.6g}"),
              ("magnet_force_n", f"{s.magnet_force_n:.6g}"),
              ("feed_rate_parts_per_min", "" if s.feed_rate_parts_per_min is None
               else f"{s.feed_rate_parts_per_min:.4g}"),
              ("regime", s.regime or "")]
    values += [(k, str(v)) for k, v in s.counters.items() if not isinstance(v, dict)]
    return {"level": s.level, "name": f"{s.namespace}: feeder", "message": s.message,
            "hardware_id": s.namespace, "values": [{"key": k, "value": v} for k, v in values]}


def _station_value(key: str) -> Callable:
    return lambda s: None if s.station is None else {"data": s.station[key]}


FEEDER_CHANNELS = (
    ChannelDef(STATUS, S.VIEW_STATUS, status_message),
    ChannelDef("drive/frequency", S.FLOAT64, lambda s: {"data": s.frequency_hz}),
    ChannelDef("drive/amplitude", S.FLOAT64, lambda s: {"data": s.magnet_force_n}, "force"),
    ChannelDef("drive/voltage", S.FLOAT64, lambda s: _data(s.supply_voltage_v), "voltage"),
    ChannelDef("prediction/bowl_acceleration", S.ACCEL_STAMPED, _predicted_accel),
    ChannelDef("prediction/rim_acceleration", S.ACCEL_STAMPED, _rim, "flexible"),
    ChannelDef("prediction/floor_force", S.WRENCH_STAMPED, _floor),
    ChannelDef("prediction/feed_rate", S.FLOAT64, lambda s: _data(s.feed_rate_parts_per_min)),
    ChannelDef("view/feed", S.FEED, lambda s: {
        "stamp_s": s.stamp_s, "feed_rate_parts_per_min": s.feed_rate_parts_per_min,
        "regime": s.regime}),
    ChannelDef("measurement/bowl_acceleration", S.ACCEL_STAMPED, _measured),
    ChannelDef("measurement/bowl_phase", S.VECTOR3_STAMPED, _phase),
    ChannelDef("measurement/coil_current", S.FLOAT64, lambda s: _data(s.coil_current_rms_a),
               "voltage"),
    ChannelDef("view/coil", S.COIL, lambda s: None if s.strikes is None else {
        "stamp_s": s.stamp_s, "coil_current_rms_a": s.coil_current_rms_a,
        "least_air_gap_m": s.least_air_gap_m, "strikes": s.strikes}, "voltage"),
    ChannelDef("estimate/parts_mass", S.FLOAT64, lambda s: {"data": s.parts_mass_estimate_kg}),
    ChannelDef("view/controller", S.CONTROLLER, _controller),
    ChannelDef("station/queue_length", S.UINT, _station_value("queue_parts"), "station"),
    ChannelDef("station/parts_delivered", S.UINT, _station_value("parts_delivered"), "station"),
    ChannelDef("station/machine_starved", S.BOOL, _station_value("machine_starved"),
               "station"),
    ChannelDef("station/counts", S.STATION_COUNTS, _counts, "station"),
    ChannelDef("view/counters", S.COUNTERS, lambda s: {"stamp_s": s.stamp_s, **s.counters}),
    ChannelDef("view/diagnostics", S.DIAGNOSTIC_STATUS, diagnostic_status),
)


def channels_for(namespace: str, station: bool, voltage: bool, flexible: bool = False) -> list:
    """``(topic, ChannelDef)`` of one feeder's channels."""
    has = {"": True, "station": station, "force": not voltage, "voltage": voltage,
           "flexible": flexible}
    return [(topic(namespace, c.name), c) for c in FEEDER_CHANNELS if has[c.needs]]


def topic(namespace: str, name: str) -> str:
    """``/line1/feeder_a`` + ``view/status`` -> ``/line1/feeder_a/view/status``."""
    return f"{namespace.rstrip('/')}/{name}"


def line_status(stamp_s: float, wall_s: float, snapshots) -> dict:
    """``/line/view/status``: the line total."""
    rates = [s.feed_rate_parts_per_min or 0.0 for s in snapshots]
    delivered = [s.station["parts_delivered"] for s in snapshots if s.station is not None]
    return {"stamp_s": stamp_s, "wall_time_s": wall_s,
            "feeders": [s.namespace for s in snapshots],
            "feed_rate_parts_per_min": float(sum(rates)),
            "parts_delivered": int(sum(delivered)),
            "worst_level": max((s.level for s in snapshots), default=0)}


def diagnostics(stamp_s: float, snapshots) -> dict:
    """``/diagnostics``: every feeder's status in one ``diagnostic_msgs/msg/DiagnosticArray``."""
    return {"header": {"stamp": _stamp(stamp_s), "frame_id": ""},
            "status": [diagnostic_status(s) for s in snapshots]}
