"""``feeder_model_managed_node``: the feeder model behind a managed (lifecycle) rclpy node.

The same parameters, topics and behaviour as ``feeder_model_node`` once active, behind the ROS 2
lifecycle state machine, so that a lifecycle manager (Nav2's ``lifecycle_manager``) can bring a
line up in order. The node is named ``feeder_model_node`` (the params files apply unchanged) and
its lifecycle services are ``NS/feeder_model_node/change_state``, ``get_state``, ...

States and transitions:

- unconfigured: parameters declared (``ros2 param`` works), no model, no topics.
- configure: validates the parameters and builds the model; invalid parameters give
  FAILURE with one ERROR line naming the parameter (the node stays unconfigured).
- inactive: topics exist; drive commands are not predicted, nothing is published but
  ``/diagnostics`` (WARN "inactive"); parameter updates are validated.
- active: as ``feeder_model_node``.
- cleanup: drops the model and every topic; ``shutdown`` from every state.

Guards against rclpy 7.1.6 (Jazzy) traps
    * An invalid transition sent to ``change_state`` by id (``cleanup`` while unconfigured)
      raises inside rclpy and kills the node (ros2/rclpy#1209, fixed on Rolling only):
      ``FeederManagedNode._change_state_guarded`` answers ``success: false`` instead.
    * An exception in a transition callback becomes ERROR without a log line: every callback
      here logs the reason (``_logged``).
    * Only publishers are managed: commands and the republish timer are gated by
      ``FeederInterface.active``; :meth:`on_activate` calls ``super()`` (which enables the
      lifecycle publishers).
"""

from __future__ import annotations

import functools
import sys
from typing import Optional, Sequence

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from feeder_model.core.errors import FeederConfigError, FeederModelError
from feeder_model.core.node_settings import NODE_SETTING_SPECS, NodeSettings
from feeder_model.core.parameters import PARAMETER_SPECS, parameters_from_mapping, unknown_key_error
from feeder_model.files.config_files import DEFAULT_NODE_NAME
from feeder_model.model import FeederModel
from feeder_model.ros import parameters as rp
from feeder_model.ros.interface import FeederInterface
from feeder_model.service import FeederService

SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE
ERROR = TransitionCallbackReturn.ERROR
_SPECS = {spec.name: spec for spec in PARAMETER_SPECS + NODE_SETTING_SPECS}

USAGE = """\
usage: feeder_model_managed_node --ros-args --params-file FILE [-r __ns:=/NAMESPACE] [-p ...]

The feeder_model_node behind the ROS 2 lifecycle state machine (a managed node). It starts
unconfigured; drive it with a lifecycle manager or by hand:

  ros2 lifecycle set /NAMESPACE/feeder_model_node configure   # validate, build the model
  ros2 lifecycle set /NAMESPACE/feeder_model_node activate    # publish, answer commands
  ros2 lifecycle set /NAMESPACE/feeder_model_node deactivate  # stop both
  ros2 lifecycle set /NAMESPACE/feeder_model_node cleanup     # drop the model
  ros2 lifecycle set /NAMESPACE/feeder_model_node shutdown

Parameters and topics: as feeder_model_node (feeder_model_node --help).
"""


def _logged(transition: str):
    """A transition callback that logs why it failed: rclpy turns an exception into ERROR
    without a word, so the reason is logged here (one line, no traceback) and ERROR returned."""
    def decorator(callback):
        @functools.wraps(callback)
        def wrapper(self, state):
            try:
                return callback(self, state)
            except Exception as exc:  # noqa: BLE001 - any failure is reported, then ERROR
                self.get_logger().error(f"{transition} failed: {type(exc).__name__}: {exc}")
                return ERROR
        return wrapper
    return decorator


class FeederManagedNode(LifecycleNode):
    """Lifecycle node that serves the feeder model's predictions once active.

    Parameters
    ----------
    node_name : str
        Default ``feeder_model_node`` (the key in the params files).
    params_files : sequence of str, optional
        The params files the node was started with (see
        :class:`~feeder_model.ros.node.FeederModelNode`); default: ``--params-file`` of ``sys.argv``.
    **kwargs
        Passed to :class:`rclpy.lifecycle.LifecycleNode` (``namespace``, ``context``, ...).

    Notes
    -----
    Invalid parameters do not raise here: :meth:`on_configure` refuses them (FAILURE, one
    ERROR line naming the parameter), so that a lifecycle manager sees the failure.
    """

    def __init__(self, node_name: str = DEFAULT_NODE_NAME,
                 params_files: Optional[Sequence[str]] = None, **kwargs):
        super().__init__(node_name, **kwargs)
        files = rp.params_files_from_args() if params_files is None else params_files
        #: Errors of the params file found at start-up (unknown key, wrong type), by parameter:
        #: reported by configure; setting the parameter (``ros2 param set``) clears its error.
        self._override_errors = self._check_overrides(files)
        rp.declare_feeder_parameters(self)
        # Integers for doubles in every state (the interface adds its callbacks at configure).
        self.add_pre_set_parameters_callback(rp.coerce_parameters)
        self.add_post_set_parameters_callback(self._clear_override_errors)
        self._service: Optional[FeederService] = None
        self._interface: Optional[FeederInterface] = None
        # rclpy #1209: rclpy's handler raises for a transition not available from the current
        # state, which kills the node; the guard answers success=false and calls it otherwise.
        self._rclpy_change_state = self._service_change_state.callback
        self._service_change_state.callback = self._change_state_guarded
        self.get_logger().info("unconfigured; waiting for the configure transition")

    # -------------------------------------------------------------- start-up checks
    def _check_overrides(self, files) -> dict:
        """rp.check_overrides, with errors kept for configure instead of raised; a wrong-typed
        override is dropped so that every parameter can still be declared."""
        errors = {}
        overrides = self._parameter_overrides
        try:
            rp.check_params_files(files)
        except FeederConfigError as exc:
            errors["--params-file"] = exc   # no parameter update fixes the file
        try:
            rp.check_overrides(self, overrides, files)
        except FeederConfigError:
            shared = rp.wildcard_only_keys(files, self.get_fully_qualified_name())
            for name in overrides:
                if name not in rp.KINDS and not rp.is_ros_own_parameter(name) \
                        and name not in shared:
                    errors[name] = unknown_key_error(name, rp.KINDS)
            for name in list(overrides):
                if name in rp.KINDS:
                    overrides[name] = rp.coerce_parameter(overrides[name], rp.KINDS[name])
        # A value rclpy would refuse at declaration (wrong type, outside the descriptor's
        # range) is checked as rclpy checks it, then dropped: the parameter is still declared.
        for name in list(overrides):
            if name not in _SPECS:
                continue
            result = self._apply_descriptor(overrides[name], rp.descriptor_for(_SPECS[name]),
                                            check_read_only=False)
            if not result.successful:
                value = overrides[name].value
                source = rp.override_source(name, value, files,
                                            self.get_fully_qualified_name())
                errors[name] = FeederConfigError(
                    f"{name}: {result.reason} ({source} value {value!r})")
                del overrides[name]
        return errors

    def _clear_override_errors(self, parameters) -> None:
        for parameter in parameters:
            self._override_errors.pop(parameter.name, None)

    def _parameter_error(self) -> Optional[FeederModelError]:
        if self._override_errors:
            return next(iter(self._override_errors.values()))
        return rp.missing_parameters_error(self)

    # -------------------------------------------------------------- rclpy #1209 guard
    def _change_state_guarded(self, request, response):
        """``change_state`` handler: a transition that is not available from the current state
        (by id or by label) is answered ``success: false`` with a warning, instead of raising
        inside rclpy 7.1.6 (ros2/rclpy#1209); any other request goes to rclpy's handler."""
        available = self._state_machine.available_transitions
        transition = request.transition
        if transition.label:
            known = any(t[1] == transition.label for t in available)
        else:
            known = any(t[0] == transition.id for t in available)
        if not known:
            state = self._state_machine.current_state[1]
            asked = transition.label or f"id {transition.id}"
            self.get_logger().warn(
                f"refused transition {asked}: not available from state '{state}' (available: "
                + ", ".join(t[1] for t in available) + ")")
            response.success = False
            return response
        return self._rclpy_change_state(request, response)

    def destroy_publisher(self, publisher) -> bool:
        """Also forget a lifecycle publisher (rclpy keeps it among the managed entities)."""
        self._managed_entities.discard(publisher)
        return super().destroy_publisher(publisher)

    # -------------------------------------------------------------- transitions
    @_logged("configure")
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        error = self._parameter_error()
        service = None
        if error is None:
            try:
                service = FeederService(
                    FeederModel(parameters_from_mapping(rp.feeder_mapping(self))),
                    NodeSettings.from_mapping(rp.settings_mapping(self)))
            except FeederModelError as exc:
                error = exc
        if error is not None:
            message = str(error).strip().replace("\n", " ")
            self.get_logger().error(f"configure failed: invalid parameters: {message}")
            return FAILURE
        self._service = service
        # coerce=False: the node's own coercion (every state) is the only one; a second
        # pre-set callback would double every update (rclpy concatenates their lists).
        self._interface = FeederInterface(self, service,
                                          create_publisher=self.create_lifecycle_publisher,
                                          coerce=False)
        self._interface.active = False
        self.get_logger().info(
            f"configured: {service.model.params.architecture} feeder, natural frequencies "
            + ", ".join(f"{f:.2f}" for f in service.model.natural_frequencies) + " Hz")
        return SUCCESS

    @_logged("activate")
    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = super().on_activate(state)  # enables the lifecycle publishers
        if result != SUCCESS:
            return result
        self._interface.active = True
        self._interface.publish_natural_frequencies()
        self._interface.publish_diagnostics()
        self.get_logger().info("active; waiting for drive/frequency")
        return SUCCESS

    @_logged("deactivate")
    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._interface.active = False
        result = super().on_deactivate(state)
        self._interface.publish_diagnostics()  # not managed: says "inactive"
        self.get_logger().info("inactive: drive commands are not predicted")
        return result

    @_logged("cleanup")
    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._drop()
        self.get_logger().info("cleaned up: model dropped")
        return SUCCESS

    @_logged("shutdown")
    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._drop()
        self.get_logger().info(f"shut down from {state.label}")
        return SUCCESS

    @_logged("error processing")
    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._drop()
        self.get_logger().error(f"error while leaving {state.label}: model dropped, "
                                "back to unconfigured")
        return SUCCESS

    def _drop(self) -> None:
        if self._interface is not None:
            self._interface.active = False
            self._interface.destroy()
        self._interface = None
        self._service = None

    # -------------------------------------------------------------- read access (tests, tools)
    @property
    def state(self) -> str:
        """The lifecycle state's label (``unconfigured``, ``inactive``, ``active``, ...)."""
        return self._state_machine.current_state[1]

    @property
    def service(self) -> Optional[FeederService]:
        """The service behind the node (None unless configured)."""
        return self._service

    @property
    def interface(self) -> Optional[FeederInterface]:
        """The ROS interface of the service (None unless configured)."""
        return self._interface

    @property
    def model(self) -> Optional[FeederModel]:
        return None if self._service is None else self._service.model

    def diagnostic_status(self):
        """The node's status as a ``diagnostic_msgs/DiagnosticStatus`` (None unless
        configured)."""
        return None if self._interface is None else self._interface.diagnostic_status()


def main(args=None) -> int:
    """Entry point of ``feeder_model_managed_node``: exit status as ``feeder_model_node``."""
    from feeder_model.ros.node import run_node, wants_help
    if wants_help(sys.argv if args is None else args):
        print(USAGE, end="")
        return 0
    return run_node(FeederManagedNode, DEFAULT_NODE_NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
