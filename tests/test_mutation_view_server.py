"""The live view's server and embedded view in this process (issue 25, mutation testing of
feeder_model.view.server and view.live): the JSON it sends, the client commands it refuses or
routes, every channel of a published snapshot read back from its MCAP recording with the
``mcap`` reader, and the line wired to the server.

Kept apart from tests/test_mutation_view.py: a test process that has run a foxglove-sdk server
hangs in mutmut's forked children (the SDK's runtime does not survive ``fork``), so the other
view modules' mutation runs leave these tests out, and view/server and view/live are measured
one mutant per fresh process (docs/mutation_testing.md)."""

import math

import pytest

from feeder_model.view import channels as C
from test_mutation_view import FAULTS_FILE, _snapshot  # noqa: I100 - the shared builders

pytest.importorskip("foxglove", reason="the view extra (foxglove-sdk) is not installed")


# ---------------------------------------------------------------------- the live server
def _server(**kw):
    from feeder_model.view.server import LiveServer
    kw.setdefault("port", 0)
    return LiveServer([("/a", True, False), ("/b", False, True, True)], "127.0.0.1", **kw)


def _read_mcap(path):
    """``[(topic, schema name, log time ns, message)]`` of an MCAP file, read with the
    ``mcap`` library (the file format's reference reader)."""
    import json as _json
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        return [(ch.topic, sc.name if sc else None, m.log_time, _json.loads(m.data))
                for sc, ch, m in make_reader(f).iter_messages()]


def test_a_message_is_json_with_null_for_every_non_finite_number():
    """Catches a NaN or an infinity sent as JSON's invalid NaN/Infinity (JSON.parse in the
    page fails on it), one left in a nested list, tuple or mapping, or a finite value or a
    text changed on the way."""
    import json as _json
    from feeder_model.view.server import _clean, encode
    message = {"a": 1.5, "b": math.nan, "c": [math.inf, 2, "x", (-math.inf, 3.25)],
               "d": {"e": math.nan, "f": None, "g": True}}
    assert _json.loads(encode(message)) == {"a": 1.5, "b": None, "c": [None, 2, "x",
                                                                       [None, 3.25]],
                                            "d": {"e": None, "f": None, "g": True}}
    assert encode({"x": 1.0, "y": [1, 2]}) == b'{"x": 1.0, "y": [1, 2]}'
    assert _clean(7) == 7 and _clean("nan") == "nan" and _clean(2.5) == 2.5


def test_only_a_json_object_with_a_text_command_is_a_command():
    """Catches a command taken from a JSON that is not an object, from a non-text value, or
    from bytes that are not UTF-8 (which would raise in the server's thread)."""
    from feeder_model.view.server import _command_of
    assert _command_of(b'{"command": "soft_stop"}') == "soft_stop"
    assert _command_of(b'{"command": 3}') is None
    assert _command_of(b'{"other": "soft_stop"}') is None
    assert _command_of(b'["soft_stop"]') is None
    assert _command_of(b'not json') is None
    assert _command_of(b'\xff\xfe') is None


def test_without_allow_commands_every_client_message_is_refused_and_counted():
    """Catches a client message reaching the line's queue while commands are off, or a
    refusal not counted."""
    submitted = []
    server = _server(submit=lambda *a: submitted.append(a))
    try:
        server.client_message(7, "/a/view/command", b'{"command": "soft_stop"}')
        assert (server.refused, server.accepted, submitted) == (1, 0, [])
    finally:
        server.stop()


def test_with_allow_commands_a_command_goes_to_its_feeder_and_garbage_is_answered(tmp_path):
    """Catches a command submitted to another namespace (the topic's suffix not stripped
    exactly), one on a topic of no feeder or not ending in view/command accepted, garbage
    accepted, or its refusal not answered on the feeder's command_result channel."""
    submitted = []
    record = tmp_path / "view.mcap"
    server = _server(allow_commands=True, submit=lambda *a: submitted.append(a),
                     record=str(record))
    try:
        server.client_message(7, "/a/view/command", b'{"command": "soft_stop"}')
        assert submitted == [("/a", "soft_stop", "client 7")]
        assert (server.accepted, server.refused) == (1, 0)
        server.client_message(7, "/c/view/command", b'{"command": "soft_stop"}')
        server.client_message(7, "/a/view/other", b'{"command": "soft_stop"}')
        server.client_message(7, "/a/view/command", b"garbage")
        server.client_message(7, "", b'{"command": "restart"}')
        assert (server.accepted, server.refused, len(submitted)) == (1, 4, 1)
    finally:
        server.stop()
    rows = _read_mcap(record)
    assert [(t, n, m) for t, n, _, m in rows] == [
        ("/a/view/command_result", "feeder_model/ViewCommandResult",
         {"command": "", "accepted": False, "reason": 'not {"command": ...} JSON'})]


def test_the_server_advertises_each_feeders_channels_the_line_and_the_diagnostics():
    """Catches a feeder's kind (station, voltage, flexible bowl) not passed to its channels,
    the command_result channel missing, or the line status or diagnostics left out."""
    server = _server()
    try:
        expected = [t for t, _ in C.channels_for("/a", True, False)] + ["/a/view/command_result"]
        expected += [t for t, _ in C.channels_for("/b", False, True, True)]
        expected += ["/b/view/command_result", "/line/view/status", "/diagnostics"]
        assert server.topics == expected
        assert server.allow_commands is False and server.port > 0
    finally:
        server.stop()


def test_a_published_snapshot_is_recorded_on_every_channel_at_its_wall_time(tmp_path):
    """Catches a channel's message that is not its builder's (another snapshot's, another
    feeder's), a log time other than the line's wall time in ns, the line status or the
    diagnostics not logged, a feeder absent from the server logged anyway, or a command's
    result lost (an unknown feeder's ignored)."""
    from feeder_model.view.line_runner import LineSnapshot
    from feeder_model.view.operator import CommandResult
    record = tmp_path / "view.mcap"
    server = _server(record=str(record))
    a = _snapshot(namespace="/a")
    stray = _snapshot(namespace="/zz")
    wall = 1_700_000_000.25
    try:
        server.publish(LineSnapshot(3.5, wall, (a, stray)))
        assert server.published == 1
        server.command_result(CommandResult("/a", "restart", True, "soft start"))
        server.command_result(CommandResult("/nope", "restart", True, "x"))
    finally:
        server.stop()
    rows = _read_mcap(record)
    import json as _json
    expected = {t: _json.loads(_json.dumps(c.build(a))) for t, c in C.channels_for("/a", True,
                                                                                  False)}
    got = {t: m for t, _, _, m in rows if t.startswith("/a/") and "command" not in t}
    assert got == expected
    assert {t for t, *_ in rows} == set(expected) | {"/line/view/status", "/diagnostics",
                                                    "/a/view/command_result"}
    assert all(lt == int(wall * 1e9) for t, _, lt, _ in rows if "command" not in t)
    line = next(m for t, _, _, m in rows if t == "/line/view/status")
    assert line == _json.loads(_json.dumps(C.line_status(3.5, wall, (a, stray))))
    diag = next(m for t, _, _, m in rows if t == "/diagnostics")
    assert diag["header"]["stamp"] == {"sec": 3, "nanosec": 500_000_000}
    assert [s["hardware_id"] for s in diag["status"]] == ["/a", "/zz"]
    result = next(m for t, _, _, m in rows if t == "/a/view/command_result")
    assert result == {"command": "restart", "accepted": True, "reason": "soft start"}
    names = {t: n for t, n, _, _ in rows}
    assert names["/a/view/status"] == "feeder_model/ViewStatus"
    assert names["/diagnostics"] == "diagnostic_msgs/msg/DiagnosticArray"
    assert names["/line/view/status"] == "feeder_model/LineStatus"


def test_a_full_queue_drops_its_oldest_snapshot_and_never_blocks():
    """Catches offer() blocking the line on a full queue, or dropping the newest snapshot
    instead of the oldest."""
    from feeder_model.view.server import QUEUE_DEPTH
    server = _server()
    server.stop()                                  # the publisher is gone: nothing drains
    for i in range(QUEUE_DEPTH + 3):
        server.offer(i)
    left = [server._queue.get_nowait() for _ in range(server._queue.qsize())]
    assert left == list(range(3, QUEUE_DEPTH + 3))



def test_a_live_view_wires_the_line_to_its_server_and_names_a_busy_port():
    """Catches the line's snapshots or command results not reaching the server (or the
    clients' commands not reaching the line), a URL without the bound port, or a port in
    use that raises the SDK's error instead of one line naming --ws-port and the host."""
    import socket
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.view.line_file import read_line
    from feeder_model.view.live import LiveView
    specs = read_line(FAULTS_FILE, ["/faults/steady"])
    view = LiveView(specs, "127.0.0.1", 0, allow_commands=True, speed=2.0,
                    update_period_s=0.05)
    try:
        assert view.runner.on_snapshot == view.server.offer
        assert view.runner.on_command == view.server.command_result
        assert view.ws_url == f"ws://127.0.0.1:{view.server.port}"
        assert (view.runner.speed, view.runner.update_period_s) == (2.0, 0.05)
        assert view.server.allow_commands is True
        view.server.client_message(1, "/faults/steady/view/command", b'{"command": "restart"}')
        assert view.runner._commands.get_nowait() == ("/faults/steady", "restart", "client 1")
        assert view.start(duration_s=30.0) is view
        deadline = __import__("time").monotonic() + 30.0
        while view.server.published == 0:
            assert __import__("time").monotonic() < deadline, "no snapshot reached the server"
            __import__("time").sleep(0.02)
    finally:
        view.stop()
    assert not view.runner.running
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen(1)
    port = busy.getsockname()[1]
    try:
        with pytest.raises(FeederConfigError) as err:
            LiveView(specs, "127.0.0.1", port)
    finally:
        busy.close()
    message = str(err.value)
    assert message.startswith(f"--ws-port {port} on 127.0.0.1: cannot listen: ")
    assert "\n" not in message and "FoxgloveError" not in message    # the SDK's prefix
    # the OS's own words for the error (the front binds the port, not the SDK)
    assert message.endswith(": cannot listen: " + __import__("os").strerror(
        __import__("errno").EADDRINUSE))


def test_a_protocol_clients_command_reaches_the_line_through_the_servers_listener():
    """Catches the server started without its listener (or without the clientPublish
    capability with --allow-commands): a client's advertised command channel and its
    message would never reach the line's queue. Spoken as Foxglove does (tests/view_client.py,
    subprotocol foxglove.sdk.v1), against the bare server."""
    import asyncio
    import time
    from view_client import ViewClient
    submitted = []
    server = _server(allow_commands=True, submit=lambda *a: submitted.append(a))

    async def talk():
        client = await ViewClient.connect(f"ws://127.0.0.1:{server.port}")
        assert "clientPublish" in client.info["capabilities"]
        await client.advertise(5, "/a/view/command")
        await client.wait(lambda: False, 0.3)          # the advertise before the data
        await client.publish(5, {"command": "reset_timeout"})
        deadline = time.monotonic() + 30.0
        while not submitted and time.monotonic() < deadline:
            await client.wait(lambda: False, 0.05)
        await client.close()
    try:
        asyncio.run(talk())
    finally:
        server.stop()
    assert len(submitted) == 1
    namespace, command, origin = submitted[0]
    assert (namespace, command) == ("/a", "reset_timeout") and origin.startswith("client ")


def test_the_server_info_names_the_line_and_json_only_when_clients_may_publish():
    """The protocol's serverInfo (the ws-protocol spec: ``name``, ``capabilities``,
    ``supportedEncodings``, which a server with clientPublish must send so that a client
    knows how to encode what it publishes): the app lists the connection as
    "feeder_model line"; with allow_commands clientPublish and JSON as the only encoding,
    without it neither. Two servers run at once on one machine (two lines, two views): the
    SDK's port behind the front is a free one each. Bugs: the name dropped (the SDK's
    default shown), the encodings not given with clientPublish (the app's Publish panel
    then has no encoding to send), the SDK's port fixed (the second view cannot start)."""
    import asyncio
    from view_client import ViewClient
    commands, plain = _server(allow_commands=True), None
    try:
        plain = _server()

        async def infos():
            out = []
            for server in (commands, plain):
                client = await ViewClient.connect(f"ws://127.0.0.1:{server.port}")
                out.append(client.info)
                await client.close()
            return out
        with_commands, without = asyncio.run(infos())
        assert commands.server.port != plain.server.port
    finally:
        commands.stop()
        if plain is not None:
            plain.stop()
    assert with_commands["name"] == without["name"] == "feeder_model line"
    assert "clientPublish" in with_commands["capabilities"]
    assert with_commands["supportedEncodings"] == ["json"]
    assert "clientPublish" not in without["capabilities"]
    assert not without.get("supportedEncodings")


def test_a_snapshot_that_fails_to_publish_is_logged_and_the_next_is_published(caplog):
    """The publisher thread goes on after a snapshot it cannot publish: the failure is
    logged at ERROR as 'publishing a snapshot failed' with its traceback (what an operator
    greps the log for), and the next snapshot is published. Bugs: the log line's words
    changed or empty, the loop ended by one bad snapshot."""
    import logging
    import time
    from types import SimpleNamespace
    from feeder_model.view.line_runner import LineSnapshot
    server = _server()
    try:
        with caplog.at_level(logging.ERROR, logger="feeder_model.view"):
            server.offer(SimpleNamespace(wall_s="not a time", feeders=()))
            server.offer(LineSnapshot(1.0, 1_700_000_000.0, (_snapshot(namespace="/a"),)))
            deadline = time.monotonic() + 30.0
            while server.published == 0 and time.monotonic() < deadline:
                time.sleep(0.02)
    finally:
        server.stop()
    assert server.published == 1
    failed = [r for r in caplog.records if r.name == "feeder_model.view"]
    assert [r.getMessage() for r in failed] == ["publishing a snapshot failed"]
    assert failed[0].levelno == logging.ERROR and failed[0].exc_info[0] is TypeError
