"""feeder_model: the elastodynamic model of vibratory bowl feeders (Mucchi et al., 2013).

Laid out by concern, in layers that import only downwards (``core`` at the bottom, the rclpy
front ends of ``ros`` at the top); everything outside ``feeder_model.ros`` is pure Python on
numpy and scipy and imports nothing from ROS.

The names below are loaded when first used (:pep:`562`, as scipy loads its subpackages):
``import feeder_model`` costs nothing, so that a node executable can install its Ctrl-C
handler before numpy and scipy load (:mod:`feeder_model.ros.executables`), and a command
that needs no model does not pay for one. ``feeder_model.<subpackage>`` works after a bare
``import feeder_model`` for the same reason.
"""

import importlib

__version__ = "0.1.0"

#: Each public name of the face and the module it comes from.
_SOURCES = {
    "DriveCommandError": "feeder_model.core.errors",
    "FeederConfigError": "feeder_model.core.errors",
    "FeederModelError": "feeder_model.core.errors",
    "SimulationError": "feeder_model.core.errors",
    "Prediction": "feeder_model.core.outputs",
    "Sweep": "feeder_model.core.outputs",
    "PARAMETER_SPECS": "feeder_model.core.parameters",
    "FeederParameters": "feeder_model.core.parameters",
    "parameters_from_mapping": "feeder_model.core.parameters",
    "load_parameters": "feeder_model.files.config_files",
    "preset_names": "feeder_model.files.config_files",
    "FeederModel": "feeder_model.model",
    "load": "feeder_model.model",
}

#: The subpackages and modules reachable as attributes after ``import feeder_model``.
_SUBMODULES = frozenset({
    "analysis", "assembly", "batch", "bowl", "cli", "control", "conveying", "core",
    "dynamics", "electromagnet", "files", "measurement", "model", "model_bowl", "plant", "ros",
    "sensing", "service", "station", "studies", "view",
})

__all__ = [
    "DriveCommandError", "FeederConfigError", "FeederModel", "FeederModelError",
    "FeederParameters", "PARAMETER_SPECS", "Prediction", "Sweep", "load", "load_parameters",
    "parameters_from_mapping", "preset_names", "SimulationError", "__version__",
]


def __getattr__(name: str):
    """A public name (imported from its module on first use) or a submodule."""
    if name in _SOURCES:
        value = getattr(importlib.import_module(_SOURCES[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | _SUBMODULES)
