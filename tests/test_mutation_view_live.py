"""The embedded live view's wiring (feeder_model.view.live), mutation round five (issue 25,
helper m5d): :class:`LiveView` with a stand-in for the live server that records what it is
given, so that every argument, default and callback can be read back, and the two ways its
start can fail (foxglove-sdk's RuntimeError, the front's OSError) turned into one line.

The real server's wiring is tests/test_mutation_view_server.py's; no foxglove-sdk server is
started here (the module is imported only to stand in for its class)."""

import errno
import os
import time

import pytest

from feeder_model.core.errors import FeederConfigError
from feeder_model.view.line_file import read_line

pytest.importorskip("foxglove", reason="the view extra (foxglove-sdk) is not installed")

from test_mutation_view_line import FAULTS_FILE  # noqa: E402,I100 - the shared line file
from wait_support import wait_until

STEADY = "/faults/steady"


class FakeServer:
    """Records LiveServer's arguments and calls; ``port`` is not the one asked for (a bound
    port 0 comes back as another)."""

    made = []
    raises = None

    def __init__(self, feeders, host, port, allow_commands, submit=None, record=None):
        if FakeServer.raises is not None:
            raise FakeServer.raises
        self.args = (feeders, host, port, allow_commands, submit, record)
        self.port = 43210
        self.offered, self.results, self.stopped = [], [], 0
        FakeServer.made.append(self)

    def offer(self, snapshot):
        self.offered.append(snapshot)

    def command_result(self, result):
        self.results.append(result)

    def stop(self):
        self.stopped += 1


@pytest.fixture
def fake(monkeypatch):
    import feeder_model.view.server as server
    FakeServer.made, FakeServer.raises = [], None
    monkeypatch.setattr(server, "LiveServer", FakeServer)
    return FakeServer


def _wait(condition, timeout_s=30.0):
    return wait_until(condition, timeout_s)


def test_a_live_views_defaults_are_loopback_port_8765_no_commands_real_time_at_10_hz(fake):
    """``feeder-model view``'s documented defaults reach the server and the line: host
    127.0.0.1 (never the network by default), port 8765 (Foxglove's default), commands off,
    no recording, speed 1 (real time), 0.1 s between updates; the server gets each feeder's
    kind (a steady force feeder: no station, no voltage drive, a rigid bowl) and the line's
    own submit. Bugs: any default changed, the kinds or the queue not passed."""
    from feeder_model.view.live import LiveView
    specs = read_line(FAULTS_FILE, [STEADY])
    view = LiveView(specs)
    (server,) = fake.made
    feeders, host, port, allow, submit, record = server.args
    assert feeders == [(STEADY, False, False, False)]
    assert (host, port, allow, record) == ("127.0.0.1", 8765, False, None)
    assert submit == view.runner.submit
    assert (view.runner.speed, view.runner.update_period_s) == (1.0, 0.1)
    assert view.host == "127.0.0.1"
    assert view.ws_url == "ws://127.0.0.1:43210"         # the server's port, not the one asked


def test_a_live_views_settings_reach_the_server_and_the_line(fake, tmp_path):
    """Every setting given reaches its place: host and port, allow_commands and the record
    file to the server, speed and update period to the line; the URL names the host given.
    Bugs: a setting dropped or swapped with another."""
    from feeder_model.view.live import LiveView
    record = str(tmp_path / "line.mcap")
    view = LiveView(read_line(FAULTS_FILE, [STEADY]), "0.0.0.0", 9001, allow_commands=True,
                    record=record, speed=4.0, update_period_s=0.25)
    _, host, port, allow, _, got_record = fake.made[0].args
    assert (host, port, allow, got_record) == ("0.0.0.0", 9001, True, record)
    assert (view.runner.speed, view.runner.update_period_s) == (4.0, 0.25)
    assert view.ws_url == "ws://0.0.0.0:43210"


def test_a_started_view_sends_snapshots_and_results_to_the_server_and_stops_both(fake):
    """Started for 1 s of wall time, the line gives the server its snapshots (offer) and a
    client's command's result (command_result), then ends by itself after that second;
    stop() stops the line and the server, once each. Bugs: a callback not wired (the view
    shows nothing, a command is never answered), the duration dropped (a line that runs
    forever) or passed as something else, stop() leaving either running."""
    from feeder_model.view.live import LiveView
    view = LiveView(read_line(FAULTS_FILE, [STEADY]), speed=2.0, update_period_s=0.05)
    server = fake.made[0]
    view.runner.submit(STEADY, "restart", "client 1")
    assert view.start(duration_s=1.0) is view
    assert _wait(lambda: not view.runner.running, 60.0), "the line ran past its duration"
    assert view.runner.error is None
    assert server.offered and server.offered[-1] is view.runner.latest
    assert [(r.namespace, r.command) for r in server.results] == [(STEADY, "restart")]
    assert server.stopped == 0
    view.stop()
    assert server.stopped == 1 and not view.runner.running
    view = LiveView(read_line(FAULTS_FILE, [STEADY]), speed=2.0, update_period_s=0.05)
    view.start()
    try:
        time.sleep(1.5)                                  # a run without a duration goes on
        assert view.runner.running
    finally:
        view.stop()
    assert not view.runner.running and fake.made[1].stopped == 1


@pytest.mark.parametrize("raised, reason", [
    # foxglove-sdk 0.30's own text (its bind failure of a port in use, seen in this session)
    (RuntimeError("FoxgloveError: Failed to bind port: Address already in use (os error 98)"),
     "Failed to bind port: Address already in use (os error 98)"),
    (RuntimeError("no colon here"), "no colon here"),
    (OSError(errno.EADDRINUSE, "ignored"), os.strerror(errno.EADDRINUSE)),
    (OSError("no errno"), "no errno"),
])
def test_a_server_that_cannot_listen_is_one_line_naming_the_port_and_host(fake, raised,
                                                                          reason):
    """foxglove-sdk's bind failure (RuntimeError "FoxgloveError: Failed to bind port:
    ...") and the front's (OSError with an errno) become one FeederConfigError naming
    --ws-port, the host and the reason: the SDK's text after its first ": " (its error's
    class name) only, the OS's words for an errno (os.strerror), the error's own text
    without one; the SDK's traceback chain suppressed. Bugs: the reason cut at another
    colon (the last, the second: "Failed to bind port" lost) or not at all, the errno's
    number instead of its words, an OSError without errno lost, another key or host."""
    from feeder_model.view.live import LiveView
    fake.raises = raised
    with pytest.raises(FeederConfigError) as err:
        LiveView(read_line(FAULTS_FILE, [STEADY]), "::1", 9002)
    assert str(err.value) == f"--ws-port 9002 on ::1: cannot listen: {reason}"
    assert err.value.__suppress_context__ and err.value.__cause__ is None


def test_feeder_kinds_tell_a_voltage_drive_and_a_flexible_bowl():
    """feeder_kinds' third and fourth entries from the feeder's own settings: the voltage
    drive of tests/view_hammering.yaml (controller output "voltage"), and a flexible bowl,
    one whose prediction has the rim's vertical acceleration (the key
    feeder_model_node publishes prediction/rim_acceleration from; a stand-in model here, as
    no line file has a flexible bowl); a station from the line file's station section.
    Bugs: the voltage or rim test inverted or read from another key (config/line_example's
    feeders are all force-driven with rigid bowls)."""
    from dataclasses import replace
    from types import SimpleNamespace
    from feeder_model.files.config_files import resolve_config
    from feeder_model.view.live import feeder_kinds
    (voltage,) = read_line(FAULTS_FILE.parent / "view_hammering.yaml")
    assert feeder_kinds([voltage]) == [(voltage.namespace, False, True, False)]
    (rigid,) = read_line(resolve_config("line_example"), ["/line1/feeder_a"])
    rim = SimpleNamespace(predict=lambda f, force: SimpleNamespace(
        accelerations={"bowl_vertical": 1.0, "rim_vertical": 2.0}))
    assert feeder_kinds([rigid, replace(rigid, model=rim)]) == [
        ("/line1/feeder_a", True, False, False), ("/line1/feeder_a", True, False, True)]
