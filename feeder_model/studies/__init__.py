"""Production tolerance studies: Monte Carlo yield, global sensitivity, spring re-tuning.

A maker's questions about a family of feeders built by the hundred, answered on the batched
model (:mod:`feeder_model.batch`): what share of builds works at the drive
(:func:`~feeder_model.studies.montecarlo.tolerance_study`), which tolerance matters most
(:func:`~feeder_model.studies.sobol.global_sensitivity`, Sobol indices with SALib), and how
many springs a given build needs (:func:`~feeder_model.studies.retune.retune`). The chunks of
a study run in this process or on a Dask cluster (:mod:`feeder_model.studies.execution`).
"""
