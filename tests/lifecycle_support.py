"""Helpers for the managed-node and line tests: a console script as a process, and a client of a
lifecycle node's services (ChangeState, GetState, GetAvailableTransitions) and its
``transition_event`` topic, over DDS on loopback."""

from __future__ import annotations

import time

from ros_support import Recorder, ScriptProcess, script  # noqa: I100,F401  (skips without rclpy)

from lifecycle_msgs.msg import Transition, TransitionEvent  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402

class LifecycleClient:
    """The lifecycle services of node ``fqn`` (e.g. ``/line1/feeder_a/feeder_model_node``),
    called as ``ros2 lifecycle`` does, and every message of its ``transition_event`` topic."""

    def __init__(self, ros, node, fqn):
        self.ros, self.node, self.fqn = ros, node, fqn
        self.change = node.create_client(ChangeState, f"{fqn}/change_state")
        self.get = node.create_client(GetState, f"{fqn}/get_state")
        self.transitions = node.create_client(GetAvailableTransitions,
                                              f"{fqn}/get_available_transitions")
        self.set_params = node.create_client(SetParameters, f"{fqn}/set_parameters")
        self.get_params = node.create_client(GetParameters, f"{fqn}/get_parameters")
        self.events = Recorder(node, TransitionEvent, f"{fqn}/transition_event", 100)

    def wait(self, timeout=60.0):
        """Wait until the node's services are ready and it answers: a client sees a service
        ready once it discovered the server's request reader, but the server may not have
        discovered the client's reply reader yet, and a reply sent before it has is lost (a
        change_state that never answers under load). So the idempotent get_state is asked
        until an answer comes (each try 2 s): then the node has discovered this client's
        participant, whose endpoints are all announced together."""
        end = time.monotonic() + timeout
        for client in (self.change, self.get, self.transitions, self.set_params):
            assert self.ros.spin_until(client.service_is_ready, max(0.1, end - time.monotonic())), \
                f"{client.srv_name} not available"
        while True:
            future = self.get.call_async(GetState.Request())
            if self.ros.spin_until(future.done, min(2.0, max(0.1, end - time.monotonic()))):
                return
            assert time.monotonic() < end, f"no answer from {self.get.srv_name}"

    def _call(self, client, request, timeout=20.0):
        future = client.call_async(request)
        assert self.ros.spin_until(future.done, timeout), f"no answer from {client.srv_name}"
        return future.result()

    def set(self, transition, label=""):
        """ChangeState by id (``Transition.TRANSITION_CONFIGURE``) or by label; success."""
        request = ChangeState.Request()
        request.transition.id = transition if isinstance(transition, int) else 0
        request.transition.label = label or (transition if isinstance(transition, str) else "")
        return self._call(self.change, request).success

    def state(self):
        return self._call(self.get, GetState.Request()).current_state.label

    def available(self):
        return sorted(t.transition.label for t in self._call(
            self.transitions, GetAvailableTransitions.Request()).available_transitions)

    def set_parameters(self, *parameters):
        request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in parameters])
        return self._call(self.set_params, request).results

    def get_parameter(self, name):
        return self._call(self.get_params, GetParameters.Request(names=[name])).values[0]

    def event_pairs(self):
        return [(e.start_state.label, e.goal_state.label) for e in self.events.messages]


__all__ = ["LifecycleClient", "ScriptProcess", "Transition", "script"]
