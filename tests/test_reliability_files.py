"""Bad parameter files: the CLI exits 2 with one clear line, the node refuses to start with a
clear log line and a non-zero exit, and neither prints a traceback."""

import subprocess
import sys

import pytest

from feeder_model.files.config_files import resolve_config

BFV_TEXT = resolve_config("bfv").read_text()

CASES = {
    "malformed-yaml": ("feeder_model_node:\n  ros__parameters: {base_mass: [1, 2\n",
                       "malformed YAML", "parse"),
    "empty-file": ("", "empty", "architecture"),
    "other-node": (BFV_TEXT.replace("/**/feeder_model_node:", "conveyor_node:"),
                   "no parameters for node /feeder_model_node", "architecture"),
    "not-a-mapping": ("- 1\n- 2\n", "expected a mapping", "parse"),
    "wrong-type": (BFV_TEXT.replace("base_mass: 39.0", "base_mass: heavy"), "base_mass",
                   "base_mass"),
}


def write_case(tmp_path, name):
    path = tmp_path / f"{name}.yaml"
    path.write_text(CASES[name][0])
    return path


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_cli_exits_2_with_one_line(tmp_path, name):
    path = write_case(tmp_path, name)
    proc = subprocess.run([sys.executable, "-m", "feeder_model.cli", "modes", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.startswith("feeder-model: error: ")
    assert CASES[name][1] in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("target, message", [("missing", "no such file"),
                                             ("directory", "is a directory")])
def test_cli_missing_file_and_directory(tmp_path, target, message):
    path = tmp_path / "absent.yaml" if target == "missing" else tmp_path
    proc = subprocess.run([sys.executable, "-m", "feeder_model.cli", "predict", str(path),
                           "--frequency", "49"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


@pytest.mark.ros
@pytest.mark.parametrize("name", sorted(CASES))
def test_node_refuses_to_start(tmp_path, name):
    from ros_support import NodeProcess, next_domain_id
    path = write_case(tmp_path, name)
    status, out, err = NodeProcess(next_domain_id(), params_file=path).wait()
    assert status != 0
    assert CASES[name][2] in err + out
    assert "Traceback" not in err + out


@pytest.mark.ros
@pytest.mark.parametrize("target", ["missing", "directory"])
def test_node_refuses_a_missing_file_or_a_directory(tmp_path, target):
    from ros_support import NodeProcess, next_domain_id
    path = tmp_path / "absent.yaml" if target == "missing" else tmp_path
    status, out, err = NodeProcess(next_domain_id(), params_file=path).wait()
    assert status != 0 and "Traceback" not in err + out
    assert "cannot start ROS" in err and str(path) in err
