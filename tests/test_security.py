"""The node reads only the params file it is given (checked with strace on the real process)."""

import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

from ros_support import Recorder, RosHarness, next_domain_id, node_command  # noqa: I100

from feeder_model.files.config_files import resolve_config  # noqa: E402
from geometry_msgs.msg import AccelStamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

pytestmark = [pytest.mark.ros,
              pytest.mark.skipif(shutil.which("strace") is None, reason="strace not installed")]


def _children(pid):
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(p) for p in path.read_text().split()] if path.exists() else []


def test_node_opens_no_yaml_but_its_params_file(tmp_path):
    params = tmp_path / "line1_feeder_a.yaml"
    params.write_text(resolve_config("bft").read_text())
    decoy = tmp_path / "decoy"
    decoy.mkdir()
    (decoy / "bfv.yaml").write_text("not: read\n")
    trace = tmp_path / "trace.txt"
    domain = next_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               FEEDER_MODEL_CONFIG_DIR=str(decoy))
    proc = subprocess.Popen(["strace", "-f", "-qq", "-e", "trace=open,openat,openat2", "-o",
                             str(trace), *node_command(), "--ros-args", "--params-file",
                             str(params), "-r", "__ns:=/sec"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ros = RosHarness(domain_id=domain)
    try:
        client = ros.client()
        bowl = Recorder(client, AccelStamped, "/sec/prediction/bowl_acceleration")
        pub = client.create_publisher(Float64, "/sec/drive/frequency", 10)
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 60.0)
        # Discovery matches the two sides one at a time (slower still under strace): a single
        # command sent as soon as the node is seen can be lost, so resend until answered.
        for _ in range(40):
            pub.publish(Float64(data=49.3))
            if ros.spin_until(lambda: len(bowl) >= 1, 0.5):
                break
        assert len(bowl) >= 1
    finally:
        ros.close()
        for child in _children(proc.pid):
            os.kill(child, signal.SIGINT)
        try:
            proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
    opened = set(re.findall(r'open(?:at2?)?\(.*?"([^"]+)"', trace.read_text()))
    yaml_files = {p for p in opened if p.endswith((".yaml", ".yml"))}
    assert yaml_files == {str(params)}, yaml_files
    assert not any(p.startswith(str(decoy)) for p in opened)
