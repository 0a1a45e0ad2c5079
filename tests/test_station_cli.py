"""``feeder-model station``: bad settings refused in one line (exit 2) before any simulation;
the JSON keys, conservation, the CSV and the figure."""

import csv
import json
import re
from pathlib import Path

import pytest

from feeder_model.cli import main
from feeder_model.files.config_files import resolve_config
from feeder_model.station import simulation
from feeder_model.station.simulation import KPI_KEYS

EXAMPLE = resolve_config("station_example").read_text(encoding="utf-8")

#: The issue's JSON keys, in its order.
ISSUE_KEYS = ("duration_s parts_delivered machine_demand_parts machine_starved_fraction "
              "feeder_duty_cycle feeder_switches mean_queue_parts min_queue_parts "
              "max_queue_parts recirculated_parts initial_parts parts_added parts_in_bowl_end "
              "parts_on_track_end mean_feed_rate_parts_per_min sensor_timeouts").split()


def edited(tmp_path, old, new):
    """The shipped example with one line's setting replaced (regex on the line)."""
    text, count = re.subn(old, new, EXAMPLE, count=1, flags=re.MULTILINE)
    assert count == 1, old
    path = tmp_path / "station.yaml"
    path.write_text(text, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("old, new, message", [
    (r"orientation_efficiency: 0\.5", "orientation_efficiency: 0.0",
     "station.orientation_efficiency=0.0: must be in (0, 1]"),
    (r"orientation_efficiency: 0\.5", "orientation_efficiency: 1.5",
     "station.orientation_efficiency=1.5: must be in (0, 1]"),
    (r"sensor_position_parts: 15", "sensor_position_parts: 26",
     "sensor_position_parts=26: beyond the track's capacity (25 parts"),
    (r"track_control: single", "track_control: min_max\n    sensor_min_parts: 12\n"
                               "    sensor_max_parts: 12",
     "sensor_min_parts=12: must be below sensor_max_parts (12)"),
    (r"off_delay_s: 2\.0", "off_delay_s: -1.0", "off_delay_s=-1.0: must be >= 0"),
    (r"machine_mttr_s: 30\.0", "machine_mttr_s: -30.0", "station.machine_mttr_s=-30.0: must be >= 0"),
    (r"track_length: 0\.5", "trak_length: 0.5",
     "station.trak_length: unknown key (did you mean station.track_length?)"),
    (r"on_delay_s: 1\.0", "on_delay_s: 1.0\n    track_contrl: single", "track_contrl"),
    (r"track_control: single", "track_control: on", "track_control=True: must be one of"),
    (r"initial_parts: 400", "initial_parts: 400.5", "station.initial_parts=400.5: must be an integer"),
])
def test_bad_settings_are_one_line_and_exit_2_before_any_simulation(tmp_path, capsys, monkeypatch,
                                                                  old, new, message):
    """Catches a bad setting that simulates anyway (or half-way), a traceback instead of one
    line, or a message that does not name the key, value and reason."""
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated with bad settings")
    monkeypatch.setattr(simulation, "simulate_station", no_simulation)
    path = edited(tmp_path, old, new)
    assert main(["station", path, "--duration", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "Traceback" not in err


def test_bare_off_reads_as_false_and_means_no_track_control(tmp_path, capsys):
    """Catches YAML's bare off (false) refused or read as 'on'."""
    path = edited(tmp_path, r"track_control: single", "track_control: off")
    assert main(["station", path, "--duration", "120", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["feeder_switches"] == 0 and data["feeder_duty_cycle"] == 1.0


@pytest.mark.slow
def test_json_has_exactly_the_issue_keys_and_conserves_parts(tmp_path, capsys):
    """Catches a renamed or missing KPI, and parts created or lost in the CLI's run; the CSV has
    one row per sample_period_s and the figure is a PNG."""
    out_csv, out_png = tmp_path / "s.csv", tmp_path / "s.png"
    assert main(["station", "station_example", "--duration", "600", "--seed", "3", "--json",
                 "--csv", str(out_csv), "--plot", str(out_png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data) == ISSUE_KEYS == list(KPI_KEYS)
    assert data["initial_parts"] + data["parts_added"] == (
        data["parts_delivered"] + data["parts_in_bowl_end"] + data["parts_on_track_end"])
    assert data["initial_parts"] == 400 and data["duration_s"] == 600.0
    with out_csv.open() as stream:
        rows = list(csv.reader(stream))
    assert rows[0][:2] == ["time [s]", "queue [parts]"] and len(rows) == 1 + 601
    assert Path(out_png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("duration", ["0", "-5", "nan", "inf"])
def test_a_bad_duration_is_one_line_and_exit_2(capsys, duration):
    """Catches a run of zero, negative, NaN or endless station time (a hang or an empty run)."""
    assert main(["station", "station_example", "--duration", duration]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--duration=" in err and "positive" in err
