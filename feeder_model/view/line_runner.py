"""The live view's line: every feeder stepped on one clock, in real or accelerated time, in a
thread of its own; snapshots out every update period, operator commands in.

The line never waits for the view: snapshots go to a callback that must not block (the
server's publisher takes them from a queue of its own), and operator commands wait in a queue
until the line's next step applies them, each one counted (:attr:`FeederRun.operator_commands`).
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

from feeder_model.core.errors import FeederConfigError
from feeder_model.view.feeder_run import FeederRun
from feeder_model.view.line_file import FeederSpec
from feeder_model.view.operator import CommandResult

LOG = logging.getLogger("feeder_model.view")
#: Default update period of the view (s of line time): 10 Hz per channel.
UPDATE_PERIOD_S = 0.1


@dataclass(frozen=True)
class LineSnapshot:
    """The line at one update: its feeders' snapshots (file order) and when (s, line clock)."""

    stamp_s: float
    wall_s: float
    feeders: tuple


class LineRunner:
    """The feeders of a line at work (see the module).

    Parameters
    ----------
    specs : sequence of FeederSpec
    speed : float
        Line seconds per wall second (1: real time; ``inf``: as fast as it computes).
    update_period_s : float
        Line seconds between snapshots.
    on_snapshot : callable, optional
        ``on_snapshot(LineSnapshot)`` from the line's thread (must not block).
    on_command : callable, optional
        ``on_command(CommandResult)`` for each operator command, from the line's thread.
    """

    def __init__(self, specs: Sequence[FeederSpec], speed: float = 1.0,
                 update_period_s: float = UPDATE_PERIOD_S,
                 on_snapshot: Optional[Callable] = None, on_command: Optional[Callable] = None):
        if not speed > 0.0:
            raise FeederConfigError(f"speed={speed!r}: must be positive (line s per wall s)")
        if not (update_period_s > 0.0 and math.isfinite(update_period_s)):
            raise FeederConfigError(f"update_period_s={update_period_s!r}: must be a "
                                    "positive time (s)")
        self.feeders = [FeederRun(spec, seed=i) for i, spec in enumerate(specs)]
        self.by_namespace = {f.namespace: f for f in self.feeders}
        self.speed = float(speed)
        self.update_period_s = float(update_period_s)
        self.on_snapshot = on_snapshot
        self.on_command = on_command
        self.time_s = 0.0
        self.updates = 0
        self._commands: queue.SimpleQueue = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.latest: Optional[LineSnapshot] = None
        self.error: Optional[BaseException] = None

    @property
    def namespaces(self) -> list:
        """The feeders' namespaces, in file order."""
        return [f.namespace for f in self.feeders]

    # ------------------------------------------------------------------ commands
    def submit(self, namespace: str, command: str, origin: str = "") -> None:
        """Queue an operator command for the feeder ``namespace`` (any thread)."""
        self._commands.put((namespace, command, origin))

    def inject(self, namespace: str, fault: str) -> None:
        """Queue a fault (:data:`~feeder_model.view.feeder_run.FAULTS`) for the feeder
        ``namespace``: applied in the line's thread at its next step (tests, demos)."""
        self._commands.put((namespace, fault, "fault"))

    def _apply_commands(self) -> None:
        while True:
            try:
                namespace, command, origin = self._commands.get_nowait()
            except queue.Empty:
                return
            feeder = self.by_namespace.get(namespace)
            if feeder is None:
                result = CommandResult(namespace, str(command), False,
                                       f"no feeder {namespace!r} in this line")
            elif origin == "fault":
                result = feeder.inject(command)
            else:
                result = feeder.command(command)
            LOG.warning("%s %s on %s%s: %s (%s)",
                        "fault" if origin == "fault" else "operator command", command,
                        namespace, f" from {origin}" if origin and origin != "fault" else "",
                        "accepted" if result.accepted else "refused", result.reason)
            if self.on_command is not None:
                self.on_command(result)

    # ------------------------------------------------------------------ stepping
    def advance_to(self, line_s: float) -> None:
        """Step every feeder up to ``line_s`` (s) and publish the updates due on the way.

        :meth:`LineRunner.stop` ends it at the next measurement step (one period of a
        feeder's line time), however far ``line_s`` is ahead: a line that has fallen behind
        (a loaded machine, a high ``speed``) would otherwise catch up on all of it before it
        stopped. The feeders step in lock step (the one furthest behind first), so that a
        stop leaves every feeder within one period of the line's time, which is then the
        time of the feeder furthest behind.
        """
        self._apply_commands()
        next_update = (self.updates + 1) * self.update_period_s
        while not self._stop.is_set():
            until = min(line_s, next_update)
            if not self._step_all_to(until):
                self.time_s = min((f.time_s for f in self.feeders), default=self.time_s)
                return
            self.time_s = until
            if until < next_update - 1e-9:
                return
            self.updates += 1
            self._publish()
            self._apply_commands()
            next_update = (self.updates + 1) * self.update_period_s

    def _step_all_to(self, until: float) -> bool:
        """Step the feeders, the one furthest behind first, until each is at ``until`` (s);
        False when :meth:`LineRunner.stop` came first (between two steps)."""
        while True:
            behind = [f for f in self.feeders if f.time_s < until - 1e-9]
            if not behind:
                return True
            if self._stop.is_set():
                return False
            min(behind, key=lambda f: f.time_s).step()

    def _publish(self) -> None:
        wall = time.time()
        snapshot = LineSnapshot(self.time_s, wall, tuple(f.snapshot(wall) for f in self.feeders))
        self.latest = snapshot
        if self.on_snapshot is not None:
            self.on_snapshot(snapshot)

    def run(self, duration_s: float = math.inf) -> None:
        """Run (in the calling thread) until :meth:`LineRunner.stop` or ``duration_s`` of wall
        time."""
        start = time.monotonic()
        line0 = self.time_s
        while not self._stop.is_set():
            elapsed = time.monotonic() - start
            if elapsed >= duration_s:
                return
            if math.isinf(self.speed):
                target = self.time_s + self.update_period_s
            else:
                target = line0 + elapsed * self.speed
                behind = target - self.time_s
                if behind < self.update_period_s:    # ahead of time: wait for the next update
                    wait = (self.update_period_s - behind) / self.speed
                    if self._stop.wait(min(wait, duration_s - elapsed)):
                        return
                    continue
            self.advance_to(target)

    def start(self, duration_s: float = math.inf) -> "LineRunner":
        """Run in a daemon thread."""
        def target():
            try:
                self.run(duration_s)
            except BaseException as exc:  # noqa: BLE001 - reported by the front end
                self.error = exc
                LOG.exception("the line stopped")
        self._thread = threading.Thread(target=target, name="feeder-line", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 10.0) -> None:
        """Stop the line's thread (waiting up to ``timeout_s``)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    @property
    def running(self) -> bool:
        """The line's thread runs."""
        return self._thread is not None and self._thread.is_alive()
