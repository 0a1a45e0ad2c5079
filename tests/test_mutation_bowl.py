"""The FE bowl against invariants no code of feeder_model.bowl computes (issue 25, mutation).

The references: the unconstrained finite-element problem of harmonic n = 0 (its free-free
spectrum, solved here densely with scipy), the rigid-body fields of a free solid (zero strain
energy), the symmetry and definiteness every mass and stiffness matrix has, and Rayleigh's
principle (a reduced basis never lowers a frequency).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg

from feeder_model.bowl import BowlGeometry, MeshSettings
from feeder_model.core.errors import FeederConfigError

STEEL = dict(youngs_modulus_pa=210e9, poisson_ratio=0.3, density_kg_m3=7850.0)
LEAN = MeshSettings(layers=1, length_ratio=4.0)


def small(**changes) -> BowlGeometry:
    """A small thick bowl (a cheap build: a few hundred DOFs on the lean mesh)."""
    values = dict(hub_radius_m=0.04, radius_m=0.12, plate_thickness_m=0.008, wall_height_m=0.05,
                  wall_thickness_m=0.005, track_mass_kg=0.5, mode_count=4, **STEEL)
    values.update(changes)
    return BowlGeometry(**values)


def free_free_hz(geometry: BowlGeometry, count: int, *, rigid_hub: bool = True) -> np.ndarray:
    """The unsupported bowl's n = 0 frequencies (Hz), the two rigid-body zeros included, from
    the FE matrices (dense eigh). ``rigid_hub``: the hub face moves as one rigid body (every
    hub node's U_r = 0, U_z = z, U_theta = r theta), the physics the reduction keeps; else the
    free solid, every DOF free."""
    from feeder_model.bowl.modes import bowl_section
    section = bowl_section(geometry, LEAN)
    system = section.system(0)
    k, m = system.stiffness.toarray(), system.mass.toarray()
    if rigid_hub:
        basis = section.basis
        hub = section.hub_dofs
        others = np.setdiff1d(np.arange(basis.N), hub)
        ur, ut, uz = (np.asarray(d) for d in basis.split_indices())
        c = np.zeros((basis.N, 2 + len(others)))
        c[np.intersect1d(hub, uz), 0] = 1.0
        c[np.intersect1d(hub, ut), 1] = basis.doflocs[0, np.intersect1d(hub, ut)]
        c[others, 2 + np.arange(len(others))] = 1.0
        k, m = c.T @ k @ c, c.T @ m @ c
    values = linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(np.abs(values)) / (2 * math.pi)


def reduced_free_free_hz(bowl) -> np.ndarray:
    """The free-free frequencies (Hz) of a reduced bowl's (M, K), hub free."""
    values = linalg.eigh(bowl.stiffness, bowl.mass, eigvals_only=True)
    return np.sqrt(np.abs(values)) / (2 * math.pi)


@pytest.fixture
def builds(tmp_path):
    """The full and the 4-mode reduced model of ``small()`` on the lean mesh, own cache."""
    from feeder_model.bowl import full_bowl, reduced_bowl
    geometry = small()
    return (full_bowl(geometry, cache_dir=tmp_path, settings=LEAN),
            reduced_bowl(geometry, cache_dir=tmp_path, settings=LEAN))


def test_the_rigid_body_fields_strain_nothing():
    """Catches a strain term that does not vanish for a rigid motion (e_tt = u_r / r with a
    wrong sign or weight, the shear e_rt = du_t/dr - u_t/r with the 1/r term lost or doubled,
    a stiffness that mixes U_theta into the bending family): the free bowl's stiffness times
    the axial translation (U_z = 1) and the rotation about the axis (U_theta = r) is zero, and
    the first two free-free frequencies are zero."""
    from feeder_model.bowl.modes import bowl_section
    section = bowl_section(small(), LEAN)
    k = section.system(0).stiffness.toarray()
    ur, ut, uz = (np.asarray(d) for d in section.basis.split_indices())
    rigid = np.zeros((k.shape[0], 2))
    rigid[uz, 0] = 1.0
    rigid[ut, 1] = section.basis.doflocs[0, ut]
    scale = np.abs(k).max() * np.abs(rigid).max(axis=0)
    assert np.abs(k @ rigid).max(axis=0) / scale == pytest.approx([0.0, 0.0], abs=1e-9)
    freqs = free_free_hz(small(), 4, rigid_hub=False)
    assert freqs[:2] == pytest.approx([0.0, 0.0], abs=1e-3 * freqs[2])
    assert freqs[2] > 100.0


def test_the_full_model_has_the_free_bowls_spectrum(builds):
    """Catches a wrong coupling block T' M Phi (a transposed or lost term, the rigid field of
    the wrong DOFs), modal stiffnesses not omega^2 (2 pi f without the square, f for omega),
    modes not mass-normalized, or a clamped mode dropped: with every clamped n = 0 mode kept
    (a complete basis), the unreduced model's free-free frequencies are the unconstrained FE
    solid's with its hub face moving rigidly, to round-off, two rigid-body zeros first."""
    full, _ = builds
    exact = free_free_hz(small(), 8)
    got = reduced_free_free_hz(full)[:8]
    assert got[:2] == pytest.approx([0.0, 0.0], abs=1e-4 * exact[2])
    assert got[2:] == pytest.approx(exact[2:], rel=1e-7)


def test_the_reduced_model_bounds_the_free_bowl_from_above(builds):
    """Catches a reduction that is not a Rayleigh-Ritz projection of the FE solid (a coupling
    block scaled, the rigid fields wrong, the kept modes not the lowest): with 4 clamped modes
    kept, each free-free frequency is at or above the exact one (Rayleigh) and the first
    elastic one within 1 %."""
    _, reduced = builds
    exact = free_free_hz(small(), 6)
    got = reduced_free_free_hz(reduced)
    assert len(got) == 6
    assert np.all(got[2:] >= exact[2:] * (1 - 1e-9))
    assert got[2] == pytest.approx(exact[2], rel=0.01)


def test_the_reduced_matrices_are_symmetric_and_definite(builds):
    """Catches an unsymmetric mass (the symmetrization dropped after a coupling block written
    on one side only), a negative modal stiffness or a stiffness on the interface (rigid motion
    must cost nothing): M symmetric positive definite; K symmetric, zero on the hub's rows and
    columns, (2 pi f_j)^2 on the diagonal."""
    for bowl in builds:
        assert np.array_equal(bowl.mass, bowl.mass.T)
        assert np.all(linalg.eigvalsh(bowl.mass) > 0.0)
        assert np.array_equal(bowl.stiffness, bowl.stiffness.T)
        assert not bowl.stiffness[:2].any() and not bowl.stiffness[:, :2].any()
        assert np.diag(bowl.stiffness)[2:] == pytest.approx(
            (2 * math.pi * bowl.frequencies_hz) ** 2, rel=1e-12)
        assert np.all(np.diff(bowl.frequencies_hz) >= 0.0)


# --- the geometry's checks: every refusal's line, every range's closed ends --------------------

def _refusal(**changes) -> str:
    from feeder_model.core.errors import FeederConfigError
    with pytest.raises(FeederConfigError) as error:
        small(**changes)
    return str(error.value)


@pytest.mark.parametrize("changes, line", [
    (dict(radius_m=10.5), "bowl_radius=10.5: must be > 0 and <= 10.0 m"),
    (dict(hub_radius_m=0.0), "bowl_hub_radius=0.0: must be > 0 and <= 10.0 m"),
    (dict(plate_thickness_m=0.0), "bowl_plate_thickness=0.0: must be > 0 and <= 10.0 m"),
    (dict(wall_height_m=-0.01), "bowl_wall_height=-0.01: must be >= 0 and <= 10.0 m"),
    (dict(wall_thickness_m=10.5), "bowl_wall_thickness=10.5: must be >= 0 and <= 10.0 m"),
    (dict(youngs_modulus_pa=9.9e5), "bowl_youngs_modulus=990000.0: must be in [1e6, 1e15] Pa"),
    (dict(poisson_ratio=-0.1), "bowl_poisson_ratio=-0.1: must be in [0, 0.5)"),
    (dict(density_kg_m3=99.0), "bowl_density=99.0: must be in [100, 30000] kg/m^3"),
    (dict(density_kg_m3=30001.0), "bowl_density=30001.0: must be in [100, 30000] kg/m^3"),
    (dict(damping_ratio=1.0), "bowl_damping=1.0: must be in (0, 1)"),
    (dict(mode_count=201), "bowl_mode_count=201: must be in [1, 200]"),
    (dict(mode_count=2.0), "bowl_mode_count=2.0: must be an integer"),
    (dict(mode_count=True), "bowl_mode_count=True: must be an integer"),
    (dict(track_mass_kg=1000.5), "bowl_track_mass=1000.5: must be in [0, 1000] kg"),
    (dict(track_mass_kg=True), "bowl_track_mass=True: must be a finite number"),
    (dict(radius_m="0.12"), "bowl_radius='0.12': must be a finite number"),
    (dict(youngs_modulus_pa=math.inf), "bowl_youngs_modulus=inf: must be a finite number"),
    (dict(hub_radius_m=0.12), "bowl_hub_radius=0.12: must be smaller than bowl_radius=0.12 m"),
    (dict(hub_radius_m=0.1, plate_thickness_m=0.02),
     "bowl_plate_thickness=0.02: must be smaller than the plate's width bowl_radius - "
     "bowl_hub_radius (0.02 m)"),
    (dict(hub_radius_m=0.0625, radius_m=0.125, plate_thickness_m=0.0625, wall_height_m=0.0,
          wall_thickness_m=0.0, track_mass_kg=0.0),
     "bowl_plate_thickness=0.0625: must be smaller than the plate's width bowl_radius - "
     "bowl_hub_radius (0.0625 m)"),
    (dict(wall_height_m=0.0, wall_thickness_m=0.005, track_mass_kg=0.0),
     "bowl_wall_thickness=0.005: given with bowl_wall_height=0 (no wall): set it to 0 or give "
     "a wall height"),
    (dict(wall_height_m=0.0, wall_thickness_m=0.0),
     "bowl_track_mass=0.5: needs a wall (bowl_wall_height > 0) to carry the track"),
    (dict(wall_thickness_m=0.0),
     "bowl_wall_thickness=0.0: required (> 0) when bowl_wall_height=0.05 m > 0"),
    (dict(wall_thickness_m=0.12),
     "bowl_wall_thickness=0.12: thicker than the bowl radius bowl_radius=0.12 m"),
    (dict(wall_thickness_m=0.146),
     "bowl_wall_thickness=0.146: thicker than the bowl radius bowl_radius=0.12 m"),
    (dict(hub_radius_m=0.0625, radius_m=0.125, wall_thickness_m=0.03125,
          plate_thickness_m=0.046875),
     "bowl_wall_thickness=0.03125: leaves no plate between the hub and the wall's inner face "
     "(bowl_radius - bowl_wall_thickness/2 - bowl_hub_radius must exceed "
     "bowl_plate_thickness=0.046875 m)"),
    (dict(wall_height_m=0.008),
     "bowl_wall_height=0.008: must exceed bowl_plate_thickness=0.008 m (or be 0: no wall)"),
])
def test_each_impossible_bowl_is_refused_in_its_own_line(changes, line):
    """Catches a check with the wrong bound or an open end where the range is closed, a
    message that names the wrong key (the ``bowl_*`` spelling: ``_pa``, ``_kg``, ``_m``
    stripped, density and damping renamed) or loses its reason or value, a bool taken as a
    number, and the first failing check not the one reported."""
    assert _refusal(**changes) == line


@pytest.mark.parametrize("changes", [
    dict(radius_m=10.0, wall_height_m=10.0), dict(youngs_modulus_pa=1e6),
    dict(youngs_modulus_pa=1e15), dict(poisson_ratio=0.0), dict(density_kg_m3=100.0),
    dict(density_kg_m3=30000.0), dict(damping_ratio=0.999), dict(mode_count=1),
    dict(mode_count=200), dict(track_mass_kg=0.0), dict(track_mass_kg=1000.0),
    dict(wall_height_m=0.0, wall_thickness_m=0.0, track_mass_kg=0.0),
])
def test_the_ranges_ends_are_accepted(changes):
    """Catches a closed range end made open (``<=`` as ``<``): each end of the documented
    ranges builds a valid geometry (the 10 m radius and wall, E = 1e6 and 1e15 Pa, nu = 0,
    rho = 100 and 30000, mode counts 1 and 200, a track of 0 and 1000 kg, no wall at all)."""
    g = small(**changes)
    assert all(getattr(g, k) == v for k, v in changes.items())


def test_the_derived_dimensions_follow_the_section():
    """Catches the plate's outer radius taken at the wall's mid-surface or outer face (the
    plate ends at the wall's inner face, radius - t/2; without a wall at the radius), and the
    rim not at the wall's top."""
    g = small()
    assert g.has_wall and g.plate_outer_radius_m == pytest.approx(0.12 - 0.0025, abs=1e-15)
    assert g.rim_height_m == 0.05
    flat = small(wall_height_m=0.0, wall_thickness_m=0.0, track_mass_kg=0.0)
    assert not flat.has_wall and flat.plate_outer_radius_m == 0.12 and flat.rim_height_m == 0.0
    assert set(g.to_dict()) == {"hub_radius_m", "radius_m", "plate_thickness_m",
                                "wall_height_m", "wall_thickness_m", "youngs_modulus_pa",
                                "poisson_ratio", "density_kg_m3", "damping_ratio",
                                "mode_count", "track_mass_kg"}
    assert g.to_dict()["track_mass_kg"] == 0.5


# --- the mesh: its grading, the track's mass, the clamped face -----------------------------------

def feeder_bowl(**changes) -> BowlGeometry:
    """A steel bowl of a feeder's size (0.22 m radius, 6 mm plate, 3 mm wall 0.12 m high)."""
    values = dict(hub_radius_m=0.05, radius_m=0.22, plate_thickness_m=0.006,
                  wall_height_m=0.12, wall_thickness_m=0.003, track_mass_kg=2.0, **STEEL)
    values.update(changes)
    return BowlGeometry(**values)


def _lines(meshed):
    r, z = meshed.mesh.p
    return np.unique(np.round(r, 12)), np.unique(np.round(z, 12))


def test_the_plate_is_graded_to_the_hub_and_the_corner():
    """Catches the grading lost or reversed (the first element at the hub, the last at the
    corner not corner_ratio x the thinner thickness = 0.5 x 3 mm), a growth ratio other than
    1.5, a middle element longer than length_ratio x h = 18 mm or one more than needed, or lines that do not end on the
    hub and the wall's inner face: on the feeder bowl with the default mesh."""
    from feeder_model.bowl.mesh import DEFAULT_MESH, bowl_mesh
    g = feeder_bowl()
    r, z = _lines(bowl_mesh(g, DEFAULT_MESH))
    inner = g.radius_m - 0.5 * g.wall_thickness_m
    plate = r[r <= inner + 1e-12]
    steps = np.diff(plate)
    assert plate[0] == pytest.approx(0.05, abs=1e-12) and plate[-1] == pytest.approx(inner,
                                                                                      abs=1e-12)
    assert steps[0] == pytest.approx(0.0015, rel=1e-9) and steps[-1] == pytest.approx(0.0015,
                                                                                      rel=1e-9)
    assert steps[1] / steps[0] == pytest.approx(1.5) and steps[-2] / steps[-1] == pytest.approx(1.5)
    assert steps.max() <= 0.018 * (1 + 1e-9)
    assert len(steps) == 7 + 4 + 7    # two ramps 1.5 mm .. 17.1 mm, 72.0 mm in four steps between
    wall = r[r > inner + 1e-12]
    assert wall == pytest.approx([0.22, 0.2215], abs=1e-12)        # 2 layers through t
    plate_z = z[z <= 0.003 + 1e-12]
    assert plate_z == pytest.approx([-0.003, 0.0, 0.003], abs=1e-12)
    wall_z = np.diff(z[z >= 0.003 - 1e-12])
    assert wall_z[0] == pytest.approx(0.0015, rel=1e-9)            # graded at the corner only
    assert z[-1] == pytest.approx(0.12, abs=1e-12) and wall_z[-1] > 0.0015 * 1.5


def test_the_element_cap_and_a_flat_plate():
    """Catches the cap on the elements along the plate ignored (a thin, wide bowl must stay
    small), and a plate without a wall graded at its free edge: with at most 6 along, the
    plate's lines fall back to 6 equal elements; a flat plate is graded at the hub only."""
    from feeder_model.bowl.mesh import MeshSettings, bowl_mesh
    g = feeder_bowl()
    r, _ = _lines(bowl_mesh(g, MeshSettings(max_elements_along=6)))
    plate = r[r <= 0.2185 + 1e-12]
    assert np.diff(plate) == pytest.approx(np.full(6, (0.2185 - 0.05) / 6), rel=1e-9)
    flat = feeder_bowl(wall_height_m=0.0, wall_thickness_m=0.0, track_mass_kg=0.0)
    r, z = _lines(bowl_mesh(flat, MeshSettings()))
    steps = np.diff(r)
    assert r[0] == pytest.approx(0.05) and r[-1] == pytest.approx(0.22)
    assert steps[0] == pytest.approx(0.5 * 0.006, rel=1e-9)        # the thinner is the plate
    assert steps[-1] > 1.5 * steps[0]
    assert z == pytest.approx([-0.003, 0.0, 0.003], abs=1e-12)


def test_the_track_is_smeared_over_the_wall_and_the_hub_face_is_clamped():
    """Catches the track's mass put on the plate, spread over a wrong volume (the wall from
    the plate's mid-surface instead of its bottom), or added to every element; and the
    clamped facets not exactly the hub face (r = hub radius, through the plate's thickness):
    the density per element is rho on the plate and rho + m_track / (2 pi R t (H + h/2)) in
    the wall; the hub facets' lengths add up to the plate's thickness."""
    from feeder_model.bowl.mesh import MeshSettings, bowl_mesh, wall_volume_m3
    g = feeder_bowl()
    meshed = bowl_mesh(g, MeshSettings())
    volume = 2 * math.pi * 0.22 * 0.003 * (0.12 + 0.003)
    assert wall_volume_m3(g) == pytest.approx(volume, rel=1e-12)
    assert wall_volume_m3(feeder_bowl(wall_height_m=0.0, wall_thickness_m=0.0,
                                      track_mass_kg=0.0)) == 0.0
    centres = meshed.mesh.p[:, meshed.mesh.t].mean(axis=1)
    in_wall = centres[0] > 0.2185
    assert set(meshed.density_kg_m3[~in_wall]) == {7850.0}
    assert meshed.density_kg_m3[in_wall] == pytest.approx(7850.0 + 2.0 / volume, rel=1e-12)
    ends = meshed.mesh.p[:, meshed.mesh.facets[:, meshed.hub_facets]]
    assert np.all(np.abs(ends[0] - 0.05) < 1e-12)
    assert np.sum(np.abs(ends[1, 1] - ends[1, 0])) == pytest.approx(0.006, rel=1e-12)
    # no element of the bowl's inside above the plate is left in the mesh
    assert not np.any((centres[1] > 0.003) & ~in_wall)


# --- the harmonics' matrices: rigid motions of the 3-D solid in harmonic n = 1 --------------------

def _harmonic_fields(n: int, geometry: BowlGeometry = None):
    """(K, M, basis, total mass) of harmonic n of a bowl, through harmonic_matrices."""
    from feeder_model.bowl.fe import harmonic_matrices, section_basis
    from feeder_model.bowl.mesh import bowl_mesh
    meshed = bowl_mesh(geometry or small(), LEAN)
    basis = section_basis(meshed.mesh)
    k, m = harmonic_matrices(basis, n, 210e9, 0.3, meshed.density_kg_m3)
    return k.tocsr(), m.tocsr(), basis


def test_harmonic_one_carries_the_sideways_translation_and_the_rocking():
    """Catches a wrong n-term of the strains (e_tt = (U_r + n U_theta)/r, g_rt = dU_theta/dr -
    (U_theta + n U_r)/r, g_tz = dU_theta/dz - n U_z/r: a sign, a lost n or 1/r), K1 not
    symmetrized, or the theta integral of n >= 1 not pi: the sideways translation of the whole
    bowl (U_r = 1, U_theta = -1 in n = 1) and its rocking about a horizontal axis (U_r = z,
    U_theta = -z, U_z = -r) strain nothing, and the translation's kinetic mass is the bowl's
    mass (that of the axial translation in n = 0)."""
    k1, m1, basis = _harmonic_fields(1)
    k0, m0, _ = _harmonic_fields(0)
    ur, ut, uz = (np.asarray(d) for d in basis.split_indices())
    r, z = basis.doflocs
    shift = np.zeros(basis.N)
    shift[ur], shift[ut] = 1.0, -1.0
    rock = np.zeros(basis.N)
    rock[ur], rock[ut], rock[uz] = z[ur], -z[ut], -r[uz]
    axial = np.zeros(basis.N)
    axial[uz] = 1.0
    scale = abs(k1).max()
    assert np.abs(k1 @ shift).max() / scale < 1e-9
    assert np.abs(k1 @ rock).max() / (scale * np.abs(rock).max()) < 1e-9
    mass = axial @ m0 @ axial
    assert shift @ m1 @ shift == pytest.approx(mass, rel=1e-12)
    # and a field that is not rigid does strain: U_r = 1 alone in n = 1 (a sideways shear)
    alone = np.zeros(basis.N)
    alone[ur] = 1.0
    assert alone @ k1 @ alone > 1e-3 * scale
    assert alone @ m1 @ alone == pytest.approx(mass / 2, rel=1e-12)


def test_harmonic_two_has_half_the_mass_of_a_uniform_field_and_grows_with_n():
    """Catches the theta integral of n >= 2 taken as 2 pi (the n = 0 value), and the n^2 term
    of the stiffness lost or taken as n: a uniform U_z in n = 2 has half the bowl's mass
    (int cos^2 2 theta = pi), and its strain energy is the n^2 part alone (U_z = 1 has no
    gradient: only g_tz = -n U_z / r strains, so E(n) / E(1) = n^2 x pi / pi)."""
    k1, m1, basis = _harmonic_fields(1)
    k2, m2, _ = _harmonic_fields(2)
    k0, m0, _ = _harmonic_fields(0)
    uz = np.asarray(basis.split_indices()[2])
    field = np.zeros(basis.N)
    field[uz] = 1.0
    assert field @ m2 @ field == pytest.approx(0.5 * (field @ m0 @ field), rel=1e-12)
    assert field @ k0 @ field == pytest.approx(0.0, abs=1e-9 * abs(k0).max())
    assert field @ k2 @ field == pytest.approx(4.0 * (field @ k1 @ field), rel=1e-9)
    assert field @ k1 @ field > 0.0


# --- the clamped spectrum against every harmonic's dense eigenproblem -----------------------------

def brute_force_spectrum(geometry: BowlGeometry, limit_hz: float) -> list:
    """Every clamped mode below ``limit_hz`` as (frequency, n, multiplicity, family), from the
    dense generalized eigenproblem of every family of every harmonic n = 0..40 (the small
    bowl's lowest n = 40 mode is near 90 kHz: nothing above n = 40 is below 40 kHz)."""
    from feeder_model.bowl.modes import bowl_section
    section = bowl_section(geometry, LEAN)
    found = []
    for n in range(41):
        system = section.system(n)
        for family, dofs in system.free.items():
            k = system.stiffness[dofs][:, dofs].toarray()
            m = system.mass[dofs][:, dofs].toarray()
            freqs = np.sqrt(np.abs(linalg.eigh(k, m, eigvals_only=True))) / (2 * math.pi)
            found += [(f, n, 1 if n == 0 else 2, family) for f in freqs if f <= limit_hz]
    return sorted(found)


def test_the_clamped_spectrum_is_every_harmonics_modes_below_the_limit(tmp_path):
    """Catches the harmonic search stopping early (before the harmonics' lowest modes pass the
    limit), a family whose modes beyond the first 8 are lost (the doubling search for all
    modes below a limit), a mode at the limit dropped, a pair's multiplicity, the spectrum not
    sorted, and clamped_modes' branches above and below 2 kHz (the reduced bowl's list, or a
    search of its own): against the dense eigenproblem of every harmonic up to n = 40, on the
    small bowl up to 40 kHz (more than 8 modes of n = 1) and 1.5 kHz (602, 739, 793,
    1453 Hz: n = 1, 2, 0, 3)."""
    from feeder_model.bowl import clamped_modes
    g = small()
    exact = brute_force_spectrum(g, 40000.0)
    assert sum(1 for e in exact if e[1] == 1) > 8
    got = clamped_modes(g, 40000.0, settings=LEAN, cache_dir=tmp_path)
    assert [(m.harmonic, m.multiplicity, m.family) for m in got] == [e[1:] for e in exact]
    assert [m.frequency_hz for m in got] == pytest.approx([e[0] for e in exact], rel=1e-7)
    low = clamped_modes(g, 1500.0, settings=LEAN, cache_dir=tmp_path)
    assert [(m.harmonic, m.family) for m in low] == [(1, "coupled"), (2, "coupled"),
                                                     (0, "bending"), (3, "coupled")]
    assert [m.frequency_hz for m in low] == pytest.approx([e[0] for e in exact[:4]], rel=1e-7)
    assert clamped_modes(g, low[1].frequency_hz, settings=LEAN, cache_dir=tmp_path) == low[:2]


# --- the cache: its key, its folder, its refusals ----------------------------------------------------

def _count_builds(monkeypatch) -> list:
    from feeder_model.bowl import reduction
    builds, original = [], reduction.build_reduced
    monkeypatch.setattr(reduction, "build_reduced",
                        lambda *a, **k: builds.append(k.get("full")) or original(*a, **k))
    return builds


def test_the_full_models_key_ignores_the_kept_mode_count(tmp_path, monkeypatch):
    """Catches the unreduced model rebuilt for every ``mode_count`` (it keeps every mode: the
    count does not enter it), a reduced model served for a full one or the other way round
    (the flag not in the key), and two mode counts of the reduced model sharing a file."""
    from feeder_model.bowl import full_bowl, reduced_bowl
    builds = _count_builds(monkeypatch)
    full_bowl(small(mode_count=4), cache_dir=tmp_path, settings=LEAN)
    again = full_bowl(small(mode_count=6), cache_dir=tmp_path, settings=LEAN)
    assert builds == [True]
    four = reduced_bowl(small(mode_count=4), cache_dir=tmp_path, settings=LEAN)
    six = reduced_bowl(small(mode_count=6), cache_dir=tmp_path, settings=LEAN)
    assert builds == [True, False, False]
    assert (four.size, six.size) == (6, 8) and again.size > 8
    names = sorted(p.name for p in tmp_path.glob("bowl-*.npz"))
    assert len(names) == 3 and all(len(n) == len("bowl-.npz") + 40 for n in names)


def test_the_cache_key_is_the_sha256_of_the_documented_parameters():
    """Catches a key that leaves out the mesh settings, the flag or the format version, or
    keeps the damping ratio (a damping study would rebuild every time): the key is the
    SHA-256 of the JSON of exactly those, written out here."""
    import hashlib
    import json
    from feeder_model.bowl.cache import FORMAT_VERSION, cache_key
    g = small()
    params = {k: v for k, v in g.to_dict().items() if k != "damping_ratio"}
    text = json.dumps({"bowl": params, "mesh": LEAN.to_dict(), "full": False,
                       "format": FORMAT_VERSION}, sort_keys=True)
    assert cache_key(g, LEAN, False) == hashlib.sha256(text.encode()).hexdigest()
    params.pop("mode_count")
    text = json.dumps({"bowl": params, "mesh": LEAN.to_dict(), "full": True,
                       "format": FORMAT_VERSION}, sort_keys=True)
    assert cache_key(g, LEAN, True) == hashlib.sha256(text.encode()).hexdigest()
    assert LEAN.to_dict() == {"layers": 1, "length_ratio": 4.0, "max_elements_along": 60,
                              "grading": 1.5, "corner_ratio": 0.5}


def test_an_empty_cache_variable_falls_back_to_xdg_then_home(tmp_path, monkeypatch):
    """Catches an empty FEEDER_MODEL_CACHE_DIR taken as the current folder, and the home
    fallback's path."""
    from feeder_model.bowl.cache import default_cache_dir
    monkeypatch.setenv("FEEDER_MODEL_CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "feeder_model" / "bowl"
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_cache_dir() == tmp_path / "home" / ".cache" / "feeder_model" / "bowl"


def test_an_unwritable_cache_warns_once_and_still_gives_the_bowl(tmp_path):
    """Catches a read-only cache folder crashing the model, or failing silently: one
    BowlCacheWarning line naming the folder and 'not writable', and the bowl built."""
    from feeder_model.bowl import BowlCacheWarning, reduced_bowl
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.warns(BowlCacheWarning) as caught:
        bowl = reduced_bowl(small(), cache_dir=blocker / "cache", settings=LEAN)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert message.startswith(f"bowl cache {blocker / 'cache'}: not writable (")
    assert message.endswith("); the bowl is rebuilt on every run") and "\n" not in message
    assert bowl.size == 6


def test_a_file_of_inconsistent_sizes_is_rebuilt(tmp_path):
    """Catches a cached file with the right key but matrices of another size trusted (a
    truncated write, a hand-edited file): one warning naming the reason, and a clean build."""
    from feeder_model.bowl import BowlCacheWarning, reduced_bowl
    clean = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    (path,) = tmp_path.glob("bowl-*.npz")
    with np.load(path) as data:
        arrays = {name: data[name] for name in data.files}
    for name, broken in (("frequencies_hz", arrays["frequencies_hz"][:-1]),
                         ("stiffness", arrays["stiffness"][:-1])):
        np.savez(path, **{**arrays, name: broken})
        with pytest.warns(BowlCacheWarning) as caught:
            again = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
        assert str(caught[0].message) == (f"bowl cache {path}: unreadable or mismatched "
                                          "(inconsistent matrix sizes); rebuilding it")
        assert np.array_equal(again.stiffness, clean.stiffness)


def test_a_read_bowl_has_the_built_ones_types(tmp_path):
    """Catches the cached modes' fields or the rim height read back as numpy scalars or
    strings of another type (a JSON report then fails on them), and the polar inertia or
    mass read from the wrong entry."""
    from feeder_model.bowl import reduced_bowl
    built = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    read = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    for mode in read.clamped_modes:
        assert [type(v) for v in vars(mode).values()] == [float, int, int, str]
    assert read.clamped_modes == built.clamped_modes
    assert type(read.lines.rim_height_m) is float and read.lines.rim_height_m == 0.05
    assert (type(read.mass_kg), type(read.polar_inertia_kg_m2)) == (float, float)
    assert (read.mass_kg, read.polar_inertia_kg_m2) == (built.mass_kg, built.polar_inertia_kg_m2)
    assert list(read.family) == list(built.family)



def test_the_cache_reads_the_recovery_data_back_as_built(tmp_path):
    """Catches the recovery arrays (format 2) written or read under another name, one of
    their fields lost or swapped (the recovery lines' wall for the meridian, the loads for the
    frequencies), the rim height read back as a numpy array (a float is documented), and a
    full bowl (no recovery: ``recovery_lines`` None) written with recovery arrays or read
    back with some (m5c). The reduced bowl's recovery is its next fixed-interface modes after
    the 4 kept ones: ReducedBowl.recovery of the read bowl equals the built one's to the bit,
    for the rim and a height on the wall."""
    import dataclasses as dc
    from feeder_model.bowl import full_bowl, reduced_bowl
    from feeder_model.bowl.recovery import SectionLines
    built = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    read = reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    assert read is not built and built.recovery_lines is not None
    assert np.array_equal(read.recovery_frequencies_hz, built.recovery_frequencies_hz)
    assert read.recovery_frequencies_hz[0] > built.frequencies_hz[-1]
    assert np.array_equal(read.recovery_loads, built.recovery_loads)
    for f in dc.fields(SectionLines):
        assert np.array_equal(getattr(read.recovery_lines, f.name),
                              getattr(built.recovery_lines, f.name)), f.name
    assert type(read.recovery_lines.rim_height_m) is float
    for point in ("rim", 0.02):
        for got, want in zip(read.recovery(point), built.recovery(point)):
            assert np.array_equal(got, want)
    full = full_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    again = full_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    assert full.recovery_lines is None and again.recovery_lines is None
    assert again.recovery_frequencies_hz is None and again.recovery_loads is None
    from feeder_model.bowl.cache import cache_key
    with np.load(tmp_path / f"bowl-{cache_key(small(), LEAN, True)[:40]}.npz") as data:
        assert not [name for name in data.files if name.startswith("recovery")]


# --- the results and the output recovery ---------------------------------------------------------

def test_the_meridian_runs_from_the_hub_along_the_plate_then_up_the_wall(builds):
    """Catches the meridian's points out of order (the plate by r, then the wall by z), the
    wall's nodes at or below the plate counted twice, points off the mid-surfaces, and the
    rigid columns of the shapes wrong (U_z = 1 for z_hub, U_theta = r for theta_hub)."""
    _, reduced = builds
    points = reduced.meridian_points_m
    shapes = reduced.meridian_displacement()
    assert shapes.shape == (3, len(points), reduced.size)
    plate = points[:, 1] == 0.0
    assert points[0] == pytest.approx([0.04, 0.0], abs=1e-12)
    assert points[-1] == pytest.approx([0.12, 0.05], abs=1e-12)
    assert np.all(np.diff(points[plate, 0]) > 0) and points[plate, 0].max() == pytest.approx(0.12)
    wall = ~plate
    assert np.all(np.abs(points[wall, 0] - 0.12) < 1e-12) and np.all(np.diff(points[wall, 1]) > 0)
    assert np.all(plate[:wall.argmax()]) and np.all(wall[wall.argmax():])
    assert shapes[:, :, 0] == pytest.approx(np.r_[[np.zeros(len(points))], [np.zeros(len(points))],
                                                  [np.ones(len(points))]], abs=1e-12)
    assert shapes[1, :, 1] == pytest.approx(points[:, 0], abs=1e-12)
    assert not shapes[0, :, 1].any() and not shapes[2, :, 1].any()


def test_a_flat_bowls_rim_is_the_plates_edge(tmp_path):
    """Catches a flat bowl (no wall) read at a node other than the plate's outer edge, a
    height above its plate accepted, and the range's message: the rim is the plate's last
    meridian point; 0 (and 'rim') are the only heights."""
    from feeder_model.bowl import reduced_bowl
    flat = reduced_bowl(small(wall_height_m=0.0, wall_thickness_m=0.0, track_mass_kg=0.0),
                        cache_dir=tmp_path, settings=LEAN)
    points = flat.meridian_points_m
    assert points[-1] == pytest.approx([0.12, 0.0]) and np.all(points[:, 1] == 0.0)
    edge = flat.meridian_displacement()[:, -1, :]
    assert flat.displacement("rim") == pytest.approx(edge[::-1], abs=1e-15)
    assert flat.displacement(0.0) == pytest.approx(edge[::-1], abs=1e-15)
    with pytest.raises(FeederConfigError) as error:
        flat.displacement(0.001)
    assert str(error.value) == "point=0.001: must be 'rim' or a height on the wall, 0 to 0.0 m"


def test_the_wall_reads_its_ends_and_refuses_what_is_not_a_height(builds):
    """Catches the tolerance at the wall's ends lost (the rim's height computed as a sum
    slightly above the rim refused), a non-finite height or another word accepted, and the
    rows not (vertical, tangential, radial) of the wall's top node."""
    _, reduced = builds
    lines = reduced.lines
    top = lines.wall[:, -1, :]
    assert reduced.displacement(0.05 + 1e-13) == pytest.approx(top[::-1], rel=1e-9, abs=1e-15)
    assert reduced.displacement(-1e-13).shape == (3, reduced.size)
    for point in (math.nan, math.inf, "RIM", 0.05 + 1e-9, -1e-9):
        with pytest.raises(FeederConfigError) as error:
            reduced.displacement(point)
        assert str(error.value) == (f"point={point!r}: must be 'rim' or a height on the wall, "
                                    "0 to 0.05 m")


def test_the_wall_between_nodes_is_the_elements_quadratic(builds):
    """Catches the interpolation's weights (Lagrange on three nodes of one element edge), an
    edge chosen one node off (a start at a mid node) and the last element's edge: a field
    quadratic in z along the wall (U_r = z^2 on every wall node) read back exactly at
    heights inside each element and at the top."""
    from feeder_model.bowl.recovery import SectionLines
    _, reduced = builds
    z = reduced.lines.wall_z_m
    field = np.zeros((3, len(z), 1))
    field[0, :, 0] = (z - 0.01) ** 2
    lines = SectionLines(z, field, reduced.lines.meridian_points, reduced.lines.meridian, 0.05)
    for height in np.r_[np.linspace(0.0, z[-1], 23), z[z >= 0.0]]:
        assert lines.wall_displacement(height)[2, 0] == pytest.approx((height - 0.01) ** 2,
                                                                      rel=1e-9, abs=1e-15)
    piecewise = np.zeros((3, len(z), 1))
    piecewise[1, 4:, 0] = 1.0               # 0 to node 3, 1 from vertex node 4 on
    lines = SectionLines(z, piecewise, reduced.lines.meridian_points, reduced.lines.meridian,
                         0.05)
    for height in (0.5 * (z[4] + z[5]), 0.5 * (z[5] + z[6]), z[6]):
        assert lines.wall_displacement(height)[1, 0] == pytest.approx(1.0, rel=1e-12)
    assert lines.wall_displacement(0.5 * z[2])[1, 0] == pytest.approx(0.0, abs=1e-12)


def test_a_mode_and_a_reduced_bowl_say_what_they_are(builds):
    """Catches a mode's JSON with a key misspelt or a value swapped, and the reduced bowl's
    size not 2 + the kept modes."""
    from feeder_model.bowl.results import BowlMode
    assert BowlMode(52.5, 2, 2, "coupled").to_dict() == {
        "frequency_hz": 52.5, "harmonic": 2, "multiplicity": 2, "family": "coupled"}
    full, reduced = builds
    assert reduced.size == 2 + 4 == reduced.mass.shape[0]
    assert full.size == 2 + len(full.frequencies_hz)


@pytest.mark.parametrize("limit", [0.0, -5.0, 1e6 * (1 + 1e-9), math.nan, "500", None])
def test_the_clamped_list_refuses_a_limit_that_is_not_a_frequency(limit):
    """Catches a zero, negative, absurd (above 1 MHz) or non-numeric limit reaching the
    eigen-solvers (an empty list, an endless harmonic search or a TypeError)."""
    from feeder_model.bowl import clamped_modes
    with pytest.raises(FeederConfigError) as error:
        clamped_modes(small(), limit, settings=LEAN)
    assert str(error.value) == f"max_frequency_hz={limit!r}: must be > 0 and <= 1e6 Hz"


def test_the_clamped_shapes_are_mass_normalized_eigenvectors_with_a_positive_peak():
    """Catches shapes not mass-normalized (phi' M phi = 1), the normalization by the wrong
    norm, a sign left to the solver (the cache and the figures need one sign: the largest
    entry positive), frequencies not sqrt(lambda) / 2 pi, and the modes of the sparse branch
    (eigsh) out of order: K phi = (2 pi f)^2 M phi for the lowest 6 of each family."""
    from feeder_model.bowl.modes import bowl_section, family_modes
    section = bowl_section(small(), LEAN)
    for n in (0, 1):
        system = section.system(n)
        for family, dofs in system.free.items():
            k = system.stiffness[dofs][:, dofs].toarray()
            m = system.mass[dofs][:, dofs].toarray()
            freqs, shapes = family_modes(system, family, count=6)
            exact = np.sqrt(linalg.eigh(k, m, eigvals_only=True, subset_by_index=[0, 5]))
            assert freqs == pytest.approx(exact / (2 * math.pi), rel=1e-9)
            assert shapes.T @ m @ shapes == pytest.approx(np.eye(6), abs=1e-9)
            residual = k @ shapes - m @ shapes * (2 * math.pi * freqs) ** 2
            assert np.abs(residual).max() < 1e-6 * np.abs(k @ shapes).max()
            peaks = shapes[np.abs(shapes).argmax(axis=0), np.arange(6)]
            assert np.all(peaks > 0.0)


def test_the_recovery_displacement_is_minus_each_modes_shape_times_its_hub_load():
    """Catches the mode-acceleration shares of ReducedBowl.recovery mis-built (m5c): a
    truncated mode e under the hub's acceleration a obeys q_e'' + .. + omega_e^2 q_e =
    -L_e a (L_e = phi_e^T M T, ``recovery_loads``), so its share at a point is
    S_e = -phi_e(point) L_e (the sign, the load's axial and angular columns swapped, a mode's
    shape paired with another's load), the static part not the first two columns (the
    residual flexibility under a unit axial and angular load), the point not passed on (the
    rim read for a height), and a bowl without recovery data not given zeros of the
    documented shapes. A three-node wall written by hand, U_r, U_theta, U_z per column."""
    from feeder_model.bowl.recovery import SectionLines
    from feeder_model.bowl.results import ReducedBowl
    wall = np.zeros((3, 3, 4))          # (U_r, U_theta, U_z) x nodes at z = 0, 0.025, 0.05
    wall[:, 2, :] = [[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0], [9.0, 10.0, 11.0, 12.0]]
    wall[:, 1, :] = [[0.1, 0.2, 0.3, 0.4], [0.5, 0.6, 0.7, 0.8], [0.9, 1.0, 1.1, 1.2]]
    lines = SectionLines(np.array([0.0, 0.025, 0.05]), wall, np.zeros((3, 2)),
                         np.zeros((3, 3, 4)), 0.05)
    loads = np.array([[2.0, -1.0], [0.5, 3.0]])      # (modes, 2): axial, angular
    bowl = ReducedBowl(mass=np.eye(2), stiffness=np.zeros((2, 2)), frequencies_hz=np.zeros(0),
                       harmonic=np.zeros(0), family=np.zeros(0), damping_ratio=0.02,
                       mass_kg=1.0, polar_inertia_kg_m2=1.0, lines=lines,
                       recovery_frequencies_hz=np.array([900.0, 1200.0]),
                       recovery_loads=loads.ravel(), recovery_lines=lines)
    static, modal = bowl.recovery("rim")
    # rows (vertical, tangential, radial) = (U_z, U_theta, U_r) of the top node
    assert static == pytest.approx(np.array([[9.0, 10.0], [5.0, 6.0], [1.0, 2.0]]), rel=1e-15)
    # modal[k, c, e] = -row_k(mode e) * L_e[c]: mode 1 (column 3), mode 2 (column 4)
    expected = np.array([[[-22.0, -6.0], [11.0, -36.0]],
                         [[-14.0, -4.0], [7.0, -24.0]],
                         [[-6.0, -2.0], [3.0, -12.0]]])
    assert modal.shape == (3, 2, 2) and modal == pytest.approx(expected, rel=1e-15)
    static_mid, modal_mid = bowl.recovery(0.025)
    assert static_mid == pytest.approx(static / 10.0, rel=1e-12)
    assert modal_mid == pytest.approx(expected / 10.0, rel=1e-12)
    for bare in (dataclasses.replace(bowl, recovery_lines=None),
                 dataclasses.replace(bowl, recovery_loads=None)):
        static, modal = bare.recovery("rim")
        assert np.array_equal(static, np.zeros((3, 2))) and modal.shape == (3, 2, 0)


# --- the cache's folder, its warnings' call site and reasons (muc) -------------------------------

def test_a_nested_cache_folder_is_made_and_reused_without_a_warning(tmp_path, monkeypatch):
    """Catches the cache folder made without its parents (a fresh ``~/.cache`` has no
    ``feeder_model/bowl``: every run would rebuild with a warning), or refused once it exists
    (the second bowl in one folder): a folder two levels down is made, the bowl stored there,
    a second bowl and a second call in the same folder give no warning and no second build."""
    import warnings
    from feeder_model.bowl import reduced_bowl
    builds = _count_builds(monkeypatch)
    folder = tmp_path / "a" / "b"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        first = reduced_bowl(small(), cache_dir=folder, settings=LEAN)
        reduced_bowl(small(mode_count=3), cache_dir=folder, settings=LEAN)
        again = reduced_bowl(small(), cache_dir=folder, settings=LEAN)
    assert builds == [False, False]
    assert len(list(folder.glob("bowl-*.npz"))) == 2 and not list(folder.glob(".bowl-*"))
    assert np.array_equal(again.stiffness, first.stiffness)


def test_the_cache_warnings_point_at_the_call_that_asked_for_the_bowl(tmp_path):
    """Catches the stack level of the cache's warnings changed (``stacklevel``): a warning
    attributed to feeder_model/bowl/cache.py itself, or two frames up, instead of the call of
    cached_bowl (here reduced_bowl, in bowl/build.py), for both the rebuilt file and the
    unwritable folder."""
    from feeder_model.bowl import BowlCacheWarning, reduced_bowl
    from feeder_model.bowl import build
    reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    (path,) = tmp_path.glob("bowl-*.npz")
    path.write_bytes(b"not a numpy archive")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.warns(BowlCacheWarning) as rebuilt:
        reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    with pytest.warns(BowlCacheWarning) as unwritable:
        reduced_bowl(small(), cache_dir=blocker / "cache", settings=LEAN)
    for caught in (rebuilt, unwritable):
        assert len(caught) == 1 and caught[0].filename == build.__file__


def test_a_cache_files_reason_is_the_errors_first_line_or_its_type():
    """Catches a rebuilt file's reason taken from another line of a multi-line error, or an
    error without a message reported as "()" instead of its type's name."""
    from feeder_model.bowl.cache import _reason
    assert _reason(ValueError("first line\nsecond line")) == "unreadable or mismatched (first line)"
    assert _reason(KeyError()) == "unreadable or mismatched (KeyError)"


def test_a_mismatched_cache_files_warning_says_its_key_differs(tmp_path):
    """Catches the reason of a file refused by its stored key lost (m5c: the ValueError's
    message None, the warning then reads "(None)"): another bowl's file under this bowl's
    name is rebuilt with one warning naming the file and that its stored key differs."""
    from feeder_model.bowl import BowlCacheWarning, reduced_bowl
    reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    (path,) = tmp_path.glob("bowl-*.npz")
    reduced_bowl(small(plate_thickness_m=0.009), cache_dir=tmp_path / "other", settings=LEAN)
    (other,) = (tmp_path / "other").glob("bowl-*.npz")
    path.write_bytes(other.read_bytes())
    with pytest.warns(BowlCacheWarning) as caught:
        reduced_bowl(small(), cache_dir=tmp_path, settings=LEAN)
    assert [str(w.message) for w in caught] == [
        f"bowl cache {path}: unreadable or mismatched (stored key differs from the bowl's "
        "parameters); rebuilding it"]


def test_the_clamped_list_takes_the_cached_bowls_up_to_2_khz_and_solves_above(monkeypatch,
                                                                               tmp_path):
    """Catches clamped_modes' branches and bounds moved (m5c): the default limit not 500 Hz
    (the documented default: a mode at 500.5 Hz is not listed), a limit of 0.5 Hz or of
    exactly 1e6 Hz refused (the range is (0, 1e6] Hz), the list up to exactly
    CLAMPED_LIST_LIMIT_HZ (2 kHz) solved again instead of read from the reduced bowl's cached
    list, and the cache folder not handed to the reduced bowl. Stand-ins record what the
    FE code is asked for (no build)."""
    from feeder_model.bowl import build
    from feeder_model.bowl import modes as bowl_modes
    from feeder_model.bowl.results import CLAMPED_LIST_LIMIT_HZ, BowlMode
    listed = [BowlMode(0.4, 2, 2, "coupled"), BowlMode(499.0, 0, 1, "bending"),
              BowlMode(500.5, 3, 2, "coupled"), BowlMode(2000.0, 0, 1, "torsion")]
    asked, solved = [], []
    monkeypatch.setattr(build, "reduced_bowl", lambda g, cache_dir, settings: asked.append(
        (g, cache_dir, settings)) or type("Cached", (), {"clamped_modes": listed}))
    monkeypatch.setattr(bowl_modes, "bowl_section", lambda g, settings: ("section", g))
    monkeypatch.setattr(bowl_modes, "clamped_spectrum", lambda section, top: solved.append(
        (section, top)) or [(BowlMode(top, 0, 1, "bending"), None)])
    g = small()
    assert build.clamped_modes(g, cache_dir=tmp_path, settings=LEAN) == listed[:2]
    assert asked == [(g, tmp_path, LEAN)]
    assert build.clamped_modes(g, 0.5, settings=LEAN) == listed[:1]
    assert build.clamped_modes(g, CLAMPED_LIST_LIMIT_HZ, settings=LEAN) == listed
    assert solved == [] and len(asked) == 3
    assert build.clamped_modes(g, 1e6, settings=LEAN) == [BowlMode(1e6, 0, 1, "bending")]
    assert solved == [(("section", g), 1e6)]
