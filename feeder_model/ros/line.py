"""``feeder_line``: a whole line of feeders in one process, one executor.

``feeder_line --ros-args --params-file line.yaml`` creates one feeder node per section
``/<namespace>/feeder_model_node`` of the params file(s) (file order), each in its own
namespace with its own parameters, topics, parameter services and diagnostics: exactly what
one ``feeder_model_node -r __ns:=/<namespace>`` per feeder would give, at a few MiB per feeder
instead of a process each (see bench/line_bench.py).

rclpy applies a global ``--params-file`` to every node of the context by its full name, so
each feeder node gets its own section (and the ``/**`` sections, which apply to all).

Options (before ``--ros-args``):

- ``--managed``: lifecycle nodes (``feeder_model_managed_node``), unconfigured until a
  lifecycle manager (or ``--autostart``) configures and activates them.
- ``--autostart``: with ``--managed``, configure and activate every feeder at start-up.
- ``--skip-invalid``: a section whose parameters are invalid is skipped (logged, and
  reported as ERROR on ``/diagnostics`` by the ``/feeder_line`` node) instead of stopping
  start-up; if every section is invalid, start-up stops (exit 1): a line of no feeders is
  not run.

Without ``--skip-invalid`` a bad section stops start-up (exit 1) with one FATAL line naming
the section and the parameter. At run time the feeders are independent: a rejected command or
parameter update on one leaves the others untouched.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence

from rclpy.exceptions import ParameterException
from rclpy.logging import get_logger
from rclpy.node import Node

from feeder_model.core.errors import FeederConfigError, FeederModelError
from feeder_model.files.config_files import DEFAULT_NODE_NAME, feeder_node_names, read_yaml
from feeder_model.ros import parameters as rp

NAME = "feeder_line"

USAGE = """\
usage: feeder_line [--managed [--autostart]] [--skip-invalid] --ros-args --params-file LINE.yaml

One feeder node per section /<namespace>/feeder_model_node of the params file, all in one
process (see feeder_model_node --help for the parameters and topics of each).

options:
  --managed       lifecycle nodes: each starts unconfigured, e.g.
                  ros2 lifecycle set /line1/feeder_a/feeder_model_node configure
  --autostart     with --managed: configure and activate every feeder at start-up
  --skip-invalid  skip a section with invalid parameters (reported on /diagnostics by the
                  /feeder_line node) instead of refusing to start
  -h, --help      this text

Example:
  feeder_line --ros-args --params-file {example}
"""


class UsageError(ValueError):
    """Bad command line (exit 2)."""


@dataclass
class LineOptions:
    files: List[str]
    managed: bool = False
    autostart: bool = False
    skip_invalid: bool = False
    help: bool = False


def parse_options(argv: Sequence[str]) -> LineOptions:
    """The options before ``--ros-args`` and the params files after it.

    Raises
    ------
    UsageError
        For an unknown option, ``--autostart`` without ``--managed``, no params file, or a
        ``__ns``/``__node`` remap (it would put every feeder in the same namespace or name).
    """
    options = LineOptions(files=rp.params_files_from_args(argv))
    ros = False
    for i, arg in enumerate(argv[1:], start=1):
        if arg == "--ros-args":
            ros = True
        elif arg == "--":
            ros = False
        elif ros:
            if arg in ("-r", "--remap") and i + 1 < len(argv):
                target = argv[i + 1].split(":=", 1)[0].split(":", 1)[-1]
                if target in ("__ns", "__node", "__name"):
                    raise UsageError(
                        f"'-r {argv[i + 1]}' would apply to every feeder: each feeder's "
                        "namespace comes from its section /<namespace>/feeder_model_node")
        elif arg in ("-h", "--help"):
            options.help = True
        elif arg == "--managed":
            options.managed = True
        elif arg == "--autostart":
            options.autostart = True
        elif arg == "--skip-invalid":
            options.skip_invalid = True
        else:
            raise UsageError(f"unknown option {arg!r} (see --help)")
    if options.help:
        return options
    if options.autostart and not options.managed:
        raise UsageError("--autostart needs --managed")
    if not options.files:
        raise UsageError("no params file: pass '--ros-args --params-file LINE.yaml' "
                         f"(e.g. {example_path()})")
    return options


def example_path() -> str:
    """The shipped example line's path (``config/line_example.yaml`` if not found)."""
    try:
        from feeder_model.files.config_files import resolve_config
        return str(resolve_config("line_example"))
    except FeederConfigError:
        return "config/line_example.yaml"


def line_sections(files: Sequence[str]) -> list:
    """The feeder nodes the params files define, in file order, as full names
    (``/line1/feeder_a/feeder_model_node``), each once.

    Raises
    ------
    FeederConfigError
        If a file cannot be read or defines no feeder node.
    """
    names: list = []
    for path in files:
        document = read_yaml(Path(path))
        for name in feeder_node_names(document, str(path)) if isinstance(document, dict) else ():
            if name not in names:
                names.append(name)
    if not names:
        raise FeederConfigError(
            f"{', '.join(map(str, files))}: no feeder sections: name each feeder "
            f"'/<namespace>/{DEFAULT_NODE_NAME}' (e.g. /line1/feeder_a/{DEFAULT_NODE_NAME}: "
            "ros__parameters: ...), see " + example_path())
    return names


def namespace_of(fully_qualified_name: str) -> str:
    """``/line1/feeder_a/feeder_model_node`` -> ``/line1/feeder_a`` (``/`` at the root)."""
    return fully_qualified_name.rsplit("/", 1)[0] or "/"


@dataclass
class Line:
    """The nodes of a line: the feeders, the skipped sections, the status node."""
    feeders: list = field(default_factory=list)
    skipped: dict = field(default_factory=dict)  # section -> reason
    status_node: Optional[Node] = None

    @property
    def nodes(self) -> list:
        return self.feeders + ([self.status_node] if self.status_node is not None else [])


def _make_feeder(cls, section: str, files, context):
    """Build one feeder node; on failure destroy what was built (no half node stays in the
    graph) and raise the error."""
    node = cls.__new__(cls)
    try:
        cls.__init__(node, DEFAULT_NODE_NAME, params_files=files,
                     namespace=namespace_of(section), context=context)
    except BaseException:
        try:
            node.destroy_node()
        except Exception:  # noqa: BLE001 - Node.__init__ itself failed: nothing to destroy
            pass
        raise
    return node


def build_line(files: Sequence[str], managed: bool = False, autostart: bool = False,
               skip_invalid: bool = False, context=None) -> Line:
    """Create the feeder nodes of the params files (and the ``/feeder_line`` status node).

    Raises
    ------
    FeederConfigError
        For a bad section (unless ``skip_invalid``): the message names the section first;
        with ``skip_invalid``, when every section is invalid.
    """
    if managed:
        from feeder_model.ros.managed_node import FeederManagedNode as cls
    else:
        from feeder_model.ros.node import FeederModelNode as cls
    files = [str(f) for f in files]
    line = Line()
    try:
        for section in line_sections(files):
            node = None
            try:
                node = _make_feeder(cls, section, files, context)
                if autostart:
                    node.trigger_configure()
                    if node.state != "inactive":  # the node logged the reason
                        raise FeederConfigError("configure failed (see the node's ERROR line)")
                    node.trigger_activate()
            except (FeederModelError, ParameterException) as exc:
                if node is not None:
                    node.destroy_node()
                reason = str(exc).strip().replace("\n", " ")
                if not skip_invalid:
                    raise FeederConfigError(f"section {section}: {reason}") from None
                line.skipped[section] = reason
                get_logger(NAME).error(f"skipped section {section}: {reason}")
                continue
            line.feeders.append(node)
        if not line.feeders:   # --skip-invalid with nothing left: no line to run
            raise FeederConfigError(
                f"--skip-invalid: every section is invalid ({len(line.skipped)} skipped: "
                + ", ".join(line.skipped) + "): no feeder to run")
        line.status_node = LineStatusNode(line, context=context)
    except BaseException:
        for node in line.nodes:
            node.destroy_node()
        raise
    kind = "managed (unconfigured) " if managed and not autostart else ""
    line.status_node.get_logger().info(
        f"{len(line.feeders)} {kind}feeders in one process: "
        + ", ".join(n.get_namespace() for n in line.feeders)
        + (f"; skipped {len(line.skipped)}: " + ", ".join(line.skipped) if line.skipped else ""))
    return line


class LineStatusNode(Node):
    """``/feeder_line``: the line's own status on ``/diagnostics`` once a second: OK with the
    feeders' namespaces, or ERROR naming each skipped section and why."""

    def __init__(self, line: Line, context=None):
        super().__init__(NAME, context=context)
        from diagnostic_msgs.msg import DiagnosticArray

        from feeder_model.ros.interface import DIAGNOSTICS_PERIOD_S, DIAGNOSTICS_QOS
        self._line = line
        self._pub = self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS)
        self._timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self.publish_status)

    def status(self):
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        line = self._line
        values = [KeyValue(key="feeders", value=str(len(line.feeders)))]
        values += [KeyValue(key=n.get_namespace(), value="running") for n in line.feeders]
        values += [KeyValue(key=s, value=f"skipped: {r}") for s, r in line.skipped.items()]
        if line.skipped:
            level = DiagnosticStatus.ERROR
            message = (f"{len(line.feeders)} feeders running, {len(line.skipped)} sections "
                       "skipped: " + ", ".join(line.skipped))
        else:
            level, message = DiagnosticStatus.OK, f"{len(line.feeders)} feeders running"
        return DiagnosticStatus(level=level, name=f"{NAME}: line", hardware_id=NAME,
                                message=message, values=values)

    def publish_status(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [self.status()]
        try:
            self._pub.publish(msg)
        except Exception:  # noqa: BLE001 - SIGINT/SIGTERM raced the publish
            if self.context.ok():
                raise


def main(args=None) -> int:
    """Entry point of ``feeder_line``: 0 on Ctrl-C/SIGTERM, 1 for a bad section or params
    file, 2 for a bad command line."""
    from feeder_model.ros.node import run_node
    argv = list(sys.argv if args is None else args)
    try:
        options = parse_options(argv)
    except UsageError as exc:
        print(f"{NAME}: error: {exc}", file=sys.stderr)
        return 2
    if options.help:
        print(USAGE.format(example=example_path()), end="")
        return 0
    return run_node(lambda: build_line(options.files, managed=options.managed,
                                       autostart=options.autostart,
                                       skip_invalid=options.skip_invalid).nodes,
                    NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
