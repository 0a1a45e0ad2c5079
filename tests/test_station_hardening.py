"""The station hardened (issue 25): memory of long runs, output paths checked first, ``--set``
on the station's own keys, the delivered/demand KPIs from first principles, a force-limited
drive reported."""

import dataclasses
import json
import math
import tracemalloc

import pytest

from feeder_model.cli import main
from feeder_model.model import FeederModel
from feeder_model.station import read_station_config
from feeder_model.station import simulation
from feeder_model.station.simulation import Station, simulate_station


@pytest.fixture(scope="module")
def example():
    return read_station_config("station_example")


def with_station(config, **changes):
    return dataclasses.replace(config, station=dataclasses.replace(config.station, **changes))


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture
def no_simulation(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("simulated before refusing")
    monkeypatch.setattr(simulation, "simulate_station", refuse)
    monkeypatch.setattr(simulation, "Station", refuse)


# ----------------------------------------------------------------------- memory (item 8)
def test_a_series_too_long_for_memory_is_refused_before_simulating(capsys, no_simulation):
    """`station station_example --duration 36000000 --csv F` kept every sample as Python
    objects (5.5 GB, then a MemoryError traceback). One sample per second for 3.6e7 s is
    36 000 001 samples, over the 2e6 limit: one line naming the duration, the samples, the
    limit and a period that fits, before any simulation: 18 s would still give
    floor(3.6e7 / 18) + 1 = 2 000 001 samples, so 19 s (two digits, rounded up)."""
    assert main(["station", "station_example", "--duration", "36000000", "--csv",
                 "/tmp/station_series.csv"]) == 2
    err = one_line(capsys)
    assert "--duration=36000000: the time series (--csv, --plot) would hold 36000001 " \
           "samples" in err
    assert f"more than {simulation.MAX_SERIES_SAMPLES}" in err
    assert "station.sample_period_s=19)" in err


@pytest.mark.parametrize("duration", [36e6, 2_000_000.0, 3.3e6, 1e9, 7_777_777.7])
def test_the_suggested_period_fits(example, duration):
    """The period the refusal suggests must be accepted for that duration (18 s for 3.6e7 s
    did not: one sample too many), and be short: within 10 % of the shortest that fits,
    duration / (2e6 - 1), rounded up to two digits."""
    import re
    with pytest.raises(Exception) as refusal:
        simulation.check_series_size(example, duration)
    period = float(re.search(r"sample_period_s=([0-9.e+]+)\)", str(refusal.value)).group(1))
    simulation.check_series_size(with_station(example, sample_period_s=period), duration)
    shortest = duration / (simulation.MAX_SERIES_SAMPLES - 1)
    assert shortest <= period <= shortest * 1.1


def test_the_series_limit_is_exact(example):
    """Samples at 0, p, 2p, ... up to the duration: 1 999 999 s at 1 s is 2e6 samples (the
    limit, accepted), 2e6 s one more (refused). Catches an off-by-one in the count (a run of
    T s at period p has floor(T / p) + 1 samples: the CSV's 601 rows for 600 s)."""
    assert simulation.MAX_SERIES_SAMPLES == 2_000_000
    simulation.check_series_size(example, 1_999_999.0)
    with pytest.raises(Exception, match="would hold 2000001 samples"):
        simulation.check_series_size(example, 2_000_000.0)
    simulation.check_series_size(with_station(example, sample_period_s=10.0), 19_999_990.0)


def test_a_run_without_series_keeps_constant_memory(example):
    """Without --csv/--plot the run kept the whole series anyway (and every switch). An hour
    at a 10 ms sample period is 360 001 samples (24 MB at the 67 B a sample of the typed
    buffers, 54 MB as Python objects); without the series the run allocates less than 1 %
    of one double per sample (tracemalloc's peak, the feed table built before), and with
    it about simulation.SAMPLE_BYTES per sample, so the measurement sees a series."""
    config = with_station(example, sample_period_s=0.01)
    samples = 360_001
    station = Station(config, 0, record_series=False)
    tracemalloc.start()
    try:
        station.advance_to(3600.0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 0.01 * 8 * samples
    result = station.result()
    assert result.series is None and result.switches == () and result.feeder_switches > 100
    recorded = Station(config, 0)
    tracemalloc.start()
    try:
        recorded.advance_to(300.0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert simulation.SAMPLE_BYTES == 67
    # + the sensor's flag
    assert peak == pytest.approx(30_001 * (simulation.SAMPLE_BYTES + 1), rel=0.1)


def test_kpis_without_the_series_are_those_with_it(example):
    """Dropping the series must not change the run: every count (and the switch count) of an
    hour without the series equals the run with it, seed for seed, and every time average
    to 1e-12 (the sample events only split the sums of the intervals differently)."""
    with_series = simulate_station(example, 3600.0, seed=2)
    without = simulate_station(example, 3600.0, seed=2, record_series=False)
    for key, value in with_series.to_dict().items():
        if isinstance(value, int):
            assert without.to_dict()[key] == value, key
        else:
            assert without.to_dict()[key] == pytest.approx(value, rel=1e-12), key
    assert without.feeder_switches == len(with_series.switches)


# ----------------------------------------------------------------------- paths first (item 18)
@pytest.mark.parametrize("option", ["--csv", "--plot"])
def test_output_paths_are_checked_before_simulating(capsys, no_simulation, option):
    """`station` found an unwritable --csv/--plot only after simulating (9.9 s for 3.6e6 s);
    `simulate` checks first. One line naming the option and the reason, no simulation."""
    assert main(["station", "station_example", "--duration", "3600", option,
                 "/nonexistent-dir/out.file"]) == 2
    assert f"{option}='/nonexistent-dir/out.file': cannot write: directory " \
           "'/nonexistent-dir' does not exist" in one_line(capsys)


# ----------------------------------------------------------------------- --set (item 17)
def test_set_parts_mass_is_refused_because_the_station_sets_it(capsys, no_simulation):
    """`--set parts_mass=7` was silently overwritten by the bowl's parts x part_mass."""
    assert main(["station", "station_example", "--duration", "60", "--set",
                 "parts_mass=7"]) == 2
    err = one_line(capsys)
    assert "--set parts_mass=7: the station sets the parts mass itself" in err
    assert "station.initial_parts" in err


def test_set_takes_the_station_and_track_control_keys(capsys):
    """The documented station.* keys were "unknown parameter" to --set. With no machine stops
    and a 60 s cycle, 600 s of running time give floor(600 / 60) + 1 = 11 cycle starts (the
    demand); track control off (a controller key) means no switch and a duty cycle of 1."""
    assert main(["station", "station_example", "--duration", "600", "--json",
                 "--set", "station.machine_mtbf_s=0", "--set", "station.machine_cycle_s=60",
                 "--set", "track_control=false"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["machine_demand_parts"] == 11
    assert data["feeder_switches"] == 0 and data["feeder_duty_cycle"] == 1.0


@pytest.mark.parametrize("setting, message", [
    ("station.orientation_efficiency=1.5",
     "--set station.orientation_efficiency=1.5: must be in (0, 1]"),
    ("station.trak_length=0.5",
     "--set station.trak_length: unknown key (did you mean station.track_length?)"),
    ("off_delay_s=-1", "--set off_delay_s=-1.0: must be >= 0"),
])
def test_a_bad_station_setting_names_set_as_its_source(capsys, no_simulation, setting,
                                                       message):
    """A bad --set value is blamed on --set, not on the file's section."""
    assert main(["station", "station_example", "--duration", "60", "--set", setting]) == 2
    assert message in one_line(capsys)


# ----------------------------------------------------------------------- KPIs (item 20)
def test_delivered_never_exceeds_the_demand_and_matches_the_cycle_count(example):
    """The machine takes a part at the start of each cycle, so in running time R a machine
    that never waits takes one at 0, c, 2c, ... <= R: floor(R / c) + 1 parts. The demand was
    floor(R / c), which a fed machine could exceed (427 vs 426). With c = 60 s, no stops and
    a large overfeed, the machine waits only for the first part (at t1) and then takes one
    every cycle: delivered = floor((T - t1) / c) + 1. T = 3650 s puts T mod c (50 s) past
    t1 mod c, where the old definition fell one short of the deliveries."""
    config = with_station(example, machine_cycle_s=60.0, machine_mtbf_s=0.0)
    duration = 3650.0
    result = simulate_station(config, duration, seed=1)
    t1 = result.first_part_s
    assert 0.0 < t1 < 60.0 and result.starved_after_first_part_s == 0.0
    assert result.machine_running_s == pytest.approx(duration, rel=1e-12)
    assert result.parts_delivered == math.floor((duration - t1) / 60.0) + 1 == 61
    assert result.machine_demand_parts == math.floor(duration / 60.0) + 1 == 61
    assert result.parts_delivered <= result.machine_demand_parts


def test_an_unreachable_target_is_reported_force_limited(example, capsys):
    """A station whose target acceleration needs more than max_force ran silently at the
    limit. 60 m/s^2 with max_force 400 N: the held drive at each parts count is 400 N, at
    400 N x the model's bowl response per newton at 0.98 f3 (the BFV's mode 3 in 45-56 Hz),
    below 60 m/s^2; the CLI says so in one warning line (the controller's "force-limited"),
    the shipped 16 m/s^2 says nothing."""
    config = dataclasses.replace(example, drive=dataclasses.replace(
        example.drive, target_bowl_acceleration=60.0))
    result = simulate_station(config, 10.0)
    assert result.force_limited
    for drive in result.force_limited:
        model = FeederModel(example.feeder.replace(parts_mass=drive.parts_mass))
        frequency = 0.98 * model.natural_frequencies[2]
        per_newton = model.predict(frequency, 1.0).accelerations["bowl_vertical"]
        assert drive.frequency_hz == pytest.approx(frequency, rel=1e-12)
        assert drive.magnet_force_n == 400.0
        assert drive.bowl_vertical == pytest.approx(400.0 * per_newton, rel=1e-12)
        assert drive.bowl_vertical < 60.0
    assert not simulate_station(example, 10.0).force_limited
    assert main(["station", "station_example", "--duration", "30", "--set",
                 "target_bowl_acceleration=60"]) == 0
    warning = one_line(capsys)
    assert warning.startswith("feeder-model: warning: force-limited: target_bowl_acceleration"
                              " 60 m/s^2 needs more than max_force 400 N at ")
    worst = min(result.force_limited, key=lambda d: d.bowl_vertical)
    assert f"the station ran at {worst.bowl_vertical:.2f} m/s^2" in warning
    assert main(["station", "station_example", "--duration", "30"]) == 0
    assert capsys.readouterr().err == ""


def test_the_csv_is_written_block_by_block_without_losing_a_row(example, tmp_path, monkeypatch):
    """The CSV made every value of the series a Python object at once (~30 times the series'
    memory); it is now written in blocks. With blocks of 7 rows, a 100 s series (101 samples,
    14 full blocks and a partial one) gives exactly 101 rows, each the sample's time and
    queue. Catches a block boundary that drops or repeats a row."""
    import csv

    from feeder_model.station import plots
    monkeypatch.setattr(plots, "CSV_BLOCK_ROWS", 7)
    result = simulate_station(example, 100.0, seed=1)
    path = plots.write_csv(result, tmp_path / "s.csv")
    with path.open() as stream:
        rows = list(csv.reader(stream))[1:]
    assert len(rows) == 101 == len(result.series.time_s)
    assert [float(r[0]) for r in rows] == [float(f"{t:.9g}") for t in result.series.time_s]
    assert [int(r[1]) for r in rows] == result.series.queue_parts.tolist()


def test_the_sim_nodes_station_records_no_series(example):
    """feeder_sim_node's station (StationFeeder) runs for days and recorded a sample every
    sample_period_s for ever (a leak of ~13 MB a day): it keeps the KPIs only. An hour of
    feeder time driven at full drive: parts delivered, no series, no switch list."""
    from feeder_model.plant.station_feeder import StationFeeder
    feeder = StationFeeder(example, FeederModel(example.feeder), seed=1)
    feeder.station.drive_at(1.0)
    feeder.station.advance_to(3600.0)
    result = feeder.station.result()
    assert result.parts_delivered > 100 and result.series is None
