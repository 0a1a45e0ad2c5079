"""Helpers for the tests that drive the node with real rclpy and DDS on loopback."""

from __future__ import annotations

import itertools
import os
import random
import time

import pytest

if os.environ.get("FEEDER_MODEL_REQUIRE_ROS") == "1":
    import rclpy  # noqa: F401  - the test command installs ROS: missing rclpy is a failure
else:
    pytest.importorskip("rclpy", reason="rclpy not installed (pip install -e .[ros])")

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

# Domain IDs for this test run: random base so that parallel or leftover runs do not meet.
_domain_ids = itertools.count(random.Random(os.getpid()).randrange(20, 80) * 2)


def next_domain_id() -> int:
    """A fresh ROS domain ID (0..232) for one test."""
    return next(_domain_ids) % 200 + 1


class RosHarness:
    """One rclpy context with an executor, for a node under test and its test client."""

    def __init__(self, args=(), domain_id=None):
        self.domain_id = next_domain_id() if domain_id is None else domain_id
        self.context = Context()
        rclpy.init(args=["test", *args], context=self.context, domain_id=self.domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []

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
