"""The package as an ament_python package: colcon build, the install space, colcon test."""

import os
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COLCON = shutil.which("colcon", path=os.path.dirname(sys.executable)) or shutil.which("colcon")
INSIDE = os.environ.get("FEEDER_MODEL_INSIDE_COLCON_TEST") == "1"

pytestmark = [
    pytest.mark.ros,
    pytest.mark.skipif(INSIDE, reason="this test runs colcon test itself"),
    pytest.mark.skipif(COLCON is None and os.environ.get("FEEDER_MODEL_REQUIRE_ROS") != "1",
                       reason="colcon not installed"),
]

IGNORE = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "__pycache__",
                                "*.egg-info", ".pytest_cache", ".hypothesis", "out")


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp("colcon_ws")
    shutil.copytree(ROOT, ws / "src" / "feeder_model", ignore=IGNORE)
    build = subprocess.run([COLCON, "build", "--event-handlers", "console_direct+"], cwd=ws,
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    return ws


def sourced(ws, command):
    """Run a shell command with the install space sourced, as a ROS user would."""
    return ["bash", "-c", f"source {ws}/install/setup.bash && {command}"]


def test_colcon_build_installs_executables_configs_and_index(workspace):
    prefix = workspace / "install" / "feeder_model"
    assert (prefix / "lib" / "feeder_model" / "feeder_model_node").is_file()
    assert (prefix / "lib" / "feeder_model" / "feeder-model").is_file()
    assert (prefix / "share" / "feeder_model" / "package.xml").is_file()
    assert (prefix / "share" / "feeder_model" / "config" / "bfv.yaml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages"
            / "feeder_model").is_file()


def test_install_space_imports_the_installed_copy_and_finds_presets(workspace):
    out = subprocess.run(sourced(workspace, "cd / && python3 -c 'import feeder_model, "
                                            "feeder_model.files.config_files as c; "
                                            "print(feeder_model.__file__); "
                                            "print(c.resolve_config(\"bfv\"))'"),
                         capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, PATH=f"{os.path.dirname(sys.executable)}:"
                                                   f"{os.environ['PATH']}"))
    assert out.returncode == 0, out.stderr
    module, preset = out.stdout.split()
    assert module.startswith(str(workspace / "install"))
    assert preset.startswith(str(workspace / "install" / "feeder_model" / "share"))


def test_installed_node_runs_like_ros2_run(workspace):
    from ros_support import next_domain_id
    prefix = workspace / "install" / "feeder_model"
    domain = next_domain_id()
    command = (f"exec {prefix}/lib/feeder_model/feeder_model_node --ros-args "
               f"--params-file {prefix}/share/feeder_model/config/bfv.yaml")
    proc = subprocess.Popen(sourced(workspace, command), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain),
                                     ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    try:
        deadline = time.monotonic() + 20
        log = ""
        while time.monotonic() < deadline and "waiting for drive/frequency" not in log:
            time.sleep(0.2)
            if proc.poll() is not None:
                break
            # rclpy logs to stderr; read what is there without blocking for long
            ready, _, _ = select.select([proc.stderr], [], [], 0.1)
            if ready:
                log += proc.stderr.readline()
        assert "natural frequencies 8.05, 14.14, 52.03 Hz" in log, log
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    assert "Traceback" not in err


#: What colcon's pytest step runs by default: the paper's reproduction, the params files and
#: presets as the install space finds them. The rest of the suite already
#: ran against the same code in this session; ``--colcon-full`` runs every non-DDS test under
#: colcon as well (as an apt ROS user's bare ``colcon test`` does; it doubles the suite's time).
COLCON_SUBSET = ("tests/test_model_paper.py", "tests/test_config_files.py")


def test_colcon_test_passes(workspace, request):
    env = dict(os.environ, FEEDER_MODEL_INSIDE_COLCON_TEST="1")
    # The package's own tests under colcon's pytest step, as an apt ROS user runs them. The
    # DDS tests (marker ros) already ran in this suite against the same code.
    subset = () if request.config.getoption("--colcon-full") else COLCON_SUBSET
    result = subprocess.run([COLCON, "test", "--return-code-on-test-failure",
                             "--event-handlers", "console_direct+",
                             "--pytest-args", "-m", "not ros", "-q", *subset],
                            cwd=workspace, capture_output=True, text=True, timeout=1200, env=env)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert " passed" in result.stdout
    summary = subprocess.run([COLCON, "test-result", "--all"], cwd=workspace,
                             capture_output=True, text=True, timeout=60)
    assert "0 errors, 0 failures" in summary.stdout, summary.stdout
