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


# ----------------------------------------------------------------------- tolerance, retune
TOLERANCE_SPEC = ("parameters:\n  spring_stiffness: {uniform: {low: 330000.0, high: 370000.0}}\n"
                  "operating_point: {frequency_hz: 50.0, magnet_force: 325}\n"
                  "criteria: {mode3_window_hz: [50.5, 53.0], max_floor_force_n: 120.0}\n")


@pytest.fixture
def runner_recorder(monkeypatch):
    """``studies.execution.runner`` replaced by one that records ``(workers, scheduler)`` and
    runs the study in this process (the library's own in-process :class:`Runner`)."""
    import contextlib
    import feeder_model.studies.execution as execution
    calls = []

    @contextlib.contextmanager
    def record(workers=None, scheduler=None):
        calls.append((workers, scheduler))
        yield execution.Runner()

    monkeypatch.setattr(execution, "runner", record)
    return calls


@pytest.mark.parametrize("option, expected", [
    (("--workers", "3"), (3, None)),
    (("--scheduler", "tcp://127.0.0.1:8786"), (None, "tcp://127.0.0.1:8786")),
    ((), (None, None))])
def test_tolerance_hands_workers_and_scheduler_to_the_runner(capsys, tmp_path, runner_recorder,
                                                             option, expected):
    """``tolerance --workers 3`` asks the runner for a local cluster of 3 workers (the int 3),
    ``--scheduler ADDRESS`` for that scheduler, neither for the in-process runner. Bugs:
    ``--workers``' ``type=int`` dropped (the text "3" handed to the cluster), the worker
    count replaced by None (the study run in one process whatever the user asked)."""
    path = tmp_path / "tol.yaml"
    path.write_text(TOLERANCE_SPEC, encoding="utf-8")
    status, out, err = run_cli(capsys, "tolerance", "bfv", "--spec", str(path), "--samples",
                               "40", "--seed", "1", *option, "--json")
    assert (status, err) == (0, "")
    assert runner_recorder == [expected]
    assert type(runner_recorder[0][0]) is type(expected[0])


def test_tolerance_writes_the_csv_and_hands_the_study_to_the_histograms(capsys, tmp_path,
                                                                         monkeypatch):
    """``tolerance --csv F.csv --plot F.png`` (40 builds): the CSV has one row per build
    under its header (41 lines), the histograms get the study's result (the library's own
    study of the same spec and seed: the same yield and percentiles), the file and the
    feeder's name as title, and the text ends with one ``wrote KIND: PATH`` line for each.
    Bugs: ``--csv`` renamed (the option unknown), the plot handed None or another result,
    the files' lines left out."""
    from feeder_model.studies import reports
    from feeder_model.studies.montecarlo import tolerance_study
    from feeder_model.studies.spec import load_spec
    plotted = []

    def plot(result, target, title=""):
        plotted.append((result.to_dict(), target, title))
        return target

    monkeypatch.setattr(reports, "plot_histograms", plot)
    path, csv, png = tmp_path / "tol.yaml", tmp_path / "b.csv", str(tmp_path / "h.png")
    path.write_text(TOLERANCE_SPEC, encoding="utf-8")
    status, out, err = run_cli(capsys, "tolerance", "bfv", "--spec", str(path), "--samples",
                               "40", "--seed", "2", "--csv", str(csv), "--plot", png)
    assert (status, err) == (0, "")
    lines = csv.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 41 and lines[0].startswith("spring_stiffness")
    bfv = feeder_model.load("bfv")
    expected = tolerance_study(bfv.params, load_spec(str(path), bfv.params), 40, 2).to_dict()
    (result, target, title), = plotted
    assert (target, title) == (png, "bfv")
    assert result["yield"] == expected["yield"]
    assert result["percentiles"] == expected["percentiles"]
    assert out.splitlines()[-2:] == [f"wrote csv: {csv}", f"wrote plot: {png}"]


def test_retune_table_s_header_and_the_drive_of_its_accelerations(capsys):
    """``retune bfv --measured-f3 51 --target-f3 52 --frequency 49 --amplitude 200``: the
    options' table under its header word for word, titled with the drive, and each option's
    bowl accelerations the linear model's at 49 Hz and 200 N (``predict`` of the model with
    that spring count and stiffness). Bugs: a header word or unit, ``--amplitude``'s
    ``type=float`` dropped (the text "200" handed to the model), the drive's force or
    frequency not used."""
    import re
    status, out, err = run_cli(capsys, "retune", "bfv", "--measured-f3", "51", "--target-f3",
                               "52", "--frequency", "49", "--amplitude", "200")
    assert (status, err) == (0, "")
    lines = out.splitlines()
    assert lines[1] == "options at 49 Hz, 200 N per magnet"
    assert re.split(r"\s{2,}", lines[2].strip()) == [
        "springs", "kind", "k_s [N/m]", "mode 3 [Hz]", "a_bowl_v [m/s^2]", "a_bowl_t [m/s^2]"]
    bfv = feeder_model.load("bfv")
    rows = [re.split(r"\s{2,}", line.strip()) for line in lines[4:] if line.strip()]
    assert len(rows) == 14
    for count, _, stiffness, _, vertical, tangential in rows:
        p = bfv.with_parameters(spring_count=int(count),
                                spring_stiffness=float(stiffness)).predict(49.0, 200.0)
        # (the stiffness as printed, 6 digits: 1e-4 near the resonance)
        assert float(vertical) == pytest.approx(p.accelerations["bowl_vertical"], rel=1e-4)
        assert float(tangential) == pytest.approx(p.accelerations["bowl_tangential"], rel=1e-4)


def test_global_sensitivity_of_a_tolerance_spec_sorts_each_output_by_total(capsys, tmp_path,
                                                                      monkeypatch,
                                                                      runner_recorder):
    """``sensitivity bfv --global --spec F --samples 64 --seed 4 --no-feed-rate`` with the
    Sobol study replaced by a recorder returning indices chosen here: the study gets bfv's
    parameters, the spec, 64, the seed, the runner, ``feed=False`` and a progress callback;
    the text names the operating point and the 64 x (d + 2) runs, and prints one table a
    output, titled with it, under its header word for word, its parameters by decreasing
    total index. Bugs: the rows' order (by name, by the first-order index, ascending), a
    header word, the study's arguments dropped."""
    import re
    from feeder_model.studies import sobol
    calls = []
    indices = {"mode3_hz": {"a": {"first": 0.25, "first_conf": 0.5, "total": 0.125,
                                  "total_conf": 0.0625},
                            "b": {"first": 0.75, "first_conf": 0.03125, "total": 0.875,
                                  "total_conf": 0.015625}},
               "floor_force_n": {"b": {"first": 0.1, "first_conf": 0.2, "total": 0.3,
                                       "total_conf": 0.4},
                                 "a": {"first": 0.5, "first_conf": 0.6, "total": 0.7,
                                       "total_conf": 0.8}}}

    def record(*args, **kwargs):
        calls.append((args, kwargs))
        kwargs["progress"](1, 1)
        return indices

    monkeypatch.setattr(sobol, "global_sensitivity", record)
    path = tmp_path / "tol.yaml"
    path.write_text(TOLERANCE_SPEC, encoding="utf-8")
    status, out, err = run_cli(capsys, "sensitivity", "bfv", "--global", "--spec", str(path),
                               "--samples", "64", "--seed", "4", "--no-feed-rate")
    assert (status, err) == (0, "")
    (args, kwargs), = calls
    bfv = feeder_model.load("bfv")
    assert args[0] == bfv.params and args[2:4] == (64, 4)
    assert args[1].operating_point.frequency_hz == 50.0
    assert kwargs["feed"] is False and callable(kwargs["progress"])
    lines = out.splitlines()
    assert lines[0] == ("bfv: Sobol indices (first-order / total, 95 % confidence) at 50 Hz, "
                        "64 x (d + 2) model runs")
    tables = "\n".join(lines[1:]).split("\n\n")
    assert [t.strip().splitlines()[0] for t in tables] == ["mode3_hz", "floor_force_n"]
    cells = [[re.split(r"\s{2,}", line.strip()) for line in t.strip().splitlines()[1:]]
             for t in tables]
    assert cells[0][0] == ["parameter", "first", "+-", "total", "+-"]
    assert cells[0][2:] == [["b", "0.75", "0.03125", "0.875", "0.015625"],
                            ["a", "0.25", "0.5", "0.125", "0.0625"]]
    assert cells[1][2:] == [["a", "0.5", "0.6", "0.7", "0.8"], ["b", "0.1", "0.2", "0.3", "0.4"]]
