"""The live server's subprotocol front (feeder_model.view.subprotocol_front), mutation round
five (issue 25, helper m5d): the front alone, before an independent WebSocket server written
with ``websockets`` (not foxglove-sdk), and spoken to by ``websockets``' own client or by
hand-made HTTP handshakes (RFC 6455 section 4; HTTP/1.1 message syntax, RFC 9112).

No foxglove-sdk server here: each test builds its own front and upstream (mutmut ties a
test to the functions it calls), and stops both."""

import socket
import threading

import pytest
from websockets.datastructures import Headers
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect
from websockets.sync.server import serve

from feeder_model.view import subprotocol_front as F
from wait_support import wait_until

LICHTBLICK = "foxglove.websocket.v1"
#: RFC 6455 section 1.3's sample key and the accept it gives.
KEY, ACCEPT = "dGhlIHNhbXBsZSBub25jZQ==", "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="


class Upstream:
    """An echo WebSocket server in a thread (``websockets``), standing for the SDK's: it
    speaks only ``foxglove.sdk.v1`` (or ``subprotocols``) and keeps each handshake it got."""

    def __init__(self, subprotocols=(F.SDK_SUBPROTOCOL,)):
        self.requests = []

        def echo(ws):
            self.requests.append(ws.request)
            for message in ws:
                ws.send(message)
        self.server = serve(echo, "127.0.0.1", 0, subprotocols=list(subprotocols),
                            max_size=None, compression=None)
        self.port = self.server.socket.getsockname()[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.server.shutdown()
        self.thread.join(10.0)


@pytest.fixture
def front():
    upstream = Upstream()
    front = F.SubprotocolFront("127.0.0.1", 0, upstream.port)
    front.test_upstream = upstream
    yield front
    front.stop()
    upstream.close()


def _wait(condition, timeout_s=30.0):
    return wait_until(condition, timeout_s)


def _answer(port, head: bytes) -> bytes:
    """Everything the front sends back to a hand-made request until it closes (30 s)."""
    with socket.create_connection(("127.0.0.1", port), timeout=30.0) as sock:
        sock.sendall(head)
        answer = b""
        while True:
            chunk = sock.recv(65536)
            if not chunk:
                return answer
            answer += chunk


def _request(*lines) -> bytes:
    return ("\r\n".join(["GET /chan?x=1 HTTP/1.1", "Host: 127.0.0.1", "Upgrade: websocket",
                         "Connection: Upgrade", f"Sec-WebSocket-Key: {KEY}",
                         "Sec-WebSocket-Version: 13", *lines]) + "\r\n\r\n").encode()


# ---------------------------------------------------------------------- the pure parts
def test_the_first_offer_the_front_speaks_is_chosen_across_every_protocol_header():
    """RFC 6455 4.1: Sec-WebSocket-Protocol may come in several header lines, each a comma
    list, in the client's order of preference. Bugs: only the first header line read, the
    server's order preferred to the client's, an unknown name accepted, no offer accepted."""
    headers = Headers([("Sec-WebSocket-Protocol", "bogus.v1, foxglove.websocket.v1"),
                       ("Host", "x"), ("sec-websocket-protocol", "foxglove.sdk.v1")])
    assert F.offered(headers) == ["bogus.v1", LICHTBLICK, "foxglove.sdk.v1"]
    assert F.choose(F.offered(headers)) == LICHTBLICK
    assert F.choose(["foxglove.sdk.v1", LICHTBLICK]) == "foxglove.sdk.v1"
    assert F.choose(["bogus.v1", "foxglove.sdk.v2"]) is None
    assert F.choose([]) is None


def test_a_refusal_is_an_http_400_whose_body_names_both_subprotocols_and_the_offer():
    """The refusal read back as HTTP (websockets' parser): status 400 "Bad Request", a
    Content-Length equal to the body's bytes (a wrong one hangs or cuts a browser's read),
    text/plain in UTF-8, Connection: close, and a body naming what to offer and what was
    offered ("none" for no offer). Bugs: another status, a length off by the newline, the
    names joined wrongly, the offer left out."""
    for names, offer in ((["bogus.v1", "x"], "bogus.v1, x"), ([], "none")):
        response = F.parse_response(F.refusal(names))
        assert (response.status_code, response.reason_phrase) == (400, "Bad Request")
        body = (f"Foxglove WebSocket: offer one of the subprotocols foxglove.sdk.v1, "
                f"foxglove.websocket.v1 (offered: {offer})\n").encode()
        assert bytes(response.body) == body
        assert response.headers["Content-Length"] == str(len(body))
        assert response.headers["Content-Type"] == "text/plain; charset=utf-8"
        assert response.headers["Connection"] == "close"


def test_the_upstream_request_drops_the_clients_offers_in_any_case_and_keeps_the_rest():
    """Header names are case-insensitive (RFC 9110 5.1): a client writing
    ``sec-websocket-protocol`` in lower case (two lines) and an extension offer must leave
    exactly one Sec-WebSocket-Protocol, foxglove.sdk.v1, and no extension offer; the path
    with its query, the method, the protocol version and every other header (key, version,
    an origin) are the client's. Bugs: the drop matched by exact case (the SDK then sees the
    client's foxglove.websocket.v1 too: HTTP 400), a header other than those two dropped."""
    request = F.parse_request(_request("sec-websocket-protocol: foxglove.websocket.v1",
                                       "SEC-WEBSOCKET-PROTOCOL: bogus.v1",
                                       "sec-websocket-extensions: permessage-deflate",
                                       "Origin: http://plant.example"))
    passed = F.parse_request(F.upstream_request(request))
    assert passed.headers.get_all("Sec-WebSocket-Protocol") == ["foxglove.sdk.v1"]
    assert passed.headers.get_all("Sec-WebSocket-Extensions") == []
    assert (passed.path, passed.method, passed.protocol) == ("/chan?x=1", "GET", "HTTP/1.1")
    kept = [(k.lower(), v) for k, v in passed.headers.raw_items()
            if k.lower() != "sec-websocket-protocol"]
    assert kept == [("host", "127.0.0.1"), ("upgrade", "websocket"), ("connection", "Upgrade"),
                    ("sec-websocket-key", KEY), ("sec-websocket-version", "13"),
                    ("origin", "http://plant.example")]


def test_a_switch_names_the_clients_choice_once_and_keeps_every_other_header():
    """The SDK's 101 goes back with its status, reason and headers, Sec-WebSocket-Protocol
    (any case) replaced by the client's choice, once; an answer that is no 101 (a 400, a
    1010 that merely starts with the digits, a status line without a code) goes back byte
    for byte. Bugs: the reason or a header lost, the SDK's name kept beside the client's,
    a non-101 rewritten (its body is in the bytes copied after the head)."""
    switched = F.parse_response(F.client_response(
        b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        b"sec-websocket-protocol: foxglove.sdk.v1\r\nSec-WebSocket-Accept: " + ACCEPT.encode()
        + b"\r\nServer: sdk\r\n\r\n", LICHTBLICK))
    assert (switched.status_code, switched.reason_phrase) == (101, "Switching Protocols")
    assert [(k.lower(), v) for k, v in switched.headers.raw_items()] == [
        ("upgrade", "websocket"), ("connection", "Upgrade"), ("sec-websocket-accept", ACCEPT),
        ("server", "sdk"), ("sec-websocket-protocol", LICHTBLICK)]
    for head in (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 3\r\n\r\n",
                 b"HTTP/1.1 1010 Odd\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n",
                 b"HTTP/1.1\r\n\r\n"):
        assert F.client_response(head, LICHTBLICK) == head


def test_a_response_head_of_any_status_parses_with_or_without_a_length():
    """parse_response reads any response head (RFC 9112 6.3: without Content-Length a 200's
    body runs to the connection's end, here the head's own end; a 101 has none). Bugs: the
    read to the end not given to websockets' parser (a TypeError on every answer without a
    length), the reason phrase or a header lost."""
    plain = F.parse_response(b"HTTP/1.1 200 OK\r\nServer: sdk\r\n\r\n")
    assert (plain.status_code, plain.reason_phrase, bytes(plain.body)) == (200, "OK", b"")
    assert plain.headers["Server"] == "sdk"
    switch = F.parse_response(b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n\r\n")
    assert (switch.status_code, switch.headers["Upgrade"]) == (101, "websocket")


# ---------------------------------------------------------------------- the front at work
def test_a_lichtblick_client_talks_to_the_sdk_side_through_the_front_unchanged(front):
    """A foxglove.websocket.v1 client (websockets' own, which checks the accept of its key
    and that the subprotocol is one it offered) connects through the front to a server that
    speaks only foxglove.sdk.v1; the server saw one handshake, with foxglove.sdk.v1 and the
    client's path; a 300 kB text message (more than one copied chunk of 64 kB) and a binary
    one come back whole, in order, through both copies. Bugs: the client's name passed on
    (the server's 400), the server's name handed back (the client drops it), a chunk lost
    or a copy that ends after its first read, the connection not counted."""
    text = "".join(chr(65 + i % 26) for i in range(300_000))
    blob = bytes(range(256)) * 1000
    url = f"ws://127.0.0.1:{front.port}/chan?x=1"
    with connect(url, subprotocols=[LICHTBLICK], max_size=None, compression=None,
                 open_timeout=30) as client:
        assert client.subprotocol == LICHTBLICK
        client.send(text)
        client.send(blob)
        assert client.recv(timeout=30) == text
        assert client.recv(timeout=30) == blob
    upstream = front.test_upstream
    assert len(upstream.requests) == 1
    assert upstream.requests[0].headers.get_all("Sec-WebSocket-Protocol") == ["foxglove.sdk.v1"]
    assert upstream.requests[0].path == "/chan?x=1"
    assert front.connections == 1 and front.refused == 0
    assert _wait(lambda: not front._writers)          # both sides released after the close


def test_a_client_offering_nothing_the_front_speaks_gets_the_400_and_never_reaches_the_sdk(
        front):
    """A handshake without a Foxglove name is answered with the refusal (the status line,
    the body naming the offer), the connection then closed, counted as refused and never
    passed to the server. Bugs: a refused client let through, not counted, left open, or
    its refusal not sent (drained) before the close."""
    answer = _answer(front.port, _request("Sec-WebSocket-Protocol: bogus.v1"))
    assert answer == F.refusal(["bogus.v1"])
    assert front.refused == 1 and front.connections == 0
    assert front.test_upstream.requests == []
    assert _wait(lambda: not front._writers)


def test_the_sdks_refusal_reaches_the_client_as_it_is_and_the_front_serves_the_next(front):
    """When the server behind refuses the handshake (here one that speaks another
    subprotocol: websockets' HTTP 400), the client gets that answer unchanged and its
    body, and both connections close; a garbage head (no HTTP) only closes its own
    connection: the next client connects. Bugs: a non-101 rewritten or cut at its head, a
    failed connection that stops the front."""
    other = Upstream(subprotocols=("other.v1",))
    refusing = F.SubprotocolFront("127.0.0.1", 0, other.port)
    try:
        with pytest.raises(InvalidStatus) as refused:
            connect(f"ws://127.0.0.1:{refusing.port}/", subprotocols=[LICHTBLICK],
                    open_timeout=30)
        assert refused.value.response.status_code == 400
        assert b"subprotocol" in bytes(refused.value.response.body).lower()
        assert refusing.connections == 1
        assert _answer(refusing.port, b"\x00\x01 not http \xff\r\n\r\n") == b""
        assert _wait(lambda: not refusing._writers)
    finally:
        refusing.stop()
        other.close()
    with connect(f"ws://127.0.0.1:{front.port}/", subprotocols=["foxglove.sdk.v1"],
                 open_timeout=30) as client:
        client.send("after")
        assert client.recv(timeout=30) == "after"


def test_no_server_behind_closes_the_client_and_stop_frees_the_port_and_its_thread():
    """With nothing listening behind the front (a stopped SDK server), a client's handshake
    ends in a closed connection with no answer, not counted, and the front still answers a
    refusal; stop() drops an open client, frees the port (a new connection is refused) and
    ends the front's thread and loop; the front listens on the host given, in the named
    daemon thread "feeder-view-front" (a thread dump names it; a non-daemon thread keeps
    the front end's process alive). Bugs: the connection counted before the SDK answered,
    a front stopped by a failed upstream connection, stop() leaving the port bound or the
    thread running, the thread's name lost."""
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    port = holder.getsockname()[1]
    holder.close()                                     # a port nothing listens on
    front = F.SubprotocolFront("127.0.0.1", 0, port)
    try:
        assert front._thread.name == "feeder-view-front" and front._thread.daemon
        assert front._server.sockets[0].getsockname()[0] == "127.0.0.1"
        assert _answer(front.port, _request(f"Sec-WebSocket-Protocol: {LICHTBLICK}")) == b""
        assert front.connections == 0
        assert _answer(front.port, _request()).startswith(b"HTTP/1.1 400 Bad Request\r\n")
        # the refused connections gone first: the idle one is then the one writer counted
        assert _wait(lambda: len(front._writers) == 0)
        idle = socket.create_connection(("127.0.0.1", front.port), timeout=30.0)
        assert _wait(lambda: len(front._writers) == 1)
    finally:
        front.stop()
    assert idle.recv(1) == b""                         # dropped by the stop
    idle.close()
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", front.port), timeout=5).close()
    assert not front._thread.is_alive() and front._loop.is_closed()


def test_a_port_in_use_is_an_oserror_and_leaves_no_thread_behind():
    """Binding a port in use raises OSError (the live view's one line names it) and ends
    the front's event-loop thread. Bugs: the error swallowed (a front that serves nothing),
    the loop's thread left running for every failed start."""
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    before = {t.ident for t in threading.enumerate()}
    try:
        with pytest.raises(OSError):
            F.SubprotocolFront("127.0.0.1", holder.getsockname()[1], 1)
    finally:
        holder.close()
    assert _wait(lambda: not [t for t in threading.enumerate()
                              if t.name == "feeder-view-front" and t.ident not in before])

