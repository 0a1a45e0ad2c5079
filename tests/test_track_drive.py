"""Track control in front of the reference controller, without DDS: the loop of
feeder_sim_node (with a station) and feeder_controller_node in plain Python
(:func:`feeder_model.control.closed_loop.run_station_loop`).

The station: the BFV, 400 parts of 10 g, a 0.2 m track (10 parts), the sensor 4 parts from
the pick point, the machine taking a part every 2.5 s while the feeder at 16 m/s^2 feeds about
36 parts/min, all oriented: the feeder overfeeds and track control switches it off and on.
The virtual feeder at 50 measurements/s, 2000 samples/s (as the DDS test's sim).
"""

import math

import numpy as np
import pytest

import feeder_model
from feeder_model.control.closed_loop import run_station_loop
from feeder_model.control.controller import Controller, ControllerSettings, State
from feeder_model.control.track_drive import TrackDrive
from feeder_model.plant.virtual_feeder import SimSettings
from feeder_model.core.status import Level, Status
from feeder_model.station.settings import from_sections
from feeder_model.station.track_control import TrackControlSettings

SOFT_STOP_S, SOFT_START_S, TARGET, OFFSET = 0.3, 0.5, 16.0, 0.02
PART_MASS = 0.010
STATION = {"station.part_mass": PART_MASS, "station.part_length": 0.020,
           "station.track_length": 0.2, "station.initial_parts": 400,
           "station.orientation_efficiency": 1.0, "station.machine_cycle_s": 2.5}
CONTROL = {"target_bowl_acceleration": TARGET, "resonance_offset": OFFSET,
           "soft_start_s": SOFT_START_S, "soft_stop_s": SOFT_STOP_S, "track_control": "single",
           "sensor_position_parts": 4, "off_delay_s": 2.0, "on_delay_s": 0.5,
           "sensor_timeout_s": 60.0}
DURATION_S = 80.0


@pytest.fixture(scope="module")
def loop():
    model = feeder_model.load("bfv")
    config = from_sections(model.params, STATION, CONTROL)
    rows = []

    def on_tick(m, command, ctl, drive, feeder):
        rows.append((m.time_s, m.true_vertical, None if command is None else command.frequency_hz,
                     None if command is None else command.magnet_force_n, ctl.state,
                     drive.phase, drive.track.feeder_on, feeder.station.bowl, m.parts_mass))
    feeder, ctl, drive = run_station_loop(
        model, config, DURATION_S, SimSettings(measurement_rate=50.0, sample_rate=2000.0),
        ControllerSettings(target_bowl_acceleration=TARGET, resonance_offset=OFFSET,
                           soft_start_s=SOFT_START_S, search_rate=2.0), on_tick=on_tick)
    return model, feeder, ctl, drive, rows


def commands(rows):
    return [(r[0], r[2], r[3], r[5]) for r in rows if r[2] is not None]


@pytest.mark.slow
def test_soft_stop_is_a_linear_ramp_to_zero_at_the_frequency_in_force(loop):
    """Each stop: the forces sent follow F0 (1 - (t - t0) / soft_stop_s) (hand formula, F0 the
    force when the stop began) down to 0 N, at the frequency in force (the last command's
    within 1 mHz), and stay 0 while stopped. Bugs: a step to 0 (no soft stop), a ramp from a
    stale force, a frequency that moves while stopped."""
    *_, drive, rows = loop
    assert drive.stops >= 3
    cmds = commands(rows)
    starts = [i for i in range(1, len(cmds)) if cmds[i][3] != "running"
              and cmds[i - 1][3] == "running"]
    assert len(starts) >= 3
    for i in starts:
        t0, f0, force0, _ = cmds[i]
        # the phase loop moves the frequency by micro-hertz between two commands
        assert f0 == pytest.approx(cmds[i - 1][1], abs=1e-3)
        j = i
        while j < len(cmds) and cmds[j][3] != "running":
            t, f, force, _ = cmds[j]
            assert f == f0
            expected = force0 * max(0.0, 1.0 - (t - t0) / SOFT_STOP_S)
            assert force == pytest.approx(expected, abs=1e-9), (t - t0, force, expected)
            j += 1
        assert cmds[j - 1][2] == 0.0 and cmds[j - 1][0] - t0 >= SOFT_STOP_S - 1e-9


@pytest.mark.slow
def test_restart_soft_starts_at_the_tracked_operating_point_without_a_search(loop):
    """Each restart: the first command is at the frequency held while stopped (the tracked
    operating point), the controller goes starting -> tracking and never searches again,
    and the bowl is back at the target within 10 % one second after the soft start
    (soft_start_s 0.5 s; the mode's time constant 0.23 s). Every command after the first
    tracking is within 0.1 Hz of f_res (1 - offset), f_res the model's mode-3 natural
    frequency for the parts in the bowl. Bugs: a restart that searches (a sweep from the
    band's edge), one from the band's edge, a restart that never gets back to the target."""
    model, feeder, ctl, drive, rows = loop
    assert drive.restarts >= 3
    first_tracking = next(r[0] for r in rows if r[4] is State.TRACKING)
    assert not any(r[4] is State.SEARCHING for r in rows if r[0] > first_tracking)
    cmds = commands(rows)
    restarts = [i for i in range(1, len(cmds)) if cmds[i][3] == "running"
                and cmds[i - 1][3] != "running"]
    times = np.array([r[0] for r in rows])
    true_vertical = np.array([r[1] for r in rows])
    for i in restarts:
        t, f, force, _ = cmds[i]
        assert f == cmds[i - 1][1]
        # a soft start, not a step: at first the feed-forward of the ramp, tau target /
        # soft_start_s = 7 m/s^2 of the 16 (tau = 1 / (zeta omega) = 0.23 s)
        assert force < 0.5 * max(c[2] for c in cmds[:i])
        k = int(np.searchsorted(times, t + SOFT_START_S + 1.0))
        if k < len(rows):
            assert true_vertical[k] == pytest.approx(TARGET, rel=0.10)
    bowl = [r[7] for r in rows]
    held = [model.with_parameters(parts_mass=n * PART_MASS).natural_frequencies[2]
            * (1.0 - OFFSET) for n in (min(bowl), max(bowl))]
    after = np.array([c[1] for c in cmds if c[0] > first_tracking + 1.0])
    assert min(held) - 0.1 <= after.min() and after.max() <= max(held) + 0.1


@pytest.mark.slow
def test_the_station_on_the_feeder_is_fed_and_conserves_parts(loop):
    """After the first part the machine never waits (the feeder overfeeds by 1.5 x and the
    sensor holds 4 parts of buffer, 10 s of the machine's), parts are conserved and the queue
    stays within the capacity; the feeder's parts mass is the bowl's parts x part_mass. Bugs:
    parts moving while the feeder is off (the queue overflows), the station advanced on a
    wrong clock, the parts mass not following the bowl."""
    model, feeder, *_, rows = loop
    r = feeder.station.result()
    # each tick's feeder ran with the parts the bowl held after the tick before
    np.testing.assert_allclose([row[8] for row in rows[1:]],
                               [row[7] * PART_MASS for row in rows[:-1]], rtol=0, atol=1e-12)
    assert rows[-1][7] < 400
    assert r.parts_delivered >= 15
    assert r.starved_after_first_part_s == 0.0
    assert r.initial_parts + r.parts_added == (r.parts_delivered + r.parts_in_bowl_end
                                              + r.parts_on_track_end)
    assert r.max_queue_parts <= r.capacity_parts == 10
    assert feeder.station.bowl * PART_MASS == pytest.approx(
        400 * PART_MASS - (r.parts_delivered + r.parts_on_track_end) * PART_MASS)


def test_a_stop_waits_for_the_operating_point():
    """Track control says off before any search: the controller searches anyway (at
    search_force) and the command stops only once it has an operating point. Bug: a stop
    before the search, holding 0 N with no frequency to restart at (the feeder never
    starts)."""
    model = feeder_model.load("bfv")
    ctl = Controller(model, ControllerSettings())
    drive = TrackDrive(TrackControlSettings("single"), SOFT_STOP_S)
    drive.sensor("single", True, 0.0)
    assert not drive.track.feeder_on
    command = drive.on_measurement(ctl, 0.01, 0.0, 0.0)
    assert ctl.state is State.SEARCHING and drive.phase == "running"
    assert command.magnet_force_n == ctl.settings.search_force
    assert drive.stops == 0 and not math.isfinite(drive.track.next_deadline())


# --------------------------------------------------------------------------- status and reset
# Direct unit tests of TrackDrive.status() (the diagnostics the controller node publishes,
# feeder_model/ros/controller_track.py) and TrackDrive.reset() in every track-control state,
# on hand-built sensor timelines (the delays and the time-out of issue 19: timed from the
# first / last part, the time-out from the later of the last part and the switch-on). No
# simulation: the controller is put at an operating point through its public attributes.

F_OP = 50.1234   # Hz, the operating point of the hand-made tracking controller
SETTINGS = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=60.0)


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def tracking(model, frequency_hz=F_OP, force_n=200.0):
    """A controller at an operating point, as a search and a soft start leave it (state
    tracking, its frequency and force in force)."""
    ctl = Controller(model, ControllerSettings())
    ctl.state = State.TRACKING
    ctl.frequency_hz = ctl.operating_hz = frequency_hz
    ctl.force_n = force_n
    ctl.message = "tracking 10 m/s^2"
    return ctl


def test_status_while_running_reports_the_timers_from_the_start_clock(bfv):
    """Running, the controller still waiting: its status passes through (level, message,
    state, drive frequency), with the track control's values added. The sensor time-out is
    timed from the drive's start on the caller's clock (start 100 s + 60 s = due at 160 s: 30 s
    left at 130 s); a part at 101 s starts the off-delay (due 103 s: 0.400 s left at 102.6 s,
    0.000 s, never negative, past due before the timers are advanced); off at 103 s while the
    controller waits: track control stopped, the drive still running, no timer pending (the
    sensor covered). Bugs: the start time not passed on (time-out due at 60 s), the
    controller's values or message replaced while running, a key misspelt, a sensor state
    inverted, the pending time with the wrong sign or floored at 1 s, counts not counted."""
    ctl = Controller(bfv, ControllerSettings())
    drive = TrackDrive(SETTINGS, SOFT_STOP_S, start_s=100.0)
    before = ctl.status()
    s = drive.status(before, 130.0)
    assert s.level == Level.OK and s.message == before.message == "waiting for measurements"
    values = dict(s.values)
    assert values == {**dict(before.values),
                      "state": "waiting",
                      "track_control": "single", "track_control_state": "running",
                      "track_control_drive": "running", "track_control_switches": "0",
                      "track_control_restarts": "0", "sensor_timeouts": "0",
                      "sensor_single": "free",
                      "track_control_pending": "sensor-timeout in 30.000 s"}
    assert drive.track.next_timer() == (160.0, "sensor-timeout")
    drive.sensor("single", True, 101.0)
    values = dict(drive.status(ctl.status(), 102.6).values)
    assert values["sensor_single"] == "covered"
    assert values["track_control_pending"] == "off-delay in 0.400 s"
    assert dict(drive.status(ctl.status(), 103.5).values)["track_control_pending"] == \
        "off-delay in 0.000 s"
    drive.advance(103.0)
    s = drive.status(ctl.status(), 103.0)
    values = dict(s.values)
    assert s.level == Level.OK and s.message == "waiting for measurements"
    assert values["state"] == "waiting"
    assert (values["track_control_state"], values["track_control_drive"]) == ("stopped",
                                                                              "running")
    assert values["track_control_switches"] == "1" and values["sensor_timeouts"] == "0"
    assert "track_control_pending" not in values


def test_status_through_a_soft_stop_a_stop_and_a_restart(bfv):
    """A tracking controller at 50.1234 Hz, 200 N; off at 2 s (parts from 0 s, off_delay 2
    s). Soft stop: state 'stopping', the force 200 (1 - 0.15 / 0.3) = 100 N at mid-ramp, the
    message naming the held frequency and the on-delay; 'stopped' at 0 N after soft_stop_s;
    a gap at 3 s: the on-delay pending, 0.300 s left at 3.2 s; on at 3.5 s: a restart
    (counted), the controller's own status again (starting). Bugs: the drive's phase not
    reported as the state, the message lost or naming a wrong frequency or delay, the
    restart or switch counts wrong, the stopped text shown while running."""
    ctl = tracking(bfv)
    drive = TrackDrive(SETTINGS, SOFT_STOP_S)
    drive.sensor("single", True, 0.0)
    drive.advance(2.0)
    assert drive.on_measurement(ctl, 10.0, 15.9, -90.0) == (F_OP, 200.0)
    s = drive.status(ctl.status(), 2.0)
    values = dict(s.values)
    assert s.level == Level.OK
    assert s.message == ("track control: feeder stopping at 50.1234 Hz (parts at the sensor); "
                         "soft start at that operating point after a gap of 0.5 s")
    assert (values["state"], values["track_control_state"], values["track_control_drive"],
            values["track_control_switches"], values["track_control_restarts"],
            values["sensor_single"], values["magnet_force_n"]) == (
        "stopping", "stopped", "stopping", "1", "0", "covered", "200")
    assert "track_control_pending" not in values
    drive.on_measurement(ctl, 10.15, 8.0, -90.0)
    assert float(dict(drive.status(ctl.status(), 2.2).values)["magnet_force_n"]) == \
        pytest.approx(100.0, rel=1e-9)
    drive.on_measurement(ctl, 10.3, 1.0, -90.0)
    drive.sensor("single", False, 3.0)
    s = drive.status(ctl.status(), 3.2)
    values = dict(s.values)
    assert s.message == ("track control: feeder stopped at 50.1234 Hz (parts at the sensor); "
                         "soft start at that operating point after a gap of 0.5 s")
    assert (values["state"], values["track_control_drive"], values["magnet_force_n"],
            values["sensor_single"], values["track_control_pending"]) == (
        "stopped", "stopped", "0", "free", "on-delay in 0.300 s")
    drive.advance(3.5)
    drive.on_measurement(ctl, 11.0, 0.5, -90.0)
    before = ctl.status()
    s = drive.status(before, 3.5)
    values = dict(s.values)
    assert ctl.state is State.STARTING and s.message == before.message
    assert (values["state"], values["track_control_state"], values["track_control_drive"],
            values["track_control_switches"], values["track_control_restarts"]) == (
        "starting", "running", "running", "2", "1")


def test_sensor_timeout_is_an_error_latched_until_reset(bfv):
    """Hand timeline (on 0.5 s, off 2 s, time-out 5 s): parts 1-4 s (off at 3 s), a gap from
    4 s (on at 4.5 s), then no part: the time-out at 4.5 + 5 = 9.5 s. ERROR with the time-out's
    text, latched (a part passing at 21-22 s switches nothing, no timer runs, still ERROR at
    100 s, over a controller that says OK); one time-out among three switches; reset at
    100 s: True, the feeder on (switch at 100 s), the controller's level again, the time-out
    timed from the reset (5 s left); a second reset: False. Bugs: the ERROR level or text
    lost, time-outs miscounted (all switches, or twice each), reset not reporting the latch
    (None), the reset switch without its time."""
    settings = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=5.0)
    drive = TrackDrive(settings, SOFT_STOP_S)
    ctl = tracking(bfv)
    drive.sensor("single", True, 1.0)
    drive.sensor("single", False, 4.0)
    drive.advance(20.0)
    assert [(w.time_s, w.feeder_on, w.reason) for w in drive.track.switches] == [
        (3.0, False, "off-delay"), (4.5, True, "on-delay"), (9.5, False, "sensor-timeout")]
    drive.sensor("single", True, 21.0)
    drive.sensor("single", False, 22.0)
    drive.advance(100.0)
    assert ctl.status().level == Level.OK
    s = drive.status(ctl.status(), 100.0)
    values = dict(s.values)
    assert s.level == Level.ERROR
    assert s.message == ("track control: sensor time-out: no part at the sensor for 5 s while "
                         "the feeder ran (bowl empty? parts jammed?); feeder off, latched "
                         "until reset")
    assert (values["track_control_state"], values["track_control_switches"],
            values["sensor_timeouts"]) == ("sensor-timeout", "3", "1")
    assert "track_control_pending" not in values
    assert drive.reset(100.0) is True
    last = drive.track.switches[-1]
    assert (last.time_s, last.feeder_on, last.reason) == (100.0, True, "reset")
    s = drive.status(ctl.status(), 100.0)
    values = dict(s.values)
    assert s.level == Level.OK and s.message == "tracking 10 m/s^2"
    assert (values["track_control_state"], values["track_control_switches"],
            values["sensor_timeouts"], values["track_control_pending"]) == (
        "running", "4", "1", "sensor-timeout in 5.000 s")
    assert drive.reset(101.0) is False
    assert len(drive.track.switches) == 4


def test_a_timer_that_never_fires_is_not_pending():
    """off_delay_s = inf (parts at the sensor never switch the feeder off; the settings
    accept it: >= 0): a covered sensor runs no timer that will fire, so none is reported
    pending. Bug: 'off-delay in inf s' in the diagnostics (the finiteness check dropped)."""
    drive = TrackDrive(TrackControlSettings("single", off_delay_s=math.inf), SOFT_STOP_S)
    drive.sensor("single", True, 1.0)
    drive.advance(1e6)
    assert drive.track.feeder_on
    values = dict(drive.status(Status(Level.OK, "tracking", (("drive_frequency_hz", "50"),)),
                               2.0).values)
    assert values["sensor_single"] == "covered"
    assert "track_control_pending" not in values


def test_a_controller_lost_while_stopped_gets_the_measurements_on_the_feeder_clock(bfv):
    """Stopped at the operating point, the controller loses the feeder (on_silence past
    loss_timeout_s): the next measurement (feeder clock 12 s) goes to the controller, which
    starts a search there at search_force from the search band's low edge; 1.5 s later
    (search_settle_s 1 s, search_rate 1 Hz/s) the sweep is at lo + 0.5 Hz (hand formula).
    Bug: the measurement handed on without its time (the search timed from nothing)."""
    ctl = tracking(bfv)
    drive = TrackDrive(TrackControlSettings("single"), SOFT_STOP_S)
    drive.sensor("single", True, 0.0)
    assert not drive.track.feeder_on
    drive.on_measurement(ctl, 10.0, 15.9, -90.0)
    drive.on_measurement(ctl, 10.3, 1.0, -90.0)
    assert drive.phase == "stopped"
    ctl.on_silence(ctl.settings.loss_timeout_s + 1.0)
    assert ctl.state is State.LOST
    command = drive.on_measurement(ctl, 12.0, 0.05, 0.0)
    lo = ctl.search_band[0]
    assert drive.phase == "running" and ctl.state is State.SEARCHING
    assert command == (lo, ctl.settings.search_force)
    drive.on_measurement(ctl, 13.5, 0.05, 0.0)
    assert ctl.frequency_hz == pytest.approx(lo + 0.5, abs=1e-9)


def stopping(model, soft_stop_s=SOFT_STOP_S):
    """A tracking controller (50.1234 Hz, 200 N) whose track sensor has been covered past
    its off-delay (from 0 s, off at 2 s): the next measurement starts the soft stop."""
    ctl = tracking(model)
    drive = TrackDrive(SETTINGS, soft_stop_s)
    drive.sensor("single", True, 0.0)
    drive.advance(2.0)
    return ctl, drive


def test_soft_stop_commands_go_out_at_the_command_rate(bfv):
    """The stop's first measurement (feeder clock 0 s) sends 200 N at once; after that one
    command every 1 / command_rate = 0.05 s, with 1e-9 s of slack for the clock's rounding:
    a measurement exactly 0.05 s - 1e-9 s later gets one, 2e-9 s short of the period none,
    a whole period later one. Catches the slack dropped or turned against the period, a
    strict comparison, a period of two commands."""
    period = 1.0 / ControllerSettings().command_rate
    assert period == 0.05
    ctl, drive = stopping(bfv)
    assert drive.on_measurement(ctl, 0.0, 15.9, -90.0) == (F_OP, 200.0)
    edge = period - 1e-9
    assert drive.on_measurement(ctl, edge, 15.9, -90.0) is not None
    ctl, drive = stopping(bfv)
    drive.on_measurement(ctl, 0.0, 15.9, -90.0)
    assert drive.on_measurement(ctl, period - 2e-9, 15.9, -90.0) is None
    assert drive.on_measurement(ctl, period, 15.9, -90.0) is not None


def test_without_a_soft_stop_the_feeder_stops_at_once_and_never_above_its_force(bfv):
    """soft_stop_s 0: the stop's first command is 0 N (stopped at once, no division by the
    ramp's zero length). With a ramp, a measurement stamped before the stop began (a late
    one) keeps the held 200 N, never more. Catches the zero ramp divided by, and the ramp's
    factor not capped at 1."""
    ctl, drive = stopping(bfv, soft_stop_s=0.0)
    assert drive.on_measurement(ctl, 10.0, 15.9, -90.0) == (F_OP, 0.0)
    assert drive.phase == "stopped"
    ctl, drive = stopping(bfv)
    drive.on_measurement(ctl, 10.0, 15.9, -90.0)
    drive.on_measurement(ctl, 9.9, 15.9, -90.0)   # 0.1 s before the stop's start
    assert ctl.force_n == 200.0


def test_each_stop_and_each_restart_is_counted(bfv):
    """Two cycles of parts at the sensor past the off-delay, then a gap past the on-delay:
    2 stops and 2 restarts. Catches counts set instead of added, or by two."""
    ctl, drive = stopping(bfv)
    t = 10.0
    for cycle in range(2):
        drive.on_measurement(ctl, t, 15.9, -90.0)          # the soft stop starts
        drive.on_measurement(ctl, t + 1.0, 0.0, -90.0)     # stopped
        gap = 2.0 + 10.0 * cycle
        drive.sensor("single", False, gap)
        drive.advance(gap + 0.5)                           # on-delay over: feeder on
        drive.on_measurement(ctl, t + 2.0, 0.0, -90.0)     # restart (soft start)
        ctl.state = State.TRACKING                         # as the soft start ends
        drive.sensor("single", True, gap + 1.0)
        drive.advance(gap + 3.0)                           # off-delay over: feeder off
        t += 5.0
    assert (drive.stops, drive.restarts) == (2, 2)


def test_a_feeder_lost_while_stopped_names_the_cause_and_the_last_time_it_was_heard(bfv):
    """Issue 25, item 21. Tracking at 50.1234 Hz, the last measurement the controller takes
    itself at 100 s; parts at the sensor from 101 s (off at 103 s); measurements on through
    the stop, every 0.1 s to 120.5 s; then none (the sim lost): the controller's loss past
    loss_timeout_s is an ERROR whose message names the loss first ("measurement lost"), with
    the controller's state "lost", the held feeder after it; the sim restarted (its clock
    back at 0.5 s): the restart names the last time the feeder was heard, 120.500 s. Bugs: the
    ERROR's text replaced by "feeder stopped (parts at the sensor)" and its state by
    "stopped" (the cause hidden); the restart quoting the last measurement before the stop
    (100.000 s), the controller's clock frozen while track control held the feeder."""
    ctl = tracking(bfv)
    drive = TrackDrive(SETTINGS, SOFT_STOP_S, start_s=100.0)
    drive.on_measurement(ctl, 100.0, 15.9, -90.0)
    assert ctl.state is State.TRACKING
    drive.sensor("single", True, 101.0)
    drive.advance(103.0)
    for k in range(176):                                   # 103.0, 103.1, ..., 120.5 s
        drive.on_measurement(ctl, 103.0 + 0.1 * k, 0.0, -90.0)
    assert drive.phase == "stopped" and ctl.force_n == 0.0
    ctl.on_silence(ctl.settings.loss_timeout_s + 1.0)
    s = drive.status(ctl.status(), 122.0)
    values = dict(s.values)
    assert s.level == Level.ERROR
    assert s.message.startswith("measurement lost: none for 1.50 s"), s.message
    assert s.message.endswith("; track control: feeder stopped at 50.1234 Hz (parts at the "
                              "sensor); soft start at that operating point after a gap of "
                              "0.5 s"), s.message
    assert values["state"] == "lost" and values["track_control_drive"] == "stopped"
    drive.on_measurement(ctl, 0.5, 0.0, 0.0)
    assert ctl.state is State.SEARCHING
    assert ctl.status().message.startswith(
        "the feeder's clock went back from 120.500 s to 0.500 s (a restarted feeder): "
        "restarting"), ctl.status().message


def test_a_reset_onto_a_full_track_keeps_the_drive_stopped(bfv):
    """Issue 25, item 22, through the drive: the sensor time-out (5 s from the start) stops a
    tracking feeder (200 N ramped to 0 N); parts stand at the sensor from 20 s; the operator's
    reset at 100 s clears the latch (True) but the off-delay, timed from the parts' arrival,
    has long run out: the command stays 0 N at the held 50.1234 Hz, no restart, the status
    'stopped' at OK. Bug: the reset soft-starting the feeder onto a full track (a restart,
    the controller's soft start)."""
    settings = TrackControlSettings("single", on_delay_s=0.5, off_delay_s=2.0, sensor_timeout_s=5.0)
    drive = TrackDrive(settings, SOFT_STOP_S)
    ctl = tracking(bfv)
    drive.advance(5.0)
    drive.on_measurement(ctl, 5.0, 15.9, -90.0)
    drive.on_measurement(ctl, 6.0, 0.0, -90.0)
    assert drive.phase == "stopped"
    drive.sensor("single", True, 20.0)
    assert drive.reset(100.0) is True
    assert drive.on_measurement(ctl, 100.0, 0.0, -90.0) == (F_OP, 0.0)
    assert ctl.state is State.TRACKING and drive.restarts == 0 and drive.phase == "stopped"
    s = drive.status(ctl.status(), 100.0)
    assert s.level == Level.OK and dict(s.values)["track_control_state"] == "stopped"
