"""The electromagnet fed by a supply voltage (issue 18): eq. 19, the coupled coil and mechanics.

References: the paper's eq. 19 (section 3.4), the Fourier series of a half-wave rectified
current squared, the static deflection K^-1 Q F, and an independent stiff-accurate solve of
the coupled ODE written in tests/electromagnet_reference.py from the equations (scipy's
solve_ivp, DOP853, rtol 1e-10), not from feeder_model.electromagnet.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import feeder_model
from feeder_model.core.errors import DriveCommandError, FeederConfigError
from feeder_model.electromagnet import eq19_force
from feeder_model.electromagnet.steady_state import periodic_supply_solution

from electromagnet_reference import MU0, Reference

MAINS = 325.3  # V, the presets' supply_voltage


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def resistive(model, stiff=False):
    """A coil whose L/R (7.9 us) is 2500 times shorter than the period: i = V/R."""
    changes = dict(coil_turns=10, coil_resistance=10.0, pole_area=1e-3)
    if stiff:  # the gap held fixed: springs and mounts 1e4 times stiffer
        changes.update(spring_stiffness=model.params.spring_stiffness * 1e4,
                       mount_stiffness_vertical=1e9, mount_stiffness_horizontal=1e9)
    return model.with_parameters(**changes)


def test_eq19_as_printed(bfv):
    """Bug caught: a factor 2, a/mu_r dropped or squared wrongly in eq. 19."""
    p = bfv.params
    ell = p.iron_path_length / p.iron_relative_permeability
    expected = (p.coil_turns ** 2 * p.pole_area * 4e-7 * math.pi * 200.0 ** 2
                / (2 * p.coil_resistance ** 2 * (ell + 0.001) ** 2))
    assert eq19_force(p, 200.0, 0.001) == pytest.approx(expected, rel=1e-9)
    assert eq19_force(p, 200.0) == pytest.approx(expected * (ell + 0.001) ** 2
                                                 / (ell + p.air_gap) ** 2, rel=1e-9)


def test_static_limit_is_eq19(bfv):
    """Resistive coil, gap held: the force peak is eq. 19 at the supply amplitude and the
    current peak U/R. Bug caught: F = i^2 dL/du without the 1/2, the flux or the current
    of the wrong gap, a voltage step error in the exponential integrator."""
    model = resistive(bfv, stiff=True)
    result = model.supply_steady_state(50.0, 100.0)
    assert result.min_air_gap_m == pytest.approx(model.params.air_gap, rel=1e-4)
    assert result.current_peak_a == pytest.approx(100.0 / 10.0, rel=1e-4)
    assert result.force_peak_n == pytest.approx(eq19_force(model.params, 100.0), rel=1e-4)


def test_half_wave_force_harmonics_of_a_resistive_coil(bfv):
    """A half-wave current i = I max(0, cos wt) gives F ~ i^2 with mean 1/4, fundamental
    4/(3 pi) = 0.424 and 2nd harmonic 1/4 of the peak. Bug caught: the diode conducting
    on the wrong half-cycle or too long, a full-wave force, harmonics scaled by 1/N wrongly."""
    model = resistive(bfv, stiff=True)
    solution = periodic_supply_solution(model, 50.0, 100.0)
    peak = solution.force_n.max()
    h = np.abs(solution.force_harmonics)
    assert h[0] / peak == pytest.approx(0.25, abs=1e-3)
    assert h[1] / peak == pytest.approx(4 / (3 * math.pi), abs=1e-3)
    assert h[2] / peak == pytest.approx(0.25, abs=1e-3)


def test_full_wave_vibrates_at_twice_the_frequency(bfv):
    """Bipolar AC: F ~ cos^2, mean and 2nd harmonic 1/2 of the peak, nothing at f. Bug
    caught: a rectifier left in the full-wave supply, the vibration frequency reported as f."""
    model = resistive(bfv, stiff=True)
    result = model.supply_steady_state(50.0, 100.0, waveform="full_wave")
    assert result.vibration_frequency_hz == 100.0
    assert result.force_mean_n / result.force_peak_n == pytest.approx(0.5, abs=1e-3)
    assert result.equivalent_magnet_force_n / result.force_peak_n == pytest.approx(0.5, abs=1e-3)
    h = np.abs(periodic_supply_solution(model, 50.0, 100.0, "full_wave").force_harmonics)
    assert h[1] < 1e-6 * h[2]


@pytest.fixture(scope="module")
def nominal(bfv):
    """The BFV at 230 V mains, 50 Hz half-wave, and the reference over 12 periods started
    from the steady state's state at the firing instant: a periodic solution that is right
    stays on its orbit (errors of the start decay with the damping)."""
    solution = periodic_supply_solution(bfv, 50.0, MAINS)
    ref = Reference(bfv, 50.0, MAINS)
    y0 = np.concatenate((solution.displacement[:3, 0], solution.velocity[:3, 0],
                         [solution.flux_linkage_wb[0]]))
    t0 = float(solution.time_s[0])
    periods = 12
    step = 1.0 / (50.0 * 1024)
    t, y, _ = ref.run(t0 + periods / 50.0, t_eval_step=step, t0=t0, y0=y0, on=True)
    last = (t >= t0 + (periods - 1) / 50.0 - 1e-12)
    return bfv, solution, ref, t[last], y[:, last]


def _harmonics(t, signal, frequency, orders=3):
    """Fourier amplitudes of a sampled periodic signal (trapezoid over one period)."""
    w = 2 * math.pi * frequency
    period = t[-1] - t[0]
    out = [np.trapezoid(signal, t) / period]
    for k in range(1, orders):
        out.append(abs(np.trapezoid(signal * np.exp(-1j * k * w * t), t)) * 2 / period)
    return np.array(out)


def test_steady_state_against_the_reference_solve(nominal):
    """Current, force harmonics, least gap and accelerations within 1 % of the reference.
    Bug caught: a wrong sign of the closure (the gap opening under attraction), the
    reluctance missing a/mu_r, the mechanics at the wrong harmonic, the periodic flux of a
    continuous conduction wrong."""
    model, solution, ref, t, y = nominal
    q, lam = y[:3], y[6]
    gap = ref.gap(q)
    current = lam * (ref.ell + gap) / ref.k
    force = lam ** 2 / (2 * ref.k)
    assert solution.current_a.max() == pytest.approx(current.max(), rel=0.01)
    assert math.sqrt(np.mean(solution.current_a ** 2)) == pytest.approx(
        math.sqrt(np.trapezoid(current ** 2, t) / (t[-1] - t[0])), rel=0.01)
    mine = np.abs(solution.force_harmonics[:3])
    theirs = _harmonics(t, force, 50.0)
    np.testing.assert_allclose(mine, theirs, rtol=0.01)
    assert solution.air_gap_m.min() == pytest.approx(gap.min(), rel=0.01)
    acc = np.array([ref.rhs(ti, yi, True)[3:6] for ti, yi in zip(t, y.T)]).T
    result = model.supply_steady_state(50.0, MAINS)
    assert result.accelerations["base_vertical"] == pytest.approx(np.abs(acc[0]).max(),
                                                                  rel=0.01)
    assert result.accelerations["bowl_vertical"] == pytest.approx(np.abs(acc[2]).max(),
                                                                  rel=0.01)
    a = model.basis.constraint
    theta_p = acc[1] + a * (acc[0] - acc[2])
    assert result.accelerations["bowl_angular"] == pytest.approx(np.abs(theta_p).max(),
                                                                 rel=0.01)


def test_energy_balance(nominal):
    """Electrical power = copper loss + power dissipated by the damping (the reference's
    mean v^T C v), within 0.5 %. Bug caught: power of one coil instead of all, V i at the
    wrong samples, a force that does no work on the closure (wrong Q)."""
    model, _, ref, t, y = nominal
    result = model.supply_steady_state(50.0, MAINS)
    v = y[3:6]
    damping = np.trapezoid(np.einsum("it,ij,jt->t", v, ref.C, v), t) / (t[-1] - t[0])
    assert result.electrical_power_w - result.copper_loss_w == pytest.approx(damping, rel=0.005)
    assert result.copper_loss_w == pytest.approx(
        model.params.magnet_count * model.params.coil_resistance
        * result.current_rms_a ** 2, rel=1e-9)


def test_the_mean_force_pulls_the_mean_gap_shut(nominal):
    """The DC part of a half-wave force closes the mean gap by its static deflection
    Q.K^-1 Q F_mean / n_e. Bug caught: the DC bin dropped from the response, the closure
    direction reversed."""
    model, solution, *_ = nominal
    K = np.array(model.basis.stiffness)
    Q = np.array(model.basis.excitation)
    f_mean = solution.force_n.mean()
    static = Q @ np.linalg.solve(K, Q * f_mean) / model.params.magnet_count
    assert static > 0
    assert model.params.air_gap - solution.air_gap_m.mean() == pytest.approx(static, rel=1e-6)


def test_the_thyristor_delay_lowers_the_force(bfv):
    """Bug caught: firing measured from the wrong zero crossing (a delay that raises the
    force), or the thyristor ignored."""
    forces = [bfv.supply_steady_state(50.0, MAINS, firing_angle_deg=a).equivalent_magnet_force_n
              for a in (0.0, 30.0, 60.0, 90.0, 120.0, 150.0)]
    assert all(b < a for a, b in zip(forces, forces[1:])), forces
    assert forces[-1] < 0.1 * forces[0]


def _lag_deg(solution, frequency=50.0):
    """Phase lag of the current's fundamental behind the voltage U cos(w t) (deg)."""
    w = 2 * math.pi * frequency
    c = np.mean(solution.current_a * np.exp(-1j * w * solution.time_s))
    return -math.degrees(np.angle(c))


def test_the_inductive_current_lags(bfv):
    """The BFV's coil (omega L / R = 32 at rest: arctan 88 deg for a linear coil) lags by
    more than 60 deg (the rectifier and the moving gap take some off), a resistive coil's
    current is in phase. Bug caught: i = V/R, a lead instead of a lag."""
    assert 60.0 < _lag_deg(periodic_supply_solution(bfv, 50.0, MAINS)) < 90.0
    resistive_solution = periodic_supply_solution(resistive(bfv, stiff=True), 50.0, 100.0)
    assert abs(_lag_deg(resistive_solution)) < 0.5


def test_twice_the_voltage_hammers_and_the_first_contact_agrees(bfv):
    """Safe at its supply, the BFV strikes at twice it; the first contact of the run from rest
    within 1 % of the reference's contact event. Bug caught: contact tested on the wrong
    side of the stop, the firing of later periods missed (no build-up), a time off by a step."""
    assert not bfv.supply_steady_state(50.0, MAINS).hammering
    result = bfv.supply_steady_state(50.0, 2 * MAINS)
    assert result.hammering and result.first_contact_s is not None
    _, _, first = Reference(bfv, 50.0, 2 * MAINS).run(1.0, stop_at_contact=True)
    assert first is not None
    assert result.first_contact_s == pytest.approx(first, rel=0.01)


def test_simulate_under_a_supply_matches_the_reference(bfv):
    """The run from rest's current and gap over 0.1 s within 1e-4 of the reference's peaks.
    Bug caught: a firing missed at a step end, the extinction not switching the coil off."""
    result = bfv.simulate(0.1, 10_000.0, 50.0, supply_voltage=MAINS)
    t, y, _ = Reference(bfv, 50.0, MAINS).run(0.1, t_eval_step=1e-4)
    ref = Reference(bfv, 50.0, MAINS)
    gap = np.interp(result.time, t, ref.gap(y[:3]))
    lam = np.interp(result.time, t, y[6])
    assert np.max(np.abs(result.air_gap - gap)) < 1e-4 * bfv.params.air_gap
    current = lam * (ref.ell + gap) / ref.k
    assert np.max(np.abs(result.current - current)) < 1e-3 * current.max()
    assert result.first_contact_s is None
    assert result.drive_force.max() == pytest.approx((lam ** 2 / (2 * ref.k)).max(), rel=1e-3)


def test_the_presets_give_table_3s_force_without_hammering():
    """Bug caught: preset coil parameters that do not give the paper's force (325 N, 116 N)."""
    for name, force in (("bfv", 325.0), ("bft", 116.0)):
        result = feeder_model.load(name).supply_steady_state(50.0)
        assert result.equivalent_magnet_force_n == pytest.approx(force, rel=0.005)
        assert not result.hammering and not result.saturated


@pytest.mark.parametrize("call, message", [
    (lambda m: m.supply_steady_state(50.0, -1.0), r"^supply_voltage=-1\.0: must be in"),
    (lambda m: m.supply_steady_state(50.0, float("nan")), r"^supply_voltage=nan: must be finite"),
    (lambda m: m.supply_steady_state(50.0, firing_angle_deg=180.0),
     r"^firing_angle_deg=180\.0: must be in \[0, 180\)"),
    (lambda m: m.supply_steady_state(50.0, firing_angle_deg=-1.0), r"^firing_angle_deg=-1\.0"),
    (lambda m: m.supply_steady_state(50.0, waveform="dc"), r"^waveform='dc': unknown supply"),
])
def test_bad_commands_give_one_clear_error(bfv, call, message):
    """Bug caught: NaN or a negative voltage accepted (a NaN prediction), angles out of range
    accepted."""
    with pytest.raises(DriveCommandError, match=message):
        call(bfv)


@pytest.mark.parametrize("changes, message", [
    (dict(gap_stop=0.0015), r"^air_gap=0\.0015: must be > gap_stop"),
    (dict(gap_stop=0.002), r"^air_gap=0\.0015: must be > gap_stop"),
    (dict(coil_turns=0), r"^coil_turns=0: must be an integer"),
    (dict(coil_turns=1.5), r"^coil_turns=1\.5: must be an integer"),
    (dict(coil_resistance=0.0), r"^coil_resistance=0\.0: must be > 0"),
    (dict(iron_relative_permeability=0.5), r"^iron_relative_permeability=0\.5: must be in"),
    (dict(air_gap=float("nan")), r"^air_gap=nan: must be finite"),
])
def test_bad_coil_parameters_give_one_clear_error(bfv, changes, message):
    """Bug caught: an armature resting on its pole, a fractional turn count accepted."""
    with pytest.raises(FeederConfigError, match=message):
        bfv.with_parameters(**changes)


def test_the_coil_group_is_all_or_none(bfv):
    """Bug caught: a half-given coil accepted (a None in the physics)."""
    mapping = bfv.params.to_mapping()
    del mapping["pole_area"]
    with pytest.raises(FeederConfigError, match=r"^pole_area: missing, the coil parameters go"):
        feeder_model.FeederModel.from_mapping(mapping)
    for key in ("coil_turns", "coil_resistance", "pole_area", "air_gap", "iron_path_length",
                "iron_relative_permeability", "gap_stop", "saturation_flux_density",
                "supply_voltage"):
        mapping.pop(key, None)
    bare = feeder_model.FeederModel.from_mapping(mapping)
    with pytest.raises(FeederConfigError, match=r"^coil_turns: missing, the supply-voltage"):
        bare.supply_steady_state(50.0, 100.0)


def test_saturation_warns(bfv):
    """Bug caught: a flux density above the steel's saturation passing silently."""
    model = bfv.with_parameters(saturation_flux_density=0.5)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = model.supply_steady_state(50.0)
    assert result.saturated and result.flux_density_peak_t > 0.5
    assert any("saturation_flux_density" in str(w.message) for w in caught)
    p = model.params
    lam_peak = periodic_supply_solution(model, 50.0, p.supply_voltage).flux_linkage_wb.max()
    assert result.flux_density_peak_t == pytest.approx(lam_peak / (p.coil_turns * p.pole_area))
    assert MU0 == pytest.approx(1.25663706212e-6, rel=1e-9)


def test_a_safe_steady_state_can_strike_at_start_up(bfv):
    """At 560 V the BFV's steady least gap is 0.31 mm, but switched on at full voltage from
    rest its start-up overshoot strikes (at 0.187 s); check_startup says so, at the reference's
    contact time within 1 %. Bug caught: the start-up check skipped or its hammering flag lost."""
    steady = bfv.supply_steady_state(50.0, 560.0)
    assert not steady.hammering and steady.min_air_gap_m > 2e-4
    checked = bfv.supply_steady_state(50.0, 560.0, check_startup=True)
    assert checked.hammering
    _, _, first = Reference(bfv, 50.0, 560.0).run(0.5, stop_at_contact=True)
    assert checked.first_contact_s == pytest.approx(first, rel=0.01)


# ----------------------------------------------------------------- issue 25 items 15, 16, 28
@pytest.mark.parametrize("angle", [0.0, 90.0, 150.0, 175.0, 179.0, 179.9])
def test_the_power_balances_at_every_firing_angle(bfv, angle):
    """Over one steady period the magnetic energy returns to its start, so the electrical
    power is the copper loss plus the work of the magnets' force, which the damping takes
    (>= 0): P_el = P_cu + P_mech. Electrical power and copper loss within 2e-5 of an
    independent solve_ivp of the coil ODE with both integrals as extra states (coil from
    lam = 0 at the firing to the zero of its current), the difference within 1e-3 of the
    reference's damped power where it is resolvable (the mechanics' share is 1e-13 of P_cu at
    175 deg) and never below the copper loss. Bug caught (issue 25 item 15): the sample means
    of V i and i^2, which a conduction a few samples long (179 deg: 2 deg) gets wrong: 150 deg
    gave 1.7207e-2 W against a copper loss of 1.7226e-2 W, 179 deg a negative power; at
    179.9 deg (0.2 deg of conduction, inside the firing's own step) no power at all."""
    from electromagnet_reference import period_energies
    solution = periodic_supply_solution(bfv, 50.0, MAINS, firing_angle_deg=angle)
    ref = Reference(bfv, 50.0, MAINS, firing_angle_deg=angle)
    state = np.concatenate((solution.displacement[:3, 0], solution.velocity[:3, 0]))
    electrical, copper, damping = period_energies(ref, float(solution.time_s[0]), state)
    n_e, f = bfv.params.magnet_count, 50.0
    result = bfv.supply_steady_state(50.0, MAINS, firing_angle_deg=angle)
    assert result.electrical_power_w == pytest.approx(n_e * electrical * f, rel=2e-5)
    assert result.copper_loss_w == pytest.approx(n_e * copper * f, rel=2e-5)
    assert result.copper_loss_w == pytest.approx(
        n_e * bfv.params.coil_resistance * result.current_rms_a ** 2, rel=1e-12)
    mechanical = result.electrical_power_w - result.copper_loss_w
    assert mechanical >= -1e-8 * result.copper_loss_w   # rounding: 1e-24 W at 179.9 deg
    if angle <= 150.0:
        assert mechanical == pytest.approx(damping * f, rel=1e-3)
    else:
        assert abs(mechanical - damping * f) < 1e-6 * result.copper_loss_w


@pytest.mark.parametrize("waveform, angle", [("half_wave", 90.0), ("full_wave", 0.0)])
def test_the_power_of_a_coil_much_faster_than_a_step(bfv, waveform, angle):
    """One turn: L/R = 0.08 us, 250 times shorter than a step, fired at the voltage's peak (the
    current's rise, a step's fraction, is the integrand's whole exponential). Both powers within
    1e-5 of a Radau solve of the coil ODE with the integrals as states. Bug caught: Gauss
    points over a whole step for a decay e^{-250 s} (no sub-intervals), 2e-5 to 4e-5 off."""
    from electromagnet_reference import period_energies
    model = bfv.with_parameters(coil_turns=1, coil_resistance=10.0, pole_area=1e-3)
    solution = periodic_supply_solution(model, 50.0, 100.0, waveform, angle)
    ref = Reference(model, 50.0, 100.0, waveform, angle)
    state = np.concatenate((solution.displacement[:3, 0], solution.velocity[:3, 0],
                            solution.flux_linkage_wb[:1]))
    electrical, copper, _ = period_energies(
        ref, float(solution.time_s[0]), state,
        options=dict(method="Radau", rtol=1e-12, atol=1e-18, first_step=1e-12))
    assert solution.electrical_energy_j == pytest.approx(electrical, rel=1e-5)
    assert solution.copper_energy_j == pytest.approx(copper, rel=1e-5)


def _long_time_constant_closed_form(model, voltage, frequency):
    """A diode and a coil with L/R >> the period: R i is negligible, so from each rising zero
    crossing lam = (U/w)(1 - cos wt) >= 0, back to zero a period later (the current touches
    zero once a period: a 100 % ripple on its mean U/(w L), not a DC), whatever the gap; then
    F = lam^2/(2k) = (U/w)^2/(2k)(3/2 - 2 cos wt + 1/2 cos 2wt)."""
    p = model.params
    k = MU0 * p.coil_turns ** 2 * p.pole_area
    scale = (voltage / (2 * math.pi * frequency)) ** 2 / (2 * k)
    return 1.5 * scale, 2.0 * scale, 0.5 * scale


@pytest.mark.parametrize("resistance", [0.01, 0.003, 0.001, 3e-4])
def test_a_diode_holds_at_any_time_constant(bfv, resistance):
    """The BFV's coil at 100 V, 50 Hz with R from 0.01 to 3e-4 ohm (L/R from 185 to 6200 s):
    the force's mean, fundamental and 2nd harmonic within 1e-4 of the closed form of
    _long_time_constant_closed_form, the current never negative, conducting all but the end
    of the period. Bug caught (issue 25 item 16): an extinction that falls in the period's last
    step taken for a continuous conduction, solved by the linear period map as if there were
    no diode: at 0.001 ohm F1 went from 33.5 N to 0 with the force at 2 f."""
    model = bfv.with_parameters(coil_resistance=resistance)
    solution = periodic_supply_solution(model, 50.0, 100.0)
    mean, first, second = _long_time_constant_closed_form(model, 100.0, 50.0)
    h = np.abs(solution.force_harmonics)
    np.testing.assert_allclose(h[:3], [mean, first, second], rtol=1e-4)
    assert solution.current_a.min() >= 0.0
    assert np.count_nonzero(solution.current_a > 0.0) >= 0.99 * solution.current_a.size
    result = model.supply_steady_state(50.0, 100.0)
    assert result.equivalent_magnet_force_n == pytest.approx(first, rel=1e-4)
    assert result.electrical_power_w >= result.copper_loss_w


def test_a_long_time_constant_against_the_reference_from_rest(bfv):
    """R = 0.001 ohm: solve_ivp from rest with the diode as an event (steps of T/4096, which
    cannot step over the 15 us the flux spends below zero before the next firing) gives the
    same force harmonics in its second period (the coil's state resets at each extinction:
    no memory of L/R), within 1e-4, and a flux never negative. Bug caught: the continuous-
    conduction map of item 16 (the force at 2 f), a diode only in the reference."""
    model = bfv.with_parameters(coil_resistance=0.001)
    solution = periodic_supply_solution(model, 50.0, 100.0)
    ref = Reference(model, 50.0, 100.0)
    ref.options = dict(method="DOP853", rtol=1e-10, atol=1e-13, max_step=1.0 / (50.0 * 4096))
    t, y, _ = ref.run(0.04, t_eval_step=1.0 / (50.0 * 1024))
    assert y[6].min() >= 0.0
    last = t >= 0.02 - 1e-12
    theirs = _harmonics(t[last], y[6, last] ** 2 / (2 * ref.k), 50.0)
    np.testing.assert_allclose(np.abs(solution.force_harmonics[:3]), theirs, rtol=1e-4)


@pytest.mark.parametrize("call, message", [
    (lambda m: m.supply_steady_state(50.0, np.array([325.0])),
     r"^supply_voltage=array\(\[325\.\]\): must be one number \(V\), not an array of shape "
     r"\(1,\)$"),
    (lambda m: m.supply_steady_state(50.0, firing_angle_deg=np.array([30.0, 60.0])),
     r"^firing_angle_deg=array\(\[30\., 60\.\]\): must be one number \(deg\)"),
])
def test_an_array_for_a_number_is_one_clear_error(bfv, call, message):
    """Bug caught (issue 25 item 28): a one-element array passed the number check and raised
    numpy's raw TypeError ('only 0-dimensional arrays can be converted') from float()."""
    with pytest.raises(DriveCommandError, match=message):
        call(bfv)
    assert bfv.supply_steady_state(50.0, np.float64(MAINS)).supply_voltage_v == MAINS


def test_the_run_from_rest_honours_the_diode_at_a_long_time_constant(bfv):
    """simulate --voltage 100 at 50 Hz with R = 0.001 ohm: the current never below zero (not
    even by rounding, in the step of a firing at the voltage's zero crossing), and the force of
    the last period gives the closed form's harmonics within 1e-3 (RK4 at 200 steps a period;
    the coil resets at each extinction, so the second period is already steady). Bug caught:
    the run from rest's flux left unclamped in a firing step (-1.4e-30 A), a diode missing
    at long L/R."""
    model = bfv.with_parameters(coil_resistance=0.001)
    result = model.simulate(0.04, 51_200.0, 50.0, supply_voltage=100.0)
    assert result.current.min() >= 0.0
    last = result.time >= 0.02 - 1e-9
    h = _harmonics(result.time[last], result.drive_force[last], 50.0)
    np.testing.assert_allclose(h, _long_time_constant_closed_form(model, 100.0, 50.0),
                               rtol=1e-3)


def test_full_wave_steady_state_against_the_reference(bfv):
    """The BFV's coil on 325.3 V bipolar AC at 50 Hz (the periodic map's lambda_0 = B/(1 - P)
    with P = 0.5, in closed form): its force's mean, f and 2 f harmonics within 1e-4 of the
    reference run 12 periods from the steady state's state. Bug caught: the full-wave periodic
    flux of a long L/R wrong (only resistive full-wave coils, P ~ 0, were tested)."""
    solution = periodic_supply_solution(bfv, 50.0, MAINS, "full_wave")
    ref = Reference(bfv, 50.0, MAINS, "full_wave")
    y0 = np.concatenate((solution.displacement[:3, 0], solution.velocity[:3, 0],
                         solution.flux_linkage_wb[:1]))
    t0 = float(solution.time_s[0])
    t, y, _ = ref.run(t0 + 12 / 50.0, t_eval_step=1.0 / (50.0 * 1024), t0=t0, y0=y0, on=True)
    last = t >= t0 + 11 / 50.0 - 1e-12
    theirs = _harmonics(t[last], y[6, last] ** 2 / (2 * ref.k), 50.0)
    mine = np.abs(solution.force_harmonics[:3])
    np.testing.assert_allclose(mine[[0, 2]], theirs[[0, 2]], rtol=1e-4)
    assert mine[1] < 1e-6 * mine[2] and theirs[1] < 1e-6 * theirs[2]


def test_full_wave_at_a_long_time_constant_and_beyond(bfv):
    """Bipolar AC, R = 0.001 ohm (L/R = 1850 s): the DC flux has decayed (mean current 0), so
    lam = (U/w) sin wt and F = (U/w)^2/(4k)(1 - cos 2wt): mean and 2 f harmonic within 1e-4 of
    that closed form. At R = 1e-15 ohm (1e17 periods) one clear FeederConfigError. Bug caught:
    the period map's 1 - P lost to rounding (NaN, then a raw ValueError), lambda_0 of the wrong
    sign or scale."""
    model = bfv.with_parameters(coil_resistance=0.001)
    solution = periodic_supply_solution(model, 50.0, 100.0, "full_wave")
    mean, _, _ = _long_time_constant_closed_form(model, 100.0, 50.0)
    quarter = mean / 1.5 / 2.0                  # (U/w)^2 / (4k)
    h = np.abs(solution.force_harmonics)
    np.testing.assert_allclose(h[[0, 2]], [quarter, quarter], rtol=1e-4)
    assert h[1] < 1e-6 * h[2]
    amplitude = 100.0 / (2 * math.pi * 50.0)
    np.testing.assert_allclose(solution.flux_linkage_wb,
                               amplitude * np.sin(2 * math.pi * 50.0 * solution.time_s),
                               atol=1e-4 * amplitude)
    with pytest.raises(FeederConfigError, match=r"^coil_resistance=1e-15: L/R = 1\.86e\+15 s "
                                                r"is more than 1e\+08 supply periods; the "
                                                r"full-wave steady state, whose DC flux decays "
                                                r"over L/R, is not resolvable in double "
                                                r"precision$"):
        bfv.with_parameters(coil_resistance=1e-15).supply_steady_state(
            50.0, 100.0, waveform="full_wave")


@pytest.mark.parametrize("angle", [90.0, 150.0])
def test_a_thyristor_run_from_rest_matches_the_reference(bfv, angle):
    """A thyristor fired at 90 deg (on a step boundary) and 150 deg (inside a step, into a
    voltage of U/2): the run from rest's gap, current and force over 0.1 s within 1e-5 of the
    reference's (measured: 2e-7 and below). A diode's firing at a zero of the voltage hides
    errors of its timing (second order); these do not. Bug caught: the firing fraction of the
    step wrong, the coil left off for the rest of its firing step (8 % of the force off at
    150 deg), a coil that never switches off between extinction and firing."""
    result = bfv.simulate(0.1, 10_000.0, 50.0, supply_voltage=MAINS, firing_angle_deg=angle)
    ref = Reference(bfv, 50.0, MAINS, firing_angle_deg=angle)
    t, y, _ = ref.run(0.1, t_eval_step=1e-4)      # the samples, and the extinctions between
    gap = np.interp(result.time, t, ref.gap(y[:3]))
    lam = np.interp(result.time, t, y[6])
    current = lam * (ref.ell + gap) / ref.k
    force = lam ** 2 / (2 * ref.k)
    assert np.max(np.abs(result.air_gap - gap)) < 1e-5 * bfv.params.air_gap
    assert np.max(np.abs(result.current - current)) < 1e-5 * current.max()
    assert np.max(np.abs(result.drive_force - force)) < 1e-5 * force.max()


@pytest.mark.parametrize("waveform", ["half_wave", "full_wave"])
def test_a_zero_voltage_supply_is_a_feeder_at_rest(bfv, waveform):
    """0 V (a voltage controller's command after a soft stop, at any firing angle): no
    current, no force, no power, the gap at its rest value. Bug: no conducting step left the
    energy integral a maximum over an empty array (ValueError: a line whose controller
    commanded 0 V lost its thread)."""
    rest_gap = bfv.params.air_gap
    for angle in (0.0, 90.0) if waveform == "half_wave" else (0.0,):  # (full wave: no thyristor)
        result = bfv.supply_steady_state(49.43, 0.0, waveform=waveform, firing_angle_deg=angle)
        assert (result.current_peak_a, result.force_peak_n, result.electrical_power_w,
                result.copper_loss_w, result.equivalent_magnet_force_n) == (0, 0, 0, 0, 0)
        assert result.min_air_gap_m == pytest.approx(rest_gap, rel=1e-12)
        assert not result.hammering
