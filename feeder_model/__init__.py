"""feeder_model: the elastodynamic model of vibratory bowl feeders (Mucchi et al., 2013).

Laid out by concern, in layers that import only downwards (``core`` at the bottom, the rclpy
front ends of ``ros`` at the top); everything outside ``feeder_model.ros`` is pure Python on
numpy and scipy and imports nothing from ROS.
"""

from feeder_model.core.errors import (DriveCommandError, FeederConfigError, FeederModelError,
                                      SimulationError)
from feeder_model.core.outputs import Prediction, Sweep
from feeder_model.core.parameters import PARAMETER_SPECS, FeederParameters, parameters_from_mapping
from feeder_model.files.config_files import load_parameters, preset_names
from feeder_model.model import FeederModel, load

__version__ = "0.1.0"

__all__ = [
    "DriveCommandError", "FeederConfigError", "FeederModel", "FeederModelError",
    "FeederParameters", "PARAMETER_SPECS", "Prediction", "Sweep", "load", "load_parameters",
    "parameters_from_mapping", "preset_names", "SimulationError", "__version__",
]
