"""The model's face (feeder_model/model.py) against its documented contract (issue 25, mutation).

``FeederModel`` translates: its methods check the drive and hand their arguments to the
module that does the work (time_domain, transient, periodic, steady_state, solver,
model_bowl). These tests hold each hand-over to the documented signature with a recording
stand-in for the worker, the floor forces to the mount stiffnesses by hand, and the fast
paths of ``predict`` to the checks they short-cut.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import pytest

import feeder_model
from feeder_model.core.drive import check_frequency, check_magnet_force
from feeder_model.core.errors import DriveCommandError, SimulationError


@pytest.fixture
def bfv():
    return feeder_model.load("bfv")


def _recorder(monkeypatch, module, name, answer=None):
    """Replace ``module.name`` by a stand-in that records its arguments."""
    calls = []

    def stand_in(*args, **kwargs):
        calls.append((args, kwargs))
        return answer
    monkeypatch.setattr(module, name, stand_in)
    return calls


def test_a_force_simulation_hands_every_argument_on_with_sine_by_default(bfv, monkeypatch):
    """Catches the default waveform of a force drive not "sine", or an argument of
    ``simulate`` (duration, rate, frequency, force, ramp, schedule, progress) dropped, swapped
    or replaced by None on its way to dynamics.time_domain.simulate."""
    from feeder_model.dynamics import time_domain
    calls = _recorder(monkeypatch, time_domain, "simulate")
    schedule, progress = object(), object()
    bfv.simulate(2.0, 500.0, 49.0, 80.0, ramp_s=0.5, schedule=schedule, progress=progress)
    bfv.simulate(1.0, 400.0, 48.0, 70.0, waveform="square")
    assert calls[0] == ((bfv, 2.0, 500.0, 49.0, 80.0, "sine", 0.5, schedule, progress), {})
    assert calls[1] == ((bfv, 1.0, 400.0, 48.0, 70.0, "square", 0.0, None, None), {})


def test_a_supply_simulation_hands_every_argument_on_with_half_wave_by_default(bfv,
                                                                               monkeypatch):
    """Catches the supply path's default waveform not "half_wave" (the documented default of
    a supply), the firing angle, voltage, ramp, schedule or progress lost on the way to
    electromagnet.transient.simulate_supply, or a supply run sent to the force simulation."""
    from feeder_model.dynamics import time_domain
    from feeder_model.electromagnet import transient
    forced = _recorder(monkeypatch, time_domain, "simulate")
    calls = _recorder(monkeypatch, transient, "simulate_supply")
    schedule, progress = object(), object()
    bfv.simulate(2.0, 500.0, 50.0, supply_voltage=200.0, firing_angle_deg=30.0, ramp_s=0.25,
                 schedule=schedule, progress=progress)
    bfv.simulate(1.0, 400.0, 60.0, supply_voltage=100.0, waveform="full_wave")
    assert calls[0] == ((bfv, 2.0, 500.0, 50.0, 200.0, "half_wave", 30.0, 0.25, schedule,
                         progress), {})
    assert calls[1] == ((bfv, 1.0, 400.0, 60.0, 100.0, "full_wave", 0.0, 0.0, None, None), {})
    assert forced == []


def test_a_simulation_refuses_a_firing_angle_without_a_supply_and_a_force_with_one(bfv):
    """Catches a firing angle silently ignored on a force drive (issue 25, item 17) and a
    run given both a magnet force and a supply voltage driven by one of them unseen: each is
    one line naming the argument and its value."""
    with pytest.raises(SimulationError) as error:
        bfv.simulate(1.0, 400.0, 50.0, firing_angle_deg=30.0)
    assert str(error.value) == ("firing_angle_deg=30.0: needs supply_voltage (the thyristor "
                                "delay of a supply; a force drive has none)")
    with pytest.raises(SimulationError) as error:
        bfv.simulate(1.0, 400.0, 50.0, 80.0, supply_voltage=200.0)
    assert str(error.value) == ("magnet_force=80.0: give either a magnet force or a supply "
                                "voltage, not both")


def test_the_steady_state_methods_hand_their_arguments_on(bfv, monkeypatch):
    """Catches periodic_steady_state's waveform, settling_time's tolerance or waveform,
    supply_steady_state's keywords (waveform, firing angle, start-up check) or convey's
    force dropped or swapped on the way to their modules, and settling_time not returning the
    result's ``settling_time_s`` (s)."""
    from feeder_model.conveying import solver
    from feeder_model.dynamics import periodic
    from feeder_model.electromagnet import steady_state
    steady = _recorder(monkeypatch, periodic, "periodic_steady_state")
    settle = _recorder(monkeypatch, periodic, "settling_time", SimpleNamespace(settling_time_s=1.25))
    supply = _recorder(monkeypatch, steady_state, "supply_steady_state")
    convey = _recorder(monkeypatch, solver, "convey_feeder")
    bfv.periodic_steady_state(49.0, 80.0, "square")
    bfv.periodic_steady_state(48.0)
    assert bfv.settling_time(49.0, 70.0, "half_wave", 0.05) == 1.25
    bfv.settling_time(47.0)
    bfv.supply_steady_state(50.0, 200.0, waveform="full_wave", firing_angle_deg=20.0,
                            check_startup=True)
    bfv.supply_steady_state(60.0)
    bfv.convey(49.0, 90.0)
    bfv.convey(48.0)
    assert steady == [((bfv, 49.0, 80.0, "square"), {}), ((bfv, 48.0, None, "sine"), {})]
    assert settle == [((bfv, 49.0, 70.0, "half_wave", 0.05), {}),
                      ((bfv, 47.0, None, "sine", 0.02), {})]
    assert supply == [((bfv, 50.0, 200.0), dict(waveform="full_wave", firing_angle_deg=20.0,
                                                 check_startup=True)),
                      ((bfv, 60.0, None), dict(waveform="half_wave", firing_angle_deg=0.0,
                                               check_startup=False))]
    assert convey == [((bfv, 49.0, 90.0), {}), ((bfv, 48.0, None), {})]


def test_bowl_modes_hands_its_options_on_with_the_documented_defaults(bfv, monkeypatch):
    """Catches bowl_modes' defaults changed (the coupled, reduced listing up to 500 Hz) or an
    option passed under another name."""
    from feeder_model import model_bowl
    calls = _recorder(monkeypatch, model_bowl, "bowl_modes", [])
    bfv.bowl_modes()
    bfv.bowl_modes(clamped=True, reduced=False, max_frequency_hz=120.0)
    assert calls == [((bfv,), dict(clamped=False, reduced=True, max_frequency_hz=500.0)),
                     ((bfv,), dict(clamped=True, reduced=False, max_frequency_hz=120.0))]


def test_the_floor_forces_are_the_mounts_stiffnesses_times_the_base_motion(bfv):
    """Catches the mounts' count, a stiffness or the mount radius's power wrong in the output
    geometry (vertical n k_v |zb|, tangential n k_h r_m |theta_b|, torque n k_h r_m^2
    |theta_b|, written out from the parameters), or the base's sensor radius not
    defaulting to the mount radius."""
    p = bfv.params
    out = bfv.predict(49.0, 80.0)
    zb, theta_b = abs(out.response[0]), abs(out.response[1])
    n, kv, kh, rm = (p.mount_count, p.mount_stiffness_vertical, p.mount_stiffness_horizontal,
                     p.mount_radius)
    assert out.floor_forces["vertical"] == pytest.approx(n * kv * zb, rel=1e-12)
    assert out.floor_forces["tangential"] == pytest.approx(n * kh * rm * theta_b, rel=1e-12)
    assert out.floor_forces["torque"] == pytest.approx(n * kh * rm * rm * theta_b, rel=1e-12)
    w2 = (2 * math.pi * 49.0) ** 2
    assert out.accelerations["base_tangential"] == pytest.approx(w2 * theta_b * rm, rel=1e-12)
    assert out.accelerations["bowl_tangential"] == pytest.approx(
        w2 * abs(out.response[3]) * p.bowl_sensor_radius_m, rel=1e-12)


@pytest.mark.parametrize("frequency", [49, 0.0, -3.0, 2e4, math.nan, True, "49"])
def test_predict_is_the_checked_path_for_whatever_is_not_a_plain_float_in_range(bfv, frequency):
    """Catches predict's fast path taking what check_frequency would refuse (a zero, negative,
    too high, NaN, boolean or text frequency) or refusing what it accepts (an int): the
    result or the error is exactly check_frequency's."""
    try:
        checked = check_frequency(frequency)
    except DriveCommandError as expected:
        with pytest.raises(DriveCommandError) as error:
            bfv.predict(frequency, 80.0)
        assert str(error.value) == str(expected)
    else:
        assert bfv.predict(frequency, 80.0).response == bfv.predict(checked, 80.0).response


@pytest.mark.parametrize("force", [80, -1.0, 2e6, math.nan, True])
def test_predict_checks_a_force_that_is_not_a_plain_float_in_range(bfv, force):
    """Catches the force's fast path taking a negative, absurd, NaN or boolean force, or
    refusing an int: the result or the error is exactly check_magnet_force's; and no force
    means the parameters' ``magnet_force``."""
    try:
        checked = check_magnet_force(force)
    except DriveCommandError as expected:
        with pytest.raises(DriveCommandError) as error:
            bfv.predict(49.0, force)
        assert str(error.value) == str(expected)
    else:
        assert bfv.predict(49.0, force).response == bfv.predict(49.0, checked).response
    default = bfv.predict(49.0)
    assert default.magnet_force_n == bfv.params.magnet_force
    assert default.response == bfv.predict(49.0, float(bfv.params.magnet_force)).response


def test_a_rigid_models_face_says_what_it_is(bfv):
    """Catches a rigid bowl reported flexible, its validity limit not the parameters' rigid
    body limit, with_parameters changing the model it was called on (or not applying the
    change), from_mapping not validating, a sweep of a rigid feeder carrying rim rows, the
    response's rows beyond the four coordinates, a sweep's or a response's force not checked
    (or not the parameters' by default), and the repr's format."""
    assert bfv.flexible is False
    assert bfv.validity_limit_hz == bfv.params.rigid_body_limit
    stiffer = bfv.with_parameters(spring_stiffness=2.0 * bfv.params.spring_stiffness)
    assert stiffer.params.spring_stiffness == 2.0 * bfv.params.spring_stiffness
    assert stiffer.natural_frequencies[2] > bfv.natural_frequencies[2]
    assert bfv.params.spring_stiffness == feeder_model.load("bfv").params.spring_stiffness
    values = {f.name: getattr(bfv.params, f.name) for f in dataclasses.fields(bfv.params)}
    again = type(bfv).from_mapping(values)
    assert again.natural_frequencies == bfv.natural_frequencies
    sweep = bfv.sweep([40.0, 49.0])
    assert sweep.rim_response is None and set(sweep.acceleration) == {
        "base_vertical", "base_tangential", "base_angular", "bowl_vertical",
        "bowl_tangential", "bowl_angular"}
    assert bfv.response([40.0, 49.0]).shape == (4, 2)
    assert sweep.magnet_force_n == bfv.params.magnet_force
    for call in (bfv.sweep, bfv.response):
        with pytest.raises(DriveCommandError) as error:
            call([49.0], -1.0)
        with pytest.raises(DriveCommandError) as expected:
            check_magnet_force(-1.0)
        assert str(error.value) == str(expected.value)
    # the frequencies themselves are held to the paper's Table 4 in test_model_paper.py
    assert repr(bfv) == "FeederModel(vertical, natural frequencies [8.05, 14.14, 52.03] Hz)"


def test_a_flexible_models_rim_carries_the_truncated_modes_share_on_both_paths():
    """Catches the facade building its fast paths without the bowl's rim recovery (m5c:
    ``rim_recovery`` not handed to ScalarResponse or to the blocked sweep, so the rim's
    outputs miss the truncated modes' share), the rim's gain rows not stacked under the
    support's, or a flexible sweep without its rim rows or its support's response
    (zb, theta_b, zp, theta_p). Reference: the feeder with a lumped
    bowl in absolute coordinates (tests/test_bowl_coupling.py) solved directly with its modal
    damping, r = (K - w^2 M + i w C)^-1 Q F, the rim (z_ring, R theta_ring, 0) of it, plus
    S(w) a with the hub's load a = M^-1 (Q F - K r) on (zp, theta_p) (core/coupling's
    docstring) and S(w) written out from the recovery's data."""
    import numpy as np
    import scipy.linalg
    from test_bowl_coupling import RADIUS, _absolute_model, _params
    from test_mutation_coupling import _recovering_bowl
    from feeder_model.model import FeederModel
    bowl = _recovering_bowl((700.0,))
    params = _params()
    model = FeederModel(params, bowl=bowl)
    rec = model.basis.flexible.rim_recovery
    m, k, q, b = _absolute_model(params, bowl)
    w2, phi = scipy.linalg.eigh(k, m)
    zeta = np.asarray(model.basis.damping)
    c = m @ phi @ np.diag(2.0 * zeta * np.sqrt(w2)) @ phi.T @ m
    force = 90.0

    def rim(f):
        w = 2 * math.pi * f
        r = np.linalg.solve(k - w ** 2 * m + 1j * w * c, q * force)
        load = (b @ np.linalg.solve(m, q * force - k @ r))[2:4]
        s = rec.static + rec.modal[:, :, 0] / (rec.omega[0] ** 2 - w ** 2
                                               + 2j * 0.03 * rec.omega[0] * w)
        return np.array([r[3], RADIUS * r[4], 0.0]) + s @ load

    frequencies = [49.0, 160.0, 450.0]
    sweep = model.sweep(frequencies, force)
    for n, f in enumerate(frequencies):
        expected = rim(f)
        p = model.predict(f, force)
        assert np.array(p.rim_response) == pytest.approx(expected, rel=1e-7,
                                                         abs=1e-9 * abs(expected).max())
        assert sweep.rim_response[:, n] == pytest.approx(expected, rel=1e-7,
                                                         abs=1e-9 * abs(expected).max())
        w = 2 * math.pi * f
        support = (b @ np.linalg.solve(k - w ** 2 * m + 1j * w * c, q * force))[:4]
        for got in (np.array(p.response), sweep.response[:, n]):
            assert got == pytest.approx(support, rel=1e-7, abs=1e-9 * abs(support).max())
    # the share is not lost in the tolerance: the radial rim row is the recovery's alone
    assert abs(rim(450.0)[2]) > 1e-3 * abs(rim(450.0)).max()


def test_load_hands_the_node_on_to_the_params_file(tmp_path):
    """Catches ``feeder_model.load`` dropping its ``node`` (m5c): a params file of two feeder
    nodes (base_mass 39 and 78 kg, tests/test_config_files.py's sections) is then refused for
    want of a node, or read for the other node; each node asked for gives its own base mass,
    and the overrides still apply on top."""
    from test_config_files import FQN_A, FQN_B, bfv_section
    path = tmp_path / "line1.yaml"
    path.write_text(bfv_section(FQN_A) + bfv_section(FQN_B, base_mass=("39.0", "78.0")))
    assert feeder_model.load(path, node="/line1/feeder_b").params.base_mass == 78.0
    assert feeder_model.load(path, node=FQN_A).params.base_mass == 39.0
    assert feeder_model.load(path, {"base_mass": 50.0}, "/line1/feeder_b").params.base_mass == 50.0
