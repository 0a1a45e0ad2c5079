"""The console scripts of the node executables: Ctrl-C recorded from their first instant.

Each is its module's ``main`` run inside :func:`feeder_model.ros.sigint.deferred_sigint`,
entered before the module (rclpy, numpy, scipy, the model: about a second) is imported. A
Ctrl-C while an executable starts then ends it with exit status 0 once its nodes are built,
not with a KeyboardInterrupt traceback from whichever import it landed in. This module imports
nothing heavy; ``feeder_model``'s face loads its names on first use.
"""
from __future__ import annotations

import importlib

from feeder_model.ros.sigint import deferred_sigint


def _executable(module_name: str):
    """The console script that runs ``module_name``'s ``main()`` with Ctrl-C deferred."""
    def run() -> int:
        with deferred_sigint():
            return importlib.import_module(module_name).main()
    run.__doc__ = f"``{module_name}.main()`` with Ctrl-C recorded from the start."
    return run


feeder_model_node = _executable("feeder_model.ros.node")
feeder_model_managed_node = _executable("feeder_model.ros.managed_node")
feeder_line = _executable("feeder_model.ros.line")
feeder_sim_node = _executable("feeder_model.ros.sim_node")
feeder_controller_node = _executable("feeder_model.ros.controller_node")
feeder_accelerometer_node = _executable("feeder_model.ros.accelerometer_node")
feeder_assembly_node = _executable("feeder_model.ros.sim_assembly")
feeder_view_node = _executable("feeder_model.ros.view_node")
