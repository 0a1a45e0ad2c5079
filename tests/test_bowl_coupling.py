"""The flexible bowl coupled to the 3-DOF feeder (feeder_model.core.coupling, issue 27).

A lumped bowl that can be solved by hand stands in for the FE bowl where the test is about the
coupling alone: a hub (m_h, J_h) bolted to the support and a ring (m_r, J_r) at the rim's
radius on a vertical spring k and a torsional spring k_t. In Craig-Bampton form its
coordinates are (z_hub, theta_hub, q_1 = ring's vertical motion relative to the hub, q_2 =
its twist relative to the hub); the tests rebuild the same feeder in absolute coordinates
(zb, theta_b, zp, z_ring, theta_ring) from its energies, independently of the coupling's
algebra.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

import feeder_model
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.matrices import constraint_coefficient, excitation_per_newton
from feeder_model.core.outputs import ACCELERATION_KEYS, RIM_ACCELERATION_KEYS
from feeder_model.model import FeederModel

TWO_PI = 2.0 * math.pi
RADIUS = 0.2  # m, the lumped ring's radius (= bowl_radius)
#: A bowl group whose closed-form mass (2.95 kg) and inertia (0.088 kg m^2) fit in the BFV's
#: bowl_mass and bowl_inertia; the lumped bowls below replace its FE model.
BOWL_GROUP = dict(bowl_hub_radius=0.05, bowl_radius=RADIUS, bowl_plate_thickness=0.005,
                  bowl_wall_height=0.1, bowl_wall_thickness=0.004, bowl_youngs_modulus=7e10,
                  bowl_poisson_ratio=0.33, bowl_density=2700.0)


@dataclass(frozen=True, eq=False)
class LumpedBowl:
    """A hub and a ring on a vertical and a torsional spring, in the ReducedBowl layout."""

    m_h: float = 2.0
    j_h: float = 0.01
    m_r: float = 4.0
    j_r: float = 0.12
    f_bending_hz: float = 120.0
    f_torsion_hz: float = 300.0
    damping_ratio: float = 0.02

    @property
    def k(self) -> float:
        return self.m_r * (TWO_PI * self.f_bending_hz) ** 2

    @property
    def k_t(self) -> float:
        return self.j_r * (TWO_PI * self.f_torsion_hz) ** 2

    @property
    def mass(self):
        m_h, j_h, m_r, j_r = self.m_h, self.j_h, self.m_r, self.j_r
        return np.array([[m_h + m_r, 0, m_r, 0], [0, j_h + j_r, 0, j_r],
                         [m_r, 0, m_r, 0], [0, j_r, 0, j_r]], dtype=float)

    @property
    def stiffness(self):
        return np.diag([0.0, 0.0, self.k, self.k_t])

    @property
    def frequencies_hz(self):
        return np.array([self.f_bending_hz, self.f_torsion_hz])

    harmonic = np.array([0, 0])
    family = np.array(["bending", "torsion"])

    @property
    def mass_kg(self) -> float:
        return self.m_h + self.m_r

    @property
    def polar_inertia_kg_m2(self) -> float:
        return self.j_h + self.j_r

    def displacement(self, point):
        # the ring is the rim and the track: vertical z_hub + q_1, tangential R (theta + q_2)
        return np.array([[1.0, 0.0, 1.0, 0.0], [0.0, RADIUS, 0.0, RADIUS], [0.0] * 4])


def _params(preset="bfv", **changes):
    return feeder_model.load(preset).params.replace(**BOWL_GROUP, **changes)


def _absolute_model(params, bowl: LumpedBowl):
    """M, K, Q of the feeder with the lumped bowl in absolute coordinates
    g = (zb, theta_b, zp, z_ring, theta_ring), from T and U written out."""
    a = constraint_coefficient(params)
    # y = (zb, theta_b, zp, theta_p, z_ring, theta_ring) = B g
    b = np.zeros((6, 5))
    b[0, 0] = b[1, 1] = b[2, 2] = 1.0
    b[3, :3] = (a, 1.0, -a)
    b[4, 3] = b[5, 4] = 1.0
    support = params.bowl_mass + params.parts_mass - bowl.m_r   # the hub rides the support
    mass = b.T @ np.diag([params.base_mass, params.base_inertia, support,
                          params.bowl_inertia - bowl.j_r, bowl.m_r, bowl.j_r]) @ b
    s = params.spring_count * params.spring_stiffness / math.cos(
        math.radians(params.spring_angle_deg)) ** 2
    kv = params.mount_count * params.mount_stiffness_vertical
    kt = params.mount_count * params.mount_stiffness_horizontal * params.mount_radius ** 2
    d_spring = np.array([1.0, 0, -1.0, 0, 0, 0])          # zb - zp
    d_ring = np.array([0, 0, -1.0, 0, 1.0, 0])            # z_ring - zp
    d_twist = np.array([0, 0, 0, -1.0, 0, 1.0])           # theta_ring - theta_p
    k_y = (s * np.outer(d_spring, d_spring) + kv * np.outer(*[np.eye(6)[0]] * 2)
           + kt * np.outer(*[np.eye(6)[1]] * 2) + bowl.k * np.outer(d_ring, d_ring)
           + bowl.k_t * np.outer(d_twist, d_twist))
    q = np.zeros(5)
    q[:3] = excitation_per_newton(params)
    return mass, b.T @ k_y @ b, q, b


def test_lumped_bowl_coupled_matches_the_feeder_written_in_absolute_coordinates():
    """Bug caught: a wrong hub map T (theta_hub not theta_p of eq. 4), the bowl's mass left in
    (or taken twice out of) the rigid support, or rim outputs from the wrong coordinates."""
    params, bowl = _params(), LumpedBowl()
    model = FeederModel(params, bowl=bowl)
    mass, stiffness, q, b = _absolute_model(params, bowl)
    eigenvalues, phi = __import__("scipy.linalg").linalg.eigh(stiffness, mass)
    expected_hz = np.sqrt(eigenvalues) / TWO_PI
    np.testing.assert_allclose(model.natural_frequencies, expected_hz, rtol=1e-10)
    assert model.basis.flexible.kinds == ("feeder",) * 3 + ("bowl",) * 2
    # the direct solve with the modal damping: feeder modes zeta_1..3, bowl modes 0.02
    zeta = np.array([*params.modal_damping, 0.02, 0.02])
    w = np.sqrt(eigenvalues)
    damping = mass @ phi @ np.diag(2.0 * zeta * w) @ phi.T @ mass
    f = 49.0
    omega = TWO_PI * f
    g = np.linalg.solve(stiffness - omega ** 2 * mass + 1j * omega * damping,
                        q * params.magnet_force)
    y = b @ g
    got = model.predict(f).accelerations
    expected = {"bowl_vertical": abs(y[2]), "bowl_angular": abs(y[3]),
                "base_vertical": abs(y[0]), "rim_vertical": abs(y[4]),
                "rim_tangential": RADIUS * abs(y[5])}
    for key, value in expected.items():
        assert got[key] == pytest.approx(omega ** 2 * value, rel=1e-9), key
    assert got["rim_radial"] == 0.0


def test_rigid_limit_of_a_stiff_lumped_bowl_is_the_rigid_feeder():
    """Bug caught: the bowl's mass not restored by T^T M_b T (the rigid limit would lose m_bowl
    on zp), or damping given to the wrong modes. Physics: as the bowl's springs grow (x 1e6,
    the fixed-interface frequencies x 1000) the relative coordinates q vanish as (f/f_b)^2
    and T^T M_b T puts m_bowl on zp and J_bowl on theta_p: eq. (12) exactly; the residual is
    O((f/f_b)^2) ~ 1e-7 here."""
    stiff = LumpedBowl(f_bending_hz=120e3, f_torsion_hz=300e3)
    for preset in ("bfv", "bft"):
        rigid = feeder_model.load(preset)
        flexible = FeederModel(_params(preset), bowl=stiff)
        np.testing.assert_allclose(flexible.natural_frequencies[:3], rigid.natural_frequencies,
                                   rtol=1e-6)
        got, expected = flexible.predict(49.0), rigid.predict(49.0)
        for key in ACCELERATION_KEYS:
            assert got.accelerations[key] == pytest.approx(expected.accelerations[key],
                                                           rel=1e-5), key
        assert got.accelerations["rim_vertical"] == pytest.approx(
            expected.accelerations["bowl_vertical"], rel=1e-5)
        assert got.accelerations["rim_tangential"] == pytest.approx(
            expected.accelerations["bowl_angular"] * RADIUS, rel=1e-5)


def test_rim_moves_more_than_the_support_by_the_quasi_static_amplification():
    """Bug caught: the rim given the support's motion (no bending), or the bowl's coordinates
    driven by the force instead of by the hub's inertia. Closed form: the ring on its spring,
    base-excited by the hub at f, moves 1 / (1 - (f / f_c)^2) times the hub (f_c the clamped
    frequency, 120 Hz: 1.2103 at 50 Hz), to (2 zeta r)^2 ~ 3e-4 of damping."""
    model = FeederModel(_params(), bowl=LumpedBowl())
    p = model.predict(50.0).accelerations
    expected = 1.0 / (1.0 - (50.0 / 120.0) ** 2)
    assert p["rim_vertical"] / p["bowl_vertical"] == pytest.approx(expected, rel=1e-3)


def test_half_wave_drive_carries_the_bowl_through_its_harmonics():
    """Bug caught: the time domain integrating three modes only, or the rim row built from the
    support's shapes. Under the half-wave force (49 Hz: harmonics at 98, 147 Hz around the
    120 Hz bending mode) the rim's second harmonic is the support's times the base-excitation
    ratio 1 / (1 - (98/120)^2) = 3.0 and its third -1 / (1 - (147/120)^2) (Figs. 7-8: the
    upper bowl carries the higher components the support does not)."""
    model = FeederModel(_params(), bowl=LumpedBowl())
    run = model.simulate(3.0, 4900.0, 49.0, waveform="half_wave")
    keep = run.time >= 2.0 - 0.5 / 4900.0        # the last second: 49 whole periods
    spectra = {key: np.abs(np.fft.rfft(run.acceleration[key][keep][:4900]))
               for key in ("bowl_vertical", "rim_vertical")}
    for order in (2, 3):
        f = 49.0 * order
        ratio = spectra["rim_vertical"][int(f)] / spectra["bowl_vertical"][int(f)]
        assert ratio == pytest.approx(abs(1.0 / (1.0 - (f / 120.0) ** 2)), rel=0.02), order


def test_without_the_bowl_group_the_rigid_model_is_untouched():
    """Bug caught: the bowl group's defaults leaking into a rigid feeder (a flexible basis, rim
    keys, other numbers). The rigid outputs equal, bit for bit, those of the unchanged
    three-mode reference path of the model (ScalarResponse's general loop)."""
    from feeder_model.core.response import ScalarResponse
    model = feeder_model.load("bfv")
    assert not model.params.has_bowl and model.basis.flexible is None
    p = model.predict(49.0)
    assert tuple(p.accelerations) == ACCELERATION_KEYS and p.rim_response == ()
    b = model.basis
    loop = ScalarResponse(b.modal_gain, b.omega_n, b.damping, model.geometry,
                          model.natural_frequencies)._any_modes(49.0, model.params.magnet_force)
    assert loop.acceleration == p.acceleration and loop.floor_force == p.floor_force
    assert set(model.sweep([49.0]).acceleration) == set(ACCELERATION_KEYS)
    assert "rim_vertical" not in model.simulate(0.01, 5000.0, 49.0).acceleration


@pytest.mark.parametrize("changes, starts", [
    (dict(bowl_radius=None), "bowl_radius: missing"),
    (dict(bowl_density=None), "bowl_density: missing"),
    (dict(bowl_hub_radius=0.2), "bowl_hub_radius=0.2"),
    (dict(bowl_wall_thickness=0.25), "bowl_wall_thickness=0.25"),
    (dict(bowl_wall_thickness=None), "bowl_wall_thickness: missing"),
    (dict(bowl_density=25000.0), "bowl_mass=24"),
    (dict(bowl_radius=0.3, bowl_density=6000.0), "bowl_inertia=0.75"),
    (dict(track_height=0.2), "track_height=0.2"),
    (dict(bowl_youngs_modulus=2e15), "bowl_youngs_modulus=2000000000000000.0: must be in"),
])
def test_bad_bowl_input_is_one_line_naming_the_parameter(changes, starts):
    """Bug caught: a bowl heavier than bowl_mass (a negative support mass), a hub outside the
    bowl, a missing wall thickness, ... accepted, or reported without the key."""
    mapping = feeder_model.load("bfv").params.to_mapping()
    mapping.update(BOWL_GROUP)
    for key, value in changes.items():
        if value is None:
            mapping.pop(key)
        else:
            mapping[key] = value
    with pytest.raises(FeederConfigError) as error:
        feeder_model.core.parameters_from_mapping(mapping)
    message = str(error.value)
    assert message.startswith(starts) and "\n" not in message


def test_a_lone_optional_bowl_key_asks_for_the_group():
    """Bug caught: bowl_damping alone silently ignored (the user believes the bowl flexible)."""
    mapping = feeder_model.load("bfv").params.to_mapping()
    mapping["bowl_damping"] = 0.03
    with pytest.raises(FeederConfigError, match=r"^bowl_hub_radius: missing, the bowl"):
        feeder_model.core.parameters_from_mapping(mapping)


def test_bowl_heavier_after_its_fe_model_is_named():
    """Bug caught: a reduced bowl whose own mass exceeds bowl_mass coupled anyway (a negative
    rigid support mass, an indefinite M)."""
    with pytest.raises(FeederConfigError, match=r"^bowl_mass=24.0: must be > the bowl's own"):
        FeederModel(_params(), bowl=LumpedBowl(m_r=30.0))


def test_bowl_modes_of_a_rigid_bowl_is_an_error_naming_the_group():
    """Bug caught: an empty list for a rigid bowl (reads as a bowl without modes)."""
    with pytest.raises(FeederConfigError, match=r"^bowl_radius: not given"):
        feeder_model.load("bfv").bowl_modes()


# ------------------------------------------------------------------ the FE bowl (slow: builds)
@pytest.fixture(scope="module")
def fe(tmp_path_factory):
    """The FE bowl of BOWL_GROUP on the BFV (a coarse mesh, a private cache): (params, bowl,
    a function building the reduced bowl of other parameters)."""
    from feeder_model.bowl import MeshSettings, reduced_bowl
    from feeder_model.model_bowl import bowl_geometry
    cache = tmp_path_factory.mktemp("bowl-cache")
    settings = MeshSettings(layers=1, length_ratio=6.0, max_elements_along=12)

    def build(params, full=False):
        from feeder_model.bowl import full_bowl
        maker = full_bowl if full else reduced_bowl
        return maker(bowl_geometry(params), cache_dir=cache, settings=settings)
    params = _params()
    return params, build(params), build


def _quasi_static_ratio(bowl, frequency_hz: float) -> float:
    """Rim over hub vertical motion of the clamped bowl base-excited by its hub at f:
    m_j q_j'' + k_j q_j = -L_j z_hub'' gives rim / z_hub = 1 + sum_j Gamma_j r_j^2 / (1 - r_j^2),
    Gamma_j = d_j L_j / m_j (d_j: rim vertical per q_j, L_j = M_b[q_j, z_hub])."""
    mass = np.asarray(bowl.mass)
    d = np.asarray(bowl.displacement("rim"))[0]
    r2 = (frequency_hz / np.asarray(bowl.frequencies_hz)) ** 2
    gamma = d[2:] * mass[2:, 0] / np.diag(mass)[2:]
    return float(d[0] + np.sum(gamma * r2 / (1.0 - r2)))


@pytest.mark.slow
def test_fe_rim_moves_more_than_the_support_by_the_quasi_static_amplification(fe):
    """Bug caught: the rim row taken from the support (no bending), or the bowl's modal
    coordinates coupled to the force instead of to the hub's inertia. Independent closed form:
    the clamped bowl base-excited by the coupled model's hub motion (undamped; the 2 % bowl
    damping changes it by (2 zeta r)^2 ~ 1e-4)."""
    params, bowl, _ = fe
    p = FeederModel(params, bowl=bowl).predict(50.0).accelerations
    ratio = p["rim_vertical"] / p["bowl_vertical"]
    assert ratio > 1.05   # the bottom bends under its inertia at the 50 Hz drive
    assert ratio == pytest.approx(_quasi_static_ratio(bowl, 50.0), rel=2e-3)


@pytest.mark.slow
def test_fe_rigid_limit_matches_the_rigid_model(fe):
    """Bug caught: the bowl's mass or inertia not restored on zp, theta_p by T^T M_b T, or
    counted twice. With bowl_youngs_modulus x 1000 the clamped frequencies rise x 31.6, the
    bowl's coordinates shrink as (f/f_b)^2 and the coupled M, K become eq. (12)'s: every
    output of the rigid model (same bowl_mass, bowl_inertia) within 1e-4; the rim's vertical
    excess over the support is the quasi-static (f/f_b)^2 term, ~1e-4 here, as computed."""
    params, _, build = fe
    stiff = params.replace(bowl_youngs_modulus=1000.0 * params.bowl_youngs_modulus)
    bowl = build(stiff)
    flexible, rigid = FeederModel(stiff, bowl=bowl), feeder_model.load("bfv")
    np.testing.assert_allclose(flexible.natural_frequencies[:3], rigid.natural_frequencies,
                               rtol=1e-4)
    got, expected = flexible.predict(49.0), rigid.predict(49.0)
    for group in ("acceleration", "floor_force", "displacement", "phase_deg"):
        for key, value in expected.to_dict()[group].items():
            assert got.to_dict()[group][key] == pytest.approx(value, rel=1e-4), (group, key)
    excess = got.accelerations["rim_vertical"] / got.accelerations["bowl_vertical"] - 1.0
    assert excess == pytest.approx(_quasi_static_ratio(bowl, 49.0) - 1.0, rel=0.02)
    assert got.accelerations["rim_tangential"] == pytest.approx(
        expected.accelerations["bowl_angular"] * params.bowl_radius, rel=1e-4)


@pytest.mark.slow
def test_reduction_keeps_the_feeder_frequencies_below_500_hz(fe):
    """Bug caught: too few kept modes or a Craig-Bampton basis without the hub's static
    modes (the coupled frequencies would drift from the full FE bowl on the feeder)."""
    from feeder_model.core.modal import compute_coupled_basis
    params, bowl, build = fe
    reduced = compute_coupled_basis(params, bowl).natural_frequencies_hz
    full = compute_coupled_basis(params, build(params, full=True)).natural_frequencies_hz
    count = int(np.sum(full < 500.0))
    assert count >= 4    # the three feeder modes and the first bowl mode
    np.testing.assert_allclose(reduced[:count], full[:count], rtol=5e-3)


@pytest.mark.slow
def test_harmonics_above_zero_neither_couple_nor_respond(fe):
    """Bug caught: n >= 1 modes given a participation (a peak in the axisymmetric drive's
    response at their frequency), or listed at a shifted frequency. An n >= 1 field has
    cos(n theta) dependence: its resultant vertical force and axial torque on the hub vanish,
    so it keeps its clamped frequency in the feeder and the rim's response has no peak there."""
    params, bowl, _ = fe
    model = FeederModel(params, bowl=bowl)
    higher = [m for m in bowl.clamped_modes if m.harmonic >= 1 and m.frequency_hz < 500.0]
    assert higher
    f = np.linspace(60.0, 500.0, 8801)
    rim = model.sweep(f).acceleration["rim_vertical"] / f ** 2   # displacement-like
    peaks = f[1:-1][(rim[1:-1] > rim[:-2]) & (rim[1:-1] > rim[2:])]
    bowl_n0 = [x for x, k in zip(model.natural_frequencies, model.basis.flexible.kinds)
               if k == "bowl" and x < 500.0]
    np.testing.assert_allclose(peaks, bowl_n0, rtol=5e-3)   # damped peaks, 2 % damping
    for mode in higher:
        assert np.min(np.abs(peaks - mode.frequency_hz)) > 1.0, mode


# ------------------------------------------------------------------ front ends on the lumped bowl
@pytest.fixture()
def lumped_everywhere(monkeypatch):
    """Every model built from parameters gets the lumped bowl (no FE build), and the bowl has
    no n >= 1 modes."""
    from feeder_model import model_bowl
    bowl = LumpedBowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda params: bowl)
    monkeypatch.setattr(model_bowl, "clamped_entries", lambda params, top: [])
    return bowl


def _set_arguments():
    return [text for key, value in BOWL_GROUP.items() for text in ("--set", f"{key}={value}")]


def test_cli_bowl_json_lists_the_coupled_modes(lumped_everywhere, capsys):
    """Bug caught: the command listing the clamped frequencies instead of the coupled ones, the
    kinds swapped, or modes above --max-frequency. Reference: the absolute-coordinate model."""
    import json
    from feeder_model.cli import main
    params = _params()
    mass, stiffness, _, _ = _absolute_model(params, lumped_everywhere)
    expected = np.sqrt(__import__("scipy.linalg").linalg.eigh(stiffness, mass)[0]) / TWO_PI
    assert main(["bowl", "bfv", *_set_arguments(), "--max-frequency", "200", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    np.testing.assert_allclose([m["frequency_hz"] for m in modes], expected[:4], rtol=1e-9)
    assert [m["kind"] for m in modes] == ["feeder"] * 3 + ["bowl"]
    assert set(modes[0]) == {"frequency_hz", "harmonic", "multiplicity", "kind"}


def test_cli_bowl_of_a_rigid_feeder_is_one_line_exit_2(capsys):
    """Bug caught: a traceback (or an empty table) for a feeder without the bowl group."""
    from feeder_model.cli import main
    assert main(["bowl", "bfv"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("feeder-model: error: bowl_radius: not given") and "\n" not in err


def test_batch_of_flexible_feeders_is_each_feeders_coupled_model(lumped_everywhere):
    """Bug caught: the batch's closed-form 3-DOF kernel used for flexible bowls (the bowl's
    mass back on the support, no rim outputs). Each sampled feeder equals its own coupled model,
    whose frequencies are those of the absolute-coordinate feeder."""
    from feeder_model.batch import evaluate
    params = _params()
    stiffness = np.array([3.0e5, 3.5e5, 4.0e5])
    result = evaluate(params, {"spring_stiffness": stiffness}, 49.0)
    for i, k in enumerate(stiffness):
        one = params.replace(spring_stiffness=float(k))
        mass, stiff, _, _ = _absolute_model(one, lumped_everywhere)
        expected = np.sqrt(__import__("scipy.linalg").linalg.eigh(stiff, mass)[0][:3]) / TWO_PI
        np.testing.assert_allclose(result.natural_frequencies[i], expected, rtol=1e-9)
        p = FeederModel(one, bowl=lumped_everywhere).predict(49.0).accelerations
        for key in (*ACCELERATION_KEYS, *RIM_ACCELERATION_KEYS):
            assert result.accelerations[key][i] == pytest.approx(p[key], rel=1e-12), key


# ------------------------------------------------------------------ the presets and the fit
@pytest.mark.slow
@pytest.mark.parametrize("name", ["bfv", "bft"])
def test_flexible_presets_have_table_1s_bowl_modes(name):
    """Bug caught: a preset whose assumed bowl drifted from the paper's modes 4-6 (a changed
    dimension, a changed FE model), or a rigid preset that picked up the bowl group."""
    from feeder_model.core import paper
    model = feeder_model.load(f"{name}_flexible")
    bowl = [m.frequency_hz for m in model.bowl_modes() if m.kind == "bowl"][:3]
    np.testing.assert_allclose(bowl, paper.TABLE1_BOWL_MODES_HZ[name],
                               atol=paper.TABLE1_TOLERANCE_HZ)
    assert feeder_model.load(name).basis.flexible is None


@pytest.mark.slow
def test_bowl_fit_recovers_the_thicknesses_of_known_modes():
    """Bug caught: a fit that matches the modes in the wrong order or moves the wrong
    parameter. Closed loop: modes computed from known thicknesses, the fit started 15 % and
    -10 % off must return them (the modes depend on both: plate bending, wall shell)."""
    from feeder_model.analysis.bowl_fit import bowl_frequencies, fit_bowl
    from feeder_model.bowl import MeshSettings
    coarse = MeshSettings(layers=1, length_ratio=6.0, max_elements_along=12)
    truth = feeder_model.load("bfv_flexible").params
    modes = [m.frequency_hz for m in bowl_frequencies(truth, coarse)[:3]]
    start = truth.replace(bowl_plate_thickness=1.15 * truth.bowl_plate_thickness,
                          bowl_wall_thickness=0.9 * truth.bowl_wall_thickness)
    fit = fit_bowl(start, modes, settings=coarse)
    assert fit.fitted == pytest.approx((truth.bowl_plate_thickness,
                                        truth.bowl_wall_thickness), rel=5e-3)
    assert max(abs(r) for r in fit.residuals_hz) < 0.05


def test_virtual_feeder_sensor_on_the_rim_measures_the_rim(lumped_everywhere):
    """Bug caught: bowl_sensor ignored (the simulated sensor stays on the support), or the rim
    channel of the time domain not the rim's. After settling, the lock-in reads the rim's
    steady amplitude, which the closed form puts 1 / (1 - (50/120)^2) = 1.21 above the
    support's."""
    from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder
    model = FeederModel(_params(), bowl=lumped_everywhere)
    settings = SimSettings(measurement_rate=10.0, sample_rate=5000.0, initial_frequency=50.0)
    readings = {}
    for sensor in ("support", "rim"):
        feeder = VirtualFeeder(model, settings.replace(bowl_sensor=sensor))
        feeder.command_frequency(50.0)
        feeder.command_force(model.params.magnet_force)
        for _ in range(30):            # 3 s: the feeder modes settle (the slowest in ~1 s)
            readings[sensor] = feeder.tick().vertical
    p = model.predict(50.0).accelerations
    assert readings["support"] == pytest.approx(p["bowl_vertical"], rel=5e-3)
    assert readings["rim"] == pytest.approx(p["rim_vertical"], rel=5e-3)
    assert readings["rim"] / readings["support"] == pytest.approx(
        1.0 / (1.0 - (50.0 / 120.0) ** 2), rel=5e-3)


def test_virtual_feeder_rim_sensor_needs_a_flexible_bowl():
    """Bug caught: a rim sensor on a rigid bowl silently reading the support (or a KeyError)."""
    from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder
    with pytest.raises(FeederConfigError, match=r"^bowl_sensor='rim': the feeder's bowl is rigid"):
        VirtualFeeder(feeder_model.load("bfv"), SimSettings(bowl_sensor="rim"))
    with pytest.raises(FeederConfigError, match=r"^bowl_sensor='top': must be support or rim"):
        SimSettings(bowl_sensor="top").check()


def test_calibrate_bowl_modes_of_a_rigid_feeder_is_one_line_exit_2(capsys):
    """Bug caught: a traceback (or a silent no-op fit) for --bowl-modes without the bowl group."""
    from feeder_model.cli import main
    assert main(["calibrate", "bfv", "--bowl-modes", "110", "125", "163"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("feeder-model: error: bowl_radius: not given") and "\n" not in err


def test_supply_and_conveying_reach_the_rigid_limit():
    """Bug caught: the coil's gap closure taken over the bowl's coordinates (Q has zeros
    there, the magnets act between base and support), or conveying evaluated off the track's
    point. With a stiff lumped bowl both become the rigid feeder's (the bowl's coordinates
    vanish as (f/f_b)^2 ~ 1e-7)."""
    stiff = LumpedBowl(f_bending_hz=120e3, f_torsion_hz=300e3)
    rigid = feeder_model.load("bfv")
    flexible = FeederModel(_params(), bowl=stiff)
    a, b = flexible.supply_steady_state(50.0), rigid.supply_steady_state(50.0)
    assert a.current_rms_a == pytest.approx(b.current_rms_a, rel=1e-5)
    assert a.min_air_gap_m == pytest.approx(b.min_air_gap_m, rel=1e-5)
    va = flexible.convey(50.0).conveying.mean_velocity
    vb = rigid.convey(50.0).conveying.mean_velocity
    assert va == pytest.approx(vb, rel=1e-4)


def test_conveying_rides_the_track_point_of_the_flexible_bowl():
    """Bug caught: the parts given the support's motion on a flexible bowl. On the lumped bowl
    the track is the ring: its vertical motion is the rim's, its tangential the rim's at the
    track's radius (a shelf on the wall)."""
    from feeder_model.conveying.solver import track_point_motion
    model = FeederModel(_params(), bowl=LumpedBowl())
    p = model.predict(50.0)
    vertical, tangential = track_point_motion(model, 50.0, p.magnet_force_n,
                                              model.params.track_radius)
    rim_v, rim_t, _ = p.rim_response
    assert vertical == pytest.approx(rim_v, rel=1e-12)
    assert tangential == pytest.approx(rim_t * model.params.track_radius / RADIUS, rel=1e-12)
    assert abs(vertical) > abs(p.response[2]) * 1.2    # the ring moves more than the support
    motion = model.convey(50.0).track_motion
    assert motion.vertical_m == pytest.approx(abs(vertical), rel=1e-12)


def test_cli_simulate_of_a_flexible_feeder_reports_the_rim(lumped_everywhere, capsys):
    """Bug caught: the settling time refusing the support's three-coordinate state of a
    flexible feeder (a traceback after a ramp), or the rim missing from the summary."""
    import json
    from feeder_model.cli import main
    assert main(["simulate", "bfv", *_set_arguments(), "--duration", "0.4", "--rate", "5000",
                 "--frequency", "49", "--ramp", "0.1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    peak = data["steady_state"]["peak"]["acceleration"]
    p = FeederModel(_params(), bowl=lumped_everywhere).predict(49.0).accelerations
    assert peak["rim_vertical"] == pytest.approx(p["rim_vertical"], rel=1e-6)
    assert data["settling_time_s"] > 0.1


def test_start_up_rings_the_coupled_bowl_mode():
    """Bug caught: the bowl's modes integrated with the wrong poles (or left out of the time
    domain). Started from rest the rim rings at the coupled bending mode's frequency (the
    lumped bowl's 124 Hz on the BFV, not the clamped 120 Hz), decaying with its 2 % damping:
    in the first 0.25 s its spectrum peaks there, between the sine drive's 49 Hz and nothing
    else."""
    model = FeederModel(_params(), bowl=LumpedBowl())
    coupled = [f for f, k in zip(model.natural_frequencies, model.basis.flexible.kinds)
               if k == "bowl"][0]
    run = model.simulate(0.25, 8000.0, 49.0)
    rim = run.acceleration["rim_vertical"] - run.acceleration["bowl_vertical"]
    spectrum = np.abs(np.fft.rfft(rim * np.hanning(rim.size)))
    f = np.fft.rfftfreq(rim.size, 1.0 / 8000.0)
    band = (f > 80.0) & (f < 400.0)
    assert f[band][np.argmax(spectrum[band])] == pytest.approx(coupled, abs=4.0)
    mass, stiffness, _, _ = _absolute_model(model.params, LumpedBowl())
    independent = np.sqrt(__import__("scipy.linalg").linalg.eigh(stiffness, mass)[0][3])
    assert coupled == pytest.approx(independent / TWO_PI, rel=1e-10)
    assert coupled > 120.0 + 2.0   # the hub moves: the coupled mode is above the clamped one


def test_validity_limit_moves_to_the_reduced_models_own(lumped_everywhere, capsys):
    """Bug caught: the rigid 100 Hz warning kept for a flexible bowl (which models its modes),
    or no limit at all. The reduced model is trusted to its highest kept clamped mode over 4
    (core.coupling.REDUCTION_MARGIN, measured in tests/test_bowl_validity.py; the lumped
    bowl's torsion mode 300 Hz: 75 Hz)."""
    from feeder_model.cli import main
    model = FeederModel(_params(), bowl=lumped_everywhere)
    assert model.validity_limit_hz == pytest.approx(300.0 / 4.0)
    assert main(["predict", "bfv", *_set_arguments(), "--frequency", "60"]) == 0
    assert "warning" not in capsys.readouterr().err       # below the limit
    assert main(["predict", "bfv", *_set_arguments(), "--frequency", "90"]) == 0
    err = capsys.readouterr().err       # below the rigid 100 Hz, above the reduced bowl's
    assert "above the reduced flexible bowl's validity limit 75 Hz" in err
