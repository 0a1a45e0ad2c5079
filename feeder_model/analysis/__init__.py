"""Design and analysis toolkit on the feeder model (offline; no ROS, matplotlib only for plots).

One module per job, each returning frozen dataclasses with ``to_dict()`` (SI, zero-to-peak
unless a key ends in ``_pp``):

====================  =====================================================================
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
====================  =====================================================================
"""

from feeder_model.analysis.calibration import CalibrationResult, calibrate
from feeder_model.analysis.compare import Comparison, apply_changes, compare, compare_changes
from feeder_model.analysis.errors import AnalysisError
from feeder_model.analysis.frf import frf_sum, point_inertance
from feeder_model.analysis.impact import ImpactStiffness, impact_stiffness, single_dof_stiffness
from feeder_model.analysis.measured import Observation, parse_measured, read_measured
from feeder_model.analysis.quantities import OperatingPoint, operating_point
from feeder_model.analysis.sensitivity import SensitivityResult, sensitivity
from feeder_model.analysis.studies import DesignStudy, paper_study
from feeder_model.analysis.sweep import SweepResult, frequency_grid, run_sweep
from feeder_model.analysis.tuning import TuningResult, tune
from feeder_model.analysis.validation import ValidationReport, validate

__all__ = [
    "AnalysisError", "CalibrationResult", "Comparison", "DesignStudy", "ImpactStiffness",
    "Observation", "OperatingPoint", "SensitivityResult", "SweepResult", "TuningResult",
    "ValidationReport", "apply_changes", "calibrate", "compare", "compare_changes",
    "frequency_grid", "frf_sum", "impact_stiffness", "operating_point", "paper_study",
    "parse_measured", "point_inertance", "read_measured", "run_sweep", "sensitivity",
    "single_dof_stiffness", "tune", "validate",
]
