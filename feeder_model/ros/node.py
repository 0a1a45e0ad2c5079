"""``feeder_model_node``: the feeder model behind an rclpy (ROS 2 Jazzy) node.

The node only translates: its parameters go to a :class:`~feeder_model.service.FeederService`
(pure Python: the model in force, the drive state, counters, status), whose outcomes go out as
messages through :class:`~feeder_model.ros.interface.FeederInterface`. All names are relative,
so ``-r __ns:=/line1/feeder_a`` and remapping work.

Subscribes
    ``drive/frequency`` (std_msgs/Float64, Hz), ``drive/amplitude`` (std_msgs/Float64, N, force
    amplitude of one magnet, 0 = drive off; ``magnet_force`` is used until one arrives).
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

import sys
from typing import Optional, Sequence

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from feeder_model.core.errors import FeederModelError
from feeder_model.core.node_settings import NodeSettings
from feeder_model.core.parameters import parameters_from_mapping
from feeder_model.files.config_files import DEFAULT_NODE_NAME
from feeder_model.model import FeederModel
from feeder_model.ros import parameters as rp
from feeder_model.ros.interface import FeederInterface, shutdown
from feeder_model.ros.sigint import deferred_sigint
from feeder_model.service import FeederService

#: main() wakes at least this often to check for shutdown (s): SIGTERM is served within it.
SPIN_TIMEOUT_S = 0.1

USAGE = """\
usage: feeder_model_node --ros-args --params-file FILE [-r __ns:=/NAMESPACE] [-p NAME:=VALUE ...]

Serves the steady-state predictions of a vibratory bowl feeder's elastodynamic model
(Mucchi, Di Gregorio, Dalpiaz 2013) for the drive commands it receives.

Parameters (from the params file, section /**/feeder_model_node or the node's full name):
  the feeder: {feeder}
  the node:   {settings}
  (units and ranges: `ros2 param describe`, or the README's parameter table)

Topics (relative to the namespace):
  subscribes drive/frequency (std_msgs/Float64, Hz), drive/amplitude (std_msgs/Float64,
             N per magnet, 0 = drive off)
  publishes  prediction/bowl_acceleration, prediction/base_acceleration
             (geometry_msgs/AccelStamped), prediction/floor_force (geometry_msgs/WrenchStamped),
             prediction/response (std_msgs/Float64MultiArray), prediction/natural_frequencies
             (latched), /diagnostics

Example:
  feeder_model_node --ros-args --params-file {preset} -r __ns:=/line1/feeder_a
  (then publish std_msgs/Float64 49.0 on /line1/feeder_a/drive/frequency)
"""


class FeederModelNode(Node):
    """rclpy node that serves the feeder model's predictions for drive commands.

    Parameters
    ----------
    node_name : str
        Default ``feeder_model_node`` (the key in the params files).
    params_files : sequence of str, optional
        The params files the node was started with, to tell a typo in the node's own section
        (an error) from another node's key in a ``/**`` section (a warning); default: the
        ``--params-file`` arguments of ``sys.argv``.
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``, ...).

    Raises
    ------
    FeederConfigError
        If the parameters (from the params file or overrides) are missing or invalid; the
        message names the parameter.
    """

    def __init__(self, node_name: str = DEFAULT_NODE_NAME,
                 params_files: Optional[Sequence[str]] = None, **kwargs):
        super().__init__(node_name, **kwargs)
        files = rp.params_files_from_args() if params_files is None else params_files
        rp.check_overrides(self, self._parameter_overrides, files)
        rp.declare_feeder_parameters(self)
        error = rp.missing_parameters_error(self)
        if error is not None:
            raise error
        self._service = FeederService(FeederModel(parameters_from_mapping(rp.feeder_mapping(self))),
                                      NodeSettings.from_mapping(rp.settings_mapping(self)))
        self._interface = FeederInterface(self, self._service)
        self._interface.publish_natural_frequencies()
        self.get_logger().info(
            f"{self._service.model.params.architecture} feeder, natural frequencies "
            + ", ".join(f"{f:.2f}" for f in self._service.model.natural_frequencies)
            + " Hz; waiting for drive/frequency")

    # -------------------------------------------------------------- read access (tests, tools)
    @property
    def service(self) -> FeederService:
        """The pure-Python service behind the node."""
        return self._service

    @property
    def interface(self) -> FeederInterface:
        """The ROS interface (topics, parameter callbacks) of the service."""
        return self._interface

    @property
    def model(self) -> FeederModel:
        """The model in force."""
        return self._service.model

    @property
    def prediction(self):
        """The last valid prediction, or None before the first valid frequency."""
        return self._service.prediction

    def diagnostic_status(self):
        """The node's status as a ``diagnostic_msgs/DiagnosticStatus``."""
        return self._interface.diagnostic_status()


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


def spin(nodes, executor, stop=None) -> None:
    """Spin ``nodes`` (one node or several) until the context shuts down (SIGTERM,
    rclpy.shutdown()), Ctrl-C, or ``stop()`` turns true.

    ``spin_once`` with a timeout, in a loop: rclpy 7.1.6's EventsExecutor busy-waits holding
    the GIL in ``spin()`` and in ``spin_once()`` without a timeout (no callback runs, SIGINT
    is not served), so ``rclpy.spin(node, executor=...)`` cannot be used with it. A Ctrl-C
    that lands inside one of the nodes' callbacks is raised here as KeyboardInterrupt once the
    callback has returned, as the SingleThreadedExecutor would, rather than logged by the
    EventsExecutor as a FATAL callback error (see
    :func:`feeder_model.ros.interface.quiet_at_shutdown`); the executables keep it out of
    the executor altogether (:mod:`feeder_model.ros.sigint`). Every node added is removed
    again, also when the adding is interrupted.

    Parameters
    ----------
    nodes : rclpy.node.Node or list
        One node, or a list of nodes.
    executor : rclpy.executors.Executor
    stop : callable, optional
        Polled after each ``spin_once`` (every ``SPIN_TIMEOUT_S`` at the latest): true ends
        the spin (the executables pass their SIGINT record).
    """
    nodes = list(nodes) if isinstance(nodes, (list, tuple)) else [nodes]
    added = []
    try:
        for node in nodes:
            added.append(node)
            node.spun_by_main, node.interrupt_pending = True, False
            executor.add_node(node)
        while executor.context.ok() and not (stop is not None and stop()):
            try:
                executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            except RuntimeError:
                # A SIGINT that lands while the executor converts a message for a callback
                # fails the conversion inside pybind11 ("Unable to convert call argument");
                # rclpy's signal handler then shuts the context down. That is a shutdown.
                if _shuts_down(executor.context):
                    raise KeyboardInterrupt from None
                raise
            if any(node.interrupt_pending for node in nodes):
                raise KeyboardInterrupt
    finally:
        for node in added:
            node.spun_by_main = False
            executor.remove_node(node)


def _shuts_down(context, within_s: float = 1.0) -> bool:
    """True if ``context`` is (or within ``within_s`` becomes) shut down."""
    import time
    end = time.monotonic() + within_s
    while context.ok():
        if time.monotonic() > end:
            return False
        time.sleep(0.01)
    return True


def print_usage(file=None) -> None:
    """The ``--help`` text of ``feeder_model_node``."""
    import textwrap

    from feeder_model.core.node_settings import NODE_SETTING_NAMES
    from feeder_model.core.parameters import PARAMETER_SPECS
    feeder = textwrap.fill(", ".join(s.name for s in PARAMETER_SPECS), 88,
                           subsequent_indent=" " * 14)
    print(USAGE.format(feeder=feeder, settings=", ".join(NODE_SETTING_NAMES) + ", use_sim_time",
                       preset=rp.preset_hint()), end="", file=file or sys.stdout)


def wants_help(args: Sequence[str]) -> bool:
    """``-h``/``--help`` among the arguments before ``--ros-args``."""
    for arg in args[1:]:
        if arg == "--ros-args":
            return False
        if arg in ("-h", "--help"):
            return True
    return False


def run_node(factory, name: str, args=None) -> int:
    """Init ROS, build ``factory()`` (a node or a list of nodes), spin; the exit status.

    0 on a clean shutdown (Ctrl-C, SIGTERM), 1 when the parameters are invalid (one FATAL
    line names the parameter) or ROS cannot start (e.g. an unparsable params file). Shared
    by every node executable of the package.
    """
    with deferred_sigint() as interrupted:
        return _run_nodes(factory, name, args, interrupted)


def _run_nodes(factory, name: str, args, interrupted) -> int:
    """:func:`run_node` with Ctrl-C recorded in ``interrupted`` (see
    :mod:`feeder_model.ros.sigint`): the nodes are built and spun unless it came."""
    try:
        rclpy.init(args=args)
    except Exception as exc:  # noqa: BLE001 - rcl errors (bad --ros-args, unparsable params file)
        print(f"{name}: error: cannot start ROS: {str(exc).strip().splitlines()[0]}",
              file=sys.stderr)
        return 1
    nodes = []
    status = 0
    try:
        made = factory()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        if not interrupted:
            spin(nodes, make_executor(), stop=lambda: bool(interrupted))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (FeederModelError, ParameterException) as exc:
        message = str(exc).strip().replace("\n", " ")
        rclpy.logging.get_logger(name).fatal(f"invalid parameters: {message}")
        status = 1
    except Exception:  # noqa: BLE001
        # SIGINT/SIGTERM shut the context down while a callback was publishing: rcl then
        # raises "publisher's context is invalid". That is a clean shutdown, not a crash.
        if rclpy.ok():
            raise
    finally:
        for node in nodes:
            node.destroy_node()
        shutdown()
    return status



def main(args=None) -> int:
    """Entry point of ``feeder_model_node``: spin until Ctrl-C or SIGTERM; exit status.

    ``--help`` prints the usage and exits 0; otherwise see :func:`run_node`.
    """
    if wants_help(sys.argv if args is None else args):
        print_usage()
        return 0
    return run_node(FeederModelNode, DEFAULT_NODE_NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
