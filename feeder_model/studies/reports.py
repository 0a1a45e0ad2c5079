"""Files of a tolerance study: the histograms (PNG) and one CSV row per build.

matplotlib is imported inside :func:`plot_histograms` only (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from feeder_model.studies.errors import StudyError
from feeder_model.studies.evaluation import OUTPUT_UNITS
from feeder_model.studies.montecarlo import ToleranceResult

#: Histogram panels: output, label, and the criterion limits drawn on it.
_PANELS = (("natural_frequency_3", "mode 3 [Hz]"),
           ("acceleration_bowl_vertical", "bowl vertical acceleration [m/s^2]"),
           ("acceleration_bowl_tangential", "bowl tangential acceleration [m/s^2]"),
           ("floor_force_vertical", "vertical floor force [N]"),
           ("floor_force_tangential", "tangential floor force [N]"),
           ("feed_rate", "feed rate [parts/min]"))


def _limits(result: ToleranceResult, key: str) -> list:
    c = result.spec.criteria
    if key == "natural_frequency_3" and c.mode3_window_hz is not None:
        return list(c.mode3_window_hz)
    if key.startswith("floor_force_"):
        return [v for k, v in c.max_floor_force if f"floor_force_{k}" == key]
    if key.startswith("acceleration_"):
        return [v for k, v in c.min_acceleration if f"acceleration_{k}" == key]
    if key == "feed_rate" and c.min_feed_rate is not None:
        return [c.min_feed_rate]
    return []


def _write_error(path, exc) -> StudyError:
    return StudyError(f"{path}: cannot write: {exc.strerror or exc}")


def plot_histograms(result: ToleranceResult, path, title: str = "") -> Path:
    """Histograms of mode 3, the bowl accelerations, the floor forces (and the feed rate) of
    the builds, passing builds and failing ones stacked, criteria limits dashed."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    panels = [(k, label) for k, label in _PANELS if k in result.outputs]
    cols = 3
    rows = (len(panels) + cols - 1) // cols
    fig = Figure(figsize=(12.0, 3.6 * rows), dpi=100)
    FigureCanvasAgg(fig)
    low, high = result.yield_ci
    fig.suptitle(f"{title}{': ' if title else ''}{result.size} builds, yield "
                 f"{100 * result.yield_:.1f} % (95 % CI {100 * low:.1f}-{100 * high:.1f} %)")
    for i, (key, label) in enumerate(panels):
        axes = fig.add_subplot(rows, cols, i + 1)
        values = result.outputs[key]
        finite = np.isfinite(values)
        edges = np.histogram_bin_edges(values[finite], bins=60)
        axes.hist([values[finite & result.passed], values[finite & ~result.passed]], bins=edges,
                  stacked=True, color=["tab:green", "tab:red"], label=["pass", "fail"])
        for limit in _limits(result, key):
            axes.axvline(limit, color="black", linestyle="--", linewidth=1.0)
        axes.set_xlabel(label)
        axes.set_ylabel("builds")
        if i == 0:
            axes.legend(loc="upper right", fontsize="small")
    fig.tight_layout()
    path = Path(path)
    try:
        fig.savefig(path, format="png")
    except OSError as exc:
        raise _write_error(path, exc) from None
    return path


def write_csv(result: ToleranceResult, path) -> Path:
    """One row per build: the sampled parameters, the outputs (header ``name [unit]``) and
    ``pass`` (1/0)."""
    from feeder_model.batch.arrays import sample_spec
    names = list(result.samples)
    outputs = [k for k in OUTPUT_UNITS if k in result.outputs]
    header = ([f"{n} [{sample_spec(n).unit}]" for n in names]
              + [f"{k} [{OUTPUT_UNITS[k]}]" for k in outputs] + ["pass"])
    columns = [result.samples[n] for n in names] + [result.outputs[k] for k in outputs]
    path = Path(path)
    try:
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            for i in range(result.size):
                writer.writerow([f"{c[i]:.10g}" for c in columns] + [int(result.passed[i])])
    except OSError as exc:
        raise _write_error(path, exc) from None
    return path
