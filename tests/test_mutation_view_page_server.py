"""The line status page's HTTP server (feeder_model.view.page_server), mutation round five
(issue 25, helper m5d): what each answer carries, read with ``http.client`` against HTTP's
own rules (RFC 9110: HEAD's headers are GET's without the body; a query or fragment is no
part of the path), the defaults the command documents, and the server's life (started once,
stopped twice, as a context manager). Each test starts its own server on a free port."""

import http.client
import json
import logging
import socket
from pathlib import Path

import pytest

from feeder_model.view.page_server import PageServer, page_files

CSP = ("default-src 'self'; connect-src 'self' ws: wss:; style-src 'self' 'unsafe-inline'; "
       "img-src 'self' data:")


def _request(port, method, path):
    """(status, {header lower: value}, body) of one request."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        connection.request(method, path)
        answer = connection.getresponse()
        return answer.status, {k.lower(): v for k, v in answer.getheaders()}, answer.read()
    finally:
        connection.close()


def test_a_page_server_has_the_commands_defaults_and_its_config_says_what_it_was_given():
    """Defaults (``feeder-model view --page-port``): loopback, port 8080, the live server at
    ws://127.0.0.1:8765, commands off; /config.json is exactly ws_url and allow_commands
    (a bool even when given 1). Bugs: a default changed (a page open to the plant network,
    a page that looks for the live server elsewhere), allow_commands kept as given."""
    server = PageServer()
    assert (server.host, server.port, server.ws_url) == ("127.0.0.1", 8080, "ws://127.0.0.1:8765")
    assert server.config() == {"ws_url": "ws://127.0.0.1:8765", "allow_commands": False}
    given = PageServer("::1", "9000", "ws://plant:1", allow_commands=1)
    assert given.port == 9000 and given.config() == {"ws_url": "ws://plant:1",
                                                     "allow_commands": True}
    assert given.url == "http://[::1]:9000/" and server.url == "http://127.0.0.1:8080/"


def test_every_answer_carries_its_type_length_cache_rule_and_the_security_headers():
    """GET of a page file and of /config.json: 200, the file's content type, a
    Content-Length equal to the body's bytes, Cache-Control no-cache for the page (it may
    be kept, but revalidated) and no-store for the config (always fresh), and the three
    security headers with their exact values (the page's Content-Security-Policy allows its
    own origin and the live server's ws: and wss:); the config as application/json. A query
    and a fragment are no part of the path. Bugs: a header lost or misspelt, the cache
    rules swapped, the query kept (a cache-busting ?v=2 gives 404)."""
    with PageServer(port=0, ws_url="ws://127.0.0.1:1", allow_commands=True) as server:
        files = page_files()
        for path, expected, kind in (("/style.css?v=2", "/style.css", "text/css"),
                                     ("/app.js#top", "/app.js", None),
                                     ("/?x=1#y", "/index.html", "text/html; charset=utf-8")):
            status, headers, body = _request(server.port, "GET", path)
            assert status == 200 and body == files[expected][0]
            assert headers["content-type"] == files[expected][1]
            assert kind is None or headers["content-type"].startswith(kind)
            assert headers["content-length"] == str(len(body))
            assert headers["cache-control"] == "no-cache"
            assert headers["content-security-policy"] == CSP
            assert headers["x-content-type-options"] == "nosniff"
            assert headers["referrer-policy"] == "no-referrer"
        status, headers, body = _request(server.port, "GET", "/config.json?t=5")
        assert status == 200 and headers["content-type"] == "application/json"
        assert headers["cache-control"] == "no-store"
        assert json.loads(body) == {"ws_url": "ws://127.0.0.1:1", "allow_commands": True}
        assert headers["server"].startswith("feeder_model-view")


def test_head_gives_gets_headers_without_the_body_and_a_missing_file_is_a_404_saying_so():
    """RFC 9110 9.3.2: HEAD answers as GET would, with no content (Content-Length still
    the file's). A file the page does not have: 404 with the page server's reason. Bugs:
    HEAD sending the body (a client reads it as the next answer), HEAD not answered, the
    404's reason lost."""
    with PageServer(port=0) as server:
        connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
        try:
            connection.request("HEAD", "/app.js")
            answer = connection.getresponse()
            assert answer.status == 200 and answer.read() == b""
            assert answer.getheader("Content-Length") == str(len(page_files()["/app.js"][0]))
            connection.request("GET", "/config.json")          # the same connection still
            assert json.loads(connection.getresponse().read())["allow_commands"] is False
        finally:
            connection.close()
        status, _, body = _request(server.port, "GET", "/nothing.js")
        assert status == 404 and b"not part of the line status page" in body


def test_the_page_files_are_typed_and_index_is_the_root():
    """page_files(): every text file and script declares UTF-8 (the page's labels hold
    non-ASCII units, m/s²) and nothing else does (an SVG icon), a file of no known type is
    application/octet-stream (never guessed as text), every file of the page's folder and
    of its vendor folder (under /vendor/) is served, and / is index.html.
    Bugs: the charset left out or added to a binary type, the vendor prefix wrong, / not
    served."""
    files = page_files()
    assert files["/"] == files["/index.html"]
    assert files["/style.css"][1] == "text/css; charset=utf-8"
    assert files["/index.html"][1] == "text/html; charset=utf-8"
    assert files["/app.js"][1].endswith("javascript; charset=utf-8")
    assert files["/vendor/uPlot.iife.min.js"][1].endswith("javascript; charset=utf-8")
    assert files["/vendor/uPlot.LICENSE"][1] == "application/octet-stream"
    assert files["/favicon.svg"][1] == "image/svg+xml"          # no charset on an image
    page = Path(__file__).resolve().parents[1] / "feeder_model" / "view" / "page"
    assert set(files) == {"/"} | {"/" + p.relative_to(page).as_posix()
                                  for p in page.rglob("*") if p.is_file()}


def test_the_server_starts_once_stops_twice_and_frees_its_port_and_thread():
    """start() twice is refused (a second socket would leak), stop() before start and twice
    is harmless, a stopped server's port refuses connections and its thread ends; the
    context manager starts and stops it. Bugs: a second start allowed, stop() raising on a
    second call, the thread or socket left."""
    idle = PageServer(port=0)
    idle.stop()                                       # never started: nothing to do
    server = PageServer(port=0)
    url = server.start()
    try:
        assert url == f"http://127.0.0.1:{server.port}/" and server.port != 0
        with pytest.raises(RuntimeError, match="page server: already started"):
            server.start()
        thread = server._thread
        assert thread.daemon and thread.name == "feeder-view-page"
    finally:
        server.stop()
    server.stop()
    assert not thread.is_alive()
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", server.port), timeout=5).close()
    with PageServer(port=0) as managed:
        assert _request(managed.port, "GET", "/")[0] == 200
    assert managed._server is None


def test_a_bind_failure_names_host_port_and_reason_with_its_errno():
    """The OSError of a port in use keeps the errno (the CLI turns it into its words) and
    names host, port and the OS's reason. Bugs: the errno dropped, the reason missing."""
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    port = holder.getsockname()[1]
    try:
        with pytest.raises(OSError) as err:
            PageServer("127.0.0.1", port).start()
    finally:
        holder.close()
    import errno
    import os
    assert err.value.errno == errno.EADDRINUSE
    assert str(err.value).endswith(f"page server: cannot listen on 127.0.0.1:{port}: "
                                   f"{os.strerror(errno.EADDRINUSE)}")


def test_requests_are_logged_at_debug_with_the_client_and_a_client_error_is_not_raised(caplog):
    """Each request is logged at DEBUG (not on the console at the default level) with the
    client's address and the request line; a client that hangs up mid-answer is logged at
    DEBUG too, and the server answers the next. Bugs: the log at another level, the
    client's address or the request lost."""
    with caplog.at_level(logging.DEBUG, logger="feeder_model.view.page_server"):
        with PageServer(port=0) as server:
            assert _request(server.port, "GET", "/app.js?z")[0] == 200
            rude = socket.create_connection(("127.0.0.1", server.port), timeout=5)
            rude.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER,
                            b"\x01\x00\x00\x00\x00\x00\x00\x00")     # a reset
            rude.sendall(b"GET /vendor/uPlot.iife.min.js HTTP/1.0\r\n\r\n")
            rude.close()
            assert _request(server.port, "GET", "/")[0] == 200
    lines = [r for r in caplog.records if r.name == "feeder_model.view.page_server"]
    assert lines and all(r.levelno == logging.DEBUG for r in lines)
    messages = [r.getMessage() for r in lines]
    assert any(m.startswith("page 127.0.0.1: ") and '"GET /app.js?z HTTP/1.1" 200' in m
               for m in messages), messages


def test_a_client_error_is_logged_at_debug_with_the_client_and_its_traceback(caplog):
    """socketserver calls handle_error inside the failing request's ``except``: the page
    server logs it at DEBUG (a tablet that went away is routine) as 'page client ADDRESS:
    connection error', with the exception's traceback (anything else than a hang-up must
    stay diagnosable). Bugs: the words changed, the traceback dropped."""
    with PageServer(port=0) as server:
        with caplog.at_level(logging.DEBUG, logger="feeder_model.view.page_server"):
            try:
                raise ConnectionResetError("peer went away")
            except ConnectionResetError:
                server._server.handle_error(None, ("192.0.2.7", 5000))
    (record,) = [r for r in caplog.records if "connection error" in r.getMessage()]
    assert record.getMessage() == "page client ('192.0.2.7', 5000): connection error"
    assert record.levelno == logging.DEBUG
    assert record.exc_info and record.exc_info[0] is ConnectionResetError


def test_the_page_is_served_from_the_servers_own_thread_and_a_stop_returns():
    """start() hands the socket to a thread that serves it (socketserver's serve_forever):
    a request is answered, and stop() returns (shutdown() waits for that loop to end, so a
    thread that serves nothing makes every stop hang). Bounded here so that such a bug fails
    the test instead of hanging the suite. Bugs: the thread started without its target."""
    import threading
    server = PageServer(port=0)
    server.start()
    answered = []
    client = threading.Thread(target=lambda: answered.append(
        _request(server.port, "GET", "/config.json")[0]), daemon=True)
    client.start()
    client.join(60.0)
    stopper = threading.Thread(target=server.stop, daemon=True)
    stopper.start()
    stopper.join(60.0)
    assert answered == [200]
    assert not stopper.is_alive(), "stop() did not return"
