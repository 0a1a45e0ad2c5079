"""The linear 3-DOF model's core: parameters, matrices (eq. 12, 18), the modal basis, outputs.

Imports nothing else of the package (checked by the import-linter contract in the tests).
"""

from feeder_model.core.constants import STANDARD_GRAVITY
from feeder_model.core.drive import (MAX_FREQUENCY_HZ, MAX_MAGNET_FORCE_N, MIN_FREQUENCY_HZ,
                                     MIN_MAGNET_FORCE_N, check_frequencies, check_frequency,
                                     check_magnet_force)
from feeder_model.core.errors import (ConveyingError, DriveCommandError, FeederConfigError,
                                      FeederModelError, SimulationError)
from feeder_model.core.matrices import (COORDINATE_UNITS, COORDINATES, constraint_coefficient,
                                        dependent_twist_map, excitation_per_newton, mass_matrix,
                                        stiffness_matrix)
from feeder_model.core.modal import compute_modal_basis, ModalBasis
from feeder_model.core.monitoring import resonance_margin, ResonanceMargin, validity_note
from feeder_model.core.node_settings import (NODE_SETTING_DEFAULTS, NODE_SETTING_NAMES,
                                             NODE_SETTING_SPECS, NodeSettings)
from feeder_model.core.outputs import (ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS,
                                       FLOOR_FORCE_UNITS, OutputGeometry, Prediction, Sweep)
from feeder_model.core.parameters import (COIL_KEYS, PARAMETER_SPECS, SINGULAR_ANGLE_MARGIN_DEG,
                                          SPECS_BY_NAME, FeederParameters, parameters_from_mapping,
                                          ParameterSpec, unknown_key_error, validate_value)
from feeder_model.core.status import Finding, Level, merge_findings, Status
from feeder_model.core.typed_settings import is_number, setting_names, unknown_setting_error

__all__ = ["ACCELERATION_KEYS", "ACCELERATION_UNITS", "check_frequencies", "check_frequency",
           "check_magnet_force", "COIL_KEYS", "compute_modal_basis", "constraint_coefficient",
           "ConveyingError", "COORDINATE_UNITS", "COORDINATES", "dependent_twist_map",
           "DriveCommandError", "excitation_per_newton", "FeederConfigError", "FeederModelError",
           "FeederParameters", "Finding", "FLOOR_FORCE_KEYS", "FLOOR_FORCE_UNITS", "is_number",
           "Level", "mass_matrix", "MAX_FREQUENCY_HZ", "MAX_MAGNET_FORCE_N", "merge_findings",
           "MIN_FREQUENCY_HZ", "MIN_MAGNET_FORCE_N", "ModalBasis", "NODE_SETTING_DEFAULTS",
           "NODE_SETTING_NAMES", "NODE_SETTING_SPECS", "NodeSettings", "OutputGeometry",
           "PARAMETER_SPECS", "parameters_from_mapping", "ParameterSpec", "Prediction",
           "resonance_margin", "ResonanceMargin", "setting_names", "SimulationError",
           "SINGULAR_ANGLE_MARGIN_DEG", "SPECS_BY_NAME", "STANDARD_GRAVITY", "Status",
           "stiffness_matrix", "Sweep", "unknown_key_error", "unknown_setting_error",
           "validate_value", "validity_note"]
