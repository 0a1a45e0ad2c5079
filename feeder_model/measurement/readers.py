"""Readers of lab data: CSV time series, Universal File Format (dataset 58), ROS 2 bags (MCAP).

:func:`read_data` picks the reader by the file's extension:

``.csv`` (and ``.txt``)
    A header row of column names with units in brackets, e.g. ``time [s],force [N],
    bowl [m/s^2]`` (``#`` comment lines before it are skipped), one row a sample. A column
    named ``time`` (or ``t``, seconds) gives the sample times, which must be uniform. Columns
    in the units of :data:`ACCELERATION_UNITS` (``m/s^2``, ``mm/s^2``, ``g``) are converted to
    m/s^2 and in those of :data:`FORCE_UNITS` (``N``, ``kN``, ``lbf``) to N; a column without
    a unit is taken as SI; a channel in any other unit (``V``, ``mV``, ``mg``...) is refused
    when it is used, naming the column and the units known (a response in volts taken as
    m/s^2 made a ratio 100 x wrong). A channel is a column's name without its unit. A UTF-8
    byte-order mark (Excel's "CSV UTF-8") is skipped. ``feeder-model simulate --csv`` writes
    this format.
``.uff``, ``.unv``
    Universal File Format, dataset 58 records read with pyuff: either time series (function
    type 1, a channel is the record's ID line 1; its ordinate unit label converted as a CSV
    column's unit, "NONE" taken as SI, and a record whose ordinate data type names another
    quantity, e.g. a displacement used as a response, refused when it is used) or FRFs (function type 4, with coherence
    records, type 6, where the file has them; a response channel is the FRF record's ID line
    1, the excitation its reference node number).
``.mcap``
    A ROS 2 bag in MCAP (rosbag2's default storage), read with the MCAP project's reader and
    ``mcap-ros2-support``'s CDR decoder. A channel is ``TOPIC/FIELD``: a topic followed by
    the dotted field of its messages, e.g. ``/sensor/bowl_imu/linear_acceleration.z``
    (``sensor_msgs/Imu``), ``/simulation/bowl_acceleration/accel.linear.z``
    (``geometry_msgs/AccelStamped``) or ``/simulation/drive_force/data``
    (``std_msgs/Float64``). Samples are timed by ``header.stamp`` where the message has one,
    else by the log time; every channel is brought onto the excitation's sample times
    (exactly where the stamps agree, else by linear interpolation). Where a channel's
    messages span less time than the excitation's, the record is trimmed to the span that all
    channels cover, with a warning (the record's ``warnings``), never extrapolated; less
    than :data:`MIN_COMMON_SAMPLES` samples in common is refused; a channel silent for more
    than :data:`MAX_GAP_STEPS` sample steps inside the record is interpolated across the
    hole with a warning.

Every problem is one :class:`~feeder_model.measurement.errors.MeasurementError` line naming
the file and what is wrong.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path
from typing import Sequence

import numpy as np

from feeder_model.core.constants import STANDARD_GRAVITY
from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.records import FrfRecord, TimeRecord, uniform_rate

CSV_SUFFIXES = (".csv", ".txt")
UFF_SUFFIXES = (".uff", ".unv")
MCAP_SUFFIXES = (".mcap",)
#: Acceleration units of a CSV column and their factor to m/s^2.
ACCELERATION_UNITS = {"m/s^2": 1.0, "m/s2": 1.0, "m/s\u00b2": 1.0, "mm/s^2": 1e-3,
                      "g": STANDARD_GRAVITY}
#: Force units of a CSV column and their factor to N (lbf: the international avoirdupois
#: pound-force, 0.45359237 kg x 9.80665 m/s^2).
FORCE_UNITS = {"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605}
#: Unit conversions to SI: unit -> (SI unit, factor).
UNIT_TO_SI = {**{u: ("m/s^2", k) for u, k in ACCELERATION_UNITS.items()},
              **{u: ("N", k) for u, k in FORCE_UNITS.items()}}
#: Magnitude from which a sample counts as not finite: no sensor reads 1e300, and pyuff
#: writes an inf as the largest float (1.797e308), which reads back finite.
INFINITE_STAND_IN = 1e300
#: A bag channel's gap longer than this many of the excitation's sample steps is warned of.
MAX_GAP_STEPS = 2.5
#: Fewest samples a bag's channels must have in common.
MIN_COMMON_SAMPLES = 16
TIME_NAMES = ("time", "t")
#: UFF dataset 58 ordinate specific data types -> the quantity (0 unknown and 1 general are
#: taken as what the command asks for).
UFF_QUANTITIES = {2: "stress", 3: "strain", 5: "temperature", 8: "displacement",
                  9: "force", 11: "velocity", 12: "acceleration", 13: "force",
                  15: "pressure", 16: "mass", 17: "time", 18: "frequency"}
#: UFF dataset 58 function types.
UFF_TIME_RESPONSE, UFF_FRF, UFF_COHERENCE = 1, 4, 6
_HEADER = re.compile(r"^\s*(?P<name>[^\[\(]+?)\s*(?:[\[\(](?P<unit>[^\]\)]*)[\]\)])?\s*$")


def read_data(path, channels: Sequence[str] = ()):
    """Read a lab-data file: :class:`TimeRecord` or :class:`FrfRecord` by its content.

    Parameters
    ----------
    path : str or path
        A ``.csv``, ``.uff``/``.unv`` or ``.mcap`` file (see the module docstring).
    channels : sequence of str
        The channels wanted, the excitation first (a bag is decoded only for these; other
        formats read every channel).

    Raises
    ------
    MeasurementError
        For a missing file, an unknown extension or a file not in its format.
    """
    path = Path(path)
    if not path.is_file():
        raise MeasurementError(f"{path}: no such data file")
    suffix = path.suffix.lower()
    if suffix in CSV_SUFFIXES:
        return read_csv(path)
    if suffix in UFF_SUFFIXES:
        return read_uff(path)
    if suffix in MCAP_SUFFIXES:
        return read_mcap(path, channels)
    raise MeasurementError(f"{path}: unknown data format {suffix or '(no extension)'!r}: "
                           "expected .csv, .uff/.unv (dataset 58) or .mcap (ROS 2 bag)")


def _to_si(unit: str, values: np.ndarray):
    """``(unit after conversion, values)``: SI for a unit of :data:`UNIT_TO_SI`, else the
    file's unit and values unchanged (refused when the channel is used)."""
    si, factor = UNIT_TO_SI.get(unit, (unit, 1.0))
    return si, values * factor if factor != 1.0 else values


def _csv_table(path, rows, columns: int) -> np.ndarray:
    """The data rows as floats; a row of another length or a cell that is not a number is
    one line naming the row (its line in the file)."""
    table = np.empty((len(rows), columns))
    for i, (line_number, cells) in enumerate(rows):
        if len(cells) != columns:
            raise MeasurementError(f"{path}: line {line_number}: {len(cells)} values, the "
                                   f"header names {columns} columns")
        try:
            table[i] = [float(cell) for cell in cells]
        except ValueError:
            bad = next(c for c in cells if not _is_number(c))
            raise MeasurementError(f"{path}: line {line_number}: {bad.strip()!r} is not a "
                                   "number") from None
    return table


# ---------------------------------------------------------------------------------- CSV
def read_csv(path) -> TimeRecord:
    """A CSV time series (header with names and units, a time column); see the module."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark is not a name
    except (OSError, UnicodeDecodeError) as exc:
        raise MeasurementError(f"{path}: cannot read as a CSV text file: {exc}") from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if len(lines) < 3:
        raise MeasurementError(f"{path}: not a CSV time series: needs a header row and samples")
    header = next(csv.reader([lines[0][1]]))
    names, units = [], []
    for cell in header:
        match = _HEADER.match(cell)
        if not match or _is_number(cell):
            raise MeasurementError(f"{path}: header {cell!r}: expected a column name such as "
                                   "'bowl_vertical [m/s^2]' (the first row names the columns)")
        names.append(match["name"])
        units.append((match["unit"] or "").strip())
    if len(set(names)) != len(names):
        raise MeasurementError(f"{path}: header: a column name appears twice")
    rows = [(n, cells) for n, cells in zip((n for n, _ in lines[1:]),
                                           csv.reader(line for _, line in lines[1:]))]
    table = _csv_table(path, rows, len(names))
    if np.any(_not_finite(table)):
        row, column = (int(i) for i in np.argwhere(_not_finite(table))[0])
        raise MeasurementError(f"{path}: line {rows[row][0]}, column {names[column]!r}: "
                               "a value is not finite")
    lowered = [n.lower() for n in names]
    time_index = next((lowered.index(t) for t in TIME_NAMES if t in lowered), None)
    if time_index is None:
        raise MeasurementError(f"{path}: no time column: name one 'time [s]'")
    if units[time_index] not in ("", "s"):
        raise MeasurementError(f"{path}: time unit {units[time_index]!r}: must be s")
    rate = uniform_rate(str(path), table[:, time_index])
    channels, si_units, file_units = {}, {}, {}
    for i, (name, unit) in enumerate(zip(names, units)):
        if i == time_index:
            continue
        si_units[name], channels[name] = _to_si(unit, table[:, i])
        file_units[name] = unit
    return TimeRecord(str(path), rate, channels, si_units, file_units=file_units)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ---------------------------------------------------------------------------------- UFF
def _import_pyuff():
    try:
        import pyuff
    except ImportError:
        raise MeasurementError("pyuff: reading UFF files needs pyuff "
                               "(pip install 'feeder_model[measurement]')") from None
    return pyuff


def read_uff(path):
    """UFF dataset 58 records: a :class:`TimeRecord` (time series) or :class:`FrfRecord`."""
    pyuff = _import_pyuff()
    path = Path(path)
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # noqa: BLE001 - pyuff raises many types on a foreign file
        raise MeasurementError(f"{path}: not a Universal File Format file: "
                               f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                               ) from None
    if isinstance(sets, dict):
        sets = [sets]
    records = [s for s in sets if s.get("type") == 58]
    if not records:
        raise MeasurementError(f"{path}: no dataset 58 (function at nodal DOF) in the file")
    types = {int(r.get("func_type", 0)) for r in records}
    if UFF_FRF in types:
        return _uff_frfs(path, records)
    if types != {UFF_TIME_RESPONSE}:
        raise MeasurementError(f"{path}: dataset 58 function types {sorted(types)}: expected "
                               "time responses (1) or FRFs (4, with coherence 6)")
    channels, rate, units, file_units, kinds = {}, None, {}, {}, {}
    for record in records:
        name = str(record.get("id1", "")).strip()
        x = np.asarray(record["x"], dtype=float)
        this_rate = uniform_rate(f"{path}: {name}", x)
        if rate is not None and abs(this_rate - rate) > 1e-6 * rate:
            raise MeasurementError(f"{path}: {name}: sampled at {this_rate:g} Hz, the other "
                                   f"records at {rate:g} Hz")
        if name in channels:
            raise MeasurementError(f"{path}: two records have the ID {name!r}")
        rate = this_rate
        label = str(record.get("ordinate_axis_units_lab", "")).strip()
        label = "" if label.upper() == "NONE" else label
        file_units[name] = label
        units[name], data = _to_si(label, np.asarray(record["data"], dtype=float))
        channels[name] = _finite(path, name, data)
        kinds[name] = UFF_QUANTITIES.get(int(record.get("ordinate_spec_data_type", 0) or 0),
                                         "")
    lengths = {len(v) for v in channels.values()}
    if len(lengths) != 1:
        raise MeasurementError(f"{path}: the time records have different lengths "
                               f"({sorted(lengths)})")
    return TimeRecord(str(path), rate, channels, units, file_units=file_units, kinds=kinds)


def _not_finite(values: np.ndarray) -> np.ndarray:
    """Where ``values`` are NaN, infinite or at least :data:`INFINITE_STAND_IN` in magnitude
    (pyuff writes an inf as the largest float, 1.797e308, and reads it back finite)."""
    with np.errstate(invalid="ignore"):
        return ~np.isfinite(values) | (np.abs(values) >= INFINITE_STAND_IN)


def _finite(path, name, values: np.ndarray) -> np.ndarray:
    """``values``, or one line naming the record and the first sample that is not finite
    (NaN or inf: an overload or a dropout of the DAQ)."""
    bad = np.flatnonzero(_not_finite(values))
    if bad.size:
        raise MeasurementError(f"{path}: record {name!r}, sample {int(bad[0])}: a value is "
                               "not finite")
    return values


def _uff_frfs(path, records) -> FrfRecord:
    frfs, coherence, frequency, references = {}, {}, None, set()
    by_dof = {}
    for record in records:
        if int(record["func_type"]) != UFF_FRF:
            continue
        name = str(record.get("id1", "")).strip()
        x = np.asarray(record["x"], dtype=float)
        if frequency is None:
            frequency = x
        elif x.shape != frequency.shape or not np.allclose(x, frequency):
            raise MeasurementError(f"{path}: FRF {name!r}: other frequency lines than the first")
        frfs[name] = _finite(path, name, np.asarray(record["data"], dtype=complex))
        references.add(str(record.get("ref_node")))
        by_dof[(record.get("rsp_node"), record.get("rsp_dir"))] = name
    for record in records:
        if int(record["func_type"]) == UFF_COHERENCE:
            name = by_dof.get((record.get("rsp_node"), record.get("rsp_dir")))
            if name is not None and len(record["data"]) == len(frequency):
                coherence[name] = _finite(path, f"{name} (coherence)", np.real(
                    np.asarray(record["data"])).astype(float))
    if len(references) != 1:
        raise MeasurementError(f"{path}: FRFs with several reference nodes "
                               f"({', '.join(sorted(references))}): one excitation at a time")
    uniform_rate(f"{path}: frequency lines", frequency, axis="frequency", unit="Hz")
    return FrfRecord(str(path), references.pop(), frequency, frfs, coherence)


# ---------------------------------------------------------------------------------- MCAP
def _import_mcap_reader():
    try:
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory
    except ImportError:
        raise MeasurementError("mcap: reading ROS 2 bags needs mcap and mcap-ros2-support "
                               "(pip install 'feeder_model[mcap]')") from None
    return make_reader, DecoderFactory


def _split_channel(path, channel: str):
    topic, _, field = channel.rpartition("/")
    if not topic or not field:
        raise MeasurementError(f"{path}: channel {channel!r}: expected TOPIC/FIELD, e.g. "
                               "/sensor/bowl_imu/linear_acceleration.z")
    return topic, field.split(".")


def _field(path, channel, message, names):
    value = message
    for name in names:
        if not hasattr(value, name):
            raise MeasurementError(f"{path}: channel {channel!r}: the messages have no field "
                                   f"{'.'.join(names)!r}")
        value = getattr(value, name)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MeasurementError(f"{path}: channel {channel!r}: field {'.'.join(names)!r} is "
                               "not a number")
    return float(value)


def read_mcap(path, channels: Sequence[str]) -> TimeRecord:
    """Decode ``TOPIC/FIELD`` channels of a ROS 2 bag onto the first channel's sample times."""
    make_reader, DecoderFactory = _import_mcap_reader()
    path = Path(path)
    if not channels:
        raise MeasurementError(f"{path}: name the channels to read (TOPIC/FIELD)")
    wanted = {}
    for channel in channels:
        topic, names = _split_channel(path, channel)
        wanted.setdefault(topic, []).append((channel, names))
    times = {c: [] for c in channels}
    values = {c: [] for c in channels}
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            topics = {c.topic for c in reader.get_summary().channels.values()} \
                if reader.get_summary() is not None else set()
            for topic in wanted:
                if topics and topic not in topics:
                    raise MeasurementError(f"{path}: topic {topic!r}: not in the bag "
                                           f"(topics: {', '.join(sorted(topics))})")
            for _, channel, message, decoded in reader.iter_decoded_messages(
                    topics=list(wanted)):
                header = getattr(decoded, "header", None)
                stamp = message.log_time if header is None else \
                    header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
                for name, names in wanted[channel.topic]:
                    times[name].append(stamp)
                    values[name].append(_field(path, name, decoded, names))
    except MeasurementError:
        raise
    except Exception as exc:  # noqa: BLE001 - the reader raises many types on a foreign file
        raise MeasurementError(f"{path}: not a readable MCAP ROS 2 bag: "
                               f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                               ) from None
    for name in channels:
        if len(times[name]) < 2:
            raise MeasurementError(f"{path}: channel {name!r}: {len(times[name])} message(s)")
    base = np.asarray(times[channels[0]], dtype=np.int64)
    order = np.argsort(base, kind="stable")
    base = base[order]
    rate = uniform_rate(f"{path}: {channels[0]}", base * 1e-9)
    data = {channels[0]: np.asarray(values[channels[0]])[order]}
    others = {}
    for name in channels[1:]:
        t = np.asarray(times[name], dtype=np.int64)
        o = np.argsort(t, kind="stable")
        others[name] = (t[o], np.asarray(values[name])[o])
    keep, note = _common_span(path, channels[0], base, others)
    base, data[channels[0]] = base[keep], data[channels[0]][keep]
    note = note + _gaps(path, base, others)
    for name, (t, v) in others.items():
        if t.shape == base.shape and np.array_equal(t, base):
            data[name] = v
        else:
            data[name] = np.interp(base * 1e-9, t * 1e-9, v)
    return TimeRecord(str(path), rate, data, {}, warnings=note)


def _gaps(path, base, others) -> tuple:
    """A warning per channel whose messages leave a gap of more than :data:`MAX_GAP_STEPS`
    of the excitation's sample steps inside the record (it is interpolated across)."""
    step = float(np.median(np.diff(base)))
    notes = []
    for name, (t, _) in others.items():
        inside = t[(t >= base[0]) & (t <= base[-1])]
        if inside.size < 2:
            continue
        gaps = np.diff(inside)
        worst = int(np.argmax(gaps))
        if gaps[worst] > MAX_GAP_STEPS * step:
            notes.append(f"{path}: {name}: no message for {gaps[worst] * 1e-9:.6g} s after "
                         f"{inside[worst] * 1e-9:.6g} s: interpolated linearly across the gap")
    return tuple(notes)


def _common_span(path, first, base, others) -> tuple:
    """``(mask of the excitation's samples inside every channel's span, warnings)``: a
    channel is interpolated only between its own first and last message, never held
    beyond them (np.interp would hold its first and last values)."""
    start = max([base[0]] + [t[0] for t, _ in others.values()])
    end = min([base[-1]] + [t[-1] for t, _ in others.values()])
    keep = (base >= start) & (base <= end)
    if int(np.count_nonzero(keep)) < MIN_COMMON_SAMPLES:
        spans = ", ".join(f"{n} {t[0] * 1e-9:.6g}-{t[-1] * 1e-9:.6g} s"
                          for n, (t, _) in others.items())
        raise MeasurementError(
            f"{path}: the channels have {int(np.count_nonzero(keep))} samples in common "
            f"(needs {MIN_COMMON_SAMPLES}): {first} spans {base[0] * 1e-9:.6g}-"
            f"{base[-1] * 1e-9:.6g} s, {spans}")
    if keep.all():
        return keep, ()
    short = [n for n, (t, _) in others.items() if t[0] > base[0] or t[-1] < base[-1]]
    return keep, (f"{path}: {', '.join(short)} cover(s) only {start * 1e-9:.6g}-"
                  f"{end * 1e-9:.6g} s of {first}'s {base[0] * 1e-9:.6g}-"
                  f"{base[-1] * 1e-9:.6g} s: the record is trimmed to that span "
                  f"({(end - start) * 1e-9:.6g} s)",)
