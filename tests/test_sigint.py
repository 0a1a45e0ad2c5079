"""Ctrl-C in the node executables (``feeder_model.ros.sigint`` and ``spin``): a SIGINT is
recorded, never raised inside rclpy's executor, and every node added to the executor is
removed again. A KeyboardInterrupt raised inside the EventsExecutor's entity update left a
DDS callback it no longer tracked, and its destructor aborted the process (exit -6, "Destroying
callback manager with callbacks remaining"; three times in loaded series runs). No DDS here:
the signal goes to this process, the executor is a stand-in."""

import os
import signal
import threading

import pytest

pytest.importorskip("rclpy", reason="rclpy not installed (pip install -e .[ros])")

from feeder_model.ros.node import spin  # noqa: E402
from feeder_model.ros.sigint import deferred_sigint  # noqa: E402
from wait_support import wait_until  # noqa: E402,I100


def test_a_sigint_in_the_block_is_recorded_not_raised():
    """Bug: the handler raises KeyboardInterrupt (the default behaviour the block exists to
    replace), or it does not record the signal (Ctrl-C ignored: the node never stops)."""
    with deferred_sigint() as interrupted:
        assert not interrupted
        os.kill(os.getpid(), signal.SIGINT)
        assert wait_until(lambda: bool(interrupted), 5.0, 0.001), "the SIGINT was not recorded"


def test_the_previous_handler_is_back_after_the_block():
    """Bug: the recording handler left installed (Ctrl-C ignored for good in a program that
    called run_node and goes on), or not installed at all inside the block."""
    previous = signal.getsignal(signal.SIGINT)
    with deferred_sigint():
        assert signal.getsignal(signal.SIGINT) is not previous
    assert signal.getsignal(signal.SIGINT) is previous


def test_a_block_within_a_block_shares_the_outer_record():
    """The console script's block (entered before the imports) and run_node's. Bug: the inner
    block makes a record of its own, so a Ctrl-C that came while the executable imported
    (recorded in the outer one) is not seen by run_node: the node starts and runs on; or the
    inner block restores a handler on leaving and the outer's Ctrl-C raises again."""
    with deferred_sigint() as outer:
        os.kill(os.getpid(), signal.SIGINT)
        assert wait_until(lambda: bool(outer), 5.0, 0.001)
        with deferred_sigint() as inner:
            assert inner is outer and bool(inner)
        handler = signal.getsignal(signal.SIGINT)
        assert getattr(handler, "__self__", None) is outer


def test_outside_the_main_thread_the_handler_is_left_alone():
    """Python allows signal handlers only in the main thread. Bug: signal.signal called from
    a worker thread (ValueError: the node cannot start when run from a thread)."""
    previous = signal.getsignal(signal.SIGINT)
    seen = {}

    def worker():
        try:
            with deferred_sigint() as interrupted:
                seen["inside"] = signal.getsignal(signal.SIGINT)
                seen["interrupted"] = bool(interrupted)
        except Exception as exc:  # noqa: BLE001 - the bug under test
            seen["error"] = exc

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert "error" not in seen, seen.get("error")
    assert seen == {"inside": previous, "interrupted": False}


class _Context:
    def __init__(self):
        self.up = True

    def ok(self):
        return self.up


class _Node:
    """What spin sets on a node: the two flags."""


class _Executor:
    """Records add_node / remove_node / spin_once; ``refuse_at`` raises KeyboardInterrupt
    inside that add_node call (index), as a Ctrl-C landing in rclpy's add_node would."""

    def __init__(self, refuse_at=None):
        self.context = _Context()
        self.added, self.removed, self.spins = [], [], 0
        self.refuse_at = refuse_at

    def add_node(self, node):
        if len(self.added) == self.refuse_at:
            raise KeyboardInterrupt
        self.added.append(node)

    def remove_node(self, node):
        self.removed.append(node)

    def spin_once(self, timeout_sec=None):
        self.spins += 1


def test_spin_ends_when_stop_turns_true_and_removes_every_node():
    """Bug: ``stop`` not polled (a recorded Ctrl-C never ends the spin: the executable runs on
    with the context up), or a node left in the executor at the end (the abort at teardown)."""
    nodes = [_Node(), _Node()]
    executor = _Executor()
    spin(nodes, executor, stop=lambda: executor.spins >= 3)
    assert executor.spins == 3
    assert executor.removed == nodes
    assert executor.context.ok()
    assert [node.spun_by_main for node in nodes] == [False, False]


def test_a_ctrl_c_while_the_nodes_are_added_removes_those_added():
    """The third node's add_node is interrupted. Bug: the adding outside the try (the first
    two stay in the executor, whose destructor then aborts), or only nodes added in full
    removed (a node interrupted inside add_node may be half-added in rclpy)."""
    nodes = [_Node(), _Node(), _Node(), _Node()]
    executor = _Executor(refuse_at=2)
    with pytest.raises(KeyboardInterrupt):
        spin(nodes, executor)
    assert executor.spins == 0
    assert executor.removed == nodes[:3]


def test_the_executables_module_loads_nothing_heavy():
    """The console scripts install the Ctrl-C record before numpy, scipy and rclpy load. Bug:
    ``feeder_model``'s face (or the executables module) imports them eagerly, and a Ctrl-C in
    the first second of a node raises KeyboardInterrupt inside an import again."""
    import subprocess
    import sys
    probe = ("import sys, feeder_model.ros.executables; "
             "print(sorted(m for m in ('numpy', 'scipy', 'rclpy', 'feeder_model.core') "
             "if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                            timeout=60, check=True)
    assert result.stdout.strip() == "[]"


def test_every_node_console_script_runs_its_modules_main(monkeypatch):
    """Bug: a console script of setup.py that names no function of the executables module, or
    one that runs another executable's main (a typo in the module path: feeder_line starting
    the prediction node)."""
    import importlib
    import re
    from pathlib import Path

    from feeder_model.ros import executables
    text = (Path(__file__).resolve().parents[1] / "setup.py").read_text()
    scripts = re.findall(r'"(\w+) = feeder_model\.ros\.executables:(\w+)"', text)
    assert len(scripts) == 8
    expected = {"feeder_model_node": "node", "feeder_model_managed_node": "managed_node",
                "feeder_line": "line", "feeder_sim_node": "sim_node",
                "feeder_controller_node": "controller_node",
                "feeder_accelerometer_node": "accelerometer_node",
                "feeder_assembly_node": "sim_assembly", "feeder_view_node": "view_node"}
    for name, function in scripts:
        assert name == function
        module = importlib.import_module(f"feeder_model.ros.{expected[name]}")
        monkeypatch.setattr(module, "main", lambda module=module: module.__name__)
        assert getattr(executables, function)() == module.__name__
