"""A line of feeders, for an apt ROS 2 Jazzy install (ros2 launch; not run by the pip tests).

    ros2 launch feeder_model feeder_line.launch.py                      # one process: feeder_line
    ros2 launch feeder_model feeder_line.launch.py mode:=nodes          # a process per feeder
    ros2 launch feeder_model feeder_line.launch.py managed:=true        # lifecycle nodes, brought
                                                                        # up by nav2's manager
    ros2 launch feeder_model feeder_line.launch.py params_file:=/path/line.yaml

The feeders are the sections ``/<namespace>/feeder_model_node`` of the params file (default
the package's config/line_example.yaml). With ``managed:=true`` the feeders are lifecycle nodes
and ``nav2_lifecycle_manager``'s ``lifecycle_manager`` configures and activates them in file
order (``autostart``), by their full names.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "feeder_model"
DEFAULT_PARAMS = os.path.join(get_package_share_directory(PACKAGE), "config",
                              "line_example.yaml")


def _feeders(params_file):
    """The feeder nodes' full names in the params file (as feeder_line reads them)."""
    from pathlib import Path

    from feeder_model.files.config_files import feeder_node_names, read_yaml
    return list(feeder_node_names(read_yaml(Path(params_file)), params_file))


def _truthy(text):
    return text.strip().lower() in ("1", "true", "yes", "on")


def _actions(context):
    params_file = LaunchConfiguration("params_file").perform(context)
    managed = _truthy(LaunchConfiguration("managed").perform(context))
    mode = LaunchConfiguration("mode").perform(context)
    names = _feeders(params_file)
    if mode == "line":
        options = ["--managed"] if managed else []
        # No name=/namespace=: launch_ros would add -r __node:=/__ns:=, which would rename
        # every feeder of the process (feeder_line refuses them).
        actions = [Node(package=PACKAGE, executable="feeder_line", arguments=options,
                        parameters=[params_file], output="screen")]
    elif mode == "nodes":
        executable = "feeder_model_managed_node" if managed else "feeder_model_node"
        actions = [Node(package=PACKAGE, executable=executable, name="feeder_model_node",
                        namespace=name.rsplit("/", 1)[0], parameters=[params_file],
                        output="screen")
                   for name in names]
    else:
        raise RuntimeError(f"mode:={mode}: expected 'line' or 'nodes'")
    if managed:
        actions.append(Node(package="nav2_lifecycle_manager", executable="lifecycle_manager",
                            name="lifecycle_manager_feeders", output="screen",
                            parameters=[{"node_names": names, "autostart": True,
                                         "bond_timeout": 0.0}]))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=DEFAULT_PARAMS,
                              description="params file with one /<ns>/feeder_model_node "
                                          "section per feeder"),
        DeclareLaunchArgument("managed", default_value="false",
                              description="lifecycle nodes brought up by nav2's "
                                          "lifecycle_manager"),
        DeclareLaunchArgument("mode", default_value="line",
                              description="line: one feeder_line process; nodes: a process "
                                          "per feeder"),
        OpaqueFunction(function=_actions),
    ])
