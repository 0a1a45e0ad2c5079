"""The command line's printed tables and what each command hands to the library, for the
survivors of the fifth mutation round (issue 25, helper m5f): ``tune --target-feed-rate``
(``cli/tune_feed``), ``tolerance``/``retune`` (``cli/tolerance_commands``), the analysis
commands (``cli/analysis_commands``) and ``view`` (``cli/view``) called in the test's own
process.

The library call is replaced by a recorder returning a result built here by hand, so each
printed cell is checked against a value the test chose and formatted by hand (not against
what the command printed in another run), and each keyword the command passes is checked
against the option the test gave. Each test names the plausible bug it catches.
"""

import textwrap

import pytest

import feeder_model
from cli_support import run_cli


def _columns(out, header):
    """The rows of the table whose header line starts with ``header``, cut at the columns
    its dashes line marks (an empty cell stays an empty string): ``(header cells, rows)``."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    dashes = lines[start + 1]
    spans, i = [], 0
    for run in dashes.split("  "):
        spans.append((i, i + len(run)))
        i += len(run) + 2

    def cut(line):
        return [line[a:b].strip() for a, b in spans]

    rows = []
    for line in lines[start + 2:]:
        if not line.strip():
            break
        rows.append(cut(line))
    return cut(lines[start]), rows


# ----------------------------------------------------------------------- tune --target-feed-rate
def _margin(distance, mode=3, f_n=50.0):
    from feeder_model.core.monitoring import ResonanceMargin
    return ResonanceMargin(mode, f_n, distance)


def _candidate(f, force, rate, regime="sliding", allowed=True, exact=True):
    """A coarse-scan row: reachable when ``force`` is given (its floor force total 2 x the
    force, a number the test can tell from the force), else the scan's best ``rate``."""
    from feeder_model.analysis.feed_tuning import FeedCandidate
    floor = None if force is None else {"vertical": force, "tangential": force, "torque": 0.0}
    return FeedCandidate(f, force, rate, regime, floor, None if force is None else 2.0 * force,
                         _margin((f - 50.0) / 50.0), allowed, exact)


def _feed_tuning(candidates, exact=True):
    """A hand-built :class:`FeedTuning` (every number distinct, chosen here)."""
    from feeder_model.analysis.feed_tuning import FeedTuning
    return FeedTuning(
        target_feed_rate=30.0, objective="magnet-force", band_hz=(45.0, 55.0), max_force_n=20.0,
        max_throw=2.0, min_margin=0.05, frequency_hz=47.5, magnet_force_n=12.25,
        feed_rate=30.5, exact=exact, regime="hopping", throw_number=1.375,
        mean_velocity=0.0127, floor_force={"vertical": 61.5, "tangential": 33.25, "torque": 1.5},
        floor_force_total=69.9, acceleration={"bowl_vertical": 3.125, "bowl_tangential": 8.5},
        resonance=_margin(-0.05), natural_frequencies_hz=(8.5, 21.25, 50.0),
        candidates=tuple(candidates), conveying_runs=99)


@pytest.fixture
def feed_recorder(monkeypatch):
    """``tune_feed_rate`` replaced by a recorder: ``calls`` holds its (args, kwargs); it
    returns ``result[0]``."""
    import feeder_model.analysis.feed_tuning as feed_tuning
    calls, result = [], []

    def record(*args, **kwargs):
        calls.append((args, kwargs))
        return result[0]

    monkeypatch.setattr(feed_tuning, "tune_feed_rate", record)
    return calls, result


def test_tune_feed_rate_hands_every_option_to_the_search(capsys, feed_recorder):
    """``tune bfv --band 45 55 --target-feed-rate 30 --objective magnet-force --max-force 20
    --min-margin 0.05 --max-throw 2 --frequency-points 7 --force-points 9``: the search gets
    the model of bfv, the target, the band and each of those values under its own keyword;
    without the grid options it gets the library's defaults (41 frequencies, 25 forces,
    throw number 5). Bugs: an option dropped or replaced by None (the search then uses its
    own default: ``--min-margin`` or ``--objective`` silently ignored), the target left out,
    a given grid size replaced by the default (``is None`` as ``or True``)."""
    calls, result = feed_recorder
    result.append(_feed_tuning([_candidate(47.5, 12.25, 30.5)]))
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "45", "55", "--target-feed-rate",
                               "30", "--objective", "magnet-force", "--max-force", "20",
                               "--min-margin", "0.05", "--max-throw", "2", "--frequency-points",
                               "7", "--force-points", "9")
    assert (status, err) == (0, "")
    (args, kwargs), = calls
    model, target, band = args
    assert model.params == feeder_model.load("bfv").params
    assert (target, list(band)) == (30.0, [45.0, 55.0])
    assert kwargs == {"objective": "magnet-force", "max_force": 20.0, "min_margin": 0.05,
                      "max_throw": 2.0, "points": 7, "force_points": 9}
    calls.clear()
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "45", "55", "--target-feed-rate",
                               "30")
    assert status == 0
    (args, kwargs), = calls
    assert kwargs == {"objective": "floor-force", "max_force": None, "min_margin": 0.03,
                      "max_throw": 5.0, "points": 41, "force_points": 25}


def test_tune_feed_rate_text_of_a_hand_built_result_word_for_word(capsys, feed_recorder):
    """The text of a result built by hand: the settings' line (margin 100 x 0.05 = 5 %), the
    tuned drive's rows with their units, a rate that jumped across the target marked so, and
    the coarse scan of 22 grid frequencies thinned to every second one (22 // 10 = 2) plus
    the last: an unreachable frequency with empty force cells and its best rate marked
    "(max)", one where the parts run away at every force ("none (runaway)"), one inside the
    margin ("no"); then the closing note. Bugs: a unit or header word changed, the thinning
    step lost (every row printed) or the last frequency left out, an empty cell printed as
    text, the markers' words, the margin printed as 100 / margin, the note's words."""
    calls, result = feed_recorder
    candidates = [_candidate(45.0 + 0.5 * i, 10.0 + i, 30.0) for i in range(22)]
    candidates[2] = _candidate(46.0, None, 12.5, allowed=True)        # unreachable: its best
    candidates[4] = _candidate(47.0, None, None, regime="runaway")    # runaway at every force
    candidates[6] = _candidate(48.0, 16.0, 30.0, allowed=False)      # inside the margin
    result.append(_feed_tuning(candidates, exact=False))
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "45", "55", "--target-feed-rate",
                               "30")
    assert (status, err) == (0, "")
    lines = out.splitlines()
    assert lines[0] == ("bfv: target feed rate 30 parts/min, band 45-55 Hz, objective "
                        "magnet-force, magnet force <= 20 N, throw number <= 2, margin >= 5 %")
    assert lines[1] == "natural frequencies [Hz]: 8.50, 21.25, 50.00"
    header, rows = _columns(out, "tuned drive")
    assert header == ["tuned drive", "unit", "value"]
    assert rows == [["drive frequency", "Hz", "47.5"],
                    ["magnet force (one magnet)", "N", "12.25"],
                    ["feed rate", "parts/min", "30.5 (jump across the target)"],
                    ["regime", "-", "hopping"],
                    ["throw number", "-", "1.375"],
                    ["mean velocity", "m/s", "0.0127"],
                    ["bowl_vertical", "m/s^2", "3.125"],
                    ["bowl_tangential", "m/s^2", "8.5"],
                    ["floor vertical", "N", "61.5"],
                    ["floor tangential", "N", "33.25"],
                    ["margin to mode 3 (50.00 Hz)", "-", "-5.0 %"]]
    title = lines.index("least force reaching the target across the band (coarse scan)")
    header, rows = _columns("\n".join(lines[title + 1:]), "f [Hz]")
    assert header == ["f [Hz]", "force [N]", "floor [N]", "feed [parts/min]", "regime",
                      "to mode", "allowed"]
    shown = [0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 21]

    def row(i):
        f = 45.0 + 0.5 * i
        return [f"{f:g}", f"{10.0 + i:g}", f"{2 * (10.0 + i):g}", "30", "sliding",
                f"{100 * (f - 50.0) / 50.0:+.1f} %", "yes"]

    expected = [row(i) for i in shown]
    expected[1] = ["46", "", "", "12.5 (max)", "sliding", "-8.0 %", "no"]
    expected[2] = ["47", "", "", "none (runaway)", "runaway", "-6.0 %", "no"]
    expected[3] = ["48", "16", "32", "30", "sliding", "-4.0 %", "no"]
    assert rows == expected
    note = ("The floor forces are proportional to the magnet force, so at each frequency the "
            "least-floor-force drive is the smallest force reaching the target; nearer to the "
            "resonance less force is needed, but the motion depends more on the load.")
    wrapped = textwrap.wrap(note, 100, initial_indent="- ", subsequent_indent="  ")
    assert len(wrapped) > 1 and lines[-len(wrapped):] == wrapped
