"""Production tolerance studies: Monte Carlo yield, global sensitivity, spring re-tuning.

A maker's questions about a family of feeders built by the hundred, answered on the batched
model (:mod:`feeder_model.batch`): what share of builds works at the drive
(:func:`~feeder_model.studies.montecarlo.tolerance_study`), which tolerance matters most
(:func:`~feeder_model.studies.sobol.global_sensitivity`, Sobol indices with SALib), and how
many springs a given build needs (:func:`~feeder_model.studies.retune.retune`). The chunks of
a study run in this process or on a Dask cluster (:mod:`feeder_model.studies.execution`).
"""

from feeder_model.studies.errors import StudyError
from feeder_model.studies.evaluation import evaluate_builds
from feeder_model.studies.execution import runner
from feeder_model.studies.montecarlo import check_samples, tolerance_study
from feeder_model.studies.reports import plot_histograms, write_csv
from feeder_model.studies.sampling import draw_chunk
from feeder_model.studies.sobol import (check_base_samples, global_sensitivity, has_track,
                                        sobol_indices)
from feeder_model.studies.spec import load_spec, parse_spec

__all__ = ["check_base_samples", "check_samples", "draw_chunk", "evaluate_builds",
           "global_sensitivity", "has_track", "load_spec", "parse_spec", "plot_histograms",
           "runner", "sobol_indices", "StudyError", "tolerance_study", "write_csv"]
