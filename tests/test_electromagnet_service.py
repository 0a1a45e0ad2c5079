"""The prediction service under drive/voltage commands (pure Python, no DDS): the newest
command of either kind wins, the coil's outputs, the hammering diagnostics. The numbers are
the core's (checked against the physics in test_electromagnet.py)."""

import pytest

import feeder_model
from feeder_model.core.status import Level
from feeder_model.service import FeederService

MAINS = 325.3


@pytest.fixture()
def service():
    s = FeederService(feeder_model.load("bfv"))
    s.frequency_command(50.0, now_s=0.0)
    return s


def test_the_newest_command_of_either_kind_wins(service):
    """Bug caught: a drive/amplitude ignored after a drive/voltage (or the reverse)."""
    model = service.model
    outcome = service.voltage_command(MAINS, now_s=0.1)
    steady = model.supply_steady_state(50.0, MAINS)
    expected = model.predict(50.0, steady.equivalent_magnet_force_n)
    assert outcome.prediction.accelerations == pytest.approx(expected.accelerations, rel=1e-12)
    assert service.supply.current_rms_a == pytest.approx(steady.current_rms_a, rel=1e-12)
    service.amplitude_command(100.0, now_s=0.2)
    assert service.supply is None
    assert service.prediction.accelerations == pytest.approx(
        model.predict(50.0, 100.0).accelerations, rel=1e-12)
    service.voltage_command(200.0, now_s=0.3)
    assert service.supply.supply_voltage_v == 200.0


def test_a_bad_voltage_is_rejected_and_the_last_state_kept(service):
    """Bug caught: a NaN or negative voltage replacing the last valid prediction."""
    service.voltage_command(MAINS, now_s=0.1)
    kept = service.prediction
    for bad in (float("nan"), -1.0, float("inf")):
        outcome = service.voltage_command(bad, now_s=0.2)
        assert outcome.prediction is None and outcome.rejection.startswith(
            "drive/voltage: supply_voltage=")
        assert service.prediction is kept and service.supply_voltage_v == MAINS
    assert service.status(now_s=0.3).level is Level.ERROR


def test_without_a_coil_the_voltage_is_refused():
    """Bug caught: a voltage command on a feeder without coil parameters crashing the node."""
    mapping = feeder_model.load("bfv").params.to_mapping()
    for key in ("coil_turns", "coil_resistance", "pole_area", "air_gap", "iron_path_length",
                "iron_relative_permeability", "saturation_flux_density", "supply_voltage"):
        del mapping[key]
    service = FeederService.from_mappings(mapping)
    service.frequency_command(50.0, now_s=0.0)
    outcome = service.voltage_command(MAINS, now_s=0.1)
    assert outcome.rejection.startswith("drive/voltage: coil_turns: missing")


def test_hammering_diagnostics(service):
    """OK at the mains voltage, WARN within the margin (10 % of the 1.5 mm gap), ERROR when
    the armature strikes, each published at once (status_changed). Bug caught: a margin not
    measured from the stop, an over-driven feeder reported OK."""
    service.voltage_command(MAINS, now_s=0.1)
    status = service.status(now_s=0.2)
    assert status.level is Level.OK
    values = dict(status.values)
    assert float(values["min_air_gap_m"]) == pytest.approx(service.supply.min_air_gap_m,
                                                           rel=1e-5)
    # the least gap falls with the voltage: find one within 0.15 mm of the stop
    near = next(u for u in range(520, 640, 5)
                if 0 < service.model.supply_steady_state(50.0, float(u)).min_air_gap_m < 1.5e-4)
    outcome = service.voltage_command(float(near), now_s=0.3)
    assert outcome.status_changed
    status = service.status(now_s=0.4)
    assert status.level is Level.WARN and "hammering margin" in status.message
    outcome = service.voltage_command(650.0, now_s=0.5)
    assert outcome.status_changed
    status = service.status(now_s=0.6)
    assert status.level is Level.ERROR and status.message.startswith("hammering")
    service.settings = service.settings.replace(hammering_margin=0.0012)
    service.voltage_command(MAINS, now_s=0.7)   # 1.107 mm least gap, within 1.2 mm
    assert service.status(now_s=0.8).level is Level.WARN
