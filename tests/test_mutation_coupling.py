"""core/coupling's helpers by hand (issue 25, mutation): the hub map of eq. (4), the strain
energy classification, the damping per kind, the eigenproblem's refusals and the reduced
model's validity limit, each against a value worked out in the test."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from feeder_model.core.coupling import (ModeEntry, classify, hub_map, modal_damping_of,
                                        solve_coupled, support_observation, validity_limit)
from feeder_model.core.errors import FeederConfigError


def test_the_hub_follows_the_support_as_eq_4_says():
    """Catches the hub's twist built with a sign of eq. (4) wrong (theta_p = theta_b +
    a (zb - zp)), the hub's axial motion taken from zb, or a modal coordinate shifted: the
    coupled vector (zb, theta_b, zp, q1, q2) = (1, 2, 3, 4, 5) with a = 0.5 puts the hub at
    z = 3, theta = 2 + 0.5 (1 - 3) = 1, and the support's theta_p at 1 too."""
    r = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert hub_map(0.5, 2) @ r == pytest.approx([3.0, 1.0, 4.0, 5.0])
    assert support_observation(0.5, 2) @ r == pytest.approx([1.0, 2.0, 3.0, 1.0])
    assert hub_map(0.5, 0).shape == (2, 3)


def test_the_three_modes_least_strained_in_the_bowl_are_the_feeders():
    """Catches the share computed over the wrong coordinates (the bowl's are q, from index 3),
    the share not normalised by the mode's whole strain energy, more or fewer than three
    feeder modes, or the largest shares taken: K = diag(1, 1, 1, 4, 9) and five unit modes
    with known shares."""
    k = np.diag([1.0, 1.0, 1.0, 4.0, 9.0])
    shapes = np.array([[1.0, 0.0, 0.0, 0.0, 1.0],
                       [0.0, 1.0, 0.0, 0.0, 0.0],
                       [0.0, 0.0, 1.0, 0.0, 0.0],
                       [0.0, 0.0, 1.0, 1.0, 0.0],
                       [1.0, 0.0, 0.0, 0.0, 1.0]])
    kinds, share = classify(shapes, k)
    # mode 0: (zb, q2) -> 9 / (1 + 9); mode 1: theta_b only -> 0; mode 2: zp, q1 -> 4 / 5;
    # mode 3: q1 only -> 1; mode 4: zb, q2 -> 0.9
    assert share == pytest.approx([0.9, 0.0, 0.8, 1.0, 0.9])
    assert kinds == ("feeder", "feeder", "feeder", "bowl", "bowl")


def test_the_feeder_modes_take_modal_damping_in_order_and_the_bowls_theirs():
    """Catches the feeder modes' damping taken out of order or from the wrong list, and the
    bowl's modes given a feeder ratio."""
    params = SimpleNamespace(modal_damping=(0.01, 0.02, 0.03), bowl_damping_ratio=0.05)
    kinds = ("bowl", "feeder", "feeder", "bowl", "feeder")
    assert modal_damping_of(kinds, params) == pytest.approx([0.05, 0.01, 0.02, 0.05, 0.03])


def test_the_eigenproblems_refusals_are_one_line():
    """Catches a negative stiffness eigenvalue (an unstable coupled feeder) returned as a NaN
    frequency, and an indefinite mass matrix's LinAlgError escaping as a traceback."""
    omega, shapes = solve_coupled(np.diag([1.0, 4.0]), np.diag([4.0, 4.0]))
    assert omega == pytest.approx([1.0, 2.0])
    with pytest.raises(FeederConfigError) as error:
        solve_coupled(np.eye(2), np.diag([-1.0, 4.0]))
    assert str(error.value) == (
        "the feeder with its flexible bowl gives a non-positive or non-finite natural "
        "frequency (omega^2 = [-1.0, 4.0] rad^2/s^2): bowl_youngs_modulus and the feeder's "
        "stiffnesses are too far apart")
    with pytest.raises(FeederConfigError, match=r"non-positive or non-finite"):
        solve_coupled(np.eye(2), np.diag([0.0, 4.0]))
    with pytest.raises(FeederConfigError) as error:
        solve_coupled(np.diag([1.0, -1.0]), np.eye(2))
    assert str(error.value).startswith("the coupled eigenproblem K psi = w^2 M psi failed: ")
    assert "\n" not in str(error.value)


def test_the_validity_limit_is_the_highest_kept_mode_over_four():
    """Catches the limit taken from the lowest kept mode, another margin than the measured 4
    (docs/bowl.md: the reduced rim leaves the full model's response by 1 % near a third of the
    highest kept mode), and a bowl without kept modes given a limit of 0 (every drive
    flagged) instead of none."""
    assert validity_limit(SimpleNamespace(frequencies_hz=[300.0, 120.0, 600.0])) == 150.0
    assert validity_limit(SimpleNamespace(frequencies_hz=[])) == math.inf


def test_a_mode_entrys_json_has_its_four_keys():
    """Catches a key misspelt or a value swapped in ``feeder-model bowl``'s JSON, and the
    family (not part of the JSON) leaking into it."""
    entry = ModeEntry(52.0, 0, 1, "bowl", "bending")
    assert entry.to_dict() == {"frequency_hz": 52.0, "harmonic": 0, "multiplicity": 1,
                               "kind": "bowl"}
    assert ModeEntry(1.0, 2, 2, "bowl").family == ""


# --- model_bowl: the parameters' bowl, the mode listing ------------------------------------------

def _bowl_params(**changes):
    import feeder_model
    from test_bowl_coupling import BOWL_GROUP
    return feeder_model.load("bfv").params.replace(**{**BOWL_GROUP, **changes})


def test_the_bowl_geometry_is_the_parameters_bowl_group():
    """Catches a bowl_* parameter mapped to the wrong field of the FE bowl (a radius for the
    hub's, the wall's thickness kept without a wall, the damping, mode count or track mass
    not passed on)."""
    from feeder_model.model_bowl import bowl_geometry
    g = bowl_geometry(_bowl_params(bowl_damping=0.03, bowl_mode_count=5, bowl_track_mass=1.5))
    assert g.to_dict() == {
        "hub_radius_m": 0.05, "radius_m": 0.2, "plate_thickness_m": 0.005,
        "wall_height_m": 0.1, "wall_thickness_m": 0.004, "youngs_modulus_pa": 7e10,
        "poisson_ratio": 0.33, "density_kg_m3": 2700.0, "damping_ratio": 0.03,
        "mode_count": 5, "track_mass_kg": 1.5}
    flat = bowl_geometry(_bowl_params(bowl_wall_height=0.0, bowl_wall_thickness=None))
    assert (flat.wall_height_m, flat.wall_thickness_m, flat.track_mass_kg) == (0.0, 0.0, 0.0)
    assert (flat.damping_ratio, flat.mode_count) == (0.02, 8)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, True, "500"])
def test_the_listings_limit_must_be_a_positive_frequency(value):
    """Catches a zero, negative, non-finite, boolean or text limit listing nothing (or
    everything) instead of one line naming it."""
    from feeder_model.model_bowl import _check_max_frequency
    with pytest.raises(FeederConfigError) as error:
        _check_max_frequency(value)
    assert str(error.value) == (f"max_frequency_hz={value!r}: must be a positive, finite "
                                "frequency (Hz)")
    assert _check_max_frequency(200) == 200.0 and type(_check_max_frequency(200)) is float


def test_the_listing_merges_the_coupled_modes_with_the_bowls_higher_harmonics(monkeypatch):
    """Catches the n >= 1 clamped modes left out of (or n = 0 clamped modes put into) the
    coupled listing, the listing unsorted, a mode at the limit dropped, and the bowl modes'
    family taken from the wrong clamped mode (the lumped bowl's bending ring is q1, its
    torsion ring q2: the family of the mode with most of its strain energy)."""
    from test_bowl_coupling import LumpedBowl
    from feeder_model import model_bowl
    from feeder_model.model import FeederModel
    params = _bowl_params()
    lumped = LumpedBowl()
    clamped = [ModeEntry(95.0, 2, 2, "bowl", "coupled"), ModeEntry(130.0, 0, 1, "bowl", "bending"),
               ModeEntry(150.0, 1, 2, "bowl", "coupled")]
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda p: lumped)
    monkeypatch.setattr(model_bowl, "clamped_entries",
                        lambda p, top: [m for m in clamped if m.frequency_hz <= top])
    model = FeederModel(params, bowl=lumped)
    coupled = [float(f) for f in model.natural_frequencies]
    listing = model_bowl.bowl_modes(model, clamped=False, reduced=True, max_frequency_hz=400.0)
    assert [m.frequency_hz for m in listing] == pytest.approx(sorted(coupled + [95.0, 150.0]))
    assert [m.kind for m in listing if m.harmonic == 0] == ["feeder"] * 3 + ["bowl"] * 2
    bowl = [m for m in listing if m.harmonic == 0 and m.kind == "bowl"]
    assert [m.family for m in bowl] == ["bending", "torsion"]
    assert all(m.family == "" for m in listing if m.kind == "feeder")
    at_limit = model_bowl.bowl_modes(model, clamped=False, reduced=True,
                                     max_frequency_hz=coupled[3])
    assert at_limit[-1].frequency_hz == pytest.approx(coupled[3]) and len(at_limit) == 5
    assert model_bowl.bowl_modes(model, clamped=True, reduced=True,
                                 max_frequency_hz=140.0) == clamped[:2]


# --- batch/flexible: each sampled feeder is its own coupled model ----------------------------------

def test_a_flexible_batch_is_each_feeders_model_field_by_field(monkeypatch):
    """Catches a sampled modal damping put on the wrong mode, a count sampled as a float
    (spring_count 3.0 must be the int 3), the force of another feeder, the floor forces, the
    support's response, the mode shapes or the feed rate of another feeder or left unset:
    each field against the single feeder's own coupled model (the lumped bowl of
    tests/test_bowl_coupling.py for the FE bowl)."""
    from test_bowl_coupling import LumpedBowl
    from feeder_model import model_bowl
    from feeder_model.batch import evaluate
    from feeder_model.model import FeederModel
    lumped = LumpedBowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda p: lumped)
    params = _bowl_params()
    samples = {"spring_stiffness": np.array([3.0e5, 4.0e5]),
               "modal_damping_2": np.array([0.01, 0.05]), "spring_count": np.array([3.0, 4.0])}
    forces = np.array([80.0, 120.0])
    result = evaluate(params, samples, 49.0, forces, mode_shapes=True, feed_rate=True)
    for i in range(2):
        damping = list(params.modal_damping)
        damping[1] = samples["modal_damping_2"][i]
        one = params.replace(spring_stiffness=samples["spring_stiffness"][i],
                             spring_count=int(samples["spring_count"][i]), modal_damping=damping)
        model = FeederModel(one, bowl=lumped)
        feeder = [j for j, kind in enumerate(model.basis.flexible.kinds) if kind == "feeder"]
        p = model.predict(49.0, forces[i])
        assert result.natural_frequencies[i] == pytest.approx(
            np.asarray(model.natural_frequencies)[feeder], rel=1e-12)
        for key, value in p.accelerations.items():
            assert result.accelerations[key][i] == pytest.approx(value, rel=1e-12), key
        for key, value in p.floor_forces.items():
            assert result.floor_forces[key][i] == pytest.approx(value, rel=1e-12), key
        assert result.response[:, i] == pytest.approx(p.response, rel=1e-12)
        assert result.mode_shapes[i] == pytest.approx(model.mode_shapes[:, feeder], rel=1e-12)
        rate = model.convey(49.0, forces[i]).feed_rate
        assert result.feed_rate[i] == pytest.approx(np.nan if rate is None else rate,
                                                    rel=1e-12, nan_ok=True)
    assert np.all(np.isfinite(result.feed_rate)) and result.feed_rate[0] != result.feed_rate[1]


# --- model_bowl: the fields of the mode figure, the plot's hand-over, the clamped listing (muc) ---

def _meridian_bowl():
    """The lumped bowl with a two-point meridian, its clamped modes and their shapes: the hub
    point (r = 0.05 m) moves with the hub, the ring point (r = 0.2 m) with the hub and the
    ring (U_z = z_hub + q1, U_theta = r (theta_hub + q2), U_r = 0.1 q1: a ring that breathes
    as it bends)."""
    from dataclasses import dataclass
    from test_bowl_coupling import LumpedBowl
    from feeder_model.bowl.results import BowlMode
    meridian = np.zeros((3, 2, 4))
    meridian[2, :, 0] = 1.0                       # z_hub: U_z everywhere
    meridian[1, :, 1] = (0.05, 0.2)               # theta_hub: U_theta = r
    meridian[2, 1, 2], meridian[0, 1, 2] = 1.0, 0.1   # q1 at the ring
    meridian[1, 1, 3] = 0.2                       # q2 at the ring
    shapes = np.zeros((3, 2, 3))
    shapes[:, :, 0] = [[0.0, 0.5], [0.0, -2.0], [0.0, 1.0]]   # n = 2 at 95 Hz: peak |-2|
    shapes[:, :, 1] = [[0.0, 0.3], [0.0, 0.0], [0.0, 0.6]]    # n = 0 at 130 Hz: peak 0.6
    # shapes[:, :, 2] stays zero: a field of zeros is returned as it is, not 0 / 0

    @dataclass(frozen=True, eq=False)
    class MeridianBowl(LumpedBowl):
        clamped_modes: tuple = (BowlMode(95.0, 2, 2, "coupled"), BowlMode(130.0, 0, 1, "bending"),
                                BowlMode(150.0, 1, 2, "coupled"))
        clamped_shapes: np.ndarray = None
        meridian_points_m: np.ndarray = None

        def meridian_displacement(self):
            return meridian

    return MeridianBowl(clamped_shapes=shapes,
                        meridian_points_m=np.array([[0.05, 0.0], [0.2, 0.1]])), meridian, shapes


def test_the_mode_fields_are_the_coupled_shapes_on_the_meridian_and_the_clamped_ones(monkeypatch):
    """Catches the mode figure's fields wrong: a coupled n = 0 mode's meridian field not
    meridian x T psi (T of eq. 4: the hub at zp, twisted theta_b + a (zb - zp)), the mode
    picked by anything but the nearest coupled frequency, a clamped shape matched by harmonic
    or frequency alone or beyond 1e-6 of it, the scale not the largest |component| (a field of
    zeros kept as zeros), and an n >= 1 mode or a clamped listing given a coupled field."""
    from feeder_model import model_bowl
    from feeder_model.model import FeederModel
    bowl, meridian, shapes = _meridian_bowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda p: bowl)
    model = FeederModel(_bowl_params(), bowl=bowl)
    a = model.basis.constraint
    freqs = np.asarray(model.basis.natural_frequencies_hz)
    psi = model.basis.flexible.shapes
    modes = [ModeEntry(freqs[3] * (1 + 1e-3), 0, 1, "bowl", "bending"),
             ModeEntry(freqs[1], 0, 1, "feeder"),
             ModeEntry(95.0 * (1 + 5e-7), 2, 2, "bowl", "coupled"),
             ModeEntry(95.0 * (1 + 2e-6), 2, 2, "bowl", "coupled"),
             ModeEntry(130.0, 1, 2, "bowl", "coupled"),
             ModeEntry(150.0, 1, 2, "bowl", "coupled")]
    out = model_bowl.mode_fields(model, modes, clamped=False)
    assert [m for m, _ in out] == [modes[0], modes[1], modes[2], modes[5]]
    for (mode, field), j in zip(out[:2], (3, 1)):
        zb, theta_b, zp, q1, q2 = psi[:, j]
        hub = np.array([zp, theta_b + a * (zb - zp), q1, q2])
        expected = np.einsum("cpk,k->cp", meridian, hub)
        assert field == pytest.approx(expected / np.abs(expected).max(), rel=1e-12, abs=1e-15)
    assert out[2][1] == pytest.approx(shapes[:, :, 0] / 2.0, rel=1e-15)
    assert np.array_equal(out[3][1], np.zeros((3, 2)))
    clamped = model_bowl.mode_fields(model, [ModeEntry(130.0, 0, 1, "bowl", "bending")],
                                     clamped=True)
    assert len(clamped) == 1 and clamped[0][1] == pytest.approx(shapes[:, :, 1] / 0.6, rel=1e-15)


def test_the_mode_figure_draws_the_bowl_modes_only_with_their_titles(monkeypatch, tmp_path):
    """Catches the figure given the feeder modes (which carry the bowl rigidly), the shapes
    stacked along the wrong axis, the harmonics or titles out of step with the panels (a
    clamped figure titled as coupled, the n = 0 family not in its title), and a listing
    without a bowl mode drawn empty instead of one line naming the count."""
    from feeder_model import model_bowl
    from feeder_model.bowl import plots
    from feeder_model.core.errors import FeederConfigError
    from feeder_model.model import FeederModel
    bowl, _, shapes = _meridian_bowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda p: bowl)
    drawn = []
    monkeypatch.setattr(plots, "plot_mode_shapes", lambda *args: drawn.append(args))
    model = FeederModel(_bowl_params(), bowl=bowl)
    modes = [ModeEntry(95.0, 2, 2, "bowl", "coupled"), ModeEntry(130.0, 0, 1, "bowl", "bending"),
             ModeEntry(float(model.natural_frequencies[0]), 0, 1, "feeder")]
    path = str(tmp_path / "modes.png")
    model_bowl.plot_modes(model, modes, path, clamped=True)
    (points, stacked, harmonics, titles, where), = drawn
    assert np.array_equal(points, bowl.meridian_points_m) and where == path
    assert stacked.shape == (3, 2, 2)
    assert stacked[:, :, 0] == pytest.approx(shapes[:, :, 0] / 2.0)
    assert stacked[:, :, 1] == pytest.approx(shapes[:, :, 1] / 0.6)
    assert harmonics == [2, 0]
    assert titles == ["clamped bowl (fixed-interface)\n95.0 Hz, n = 2 (x2)",
                      "clamped bowl (fixed-interface)\n130.0 Hz, n = 0 (bending)"]
    with pytest.raises(FeederConfigError) as error:
        model_bowl.plot_modes(model, modes[2:] * 2, path, clamped=False)
    assert str(error.value) == ("--plot: no bowl mode up to the frequency asked for to draw "
                                "(2 listed)")


def test_the_clamped_listing_is_the_bowls_modes_as_entries_up_to_the_limit(monkeypatch):
    """Catches the clamped entries' fields swapped or of numpy types (the JSON), their kind
    not "bowl", the family lost, and a mode above the limit listed or one at it dropped."""
    import feeder_model.bowl as bowl_package
    from feeder_model import model_bowl
    from feeder_model.bowl.results import BowlMode
    listed = [BowlMode(np.float64(95.0), np.int64(2), np.int64(2), "coupled"),
              BowlMode(130.0, 0, 1, "bending"), BowlMode(130.5, 0, 1, "torsion")]
    asked = []
    monkeypatch.setattr(bowl_package, "clamped_modes",
                        lambda geometry, top: asked.append((geometry, top)) or listed)
    params = _bowl_params()
    entries = model_bowl.clamped_entries(params, 130.0)
    assert entries == [ModeEntry(95.0, 2, 2, "bowl", "coupled"),
                       ModeEntry(130.0, 0, 1, "bowl", "bending")]
    assert all(type(v) in (float, int, str) for e in entries for v in vars(e).values())
    assert [type(v) for v in vars(entries[0]).values()] == [float, int, int, str, str]
    assert asked == [(model_bowl.bowl_geometry(params), 130.0)]


# --- core/coupling: the rim's mode-acceleration recovery (m5c, fifth session) --------------------

def _recovering_bowl(frequencies_hz=(900.0,)):
    """The lumped bowl of tests/test_bowl_coupling.py with recovery data (one recovery mode at
    900 Hz by default): ``recovery(point)`` records the point it is asked for."""
    from dataclasses import dataclass, field
    from test_bowl_coupling import LumpedBowl

    @dataclass(frozen=True, eq=False)
    class RecoveringBowl(LumpedBowl):
        recovery_frequencies_hz: tuple = frequencies_hz
        asked: list = field(default_factory=list)

        def recovery(self, point):
            self.asked.append(point)
            static = np.array([[1e-6, 2e-6], [3e-6, -4e-6], [5e-6, 6e-6]])
            modal = np.array([[[7.0], [8.0]], [[-9.0], [1.0]], [[2.0], [3.0]]])
            return static, modal

    return RecoveringBowl(damping_ratio=0.03)


def test_the_hub_load_is_m_inverse_of_the_unbalanced_force_on_the_hub():
    """Catches the hub's load of the mode-acceleration method wrong: ``load_direct`` not the
    hub's rows of M^-1 Q (the rows of another coordinate, the sum over the hub's rows instead
    of the modes), ``load_gain`` not -omega_j^2 g_j (a sign, omega_j or omega_j^3), or the hub
    rows taken from the wrong coordinates. Reference: the feeder with the lumped bowl written
    in absolute coordinates (tests/test_bowl_coupling.py's ``_absolute_model``, its own energies),
    solved directly: r = (K - w^2 M + i w C)^-1 Q with the modal damping C = M Phi diag(2 zeta_j
    omega_j) Phi^T M, and the hub's (zp, theta_p) rows of a = M^-1 (Q - K r); at w = 0 the load
    vanishes (K r = Q)."""
    from test_bowl_coupling import _absolute_model, _params
    from feeder_model.model import FeederModel
    bowl = _recovering_bowl()
    params = _params()
    model = FeederModel(params, bowl=bowl)
    rec = model.basis.flexible.rim_recovery
    m, k, q, b = _absolute_model(params, bowl)
    assert rec.load_direct == pytest.approx((b @ np.linalg.solve(m, q))[2:4], rel=1e-9)
    eigenvalues, phi = scipy.linalg.eigh(k, m)
    omega_n = np.sqrt(eigenvalues)
    zeta = np.asarray(model.basis.damping)
    c = m @ phi @ np.diag(2.0 * zeta * omega_n) @ phi.T @ m
    for w in (0.0, 2 * math.pi * 49.0, 2 * math.pi * 130.0):
        r = np.linalg.solve(k - w ** 2 * m + 1j * w * c, q)
        expected = (b @ np.linalg.solve(m, q - k @ r))[2:4]
        wn = np.asarray(model.basis.omega_n)
        inverse = 1.0 / (wn ** 2 - w ** 2 + 2j * zeta * wn * w)
        load = rec.load_gain @ inverse + rec.load_direct
        assert load == pytest.approx(expected, rel=1e-7, abs=1e-12 * np.abs(rec.load_direct).max())


def test_the_recovery_takes_the_rims_data_frequencies_and_damping():
    """Catches the recovery read at another point than the rim, its frequencies left in Hz
    (not 2 pi f rad/s), the bowl's damping ratio not passed on, and a bowl without recovery data
    (no ``recovery`` method, or ``recovery_frequencies_hz`` None: the full model) given a
    recovery anyway."""
    from test_bowl_coupling import LumpedBowl, _params
    from feeder_model.core.coupling import rim_recovery
    bowl = _recovering_bowl((900.0, 1500.0))
    gain = np.arange(12.0).reshape(4, 3)
    rec = rim_recovery(bowl, gain, (2, 3), np.array([1.0, 2.0, 3.0]))
    assert bowl.asked == ["rim"]
    assert rec.omega == pytest.approx([2 * math.pi * 900.0, 2 * math.pi * 1500.0], rel=1e-15)
    assert rec.damping == 0.03 and type(rec.damping) is float
    assert rec.load_direct == pytest.approx([6.0 + 7.0 + 8.0, 9.0 + 10.0 + 11.0])
    assert rec.load_gain == pytest.approx(np.array([[-6.0, -28.0, -72.0], [-9.0, -40.0, -99.0]]))
    assert rec.static[1, 1] == -4e-6 and rec.modal.shape == (3, 2, 1)
    assert not rec.load_gain.flags.writeable and not rec.omega.flags.writeable
    assert rim_recovery(LumpedBowl(), gain, (2, 3), np.ones(3)) is None
    none = _recovering_bowl(None)
    assert rim_recovery(none, gain, (2, 3), np.ones(3)) is None and none.asked == []


def test_the_recovery_shares_are_the_residual_flexibility_plus_each_modes_dynamics():
    """Catches S(omega) = static + sum_e modal_e / (omega_e^2 - omega^2 + 2 i zeta omega_e
    omega) mis-built (a sign of omega^2, the damping term's factor 2 or its i, the static part
    left out or added per mode) and the correction's contraction over the wrong index (the
    load's axial and angular rows): one recovery mode at omega_e = 100 rad/s, zeta = 0.1, drives
    of 0 and 50 rad/s, worked out by hand."""
    from feeder_model.core.coupling import RimRecovery
    static = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    modal = np.array([[[1e4], [2e4]], [[0.0], [-1e4]], [[3e4], [0.0]]])
    rec = RimRecovery(load_gain=np.zeros((2, 1)), load_direct=np.zeros(2), static=static,
                      modal=modal, omega=np.array([100.0]), damping=0.1)
    # w = 0: 1 / 100^2; w = 50: 1 / (10000 - 2500 + 2i 0.1 100 50) = 1 / (7500 + 1000i)
    d = np.array([1.0 / 1e4, 1.0 / (7500.0 + 1000.0j)])
    s = rec.shares([0.0, 50.0])
    assert s.shape == (3, 2, 2)
    assert s[:, :, 0] == pytest.approx(static + modal[:, :, 0] * d[0], rel=1e-14)
    assert s[:, :, 1] == pytest.approx(static + modal[:, :, 0] * d[1], rel=1e-14)
    load = np.array([[1.0, 2.0], [-1.0, 0.5j]])
    expected = np.stack([s[:, :, n] @ load[:, n] for n in range(2)], axis=1)
    assert rec.correction(load, [0.0, 50.0]) == pytest.approx(expected, rel=1e-14)
    # by hand: vertical at w = 0 is (1 + 1) * 1 + (2 + 2) * -1 = -2
    assert rec.correction(load, [0.0, 50.0])[0, 0] == pytest.approx(-2.0, rel=1e-14)


# --- model_bowl: the parameters' bowl cached once, the full bowl's listing (m5c) -------------------

def test_the_parameters_bowl_is_built_once_per_geometry_reduced_or_full(monkeypatch):
    """Catches model_bowl's in-process caches keyed on anything but the bowl's geometry (two
    feeders that differ in a spring only must share one reduction: the module's docstring),
    the reduced and the full bowl mixed up (one built for the other, or served from the
    other's cache), and the geometry handed to the FE bowl not the parameters' own."""
    import feeder_model.bowl as bowl_package
    from feeder_model import model_bowl
    calls = []
    monkeypatch.setattr(bowl_package, "reduced_bowl",
                        lambda g: calls.append(("reduced", g)) or ("reduced bowl", g))
    monkeypatch.setattr(bowl_package, "full_bowl",
                        lambda g: calls.append(("full", g)) or ("full bowl", g))
    model_bowl._reduced.cache_clear()
    model_bowl._full.cache_clear()
    try:
        params = _bowl_params()
        stiffer = params.replace(spring_stiffness=2.0 * params.spring_stiffness)
        other = _bowl_params(bowl_plate_thickness=0.006)
        g, g_other = model_bowl.bowl_geometry(params), model_bowl.bowl_geometry(other)
        assert model_bowl.reduced_bowl_of(params) == ("reduced bowl", g)
        assert model_bowl.reduced_bowl_of(stiffer) == ("reduced bowl", g)
        assert model_bowl.full_bowl_of(stiffer) == ("full bowl", g)
        assert model_bowl.full_bowl_of(params) == ("full bowl", g)
        assert model_bowl.reduced_bowl_of(other) == ("reduced bowl", g_other)
        assert calls == [("reduced", g), ("full", g), ("reduced", g_other)]
    finally:
        model_bowl._reduced.cache_clear()
        model_bowl._full.cache_clear()


def test_the_unreduced_listing_is_the_full_bowls_coupled_feeder(monkeypatch):
    """Catches ``bowl_modes(reduced=False)`` listing the reduced model's modes (the model's
    own basis) instead of the feeder coupled to the full FE bowl, or the full bowl of other
    parameters: a full bowl stood in for by a lumped bowl of other frequencies (bending 140 Hz,
    torsion 260 Hz), the listing's n = 0 frequencies against the feeder with that bowl in
    absolute coordinates solved directly (tests/test_bowl_coupling.py's ``_absolute_model``)."""
    from test_bowl_coupling import LumpedBowl, _absolute_model, _params
    from feeder_model import model_bowl
    from feeder_model.model import FeederModel
    params = _params()
    full = LumpedBowl(f_bending_hz=140.0, f_torsion_hz=260.0)
    asked = []
    monkeypatch.setattr(model_bowl, "full_bowl_of", lambda p: asked.append(p) or full)
    monkeypatch.setattr(model_bowl, "clamped_entries", lambda p, top: [])
    model = FeederModel(params, bowl=LumpedBowl())
    m, k, _, _ = _absolute_model(params, full)
    exact = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)) / (2 * math.pi)
    listing = model_bowl.bowl_modes(model, clamped=False, reduced=False, max_frequency_hz=1e4)
    assert [e.frequency_hz for e in listing] == pytest.approx(exact, rel=1e-9)
    assert asked == [params]
    reduced = model_bowl.bowl_modes(model, clamped=False, reduced=True, max_frequency_hz=1e4)
    assert [e.frequency_hz for e in reduced] == pytest.approx(list(model.natural_frequencies))


def test_a_flexible_batch_leaves_out_the_shapes_and_feed_rate_unless_asked(monkeypatch):
    """Catches evaluate_flexible's documented defaults changed (m5c: the feeder modes' shapes
    and the feed rate are computed only if asked, the defaults False): a shape table or a
    conveying run per feeder that ``natural_frequencies`` of a flexible batch never reads
    (the conveying solver is the cost of a feed-rate batch); the fields are None."""
    from test_bowl_coupling import LumpedBowl
    from feeder_model import model_bowl
    from feeder_model.batch.arrays import parameter_arrays
    from feeder_model.batch.flexible import evaluate_flexible
    from feeder_model.model import FeederModel
    lumped = LumpedBowl()
    monkeypatch.setattr(model_bowl, "reduced_bowl_of", lambda p: lumped)
    conveyed = []
    monkeypatch.setattr(FeederModel, "convey", lambda *args: conveyed.append(args))
    arrays = parameter_arrays(_bowl_params(), {"spring_stiffness": np.array([3.0e5, 4.0e5])})
    fields = evaluate_flexible(arrays, np.array([80.0, 90.0]), 49.0)
    assert fields["mode_shapes"] is None and fields["feed_rate"] is None and conveyed == []
    assert fields["natural_frequencies"].shape == (2, 3)
