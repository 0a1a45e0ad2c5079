"""The core imports nothing from ROS: it works with rclpy made unimportable."""

import subprocess
import sys
import textwrap

# The rclpy front ends and their translation layers; everything else is the core.
ROS_FRONT_ENDS = {"feeder_model.node", "feeder_model.demo_client", "feeder_model.ros_interface",
                  "feeder_model.ros_parameters", "feeder_model.managed_node",
                  "feeder_model.line", "feeder_model.sim_node", "feeder_model.controller_node"}

SCRIPT = textwrap.dedent("""
    import importlib, pkgutil, sys
    ROS = ("rclpy", "rcl_interfaces", "std_msgs", "geometry_msgs", "diagnostic_msgs",
           "builtin_interfaces", "ament_index_python")
    for name in ROS:
        sys.modules[name] = None  # any import of it raises ImportError
    import feeder_model
    core = sorted(m.name for m in pkgutil.walk_packages(feeder_model.__path__, "feeder_model.")
                  if m.name not in {front_ends!r} and not m.name.endswith(".__main__"))
    for name in core:
        importlib.import_module(name)
    loaded = [m for m in sys.modules if m.split(".")[0] in ROS and sys.modules[m] is not None]
    assert not loaded, loaded
    model = feeder_model.load("bft")
    assert round(model.natural_frequencies[2], 1) == 52.6
    from feeder_model.cli import main
    assert main(["modes", "bfv", "--json"]) == 0
    print("CORE-OK", len(core))
""").format(front_ends=ROS_FRONT_ENDS)


def test_every_core_module_imports_and_runs_without_ros():
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    count = int(proc.stdout.strip().splitlines()[-1].split()[1])
    assert count >= 10  # parameters, model, modal, matrices, outputs, cli, ...
