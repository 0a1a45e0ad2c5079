"""The live view's line (feeder_model.view.line_runner), mutation round five (issue 25,
helper m5d): the survivors of its seed-51 sample. No server, no DDS; each test builds its own
line of tests/view_faults.yaml's feeders."""

import logging
import math
import threading

from feeder_model.view.line_file import read_line
from feeder_model.view.line_runner import LineRunner

from test_mutation_view_line import FAULTS_FILE  # noqa: I100 - the shared line file
from wait_support import wait_until

STEADY, STARVING = "/faults/steady", "/faults/starving"


def _wait(condition, timeout_s=60.0):
    return wait_until(condition, timeout_s)


def test_every_feeder_of_an_update_is_stamped_with_the_updates_one_wall_time():
    """An update is one instant: each feeder's snapshot carries the line snapshot's own wall
    time, to the bit (the page and the status messages compare feeders by it). Bug: each
    feeder stamped by its own time.time() call (snapshot(None)), microseconds apart."""
    runner = LineRunner(read_line(FAULTS_FILE, [STARVING, STEADY]), speed=math.inf,
                        update_period_s=0.1)
    runner.advance_to(0.1)
    assert len(runner.latest.feeders) == 2
    assert [f.wall_s for f in runner.latest.feeders] == [runner.latest.wall_s] * 2


def test_a_lines_stations_are_seeded_by_their_place_so_a_run_is_repeatable():
    """A line's stations draw from seeded generators (simulate_station: "same seed, same
    run"): the same line file gives the same draws on every run, and two feeders with the
    same station in one line draw different sequences (their place in the file is their
    seed), not one in lock step with the other. Bugs: the stations seeded from the OS's
    entropy (seed None: no two runs of a demo alike), every feeder given one seed."""
    specs = read_line(FAULTS_FILE, [STARVING])
    first, again = (LineRunner(specs * 2) for _ in range(2))

    def draws(runner, k):
        rng = runner.feeders[k].station.station._rng
        return [rng.random() for _ in range(5)]
    a0, a1 = draws(first, 0), draws(first, 1)
    assert (a0, a1) == (draws(again, 0), draws(again, 1))
    assert a0 != a1


def test_a_line_that_fails_in_its_thread_keeps_the_error_and_logs_it(caplog):
    """A feeder that raises in the line's thread ends the line: the error is kept for the
    front end (LineRunner.error) and logged at ERROR as 'the line stopped' with its
    traceback. Bugs: the log line's words changed (operators grep for it), the error lost."""
    runner = LineRunner(read_line(FAULTS_FILE, [STEADY]), speed=math.inf)
    failure = RuntimeError("a feeder broke")

    def broken():
        raise failure
    runner.feeders[0].step = broken
    with caplog.at_level(logging.ERROR, logger="feeder_model.view"):
        runner.start()
        assert _wait(lambda: not runner.running)
    assert runner.error is failure
    records = [r for r in caplog.records if r.name == "feeder_model.view"]
    assert [r.getMessage() for r in records] == ["the line stopped"]
    assert records[0].levelno == logging.ERROR and records[0].exc_info[1] is failure


def test_stop_waits_at_most_its_bound_for_a_line_that_does_not_end():
    """stop(timeout_s) returns after at most timeout_s even when the line's thread cannot
    end (blocked in a callback that must not block, but does): the front end's shutdown
    must not hang. Bug: the thread joined without the bound (join(None): stop() waits for
    ever)."""
    blocked, release = threading.Event(), threading.Event()

    def stuck(_snapshot):
        blocked.set()
        release.wait(120.0)
    runner = LineRunner(read_line(FAULTS_FILE, [STEADY]), speed=math.inf,
                        update_period_s=0.05, on_snapshot=stuck)
    runner.start()
    try:
        assert blocked.wait(60.0)
        stopper = threading.Thread(target=runner.stop, kwargs={"timeout_s": 0.2}, daemon=True)
        stopper.start()
        stopper.join(30.0)
        assert not stopper.is_alive(), "stop() did not return within its bound"
        assert runner.running                            # the thread is still stuck
    finally:
        release.set()
    assert _wait(lambda: not runner.running)
