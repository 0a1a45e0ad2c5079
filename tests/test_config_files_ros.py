"""The params-file reading of feeder_model against real rclpy/rcl (issue 9).

What rclpy gives a node (``Node._parameter_overrides``: rcl_yaml_param_parser's types, the
sections rclpy applies to that node's fully qualified name, in its order) is the reference for
:mod:`feeder_model.files.rcl_yaml` and :func:`feeder_model.files.config_files.resolve_node_parameters`;
a :class:`FeederModelNode` under a namespace must end up with the parameters the CLI reads.
"""

import array
import math

import pytest

from ros_support import RosHarness  # noqa: I100  (skips the module without rclpy)

import rclpy  # noqa: E402

from feeder_model.files.config_files import (load_parameters, read_yaml,  # noqa: E402
                                       resolve_config, resolve_node_parameters)
from feeder_model.files.rcl_yaml import load_yaml  # noqa: E402

pytestmark = pytest.mark.ros

BFV_TEXT = resolve_config("bfv").read_text()


def rclpy_overrides(path, namespace, name="feeder_model_node"):
    """The parameter values rclpy assigns to node ``namespace/name`` from params file ``path``."""
    args = ["--ros-args", "--params-file", str(path)]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    ros = RosHarness(args)
    try:
        node = rclpy.create_node(name, context=ros.context)
        try:
            fqn = node.get_fully_qualified_name()
            values = {k: p.value for k, p in node._parameter_overrides.items()}
        finally:
            node.destroy_node()
    finally:
        ros.close()
    return fqn, {k: list(v) if isinstance(v, (list, array.array)) else v
                 for k, v in values.items()}


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


SCALARS = ["35e4", "1.5E+5", ".5", "-3.", "1e-3", "inf", ".inf", "-.inf", "nan", ".nan",
           "0x1A", "012", "08", "39", "+5", "yes", "Off", "null", "~", "1_000", "1e400",
           "1e-400", "Infinity", "1:30", "'3'", '"35e4"', "1e", "+.nan", "y",
           "9223372036854775808", "[1.5e5, .5, 2e-3]", "[0x10, 012]"]


def test_scalar_types_match_rcl(tmp_path):
    """Catches any rule of rcl_yaml.rcl_scalar that differs from rcl's get_value."""
    text = "/**:\n  ros__parameters:\n" + "".join(f"    k{i}: {s}\n"
                                                   for i, s in enumerate(SCALARS))
    path = tmp_path / "scalars.yaml"
    path.write_text(text)
    _, rcl = rclpy_overrides(path, "")
    ours = load_yaml(text)["/**"]["ros__parameters"]
    for i, scalar in enumerate(SCALARS):
        key = f"k{i}"
        if isinstance(ours[key], list):
            assert all(same(x, y) for x, y in zip(ours[key], rcl[key])), scalar
        else:
            assert same(ours[key], rcl[key]), (scalar, ours[key], rcl[key])


SECTION_FILES = {
    # The issue-9 case: a specific section before a later /**/feeder_model_node.
    "specific-then-wildcard": """
/line1/feeder_a/feeder_model_node: {ros__parameters: {base_mass: 40.0, a: 1}}
/**/feeder_model_node: {ros__parameters: {base_mass: 50.0, b: 2}}
""",
    "wildcard-then-specific": """
/**: {ros__parameters: {base_mass: 10.0, c: 3}}
/**/feeder_model_node: {ros__parameters: {base_mass: 50.0}}
/line1/feeder_a/feeder_model_node: {ros__parameters: {base_mass: 40.0}}
""",
    "one-component-wildcards": """
/line1/*: {ros__parameters: {x: 1}}
/line1/feeder_a/*: {ros__parameters: {y: 2}}
/line1/*/feeder_model_node: {ros__parameters: {z: 3}}
/*/feeder_a/feeder_model_node: {ros__parameters: {w: 4}}
/*: {ros__parameters: {v: 5}}
""",
    "relative-and-nested-names": """
feeder_model_node: {ros__parameters: {root_only: 1}}
line1/feeder_b/feeder_model_node: {ros__parameters: {relative: 2}}
line1:
  feeder_a:
    feeder_model_node:
      ros__parameters:
        nested: 3
        qos_overrides:
          /x: {publisher: {depth: 7}}
/line1/**: {ros__parameters: {deep: 4}}
""",
    "two-feeders": """
/line1/feeder_b/feeder_model_node: {ros__parameters: {base_mass: 78.0}}
/**: {ros__parameters: {use_sim_time: false, base_mass: 1.0}}
/line1/feeder_a/feeder_model_node: {ros__parameters: {base_mass: 39.0}}
""",
}


@pytest.mark.parametrize("name", sorted(SECTION_FILES))
@pytest.mark.parametrize("namespace", ["/line1/feeder_a", "/line1/feeder_b", "/line1", ""])
def test_resolved_sections_match_rclpy(tmp_path, name, namespace):
    """Catches any difference from rclpy in section order, wildcard matching, relative and
    nested names or dotted parameter groups, for nodes in several namespaces."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(SECTION_FILES[name])
    fqn, rcl = rclpy_overrides(path, namespace)
    ours = resolve_node_parameters(read_yaml(path), fqn)
    assert ours == rcl


def _node_params(path, namespace):
    from feeder_model.ros.node import FeederModelNode
    ros = RosHarness(["--ros-args", "--params-file", str(path), "-r", f"__ns:={namespace}"])
    try:
        node = ros.add(FeederModelNode(context=ros.context))
        return node.model.params
    finally:
        ros.close()


@pytest.fixture
def line_file(tmp_path):
    """Two feeders, then a launch-wide /**/feeder_model_node changing the parts load."""
    a = BFV_TEXT.replace("/**/feeder_model_node:", "/line1/feeder_a/feeder_model_node:")
    b = BFV_TEXT.replace("/**/feeder_model_node:", "/line1/feeder_b/feeder_model_node:") \
        .replace("base_mass: 39.0", "base_mass: 78.0")
    path = tmp_path / "line.yaml"
    path.write_text(a + b + "/**/feeder_model_node:\n  ros__parameters:\n"
                            "    parts_mass: 2.5e0\n    spring_stiffness: 36e4\n")
    return path


@pytest.mark.parametrize("namespace, base_mass", [("/line1/feeder_a", 39.0),
                                                  ("/line1/feeder_b", 78.0)])
def test_the_node_gets_what_the_cli_reads(line_file, namespace, base_mass):
    """The CLI's --node NAMESPACE and the node under -r __ns:=NAMESPACE agree, including the
    later /**/feeder_model_node section winning and the 36e4 exponent read as a double."""
    cli = load_parameters(line_file, node=namespace)
    assert cli.base_mass == base_mass and cli.parts_mass == 2.5
    assert cli.spring_stiffness == 360000.0
    assert _node_params(line_file, namespace) == cli


def test_calibrate_output_loads_in_the_node_under_a_namespace(tmp_path):
    """calibrate --out must write a section that applies in any namespace (/**/...)."""
    from feeder_model.cli import main
    measured = tmp_path / "m.yaml"
    measured.write_text("natural_frequencies_hz: [7.9, 14.0, 51.0]\n")
    out = tmp_path / "cal.yaml"
    assert main(["calibrate", "bfv", "--measured", str(measured), "--out", str(out)]) == 0
    assert _node_params(out, "/line1/feeder_a") == load_parameters(out, node="/line1/feeder_a")
