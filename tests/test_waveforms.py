"""Drive waveforms, phase and schedules (feeder_model.dynamics.waveforms) against their definitions and
Fourier analysis done here by FFT."""

import math

import numpy as np
import pytest

from feeder_model import SimulationError
from feeder_model.dynamics.waveforms import (DriveSchedule, drive_program, harmonic_coefficients,
                                    highest_significant_harmonic, read_schedule, waveform_values)


@pytest.mark.parametrize("waveform", ["sine", "half_wave", "full_wave"])
def test_harmonic_coefficients_equal_fft_of_the_waveform(waveform):
    """The closed-form cosine series equals an FFT of w(phi) (to 1e-9 for the first 12 orders).
    Catches a wrong sign or factor in -4 sin(n pi/2) / (pi n (n^2 - 4))."""
    n = 1 << 16
    phi = 2 * np.pi * np.arange(n) / n
    spectrum = np.fft.rfft(waveform_values(waveform, phi)) / n
    fft_cosine = np.concatenate(([spectrum[0].real], 2 * spectrum[1:12].real))
    assert harmonic_coefficients(waveform, 11) == pytest.approx(fft_cosine, abs=1e-9)
    assert np.max(np.abs(spectrum[1:12].imag)) < 1e-12   # even in phi: a cosine series


def test_half_wave_numbers_of_the_issue():
    """half_wave: mean 0.25, fundamental 4/(3 pi) = 0.424, 2nd 0.25, 3rd 4/(15 pi) = 0.085, no
    even harmonic above the 2nd; full_wave: mean 1/2, 2nd 1/2, nothing else."""
    c = harmonic_coefficients("half_wave", 8)
    assert c[:4] == pytest.approx([0.25, 4 / (3 * math.pi), 0.25, 4 / (15 * math.pi)], rel=1e-14)
    assert c[4] == 0.0 and c[6] == 0.0 and c[8] == 0.0
    assert harmonic_coefficients("full_wave", 4) == pytest.approx([0.5, 0, 0.5, 0, 0])


def test_highest_significant_harmonic():
    """Significant: >= 1 % of the peak force. half_wave's 5th is 4/(105 pi) = 1.2 %, its 7th
    0.4 %; full_wave vibrates at 2f only."""
    assert [highest_significant_harmonic(w) for w in ("sine", "half_wave", "full_wave")] == \
        [1, 5, 2]


def test_schedule_phase_is_the_exact_integral():
    """Phase of a piecewise-linear frequency = 2 pi x trapezoid areas (hand-computed: 0 -> 1 s
    40 -> 60 Hz is 50 cycles, then 60 Hz for 0.5 s is 30 more). Before the first row the first
    row's values hold.

    Inside the ramp (a nonzero slope and a nonzero time since the knot), by hand: at 1.0 s,
    20 + (40 + 50) / 2 x 0.5 = 42.5 cycles; at 1.25 s, 20 + (40 + 55) / 2 x 0.75 = 55.625; at
    0.25 s (held 40 Hz) 10. Bugs caught: the quadratic term without its 1/2 (43.75, 57.5),
    the slope of the next segment or none (40.0, 50.0), the knot's frequency taken at the end
    of the step (45.0), the time since the knot measured from 0."""
    s = DriveSchedule.from_rows([(0.5, 40.0, 100.0), (1.5, 60.0, 200.0)])
    assert s.phase_at(np.array([0.5, 1.5, 2.0])) / (2 * math.pi) == pytest.approx(
        [20.0, 70.0, 100.0], rel=1e-14)
    assert s.phase_at(np.array([0.25, 1.0, 1.25])) / (2 * math.pi) == pytest.approx(
        [10.0, 42.5, 55.625], rel=1e-14)
    assert s.force_at(np.array([0.0, 1.0, 3.0])) == pytest.approx([100.0, 150.0, 200.0])
    # Three rows from t = 0 with distinct frequencies, segments of 1 s and 0.5 s (slopes of
    # 10 and 40 Hz/s: dividing by the segment's length differs from multiplying), by hand:
    # 21.25 cycles at 0.5 s, 45 at 1 s, 45 + (50 + 60) / 2 x 0.25 = 58.75 at 1.25 s, 75 at
    # 1.5 s, 75 + 70 x 0.5 = 110 at 2 s. Bugs caught: the slope times the segment length, a
    # trapezoid over the wrong pair of rows.
    three = DriveSchedule.from_rows([(0.0, 40.0, 100.0), (1.0, 50.0, 100.0),
                                     (1.5, 70.0, 100.0)])
    assert three.phase_at(np.array([0.5, 1.0, 1.25, 1.5, 2.0])) / (2 * math.pi) == pytest.approx(
        [21.25, 45.0, 58.75, 75.0, 110.0], rel=1e-14)


@pytest.mark.parametrize("rows,start", [
    ([], "schedule: no rows"),
    ([(0.0, 49.0)], "schedule row 1: [0.0, 49.0]: expected three finite numbers"),
    ([(0.0, "x", 1.0)], "schedule row 1: [0.0, 'x', 1.0]: expected three numbers"),
    ([(0.0, 49.0, 100.0), (0.0, 50.0, 100.0)], "schedule row 2: time_s=0.0: times must "
                                               "increase strictly"),
    ([(-1.0, 49.0, 100.0)], "schedule row 1: time_s=-1.0: must not be negative"),
    ([(0.0, -49.0, 100.0)], "schedule row 1: frequency_hz=-49.0"),
    ([(0.0, 49.0, float("nan"))], "schedule row 1: [0.0, 49.0, nan]: expected three finite"),
])
def test_malformed_schedules(rows, start):
    with pytest.raises(SimulationError) as info:
        DriveSchedule.from_rows(rows)
    assert str(info.value).startswith(start)


def test_schedule_csv_header_comments_and_line_numbers(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("# sweep\ntime_s,frequency_hz,force_n\n0,40,100\n2,60,100\n")
    s = read_schedule(path)
    assert s.time_s.tolist() == [0.0, 2.0] and s.frequency_hz.tolist() == [40.0, 60.0]
    path.write_text("time_s,frequency_hz,force_n\n0,40,100\n1,abc,100\n")
    with pytest.raises(SimulationError, match=r"line 3: \['1', 'abc', '100'\]: expected three"):
        read_schedule(path)
    with pytest.raises(SimulationError, match="cannot read"):
        read_schedule(tmp_path / "missing.csv")


def test_program_envelope_ramp_times_schedule():
    """The soft start multiplies the schedule's force: at t = 0.5 s of a 1 s ramp on 100 -> 300
    N over 2 s, 0.5 x 150 N."""
    program = drive_program("sine", None, 0.0, ramp_s=1.0,
                            schedule=[(0.0, 49.0, 100.0), (2.0, 49.0, 300.0)])
    assert program.envelope_at(np.array([0.5, 1.0, 3.0])) == pytest.approx([75.0, 200.0, 300.0])
    assert program.settled_from_s == 2.0


def test_schedule_columns_are_read_by_their_header_names(tmp_path):
    """Issue 17 item 15: header names were ignored, so reordered columns were misread
    (frequency 100 Hz, force 40 N here). Catches: positional reading under a header."""
    path = tmp_path / "s.csv"
    path.write_text("# reordered\nforce_n,time_s,frequency_hz\n100,0,40\n200,2,60\n")
    s = read_schedule(path)
    assert s.time_s.tolist() == [0.0, 2.0]
    assert s.frequency_hz.tolist() == [40.0, 60.0] and s.force_n.tolist() == [100.0, 200.0]


@pytest.mark.parametrize("text, message", [
    ("time_s;frequency_hz;force_n\n0;40;100\n",
     "line 1: 'time_s;frequency_hz;force_n': fields separated by ';': a schedule is "
     "comma-separated"),
    ("0;40;100\n1;50;100\n", "line 1: '0;40;100': fields separated by ';'"),
    ("title\ntime_s,frequency_hz,force_n\n0,40,100\n",
     "line 1: header ['title']: unknown 'title'; missing time_s, frequency_hz, force_n"),
    ("time_s,frequency_hz,force_n\nunits,Hz,N\n0,40,100\n",
     "line 2: ['units', 'Hz', 'N']: expected three numbers time_s,frequency_hz,force_n "
     "(only the first line may be a header)"),
    ("time_s,freq_hz,force_n\n0,40,100\n",
     "line 1: header ['time_s', 'freq_hz', 'force_n']: unknown 'freq_hz'; missing "
     "frequency_hz"),
    ("time_s,time_s,force_n\n0,40,100\n",
     "line 1: header ['time_s', 'time_s', 'force_n']: missing frequency_hz; repeated time_s"),
])
def test_schedule_lines_are_never_skipped_silently(tmp_path, text, message):
    """Issue 17 item 15: any number of leading non-numeric lines were skipped (a
    ';'-separated file then gave "no rows"). Catches: a header guessed from anything that is
    not a number, or a ';' file read as one column."""
    path = tmp_path / "s.csv"
    path.write_text(text)
    with pytest.raises(SimulationError) as info:
        read_schedule(path)
    assert str(info.value).startswith(f"schedule={str(path)!r} {message}")


def test_what_is_held_before_a_late_first_row_is_said(tmp_path, capsys):
    """Issue 17 item 15: a schedule starting after t = 0 was silently held. The program is
    the first row's drive from 0 to its time (np.interp holds the end values), and the CLI
    says so on stderr. Catches: a silent hold, or a drive off before the first row."""
    path = tmp_path / "late.csv"
    path.write_text("time_s,frequency_hz,force_n\n0.05,40,100\n0.1,45,150\n")
    s = read_schedule(path)
    assert s.held_before_first_row() == ("the schedule starts at t = 0.05 s: its first row "
                                         "(40 Hz, 100 N) is held from t = 0")
    assert s.frequency_at(0.0) == 40.0 and s.force_at(0.02) == 100.0
    assert DriveSchedule.from_rows([(0.0, 40.0, 100.0)]).held_before_first_row() is None
    from feeder_model.cli import main
    assert main(["simulate", "bfv", "--schedule", str(path), "--duration", "0.2"]) == 0
    err = capsys.readouterr().err
    assert "feeder-model: note: the schedule starts at t = 0.05 s: its first row (40 Hz, " \
           "100 N) is held from t = 0" in err


def test_constant_drive_settles_at_the_end_of_its_soft_start():
    """A constant drive (one row, no schedule) with a 1.5 s soft start is constant from 1.5 s,
    without one from 0 s; a schedule ending at 2 s with a 3 s ramp settles at 3 s (the later).
    Bug caught: ``settled_from_s`` ignoring the ramp of a constant drive (0 s: the settling
    time and the steady state of ``simulate`` would be taken from inside the ramp), or taking
    the earlier of the two ends."""
    assert drive_program("sine", 49.0, 100.0, ramp_s=1.5).settled_from_s == 1.5
    assert drive_program("half_wave", 49.0, 100.0).settled_from_s == 0.0
    program = drive_program("sine", None, 0.0, ramp_s=3.0,
                            schedule=[(0.0, 49.0, 100.0), (2.0, 49.0, 300.0)])
    assert program.settled_from_s == 3.0


def test_program_force_is_the_envelope_times_the_waveform():
    """By hand, a 200 N full wave at 50 Hz with a 1 s linear soft start: at 0.5025 s the
    envelope is 100.5 N and the phase 2 pi x 25.125 (45 deg), cos^2 = 1/2: 50.25 N; at 0.5 s,
    100 N x cos^2(0) = 100 N; after the ramp at 1.005 s, 200 N x cos^2(90 deg) = 0. Bugs caught:
    the envelope divided by the waveform, the sine's values for the full wave, the envelope or
    the phase taken at another time."""
    program = drive_program("full_wave", 50.0, 200.0, ramp_s=1.0)
    assert program.force_at(np.array([0.5025, 0.5, 1.005])) == pytest.approx(
        [50.25, 100.0, 0.0], abs=1e-9)


def test_unknown_waveforms_are_named_with_the_accepted_ones():
    """One line naming the value and the three accepted names, from every entry point.
    Bugs caught: a waveform check dropped (harmonic_coefficients of "square" as a half
    wave), a non-string accepted, the message lost."""
    message = "waveform='square': unknown, expected one of sine, half_wave, full_wave"
    for call in (lambda: harmonic_coefficients("square", 5),
                 lambda: waveform_values("square", 0.0),
                 lambda: drive_program("square", 49.0, 100.0)):
        with pytest.raises(SimulationError) as info:
            call()
        assert str(info.value) == message
    with pytest.raises(SimulationError, match=r"^waveform=3: unknown"):
        drive_program(3, 49.0, 100.0)


@pytest.mark.parametrize("max_order, expected", [
    (0, {"sine": [0.0], "half_wave": [0.25], "full_wave": [0.5]}),
    (1, {"sine": [0.0, 1.0], "half_wave": [0.25, 4 / (3 * math.pi)], "full_wave": [0.5, 0.0]}),
    (2, {"sine": [0.0, 1.0, 0.0], "half_wave": [0.25, 4 / (3 * math.pi), 0.25],
         "full_wave": [0.5, 0.0, 0.5]}),
])
def test_harmonic_coefficients_truncated_below_the_second_order(max_order, expected):
    """The series cut at orders 0, 1 and 2 are the first terms of the closed forms (mean 1/4
    or 1/2, fundamental 4/(3 pi), 2nd harmonic 1/4 or 1/2). Bugs caught: the 2nd harmonic
    set only from max_order 3 on (> 2 for >= 2), or written past the end (the sine's
    fundamental at order 0 was an IndexError)."""
    for waveform, values in expected.items():
        assert harmonic_coefficients(waveform, max_order) == pytest.approx(values, rel=1e-14)


def test_soft_start_factor_by_hand():
    """min(1, t / ramp) clipped at 0 before the start: a 2 s ramp at -1, 0, 0.5, 2, 3 s is 0,
    0, 0.25, 1, 1; no ramp is 1 at every time, t = 0 included (never 0/0). Bugs caught: the
    clip bounds changed, the no-ramp branch taken only for negative ramps (0/0 = nan at t = 0)."""
    from feeder_model.dynamics.waveforms import ramp_factor
    assert ramp_factor(2.0, [-1.0, 0.0, 0.5, 2.0, 3.0]).tolist() == [0.0, 0.0, 0.25, 1.0, 1.0]
    assert ramp_factor(0.0, np.array([0.0, 1.0])).tolist() == [1.0, 1.0]


@pytest.mark.parametrize("ramp, message", [
    (True, "ramp_s=True: must be a number of seconds"),
    ("1", "ramp_s='1': must be a number of seconds"),
    (None, "ramp_s=None: must be a number of seconds"),
    (-0.5, "ramp_s=-0.5: must be within [0, 600] s"),
    (600.5, "ramp_s=600.5: must be within [0, 600] s"),
    (float("inf"), "ramp_s=inf: must be within [0, 600] s"),
    (float("nan"), "ramp_s=nan: must be within [0, 600] s"),
])
def test_bad_soft_starts_are_named(ramp, message):
    """A soft start is a finite number of seconds in [0, 600] (controllers offer 0.1-10 s);
    bool is not a number here. Bugs caught: True taken as 1 s, the bounds open or moved, an
    infinite ramp accepted, the message lost."""
    with pytest.raises(SimulationError) as info:
        drive_program("sine", 49.0, 100.0, ramp_s=ramp)
    assert str(info.value) == message


def test_soft_starts_at_the_limits_and_of_numpy_numbers_are_accepted():
    """0 s (none) and 600 s are valid, and so are numpy integers and floats (a value read
    from an array). Bugs caught: the interval open at either end, numpy numbers refused."""
    assert drive_program("sine", 49.0, 100.0, ramp_s=0).ramp_s == 0.0
    assert drive_program("sine", 49.0, 100.0, ramp_s=600.0).ramp_s == 600.0
    assert drive_program("sine", 49.0, 100.0, ramp_s=np.int64(2)).ramp_s == 2.0
    assert drive_program("sine", 49.0, 100.0, ramp_s=np.float32(0.5)).ramp_s == 0.5


def test_a_validated_schedule_is_read_only():
    """The rows are validated once: writing into a schedule's columns afterwards (a negative
    time, a frequency of 0) must fail rather than bypass the checks. Bug caught: the columns
    copied after being made read-only (the copies writable)."""
    s = DriveSchedule.from_rows([(0.0, 40.0, 100.0), (1.0, 50.0, 200.0)])
    for column in (s.time_s, s.frequency_hz, s.force_n):
        with pytest.raises(ValueError, match="read-only"):
            column[0] = -1.0
    assert s.time_s.tolist() == [0.0, 1.0] and s.force_n.tolist() == [100.0, 200.0]


def test_schedule_row_labels_in_messages():
    """Default labels count rows from 1; given labels name the row instead. Bug caught:
    labels off by one (the second row's error named 'row 1' or 'line 2')."""
    with pytest.raises(SimulationError, match=r"^schedule row 2: frequency_hz=50000\.0"):
        DriveSchedule.from_rows([(0.0, 49.0, 1.0), (1.0, 5e4, 1.0)])
    with pytest.raises(SimulationError) as info:
        DriveSchedule.from_rows([(0.0, 49.0, 1.0), (1.0, 49.0, -5.0)], source="prog",
                                labels=["A", "B"])
    assert str(info.value).startswith("prog B: magnet_force_n=-5.0")


def test_program_with_a_two_row_schedule_follows_it():
    """A two-row schedule 40 -> 60 Hz over 0..2 s, half_wave: the frequency is interpolated
    (50 Hz at 1 s), the phase is the trapezoid 2 pi (40 + 50) / 2 x 1 = 2 pi 45 at 1 s, and the
    highest significant harmonic of the program is the 5th of 60 Hz: 300 Hz. Bugs caught:
    the constant-drive branch taken for a schedule (40 Hz, 2 pi 40), the harmonic of the
    first row's frequency (200 Hz)."""
    program = drive_program("half_wave", None, 0.0,
                            schedule=[(0.0, 40.0, 100.0), (2.0, 60.0, 100.0)])
    assert program.frequency_at(np.array([1.0])).tolist() == [50.0]
    assert program.phase_at(np.array([1.0]))[0] == pytest.approx(2 * math.pi * 45.0, rel=1e-14)
    assert program.highest_harmonic_hz == 300.0
    assert program.envelope_at(np.array([1.0])).tolist() == [100.0]
    constant = drive_program("full_wave", 49.0, 80.0)
    assert constant.highest_harmonic_hz == 98.0
    assert constant.frequency_at(np.array([0.0, 7.0])).tolist() == [49.0, 49.0]
    assert constant.envelope_at(np.array([0.0, 7.0])).tolist() == [80.0, 80.0]


def test_drive_program_needs_exactly_one_of_a_frequency_and_a_schedule(tmp_path):
    """Neither, or both, is an error naming frequency_hz; a bad frequency is a SimulationError
    naming it; a schedule given as a path (str or Path), as rows or as a DriveSchedule gives
    the same program. Bugs caught: the checks swapped or dropped, a path read as rows."""
    with pytest.raises(SimulationError) as info:
        drive_program("sine", None, 100.0)
    assert str(info.value) == "frequency_hz: required unless a schedule gives the drive"
    rows = [(0.0, 40.0, 100.0), (1.0, 50.0, 100.0)]
    with pytest.raises(SimulationError) as info:
        drive_program("sine", 49.0, 100.0, schedule=rows)
    assert str(info.value) == ("frequency_hz=49.0: give either a frequency or a schedule, "
                               "not both")
    with pytest.raises(SimulationError, match=r"^frequency_hz=-1"):
        drive_program("sine", -1.0, 100.0)
    path = tmp_path / "s.csv"
    path.write_text("0,40,100\n1,50,100\n")
    for schedule in (str(path), path, rows, DriveSchedule.from_rows(rows)):
        program = drive_program("sine", None, 0.0, schedule=schedule)
        assert program.schedule.frequency_hz.tolist() == [40.0, 50.0]


def schedule_error(path, text):
    """The message of read_schedule for a file of this text."""
    path.write_text(text)
    with pytest.raises(SimulationError) as info:
        read_schedule(path)
    return str(info.value)


def test_schedule_csv_details(tmp_path):
    """Blank lines, lines of empty fields and indented comments are skipped; fields are
    stripped; an upper-case header names the columns; a short numeric line gets no header
    hint; the header error ends with the accepted columns; a missing file names the reason
    (strerror), a non-UTF-8 one the decoding error. Bugs caught: empty lines read as rows,
    the header matched case-sensitively, the hint on every short line, a message cut short."""
    path = tmp_path / "s.csv"
    path.write_text("\n  # note\n,,\nFORCE_N , Time_S,frequency_hz\n 100 , 0 ,40\n\n200,1,60\n")
    s = read_schedule(path)
    assert (s.time_s.tolist(), s.frequency_hz.tolist(), s.force_n.tolist()) == \
        ([0.0, 1.0], [40.0, 60.0], [100.0, 200.0])
    assert s.held_before_first_row() is None
    src = f"schedule={str(path)!r}"
    message = schedule_error(path, "0,40,100\n1,50\n")
    assert message == (f"{src} line 2: ['1', '50']: expected three numbers "
                       "time_s,frequency_hz,force_n")
    message = schedule_error(path, "time_s,frequency_hz\n0,40\n")
    assert message == (f"{src} line 1: header ['time_s', 'frequency_hz']: missing "
                       "force_n (the columns are time_s,frequency_hz,force_n, in any "
                       "order)")
    message = schedule_error(path, "# nothing\n\n")
    assert message == f"{src}: no rows (expected time_s, frequency_hz, force_n)"
    path.write_bytes(b"\xff0,40,100\n")
    with pytest.raises(SimulationError) as info:
        read_schedule(path)
    assert str(info.value).startswith(f"{src}: cannot read: 'utf-8' codec can't decode byte 0xff")
    missing = tmp_path / "missing.csv"
    with pytest.raises(SimulationError) as info:
        read_schedule(missing)
    assert str(info.value) == f"schedule={str(missing)!r}: cannot read: No such file or directory"


def test_schedule_messages_in_full(tmp_path):
    """The whole of each message, not only its start: the row that is not three numbers and
    the times that do not increase end with what to give; a CSV row that read_schedule
    accepts as numbers but from_rows refuses is named by its file and line; a header names
    every unknown and repeated column, and says nothing is missing when nothing is; a
    non-number after the first line gets the header hint, a non-number after the first
    field does not. Bugs caught: the ends of the messages lost, a line named 'row 1' or by
    'schedule' instead of the file, the lists of columns run together, an empty 'missing',
    the hint decided on the second field."""
    with pytest.raises(SimulationError) as info:
        DriveSchedule.from_rows([(0.0, "x", 1.0)])
    assert str(info.value) == ("schedule row 1: [0.0, 'x', 1.0]: expected three numbers "
                               "time_s, frequency_hz, force_n")
    with pytest.raises(SimulationError) as info:
        DriveSchedule.from_rows([(0.0, 49.0, 1.0), (0.0, 49.0, 1.0)])
    assert str(info.value) == ("schedule row 2: time_s=0.0: times must increase strictly (for "
                               "a step, give two rows a short time apart, e.g. 1 ms)")
    path = tmp_path / "s.csv"
    src = f"schedule={str(path)!r}"
    cases = {
        "# t, f, F\n0,40,100\n-1,40,100\n": "line 3: time_s=-1.0: must not be negative",
        "time_s,frequency_hz,force_n,a,b,a,b\n":
            "line 1: header ['time_s', 'frequency_hz', 'force_n', 'a', 'b', 'a', 'b']: "
            "unknown 'a', 'b', 'a', 'b'; repeated a, b (the columns are "
            "time_s,frequency_hz,force_n, in any order)",
        "time_s,frequency_hz,force_n\n0,40,100\nabc,50,100\n":
            "line 3: ['abc', '50', '100']: expected three numbers time_s,frequency_hz,force_n "
            "(only the first line may be a header)",
        "0,40,100\n1,abc,100\n":
            "line 2: ['1', 'abc', '100']: expected three numbers time_s,frequency_hz,force_n",
    }
    for text, message in cases.items():
        assert schedule_error(path, text) == f"{src} {message}"


def test_one_row_schedule_and_constant_drive_from_t0():
    """A one-row schedule holds its row from t = 0: phase 2 pi 40 t (10 cycles at 0.25 s, 40
    at 1 s, before and after its 0.5 s); a constant drive is the one-row schedule (0 s, f,
    F), held from 0 with nothing to say. Bugs caught: the late start of a schedule tested
    on its second row (an IndexError for one row), a constant drive starting at 1 s."""
    s = DriveSchedule.from_rows([(0.5, 40.0, 100.0)])
    assert s.phase_at(np.array([0.25, 1.0])) / (2 * math.pi) == pytest.approx([10.0, 40.0],
                                                                            rel=1e-14)
    constant = drive_program("sine", 49.0, 100.0).schedule
    assert (constant.time_s.tolist(), constant.frequency_hz.tolist(),
            constant.force_n.tolist()) == ([0.0], [49.0], [100.0])
    assert constant.held_before_first_row() is None
