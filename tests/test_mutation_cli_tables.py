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
    feeder's name as title, and the text ends with one ``wrote KIND: PATH`` line for each;
    the percentiles' header word for word. Bugs: ``--csv`` renamed (the option unknown), the
    plot handed None or another result, the files' lines left out, a header word."""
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
    header, _ = _columns(out, "output")
    assert header == ["output", "unit", "p5", "p50", "p95"]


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


# ----------------------------------------------------------------------- view (in process)
class _FakeRunner:
    error = None


class _FakeView:
    """Stands in for :class:`feeder_model.view.live.LiveView`: records its arguments and its
    start and stop; no server, no line (the command's own work is what is under test)."""

    made: list = []

    def __init__(self, specs, host, ws_port, allow_commands, record, speed):
        self.args = (specs, host, ws_port, allow_commands, record, speed)
        self.ws_url = f"ws://{host}:{ws_port or 40001}"
        self.runner, self.events = _FakeRunner(), []
        self.server = type("S", (), {"stop": lambda _: self.events.append("server.stop")})()
        _FakeView.made.append(self)

    def start(self):
        self.events.append("start")

    def stop(self):
        self.events.append("stop")


class _FakePage:
    made: list = []
    fail = None

    def __init__(self, host, port, ws_url, allow_commands):
        self.args, self.events = (host, port, ws_url, allow_commands), []
        _FakePage.made.append(self)

    def start(self):
        if _FakePage.fail is not None:
            raise _FakePage.fail
        return f"http://{self.args[0]}:{self.args[1] or 40002}/"

    def stop(self):
        self.events.append("stop")


class _Waits:
    """``threading`` as cli/view uses it, with an Event whose ``wait`` records its timeout
    and returns at once."""

    waits: list = []

    class Event:
        def set(self):
            pass

        def wait(self, timeout=None):
            _Waits.waits.append(timeout)
            return True


@pytest.fixture
def view_stand_ins(monkeypatch):
    """``feeder-model view`` with its line, live view, page and layout writer replaced by
    recorders (fake modules in ``sys.modules``: foxglove-sdk is never started) and its
    wait by :class:`_Waits`: ``(read_line calls, write_layout calls)``."""
    import sys
    import types
    import feeder_model.cli.view as view_cli
    _FakeView.made, _FakePage.made, _FakePage.fail, _Waits.waits = [], [], None, []
    reads, layouts = [], []

    def read_line(path, namespaces):
        reads.append((path, list(namespaces)))
        return ("spec-a", "spec-b")

    def module(name, **attrs):
        fake = types.ModuleType(name)
        fake.__dict__.update(attrs)
        monkeypatch.setitem(sys.modules, name, fake)

    module("feeder_model.view.line_file", read_line=read_line)
    module("feeder_model.view.live", LiveView=_FakeView)
    module("feeder_model.view.page_server", PageServer=_FakePage)
    module("feeder_model.view.layout", write_layout=lambda p, s: layouts.append((p, s)))
    monkeypatch.setattr(view_cli, "threading", _Waits)
    return reads, layouts


def test_view_hands_every_option_to_the_line_the_live_view_and_the_page(capsys, tmp_path,
                                                                        view_stand_ins):
    """``view LINE --ws-port 0 --port 8081 --feeder A --feeder B --allow-commands --record
    R --layout L --duration 0.25 --speed 2.5``: the line read with both namespaces, the live
    view made with the host, port 0 (a free one), the commands allowed, the recording and the
    speed, the page with the host, its port, the live URL and the commands; the layout of the
    line's specs written; the three lines printed word for word; the view started, waited for
    0.25 s, stopped, the page stopped; the signal handlers put back. Bugs: an option renamed
    (``--RECORD``, ``--SPEED``, ``XX--feederXX``, ...: the option unknown), a value dropped
    or None (the port, the commands, the page's live URL), port 0 refused, a line of the
    output changed, the duration's wait dropped (``and False``: until a signal), a handler
    not restored."""
    import signal
    reads, layouts = view_stand_ins
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    record, layout = str(tmp_path / "r.mcap"), str(tmp_path / "l.json")
    status, out, err = run_cli(capsys, "view", "line.yaml", "--ws-port", "0", "--port", "8081",
                               "--feeder", "/line1/feeder_a", "--feeder", "/line1/feeder_b",
                               "--allow-commands", "--record", record, "--layout", layout,
                               "--duration", "0.25", "--speed", "2.5")
    assert (status, err) == (0, "")
    assert reads == [("line.yaml", ["/line1/feeder_a", "/line1/feeder_b"])]
    view, = _FakeView.made
    assert view.args == (("spec-a", "spec-b"), "127.0.0.1", 0, True, record, 2.5)
    page, = _FakePage.made
    assert page.args == ("127.0.0.1", 8081, "ws://127.0.0.1:40001", True)
    assert layouts == [(layout, ("spec-a", "spec-b"))]
    assert out.splitlines() == [
        "ws://127.0.0.1:40001  live channels (Foxglove or Lichtblick: Open connection, "
        "Foxglove WebSocket)",
        "http://127.0.0.1:8081/  line status page",
        f"{layout}  Foxglove layout (Layouts, Import from file)"]
    assert (view.events, page.events, _Waits.waits) == (["start", "stop"], ["stop"], [0.25])
    assert {sig: signal.getsignal(sig) for sig in before} == before


def test_view_defaults_are_loopback_8765_8080_real_time_until_a_signal(capsys, view_stand_ins):
    """``view LINE`` alone: the line with no namespace filter, the live view on
    127.0.0.1:8765 (Foxglove's default) without commands, recording or speed-up, the page
    on 8080, no layout, the wait without a timeout (until Ctrl-C). Bugs: a default changed
    or dropped, a finite wait for the infinite default."""
    reads, layouts = view_stand_ins
    status, out, err = run_cli(capsys, "view", "line.yaml")
    assert (status, err) == (0, "")
    assert reads == [("line.yaml", [])]
    assert _FakeView.made[0].args == (("spec-a", "spec-b"), "127.0.0.1", 8765, False, None, 1.0)
    assert _FakePage.made[0].args == ("127.0.0.1", 8080, "ws://127.0.0.1:8765", False)
    assert layouts == [] and len(out.splitlines()) == 2
    assert _Waits.waits == [None]


@pytest.mark.parametrize("argv, line", [
    (["--speed", "inf"], "feeder-model: error: --speed inf: must be a positive number"),
    (["--speed", "-1"], "feeder-model: error: --speed -1.0: must be a positive number"),
    (["--speed", "0"], "feeder-model: error: --speed 0.0: must be a positive number"),
    (["--duration", "-1"], "feeder-model: error: --duration -1.0: must be a time >= 0 (s)"),
    (["--host", "plant-pc"], "feeder-model: error: --host 'plant-pc': not an IP address "
                             "(127.0.0.1, 0.0.0.0, ...)"),
    (["--ws-port", "x"], "feeder-model view: error: argument --ws-port: 'x': not a port number"),
    (["--port", "65536"], "feeder-model view: error: argument --port: 65536: a port is 0 (a "
                          "free one) to 65535"),
    (["--port", "-1"], "feeder-model view: error: argument --port: -1: a port is 0 (a free "
                       "one) to 65535")],
    ids=["speed_inf", "speed_negative", "speed_zero", "duration_negative", "host_name",
         "port_text", "port_65536", "port_negative"])
def test_view_bad_input_is_one_line_and_exit_2_before_any_server(capsys, view_stand_ins, argv,
                                                                 line):
    """A negative, zero or infinite speed, a negative duration, a host that is no IP address
    and a port that is not one: one line naming the option, the value and the reason, exit 2,
    no live view made. Bugs: ``and`` as ``or`` in the speed's check (an infinite or negative
    speed accepted), the check's bound, a reason replaced by None, a port bound off by one."""
    status = None
    try:
        status, out, err = run_cli(capsys, "view", "line.yaml", *argv)
    except SystemExit as exc:
        status = exc.code
        out, err = capsys.readouterr()
    assert (status, out, err) == (2, "", line + "\n")
    assert _FakeView.made == []


@pytest.mark.parametrize("host, warned", [("localhost", False), ("::1", False),
                                          ("0.0.0.0", True)])
def test_view_warns_of_a_host_beyond_loopback(capsys, view_stand_ins, host, warned):
    """``--host 0.0.0.0`` serves with one warning line (no login); ``localhost`` and ``::1``
    are this machine only: no warning. Bugs: the loopback test inverted, ``localhost`` sent
    to ``ip_address`` (refused as no IP address)."""
    status, out, err = run_cli(capsys, "view", "line.yaml", "--host", host, "--speed", "0.5")
    assert status == 0
    assert _FakeView.made[0].args[5] == 0.5
    assert err == (f"feeder-model view: warning: --host {host}: the page and the live channels "
                   "are open to other machines, with no login\n" if warned else "")


def test_view_without_its_page_or_foxglove_or_a_free_port(capsys, monkeypatch, view_stand_ins):
    """No status page module: one warning line and the live view alone (its URL the only
    line); a page port in use: one line naming the port and the OS's reason, exit 2, the
    live server stopped; no foxglove-sdk: one line naming the extra; a line stopped by an
    error: its reason, exit 1. Bugs: a message's words, a page left None when it exists."""
    import importlib.util
    import sys
    monkeypatch.setitem(sys.modules, "feeder_model.view.page_server", None)
    status, out, err = run_cli(capsys, "view", "line.yaml", "--duration", "0")
    assert (status, len(out.splitlines())) == (0, 1)
    assert err == ("feeder-model view: warning: no status page in this install "
                   "(feeder_model.view.page_server)\n")
    page_module = type(sys)("feeder_model.view.page_server")
    page_module.PageServer = _FakePage
    monkeypatch.setitem(sys.modules, "feeder_model.view.page_server", page_module)
    _FakePage.fail = OSError(98, "Address already in use")
    status, out, err = run_cli(capsys, "view", "line.yaml", "--duration", "0")
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: --port 8080 on 127.0.0.1: cannot listen: Address "
                   "already in use\n")
    assert _FakeView.made[-1].events == ["server.stop"]
    _FakePage.fail = None
    _FakeRunner.error = "feeder_a: the station raised"
    try:
        status, out, err = run_cli(capsys, "view", "line.yaml", "--duration", "0")
    finally:
        _FakeRunner.error = None
    assert status == 1
    assert err == "feeder-model view: error: the line stopped: feeder_a: the station raised\n"
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "foxglove" else find_spec(name, *a))
    status, out, err = run_cli(capsys, "view", "line.yaml")
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: the live view needs foxglove-sdk: pip install "
                   "'feeder_model[view]'\n")


# ----------------------------------------------------------------------- assembly --plot
def test_assembly_plot_draws_the_run_s_own_result(monkeypatch, capsys, tmp_path):
    """``assembly assembly_example --duration 60 --plot F.png``: the loss chart is drawn from
    the very result the simulation returned (the object itself), to the path given, titled
    with the file and the seed. Bug: the chart handed None (or another run) in place of the
    result: an AttributeError inside the figure, or a chart of something else."""
    from feeder_model.assembly import loss_chart, shift
    runs, plots = [], []
    real = shift.simulate_assembly

    def spy(*args, **kwargs):
        runs.append(real(*args, **kwargs))
        return runs[-1]

    monkeypatch.setattr(shift, "simulate_assembly", spy)
    monkeypatch.setattr(loss_chart, "plot_losses",
                        lambda result, path, title="": plots.append((result, path, title)))
    png = str(tmp_path / "losses.png")
    status, _, err = run_cli(capsys, "assembly", "assembly_example", "--duration", "60",
                             "--seed", "3", "--plot", png, "--json")
    assert (status, err) == (0, "")
    (result, path, title), = plots
    assert result is runs[0] and (path, title) == (png, "assembly_example, seed 3")


# ----------------------------------------------------------------------- analysis commands
def _header_after(out, title):
    """The header cells (split at runs of two or more spaces) of the table right under the
    line ``title``."""
    import re
    lines = out.splitlines()
    return re.split(r"\s{2,}", lines[lines.index(title) + 1].strip())


@pytest.mark.parametrize("argv, title, header", [
    (["tune", "bfv", "--band", "48", "50", "--target-bowl-accel", "20"],
     "trade-off across the band",
     ["f [Hz]", "force [N]", "floor [N]", "margin", "load effect", "allowed"]),
    (["tune", "bfv", "--band", "48", "50", "--target-bowl-accel", "20", "--by-voltage"],
     "bfv: target bowl_vertical = 20 m/s^2 (steady peak), half_wave supply, band 48-50 Hz",
     ["tuned supply", "unit", "value"]),
    (["sensitivity", "bfv", "--frequency", "49"],
     "bfv: d ln(output) / d ln(parameter) at 49 Hz, 325 N per magnet",
     ["parameter", "value", "unit", "f1", "f2", "f3", "a_bowl_v", "a_bowl_t", "F_floor_v",
      "F_floor_t"]),
    (["compare", "bfv", "--paper-study", "spring-angle"], "the paper vs the model",
     ["paper's stated outcome", "unit", "paper", "model", "difference", "convention"]),
    (["impact-stiffness", "--mass", "10", "--frequency", "21.35"],
     "impact tests: k = m (2 pi f_n)^2", ["test", "mass [kg]", "f_n [Hz]", "k [N/m]"])],
    ids=["tune", "tune_by_voltage", "sensitivity", "compare", "impact"])
def test_tune_sensitivity_compare_impact_tables_keep_their_titles_and_headers(capsys, argv,
                                                                             title, header):
    """Each analysis command's table under its title, its header word for word (the units
    in brackets, the paper's column names). Bugs: a header word or unit in capitals or
    wrapped (``FORCE [N]``, ``VALUE``, ``DIFFERENCE``, ``XXtestXX``), a title in capitals,
    a table printed without its rows' header."""
    status, out, err = run_cli(capsys, *argv)
    assert status == 0, err
    assert _header_after(out, title) == header


def test_tune_grid_options_without_a_feed_rate_target_are_one_line(capsys):
    """``tune --max-throw 2`` with an acceleration target: the feed-rate search's options
    refused in one line naming them and what they need, exit 2. Bug: the reason replaced
    by None (``feeder-model: error: None``)."""
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "48", "50",
                               "--target-bowl-accel", "20", "--max-throw", "2")
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: --max-throw, --frequency-points and --force-points "
                   "need --target-feed-rate\n")


def test_calibrate_bowl_modes_given_twice_is_one_line_naming_them(capsys, tmp_path):
    """``calibrate --bowl-modes 120 250.5 --measured F``: the modes given both ways refused
    in one line that names the numbers given (``%g``), exit 2, before any fit. Bug: the
    numbers' join broken (a TypeError's traceback in place of the line)."""
    measured = tmp_path / "m.yaml"
    measured.write_text("bowl_modes_hz: [120.0]\n", encoding="utf-8")
    status, out, err = run_cli(capsys, "calibrate", "bfv", "--bowl-modes", "120", "250.5",
                               "--measured", str(measured))
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: --bowl-modes 120 250.5: give the bowl modes either as "
                   "numbers or from --measured FILE (its bowl_modes_hz), not both\n")


def _bowl_fit_recorder(monkeypatch, model):
    """``fit_bowl`` replaced by a recorder (its calls' ``(params, modes, keys, budget)``)
    returning a fit built here: modes 120 and 250 Hz, residuals +0.25 and -0.5 Hz."""
    import types
    from feeder_model.analysis import bowl_fit
    calls = []

    def fit(params, measured, keys, max_evaluations=0):
        calls.append((params, list(measured), tuple(keys), max_evaluations))
        return types.SimpleNamespace(
            measured_hz=(120.0, 250.0), residuals_hz=(0.25, -0.5), params=model.params,
            evaluations=7, keys=tuple(keys), start=(1.0,) * len(keys),
            fitted=(1.5,) * len(keys), mode_numbers=(4, 5), harmonics=(0, 2),
            model_start_hz=(118.0, 255.0), model_fitted_hz=(120.25, 249.5))

    monkeypatch.setattr(bowl_fit, "fit_bowl", fit)
    return calls


def test_calibrate_bowl_params_file_names_the_fit_and_its_residuals(capsys, monkeypatch):
    """``calibrate bfv --bowl-modes 120 250`` with the bowl fit replaced by a recorder whose
    result is built here (residuals +0.25 and -0.5 Hz): the fit gets the feeder's
    parameters, the modes and the default keys, and the params file printed begins with
    the two comment lines naming the file, the modes and ``residuals +0.25, -0.5 Hz``.
    Bugs: the residuals' separator, the modes' list, the fit's keys."""
    from feeder_model.analysis import bowl_fit
    bfv = feeder_model.load("bfv")
    calls = _bowl_fit_recorder(monkeypatch, bfv)
    status, out, err = run_cli(capsys, "calibrate", "bfv", "--bowl-modes", "120", "250")
    assert (status, err) == (0, "")
    (params, measured, keys, _), = calls
    assert (params, measured, keys) == (bfv.params, [120.0, 250.0], bowl_fit.DEFAULT_BOWL_FIT)
    comments = [line for line in out.splitlines() if line.startswith("#")][:2]
    assert comments == [
        "# Calibrated by feeder-model calibrate: bfv's bowl fitted to its modes 120, 250 Hz",
        f"# Fitted: {', '.join(keys)}; residuals +0.25, -0.5 Hz"]


def test_calibrate_text_of_a_hand_built_fit(capsys, monkeypatch, tmp_path):
    """``calibrate bfv --measured F`` with the fit replaced by a recorder whose result is
    built here: two parameters, one without an uncertainty (an empty cell), one at its bound
    with 5 % (``5.0 %``, ``AT BOUND``); the residuals' row; the RMS line; and, the data
    determining 1 of the 2 combinations, the note naming the weakest combination's large
    terms (+0.50 ln spring_count; the 0.01 term left out), wrapped at 100 columns (this
    note's second line is 95 columns at 100 and 101 at 101). Bugs: the empty cell printed as
    text, the note's width, the terms' filter."""
    import textwrap
    import types
    from feeder_model.analysis import calibration
    bfv = feeder_model.load("bfv")

    def parameter(name, unit, initial, fitted, uncertainty, at_bound):
        return types.SimpleNamespace(name=name, unit=unit, initial=initial, fitted=fitted,
                                     change=fitted / initial - 1.0, uncertainty=uncertainty,
                                     at_bound=at_bound)

    observation = types.SimpleNamespace(label="f3", unit="Hz", value=52.0)
    result = types.SimpleNamespace(
        success=True, message="done", rms_before=3.5, rms_after=0.25, model=bfv,
        parameters=[parameter("spring_stiffness", "N/m", 350000.0, 357000.0, None, False),
                    parameter("spring_count", "-", 4.0, 5.0, 0.05, True)],
        residuals=[types.SimpleNamespace(observation=observation, initial=51.5, fitted=52.25,
                                         relative=0.25 / 52.0, normalized=0.5)],
        determined=1, weakest_combination={"spring_count": 0.5, "spring_stiffness": 0.01})
    monkeypatch.setattr(calibration, "calibrate", lambda *a, **k: result)
    measured = tmp_path / "m.yaml"
    measured.write_text("natural_frequencies_hz: [8.0, 14.1, 52.0]\n", encoding="utf-8")
    status, out, err = run_cli(capsys, "calibrate", "bfv", "--measured", str(measured))
    assert (status, err) == (0, "")
    header, rows = _columns(out, "parameter")
    assert header == ["parameter", "unit", "initial", "fitted", "change", "+/- (1 sigma)", ""]
    assert rows == [["spring_stiffness", "N/m", "350000", "357000", "+2.0 %", "", ""],
                    ["spring_count", "-", "4", "5", "+25.0 %", "5.0 %", "AT BOUND"]]
    lines = out.splitlines()
    assert "RMS normalized residual: 3.5 -> 0.25 (converged: done)" in lines
    note = ("Note: the data determine only 1 of the 2 fitted parameters' combinations; the "
            "prior fixes the rest (least determined: +0.50 ln spring_count). Add observations "
            "(mode ratios, accelerations) or fit fewer parameters.")
    wrapped = textwrap.wrap(note, 100)
    assert wrapped != textwrap.wrap(note, 101)
    start = lines.index(wrapped[0])
    assert lines[start:start + len(wrapped)] == wrapped


def test_tune_load_change_is_the_parts_mass_change_of_its_robustness_rows(capsys):
    """``tune bfv --band 48 50 --target-bowl-accel 20 --load-change 0.25``: the robustness
    rows are the target's change with the parts mass 25 % up and down (and the bowl's
    inertia by dm r_p^2, the documented rule), at the tuned drive: the model with those
    parameters run by hand (``predict``). Bugs: ``--load-change``' ``type=float`` dropped
    (the text "0.25" handed to the tuning), the change not passed on (the default 50 %)."""
    import re
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "48", "50",
                               "--target-bowl-accel", "20", "--load-change", "0.25")
    assert (status, err) == (0, "")
    rows = {}
    for line in out.splitlines():
        cells = re.split(r"\s{2,}", line.strip())
        if len(cells) == 3:
            rows[cells[0]] = cells[1:]
    frequency = float(rows["drive frequency"][1])
    force = float(rows["magnet force (one magnet)"][1])
    bfv = feeder_model.load("bfv")
    p = bfv.params
    base = bfv.predict(frequency, force).accelerations["bowl_vertical"]
    for sign in (1, -1):
        dm = sign * 0.25 * p.parts_mass
        loaded = bfv.with_parameters(parts_mass=p.parts_mass + dm,
                                     bowl_inertia=p.bowl_inertia + dm * p.spring_radius ** 2)
        change = loaded.predict(frequency, force).accelerations["bowl_vertical"] / base - 1
        label = f"bowl_vertical, parts mass {'+' if sign > 0 else '-'}25%"
        assert rows[label][0] == "-"
        assert float(rows[label][1].rstrip(" %")) == pytest.approx(100 * change, abs=0.06)


@pytest.mark.parametrize("json_output", [False, True], ids=["text", "json"])
def test_tolerance_shows_its_progress_by_chunk_on_a_terminal(capsys, tmp_path, monkeypatch,
                                                             json_output):
    """``tolerance`` on a terminal: one progress bar labelled "tolerance", counted in chunks,
    sized by the study's first report, advanced to its end (done = total), then closed;
    with ``--json`` (output for a program) the bar is not wanted. Bugs: the progress
    callback not handed to the study (no bar for a 10000-build study), the bar's label,
    its unit, shown with ``--json``."""
    import sys
    import feeder_model.cli.tolerance_commands as tolerance_commands
    bars = []

    class Bar:
        def __init__(self, total, label, wanted, unit="sample"):
            self.made, self.calls, self.closed = (total, label, wanted, unit), [], False
            bars.append(self)

        def __call__(self, done, total):
            self.calls.append((done, total))

        def close(self):
            self.closed = True

    monkeypatch.setattr(tolerance_commands, "Progress", Bar)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    path = tmp_path / "tol.yaml"
    path.write_text(TOLERANCE_SPEC, encoding="utf-8")
    status, _, _ = run_cli(capsys, "tolerance", "bfv", "--spec", str(path), "--samples", "40",
                           *(["--json"] if json_output else []))
    assert status == 0
    bar, = bars
    total = bar.made[0]
    assert total >= 1 and bar.made[1:] == ("tolerance", not json_output, "chunk")
    assert bar.calls[-1] == (total, total) and all(t == total for _, t in bar.calls)
    assert bar.closed


def test_calibrate_bare_bowl_modes_reads_the_measured_file_or_asks_for_it(capsys, monkeypatch,
                                                                          tmp_path):
    """A bare ``calibrate --bowl-modes``: with ``--measured F`` the fit gets the file's
    ``bowl_modes_hz`` (120 and 250 Hz); without it, one line saying where the modes come
    from, exit 2. Bug: the file's test inverted (the file refused when given, or read when
    there is none)."""
    bfv = feeder_model.load("bfv")
    calls = _bowl_fit_recorder(monkeypatch, bfv)
    measured = tmp_path / "m.yaml"
    measured.write_text("bowl_modes_hz: [120.0, 250.0]\n", encoding="utf-8")
    status, out, err = run_cli(capsys, "calibrate", "bfv", "--bowl-modes", "--measured",
                               str(measured))
    assert (status, err) == (0, "")
    assert [c[1] for c in calls] == [[120.0, 250.0]]
    status, out, err = run_cli(capsys, "calibrate", "bfv", "--bowl-modes")
    assert (status, out) == (2, "")
    assert err == ("feeder-model: error: --bowl-modes: give the measured bowl modes (Hz), or "
                   "--measured FILE with bowl_modes_hz (feeder-model identify --config of a "
                   "flexible feeder writes them)\n")


def test_compare_and_tune_shares_are_signed_from_half_a_tenth_of_a_per_cent():
    """The tables' shares: below 5e-4 (half of the last digit shown) "0.0 %" without a sign
    (no "-0.0 %"); from 5e-4 on signed and rounded to a tenth (5e-4 is 0.05 %: "+0.1 %").
    Bug: the bound's ``<`` as ``<=`` (a change of exactly 0.05 % shown as none)."""
    from feeder_model.cli.analysis_commands import _pct
    assert [_pct(v) for v in (0.0, 4.9e-4, -4.9e-4, 5e-4, -5e-4, 0.123)] == [
        "0.0 %", "0.0 %", "0.0 %", "+0.1 %", "-0.1 %", "+12.3 %"]


def test_tune_text_rows_carry_their_units(capsys):
    """``tune`` (force) and ``tune --by-voltage`` as text: each tuned row's unit word for word
    (SI: Hz, N, m/s^2, rad/s^2, N m; the supply's V, A, m, W) and the voltage scan's header.
    Bugs: a unit in capitals or lower case (``HZ``, ``a`` for the ampere, ``[hz]``)."""
    import re

    def units(out, header):
        lines = out.splitlines()
        start = next(i for i, line in enumerate(lines) if line.startswith(header))
        rows = {}
        for line in lines[start + 2:]:
            if not line.strip():
                break
            cells = re.split(r"\s{2,}", line.strip())
            rows[cells[0]] = cells[1]
        return rows

    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "48", "50",
                               "--target-bowl-accel", "20")
    assert status == 0, err
    assert units(out, "tuned drive") == {
        "drive frequency": "Hz", "magnet force (one magnet)": "N",
        "base_vertical": "m/s^2", "base_tangential": "m/s^2", "base_angular": "rad/s^2",
        "bowl_vertical": "m/s^2", "bowl_tangential": "m/s^2", "bowl_angular": "rad/s^2",
        "floor vertical": "N", "floor tangential": "N", "floor torque": "N m",
        "margin to mode 3": "-", "bowl_vertical, parts mass +50%": "-",
        "bowl_vertical, parts mass -50%": "-"}
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "48", "50",
                               "--target-bowl-accel", "20", "--by-voltage")
    assert status == 0, err
    assert units(out, "tuned supply") == {
        "supply frequency": "Hz", "supply voltage (amplitude)": "V", "coil current, RMS": "A",
        "force at the vibration frequency": "N", "least air gap": "m",
        "electrical power": "W"}
    assert _header_after(out, "") == ["frequency [Hz]", "voltage [V]", "least gap [m]",
                                      "verdict"]


def test_sensitivity_json_is_a_success(capsys):
    """``sensitivity bfv --frequency 49 --json``: exit 0, nothing on stderr, JSON whose
    derivative of f3 by the spring stiffness is that of the model, d ln f3 / d ln k_s by a
    central difference of +-1e-4 by hand. Bug: the JSON path's status 1 (a script reads a
    failure)."""
    import json
    import math
    status, out, err = run_cli(capsys, "sensitivity", "bfv", "--frequency", "49", "--json")
    assert (status, err) == (0, "")
    data = json.loads(out)
    bfv = feeder_model.load("bfv")
    k = bfv.params.spring_stiffness
    up = bfv.with_parameters(spring_stiffness=k * (1 + 1e-4)).natural_frequencies[2]
    down = bfv.with_parameters(spring_stiffness=k * (1 - 1e-4)).natural_frequencies[2]
    expected = (math.log(up) - math.log(down)) / (math.log(1 + 1e-4) - math.log(1 - 1e-4))
    entry, = [p for p in data["parameters"] if p["name"] == "spring_stiffness"]
    assert entry["sensitivities"]["natural_frequency_3"] == pytest.approx(expected, abs=1e-4)


@pytest.mark.parametrize("duration, wanted", [("3600", False), ("3601", True)])
def test_assembly_progress_bar_counts_seconds_past_an_hour(monkeypatch, capsys, duration,
                                                           wanted):
    """``assembly --duration 3601``: one progress bar over the 3601 s of planned time,
    labelled "assembly" and counted in seconds ("s"), handed to the simulation and closed;
    an hour or less, no bar wanted. Bugs: the bar's unit dropped (None: tqdm shows
    "None/s" or fails on a terminal), the hour's bound, the bar not handed over or left
    open."""
    import feeder_model.cli.assembly as assembly_cli
    from feeder_model.assembly import shift
    bars, handed = [], []
    real = shift.simulate_assembly

    class Bar:
        def __init__(self, total, label, wanted, unit="sample"):
            self.made, self.closed = (total, label, wanted, unit), False
            bars.append(self)

        def __call__(self, done, total):
            pass

        def close(self):
            self.closed = True

    def spy(settings, duration_s, seed=0, bucket_s=0.0, progress=None, tables=None):
        handed.append(progress)
        return real(settings, 60.0, seed, bucket_s=bucket_s)

    monkeypatch.setattr(assembly_cli, "Progress", Bar)
    monkeypatch.setattr(shift, "simulate_assembly", spy)
    status, _, err = run_cli(capsys, "assembly", "assembly_example", "--duration", duration,
                             "--json")
    assert (status, err) == (0, "")
    bar, = bars
    assert bar.made == (float(duration), "assembly", wanted, "s")
    assert handed == [bar] and bar.closed


def test_retune_json_with_a_margin_puts_mode_3_above_the_drive(capsys):
    """``retune bfv --measured-f3 51 --drive-frequency 50 --margin 0.05 --json``: the target
    is the drive x (1 + 0.05) = 52.5 Hz, the inferred per-spring stiffness the one whose
    model has mode 3 at 51 Hz (the model by hand), the drive 50 Hz at bfv's 325 N, each
    'new' option's mode 3 on the target and its n k_s the 'new' options' common total (the
    springs in parallel). Bugs: ``--margin``'s ``type=float`` dropped (the text "0.05"
    handed to the retune), the JSON printed as ``null``."""
    import json
    status, out, err = run_cli(capsys, "retune", "bfv", "--measured-f3", "51",
                               "--drive-frequency", "50", "--margin", "0.05", "--json")
    assert (status, err) == (0, "")
    data = json.loads(out)
    assert (data["measured_f3_hz"], data["target_f3_hz"]) == (51.0, pytest.approx(52.5))
    assert (data["drive_frequency_hz"], data["magnet_force_n"]) == (50.0, 325.0)
    bfv = feeder_model.load("bfv")
    k = data["spring_stiffness_inferred"]
    assert bfv.with_parameters(spring_stiffness=k).natural_frequencies[2] == pytest.approx(
        51.0, abs=2e-4)
    new = [o for o in data["options"] if o["springs"] == "new"]
    total = new[0]["spring_count"] * new[0]["spring_stiffness"]
    assert len(new) >= 3
    for o in new:
        assert o["spring_count"] * o["spring_stiffness"] == pytest.approx(total, rel=1e-9)
        assert o["mode3_hz"] == pytest.approx(52.5, rel=1e-5)


def test_tune_feed_rate_json_is_the_hand_built_result(capsys, feed_recorder):
    """``tune --target-feed-rate 30 --json`` with the search's result built here: the JSON
    holds that result's numbers (47.5 Hz, 12.25 N, 30.5 parts/min, its one candidate, the
    floor torque 1.5 N m) under the documented keys, exit 0. Bug: the JSON printed as
    ``null`` (or another object's)."""
    import json
    calls, result = feed_recorder
    result.append(_feed_tuning([_candidate(47.5, 12.25, 30.5)]))
    status, out, err = run_cli(capsys, "tune", "bfv", "--band", "45", "55", "--target-feed-rate",
                               "30", "--json")
    assert (status, err) == (0, "")
    data = json.loads(out)
    assert (data["frequency_hz"], data["magnet_force_n"], data["feed_rate_parts_per_min"]) == (
        47.5, 12.25, 30.5)
    assert data["floor_torque_n_m"] == 1.5 and data["exact"] is True
    assert [c["frequency_hz"] for c in data["candidates"]] == [47.5]
