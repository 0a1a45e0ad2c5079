"""Waiting for a condition in plain Python tests (no DDS, no event loop of the test's own)."""

import time


def wait_until(condition, timeout_s: float = 30.0, poll_s: float = 0.02) -> bool:
    """Poll ``condition()`` every ``poll_s`` seconds until it is true (True) or ``timeout_s``
    seconds of wall time have passed (False)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(poll_s)
    return True
