"""Ctrl-C for the node executables: a SIGINT is recorded, never raised inside rclpy.

Python's default SIGINT handler raises ``KeyboardInterrupt`` at the next bytecode the main
thread runs, wherever that is. Under rclpy 7.1.6's ``EventsExecutor`` that is often Python
code the executor's C++ calls: a node's ``subscriptions`` property while the executor
registers the node's entities, or a message's conversion before a callback. An exception
there leaves a DDS callback registered that the executor no longer tracks, and the
executor's destructor then aborts the process ("Destroying callback manager with callbacks
remaining", exit status -6); one landing in rclpy's own locking can leave the process hung.

:func:`deferred_sigint` replaces the Python-level handler, for the life of a node
executable, with one that only records the signal. It is installed before ``rclpy.init``, so
rclpy's own handler (which shuts the context down, and so ends
:func:`feeder_model.ros.node.spin`) still runs first and then chains to it. The executable
reads the record at its own safe points.
"""
from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator


class SigintRecord:
    """Whether a SIGINT came since :func:`deferred_sigint` was entered."""

    def __init__(self) -> None:
        self._event = threading.Event()

    def note(self, signum=None, frame=None) -> None:
        """The signal handler: record the SIGINT (``signum``, ``frame`` as Python passes)."""
        self._event.set()

    def __bool__(self) -> bool:
        return self._event.is_set()


@contextlib.contextmanager
def deferred_sigint() -> Iterator[SigintRecord]:
    """Within the block SIGINT only sets the yielded record; the previous handler after it.

    A block within a block shares the outer record (a Ctrl-C while an executable was still
    importing stops it once its nodes are built) and leaves the handler to the outer one.

    Outside the main thread (where Python allows no handler) the block runs with the
    handler unchanged, and the record stays false.
    """
    active = getattr(signal.getsignal(signal.SIGINT), "__self__", None)
    if isinstance(active, SigintRecord):  # within an outer block: one record for both
        yield active
        return
    record = SigintRecord()
    if threading.current_thread() is not threading.main_thread():
        yield record
        return
    previous = signal.signal(signal.SIGINT, record.note)
    try:
        yield record
    finally:
        signal.signal(signal.SIGINT, previous)
