"""The feeding station against flow balance and the classical sizing rules (Boothroyd, Groover).

References are independent of the station's code: the feed rate comes from the conveying
solver at the drive the controller holds (2 % below the resonance of mode 3, the target
vertical bowl acceleration), computed here by hand; the expected KPIs from closed forms.
Every run checks conservation (``initial + added = delivered + bowl + track``).
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import feeder_model
from feeder_model.conveying.solver import convey_feeder
from feeder_model.model import FeederModel
from feeder_model.station.feed import FeedTable
from feeder_model.station.settings import from_sections
from feeder_model.station.simulation import KPI_KEYS, Station, simulate_station

PART_MASS = 0.01  # kg
LEVEL = 300       # parts the hopper keeps in the bowl


@pytest.fixture(scope="module")
def bfv_params():
    return feeder_model.load("bfv").params


def reference_velocity(params, parts, target):
    """Conveying velocity (m/s) at the held drive, by hand: f = 0.98 f_3 (mode 3 is the BFV's
    mode in the 45-56 Hz band), force for ``target`` m/s^2 of vertical bowl acceleration."""
    model = FeederModel(params.replace(parts_mass=parts * PART_MASS))
    frequency = model.natural_frequencies[2] * 0.98
    force = target / model.predict(frequency, 1.0).acceleration[3]
    return convey_feeder(model, frequency, force).mean_velocity


def level_station(**changes):
    """Station keys with a hopper keeping the bowl at LEVEL parts."""
    keys = {"part_mass": PART_MASS, "part_length": 0.02, "track_length": 0.5,
            "initial_parts": LEVEL, "orientation_efficiency": 0.5, "machine_cycle_s": 3.0,
            "hopper_capacity_parts": 10 ** 6, "refill_rate_parts_per_s": 50.0,
            "refill_below_parts": LEVEL}
    keys.update(changes)
    return {f"station.{k}": v for k, v in keys.items()}


def assert_conserved(result):
    d = result.to_dict()
    assert d["initial_parts"] + d["parts_added"] == (d["parts_delivered"] + d["parts_in_bowl_end"]
                                                     + d["parts_on_track_end"])


def realized_theta(result):
    return 1.0 - result.rejected_parts / result.parts_emitted


# --------------------------------------------------------------------------- track control off
@pytest.mark.parametrize("supply_ratio", [0.7, 1.3])
def test_without_track_control_the_machine_starves_by_the_supply_shortfall(bfv_params,
                                                                           supply_ratio):
    """Track control off, bowl kept level: starved fraction = max(0, 1 - theta f / R_c).

    Catches a feed rate not taken from the conveying at the held drive, the orienting fraction
    applied twice or not at all, a machine that waits while a part is there (or takes one
    that is not), starving counted over the wrong time base."""
    target, theta = 16.0, 0.5
    feed = reference_velocity(bfv_params, LEVEL, target) / bfv_params.part_pitch   # parts/s
    cycle = supply_ratio / (theta * feed)            # R_c = theta f / supply_ratio
    config = from_sections(bfv_params, level_station(machine_cycle_s=cycle, track_length=0.1),
                           {"target_bowl_acceleration": target, "soft_start_s": 0.1,
                            "track_control": False})
    result = simulate_station(config, 3600.0, seed=1)
    assert_conserved(result)
    expected = max(0.0, 1.0 - realized_theta(result) * feed * cycle)
    assert result.machine_starved_fraction == pytest.approx(expected, abs=0.02)
    assert result.mean_feed_rate_parts_per_min == pytest.approx(60.0 * feed, rel=0.01)
    assert result.max_queue_parts <= result.capacity_parts == 5
    if supply_ratio > 1.0:
        assert result.recirculated_parts > 0      # the full track sends parts back


# --------------------------------------------------------------------------- single sensor
def test_single_sensor_keeps_the_machine_fed_at_duty_cycle_rc_over_theta_f(bfv_params):
    """Single-sensor control with theta f > R_c: no waiting after the first fill and a duty
    cycle R_c / (theta f) within 5 % (over whole switching cycles).

    Catches a feeder that is switched off by the passing stream (the off-delay not reset by
    the gaps between moving parts), moving parts that keep moving while the feeder is off, a
    duty cycle counted on the command instead of the vibration."""
    target, theta = 16.0, 0.5
    velocity = reference_velocity(bfv_params, LEVEL, target)
    feed = velocity / bfv_params.part_pitch
    cycle = 1.0 / (0.7 * theta * feed)                # R_c / (theta f) = 0.7
    # A 20 mm part passes the sensor in 0.02 / v = 1.2 s; the off-delay must be longer.
    assert 0.02 / velocity < 2.0
    config = from_sections(bfv_params, level_station(machine_cycle_s=cycle),
                           {"target_bowl_acceleration": target, "soft_start_s": 0.05,
                            "soft_stop_s": 0.05, "track_control": "single",
                            "sensor_position_parts": 10, "off_delay_s": 2.0,
                            "on_delay_s": 0.5})
    station = Station(config, seed=2)
    while not station.control.switches:
        station.advance_to(station.time_s + 10.0)
    starved_at_fill = station.starved_s
    station.advance_to(3600.0)
    result = station.result()
    assert_conserved(result)
    assert result.starved_after_first_part_s >= 0.0
    assert station.starved_s == starved_at_fill           # no waiting after the first fill
    offs = [s.time_s for s in result.switches if not s.feeder_on]
    ons = [s.time_s for s in result.switches if s.feeder_on]
    assert len(offs) > 20
    # Vibrating time over whole cycles (first to last switch-off): each on interval plus its
    # soft stop.
    vibrating = sum(off - on + 0.05 for on, off in zip(ons, offs[1:]))
    duty = vibrating / (offs[len(ons)] - offs[0]) if len(ons) < len(offs) else \
        vibrating / (offs[-1] - offs[0])
    expected = (1.0 / cycle) / (realized_theta(result) * feed)
    assert duty == pytest.approx(expected, rel=0.05)
    assert result.recirculated_parts == 0


# --------------------------------------------------------------------------- min/max
def min_max_cycles(result):
    """Mean off and on durations over whole cycles after the first fill (s)."""
    offs = [s.time_s for s in result.switches if not s.feeder_on]
    ons = [s.time_s for s in result.switches if s.feeder_on]
    n = min(len(offs), len(ons))
    off_times = np.array(ons[:n]) - np.array(offs[:n])
    on_times = np.array(offs[1:n + 1]) - np.array(ons[:len(offs[1:n + 1])])
    return off_times.mean(), on_times.mean(), n


def min_max_config(params, theta, part_length, pitch, n1, n2, supply_ratio, target=18.0):
    params = params.replace(part_pitch=pitch)
    feed = reference_velocity(params, LEVEL, target) / pitch
    rate = supply_ratio * theta * feed                  # R_c
    config = from_sections(params, level_station(
        orientation_efficiency=theta, part_length=part_length, machine_cycle_s=1.0 / rate,
        track_length=(n2 + 10) * part_length, sensor_sees_passing_parts=False),
        {"target_bowl_acceleration": target, "soft_start_s": 0.01, "soft_stop_s": 0.01,
         "track_control": "min_max", "sensor_min_parts": n1, "sensor_max_parts": n2})
    return config, feed, rate


def test_min_max_off_and_on_times_are_groovers_drain_and_refill_times(bfv_params):
    """Short transit (moving parts occupy theta L / pitch = 2 % of the track), short ramps,
    no delays: off = (n2 - n1) / R_c and on = (n2 - n1) / (f theta - R_c) within 5 %.

    Catches sensors placed off by one part, the feeder switched on the wrong sensor, arrivals
    during the off time (moving parts not stopping with the feeder), a refill at the gross
    instead of the net rate."""
    theta, n1, n2 = 0.2, 10, 70
    config, feed, rate = min_max_config(bfv_params, theta, 0.002, 0.02, n1, n2, 0.5)
    result = simulate_station(config, 7200.0, seed=4)
    assert_conserved(result)
    off, on, cycles = min_max_cycles(result)
    assert cycles >= 5
    supply = realized_theta(result) * feed
    assert off == pytest.approx((n2 - n1) / rate, rel=0.05)
    assert on == pytest.approx((n2 - n1) / (supply - rate), rel=0.05)
    assert result.max_queue_parts == n2 and result.machine_starved_fraction < 0.01


@pytest.mark.parametrize("n1, n2", [(20, 60), (5, 45)])
def test_min_max_with_long_transit_starves_at_restart_unless_min_covers_the_transit(
        bfv_params, n1, n2):
    """Long transit (theta L / pitch = 40 %): the moving parts stop with the feeder, so the
    parts on the track (queue + moving) still refill at f theta - R_c and drain at R_c:
    Groover's times hold, unless the machine starves at restart. While off, the queue's tail
    retreats (n2 - n1 + 1) L; the first moving part needs tau = that / v (plus one part's gap)
    to reach it. With n1 - 1 >= R_c tau (n1 = 20): Groover's times within 5 % and no waiting
    after the first fill. With n1 = 5: the machine waits S = tau - (n1 - 1) / R_c at every
    restart (within 10 %), and the on time shortens to ((n2 - n1) - R_c S) / (f theta - R_c)
    (within 5 %).

    Catches moving parts that jump to the queue (no transit: no waiting), that keep moving
    while the feeder is off, or a transit at the wrong velocity."""
    theta, length, pitch = 0.5, 0.02, 0.025
    config, feed, rate = min_max_config(bfv_params, theta, length, pitch, n1, n2, 0.6)
    result = simulate_station(config, 5400.0, seed=5)
    assert_conserved(result)
    off, on, cycles = min_max_cycles(result)
    assert cycles >= 5
    theta_hat = realized_theta(result)
    velocity = feed * pitch
    tau = ((n2 - n1 + 1) * length + pitch / theta_hat - length) / velocity
    waiting = max(0.0, tau - (n1 - 1) / rate)
    assert off == pytest.approx((n2 - n1) / rate, rel=0.05)
    assert on == pytest.approx(((n2 - n1) - rate * waiting) / (theta_hat * feed - rate),
                               rel=0.05)
    if waiting == 0.0:
        assert result.starved_after_first_part_s == 0.0
    else:
        assert result.starved_after_first_part_s / cycles == pytest.approx(waiting, rel=0.10)


# --------------------------------------------------------------------------- time-out
def test_an_empty_bowl_times_out_the_sensor_and_latches_the_feeder_off(bfv_params):
    """No parts: the sensor sees none for sensor_timeout_s after the start, the feeder is
    switched off at exactly that time and stays off (error state).

    Catches a time-out that never fires on an empty bowl, fires late, or restarts itself."""
    config = from_sections(bfv_params, level_station(initial_parts=0, hopper_capacity_parts=0),
                           {"target_bowl_acceleration": 16.0, "soft_stop_s": 0.5,
                            "track_control": "single", "sensor_position_parts": 5,
                            "sensor_timeout_s": 30.0})
    result = simulate_station(config, 300.0)
    assert_conserved(result)
    assert [(s.time_s, s.feeder_on, s.reason) for s in result.switches] == \
        [(30.0, False, "sensor-timeout")]
    assert result.sensor_timeouts == 1 and result.control_state == "sensor-timeout"
    assert result.feeder_duty_cycle == pytest.approx(30.5 / 300.0)    # + the soft stop
    assert result.machine_starved_fraction == 1.0 and result.parts_delivered == 0


# --------------------------------------------------------------------------- the feed table
def test_feed_table_matches_the_conveying_solver_on_and_between_its_nodes(bfv_params):
    """The table is the conveying solver at its nodes (1e-12) and within 1 % between parts
    counts (the velocity is nearly linear in the parts mass).

    Catches a table built at the wrong drive (frequency not following the parts mass, force
    not scaled by the ramp) or interpolated on the wrong axis."""
    from feeder_model.station.settings import DriveSettings
    model = FeederModel(bfv_params)
    drive = DriveSettings(target_bowl_acceleration=16.0)
    table = FeedTable(model, drive, PART_MASS, (0, 400))
    assert table.velocity_at(400, 1.0) == pytest.approx(
        reference_velocity(bfv_params, 400, 16.0), rel=1e-12)
    assert table.velocity_at(140, 1.0) == pytest.approx(
        reference_velocity(bfv_params, 140, 16.0), rel=0.01)
    half = FeederModel(bfv_params.replace(parts_mass=400 * PART_MASS))
    frequency = half.natural_frequencies[2] * 0.98
    force = 0.5 * 16.0 / half.predict(frequency, 1.0).acceleration[3]
    assert table.velocity_at(400, 0.5) == pytest.approx(
        convey_feeder(half, frequency, force).mean_velocity, rel=1e-12)
    assert table.velocity_at(400, 0.0) == 0.0


# --------------------------------------------------------------------------- invariants
class CheckedStation(Station):
    """A station that checks the invariants after every event."""

    def _take(self):
        queue, delivered = self.queue, self.delivered
        super()._take()
        if self.delivered != delivered:
            assert queue >= 1, "the machine took a part that is not there"
            assert self.machine_up

    def _update_sensors(self):
        assert 0 <= self.queue <= self.capacity
        assert self.queue + len(self.moving) <= self.capacity
        assert self.bowl >= 0 and self.hopper >= 0
        st = self.config.station
        assert st.initial_parts + self.added == (self.delivered + self.bowl + self.queue
                                                 + len(self.moving))
        super()._update_sensors()


@pytest.fixture(scope="module")
def shared_table(bfv_params):
    from feeder_model.station.settings import DriveSettings
    return FeedTable(FeederModel(bfv_params), DriveSettings(target_bowl_acceleration=16.0),
                     PART_MASS, (0, 300))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@pytest.mark.slow
@given(data=st.data())
def test_no_part_is_created_or_lost_over_random_stations(bfv_params, shared_table, data):
    """Over random stations (every mode, random delays, time-outs, hopper, machine stops):
    conservation after every event and at the end, the queue within the capacity, the
    machine never taking a missing part.

    Catches a recirculated or rejected part counted twice, a hopper part added without
    leaving the hopper, a queue over the capacity when the track is full."""
    draw = data.draw
    part_length = draw(st.floats(0.004, 0.025))
    capacity_m = draw(st.floats(0.05, 0.6))
    capacity = math.floor(capacity_m / part_length * (1 + 1e-12))
    mode = draw(st.sampled_from(["off", "single", "min_max"]))
    control = {"target_bowl_acceleration": 16.0, "track_control": mode,
               "soft_start_s": draw(st.floats(0.0, 3.0)),
               "soft_stop_s": draw(st.floats(0.0, 2.0)),
               "on_delay_s": draw(st.floats(0.0, 5.0)), "off_delay_s": draw(st.floats(0.0, 5.0)),
               "sensor_timeout_s": draw(st.sampled_from([0.0, 5.0, 60.0]))}
    if mode == "single":
        control["sensor_position_parts"] = draw(st.integers(1, capacity))
    if mode == "min_max" and capacity >= 2:
        low = draw(st.integers(1, capacity - 1))
        control.update(sensor_min_parts=low, sensor_max_parts=draw(st.integers(low + 1,
                                                                                capacity)))
    elif mode == "min_max":
        control["track_control"] = "off"
    mtbf = draw(st.sampled_from([0.0, 30.0, 200.0]))
    station = {"part_mass": PART_MASS, "part_length": part_length, "track_length": capacity_m,
               "initial_parts": draw(st.integers(0, 300)),
               "orientation_efficiency": draw(st.floats(0.05, 1.0)),
               "machine_cycle_s": draw(st.floats(0.3, 10.0)),
               "machine_mtbf_s": mtbf, "machine_mttr_s": draw(st.floats(1.0, 60.0)),
               "hopper_capacity_parts": draw(st.integers(0, 400)),
               "refill_rate_parts_per_s": draw(st.floats(0.0, 5.0)),
               "refill_below_parts": draw(st.integers(0, 300)),
               "sensor_sees_passing_parts": draw(st.booleans())}
    config = from_sections(bfv_params, {f"station.{k}": v for k, v in station.items()}, control)
    run = CheckedStation(config, seed=draw(st.integers(0, 2 ** 16)), feed_table=shared_table)
    run.advance_to(240.0)
    result = run.result()
    assert_conserved(result)
    assert list(result.to_dict()) == list(KPI_KEYS)
    assert result.max_queue_parts <= result.capacity_parts
    assert result.parts_delivered <= result.machine_demand_parts   # floor(R / c) + 1 starts


# --------------------------------------------------------------------------- next-event helpers
# Issue 25, item 3: the station's next-event time helpers, by hand. "No event" is +inf (a time
# never reached); 0 would be an event now, every step, and a stuck loop. A 0.2 m track of 20 mm
# parts (10 places), the sensors at the middle of a part's place: slot n at
# 0.2 - (n - 0.5) 0.02 m from the tooling's exit (slot 4: 0.13 m, slot 8: 0.05 m).

def edge_station(shared_table, bfv_params, mode="single", sees=True):
    station = {"part_mass": PART_MASS, "part_length": 0.02, "track_length": 0.2,
               "initial_parts": 300, "orientation_efficiency": 1.0, "machine_cycle_s": 3.0,
               "sensor_sees_passing_parts": sees}
    control = {"target_bowl_acceleration": 16.0, "track_control": mode,
               "sensor_position_parts": 4, "sensor_min_parts": 4, "sensor_max_parts": 8}
    config = from_sections(bfv_params, {f"station.{k}": v for k, v in station.items()},
                           {k: v for k, v in control.items()
                            if mode != "off" or k in ("target_bowl_acceleration",
                                                      "track_control")})
    s = Station(config, feed_table=shared_table)
    s.odometer_m = 1.0
    return s


def place(station, *fronts_m):
    """Moving parts with their fronts at ``fronts_m`` from the tooling's exit, oldest (the
    farthest along) first."""
    station.moving.clear()
    station.moving.extend(station.odometer_m - x for x in sorted(fronts_m, reverse=True))


def test_sensor_edge_times_by_hand(shared_table, bfv_params):
    """At 0.04 m/s: a part with its front at 0.05 m reaches the slot-4 sensor (0.13 m) in
    (0.13 - 0.05) / 0.04 = 2 s; one under it (front 0.14 m) uncovers it when its back passes,
    in (0.13 + 0.02 - 0.14) / 0.04 = 0.25 s; one past it (front 0.16 m) makes no edge. Bugs:
    the part's length left out of the uncovering, the nearest edge not the minimum, a part
    past the sensor counted."""
    s = edge_station(shared_table, bfv_params)
    place(s, 0.05)
    assert s._sensor_edge_in(0.04) == pytest.approx(2.0, rel=1e-12)
    place(s, 0.05, 0.14)
    assert s._sensor_edge_in(0.04) == pytest.approx(0.25, rel=1e-12)
    place(s, 0.05, 0.16)
    assert s._sensor_edge_in(0.04) == pytest.approx(2.0, rel=1e-12)
    # min_max: the part at 0.03 m reaches the slot-8 sensor (0.05 m) first, in 0.5 s
    s = edge_station(shared_table, bfv_params, "min_max")
    place(s, 0.03)
    assert s._sensor_edge_in(0.04) == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("case", ["standing", "no-part", "all-past", "blind", "no-sensor",
                                  "queue-covers"])
def test_no_sensor_edge_is_an_infinite_time(shared_table, bfv_params, case):
    """No edge to come is +inf, never 0 or a finite time: the track standing (v = 0, and a
    part in front of the sensor), no moving part, every part past the sensor, a sensor that
    sees only the standing queue, track control off (no sensor), the sensor covered by the
    queue (4 parts standing). Bugs: "no event" returned as 0 (an event at every step: the
    station stuck at one time), a division by the standing track's zero speed, a sensor under
    the queue timed as if free."""
    mode = "off" if case == "no-sensor" else "single"
    s = edge_station(shared_table, bfv_params, mode, sees=case != "blind")
    place(s, 0.05)
    v = 0.04
    if case == "standing":
        v = 0.0
    elif case == "no-part":
        place(s)
    elif case == "all-past":
        place(s, 0.16, 0.18)
    elif case == "queue-covers":
        s.queue = 4
    assert s._sensor_edge_in(v) == math.inf


def test_a_held_drive_has_no_ramp_event(shared_table, bfv_params):
    """At full drive (a finished soft start) or with the feeder off at rest, no ramp sub-step
    is pending: its end is +inf; a soft start from rest ends its first sub-step after
    soft_start_s / 20. Bugs: a finished ramp's end set to now or 0 (a ramp event at every
    step), the ramp's sub-step not a twentieth."""
    s = edge_station(shared_table, bfv_params, "off")
    d = s.config.drive
    assert s.ramp == 0.0 and s.feeder_on
    assert s.ramp_step_end == pytest.approx(d.soft_start_s / 20, rel=1e-12)
    s.drive_at(1.0)
    assert s.ramp_step_end == math.inf and s.ramp == 1.0
    s.drive_at(0.0)
    s.command_feeder(False)
    assert s.ramp_step_end == math.inf and s.ramp == 0.0


def test_a_machine_that_never_stops_has_no_stop_event(shared_table, bfv_params):
    """machine_mtbf_s = 0 (no stops): the next stop and the repair are +inf. Bug: 0 for "none"
    (the machine stopped at the start)."""
    s = edge_station(shared_table, bfv_params, "off")
    assert s.next_stop_s == math.inf and s.repair_s == math.inf
    s.advance_to(100.0)
    assert s.machine_up and s.next_stop_s == math.inf


# --------------------------------------------------------------------------- the event loop
# Survivors of station/simulation's mutation sample (issue 25, item 3), by hand.

def plain_station(shared_table, bfv_params, control="default", **drive):
    """Track control off, no machine stops (running and, once the soft start has begun,
    vibrating all the time), 1 s samples; ``control=None``: the feeder commanded from
    outside."""
    station = {"part_mass": PART_MASS, "part_length": 0.02, "track_length": 0.2,
               "initial_parts": 300, "orientation_efficiency": 1.0, "machine_cycle_s": 3.0}
    config = from_sections(bfv_params, {f"station.{k}": v for k, v in station.items()},
                           {"target_bowl_acceleration": 16.0, "track_control": "off", **drive})
    return Station(config, feed_table=shared_table, control=control)


def test_an_advance_that_ends_between_events_runs_the_clock_to_its_end(shared_table,
                                                                        bfv_params):
    """advance_to(10.25) (between the samples at 10 and 11 s, the machine never stopping):
    the station's time, its running and vibrating times are 10.25 s; a second call within the
    same quiet span (10.5 s) adds the 0.25 s; a call to exactly the next sample's time (11 s)
    records that sample. Bugs: the last stretch before the end not advanced (or by end + t),
    an event due exactly at the end left for the next call."""
    s = plain_station(shared_table, bfv_params)
    s.advance_to(10.25)
    assert (s.time_s, s.running_s, s.vibrating_s) == pytest.approx((10.25, 10.25, 10.25),
                                                                   rel=1e-12)
    s.advance_to(10.5)
    assert (s.time_s, s.running_s) == pytest.approx((10.5, 10.5), rel=1e-12)
    s.advance_to(11.0)
    assert s._samples["time_s"][-1] == 11.0 and len(s._samples["time_s"]) == 12


def test_a_run_records_the_sample_at_its_end(shared_table, bfv_params):
    """A 10 s run with 1 s samples has the 11 samples 0, 1, ..., 10 s. Bug: the event due at
    the run's end not processed (the last sample missing)."""
    s = plain_station(shared_table, bfv_params)
    s.advance_to(10.0)
    assert s.result().series.time_s.tolist() == [float(k) for k in range(11)]


def test_soft_start_and_stop_sub_steps_run_at_their_midpoint_level(shared_table, bfv_params):
    """Soft start over 2 s from rest: the first of the 20 sub-steps lasts 0.1 s at the level
    of its midpoint, 0.5 x 0.1 / 2 = 0.025; at full drive, a soft stop over 1 s: 0.05 s at
    1 - 0.5 x 0.05 / 1 = 0.975. Bugs: the rate multiplied by the span instead of its inverse,
    the stop's sub-step level above the drive (the ramp's direction lost)."""
    s = plain_station(shared_table, bfv_params, soft_start_s=2.0, soft_stop_s=1.0)
    assert s.ramp_level == pytest.approx(0.025, rel=1e-12)
    assert s.ramp_step_end == pytest.approx(0.1, rel=1e-12)
    s.advance_to(3.0)
    assert s.ramp == s.ramp_level == 1.0 and s.ramp_step_end == math.inf
    s.command_feeder(False)
    assert s.ramp_level == pytest.approx(0.975, rel=1e-12)
    assert s.ramp_step_end == pytest.approx(3.05, rel=1e-12)


def test_a_drive_set_from_outside_switches_the_feeder_with_its_amplitude(shared_table,
                                                                        bfv_params):
    """drive_at (a controller's feeder): a positive fraction is a feeder on, 0 a feeder off,
    in the state and in the recorded series. Bug: the on/off state not set (None)."""
    s = plain_station(shared_table, bfv_params, control=None)
    s.drive_at(0.5)
    assert s.feeder_on is True and s.ramp == 0.5
    s.advance_to(1.0)
    s.drive_at(0.0)
    assert s.feeder_on is False
    s.advance_to(2.0)
    assert s.result().series.feeder_on.tolist() == [True, True, False]


def test_the_starved_machine_is_recorded_in_the_series(shared_table, bfv_params):
    """At 0 s the track is empty and the machine waits: the first sample says starved (True,
    a boolean series). Bug: the series filled with None."""
    s = plain_station(shared_table, bfv_params)
    s.advance_to(2.0)
    starved = s.result().series.machine_starved
    assert starved.dtype == bool and starved[0]


def test_progress_is_reported_a_hundred_times_to_the_end(bfv_params):
    """simulate_station(progress=...): 100 calls, at duration k / 100 for k = 1 ... 100. Bug: a
    call at 0 s first (101 calls)."""
    station = {"station.part_mass": PART_MASS, "station.part_length": 0.02,
               "station.track_length": 0.2, "station.initial_parts": 10,
               "station.orientation_efficiency": 1.0, "station.machine_cycle_s": 3.0}
    config = from_sections(bfv_params, station, {"target_bowl_acceleration": 16.0,
                                                 "track_control": "off"})
    calls = []
    simulate_station(config, 20.0, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(20.0 * k / 100, 20.0) for k in range(1, 101)]


# --------------------------------------------------------------------------- the feed table
# Survivors of station/feed's mutation sample (issue 25, item 3).

def test_the_held_drive_is_at_the_mode_nearest_the_bands_centre(bfv_params):
    """A band holding two of the BFV's modes, 13-90 Hz (f2 = 14.14, f3 = 52.03 Hz; centre
    51.5 Hz): the drive is held at f3 (1 - 0.02), its force for 16 m/s^2 (below max_force),
    and it reports the model's parts mass and the acceleration it gives (16 m/s^2, hand:
    force x the bowl's response per newton). Bugs: the centre as (lo - hi) / 2 or the
    distance as f + centre (the lowest mode taken), the drive's parts mass or acceleration
    not filled in."""
    from feeder_model.station.feed import held_drive
    from feeder_model.station.settings import DriveSettings
    model = FeederModel(bfv_params)
    f2, f3 = model.natural_frequencies[1:]
    assert 13.0 < f2 < f3 < 90.0 and abs(f3 - 51.5) < abs(f2 - 51.5)
    held = held_drive(model, DriveSettings(target_bowl_acceleration=16.0,
                                           frequency_band=(13.0, 90.0)))
    assert held.frequency_hz == pytest.approx(f3 * 0.98, rel=1e-12)
    per_newton = model.predict(f3 * 0.98, 1.0).acceleration[3]
    assert held.magnet_force_n == pytest.approx(16.0 / per_newton, rel=1e-12)
    assert held.bowl_vertical == pytest.approx(16.0, rel=1e-12)
    assert held.parts_mass == bfv_params.parts_mass


def test_no_mode_in_the_band_names_the_models_modes(bfv_params):
    """frequency_band 20-30 Hz holds none of the BFV's modes: the error names the band, the
    parts mass and the modes to 2 decimals. Bug: the modes' list lost from the message."""
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.station.feed import held_drive
    from feeder_model.station.settings import DriveSettings
    with pytest.raises(FeederConfigError) as info:
        held_drive(FeederModel(bfv_params), DriveSettings(frequency_band=(20.0, 30.0)))
    assert str(info.value) == ("frequency_band=[20.0, 30.0]: no natural frequency of the feeder "
                               "at parts_mass 5.1 kg in it (natural frequencies 8.05, 14.14, "
                               "52.03 Hz)")


def test_the_table_grid_and_its_interpolation(shared_table, bfv_params):
    """The table over 0-300 parts has the counts 0, 60, ..., 300 (6 points); between two of
    them the velocity is the straight line between the solver's values at the nodes (30
    parts: their mean); a ramp above 1 is the full drive; the feed rate is the velocity over
    the part pitch (25 mm). Bugs: the grid drawn between the wrong ends, the first interval
    clamped to its lower node, the ramp clipped at 2, the pitch multiplied."""
    from feeder_model.station.settings import DriveSettings
    own = FeedTable(FeederModel(bfv_params), DriveSettings(target_bowl_acceleration=16.0),
                    PART_MASS, (0, 300))     # built here: the module's table is shared
    assert own.counts.tolist() == [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
    table = shared_table
    v0, v60 = (reference_velocity(bfv_params, n, 16.0) for n in (0, 60))
    assert table.velocity_at(0, 1.0) == pytest.approx(v0, rel=1e-12)
    assert table.velocity_at(30, 1.0) == pytest.approx(0.5 * (v0 + v60), rel=1e-12)
    assert table.velocity_at(30, 1.5) == table.velocity_at(30, 1.0)
    assert table.feed_rate_at(30, 1.0) == pytest.approx(0.5 * (v0 + v60) / 0.025, rel=1e-12)


def test_a_target_too_low_to_climb_is_refused_in_one_line(bfv_params):
    """target_bowl_acceleration 1 m/s^2: the track's acceleration stays far below what
    friction holds (mu g), the parts rest: the table refuses it at its first count (0 parts,
    the empty bowl's f3 x 0.98, hand), naming the target, the drive frequency, the count and
    the mean velocity 0 mm/s. Bug: the message lost."""
    from feeder_model.core.errors import ConveyingError
    from feeder_model.station.settings import DriveSettings
    empty = FeederModel(bfv_params.replace(parts_mass=0.0))
    with pytest.raises(ConveyingError) as info:
        FeedTable(FeederModel(bfv_params), DriveSettings(target_bowl_acceleration=1.0),
                  PART_MASS, (0, 300))
    assert str(info.value) == (
        f"target_bowl_acceleration=1: the parts do not climb the track at "
        f"{empty.natural_frequencies[2] * 0.98:.2f} Hz with 0 parts in the bowl (mean "
        "velocity 0 mm/s); raise the target")


def test_a_ramp_shorter_than_the_clocks_resolution_ends_instead_of_sticking(bfv_params):
    """Found by the random-station test (a hypothesis draw, in a mutation run's stats): an
    empty bowl, single sensor, a soft start of 0 s and a soft stop of 1e-6 s (the shortest
    ramp), the sensor time-out at 60 s. The soft stop's 20 sub-steps of 5e-8 s at t = 60 s
    leave 2.5e-9 of the ramp (the sub-steps' rounding: the clock's resolution there is 7e-15
    s); its last sub-step, 2.5e-15 s, does not move the clock. Expected: the feeder stopped
    by 60 s + 1e-6 s (within a rounding), the run going on to 240 s. Bug: a ramp event at the
    same time for ever ("station: stuck at t = 60.000001 s on 'ramp' events")."""
    station = {"station.part_mass": PART_MASS, "station.part_length": 0.02,
               "station.track_length": 0.2, "station.initial_parts": 0,
               "station.orientation_efficiency": 1.0, "station.machine_cycle_s": 3.0}
    config = from_sections(bfv_params, station, {
        "target_bowl_acceleration": 16.0, "track_control": "single", "sensor_position_parts": 1,
        "soft_start_s": 0.0, "soft_stop_s": 1e-6, "sensor_timeout_s": 60.0})
    s = Station(config)
    s.advance_to(60.0 + 1.1e-6)
    assert s.ramp == 0.0 and s.ramp_step_end == math.inf
    assert [(x.time_s, x.feeder_on, x.reason) for x in s.control.switches] == [
        (60.0, False, "sensor-timeout")]
    s.advance_to(240.0)
    assert s.time_s == 240.0 and s.vibrating_s == pytest.approx(60.0 + 1e-6, abs=1e-9)


def test_a_target_that_conveys_only_at_full_drive_is_accepted(bfv_params):
    """The parts start to climb at about 1.646 m/s^2 with an empty bowl (the conveying
    solver's threshold, bisected; 1.577 m/s^2 with 300 parts). A target of 1.68 m/s^2 conveys
    at full drive, not at 95 % of it (1.596 m/s^2): the table is built (it needs the parts
    to climb at full drive only); 1.60 m/s^2 is refused. Bug: the check made on the ramp's
    last point but one (the table refused for a drive that conveys)."""
    from feeder_model.core.errors import ConveyingError
    from feeder_model.station.settings import DriveSettings
    model = FeederModel(bfv_params)
    table = FeedTable(model, DriveSettings(target_bowl_acceleration=1.68), PART_MASS, (0, 300))
    assert table.velocity_at(0, 1.0) > 0.0 and table.velocity_at(0, 0.95) == 0.0
    with pytest.raises(ConveyingError):
        FeedTable(model, DriveSettings(target_bowl_acceleration=1.60), PART_MASS, (0, 300))
