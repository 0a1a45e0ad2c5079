"""The live view's server (issue 28) seen as a client sees it: the Foxglove WebSocket protocol
spoken with ``websockets`` (subprotocol ``foxglove.sdk.v1``, tests/view_client.py), against
a line of tests' own state (tests/view_support.py records it in the line's thread)."""

import asyncio
import json
import random
import socket
import statistics
import threading
import time

import pytest

from view_support import FAULTS, LINE, ServedLine, run_cli  # noqa: I100 - skips without foxglove
from view_client import SUBPROTOCOL, ViewClient

pytestmark = pytest.mark.slow

NAMESPACES = ("/line1/feeder_a", "/line1/feeder_b", "/line1/feeder_c", "/line2/feeder_a")
EVERY_FEEDER = ("view/status", "view/command_result", "drive/frequency", "drive/amplitude",
                "prediction/bowl_acceleration", "prediction/floor_force",
                "prediction/feed_rate", "view/feed", "measurement/bowl_acceleration",
                "measurement/bowl_phase", "estimate/parts_mass", "view/controller",
                "view/counters", "view/diagnostics")
STATION = ("station/queue_length", "station/parts_delivered", "station/machine_starved",
           "station/counts")
#: The contract's NS/view/status keys (VIEW_CONTRACT.md).
STATUS_KEYS = {"stamp_s", "feeder", "state", "level", "message", "bowl_acceleration_m_s2",
               "target_acceleration_m_s2", "frequency_hz", "feed_rate_parts_per_min",
               "queue_parts", "queue_capacity_parts", "parts_delivered", "alarms"}
#: The targets config/line_example.yaml gives the controllers (m/s^2).
TARGETS = {"/line1/feeder_a": 16.0, "/line1/feeder_b": 18.0, "/line1/feeder_c": 14.0,
           "/line2/feeder_a": 18.0}


def expected_topics():
    topics = {f"{ns}/{name}" for ns in NAMESPACES for name in EVERY_FEEDER}
    topics |= {f"/line1/feeder_a/{name}" for name in STATION}
    return topics | {"/line/view/status", "/diagnostics"}


def run(coro):
    return asyncio.run(coro)


def test_every_feeder_of_the_line_advertises_its_channels_with_json_schemas():
    """Catches a feeder or a channel missing from the advertisement (station channels on the
    feeder without a station too), a channel without its JSON schema, or a status schema
    that does not require the contract's keys."""
    async def check(line):
        client = await ViewClient.connect(line.url)
        assert client.ws.subprotocol == SUBPROTOCOL
        assert await client.wait(lambda: expected_topics() <= set(client.channels), 30.0)
        assert set(client.channels) == expected_topics()
        for topic, channel in client.channels.items():
            assert channel["encoding"] == "json", topic
            assert channel["schemaEncoding"] == "jsonschema", topic
            schema = json.loads(channel["schema"])
            assert schema["type"] == "object" and schema["title"] == channel["schemaName"]
        status = json.loads(client.channels["/line1/feeder_b/view/status"]["schema"])
        assert STATUS_KEYS <= set(status["required"])
        await client.close()
    with ServedLine() as line:
        run(check(line))


def _convey_rate(row):
    """The feed rate of the prediction node's drive at that update, computed here (parts/min)."""
    from feeder_model.conveying.solver import convey_feeder
    from feeder_model.service.feeder_service import CONVEYING_MAX_CYCLES
    force = row["magnet_force_n"]
    if force == 0.0:
        return 0.0
    return convey_feeder(row["model"], row["frequency_hz"], force,
                         max_cycles=CONVEYING_MAX_CYCLES).feed_rate


def test_status_messages_carry_the_lines_own_feed_rate_and_level_within_an_update():
    """Catches a status message whose feed rate is not the one the prediction node computes
    for its drive at that update, a diagnostics level that is not the feeder's, a line total
    that is not the sum of its feeders, values that reach the client later than an update
    period (median), and the shipped example's feeders conveying backwards once they track."""
    async def check(line):
        client = await ViewClient.connect(line.url)
        status = [f"{ns}/view/status" for ns in NAMESPACES]
        await client.wait(lambda: set(status) <= set(client.channels), 30.0)
        await client.subscribe(status + ["/line/view/status"])
        assert await client.wait(lambda: all(
            len(client.messages.get(t, ())) >= 40 for t in status), 90.0)
        await client.close()
        return client
    with ServedLine(speed=4.0) as line:
        client = run(check(line))
    latencies, compared = [], 0
    for ns in NAMESPACES:
        for _, received_s, message in client.messages[f"{ns}/view/status"]:
            latencies.append(received_s - message["wall_time_s"])
            row = line.truth_at(ns, message["stamp_s"])
            assert row is not None and message["feeder"] == ns
            assert message["level"] == row["level"]
            assert message["target_acceleration_m_s2"] == row["target"]
            if row["frequency_hz"] is not None:
                assert message["feed_rate_parts_per_min"] == pytest.approx(_convey_rate(row),
                                                                           rel=1e-9, abs=1e-12)
                compared += 1
        last = client.messages[f"{ns}/view/status"][-1][2]
        if last["state"] == "tracking":
            assert last["feed_rate_parts_per_min"] > 0.0, (ns, last)
    assert compared > 100
    by_stamp = {}
    for ns in NAMESPACES:
        for _, _, m in client.messages[f"{ns}/view/status"]:
            by_stamp.setdefault(m["stamp_s"], {})[ns] = m
    totals = [m for _, _, m in client.messages["/line/view/status"]
              if len(by_stamp.get(m["stamp_s"], {})) == len(NAMESPACES)]
    assert len(totals) > 20
    for total in totals:
        feeders = by_stamp[total["stamp_s"]]
        assert total["feeders"] == list(NAMESPACES)
        assert total["feed_rate_parts_per_min"] == pytest.approx(
            sum(m["feed_rate_parts_per_min"] or 0.0 for m in feeders.values()), rel=1e-12)
        assert total["worst_level"] == max(m["level"] for m in feeders.values())
    assert statistics.median(latencies) <= line.runner.update_period_s


async def _wait_state(client, topic, states, timeout_s=120.0):
    return await client.wait(lambda: (client.last(topic) or {}).get("state") in states,
                             timeout_s)


async def _command(client, ns, command, channel_id=1):
    if channel_id not in getattr(client, "_advertised", set()):
        await client.advertise(channel_id, f"{ns}/view/command")
        client._advertised = getattr(client, "_advertised", set()) | {channel_id}
        await client.wait(lambda: False, 0.3)   # the advertise before the data
    await client.publish(channel_id, {"command": command})


def test_commands_are_refused_without_allow_commands():
    """Catches a server that lets clients publish without --allow-commands (a soft stop from
    any browser on the plant network), or a refused command that still reaches the line."""
    ns = "/line1/feeder_b"
    topic = f"{ns}/view/status"

    async def check(line):
        client = await ViewClient.connect(line.url)
        assert "clientPublish" not in client.info["capabilities"]
        await client.wait(lambda: topic in client.channels, 30.0)
        await client.subscribe([topic])
        assert await _wait_state(client, topic, {"tracking"})
        await _command(client, ns, "soft_stop")
        before = len(client.messages[topic])
        assert await client.wait(lambda: len(client.messages[topic]) >= before + 20, 60.0)
        after = [m for _, _, m in client.messages[topic][before:]]
        await client.close()
        return after
    with ServedLine(speed=4.0) as line:
        after = run(check(line))
        feeder = line.runner.by_namespace[ns]
        assert feeder.operator_commands == {"soft_stop": 0, "restart": 0, "reset_timeout": 0}
    assert all(m["target_acceleration_m_s2"] == TARGETS[ns] for m in after)
    assert all(m["state"] not in ("stopping", "stopped") for m in after)


def test_soft_stop_brings_the_target_to_zero_and_restart_brings_it_back():
    """Catches a soft stop that does not stop the feeder (target, force and vibration not
    going to 0 at the frequency in force), a restart that does not give the target back or
    restarts with a new search, and commands not counted or answered."""
    ns = "/line1/feeder_b"
    topic, result = f"{ns}/view/status", f"{ns}/view/command_result"

    async def check(line):
        client = await ViewClient.connect(line.url)
        assert "clientPublish" in client.info["capabilities"]
        await client.wait(lambda: {topic, result} <= set(client.channels), 30.0)
        await client.subscribe([topic, result])
        assert await _wait_state(client, topic, {"tracking"})
        mark = len(client.messages[topic])  # a tracking status is the last before it
        await _command(client, ns, "soft_stop")
        assert await _wait_state(client, topic, {"stopped"}, 60.0)
        assert await client.wait(lambda: client.last(topic)["bowl_acceleration_m_s2"] < 0.2,
                                 60.0)
        stopped = client.last(topic)
        # the status in force when the stop began: the last before the first the command
        # touched (the tracker moves the frequency until the command arrives, which a loaded
        # machine delays). The first touched may still read tracking: the target in force is
        # 0 from the command on, the ramp-down begins at the drive's next step (a status of
        # that instant, taken for the running one, failed the target check once in a run)
        seen = [m for _, _, m in client.messages[topic]]
        held = next(i for i in range(mark, len(seen))
                    if seen[i]["state"] in ("stopping", "stopped")
                    or seen[i]["target_acceleration_m_s2"] == 0.0)
        running = seen[held - 1]
        await _command(client, ns, "restart")
        assert await client.wait(lambda: abs(client.last(topic)["bowl_acceleration_m_s2"]
                                             - TARGETS[ns]) < 0.5, 90.0)
        restarted = [m for _, _, m in client.messages[topic]]
        results = [m for _, _, m in client.messages[result]]
        await client.close()
        return running, stopped, restarted, results
    with ServedLine(allow_commands=True, speed=4.0) as line:
        running, stopped, history, results = run(check(line))
        feeder = line.runner.by_namespace[ns]
        assert feeder.operator_accepted["soft_stop"] == feeder.operator_accepted["restart"] == 1
    assert running["target_acceleration_m_s2"] == TARGETS[ns]
    assert stopped["target_acceleration_m_s2"] == 0.0
    # the stop holds the frequency in force (no search), within the tracking's last step
    assert stopped["frequency_hz"] == pytest.approx(running["frequency_hz"], abs=0.05)
    assert [r["command"] for r in results] == ["soft_stop", "restart"]
    assert all(r["accepted"] for r in results)
    states = [m["state"] for m in history[history.index(stopped):]]
    assert "searching" not in states                       # restart at the operating point
    assert history[-1]["target_acceleration_m_s2"] == TARGETS[ns]


async def _abuse(line):
    """20 pages (the status channels) and one Foxglove (every channel) at once; one drops its
    connection mid-stream, one sends garbage; one soft-stops a feeder in the middle. Returns
    whether a new client is still served, and the command's results."""
    clients = [await ViewClient.connect(line.url) for _ in range(21)]
    for i, c in enumerate(clients):
        await c.wait(lambda c=c: "/line/view/status" in c.channels, 30.0)
        await c.subscribe(sorted(t for t in c.channels if i == 20 or t.endswith("/status")
                                 or t.endswith("/command_result")))
    await asyncio.gather(*(c.wait(lambda c=c: sum(map(len, c.messages.values())) > 10, 30.0)
                           for c in clients))
    clients[0].ws.transport.abort()                         # gone mid-stream
    rng = random.Random(5)
    garbage = clients[1].ws
    for _ in range(50):
        await garbage.send(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 64))))
    for text in ("not json", '{"op": "subscribe", "subscriptions": "x"}', "[]",
                 '{"op": "advertise", "channels": [{"id": 1}]}'):
        await garbage.send(text)
    commander = clients[2]
    await _command(commander, "/line1/feeder_c", "soft_stop", channel_id=9)
    await commander.wait(lambda: commander.last("/line1/feeder_c/view/command_result")
                         is not None, 60.0)
    await asyncio.gather(*(c.wait(lambda: False, 2.0) for c in clients[2:]))
    fresh = await ViewClient.connect(line.url)
    await fresh.wait(lambda: "/line/view/status" in fresh.channels, 30.0)
    await fresh.subscribe(["/line/view/status"])
    served = await fresh.wait(lambda: len(fresh.messages.get("/line/view/status", ())) >= 3,
                              30.0)
    await fresh.close()
    for c in clients[1:]:     # the rest leave without a close handshake (a closed laptop)
        c.ws.transport.abort()
    return served, commander.messages["/line1/feeder_c/view/command_result"]


def test_clients_that_drop_flood_or_send_garbage_do_not_harm_the_line():
    """Catches a view that can stall or break the line: a client that vanishes mid-stream,
    20 clients at once, garbage frames; the feeders must keep their clock (every measurement
    period stepped), every controller command must reach its virtual feeder and prediction,
    and the operator's command in the middle must be applied exactly once."""
    with ServedLine(allow_commands=True, speed=2.0) as line:
        served, results = run(_abuse(line))
        runner = line.runner
        assert runner.running and runner.error is None
    time_s = runner.time_s     # the line stopped: its state no longer moves
    feeders = list(runner.feeders)
    assert served
    assert [r[2]["accepted"] for r in results] == [True]
    for f in feeders:
        assert f.ticks == pytest.approx(f.time_s / f.period_s, abs=1e-6)
        # within one period of the line (the feeders step in lock step), its end included:
        # 5.15 against 5.14 s is 0.010000000000000009 s in floating point
        assert abs(f.time_s - time_s) <= f.period_s * (1.0 + 1e-9)
        assert f.commands_sent == f.commands_applied > 0
        expected = 1 if f.namespace == "/line1/feeder_c" else 0
        assert f.operator_commands["soft_stop"] == f.operator_accepted["soft_stop"] == expected


def test_a_starving_station_and_its_sensor_timeout_reach_the_status():
    """Catches the station's starvation or the track control's latched sensor time-out
    (ERROR after sensor_timeout_s without a part at the sensor: 15 s in
    tests/view_faults.yaml) not reaching the feeder's status, or reaching the other feeder."""
    async def check(line):
        client = await ViewClient.connect(line.url)
        topics = ["/faults/starving/view/status", "/faults/steady/view/status"]
        await client.wait(lambda: set(topics) <= set(client.channels), 30.0)
        await client.subscribe(topics)
        assert await client.wait(lambda: (client.last(topics[0]) or {}).get("level") == 2,
                                 90.0)
        await client.close()
        return [m for _, _, m in client.messages[topics[0]]], client.last(topics[1])
    with ServedLine(FAULTS, speed=4.0) as line:
        starving, steady = run(check(line))
    first_error = next(m for m in starving if m["level"] == 2)
    assert first_error["alarms"] == {"strike": False, "starved": True, "sensor_timeout": True}
    assert first_error["stamp_s"] == pytest.approx(15.0, abs=0.15)
    assert first_error["target_acceleration_m_s2"] == 0.0
    assert all(m["alarms"]["starved"] for m in starving)
    assert starving[0]["queue_capacity_parts"] == 25          # track_length / part_length
    assert steady["alarms"] == {"strike": False, "starved": False, "sensor_timeout": False}
    assert steady["queue_parts"] is None


def _busy_port():
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen()
    return sock


@pytest.mark.parametrize("case", ["namespace", "port", "typo"])
def test_bad_input_is_one_line_and_exit_2(case, tmp_path, capsys):
    """Catches a traceback or a silent start for an unknown feeder namespace, a live-server
    port in use and a misspelt key of a controller section (the command's own main, as the
    console script calls it)."""
    import importlib
    cli = importlib.import_module("feeder_model.cli.main")
    sock = None
    if case == "namespace":
        args, named = [str(LINE), "--feeder", "/line9/nope"], "'/line9/nope'"
    elif case == "port":
        sock = _busy_port()
        port = sock.getsockname()[1]
        args, named = [str(LINE), "--ws-port", str(port), "--port", "0"], f"--ws-port {port}"
    else:
        text = LINE.read_text().replace("    max_force: 400.0", "    max_forc: 400.0")
        typo = tmp_path / "line.yaml"
        typo.write_text(text)
        args, named = [str(typo), "--ws-port", "0", "--port", "0"], "max_forc"
    try:
        status = cli.main(["view"] + args + ["--duration", "0"])
    finally:
        if sock is not None:
            sock.close()
    out, err = capsys.readouterr()
    assert status == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("feeder-model: error: "), err
    assert named in lines[0]
    assert out == ""


def test_record_writes_the_advertised_channels_to_mcap(tmp_path):
    """Catches --record missing channels or schemas, or an MCAP file left unfinished when the
    command ends (a reader then fails on the summary)."""
    from mcap.reader import make_reader
    path = tmp_path / "line.mcap"
    done = run_cli([str(LINE), "--ws-port", "0", "--port", "0", "--duration", "3",
                    "--speed", "3", "--record", str(path)])
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.splitlines()[:2]
    assert first.startswith("ws://127.0.0.1:") and second.startswith("http://127.0.0.1:")
    assert "warning" not in done.stderr
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        # a channel with no message yet (no command was sent) has no record in the file
        assert {t for t in expected_topics() if not t.endswith("/command_result")} <= topics
        assert all(s.encoding == "jsonschema" for s in summary.schemas.values())
        stamps = []
        for _, channel, message in reader.iter_messages(topics=["/line1/feeder_b/view/status"]):
            stamps.append(json.loads(message.data)["stamp_s"])
    assert len(stamps) >= 10
    steps = {round(b - a, 9) for a, b in zip(stamps, stamps[1:])}
    assert steps == {0.1}


def test_a_host_beyond_loopback_is_served_with_a_warning(capsys):
    """Catches --host 0.0.0.0 opening the page and the live channels to the plant network
    without a word, or the URLs not being the first lines printed."""
    import importlib
    cli = importlib.import_module("feeder_model.cli.main")
    status = cli.main(["view", str(LINE), "--host", "0.0.0.0", "--ws-port", "0", "--port", "0",
                       "--duration", "0"])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert out.splitlines()[0].startswith("ws://0.0.0.0:")
    assert out.splitlines()[1].startswith("http://")
    assert "warning: --host 0.0.0.0" in err and "no login" in err


def test_sigterm_ends_the_view_cleanly_with_its_recording_finished(tmp_path):
    """Catches SIGTERM (a service manager stopping the view) killing the process without
    finishing the MCAP file (no summary: a reader refuses it) or with a non-zero status."""
    import signal
    from mcap.reader import make_reader
    from view_support import start_cli
    path = tmp_path / "line.mcap"
    proc = start_cli([str(LINE), "--ws-port", "0", "--port", "0", "--record", str(path)])
    try:
        assert proc.stdout.readline().startswith("ws://")
        assert proc.stdout.readline().startswith("http://")
        start = time.monotonic()       # until the writer's first chunk is on disk
        while path.stat().st_size < 20_000 and time.monotonic() - start < 60.0:
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count > 0


def test_stop_ends_a_line_that_is_far_behind_within_an_update(monkeypatch):
    """Catches a stop that waits for the line to catch up first (LiveView.stop() took ~20 s in
    a fixture teardown on a loaded machine): at 1000 x real time with a step slowed down, the
    line is hundreds of seconds of line time behind when stop() is called; the line's thread
    must have ended when stop() returns (its join, not a sleep) after at most one update
    period (0.1 s) of line time more; the runner that caught up first went on to the end of
    its catch-up (2.8 s of line time more here; on a loaded machine, the teardown's ~20 s)."""
    from feeder_model.view.feeder_run import FeederRun
    step = FeederRun.step

    def slow_step(self):
        step(self)
        time.sleep(0.002)
    monkeypatch.setattr(FeederRun, "step", slow_step)
    line = ServedLine(FAULTS, speed=1000.0)
    started, far = time.monotonic(), threading.Event()
    forward = line.runner.on_snapshot

    def record(snapshot):
        forward(snapshot)
        if snapshot.stamp_s >= 0.5:
            far.set()
    line.runner.on_snapshot = record
    line.view.start()
    try:
        assert far.wait(120.0), "the line never made 0.5 s of line time"
    finally:
        behind = (time.monotonic() - started) * 1000.0 - line.runner.time_s
        at_stop = line.runner.time_s
        line.view.stop()
    assert behind > 50.0                                   # the premise: far behind
    assert not line.runner.running
    assert line.runner.time_s - at_stop <= 0.1 + 0.02      # one update, a step of slack


HAMMERING = FAULTS.with_name("view_hammering.yaml")


def test_a_feeder_driven_into_strikes_shows_a_strike_alarm_and_error_within_2_s():
    """Catches the virtual feeder's strikes (the armature on its stop: ERROR for 1 s after
    each) not reaching the feeder's status as alarms.strike and level 2 (ERROR), reaching it
    late (more than 2 s of line time after the first contact), or a strike alarm that is on
    regardless (during the resonance search at 20 N, far from the stop).
    tests/view_hammering.yaml: a voltage-driven BFV whose controller has no hammering margin
    to speak of; the first contact is the line's own (the virtual feeder's first_contact_s,
    ~3.41 s). The prediction's own hammering check may raise the alarm a little earlier."""
    ns = "/faults/hammering"
    topic = f"{ns}/view/status"

    async def check(line):
        plant = line.runner.by_namespace[ns].plant
        client = await ViewClient.connect(line.url)
        await client.wait(lambda: topic in client.channels, 30.0)
        await client.subscribe([topic])

        def past_first_contact():
            contact = plant.first_contact_s
            last = client.last(topic) or {}
            return contact is not None and last.get("stamp_s", 0.0) >= contact + 2.0
        assert await client.wait(past_first_contact, 300.0), client.last(topic)
        await client.close()
        return [m for _, _, m in client.messages[topic]], plant.first_contact_s
    with ServedLine(HAMMERING, speed=4.0) as line:
        statuses, first_contact_s = run(check(line))
    window = [m for m in statuses if first_contact_s <= m["stamp_s"] <= first_contact_s + 2.0]
    alarm = next((m for m in window if m["alarms"]["strike"] and m["level"] == 2), None)
    print(f"first contact {first_contact_s:.3f} s; strike alarm and ERROR at "
          f"{alarm and alarm['stamp_s']} s of line time; first strike alarm at "
          f"{next(m['stamp_s'] for m in statuses if m['alarms']['strike'])} s")
    assert alarm is not None, window[:3]
    assert "strikes" in alarm["message"] or "hammering" in alarm["message"]
    searching = [m for m in statuses if m["state"] == "searching"]
    assert searching and not any(m["alarms"]["strike"] for m in searching)
