"""Design and analysis toolkit on the feeder model (offline; no ROS, matplotlib only for plots).

One module per job, each returning frozen dataclasses with ``to_dict()`` (SI, zero-to-peak
unless a key ends in ``_pp``):

================  =====================================================================
:mod:`.sweep`         frequency sweeps, CSV (:func:`run_sweep`)
:mod:`.validation`    the paper's Tables 4-6, floor forces, design studies (:func:`validate`)
:mod:`.compare`       design what-ifs, baseline vs modified (:func:`compare`)
:mod:`.studies`       the paper's two BFV design studies (:func:`paper_study`)
:mod:`.sensitivity`   normalized sensitivities d ln y / d ln p (:func:`sensitivity`)
:mod:`.tuning`        drive frequency and magnet force for a target (:func:`tune`)
:mod:`.calibration`   least-squares fit to measurements (:func:`calibrate`)
:mod:`.measured`      the measured-data file format (:func:`read_measured`)
:mod:`.impact`        mount stiffness from impact tests (:func:`impact_stiffness`)
:mod:`.frf`           point inertances and the FRF-sum of the paper's Fig. 4
:mod:`.param_files`   writing ROS 2 params files
:mod:`.plots`         PNG figures (imports matplotlib lazily)
================  =====================================================================
"""

from .calibration import CalibrationResult, calibrate
from .compare import Comparison, apply_changes, compare, compare_changes
from .errors import AnalysisError
from .frf import frf_sum, point_inertance
from .impact import ImpactStiffness, impact_stiffness, single_dof_stiffness
from .measured import Observation, parse_measured, read_measured
from .quantities import OperatingPoint, operating_point
from .sensitivity import SensitivityResult, sensitivity
from .studies import DesignStudy, paper_study
from .sweep import SweepResult, frequency_grid, run_sweep
from .tuning import TuningResult, tune
from .validation import ValidationReport, validate

__all__ = [
    "AnalysisError", "CalibrationResult", "Comparison", "DesignStudy", "ImpactStiffness",
    "Observation", "OperatingPoint", "SensitivityResult", "SweepResult", "TuningResult",
    "ValidationReport", "apply_changes", "calibrate", "compare", "compare_changes",
    "frequency_grid", "frf_sum", "impact_stiffness", "operating_point", "paper_study",
    "parse_measured", "point_inertance", "read_measured", "run_sweep", "sensitivity",
    "single_dof_stiffness", "tune", "validate",
]
