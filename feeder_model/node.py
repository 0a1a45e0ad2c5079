"""``feeder_model_node``: the feeder model behind an rclpy (ROS 2 Jazzy) node.

The node only translates between ROS and the core (:mod:`feeder_model.model`): parameters to
:class:`~feeder_model.parameters.FeederParameters`, drive commands to
:meth:`~feeder_model.model.FeederModel.predict`, predictions to messages. All names are relative,
so ``-r __ns:=/line1/feeder_a`` and remapping work.

Subscribes
    ``drive/frequency`` (std_msgs/Float64, Hz), ``drive/amplitude`` (std_msgs/Float64, N, force
    amplitude of one magnet; ``magnet_force`` is used until one arrives).
Publishes
    ``prediction/bowl_acceleration``, ``prediction/base_acceleration`` (geometry_msgs/AccelStamped:
    linear.z vertical, linear.y tangential at the sensor radius, angular.z angular);
    ``prediction/floor_force`` (geometry_msgs/WrenchStamped: force.z vertical, force.y tangential
    summed over the mounts, torque.z about the vertical axis); ``prediction/response``
    (std_msgs/Float64MultiArray: complex zb, theta_b, zp, theta_p as re/im pairs);
    ``prediction/natural_frequencies`` (std_msgs/Float64MultiArray, Hz, transient-local);
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray). Amplitudes are zero-to-peak, SI.
"""

from __future__ import annotations

import array
import functools
import sys
from typing import Optional

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, WrenchStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from .config_files import DEFAULT_NODE_NAME
from .drive import MAX_FREQUENCY_HZ, MIN_FREQUENCY_HZ, check_frequency, check_magnet_force
from .errors import DriveCommandError, FeederConfigError, FeederModelError
from .model import FeederModel
from .monitoring import resonance_margin
from .node_settings import NODE_SETTING_DEFAULTS, NODE_SETTING_SPECS, validate_setting
from .parameters import (PARAMETER_SPECS, SPECS_BY_NAME, ParameterSpec, parameters_from_mapping,
                         unknown_key_error)

#: Drive commands: reliable and KEEP_ALL, so that a burst faster than the node can predict is
#: queued and answered, never dropped silently (every rejected command gets its ERROR
#: diagnostic). An integrator who prefers "latest wins" sets e.g.
#: ``qos_overrides./line1/feeder_a/drive/frequency.subscription.history: keep_last`` and
#: ``....depth: 1`` in the params file (the subscriptions accept QoS overrides).
COMMAND_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL)
#: Predictions: reliable, and deep enough (1 s at 1 kHz) that a reliable subscriber which lags
#: behind a burst still gets every prediction.
PREDICTION_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                            history=HistoryPolicy.KEEP_LAST)
DIAGNOSTICS_QOS = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST)
#: Latched: late subscribers get the current natural frequencies (they must be
#: transient-local too).
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
DIAGNOSTICS_PERIOD_S = 1.0
#: main() wakes at least this often to check for shutdown (s): SIGTERM is served within it.
SPIN_TIMEOUT_S = 0.1
#: Optional feeder parameters are ROS doubles where 0.0 means "not set" (use the default).
UNSET = 0.0
RESPONSE_LAYOUT = (("coordinate: zb [m], theta_b [rad], zp [m], theta_p [rad]", 4, 8),
                   ("part: re, im", 2, 2))

_ROS_TYPE = {"float": Parameter.Type.DOUBLE, "int": Parameter.Type.INTEGER,
             "str": Parameter.Type.STRING, "float_list": Parameter.Type.DOUBLE_ARRAY}


# ------------------------------------------------------------------ parameters <-> core
def descriptor_for(spec: ParameterSpec) -> ParameterDescriptor:
    """A ROS parameter descriptor from a core :class:`ParameterSpec` (units, range)."""
    unit = f" [{spec.unit}]" if spec.unit else ""
    text = f"{spec.description}{unit}"
    if not spec.required:
        text += "; 0 = not set"
    descriptor = ParameterDescriptor(name=spec.name, type=_ROS_TYPE[spec.kind].value,
                                     description=text)
    if spec.choices:
        descriptor.additional_constraints = "one of: " + ", ".join(spec.choices)
    elif spec.kind == "float" and spec.low is not None:
        low = UNSET if not spec.required else spec.low
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(low), to_value=float(spec.high), step=0.0)]
        if spec.low_open or spec.name in ("spring_angle_deg", "spring_twist_deg"):
            descriptor.additional_constraints = (
                "> 0" if spec.low_open else "not within 1 deg of 90 deg")
    elif spec.kind == "int":
        descriptor.integer_range = [
            IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    elif spec.kind == "float_list":
        descriptor.additional_constraints = (
            f"{spec.length} values, each in [{spec.low:g}, {spec.high:g}]")
    return descriptor


def ros_value_to_core(spec: ParameterSpec, value):
    """A ROS parameter value as the core expects it (0.0 -> None for optional parameters)."""
    if spec.kind == "float_list" and value is not None and not isinstance(value, str):
        value = list(value)
    if not spec.required and value == UNSET:
        return None
    return value


def coerce_parameter(parameter: Parameter, kind: str) -> Parameter:
    """An INTEGER (array) given for a DOUBLE (array) parameter, as a DOUBLE (array).

    A YAML ``39`` is an integer; rclpy would refuse it for a double parameter.
    """
    if kind == "float" and parameter.type_ == Parameter.Type.INTEGER:
        return Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
    if kind == "float_list" and parameter.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(parameter.name, Parameter.Type.DOUBLE_ARRAY,
                         [float(v) for v in parameter.value])
    return parameter


_KINDS = {**{s.name: s.kind for s in PARAMETER_SPECS}, **{s.name: s.kind for s in NODE_SETTING_SPECS}}


def _quiet_at_shutdown(callback):
    """Under :func:`spin` (``feeder_model_node``), a callback that a shutdown interrupts ends
    quietly: Ctrl-C's KeyboardInterrupt is re-raised by spin() once the callback has returned,
    and "publisher's context is invalid" from a publish that SIGINT/SIGTERM raced is dropped.

    Without it the EventsExecutor would log either as a FATAL callback error, with a stack,
    before main() saw it (main() treats both as a clean exit, as before). Outside spin() (a
    node in someone else's executor) the callback is called as is.
    """
    @functools.wraps(callback)
    def wrapper(self, *args):
        if not self._spun_by_main:
            return callback(self, *args)
        try:
            return callback(self, *args)
        except KeyboardInterrupt:
            self._interrupt_pending = True
        except Exception:  # noqa: BLE001 - re-raised unless the context is gone
            if self.context.ok():
                raise
        return None
    return wrapper


def _default_value(spec: ParameterSpec):
    if spec.name in NODE_SETTING_DEFAULTS:
        return NODE_SETTING_DEFAULTS[spec.name]
    if not spec.required:
        return UNSET
    return None


class FeederModelNode(Node):
    """rclpy node that serves the feeder model's predictions for drive commands.

    Parameters
    ----------
    node_name : str
        Default ``feeder_model_node`` (the key in the params files).
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``, ...).

    Raises
    ------
    FeederConfigError
        If the parameters (from the params file or overrides) are missing or invalid; the
        message names the parameter.
    """

    def __init__(self, node_name: str = DEFAULT_NODE_NAME, **kwargs):
        self._spun_by_main = False  # see _quiet_at_shutdown
        self._interrupt_pending = False
        super().__init__(node_name, **kwargs)
        self._check_overrides()
        for spec in PARAMETER_SPECS + NODE_SETTING_SPECS:
            default = _default_value(spec)
            if default is None:  # required: must come from the params file
                self.declare_parameter(spec.name, _ROS_TYPE[spec.kind], descriptor_for(spec))
            else:
                self.declare_parameter(spec.name, default, descriptor_for(spec))
        missing = [s.name for s in PARAMETER_SPECS if s.required and self._value(s.name) is None]
        if missing:
            raise FeederConfigError(
                f"{missing[0]}: missing required parameter (and {len(missing) - 1} more): the "
                f"params file has no value for node {self.get_fully_qualified_name()}; key it "
                f"'/**/{self.get_name()}' or by the node's full name")
        self._model: FeederModel = FeederModel(parameters_from_mapping(self._model_mapping()))
        self._settings = {spec.name: validate_setting(spec.name,
                                                      self.get_parameter(spec.name).value)
                          for spec in NODE_SETTING_SPECS}

        self._frequency_hz: Optional[float] = None
        self._commanded_force_n: Optional[float] = None
        self._prediction = None
        self._last_command_time = None
        self._last_rejection: Optional[str] = None
        self._accepted = 0
        self._rejected = 0
        self._near_resonance = False
        self._diagnostic_name = f"{self.get_fully_qualified_name()}: feeder model"

        self._bowl_pub = self.create_publisher(AccelStamped, "prediction/bowl_acceleration",
                                               PREDICTION_QOS)
        self._base_pub = self.create_publisher(AccelStamped, "prediction/base_acceleration",
                                               PREDICTION_QOS)
        self._force_pub = self.create_publisher(WrenchStamped, "prediction/floor_force",
                                                PREDICTION_QOS)
        self._response_pub = self.create_publisher(Float64MultiArray, "prediction/response",
                                                   PREDICTION_QOS)
        self._modes_pub = self.create_publisher(Float64MultiArray,
                                                "prediction/natural_frequencies", LATCHED_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._make_messages()

        overrides = QoSOverridingOptions.with_default_policies()
        self.create_subscription(Float64, "drive/frequency", self._on_frequency, COMMAND_QOS,
                                 qos_overriding_options=overrides)
        self.create_subscription(Float64, "drive/amplitude", self._on_amplitude, COMMAND_QOS,
                                 qos_overriding_options=overrides)

        self.add_pre_set_parameters_callback(self._coerce_parameters)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        self._publish_timer = None
        self._reset_publish_timer()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        self._publish_natural_frequencies()
        self.get_logger().info(
            f"{self._model.params.architecture} feeder, natural frequencies "
            + ", ".join(f"{f:.2f}" for f in self._model.natural_frequencies)
            + " Hz; waiting for drive/frequency")

    # -------------------------------------------------------------- parameter handling
    def _check_overrides(self) -> None:
        """Refuse unknown keys in the params file; accept integers for doubles.

        rclpy ignores overrides that are never declared, which would hide a typo such as
        ``bowl_mas``, and refuses a YAML ``39`` for a double. Its pre-set callback does not run
        for declarations, so the node's override table is checked here before declaring.
        """
        overrides = getattr(self, "_parameter_overrides", None)
        if not isinstance(overrides, dict):
            return
        known = set(_KINDS) | {"use_sim_time"}
        for name in list(overrides):
            if name not in known and not name.startswith("qos_overrides."):
                raise unknown_key_error(name, _KINDS)
            if name in _KINDS:
                overrides[name] = coerce_parameter(overrides[name], _KINDS[name])

    def _model_mapping(self, changes=()) -> dict:
        """Current (or prospective, with ``changes`` applied) core parameter mapping."""
        values = {spec.name: self._value(spec.name) for spec in PARAMETER_SPECS}
        for parameter in changes:
            if parameter.name in values:
                values[parameter.name] = parameter.value
        mapping = {}
        for spec in PARAMETER_SPECS:
            value = ros_value_to_core(spec, values[spec.name])
            if value is not None or spec.required:
                mapping[spec.name] = value
        return mapping

    def _value(self, name: str):
        """A parameter's value, None if a required one was never given."""
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:
            return None

    def _coerce_parameters(self, parameters):
        """Pre-set callback: integers for doubles become doubles (``ros2 param set m 40``)."""
        return [coerce_parameter(p, _KINDS[p.name]) if p.name in _KINDS else p
                for p in parameters]

    def _validate_parameters(self, parameters) -> SetParametersResult:
        """On-set callback: validate the whole prospective parameter set; no side effects."""
        try:
            for parameter in parameters:
                if parameter.name in NODE_SETTING_DEFAULTS:
                    validate_setting(parameter.name, parameter.value)
            if any(p.name in SPECS_BY_NAME for p in parameters):
                FeederModel(parameters_from_mapping(self._model_mapping(parameters)))
        except FeederModelError as exc:
            self.get_logger().warn(f"rejected parameter update: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters) -> None:
        """Post-set callback: rebuild the model (atomically) and republish."""
        names = {p.name for p in parameters}
        for name in names & set(NODE_SETTING_DEFAULTS):
            self._settings[name] = validate_setting(name, self.get_parameter(name).value)
        if "publish_rate" in names:
            self._reset_publish_timer()
        if names & set(SPECS_BY_NAME):
            # Validated in _validate_parameters; the swap is one reference assignment, so no
            # prediction ever mixes old and new parameters.
            self._model = FeederModel(parameters_from_mapping(self._model_mapping()))
            self.get_logger().info(
                "model updated (" + ", ".join(sorted(names & set(SPECS_BY_NAME)))
                + "): natural frequencies "
                + ", ".join(f"{f:.2f}" for f in self._model.natural_frequencies) + " Hz")
            self._publish_natural_frequencies()
            if self._frequency_hz is not None:
                self._predict_and_publish()
            self._publish_diagnostics()

    def _reset_publish_timer(self) -> None:
        if self._publish_timer is not None:
            self.destroy_timer(self._publish_timer)
            self._publish_timer = None
        rate = self._settings["publish_rate"]
        if rate > 0.0:
            self._publish_timer = self.create_timer(1.0 / rate, self._republish)

    # -------------------------------------------------------------- commands
    @_quiet_at_shutdown
    def _on_frequency(self, msg: Float64) -> None:
        frequency = msg.data
        # The common case in one comparison (NaN and inf fail it); the rest gets the full check.
        if not (type(frequency) is float and MIN_FREQUENCY_HZ <= frequency <= MAX_FREQUENCY_HZ):
            try:
                frequency = check_frequency(frequency)
            except DriveCommandError as exc:
                self._reject("drive/frequency", exc)
                return
        self._frequency_hz = frequency
        self._command_accepted()

    @_quiet_at_shutdown
    def _on_amplitude(self, msg: Float64) -> None:
        try:
            force = check_magnet_force(msg.data)
        except DriveCommandError as exc:
            self._reject("drive/amplitude", exc)
            return
        self._commanded_force_n = force
        if self._frequency_hz is not None:
            self._command_accepted()
        else:
            self._accepted += 1
            self._last_rejection = None
            self._last_command_time = self.get_clock().now()

    def _command_accepted(self) -> None:
        # One clock reading: the time of the command is the stamp of its prediction.
        now = self.get_clock().now()
        self._predict_and_publish(now)
        # Book-keeping after the predictions are out (one callback: nothing runs in between).
        self._accepted += 1
        recovered = self._last_rejection is not None
        self._last_rejection = None
        self._last_command_time = now
        # Diagnostics go out once a second, and at once when the level changes (entering or
        # leaving the resonance band, recovering from a rejected command). Within the band of
        # the nearest mode <=> within the band of any mode (resonance_margin(...).within).
        band = self._settings["resonance_warning_band"]
        frequency = self._frequency_hz
        near = band > 0.0 and any(abs(frequency / fn - 1.0) <= band
                                  for fn in self._model.natural_frequencies)
        if recovered or near != self._near_resonance:
            self._near_resonance = near
            self._publish_diagnostics()

    def _reject(self, topic: str, exc: Exception) -> None:
        self._rejected += 1
        self._last_rejection = f"{topic}: {exc}"
        self.get_logger().error(f"rejected command on {topic}: {exc} "
                                f"({self._rejected} rejected so far; keeping the last valid "
                                "prediction)", throttle_duration_sec=1.0)
        # One ERROR diagnostic per rejected command, kept lean (a flood of garbage must not
        # cost more than the predictions); the full status follows on the 1 Hz timer.
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [DiagnosticStatus(
            level=DiagnosticStatus.ERROR, name=self._diagnostic_name,
            hardware_id=self._settings["frame_id"], message=f"rejected {self._last_rejection}",
            values=[KeyValue(key="commands_rejected", value=str(self._rejected)),
                    KeyValue(key="commands_accepted", value=str(self._accepted))])]
        self._diag_pub.publish(array)

    # -------------------------------------------------------------- publishing
    def _make_messages(self) -> None:
        """Message objects and the response layout are built once and refilled."""
        self._bowl_msg = AccelStamped()
        self._base_msg = AccelStamped()
        self._force_msg = WrenchStamped()
        self._response_msg = Float64MultiArray()
        self._response_msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                                         for label, size, stride in RESPONSE_LAYOUT]
        # Refilled in place for each prediction: no list, no conversion by the data setter.
        self._response_msg.data = array.array("d", bytes(8 * 8))
        self._frame_id = None  # the frame last written into the headers

    def _predict_and_publish(self, now=None) -> None:
        model = self._model  # one reference: the whole prediction comes from one model
        force = self._commanded_force_n
        self._prediction = model.predict(self._frequency_hz, force)
        self._publish_prediction(self._prediction, now)

    @_quiet_at_shutdown
    def _republish(self) -> None:
        if self._prediction is not None:
            self._publish_prediction(self._prediction)

    def _publish_prediction(self, prediction, now=None) -> None:
        """Fill the preallocated messages and publish, bowl acceleration first.

        ``now`` is the clock reading of the command (default: read the clock).
        """
        stamp = (self.get_clock().now() if now is None else now).to_msg()
        bowl, base, wrench = self._bowl_msg, self._base_msg, self._force_msg
        frame = self._settings["frame_id"]
        if frame != self._frame_id:  # the frame is a setting: rewritten only when it changes
            bowl.header.frame_id = base.header.frame_id = wrench.header.frame_id = frame
            self._frame_id = frame
        (base_v, base_t, base_a, bowl_v, bowl_t, bowl_a) = prediction.acceleration
        bowl.header.stamp = stamp
        accel = bowl.accel
        accel.linear.z = bowl_v
        accel.linear.y = bowl_t
        accel.angular.z = bowl_a
        self._bowl_pub.publish(bowl)
        base.header.stamp = stamp
        accel = base.accel
        accel.linear.z = base_v
        accel.linear.y = base_t
        accel.angular.z = base_a
        self._base_pub.publish(base)
        wrench.header.stamp = stamp
        w = wrench.wrench
        w.force.z, w.force.y, w.torque.z = prediction.floor_force
        self._force_pub.publish(wrench)
        zb, theta_b, zp, theta_p = prediction.response
        data = self._response_msg.data
        data[0], data[1], data[2], data[3] = zb.real, zb.imag, theta_b.real, theta_b.imag
        data[4], data[5], data[6], data[7] = zp.real, zp.imag, theta_p.real, theta_p.imag
        self._response_pub.publish(self._response_msg)

    def _publish_natural_frequencies(self) -> None:
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label="mode [Hz], ascending", size=3, stride=3)]
        msg.data = list(self._model.natural_frequencies)
        self._modes_pub.publish(msg)

    def diagnostic_status(self) -> DiagnosticStatus:
        """The node's status: OK, WARN (near resonance, stale) or ERROR (rejected command)."""
        model, prediction = self._model, self._prediction
        status = DiagnosticStatus(name=self._diagnostic_name,
                                  hardware_id=self._settings["frame_id"])
        values = [("architecture", model.params.architecture),
                  ("natural_frequencies_hz",
                   ", ".join(f"{f:.4g}" for f in model.natural_frequencies)),
                  ("commands_accepted", str(self._accepted)),
                  ("commands_rejected", str(self._rejected))]
        level, message = DiagnosticStatus.OK, "waiting for drive/frequency"
        if prediction is not None:
            margin = resonance_margin(model.natural_frequencies, prediction.frequency_hz)
            acc, ff = prediction.accelerations, prediction.floor_forces
            values += [("drive_frequency_hz", f"{prediction.frequency_hz:.6g}"),
                       ("magnet_force_n", f"{prediction.magnet_force_n:.6g}"),
                       ("bowl_vertical_acceleration_m_s2", f"{acc['bowl_vertical']:.6g}"),
                       ("bowl_tangential_acceleration_m_s2", f"{acc['bowl_tangential']:.6g}"),
                       ("base_vertical_acceleration_m_s2", f"{acc['base_vertical']:.6g}"),
                       ("floor_force_vertical_n", f"{ff['vertical']:.6g}"),
                       ("floor_force_tangential_n", f"{ff['tangential']:.6g}"),
                       ("nearest_mode", str(margin.mode)),
                       ("resonance_distance", f"{margin.relative_distance:+.4f}")]
            level, message = DiagnosticStatus.OK, (
                f"bowl {acc['bowl_vertical']:.3g} m/s^2 vertical at {prediction.frequency_hz:g} Hz")
            if margin.within(self._settings["resonance_warning_band"]):
                level = DiagnosticStatus.WARN
                message = (f"drive {prediction.frequency_hz:g} Hz within "
                           f"{100 * abs(margin.relative_distance):.2f} % of mode {margin.mode} "
                           f"({margin.natural_frequency_hz:.2f} Hz): fragile operating point")
        timeout = self._settings["stale_timeout"]
        if timeout > 0.0 and self._last_command_time is not None:
            age = (self.get_clock().now() - self._last_command_time).nanoseconds * 1e-9
            values.append(("seconds_since_last_command", f"{age:.3f}"))
            if age > timeout and level < DiagnosticStatus.WARN:
                level, message = DiagnosticStatus.WARN, (
                    f"stale: no drive command for {age:.1f} s (stale_timeout {timeout:g} s)")
        if self._last_rejection is not None:
            level, message = DiagnosticStatus.ERROR, f"rejected {self._last_rejection}"
            values.append(("last_rejection", self._last_rejection))
        status.level, status.message = level, message
        status.values = [KeyValue(key=k, value=v) for k, v in values]
        return status

    @_quiet_at_shutdown
    def _publish_diagnostics(self) -> None:
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [self.diagnostic_status()]
        self._diag_pub.publish(array)

    # -------------------------------------------------------------- read access (tests, tools)
    @property
    def model(self) -> FeederModel:
        """The model in force."""
        return self._model

    @property
    def prediction(self):
        """The last valid prediction, or None before the first valid frequency."""
        return self._prediction


def make_executor(context=None):
    """The executor of :func:`main`: rclpy's ``EventsExecutor`` where rclpy has one, else
    ``SingleThreadedExecutor``.

    The EventsExecutor dispatches each DDS event from C++ instead of rebuilding a wait set in
    Python for every callback: at 1 kHz of commands it halves the node's CPU (see bench/).
    """
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # rclpy without it (older Jazzy patch releases)
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def spin(node: FeederModelNode, executor) -> None:
    """Spin ``node`` until its context shuts down (SIGTERM, rclpy.shutdown()) or Ctrl-C.

    ``spin_once`` with a timeout, in a loop: rclpy 7.1.6's EventsExecutor busy-waits holding
    the GIL in ``spin()`` and in ``spin_once()`` without a timeout (no callback runs, SIGINT
    is not served), so ``rclpy.spin(node, executor=...)`` cannot be used with it. A Ctrl-C
    that lands inside one of the node's callbacks is raised here as KeyboardInterrupt once the
    callback has returned, as the SingleThreadedExecutor would, rather than logged by the
    EventsExecutor as a FATAL callback error.
    """
    executor.add_node(node)
    node._spun_by_main = True
    try:
        while executor.context.ok():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            if node._interrupt_pending:
                raise KeyboardInterrupt
    finally:
        node._spun_by_main = False
        executor.remove_node(node)


def main(args=None) -> int:
    """Entry point of ``feeder_model_node``: spin until Ctrl-C or SIGTERM; exit status.

    0 on a clean shutdown, 1 when the parameters are invalid (the log names the parameter)
    or ROS cannot start (e.g. an unreadable params file).
    """
    try:
        rclpy.init(args=args)
    except Exception as exc:  # noqa: BLE001 - rcl errors (bad --ros-args, unparsable params file)
        print(f"feeder_model_node: error: cannot start ROS: {str(exc).strip().splitlines()[0]}",
              file=sys.stderr)
        return 1
    node = None
    status = 0
    try:
        node = FeederModelNode()
        spin(node, make_executor())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (FeederModelError, ParameterException) as exc:
        message = str(exc).strip().replace("\n", " ")
        rclpy.logging.get_logger(DEFAULT_NODE_NAME).fatal(f"invalid parameters: {message}")
        status = 1
    except Exception:  # noqa: BLE001
        # SIGINT/SIGTERM shut the context down while a callback was publishing: rcl then
        # raises "publisher's context is invalid". That is a clean shutdown, not a crash.
        if node is None or rclpy.ok(context=node.context):
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
