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
from feeder_model.control.virtual_feeder import SimSettings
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
