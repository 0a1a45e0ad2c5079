#!/usr/bin/env python3
"""Figure of docs/measurement.md: measured (H1) and fitted FRFs of a synthesized impact test.

An impact series on the BFV preset (24 half-sine hits of ~400 N, 8 ms, 96 s at 1 kHz, 1 %
noise on every channel; tests/lab_data.py) is written as CSV and run through
``feeder-model identify``. Run with the project's venv:

    .venv/bin/python scripts/make_measurement_figure.py
"""

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import feeder_model  # noqa: E402
from feeder_model.cli.main import main  # noqa: E402
from lab_data import CHANNELS, impact_series, with_noise, write_csv  # noqa: E402


def run() -> int:
    model = feeder_model.load("bfv")
    with tempfile.TemporaryDirectory() as folder:
        data = write_csv(with_noise(impact_series(model)), Path(folder) / "impact.csv")
        responses = [a for c in CHANNELS for a in ("--response", f"{c}={c}")]
        return main(["identify", str(data), "--excitation", "force", *responses,
                     "--config", "bfv", "--plot", str(ROOT / "docs/img/identify_bfv.png")])


if __name__ == "__main__":
    sys.exit(run())
