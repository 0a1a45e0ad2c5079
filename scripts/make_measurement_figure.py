#!/usr/bin/env python3
"""Figure of docs/measurement.md: stabilisation diagram, measured (H1) and fitted FRFs of an
impact test as labs do it.

The BFV hit vertically on the bowl ten times, 4 s apart, 2 kHz for 40 s, half-sine hammer
pulses, hammer and two vertical accelerometers (base, bowl) with 0.5 % noise, the record cut
0.2 s after the last hit; simulated independently of the package (tests/impact_reference.py,
scipy's lsim on the paper's matrices), written as CSV and run through
``feeder-model identify --config bfv``. Run with the project's venv:

    .venv/bin/python scripts/make_measurement_figure.py
"""

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from feeder_model.cli.main import main  # noqa: E402
from impact_reference import PAPER_FEEDERS, hammer_force, simulate, write_csv  # noqa: E402


def run() -> int:
    t, force = hammer_force(2000.0, 40.0, 3.8, 4.0, 10, pulse_s=0.004, peak_n=300.0, seed=1)
    channels = simulate(PAPER_FEEDERS["bfv"], t, force, "vertical", noise=0.005, seed=7)
    channels = {k: channels[k] for k in ("force", "base_vertical", "bowl_vertical")}
    with tempfile.TemporaryDirectory() as folder:
        data = write_csv(t, channels, Path(folder) / "bfv_hits.csv")
        return main(["identify", str(data), "--excitation", "force",
                     "--response", "base_vertical=base_vertical",
                     "--response", "bowl_vertical=bowl_vertical",
                     "--config", "bfv", "--plot", str(ROOT / "docs/img/identify_bfv.png")])


if __name__ == "__main__":
    sys.exit(run())
