"""feeder-model identify on lab files as they come (issue 25 items 11, 14, 19, 26): samples
that are not finite, units other than SI, a bag whose response covers only part of the
force's span, a UTF-8 byte-order mark, ragged rows, a descending FRF axis, a record too short
for the default band. Each is one line and exit 2, or read right; none is a traceback or a
wrong number.
"""

import math

import numpy as np
import pytest

from feeder_model.cli.main import main
from feeder_model.measurement import MeasurementError, read_csv, read_data

from impact_reference import PAPER_FEEDERS, hammer_force, simulate, write_csv, write_uff
from lab_data import IMU_SCHEMA, write_uff_frf

pytest.importorskip("pyuff")
pytest.importorskip("sdypy.EMA")

LBF_IN_N = 0.45359237 * 9.80665     # the international pound-force (exact by definition)
RESPONSES = ["--response", "base_vertical=base_vertical",
             "--response", "bowl_vertical=bowl_vertical"]


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A short independent impact test of the BFV (1 kHz, 20 s, five hits), as CSV."""
    folder = tmp_path_factory.mktemp("files")
    t, force = hammer_force(1000.0, 20.0, 1.3, 4.0, 5, pulse_s=0.005, peak_n=300.0, seed=1)
    channels = simulate(PAPER_FEEDERS["bfv"], t, force, "vertical", noise=0.005, seed=5)
    channels = {k: channels[k] for k in ("force", "base_vertical", "bowl_vertical")}
    path = write_csv(t, channels, folder / "hits.csv")
    return {"t": t, "channels": channels, "csv": path, "folder": folder,
            "text": path.read_text(encoding="utf-8")}


def _error_line(capsys, argv):
    """The command's one error line (exit 2, nothing else on stderr)."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("feeder-model: error: "), err
    return err[0][len("feeder-model: error: "):]


def _identify(path):
    return ["identify", str(path), "--excitation", "force", *RESPONSES]


def _uff_with_text(record, path, sample, word):
    """The record as UFF 58 with one bowl sample written as ``word`` (NaN, inf) the way a
    DAQ's exporter writes it (pyuff itself writes inf as 1.797e308 and NaN as 0)."""
    channels = dict(record["channels"])
    bowl = channels["bowl_vertical"].copy()
    bowl[sample] = 1.2345678901e-3
    channels["bowl_vertical"] = bowl
    write_uff(record["t"], channels, path)
    text = path.read_text()
    assert text.count("1.23456789010e-03") == 1
    path.write_text(text.replace("1.23456789010e-03", word.rjust(len("1.23456789010e-03"))))
    return path


@pytest.mark.parametrize("word", ["inf", "NaN", "-inf"])
def test_a_uff_sample_not_finite_is_the_csv_readers_line(record, capsys, word):
    """Issue 25 items 11 and 26: an inf in a UFF 58 record gave an IndexError traceback in
    excited_band, a NaN "no resonance peak between ..."; the CSV reader says "a value is not
    finite". Catches a UFF path that passes the samples on unchecked."""
    path = _uff_with_text(record, record["folder"] / f"bad_{word}.uff", 5000, word)
    line = _error_line(capsys, _identify(path))
    assert line == f"{path}: record 'bowl_vertical', sample 5000: a value is not finite"


def test_pyuffs_stand_in_for_inf_is_refused_too(record, capsys):
    """pyuff writes an inf sample as the largest float (1.797e308) and reads it back as a
    finite number; its square overflows the spectra to inf (the IndexError of item 11).
    Catches a check on np.isfinite alone."""
    channels = dict(record["channels"])
    bowl = channels["bowl_vertical"].copy()
    bowl[777] = np.inf
    channels["bowl_vertical"] = bowl
    path = write_uff(record["t"], channels, record["folder"] / "pyuff_inf.uff")
    line = _error_line(capsys, _identify(path))
    assert line == f"{path}: record 'bowl_vertical', sample 777: a value is not finite"


def test_a_csv_value_not_finite_names_its_line_and_column(record, tmp_path, capsys):
    """The CSV reader's message names the line of the file and the column (it said "data
    row N", counting from the first data row, which is not the line an editor shows)."""
    lines = record["text"].splitlines()
    cells = lines[101].split(",")
    cells[2] = "inf"
    lines[101] = ",".join(cells)
    path = tmp_path / "inf.csv"
    path.write_text("\n".join(lines) + "\n")
    assert _error_line(capsys, _identify(path)) == \
        f"{path}: line 102, column 'base_vertical': a value is not finite"


@pytest.mark.parametrize("unit, kind, column", [
    ("V", "response", "bowl_vertical"), ("mV", "response", "bowl_vertical"),
    ("mg", "response", "bowl_vertical"), ("lb", "excitation", "force"),
    ("g", "excitation", "force"), ("N", "response", "bowl_vertical")])
def test_a_unit_that_cannot_be_converted_is_refused_naming_the_column(
        record, tmp_path, capsys, unit, kind, column):
    """Issue 25 item 14: a column ``bowl_vertical [V]`` was taken as m/s^2 (a zp/zb ratio 100 x
    wrong, written for calibrate). Catches an unknown unit taken as SI and a known unit of
    the wrong quantity (a force in g, an acceleration in N) passed on."""
    old = "force [N]" if column == "force" else f"{column} [m/s^2]"
    path = tmp_path / "units.csv"
    path.write_text(record["text"].replace(old, f"{column} [{unit}]"))
    known = "N, kN, lbf" if kind == "excitation" else "m/s^2, mm/s^2, g"
    quantity, si = ("force", "N") if kind == "excitation" else ("acceleration", "m/s^2")
    assert _error_line(capsys, _identify(path)) == (
        f"{path}: {kind} {column!r}: unit {unit!r} is not a unit of {quantity} that can be "
        f"converted to {si} (known: {known})")


def test_known_units_are_converted_lbf_kn_g_mm_per_s2(record, tmp_path):
    """Catches a factor missing or wrong: 1 lbf = 0.45359237 kg x 9.80665 m/s^2 (by
    definition), 1 kN = 1000 N, 1 g = 9.80665 m/s^2, 1 mm/s^2 = 0.001 m/s^2; and a response
    in lbf identifies the same frequencies as in N."""
    path = tmp_path / "lbf.csv"
    path.write_text("time [s],force [lbf],a [kN],b [g],c [mm/s^2],d [m/s^2],e [m/s2],"
                    "f [m/s\u00b2],h [N]\n0,1,1,1,1,1,1,1,1\n0.001,2,2,2,2,2,2,2,2\n"
                    "0.002,-1,-1,-1,-1,-1,-1,-1,-1\n", encoding="utf-8")
    r = read_csv(path)
    assert list(r.channel("force")) == pytest.approx([LBF_IN_N, 2 * LBF_IN_N, -LBF_IN_N],
                                                     rel=1e-12)
    assert list(r.channel("a")) == pytest.approx([1e3, 2e3, -1e3], rel=1e-12)
    assert list(r.channel("b")) == pytest.approx([9.80665, 19.6133, -9.80665], rel=1e-12)
    assert list(r.channel("c")) == pytest.approx([1e-3, 2e-3, -1e-3], rel=1e-12)
    for name in ("d", "e", "f", "h"):
        assert list(r.channel(name)) == [1.0, 2.0, -1.0]
    assert r.units == {"force": "N", "a": "N", "b": "m/s^2", "c": "m/s^2", "d": "m/s^2",
                       "e": "m/s^2", "f": "m/s^2", "h": "N"}


def test_a_utf8_byte_order_mark_is_read_as_no_mark(record, tmp_path):
    """Issue 25 item 26: Excel's "CSV UTF-8" starts with a byte-order mark, and the first
    column read as "\\ufefftime": "no time column". Catches the file read without utf-8-sig."""
    path = tmp_path / "excel.csv"
    path.write_text(record["text"], encoding="utf-8-sig")
    assert path.read_bytes()[:3] == b"\xef\xbb\xbf"
    with_mark, plain = read_csv(path), read_csv(record["csv"])
    assert with_mark.sample_rate_hz == pytest.approx(1000.0, rel=1e-9)
    assert set(with_mark.channels) == set(plain.channels)
    for name in plain.channels:
        assert np.array_equal(with_mark.channels[name], plain.channels[name])


def test_a_ragged_csv_names_the_line(record, tmp_path, capsys):
    """Issue 25 item 26: a row with a cell missing gave numpy's advice about ``usecols``.
    Catches the row not named (by its line in the file) or the check skipped."""
    lines = record["text"].splitlines()
    lines[40] = ",".join(lines[40].split(",")[:3])
    path = tmp_path / "ragged.csv"
    path.write_text("\n".join(lines[:200]) + "\n")
    assert _error_line(capsys, _identify(path)) == \
        f"{path}: line 41: 3 values, the header names 4 columns"
    lines[40] = lines[41].replace(",", ",x", 1)
    path.write_text("\n".join(lines[:200]) + "\n")
    assert _error_line(capsys, _identify(path)).startswith(f"{path}: line 41: 'x")


def test_a_descending_frf_axis_is_named_as_such(tmp_path, capsys):
    """Issue 25 item 26: FRFs on descending lines said "time: not uniformly sampled (steps
    from -0.0625 to -0.0625 s)": wrong axis, wrong unit, and the steps are uniform. Catches
    the time message reused for frequency lines."""
    f = np.arange(0.0, 50.0, 0.0625)[::-1].copy()
    h = 1.0 / (1e4 - (2 * np.pi * f) ** 2 + 2j * np.pi * f * 5.0)
    path = write_uff_frf(f, {"bowl": h}, {"bowl": np.ones_like(f)}, tmp_path / "desc.uff")
    assert _error_line(capsys, ["identify", str(path), "--excitation", "1", "--response",
                                "bowl_vertical=bowl"]) == (
        f"{path}: frequency lines: frequency: not ascending (49.9375 then 49.875 Hz at "
        "values 0-1): the frequency axis must increase")


def test_a_50_row_record_is_too_short_without_blaming_a_band_never_given(record, tmp_path,
                                                                          capsys):
    """Issue 25 item 26: 50 rows (0.05 s) gave "--band=58.8,100: must lie within ..." though
    no --band was given. Catches the --band message for the default band; a --band the user
    gave keeps it."""
    path = tmp_path / "short.csv"
    path.write_text("\n".join(record["text"].splitlines()[:51]) + "\n")
    line = _error_line(capsys, _identify(path))
    assert "--band" not in line and line.startswith(f"{path}: record too short: ")
    assert _error_line(capsys, _identify(path) + ["--band", "60", "100"]).startswith(
        "--band=60,100: must lie within the measured lines")


def _partial_bag(path, force_span, imu_span, rate=500.0):
    """A bag: the force on /drive/force (std_msgs/Float64, log time) over ``force_span`` (s)
    and the bowl's Imu (stamped) over ``imu_span``; the bowl reads the sample's time
    (m/s^2), so a held value shows."""
    from mcap_ros2.writer import Writer
    with open(path, "wb") as stream:
        writer = Writer(stream)
        imu = writer.register_msgdef("sensor_msgs/msg/Imu", IMU_SCHEMA)
        scalar = writer.register_msgdef("std_msgs/msg/Float64", "float64 data\n")
        zeros9 = [0.0] * 9
        for t in np.arange(round(force_span[0] * rate), round(force_span[1] * rate)) / rate:
            ns = int(round(t * 1e9))
            writer.write_message("/drive/force", scalar, {"data": math.sin(t)}, log_time=ns,
                                 publish_time=ns)
        for t in np.arange(round(imu_span[0] * rate), round(imu_span[1] * rate)) / rate:
            ns = int(round(t * 1e9))
            sec, nanosec = divmod(ns, 1_000_000_000)
            writer.write_message("/sensor/bowl_imu", imu, {
                "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": "bowl"},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                "orientation_covariance": zeros9,
                "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0},
                "angular_velocity_covariance": zeros9,
                "linear_acceleration": {"x": 0.0, "y": 0.0, "z": float(t)},
                "linear_acceleration_covariance": zeros9}, log_time=ns, publish_time=ns)
        writer.finish()
    return path


CHANNELS = ["/drive/force/data", "/sensor/bowl_imu/linear_acceleration.z"]


def test_a_response_covering_part_of_the_force_span_is_trimmed_not_held(tmp_path):
    """Issue 25 item 19: the bowl's Imu from 4 s to 10 s against a force from 0 to 10 s was
    brought onto the force's stamps by np.interp, which holds the first value over 0-4 s (a
    flat response to a live force). Catches the hold: the record must span only 4-10 s, the
    response equal its own stamps there, and say so in a warning."""
    path = _partial_bag(tmp_path / "partial.mcap", (0.0, 10.0), (4.0, 10.0))
    r = read_data(path, CHANNELS)
    t = np.asarray(r.channels[CHANNELS[1]])            # the bowl reads its own time
    assert t[0] == pytest.approx(4.0, abs=1e-9) and t[-1] == pytest.approx(9.998, abs=1e-9)
    assert np.allclose(np.diff(t), 1 / 500.0)
    assert len(r.channels[CHANNELS[0]]) == t.size == 3000
    assert np.allclose(r.channels[CHANNELS[0]], np.sin(t))
    assert len(r.warnings) == 1
    assert "/sensor/bowl_imu/linear_acceleration.z cover(s) only 4-9.998 s" in r.warnings[0]


def test_the_trim_warning_is_printed_and_no_overlap_is_refused(tmp_path, capsys):
    """The command prints the reader's warning on stderr; channels with no common span (the
    Imu recorded after the force stopped) are one line, not an interpolation of nothing."""
    path = _partial_bag(tmp_path / "late.mcap", (0.0, 4.0), (6.0, 8.0))
    line = _error_line(capsys, ["identify", str(path), "--excitation", CHANNELS[0],
                                "--response", f"bowl_vertical={CHANNELS[1]}"])
    assert line.startswith(f"{path}: the channels have 0 samples in common (needs 16): ")
    path = _partial_bag(tmp_path / "partial.mcap", (0.0, 10.0), (4.0, 10.0))
    main(["identify", str(path), "--excitation", CHANNELS[0],
          "--response", f"bowl_vertical={CHANNELS[1]}"])
    err = capsys.readouterr().err
    assert "feeder-model: warning: " in err and "the record is trimmed to that span" in err


def test_estimate_h1_refuses_samples_not_finite():
    """The Python API's FRF estimator with an inf sample: one line naming the channel
    (excited_band's IndexError before). Catches the check left to the readers alone."""
    from feeder_model.measurement import estimate_h1
    x = np.sin(np.arange(4000) * 0.1)
    y = x.copy()
    y[10] = np.inf
    with pytest.raises(MeasurementError, match=r"^rec: bowl: sample 10: a value is not "
                                               r"finite$"):
        estimate_h1(x, {"bowl": y}, 1000.0, source="rec")


def _uff_record(path, t, channels, labels=None, types=None):
    """UFF 58 time records with given ordinate unit labels and data types (pyuff)."""
    import pyuff
    path.unlink(missing_ok=True)
    uff = pyuff.UFF(str(path))
    for node, (name, data) in enumerate(channels.items(), start=1):
        uff.write_sets(pyuff.prepare_58(
            binary=0, id1=name, func_type=1, rsp_node=node, rsp_dir=3, ref_node=1, ref_dir=3,
            data=np.asarray(data, dtype=float), x=np.asarray(t), abscissa_spacing=1,
            abscissa_inc=float(t[1] - t[0]), abscissa_spec_data_type=17,
            ordinate_spec_data_type=(types or {}).get(name, 0), orddenom_spec_data_type=0,
            ordinate_axis_units_lab=(labels or {}).get(name, "NONE")), mode="add")
    return path


def test_uff_unit_labels_are_converted_or_refused_like_csv_units(tmp_path, capsys):
    """Issue 25 item 14 in UFF 58: the ordinate's unit label (record 9) was ignored, a record
    in g taken as m/s^2. Catches the label ignored: g converted (x 9.80665), V refused naming
    the record and the units known, NONE taken as SI."""
    t = np.arange(8) / 1000.0
    x = np.linspace(-1.0, 1.0, 8)
    path = _uff_record(tmp_path / "g.uff", t, {"force": x, "bowl": x, "base": x},
                       labels={"force": "kN", "bowl": "g"})
    r = read_data(path)
    # (pyuff writes 12 significant digits)
    assert r.channel("force") == pytest.approx(1e3 * x, rel=1e-9)
    assert r.channel("bowl") == pytest.approx(9.80665 * x, rel=1e-9)
    assert r.channel("base") == pytest.approx(x, rel=1e-9)
    assert r.units == {"force": "N", "bowl": "m/s^2", "base": ""}
    path = _uff_record(tmp_path / "volts.uff", t, {"force": x, "bowl": x}, labels={"bowl": "V"})
    with pytest.raises(MeasurementError) as error:
        read_data(path).channel("bowl", "response", "acceleration")
    assert str(error.value) == (f"{path}: response 'bowl': unit 'V' is not a unit of "
                                "acceleration that can be converted to m/s^2 (known: m/s^2, "
                                "mm/s^2, g)")


def test_a_uff_record_of_another_quantity_is_refused_where_it_is_used(tmp_path):
    """A displacement record (ordinate data type 8) given as a response, or an acceleration
    (12) as the excitation, is refused naming it: the FRF would be a receptance or a ratio
    of accelerations, identified as accelerance. Type 0 (unknown) is taken as asked."""
    t = np.arange(8) / 1000.0
    x = np.linspace(-1.0, 1.0, 8)
    path = _uff_record(tmp_path / "kinds.uff", t, {"force": x, "disp": x, "acc": x, "any": x},
                       types={"force": 13, "disp": 8, "acc": 12})
    r = read_data(path)
    with pytest.raises(MeasurementError) as error:
        r.channel("disp", "response", "acceleration")
    assert str(error.value) == (f"{path}: response 'disp': the file records it as "
                                "displacement; the response must be an acceleration")
    with pytest.raises(MeasurementError) as error:
        r.channel("acc", "excitation", "force")
    assert str(error.value) == (f"{path}: excitation 'acc': the file records it as "
                                "acceleration; the excitation must be a force")
    assert r.channel("force", "excitation", "force") == pytest.approx(x)
    assert r.channel("any", "response", "acceleration") == pytest.approx(x)


def test_a_gap_inside_a_response_topic_is_warned_of(tmp_path):
    """A response that stops for 1 s in the middle of the record is interpolated across the
    hole; the reader must say so (a straight line through 1 s of a ringing feeder is no
    measurement). Catches the gap passed silently; a stream without gaps gives no warning."""
    path = _partial_bag(tmp_path / "gap.mcap", (0.0, 6.0), (0.0, 6.0))
    assert read_data(path, CHANNELS).warnings == ()
    from mcap_ros2.writer import Writer
    with open(tmp_path / "hole.mcap", "wb") as stream:
        writer = Writer(stream)
        scalar = writer.register_msgdef("std_msgs/msg/Float64", "float64 data\n")
        for t in np.arange(3000) / 500.0:
            ns = int(round(t * 1e9))
            writer.write_message("/drive/force", scalar, {"data": 1.0}, log_time=ns,
                                 publish_time=ns)
            if not 2.0 < t < 3.0:
                writer.write_message("/bowl", scalar, {"data": 2.0}, log_time=ns,
                                     publish_time=ns)
        writer.finish()
    r = read_data(tmp_path / "hole.mcap", ["/drive/force/data", "/bowl/data"])
    assert r.warnings == (f"{tmp_path / 'hole.mcap'}: /bowl/data: no message for 1 s after "
                          "2 s: interpolated linearly across the gap",)


def test_an_frf_record_not_finite_is_refused_naming_it(tmp_path, capsys):
    """Measured FRFs (function type 4) with a NaN line, as an exporter writes it: one line
    naming the record and the line (the FRF path went unchecked into the fit)."""
    f = np.arange(0.0, 50.0, 0.0625)
    h = 1.0 / (1e4 - (2 * np.pi * f) ** 2 + 2j * np.pi * f * 5.0)
    h[100] = 1.2345678901e-3
    path = write_uff_frf(f, {"bowl": h}, {"bowl": np.ones_like(f)}, tmp_path / "frf.uff")
    text = path.read_text()
    assert text.count("1.23456789010e-03") == 1
    path.write_text(text.replace("1.23456789010e-03", "NaN".rjust(17)))
    assert _error_line(capsys, ["identify", str(path), "--excitation", "1", "--response",
                                "bowl_vertical=bowl"]) == \
        f"{path}: record 'bowl', sample 100: a value is not finite"
