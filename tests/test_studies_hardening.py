"""Tolerance studies hardened (issue 25): retune's frequencies, the global sensitivity's
bootstrap seed, spec numbers as the params files read them, distributions outside the
physical range, the memory of large studies and a Dask cluster that loses its workers."""

import json

import numpy as np
import pytest

import feeder_model
from feeder_model.cli.main import main


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def _write(tmp_path, text: str, name: str = "tol.yaml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ----------------------------------------------------------------------- retune (item 28)
@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf"])
def test_retune_refuses_a_measured_mode_that_is_no_frequency(capsys, value):
    """`retune --measured-f3 nan|-1|0|inf` is no frequency at all: the bug was the root
    finder's range message ("mode 3 ... spans only 14.97-8649 Hz"), as if 0 Hz were a mode
    too low for any spring. One line naming the option, the value and "positive"."""
    assert main(["retune", "bfv", f"--measured-f3={value}", "--drive-frequency", "50"]) == 2
    err = _one_line_error(capsys)
    assert f"--measured-f3={float(value)!r}: must be a positive, finite number (Hz)" in err
    assert "spans only" not in err


@pytest.mark.parametrize("option", ["--target-f3", "--drive-frequency"])
def test_retune_refuses_a_nan_target_or_drive(capsys, option):
    """The target's frequency and the drive's the same way (a NaN target passed on to the
    root finder's range message; an infinite drive was accepted as > 0)."""
    assert main(["retune", "bfv", "--measured-f3", "49.6", f"{option}=nan"]) == 2
    assert f"{option}=nan: must be a positive, finite number (Hz)" in _one_line_error(capsys)
    assert main(["retune", "bfv", "--measured-f3", "49.6", f"{option}=inf"]) == 2
    assert f"{option}=inf: must be a positive" in _one_line_error(capsys)


# ----------------------------------------------------------------------- Sobol seed (item 13)
def test_global_sensitivity_with_seed_0_is_reproducible(bfv):
    """SALib seeds its bootstrap only when the seed is truthy, so the default seed 0 drew the
    resamples from numpy's global state: the confidence half-widths changed from run to run.
    Two runs with seed 0 give identical half-widths; seeds 0 and 1 give different ones (the
    seed reaches the bootstrap at all)."""
    from feeder_model.studies.sobol import global_sensitivity
    from feeder_model.studies.spec import parse_spec
    spec = parse_spec({"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.05}},
                                      "bowl_mass": {"uniform": {"rel": 0.03}}},
                       "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0}},
                      bfv.params)

    def half_widths(seed):
        indices = global_sensitivity(bfv.params, spec, 256, seed=seed, feed=False)
        return [v[c] for by in indices.values() for v in by.values()
                for c in ("first_conf", "total_conf")]

    first = half_widths(0)
    np.random.seed(12345)    # the global state SALib fell back on: moved between the runs
    assert half_widths(0) == first
    assert half_widths(1) != first
