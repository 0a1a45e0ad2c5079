"""The station's settings (feeder_model.station.settings): every refusal is one line naming
the section, the key, the value and the reason (survivors of station/settings' mutation
sample, issue 25 item 3). No simulation."""

import pytest

import feeder_model
from feeder_model.core.errors import FeederConfigError
from feeder_model.files.config_files import resolve_config
from feeder_model.station.settings import from_sections, read_station_config

STATION = {"station.part_mass": 0.01, "station.part_length": 0.02,
           "station.track_length": 0.2, "station.initial_parts": 100,
           "station.orientation_efficiency": 1.0, "station.machine_cycle_s": 3.0}
CONTROL = {"target_bowl_acceleration": 16.0}


@pytest.fixture(scope="module")
def params():
    return feeder_model.load("bfv").params


@pytest.mark.parametrize("sim, control, message", [
    ({"station.machine_mtbf_s": 100.0, "station.machine_mttr_s": 0.0}, {},
     "feeder_sim_node: station.machine_mttr_s=0.0: must be positive with machine_mtbf_s > 0"),
    ({"station.sample_period_s": 0.0}, {},
     "feeder_sim_node: station.sample_period_s=0.0: must be positive"),
    ({}, {"soft_start_s": -1.0}, "feeder_controller_node: soft_start_s=-1.0: must be >= 0"),
    ({}, {"max_force": 0.0}, "feeder_controller_node: max_force=0.0: must be positive"),
    ({}, {"resonance_offset": 0.5},
     "feeder_controller_node: resonance_offset=0.5: must be in [0, 0.5)"),
    ({}, {"track_control": "single", "sensor_position_parts": 11},
     "feeder_controller_node: sensor_position_parts=11: beyond the track's capacity (10 parts "
     "= floor(track_length / part_length))"),
], ids=["mttr", "sample-period", "soft-start", "max-force", "offset", "sensor-beyond"])
def test_a_bad_value_is_one_line_naming_section_key_value_and_reason(params, sim, control,
                                                                     message):
    """Bugs: a message lost (None), its text or its section prefix mangled, the value of
    another key (or of nothing) quoted."""
    with pytest.raises(FeederConfigError) as info:
        from_sections(params, {**STATION, **sim}, {**CONTROL, **control})
    assert str(info.value) == message


def test_a_track_of_exactly_one_part_is_accepted(params):
    """track_length = part_length: a capacity of 1 part, valid (the sensor at 1). Bug: '<= 1'
    refusing the one-part track."""
    config = from_sections(params, {**STATION, "station.track_length": 0.02},
                           {**CONTROL, "track_control": "single", "sensor_position_parts": 1})
    assert config.station.capacity_parts == 1


def test_track_control_defaults_off_and_reads_the_string_false(params):
    """No track_control key: off; the string "false" (a bare off from a YAML 1.1 reader that
    gave text): off. Bugs: the default misspelt (refused), "false" compared in upper case."""
    assert from_sections(params, STATION, CONTROL).control.track.mode == "off"
    config = from_sections(params, STATION, {**CONTROL, "track_control": "false"})
    assert config.control.track.mode == "off"


def test_other_keys_of_the_sim_section_are_skipped_not_an_end(params):
    """A sim section with its own keys before the station.* ones (publish_rate first): every
    station key is still read. Bug: the first non-station key ending the scan (the station's
    required keys then "missing")."""
    sim = {"publish_rate": 50.0, **STATION, "station.initial_parts": 7}
    assert from_sections(params, sim, CONTROL).station.initial_parts == 7


def test_a_wrong_type_in_the_controller_section_names_the_section(params):
    """off_delay_s given as text: one line, prefixed with the controller's section, naming the
    key. Bug: the section prefix (or the whole message) lost."""
    with pytest.raises(FeederConfigError) as info:
        from_sections(params, STATION, {**CONTROL, "off_delay_s": "soon"})
    text = str(info.value)
    assert text.startswith("feeder_controller_node: ") and "off_delay_s" in text, text
    assert "\n" not in text


def test_a_files_errors_start_with_its_path_and_its_config_keeps_it(tmp_path):
    """read_station_config: a bad value in a params file is refused with the file's path first;
    a good file's config records its path as its source. Bugs: the path dropped from the
    message or the config."""
    good = resolve_config("station_example")
    assert read_station_config(good).source == str(good)
    bad = tmp_path / "station.yaml"
    bad.write_text(good.read_text().replace("machine_cycle_s: 4.0", "machine_cycle_s: -4.0"))
    with pytest.raises(FeederConfigError) as info:
        read_station_config(bad)
    assert str(info.value) == (f"{bad}: feeder_sim_node: station.machine_cycle_s=-4.0: must be "
                               "positive")
