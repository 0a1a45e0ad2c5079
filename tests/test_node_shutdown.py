"""The nodes' last step, ``feeder_model.ros.interface.shutdown``: a SIGINT that shuts the
context down between rclpy.try_shutdown's check and its call made a node stopped by Ctrl-C
exit 1 with rcl's "rcl_shutdown already called" traceback (test_colcon, once in a full run).
No DDS: rclpy's two calls are replaced, so the race is made to happen every time."""

import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy not installed (pip install -e .[ros])")

from feeder_model.ros import interface  # noqa: E402


class AlreadyShutDown(RuntimeError):
    """What rcl raises when the context was shut down under rclpy's check (RCLError)."""


def _raise_already_shut_down():
    raise AlreadyShutDown("failed to shutdown: rcl_shutdown already called on the given context")


def test_a_context_shut_down_under_the_check_is_a_clean_end(monkeypatch):
    """The signal won the race: try_shutdown raises and the context is no longer ok. Bug: the
    error propagates (the node exits 1 with a traceback after a clean Ctrl-C)."""
    monkeypatch.setattr(interface.rclpy, "try_shutdown", _raise_already_shut_down)
    monkeypatch.setattr(interface.rclpy, "ok", lambda *a, **k: False)
    interface.shutdown()  # no exception


def test_a_shutdown_that_fails_with_the_context_still_up_is_raised(monkeypatch):
    """try_shutdown fails while the context is still ok: a real failure. Bug: every error of
    the shutdown swallowed (a node that cannot shut down reported as clean)."""
    monkeypatch.setattr(interface.rclpy, "try_shutdown", _raise_already_shut_down)
    monkeypatch.setattr(interface.rclpy, "ok", lambda *a, **k: True)
    with pytest.raises(AlreadyShutDown):
        interface.shutdown()
