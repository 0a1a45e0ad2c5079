"""A feeder's state at one instant, as the live view shows it (plain numbers, SI units).

:func:`snapshot_of` reads a :class:`~feeder_model.view.feeder_run.FeederRun`; the channels
(:mod:`feeder_model.view.channels`) turn a snapshot into messages. ``None`` stands for a value
the feeder does not have (no station, no prediction yet, no voltage drive) or that is not
finite (JSON has no NaN).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional


def _num(value) -> Optional[float]:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class FeederSnapshot:
    """One feeder now (units in the names: s, Hz, N, V, m/s^2, kg, A, m, parts)."""

    namespace: str
    stamp_s: float                    # the feeder's clock
    wall_s: float                     # time.time() when the line computed it
    frequency_hz: float               # the drive in force (the virtual feeder's)
    magnet_force_n: float
    supply_voltage_v: Optional[float]
    measured_vertical_m_s2: Optional[float]
    measured_tangential_m_s2: Optional[float]
    measured_vertical_phase_deg: Optional[float]
    predicted_m_s2: dict              # the prediction's accelerations by name ({} before)
    floor_force: dict                 # vertical N, tangential N, torque N m ({} before)
    feed_rate_parts_per_min: Optional[float]
    regime: Optional[str]
    coil_current_rms_a: Optional[float]
    least_air_gap_m: Optional[float]
    strikes: Optional[int]
    state: str
    controller_state: str
    target_acceleration_m_s2: float
    parts_mass_estimate_kg: float
    parts_mass_error_kg: Optional[float]
    parts_mass_kg: float              # the virtual feeder's (truth)
    track_state: str
    level: int
    message: str
    station: Optional[dict]           # queue, capacity, counts, sensors (None: no station)
    alarms: dict
    counters: dict = field(default_factory=dict)


def _station(run) -> Optional[dict]:
    if run.station is None:
        return None
    st = run.station.station
    return {"queue_parts": int(st.queue), "queue_capacity_parts": int(st.capacity),
            "parts_on_track": int(run.station.parts_on_track), "parts_in_bowl": int(st.bowl),
            "parts_in_hopper": int(st.hopper), "parts_added": int(st.added),
            "parts_delivered": int(st.delivered), "machine_starved": bool(st.machine_starved),
            "sensors": {name: bool(c) for name, c in st.covered.items()}}


def _feed(run) -> tuple:
    try:
        feed = run.service.conveying()
    except Exception:  # noqa: BLE001 - the prediction's status reports a conveying problem
        feed = None
    if feed is None:
        return None, None
    rate = 0.0 if feed.magnet_force_n == 0.0 else feed.feed_rate
    return _num(rate), feed.regime


def _strikes(run, voltage: bool) -> bool:
    """The armature strikes its stop (the virtual feeder's ERROR, within its last second) or
    the prediction says it would (hammering)."""
    supply = run.service.supply
    if supply is not None and supply.hammering:
        return True
    return bool(voltage and int(run.plant.status().level) >= 2)


def snapshot_of(run, wall_s: float) -> FeederSnapshot:
    """The snapshot of a :class:`~feeder_model.view.feeder_run.FeederRun` now."""
    m, ctl, plant, prediction = run.measurement, run.controller, run.plant, run.service.prediction
    rate, regime = _feed(run)      # first: the status has the conveying's warning
    status = run.status()
    state = dict(status.values).get("state", ctl.state.value)
    if run.operator.held and run.drive.phase in ("stopping", "stopped"):
        state = run.drive.phase   # held during a search: the stop waits for the operating point
    station = _station(run)
    voltage = getattr(plant, "coil_current_rms_a", None) is not None
    track = run.operator
    return FeederSnapshot(
        namespace=run.namespace, stamp_s=run.time_s, wall_s=wall_s,
        frequency_hz=float(plant.stepper.frequency_hz),
        magnet_force_n=float(m.magnet_force_n if m is not None else 0.0),
        supply_voltage_v=_num(getattr(plant.stepper, "supply_voltage_v", None)),
        measured_vertical_m_s2=_num(m.vertical) if m else None,
        measured_tangential_m_s2=_num(m.tangential) if m else None,
        measured_vertical_phase_deg=_num(m.vertical_phase_deg) if m else None,
        predicted_m_s2=dict(prediction.accelerations) if prediction is not None else {},
        floor_force=dict(prediction.floor_forces) if prediction is not None else {},
        feed_rate_parts_per_min=rate, regime=regime,
        coil_current_rms_a=_num(plant.coil_current_rms_a) if voltage else None,
        least_air_gap_m=_num(plant.least_gap_m) if voltage else None,
        strikes=int(plant.strikes) if voltage else None,
        state=str(state), controller_state=ctl.state.value,
        target_acceleration_m_s2=run.target_acceleration_m_s2,
        parts_mass_estimate_kg=float(ctl.parts_mass_estimate),
        parts_mass_error_kg=_num(ctl.parts_mass_error),
        parts_mass_kg=float(plant.parts_mass), track_state=track.state,
        level=int(status.level), message=status.message, station=station,
        alarms={"strike": _strikes(run, voltage),
                "starved": bool(station and station["machine_starved"]),
                "sensor_timeout": bool(track.error)},
        counters={"ticks": run.ticks, "commands_sent": run.commands_sent,
                  "commands_applied": run.commands_applied,
                  "operator_commands": dict(run.operator_commands),
                  "operator_accepted": dict(run.operator_accepted)})
