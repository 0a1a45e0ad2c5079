"""Monte Carlo tolerance study: the yield of a production of feeders and what fails.

Each build draws its parameters from the spec's distributions (seeded), is evaluated at the
operating point by the batched model (:mod:`feeder_model.batch`), and passes when it meets
every criterion. The builds are drawn and evaluated chunk by chunk (each task draws its own:
:func:`~feeder_model.studies.sampling.draw_chunk`), and each chunk's parameters and outputs
are stored as it comes back, so a study holds its builds' results (about
:data:`BYTES_PER_BUILD` bytes a build) and one chunk's work, never the whole draw at once.
The yield's 95 % interval is the Wilson score interval of the binomial proportion
(``scipy.stats.binomtest(...).proportion_ci(method="wilson")``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
import scipy.stats

from feeder_model.core.parameters import FeederParameters
from feeder_model.studies.errors import StudyError
from feeder_model.studies.evaluation import OUTPUT_UNITS, evaluate_builds
from feeder_model.studies.execution import Runner
from feeder_model.studies.sampling import blocks, distribution_summary, draw_chunk
from feeder_model.studies.spec import ToleranceSpec

#: Builds per task: large for the vectorized model, small with the (scalar) conveying solver
#: so that the workers share the load. Fixed, so results never depend on the worker count.
CHUNK = 65536
FEED_CHUNK = 16
#: The most builds of one study: every build's parameters and outputs are kept for the
#: percentiles, the CSV and the histograms (:data:`BYTES_PER_BUILD` each: ~1.5 GB here).
MAX_SAMPLES = 10 ** 7
#: Memory a build takes in the result with 3 toleranced parameters (bytes; measured by
#: tracemalloc in tests/test_studies_hardening.py): 3 parameters and 15 outputs of 8 bytes,
#: the pass and failure flags.
BYTES_PER_BUILD = 150
DEFAULT_SEED = 0
CI_METHOD = "wilson"
#: Outputs whose percentiles are reported.
PERCENTILE_OUTPUTS = ("natural_frequency_1", "natural_frequency_2", "natural_frequency_3",
                      "acceleration_bowl_vertical", "acceleration_bowl_tangential",
                      "floor_force_vertical", "floor_force_tangential", "magnet_force",
                      "feed_rate")


@dataclass(frozen=True, eq=False)
class ToleranceResult:
    """Outcome of a Monte Carlo tolerance study.

    Attributes
    ----------
    spec : ToleranceSpec
    seed : int
    samples : dict of ndarray
        The builds' parameters (n each).
    outputs : dict of ndarray
        Per build (see :data:`~feeder_model.studies.evaluation.OUTPUT_UNITS`; NaN outside
        the physical ranges).
    failed : dict of ndarray
        Per criterion, the builds that fail it (bool).
    passed : ndarray
        The builds that meet every criterion (bool).
    """

    spec: ToleranceSpec
    seed: int
    samples: dict
    outputs: dict
    failed: dict
    passed: np.ndarray

    @property
    def size(self) -> int:
        """Number of builds."""
        return self.passed.shape[0]

    @property
    def yield_(self) -> float:
        """Share of builds meeting every criterion."""
        return float(np.count_nonzero(self.passed)) / self.size

    @property
    def yield_ci(self) -> tuple:
        """95 % Wilson score interval of the yield."""
        ci = scipy.stats.binomtest(int(np.count_nonzero(self.passed)), self.size) \
            .proportion_ci(confidence_level=0.95, method=CI_METHOD)
        return float(ci.low), float(ci.high)

    @property
    def percentiles(self) -> dict:
        """``{output: {p5, p50, p95}}`` over the evaluated builds."""
        out = {}
        for key in PERCENTILE_OUTPUTS:
            values = self.outputs.get(key)
            if values is None:
                continue
            finite = values[np.isfinite(values)]
            if finite.size == 0:
                continue
            p5, p50, p95 = np.percentile(finite, [5.0, 50.0, 95.0])
            out[key] = {"p5": float(p5), "p50": float(p50), "p95": float(p95)}
        return out

    @property
    def retune_share(self) -> dict:
        """``{k: share}``: of the builds with mode 3 outside the window, the share that
        adding k springs (negative: removing) brings into it; {} without a window."""
        window = self.spec.criteria.mode3_window_hz
        if window is None:
            return {}
        outside = self.failed["mode3_window_hz"] & np.isfinite(self.outputs["natural_frequency_3"])
        total = int(np.count_nonzero(outside))
        out = {}
        for k in range(1, self.spec.retune_springs + 1):
            for change in (-k, k):
                mode3 = self.outputs[f"retune_mode3_{change:+d}"][outside]
                inside = (mode3 >= window[0]) & (mode3 <= window[1])
                out[f"{change:+d}"] = float(np.count_nonzero(inside)) / total if total else 0.0
        return dict(sorted(out.items(), key=lambda item: int(item[0])))

    def to_dict(self) -> dict:
        """The JSON of ``feeder-model tolerance --json``."""
        op = self.spec.operating_point
        return {
            "samples": self.size,
            "seed": self.seed,
            "yield": self.yield_,
            "yield_ci": list(self.yield_ci),
            "yield_ci_method": f"{CI_METHOD} score, 95 %",
            "failures": {k: float(np.count_nonzero(v)) / self.size
                         for k, v in self.failed.items()},
            "percentiles": self.percentiles,
            "retune_share": self.retune_share,
            "operating_point": {k: v for k, v in vars(op).items() if v is not None},
            "parameters": {name: distribution_summary(d) for name, d in self.spec.parameters},
            "units": {k: OUTPUT_UNITS[k] for k in self.percentiles},
        }


def failures(spec: ToleranceSpec, outputs: dict, evaluated: np.ndarray) -> dict:
    """Per criterion, the builds that fail it (a build not evaluated fails every one)."""
    c = spec.criteria
    out = {}
    if not evaluated.all():
        out["outside_physical_range"] = ~evaluated
    with np.errstate(invalid="ignore"):
        if c.mode3_window_hz is not None:
            f3 = outputs["natural_frequency_3"]
            out["mode3_window_hz"] = ~((f3 >= c.mode3_window_hz[0]) & (f3 <= c.mode3_window_hz[1]))
        for key, limit in c.max_floor_force:
            out[f"max_floor_force_n.{key}"] = ~(outputs[f"floor_force_{key}"] <= limit)
        for key, limit in c.min_acceleration:
            out[f"min_bowl_acceleration.{key}"] = ~(outputs[f"acceleration_{key}"] >= limit)
        if c.min_feed_rate is not None:
            out["min_feed_rate"] = ~(outputs["feed_rate"] >= c.min_feed_rate)
    return out


def check_samples(n) -> int:
    """A sample count in [1, :data:`MAX_SAMPLES`] (one line naming the limit and why)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise StudyError(f"--samples={n!r}: must be an integer in [1, {MAX_SAMPLES}]")
    if n > MAX_SAMPLES:
        raise StudyError(f"--samples={n!r}: at most {MAX_SAMPLES} builds (the study keeps "
                         f"each build's parameters and outputs, ~{BYTES_PER_BUILD} B a build: "
                         f"{n * BYTES_PER_BUILD / 1e9:.3g} GB for {n}); the yield's 95 % "
                         f"interval at {MAX_SAMPLES} builds is within +-0.031 %")
    return int(n)


def evaluate_chunk(block: tuple, *, base: FeederParameters, spec: ToleranceSpec, n: int,
                   seed: int, feed: bool, retune: int) -> dict:
    """One task: draw builds ``block = (start, size)`` of the n and evaluate them.

    Returns
    -------
    dict
        ``{"samples": {parameter: array}, "outputs": {output: array}}``.
    """
    start, size = block
    samples = draw_chunk(spec, n, seed, start, size)
    return {"samples": samples,
            "outputs": evaluate_builds(samples, base=base, spec=spec, feed=feed, retune=retune)}


class _Store:
    """The builds' parameters and outputs, filled chunk by chunk as the results arrive."""

    def __init__(self, n: int):
        self.n, self.samples, self.outputs = n, {}, {}

    def __call__(self, index: int, part: dict, size: int) -> None:
        start = index * size
        for target, values in ((self.samples, part["samples"]),
                               (self.outputs, part["outputs"])):
            for key, array in values.items():
                if key not in target:
                    target[key] = np.empty(self.n, dtype=np.asarray(array).dtype)
                target[key][start:start + len(array)] = array


def tolerance_study(base: FeederParameters, spec: ToleranceSpec, n: int,
                    seed: Optional[int] = None, runner: Optional[Runner] = None,
                    progress: Optional[Callable] = None) -> ToleranceResult:
    """Run a Monte Carlo tolerance study of n builds.

    Parameters
    ----------
    base : FeederParameters
        The nominal feeder.
    spec : ToleranceSpec
        Distributions, operating point, criteria.
    n : int
        Number of builds.
    seed : int, optional
        Default the spec's seed, else 0.
    runner : Runner, optional
        Where the chunks run (default: this process).
    progress : callable, optional
        ``progress(done_chunks, total_chunks)``.

    Raises
    ------
    StudyError
        For a bad sample count; FeederConfigError / ConveyingError for the model's inputs.
    """
    n = check_samples(n)
    if seed is None:
        seed = DEFAULT_SEED if spec.seed is None else spec.seed
    if spec.needs_feed_rate:
        from feeder_model.conveying.solver import track_parameters
        track_parameters(base)  # a missing track key is an error now, not in every task
    retune = spec.retune_springs if spec.criteria.mode3_window_hz is not None else 0
    task = functools.partial(evaluate_chunk, n=n, seed=seed, feed=spec.needs_feed_rate,
                             retune=retune)
    size = FEED_CHUNK if spec.needs_feed_rate else CHUNK
    runner = runner or Runner()
    store = _Store(n)
    runner.map(task, blocks(n, size), {"base": base, "spec": spec}, progress,
               collect=lambda index, part: store(index, part, size))
    samples, outputs = store.samples, store.outputs
    evaluated = np.isfinite(outputs["natural_frequency_3"])
    failed = failures(spec, outputs, evaluated)
    passed = np.ones(n, dtype=bool)
    for mask in failed.values():
        passed &= ~mask
    return ToleranceResult(spec, seed, samples, outputs, failed, passed)
