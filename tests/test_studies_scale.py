"""Tolerance studies at scale (issue 21): the feed rate in the global sensitivity by default,
counts and modal damping as toleranced parameters, the compiled batch kernel's checks."""

import json

import pytest

import feeder_model
from feeder_model.cli.main import main


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def _write(tmp_path, spec) -> str:
    path = tmp_path / "tol.yaml"
    path.write_text(json.dumps(spec))
    return str(path)


STIFFNESS_ONLY = {"parameters": {"spring_stiffness": {"normal": {"sigma_rel": 0.02}}},
                  "operating_point": {"frequency_hz": 50.0, "magnet_force": 325.0}}


def test_global_sensitivity_includes_the_feed_rate_with_a_track(tmp_path, capsys, bfv):
    """The BFV preset has its track: `sensitivity --global` reports the feed rate without
    being asked, and --no-feed-rate leaves it out. With one toleranced parameter the feed
    rate depends on it alone, so its total index is 1 in theory (Sobol: S_T = 1 for the only
    input); the estimate of 64 x 3 runs lies within 0.25 of it. Catches the feed rate only
    behind --feed-rate (the issue's default), --no-feed-rate ignored, or the feed rate
    computed at another build's drive (an index far from 1)."""
    from feeder_model.studies.sobol import has_track
    assert has_track(bfv.params)
    path = _write(tmp_path, STIFFNESS_ONLY)
    assert main(["sensitivity", "bfv", "--global", "--spec", path, "--samples", "64",
                 "--json"]) == 0
    indices = json.loads(capsys.readouterr().out)
    assert "feed_rate" in indices
    assert indices["feed_rate"]["spring_stiffness"]["total"] == pytest.approx(1.0, abs=0.25)
    assert main(["sensitivity", "bfv", "--global", "--spec", path, "--samples", "16",
                 "--no-feed-rate", "--json"]) == 0
    assert "feed_rate" not in json.loads(capsys.readouterr().out)
    assert main(["sensitivity", "bfv", "--frequency", "50", "--no-feed-rate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--no-feed-rate: only with --global" in err
