"""feeder_model: the elastodynamic model of vibratory bowl feeders (Mucchi et al., 2013).

The core (this package, except :mod:`feeder_model.node`) is pure Python on numpy and scipy and
imports nothing from ROS.
"""

from .config_files import load_parameters, preset_names
from .errors import DriveCommandError, FeederConfigError, FeederModelError, SimulationError
from .model import FeederModel, load
from .outputs import Prediction, Sweep
from .parameters import PARAMETER_SPECS, FeederParameters, parameters_from_mapping

__version__ = "0.1.0"

__all__ = [
    "DriveCommandError", "FeederConfigError", "FeederModel", "FeederModelError",
    "FeederParameters", "PARAMETER_SPECS", "Prediction", "Sweep", "load", "load_parameters",
    "parameters_from_mapping", "preset_names", "SimulationError", "__version__",
]
