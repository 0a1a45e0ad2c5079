"""feeder_model_node under other rclpy executors than its own: the node in one context spun
by a MultiThreadedExecutor on a thread, a commanding client in a second context (its own DDS
participant, on the same domain), drive commands at ~170 Hz as a controller sends them.
"""

import threading
import time

import pytest

from ros_support import Recorder, next_domain_id  # noqa: I100  (skips the module without rclpy)

import rclpy  # noqa: E402
from geometry_msgs.msg import AccelStamped, TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from feeder_model.files.config_files import resolve_config  # noqa: E402
from feeder_model.ros.interface import LATCHED_QOS  # noqa: E402
from feeder_model.ros.node import FeederModelNode  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

NS = "/line1/feeder_a"
pytestmark = pytest.mark.ros
RATE_HZ = 170.0        # commands a second
COMMANDS = 680         # 4 s of them


class SpunNode:
    """A FeederModelNode in its own context, spun by ``executor_type`` on a thread; records
    the exception that ends the spin, if any (``done`` is set when it ends)."""

    def __init__(self, domain_id, executor_type, **executor_args):
        path = str(resolve_config("bfv"))
        self.context = Context()
        rclpy.init(args=["node", "--ros-args", "--params-file", path, "-r", f"__ns:={NS}"],
                   context=self.context, domain_id=domain_id)
        self.node = FeederModelNode(context=self.context, params_files=[path])
        self.executor = executor_type(context=self.context, **executor_args)
        self.executor.add_node(self.node)
        self.error = None
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except Exception as exc:  # noqa: BLE001 - what the test reports
            if self.context.ok():
                self.error = exc
        finally:
            self.done.set()

    def close(self):
        rclpy.try_shutdown(context=self.context)
        assert self.done.wait(10.0), "the executor did not stop at shutdown"
        self.thread.join(5.0)
        self.executor.shutdown()
        self.node.destroy_node()


def test_the_node_survives_a_multithreaded_executor_at_170_commands_a_second():
    """Issue 25, item 12: 680 frequency commands at 170 Hz (4 s; each a new prediction, a new
    conveying to solve, and in or out of mode 3's warning band: a status change) from a
    client over DDS to the node on a 4-thread MultiThreadedExecutor: the executor still spins
    at the end; the newest command is answered and every command the node took got its
    prediction (one per command, reliable, depth 1000; on a loaded two-core machine the node
    lagged and its depth-100 command reader dropped the oldest: 450-680 of 680 taken); the
    conveying of the last command comes out (its deferred timer still works); a command after
    the burst is answered. Bug: the one-shot conveying timer cancelled by another
    callback (the diagnostics', which publish a pending conveying first) after the executor
    had taken the timer as ready: rcl raises "timer is canceled" in the executor's worker,
    rclpy leaves the node's callback group taken, and the node is dead within seconds (seen at
    170 Hz: 93-314 predictions of 510, then none)."""
    domain = next_domain_id()
    spun = SpunNode(domain, MultiThreadedExecutor, num_threads=4)
    client_context = Context()
    rclpy.init(args=["client"], context=client_context, domain_id=domain)
    executor = SingleThreadedExecutor(context=client_context)
    client = rclpy.create_node("executor_test_client", context=client_context)
    executor.add_node(client)
    try:
        bowl = Recorder(client, AccelStamped, f"{NS}/prediction/bowl_acceleration", 1000)
        conveying = Recorder(client, TwistStamped, f"{NS}/prediction/conveying", 1000)
        modes = Recorder(client, Float64MultiArray, f"{NS}/prediction/natural_frequencies",
                         LATCHED_QOS)
        pub = client.create_publisher(Float64, f"{NS}/drive/frequency", 1000)

        def spin_until(predicate, timeout):
            end = time.monotonic() + timeout
            while time.monotonic() < end and not predicate() and not spun.done.is_set():
                executor.spin_once(timeout_sec=0.005)
            return predicate()
        assert spin_until(lambda: len(modes) >= 1 and pub.get_subscription_count() == 1
                          and bowl.subscription.get_publisher_count() == 1, 20.0)
        start = time.monotonic()
        # in and out of the 2 % resonance warning band of mode 3 at every command (as a
        # controller's search crosses it): each command changes the status level, and the
        # node publishes its diagnostics at once, from the command's callback
        f3 = spun.node.model.natural_frequencies[2]
        frequencies = [f3 * (0.995 if (k // 2) % 2 == 0 else 0.95) - 1e-4 * k
                       for k in range(COMMANDS)]
        for k, frequency in enumerate(frequencies):
            while time.monotonic() < start + k / RATE_HZ:
                executor.spin_once(timeout_sec=max(0.0, start + k / RATE_HZ - time.monotonic()))
            if spun.done.is_set():
                break
            pub.publish(Float64(data=frequency))
        sent_s = time.monotonic() - start
        assert sent_s < COMMANDS / RATE_HZ * 1.5    # the commands really went out at ~170 Hz
        service = spun.node.service
        # the newest command is never lost (the node's KEEP_LAST reader keeps the newest
        # 100 when it lags behind a loaded machine), and every command it took is answered
        assert spin_until(lambda: service.frequency_hz == frequencies[-1]
                          and len(bowl) == service.accepted, 30.0), (
            len(bowl), service.accepted, service.frequency_hz, spun.error)
        assert spun.error is None and not spun.done.is_set(), spun.error
        assert service.rejected == 0
        # the last command's conveying: stamped at or after its prediction
        last_stamp = bowl.messages[-1].header.stamp
        assert spin_until(lambda: conveying.messages and _ns(conveying.last.header.stamp)
                          >= _ns(last_stamp), 10.0)
        # and the node still answers a command sent after the burst
        answered = len(bowl)
        pub.publish(Float64(data=50.0))
        assert spin_until(lambda: len(bowl) == answered + 1 and service.frequency_hz == 50.0,
                          10.0)
        assert spun.error is None and not spun.done.is_set(), spun.error
    finally:
        executor.remove_node(client)
        client.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=client_context)
        spun.close()


def _ns(stamp):
    return stamp.sec * 10 ** 9 + stamp.nanosec


def test_a_timer_taken_as_ready_can_still_be_called_after_any_other_callback():
    """Issue 25, item 12, the mechanism without a race: a command arms the conveying timer; once
    it is ready (an executor's wait set would yield it), the diagnostics callback runs first
    (another worker, or the same executor's next entity); then the executor calls the timer
    it took, as rclpy's ``_take_timer`` does (``call_timer``), and runs its callback. Bug: the
    diagnostics cancelling the conveying timer: rcl's "timer is canceled" from call_timer
    (the MultiThreadedExecutor's worker dies holding the node's callback group)."""
    from ros_support import RosHarness
    path = str(resolve_config("bfv"))
    harness = RosHarness(["--ros-args", "--params-file", path, "-r", f"__ns:={NS}"])
    try:
        node = harness.add(FeederModelNode(context=harness.context, params_files=[path]))
        interface = node.interface
        timer = interface._conveying_timer
        interface.on_frequency(Float64(data=49.0))   # the first: a status change, published
        interface.on_frequency(Float64(data=49.1))   # no status change: the timer armed
        assert not timer.is_canceled()
        deadline = time.monotonic() + 5.0
        while not timer.is_ready() and time.monotonic() < deadline:
            time.sleep(0.001)
        assert timer.is_ready()
        interface.publish_diagnostics()       # another callback first: conveying published
        with timer.handle:
            timer.handle.call_timer()         # the executor calls the timer it took
        timer.callback()
        assert timer.is_canceled()            # one-shot: disarmed by its own callback
    finally:
        harness.close()
