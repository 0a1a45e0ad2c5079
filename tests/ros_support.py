"""Helpers for the tests that drive the node with real rclpy and DDS on loopback."""

from __future__ import annotations

import fcntl
import itertools
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import pytest

from feeder_model.files.config_files import resolve_config

if os.environ.get("FEEDER_MODEL_REQUIRE_ROS") == "1":
    import rclpy  # noqa: F401  - the test command installs ROS: missing rclpy is a failure
else:
    pytest.importorskip("rclpy", reason="rclpy not installed (pip install -e .[ros])")

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

# Domain IDs. Only 0-101 and 215-232 are safe on Linux: the ports of domains 102-214 fall in
# the ephemeral range (32768-60999), where an outgoing connection can hold a discovery port
# (docs.ros.org, "The ROS_DOMAIN_ID"). 0 is everyone's default and 42 the demo's: not used.
# The safe IDs are cut into blocks; a test process takes a block no other process holds
# (an flock held for the life of the process), so two test runs on one machine (developers'
# worktrees, a soak beside the suite) never share a domain: a node of the other run publishing
# under the same name would be heard as ours. Within its block a process reuses an ID only
# after the whole block, by which time the earlier test has reaped its processes.
_SAFE_DOMAIN_IDS = [d for d in (*range(1, 102), *range(215, 233)) if d != 42]
_BLOCK = 19
_BLOCKS = [_SAFE_DOMAIN_IDS[i:i + _BLOCK] for i in range(0, len(_SAFE_DOMAIN_IDS), _BLOCK)]
_LOCK_DIR = os.path.join(tempfile.gettempdir(), f"feeder_model-ros-domains-{os.getuid()}")


def _claim_block():
    """The domain IDs of a block this process holds (an flock on its file), and the open file
    (kept: closing it releases the block). Waits up to 10 min for a free block."""
    os.makedirs(_LOCK_DIR, exist_ok=True)
    order = random.Random(os.getpid()).sample(range(len(_BLOCKS)), len(_BLOCKS))
    deadline = time.monotonic() + 600
    while True:
        for index in order:
            handle = open(os.path.join(_LOCK_DIR, f"block-{index}.lock"), "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            return _BLOCKS[index], handle
        if time.monotonic() > deadline:
            raise RuntimeError(f"no free block of ROS domain IDs in {_LOCK_DIR}: "
                               f"{len(_BLOCKS)} test processes hold them all")
        time.sleep(0.5)


_block = None
#: What of this process still holds a domain: open RosHarness contexts and node processes that
#: have not exited (a test that failed before its cleanup, a module fixture still up).
_holders = []


def _domains_of_live_processes() -> set:
    """The ROS domain IDs in the environment of every other live process of this user: the
    nodes a test started (and their children: a line's feeders, a demo's node) carry
    ROS_DOMAIN_ID from the test, and live on when a test or its fixture did not reap them, or
    while they are still shutting down; bookkeeping of what the tests started misses those."""
    held = set()
    me = os.getpid()
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit() or int(entry.name) == me:
            continue
        try:
            with open(f"/proc/{entry.name}/environ", "rb") as handle:
                environ = handle.read()
        except OSError:  # gone meanwhile, or not ours
            continue
        for item in environ.split(b"\0"):
            if item.startswith(b"ROS_DOMAIN_ID="):
                value = item[len(b"ROS_DOMAIN_ID="):]
                if value.isdigit():
                    held.add(int(value))
                break
    return held


def _busy_domains() -> set:
    busy = {holder.domain_id for holder in _holders if holder.holds_domain()}
    if os.path.isdir("/proc"):
        busy |= _domains_of_live_processes()
    return busy


def next_domain_id() -> int:
    """A ROS domain ID for one test: the next of this process's block (see above) that nothing
    still holds: no open context of this process, no live process with it in its environment
    (a node an earlier test started, or its children). A domain still held would put the
    earlier test's nodes on the new test's graph, under the same names (a node answering the
    new test's commands with its own parameters: the flood test saw answers that were not its
    node's); if every ID of the block is held, the next one regardless."""
    global _block
    if _block is None:
        ids, handle = _claim_block()
        _block = (itertools.cycle(ids), handle, len(ids))
    busy = _busy_domains()
    for _ in range(_block[2]):
        candidate = next(_block[0])
        if candidate not in busy:
            return candidate
    return next(_block[0])


class RosHarness:
    """One rclpy context with an executor, for a node under test and its test client."""

    def __init__(self, args=(), domain_id=None):
        self.domain_id = next_domain_id() if domain_id is None else domain_id
        self.context = Context()
        rclpy.init(args=["test", *args], context=self.context, domain_id=self.domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []
        _holders.append(self)

    def holds_domain(self) -> bool:
        return self.context.ok()

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def client(self, name="test_client"):
        return self.add(rclpy.create_node(name, context=self.context))

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate, timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def close(self):
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        if self in _holders:
            _holders.remove(self)


class Recorder:
    """Subscribe to a topic and keep every message."""

    def __init__(self, node, msg_type, topic, qos=10):
        self.messages = []
        self.subscription = node.create_subscription(msg_type, topic, self.messages.append, qos)

    @property
    def last(self):
        return self.messages[-1] if self.messages else None

    def __len__(self):
        return len(self.messages)


def script(name):
    """A console script of this environment (pip install -e .: scripts/setup_venv.sh)."""
    path = shutil.which(name, path=os.path.dirname(sys.executable))
    assert path, f"{name} console script not installed next to this python (setup_venv.sh)"
    return path


def node_command():
    """The ``feeder_model_node`` console script of this environment (pip install)."""
    return [script("feeder_model_node")]


class ScriptProcess:
    """A console script of the package as its own process on ``domain_id`` (DDS on loopback).

    ``merge_stderr``: stderr goes into stdout (one log in order).
    """

    def __init__(self, domain_id, name, args=(), merge_stderr=False):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(
            [script(name), *map(str, args)], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT if merge_stderr else subprocess.PIPE, text=True)
        self.domain_id = domain_id
        _holders[:] = [holder for holder in _holders if holder.holds_domain()]
        _holders.append(self)

    def holds_domain(self) -> bool:
        return self.proc.poll() is None

    def alive(self):
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGINT, timeout=15.0):
        """Send ``sig``; return (exit status, seconds to exit, stdout, stderr)."""
        start = time.monotonic()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        return self.proc.returncode, time.monotonic() - start, out, err or ""

    def wait(self, timeout=60.0):
        out, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out, err or ""


class NodeProcess(ScriptProcess):
    """A feeder_model_node process with its own params file and namespace."""

    def __init__(self, domain_id, config="bfv", namespace="/line1/feeder_a", extra=(),
                 params_file=None):
        path = params_file or resolve_config(config)
        args = ["--ros-args", "--params-file", str(path)]
        if namespace:
            args += ["-r", f"__ns:={namespace}"]
        super().__init__(domain_id, "feeder_model_node", [*args, *extra])
