"""The launch files, checked statically: ``launch`` and ``launch_ros`` are not installable as
wheels here, so they are never run by these tests (see the README). Every executable, package
and params file they name must exist in the package, and setup.py must install them."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILES = sorted((ROOT / "launch").glob("*.launch.py"))
#: Packages a launch file may name besides this one (apt: ros-jazzy-navigation2).
EXTERNAL = {"nav2_lifecycle_manager": {"lifecycle_manager"}}


def console_scripts():
    text = (ROOT / "setup.py").read_text()
    return set(re.findall(r'"([\w-]+) = feeder_model[\w.]*:\w+"', text))


def constants(tree):
    """Module- and function-level ``NAME = "literal"`` assignments."""
    return {t.id: n.value.value for n in ast.walk(tree)
            if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)
            for t in n.targets if isinstance(t, ast.Name)}


def node_calls(path):
    """(package, executable) of every launch_ros Node(...) call, names resolved."""
    tree = ast.parse(path.read_text(), str(path))
    names = constants(tree)
    calls = []
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", None) == "Node":
            kw = {k.arg: k.value for k in call.keywords}

            def value(node):
                if isinstance(node, ast.Constant):
                    return {node.value}
                if isinstance(node, ast.Name):
                    return {names[node.id]}
                if isinstance(node, ast.IfExp):  # a if c else b
                    return value(node.body) | value(node.orelse)
                raise AssertionError(f"{path.name}: cannot resolve {ast.dump(node)}")
            if isinstance(kw["executable"], ast.Name) and kw["executable"].id not in names:
                # executable chosen in the function: the literals assigned to that name
                target = kw["executable"].id
                execs = set().union(*(value(a.value) for a in ast.walk(tree)
                                      if isinstance(a, ast.Assign)
                                      and any(getattr(t, "id", None) == target
                                              for t in a.targets)))
            else:
                execs = value(kw["executable"])
            for package in value(kw["package"]):
                calls.extend((package, e) for e in execs)
    return tree, calls


def test_there_is_a_line_launch_file():
    assert [p.name for p in LAUNCH_FILES] == ["feeder_line.launch.py"]


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_every_executable_and_package_exists(path):
    """Catches a launch file that names an executable the package does not install (a typo,
    a renamed console script) or a package outside this one and nav2's lifecycle manager."""
    _, calls = node_calls(path)
    ours = {e for p, e in calls if p == "feeder_model"}
    assert ours == {"feeder_line", "feeder_model_node", "feeder_model_managed_node"}
    assert ours <= console_scripts()
    for package, executable in calls:
        assert package == "feeder_model" or executable in EXTERNAL.get(package, ()), \
            (package, executable)


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_params_files_exist_and_define_feeders(path):
    """Catches a default params file that is missing from config/ (so not installed) or has no
    /<ns>/feeder_model_node section for the line."""
    from feeder_model.files.config_files import feeder_node_names, read_yaml
    yamls = {v for v in constants(ast.parse(path.read_text())).values()
             if isinstance(v, str) and v.endswith(".yaml")}
    yamls |= set(re.findall(r'"([\w.-]+\.yaml)"', path.read_text()))
    assert yamls == {"line_example.yaml"}
    for name in yamls:
        config = ROOT / "config" / name
        assert config.is_file()
        assert len(feeder_node_names(read_yaml(config))) >= 2


def test_setup_installs_launch_files_and_depends_on_lifecycle_msgs():
    """Catches launch files left out of share/feeder_model/launch (ros2 launch would not find
    them) and a managed node without lifecycle_msgs among its run dependencies."""
    setup = (ROOT / "setup.py").read_text()
    assert '(f"share/{PACKAGE}/launch", sorted(glob("launch/*.py")))' in setup
    assert "<exec_depend>lifecycle_msgs</exec_depend>" in (ROOT / "package.xml").read_text()
    for path in LAUNCH_FILES:
        compile(path.read_text(), str(path), "exec")
        tree = ast.parse(path.read_text())
        assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
                   for n in tree.body)


def test_line_launch_passes_no_name_or_namespace_to_feeder_line():
    """Catches name=/namespace= on the feeder_line action: launch_ros turns them into
    -r __node:=/__ns:= remaps, which would rename every feeder in the process."""
    tree = ast.parse(LAUNCH_FILES[0].read_text())
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", None) == "Node":
            kw = {k.arg: k.value for k in call.keywords}
            if isinstance(kw["executable"], ast.Constant) \
                    and kw["executable"].value == "feeder_line":
                assert not {"name", "namespace"} & set(kw)
