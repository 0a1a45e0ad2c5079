"""Feeder parameters <-> ROS 2 parameters: descriptors, declaration, coercion, overrides.

Shared by every rclpy front end that serves a feeder model (``feeder_model_node``, the managed
node, the line process, the virtual feeder). Translation only: validation is the core's.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Iterable, Mapping, Optional, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.node_settings import NODE_SETTING_DEFAULTS, NODE_SETTING_SPECS
from feeder_model.core.parameters import PARAMETER_SPECS, ParameterSpec, unknown_key_error
from feeder_model.files.config_files import (DoubledSectionError, is_ros_own_parameter,
                                             is_ros_params_document, node_sections,
                                             node_specific_keys, read_yaml, resolve_node_parameters)

#: Optional feeder parameters are ROS doubles where 0.0 means "not set" (use the default).
UNSET = 0.0
_ROS_TYPE = {"float": Parameter.Type.DOUBLE, "int": Parameter.Type.INTEGER,
             "str": Parameter.Type.STRING, "float_list": Parameter.Type.DOUBLE_ARRAY}
KINDS = {**{s.name: s.kind for s in PARAMETER_SPECS},
         **{s.name: s.kind for s in NODE_SETTING_SPECS}}
FEEDER_NAMES = frozenset(s.name for s in PARAMETER_SPECS)
SETTING_NAMES = frozenset(NODE_SETTING_DEFAULTS)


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
        # An optional parameter also takes 0.0 (= not set): the range must include it, and
        # keeps a negative lower bound (track_angle_deg: the mirror helix).
        low = min(UNSET, spec.low) if not spec.required else spec.low
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(low), to_value=float(spec.high), step=0.0)]
        if spec.low_open or spec.name in ("spring_angle_deg", "spring_twist_deg"):
            descriptor.additional_constraints = (
                "> 0" if spec.low_open else "not within 1 deg of 90 deg")
    elif spec.kind == "int":
        # An optional integer (coil_turns) takes 0 for "not set", as the doubles take 0.0.
        low = min(0, int(spec.low)) if not spec.required else int(spec.low)
        descriptor.integer_range = [
            IntegerRange(from_value=low, to_value=int(spec.high), step=1)]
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


def coerce_parameters(parameters: Sequence[Parameter]) -> list:
    """Pre-set callback body: integers for doubles become doubles (``ros2 param set m 40``)."""
    return [coerce_parameter(p, KINDS[p.name]) if p.name in KINDS else p for p in parameters]


def params_files_from_args(args: Optional[Sequence[str]] = None) -> list:
    """The ``--params-file`` paths among ROS arguments (default: ``sys.argv``)."""
    args = sys.argv if args is None else args
    files, inside = [], False
    for i, arg in enumerate(args):
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg == "--params-file" and i + 1 < len(args):
            files.append(args[i + 1])
    return files


def check_params_files(params_files: Iterable[str]) -> None:
    """Refuse a params file that writes one node's section twice (``/a/feeder_model_node``
    and ``a/feeder_model_node``, or flat and nested): rcl merges them silently, the later
    value winning, as it would not for a literally repeated key.

    Raises
    ------
    DoubledSectionError
        Naming the file and both spellings.
    """
    for path in params_files:
        try:
            document = read_yaml(Path(path))
            if isinstance(document, Mapping):
                node_sections(document, str(path))
        except DoubledSectionError:
            raise
        except FeederConfigError:
            continue  # rcl has read it already; its other rules are rcl's


def check_overrides(node, overrides: dict, params_files: Iterable[str] = ()) -> None:
    """Refuse unknown keys meant for this node; accept integers for doubles (in place).

    rclpy ignores overrides that are never declared, which would hide a typo such as
    ``bowl_mas``, and refuses a YAML ``39`` for a double; its pre-set callback does not run
    for declarations, so the override table is checked before declaring. rclpy's own
    parameters pass. An unknown key that only a section for every node (``/**``) gives is
    somebody else's (a params file shared across a launch): one warning names them.

    Raises
    ------
    FeederConfigError
        For an unknown key in a section that names this node, or a node's section written
        twice (:func:`check_params_files`).
    """
    check_params_files(params_files)
    unknown = [name for name in overrides
               if name not in KINDS and not is_ros_own_parameter(name)]
    if unknown:
        shared = wildcard_only_keys(params_files, node.get_fully_qualified_name())
        own = [name for name in unknown if name not in shared]
        if own:
            raise unknown_key_error(own[0], KINDS)
        node.get_logger().warn(
            "ignoring parameters given to every node (/**) that this node does not have: "
            + ", ".join(sorted(unknown)))
    for name in list(overrides):
        if name in KINDS:
            overrides[name] = coerce_parameter(overrides[name], KINDS[name])


def override_source(name: str, value, params_files: Iterable[str], node_fqn: str) -> str:
    """Where a start-up value of the node came from, for messages: ``params file`` if a
    params file gives the node this value of ``name`` (resolved as rcl does), else ``-p``
    (a ``--ros-args -p NAME:=VALUE``)."""
    for path in params_files:
        try:
            document = read_yaml(Path(path))
        except FeederConfigError:
            continue
        if isinstance(document, Mapping) and is_ros_params_document(document):
            try:
                given = resolve_node_parameters(document, node_fqn)
            except FeederConfigError:
                continue
            if name in given and given[name] == value:
                return "params file"
    return "-p"


def wildcard_only_keys(params_files: Iterable[str], node_fqn: str) -> set:
    """Keys that the params files give this node only through sections for every node
    (``/**``, ``/ns/*``), resolved as rcl does (:mod:`feeder_model.files.config_files`).

    A key that a section naming the node (its full name, ``/**/NAME``) sets is the node's own.
    """
    shared, own = set(), set()
    for path in params_files:
        try:
            document = read_yaml(Path(path))
        except FeederConfigError:
            continue  # rcl has read it already; nothing to learn here
        if not isinstance(document, Mapping) or not is_ros_params_document(document):
            continue
        try:
            shared.update(resolve_node_parameters(document, node_fqn))
            own.update(node_specific_keys(document, node_fqn))
        except FeederConfigError:
            continue  # refused by check_params_files (a node's section written twice)
    return shared - own


def declare_feeder_parameters(node) -> None:
    """Declare every feeder parameter and node setting on ``node`` with its descriptor."""
    for spec in PARAMETER_SPECS + NODE_SETTING_SPECS:
        if spec.name in NODE_SETTING_DEFAULTS:
            default = NODE_SETTING_DEFAULTS[spec.name]
        elif not spec.required:
            default = 0 if spec.kind == "int" else UNSET
        else:  # required: must come from the params file
            node.declare_parameter(spec.name, _ROS_TYPE[spec.kind], descriptor_for(spec))
            continue
        node.declare_parameter(spec.name, default, descriptor_for(spec))


def parameter_value(node, name: str):
    """A parameter's value, None if a required one was never given."""
    try:
        return node.get_parameter(name).value
    except ParameterUninitializedException:
        return None


def missing_parameters_error(node) -> Optional[FeederConfigError]:
    """The error for required feeder parameters without a value, or None."""
    missing = [s.name for s in PARAMETER_SPECS
               if s.required and parameter_value(node, s.name) is None]
    if not missing:
        return None
    return FeederConfigError(
        f"{missing[0]}: missing required parameter (and {len(missing) - 1} more): no params "
        f"file gives values for node {node.get_fully_qualified_name()}. Pass one with "
        f"'--ros-args --params-file FILE' (e.g. {preset_hint()}), keyed "
        f"'/**/{node.get_name()}' or by the node's full name")


def preset_hint() -> str:
    """A shipped preset's path for messages (``config/bfv.yaml`` if none is found)."""
    try:
        from feeder_model.files.config_files import resolve_config
        return os.fspath(resolve_config("bfv"))
    except FeederConfigError:
        return "config/bfv.yaml"


def feeder_mapping(node, changes: Sequence[Parameter] = ()) -> dict:
    """The node's current (or prospective, with ``changes``) core parameter mapping."""
    values = {spec.name: parameter_value(node, spec.name) for spec in PARAMETER_SPECS}
    for parameter in changes:
        if parameter.name in values:
            values[parameter.name] = parameter.value
    mapping = {}
    for spec in PARAMETER_SPECS:
        value = ros_value_to_core(spec, values[spec.name])
        if value is not None or spec.required:
            mapping[spec.name] = value
    return mapping


def settings_mapping(node) -> dict:
    """The node's current node settings (name -> value)."""
    return {name: node.get_parameter(name).value for name in NODE_SETTING_DEFAULTS}


def split_changes(parameters: Sequence[Parameter]) -> tuple:
    """``(feeder parameters changed?, {setting: value})`` of a parameter update."""
    feeder = any(p.name in FEEDER_NAMES for p in parameters)
    settings = {p.name: p.value for p in parameters if p.name in SETTING_NAMES}
    return feeder, settings


def typed_overrides(overrides: Mapping) -> Mapping:
    """For tests and tools: the override table as plain values."""
    return {name: p.value for name, p in overrides.items()}
