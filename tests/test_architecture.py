"""The package's layers and the ROS boundary, as import-linter contracts (``.importlinter``).

The contracts replace hand-written import checks: ``layers`` (ros -> cli -> analysis, service
-> control -> model -> conveying, dynamics -> files -> core, each importing only downwards) and
``forbidden`` (nothing outside ``feeder_model.ros`` imports rclpy or a message package). The
second test plants the bugs the contracts exist for in a copy of the package and shows that
``lint-imports`` then fails, naming the contract and the offending import.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def lint(package_parent: Path) -> subprocess.CompletedProcess:
    """Run lint-imports with the project's contracts on the package found in *package_parent*.
    A missing import-linter fails (it is in the ``test`` extra): a skip would let the layers
    go unchecked on a machine set up by hand."""
    assert LINT.exists(), f"{LINT}: import-linter not installed (pip install -e .[test])"
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    return subprocess.run([str(LINT), "--no-cache", str(ROOT / ".importlinter")],
                          cwd=package_parent, env=env, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.slow
def test_the_package_keeps_its_layers_and_the_ros_boundary():
    # Bug caught: any upward import (e.g. core importing the model facade, the service
    # importing a ROS front end) or an rclpy import outside feeder_model.ros.
    proc = lint(ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 kept, 0 broken" in proc.stdout


LAYERS = "Layers"
NO_ROS = "Only feeder_model.ros imports rclpy"


@pytest.mark.slow
@pytest.mark.parametrize("module, planted, contracts", [
    # core reaching up to the facade: the layers contract must break
    ("core/constants.py", "import feeder_model.model", {LAYERS}),
    # the service importing a front end: upward, and through it std_msgs reaches the service
    ("service/feeder_service.py", "from feeder_model.ros import node", {LAYERS, NO_ROS}),
    # conveying importing the time domain: siblings of one layer are independent
    ("conveying/track.py", "import feeder_model.dynamics.waveforms", {LAYERS}),
    # rclpy in the pure-Python controller: only the forbidden contract breaks
    ("control/controller.py", "import rclpy", {NO_ROS}),
])
def test_a_planted_import_breaks_its_contract(tmp_path, module, planted, contracts):
    copy = tmp_path / "feeder_model"
    shutil.copytree(ROOT / "feeder_model", copy,
                    ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / module
    target.write_text(target.read_text(encoding="utf-8") + f"\n{planted}  # planted\n",
                      encoding="utf-8")
    proc = lint(tmp_path)
    assert proc.returncode == 1, proc.stdout
    broken = {name for name in (LAYERS, NO_ROS) for line in proc.stdout.splitlines()
              if line.startswith(name) and line.endswith("BROKEN")}
    assert broken == contracts, proc.stdout
    assert f"{len(contracts)} broken" in proc.stdout
