"""Track control's delay and time-out semantics against hand-built sensor timelines.

Each timeline is a sequence of sensor edges with the switch times a maker's manual gives
(delays timed from the first part / the last part, reset by a gap / a part; a time-out timed
from the later of the last part and the switch-on, latched). No station, no physics.
"""

import math

import pytest

from feeder_model.station.track_control import TrackControl, TrackControlSettings


def run(settings, edges, end_s):
    """Feed ``edges`` [(t, sensor, covered)] in order, advance to ``end_s``; the switches."""
    control = TrackControl(settings)
    for t, name, covered in edges:
        control.sensor(name, covered, t)
    control.advance(end_s)
    return control, [(round(s.time_s, 9), s.feeder_on, s.reason) for s in control.switches]


def test_single_sensor_off_delay_is_timed_from_the_first_part_and_reset_by_gaps():
    """Catches an off-delay timed from the last edge of any kind, or not reset by a gap
    (a passing stream with gaps would then switch the feeder off)."""
    s = TrackControlSettings("single", on_delay_s=1.0, off_delay_s=2.0)
    edges = [(1.0, "single", True), (2.5, "single", False),   # a part passes in 1.5 s < 2 s
             (3.0, "single", True), (4.9, "single", False),   # another, 1.9 s < 2 s
             (5.2, "single", True)]                           # the queue arrives: off at 7.2
    control, switches = run(s, edges, 7.1)
    assert switches == [] and control.feeder_on
    control.advance(7.2)
    assert [(round(x.time_s, 9), x.feeder_on, x.reason) for x in control.switches] == \
        [(7.2, False, "off-delay")]


def test_single_sensor_on_delay_is_timed_from_the_last_part_and_reset_by_parts():
    """Catches an on-delay timed from the switch-off or from the first gap instead of the last
    part (a flickering sensor in a settling queue would switch the feeder on too early)."""
    s = TrackControlSettings("single", on_delay_s=1.0, off_delay_s=0.5)
    edges = [(10.0, "single", True),                          # off at 10.5
             (12.0, "single", False), (12.6, "single", True),  # gap 0.6 s < 1 s: stays off
             (13.0, "single", False)]                         # the last part: on at 14.0
    _, switches = run(s, edges, 20.0)
    assert switches == [(10.5, False, "off-delay"), (14.0, True, "on-delay")]


def test_zero_delays_switch_at_the_edges():
    """Catches a zero delay read as 'never' (a timer at +inf) or fired one edge late."""
    s = TrackControlSettings("single")
    _, switches = run(s, [(1.0, "single", True), (3.0, "single", False)], 10.0)
    assert switches == [(1.0, False, "off-delay"), (3.0, True, "on-delay")]


def test_min_max_switches_off_on_the_max_sensor_and_on_on_the_min_sensor():
    """Catches the two sensors swapped, or min/max using one sensor for both decisions
    (Groover's buffer between the two sensors would then not exist)."""
    s = TrackControlSettings("min_max", on_delay_s=0.5, off_delay_s=1.0)
    edges = [(5.0, "min", True),                       # the queue reaches min: still on
             (20.0, "max", True),                      # reaches max: off at 21.0
             (30.0, "max", False),                     # drains below max: stays off
             (50.0, "min", False),                     # below min: on at 50.5
             (60.0, "min", True)]                      # refilling past min: stays on
    control, switches = run(s, edges, 100.0)
    assert switches == [(21.0, False, "off-delay"), (50.5, True, "on-delay")]
    assert control.feeder_on and control.state == "running"


def test_sensor_timeout_is_timed_from_the_last_part_latches_and_switches_off():
    """Catches a time-out that is not reset by a part, that is not latched (the feeder
    restarting by itself on an empty bowl), or that does not switch the feeder off."""
    s = TrackControlSettings("single", on_delay_s=0.0, off_delay_s=5.0, sensor_timeout_s=10.0)
    edges = [(8.0, "single", True), (9.0, "single", False),    # a part at 8-9 s: reset
             (25.0, "single", True), (25.5, "single", False)]  # after the time-out: ignored
    control, switches = run(s, edges, 40.0)
    assert switches == [(19.0, False, "sensor-timeout")]
    assert control.error and not control.feeder_on and control.state == "sensor-timeout"
    assert math.isinf(control.next_deadline())
    control.reset(41.0)
    assert control.feeder_on and not control.error


def test_sensor_timeout_is_timed_from_the_switch_on_when_the_sensor_was_free_before():
    """Catches a time-out timed from a gap that began while the feeder was off (the feeder
    would fault the moment it restarts)."""
    s = TrackControlSettings("single", on_delay_s=2.0, off_delay_s=0.0, sensor_timeout_s=3.0)
    edges = [(1.0, "single", True),    # off at 1.0 (before the time-out at 3.0)
             (4.0, "single", False)]   # on at 6.0; no part again: time-out at 9.0
    _, switches = run(s, edges, 20.0)
    assert switches == [(1.0, False, "off-delay"), (6.0, True, "on-delay"),
                        (9.0, False, "sensor-timeout")]


def test_track_control_off_never_switches_and_has_no_sensor():
    """Catches mode off listening to a sensor (or timing out with none)."""
    control, switches = run(TrackControlSettings("off", sensor_timeout_s=1.0), [], 1e6)
    assert switches == [] and control.feeder_on
    with pytest.raises(KeyError, match="no sensor"):
        control.sensor("single", True, 1.0)


def test_min_max_a_part_at_the_max_sensor_holds_the_feeder_off_below_min():
    """A part passing the max sensor while the min sensor is free (a moving part, zero
    delays): off, and on only once max is free again.

    Catches the two rules fighting: switching on and off at one instant forever."""
    s = TrackControlSettings("min_max")
    control, switches = run(s, [(2.0, "max", True), (3.0, "max", False)], 10.0)
    assert switches == [(2.0, False, "off-delay"), (3.0, True, "on-delay")]


def test_a_reset_with_parts_long_at_the_sensor_keeps_the_feeder_off_until_the_sensor_clears():
    """Issue 25, item 22. Hand timeline (on 0.5 s, off 2 s, time-out 5 s): parts 1-4 s (off at
    3 s), a gap from 4 s (on at 4.5 s), no part: the time-out at 9.5 s, latched; the parts
    come back and stand at the sensor from 20 s. The operator's reset at 100 s: the off-delay
    counted from when the parts arrived (20 + 2 = 22 s) has long passed, so the feeder stays
    off (no switch, no timer while the sensor is covered, the latch cleared); the sensor clears
    at 110 s: on after the on-delay, at 110.5 s (and, no part coming, the time-out again at
    115.5 s). Bug: the reset soft-starts the feeder onto a
    full track, its off-delay timed from the reset (on at 100 s, off again at 102 s)."""
    s = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=5.0)
    control, switches = run(s, [(1.0, "single", True), (4.0, "single", False),
                                (20.0, "single", True)], 100.0)
    assert switches == [(3.0, False, "off-delay"), (4.5, True, "on-delay"),
                        (9.5, False, "sensor-timeout")]
    control.reset(100.0)
    assert not control.error and not control.feeder_on and control.state == "stopped"
    assert control.next_timer() == (math.inf, None)
    control.advance(109.0)
    assert len(control.switches) == 3
    control.sensor("single", False, 110.0)
    control.advance(200.0)
    last = control.switches[3:]
    assert [(x.time_s, x.feeder_on, x.reason) for x in last] == [
        (110.5, True, "on-delay"), (115.5, False, "sensor-timeout")]


def test_a_reset_just_after_parts_arrived_times_the_off_delay_from_their_arrival():
    """Issue 25, item 22. As above, the parts back at the sensor from 20 s, the reset at 21 s,
    within the off-delay: the feeder switches on at the reset and off again at 20 + 2 = 22 s,
    the off-delay timed from the first part (hand formula). Bug: the off-delay timed from the
    reset (off at 23 s: a second of parts pushed onto a full track)."""
    s = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=5.0)
    control, _ = run(s, [(1.0, "single", True), (4.0, "single", False),
                         (20.0, "single", True)], 21.0)
    control.reset(21.0)
    assert control.feeder_on and control.next_timer() == (22.0, "off-delay")
    control.advance(30.0)
    assert [(x.time_s, x.feeder_on, x.reason) for x in control.switches[3:]] == [
        (21.0, True, "reset"), (22.0, False, "off-delay")]


def test_min_max_a_reset_with_the_max_sensor_long_covered_keeps_the_feeder_off():
    """Issue 25, item 22, min_max: the time-out latched (min free for 3 s from the start), then
    the track fills past max (covered from 10 s, off-delay 1 s); a reset at 50 s keeps the
    feeder off; max and min clear at 60 and 61 s: on at 61 + 0.5 s (the time-out again 3 s later). Bug: the reset watching the
    min sensor (or none) and switching on onto a track full to max."""
    s = TrackControlSettings("min_max", on_delay_s=0.5, off_delay_s=1.0, sensor_timeout_s=3.0)
    control, switches = run(s, [(10.0, "min", True), (10.0, "max", True)], 50.0)
    assert switches == [(3.0, False, "sensor-timeout")]
    control.reset(50.0)
    assert not control.feeder_on and not control.error
    control.sensor("max", False, 60.0)
    control.sensor("min", False, 61.0)
    control.advance(100.0)
    assert [(x.time_s, x.feeder_on, x.reason) for x in control.switches[1:]] == [
        (61.5, True, "on-delay"), (64.5, False, "sensor-timeout")]


def test_the_sensors_initial_states_are_taken_for_the_modes_sensors_only():
    """A controller started with its sensor covered (``covered={"single": True}``, an unknown
    name ignored): the off-delay runs from the start (start 10 s + 2 s: off at 12 s). Bugs (of
    the mutation run): the initial states dropped (the feeder runs on a covered sensor until
    its next edge), read as free, or only the unknown names taken."""
    s = TrackControlSettings("single", off_delay_s=2.0)
    control = TrackControl(s, start_s=10.0, covered={"single": 1, "max": True})
    assert control.covered == {"single": True}
    assert control.next_timer() == (12.0, "off-delay")
    control.advance(12.0)
    assert [(x.time_s, x.feeder_on, x.reason) for x in control.switches] == [
        (12.0, False, "off-delay")]


def test_an_unknown_sensor_is_refused_naming_the_modes_sensors():
    """The KeyError names the mode, the sensor and the mode's sensors ("min, max"; "none" for
    mode off). Bugs: the list's separator or the "none" mangled."""
    with pytest.raises(KeyError) as info:
        TrackControl(TrackControlSettings("min_max")).sensor("single", True, 0.0)
    assert info.value.args[0] == ("track control 'min_max' has no sensor 'single' "
                                  "(sensors: min, max)")
    with pytest.raises(KeyError) as info:
        TrackControl(TrackControlSettings("off")).sensor("single", True, 0.0)
    assert info.value.args[0] == "track control 'off' has no sensor 'single' (sensors: none)"


def test_a_reset_at_the_instant_the_off_delay_runs_out_keeps_the_feeder_off():
    """Issue 25, item 22, at the edge: parts at the sensor from 20 s, off-delay 2 s, the reset at
    exactly 22 s: the delay has run out, the feeder stays off (no switch at all). Bug: a strict
    comparison, switching on at 22 s and off again at once (a soft start and stop for
    nothing)."""
    s = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=5.0)
    control, switches = run(s, [(20.0, "single", True)], 20.0)
    assert switches == [(5.0, False, "sensor-timeout")]
    control.reset(22.0)
    control.advance(22.0)
    assert not control.feeder_on and len(control.switches) == 1


def test_a_sensor_timeout_shorter_than_a_second_runs():
    """sensor_timeout_s = 0.5 s (the settings accept any > 0): no part from the start, the
    time-out at 0.5 s. Bug: a time-out of a second or less taken as none."""
    _, switches = run(TrackControlSettings("single", sensor_timeout_s=0.5), [], 10.0)
    assert switches == [(0.5, False, "sensor-timeout")]


def test_min_max_an_off_delay_due_with_the_timeout_switches_off_without_the_error():
    """min_max, time-out 3 s, off-delay 1 s: a part covers the max sensor at 2 s with the min
    sensor free from the start: the off-delay (2 + 1 s) and the time-out (0 + 3 s) are due
    together. The off-delay wins: parts are arriving (one stands at max), the bowl is not
    empty; the feeder off, no error. Bug: the tie given to the time-out (a latched ERROR on a
    feeding bowl)."""
    s = TrackControlSettings("min_max", off_delay_s=1.0, sensor_timeout_s=3.0)
    control, switches = run(s, [(2.0, "max", True)], 3.0)
    assert switches == [(3.0, False, "off-delay")]
    assert not control.error


@pytest.mark.parametrize("case", ["mode-off", "latched", "stopped-covered", "running-free",
                                  "min-max-stopped-max-covered"])
def test_no_timer_running_is_an_infinite_deadline(case):
    """Issue 25, item 3: "no timer" is (+inf, None) from next_timer and +inf from
    next_deadline, never 0 or a finite time: mode off (even with a time-out set), the
    time-out latched, stopped with the sensor covered (the on-delay waits for a gap), running
    with the sensor free and no time-out, min_max stopped with the max sensor covered. Bugs:
    "none" returned as 0 (the station's event loop fires a control event at every step and
    sticks), a latched controller still timing."""
    if case == "mode-off":
        control = TrackControl(TrackControlSettings("off", sensor_timeout_s=1.0))
    elif case == "latched":
        control, _ = run(TrackControlSettings("single", sensor_timeout_s=1.0), [], 2.0)
        assert control.error
    elif case == "stopped-covered":
        control, _ = run(TrackControlSettings("single", off_delay_s=1.0),
                         [(1.0, "single", True)], 3.0)
        assert not control.feeder_on
    elif case == "running-free":
        control = TrackControl(TrackControlSettings("single", off_delay_s=1.0))
    else:
        control, _ = run(TrackControlSettings("min_max", off_delay_s=1.0),
                         [(1.0, "max", True)], 3.0)
        assert not control.feeder_on
    assert control.next_timer() == (math.inf, None)
    assert control.next_deadline() == math.inf
    switches = len(control.switches)
    control.advance(1e300)
    assert len(control.switches) == switches
