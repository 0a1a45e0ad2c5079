"""plant/station_feeder: the station of ``feeder_sim_node`` driven by the feeder's vibration.

The drive fraction is the bowl's vertical acceleration over the held drive's at the bowl's
parts count now (linear between the feed table's counts), a stopped feeder below 1e-3; the
bowl's parts are the feeder's load."""

import dataclasses

import pytest

from feeder_model.plant.station_feeder import MIN_FRACTION, StationFeeder
from feeder_model.core.outputs import ACCELERATION_KEYS
from feeder_model.model import FeederModel
from feeder_model.station.settings import read_station_config

TARGET = 16.0  # m/s^2, config/station_example.yaml: target_bowl_acceleration


@pytest.fixture(scope="module")
def example():
    config = read_station_config("station_example")
    return config, StationFeeder(config, FeederModel(config.feeder), seed=3)


@pytest.fixture(scope="module")
def force_limited():
    """The example with max_force 136 N: the BFV-like feeder needs 134.6 N for 16 m/s^2 with
    an empty bowl and more with parts (136.7 N at 80 parts), so from 80 parts on the held
    drive is force-limited below the target."""
    config = read_station_config("station_example")
    config = dataclasses.replace(config, drive=dataclasses.replace(config.drive, max_force=136.0))
    return config, StationFeeder(config, FeederModel(config.feeder), seed=3)


def test_the_fraction_is_the_bowl_acceleration_over_the_held_drives(example):
    """Every held drive of the example reaches the target (16 m/s^2), so the fraction is the
    acceleration over 16 at any bowl count: 1, 0.5; exactly MIN_FRACTION (1e-3) still moves
    the parts, less is a stopped feeder (0). Catches the ratio inverted or taken over the
    wrong drive, the limit compared strictly or with another value."""
    config, feeder = example
    assert MIN_FRACTION == 1e-3
    assert config.drive.target_bowl_acceleration == TARGET
    assert feeder.drive_fraction(TARGET) == pytest.approx(1.0, rel=1e-12)
    assert feeder.drive_fraction(0.5 * TARGET) == pytest.approx(0.5, rel=1e-12)
    assert feeder.drive_fraction(2.0 * TARGET) == pytest.approx(2.0, rel=1e-12)  # Station clips
    assert feeder.drive_fraction(TARGET / 512) == pytest.approx(1 / 512, rel=1e-12)
    assert feeder.drive_fraction(TARGET * 1e-3) == pytest.approx(1e-3, rel=1e-12)
    assert feeder.drive_fraction(TARGET * 0.999e-3) == 0.0
    assert feeder.drive_fraction(0.0) == 0.0


def test_between_the_tables_counts_the_held_acceleration_is_interpolated(force_limited):
    """Force-limited from 80 parts on: the held acceleration there is max_force x the bowl's
    acceleration per newton at the held frequency (the model's own prediction, computed here),
    below 16; at 120 parts (between the table's 80 and 160) it is the mean of the two. Catches
    the interpolation over the wrong arrays or at the initial count instead of the bowl's now."""
    config, feeder = force_limited
    table = feeder.station.table
    assert list(table.counts[:3]) == [0.0, 80.0, 160.0]
    held = []
    for count, drive in zip(table.counts[:3], table.drives[:3]):
        model = FeederModel(config.feeder).with_parameters(parts_mass=count * 0.010)
        per_newton = model.predict(drive.frequency_hz, 1.0).acceleration[
            ACCELERATION_KEYS.index("bowl_vertical")]  # m/s^2 per newton
        held.append(min(TARGET, 136.0 * per_newton))
    assert held[0] == pytest.approx(TARGET, rel=1e-12) and held[1] < held[0]
    assert held[2] < held[1] < TARGET - 0.05  # 15.92 and 15.68 m/s^2: clearly below 16
    bowl = feeder.station.bowl
    try:
        feeder.station.bowl = 80
        assert feeder.drive_fraction(8.0) == pytest.approx(8.0 / held[1], rel=1e-9)
        feeder.station.bowl = 120
        assert feeder.drive_fraction(8.0) == pytest.approx(8.0 / (0.5 * (held[1] + held[2])),
                                                           rel=1e-9)
    finally:
        feeder.station.bowl = bowl


def test_the_bowls_parts_are_the_feeders_load():
    """The model starts at the initial parts x part_mass (400 x 10 g = 4 kg); a stopped feeder
    moves no part (the bowl keeps 400); at the full drive parts leave the bowl and step
    returns the bowl's parts x 10 g; parts on the track are the queue and the moving ones.
    Catches the load left at the params file's parts_mass, a wrong unit, and a drive that moves
    parts at 0 N."""
    config = read_station_config("station_example")
    feeder = StationFeeder(config, FeederModel(config.feeder), seed=3)
    assert feeder.model.params.parts_mass == pytest.approx(4.0, rel=1e-12)
    assert feeder.step(5.0, 0.0) == pytest.approx(4.0, rel=1e-12)
    assert feeder.station.bowl == 400 and feeder.parts_on_track == 0
    mass = feeder.step(25.0, TARGET)
    assert feeder.station.bowl < 400
    assert mass == pytest.approx(feeder.station.bowl * 0.010, rel=1e-12)
    assert feeder.parts_on_track == feeder.station.queue + len(feeder.station.moving) > 0
    assert 400 - feeder.station.bowl >= feeder.parts_on_track


def test_the_station_runs_on_the_model_given_with_the_seed_given():
    """Leaf springs 5 % stiffer than the params file's: the held drives are at the given
    model's resonance (its natural frequency in the band at the bowl's count, less the 2 %
    offset), not the file's; the station's draws (tooling pass fraction 0.5, machine stops)
    follow the seed, 0 by default. Catches the model dropped (the station would build the
    file's) and the seed lost or defaulted to another value."""
    config = read_station_config("station_example")
    stiffer = FeederModel(config.feeder).with_parameters(
        spring_stiffness=1.05 * config.feeder.spring_stiffness)
    feeder = StationFeeder(config, stiffer, seed=3)
    lo, hi = config.drive.frequency_band
    for count, drive in zip(feeder.station.table.counts[:3], feeder.station.table.drives[:3]):
        loaded = stiffer.with_parameters(parts_mass=count * 0.010)
        resonance = [f for f in loaded.natural_frequencies if lo <= f <= hi]
        assert drive.frequency_hz == pytest.approx(0.98 * resonance[0], rel=1e-12)
    plain = FeederModel(config.feeder).with_parameters(parts_mass=0.0)
    assert min(abs(f - feeder.station.table.drives[0].frequency_hz / 0.98)
               for f in plain.natural_frequencies) > 0.5   # Hz: the file's resonance is elsewhere

    def delivered(*seed):
        run = StationFeeder(config, FeederModel(config.feeder), *seed)
        run.step(60.0, TARGET)
        return run.station.bowl, run.parts_on_track

    default = delivered()
    assert default == delivered(0)
    assert default != delivered(1)
