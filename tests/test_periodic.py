"""Periodic steady state by harmonic superposition and settling time (feeder_model.dynamics.periodic),
against predict, the long-run simulation, statics and the simulated start-up."""

import math

import numpy as np
import pytest

import feeder_model
from feeder_model import SimulationError
from feeder_model.dynamics.periodic import periodic_steady_state, settling_time


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


#: A sample rate of a whole number of samples per 49 Hz period (400: 51 us a sample), so that
#: the steady state at the run's samples is one period of s.at repeated (s.at of the half
#: wave's 250 harmonics at every sample of a 3 s run took 3 s).
RATE_49 = 400 * 49.0


def bowl_vertical_deviation(s, run):
    """|a(t) - a_ss(t)| of the bowl vertical acceleration at the run's samples (m/s^2)."""
    period = s.at("acceleration", "bowl_vertical", run.time[:400])
    return np.abs(run.acceleration["bowl_vertical"] - np.resize(period, run.time.size))


def test_sine_steady_state_is_predict(bfv):
    """For the sine drive the only harmonic is n = 1 and its phasors are predict's response; the
    peaks over a cycle are predict's zero-to-peak amplitudes. Catches a harmonic summed at the
    wrong frequency or a factor 2 in the cosine series."""
    p = bfv.predict(49.0)
    s = periodic_steady_state(bfv, 49.0)
    assert s.harmonics["displacement"]["zp"][1] == pytest.approx(p.response[2], rel=1e-12)
    for key, value in p.accelerations.items():
        assert s.peak["acceleration"][key] == pytest.approx(value, rel=1e-6)
        assert s.rms["acceleration"][key] == pytest.approx(value / math.sqrt(2), rel=1e-12)
    assert s.peak["floor_force"]["vertical"] == pytest.approx(p.floor_forces["vertical"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("waveform", ["half_wave", "full_wave"])
def test_harmonic_superposition_equals_long_simulation(bfv, waveform):
    """After 12 s from rest the simulation is periodic and equals the superposition of the
    harmonics through the receptance, to 1e-5 of the peak, for every output group. Catches a
    harmonic with the wrong phase or frequency and the simulation of a waveform's mean."""
    s = periodic_steady_state(bfv, 49.0, waveform=waveform)
    run = bfv.simulate(12.0, 20_000.0, 49.0, waveform=waveform)
    tail = run.time > 11.9
    for group in ("displacement", "acceleration", "floor_force"):
        for key, signal in getattr(run, group).items():
            expected = s.at(group, key, run.time[tail])
            assert np.max(np.abs(signal[tail] - expected)) < 1e-5 * s.peak[group][key], key


def test_half_wave_static_part(bfv):
    """The mean magnet force F/4 is internal (base and bowl pulled together): the floor sees no
    mean force, and the mean gap is n_e F/4 over the springs' stiffness s = n_s k_s / cos^2 phi_z
    (statics, K q = Q F/4). Full wave: F/2."""
    p = bfv.params
    cos_z = math.cos(math.radians(p.spring_angle_deg))
    s_springs = p.spring_count * p.spring_stiffness / cos_z ** 2
    for waveform, mean_force in (("half_wave", 0.25), ("full_wave", 0.5)):
        s = periodic_steady_state(bfv, 49.0, waveform=waveform)
        assert abs(s.mean["floor_force"]["vertical"]) < 1e-9
        gap = s.mean["displacement"]["zb"] - s.mean["displacement"]["zp"]
        assert gap == pytest.approx(p.magnet_count * mean_force * 325.0 / s_springs, rel=1e-9)


def test_half_wave_rms_from_parseval(bfv):
    """The RMS of the force harmonics is the RMS of max(0, cos)^2 F: F sqrt(3/16) (int of cos^4
    over the half period). Catches a missing 1/2 of the n >= 1 terms."""
    s = periodic_steady_state(bfv, 49.0, waveform="half_wave")
    c = s.force_harmonics
    rms = math.sqrt(c[0] ** 2 + 0.5 * np.sum(c[1:] ** 2))
    assert rms == pytest.approx(325.0 * math.sqrt(3 / 16), rel=1e-7)


@pytest.mark.parametrize("waveform", ["half_wave", "full_wave"])
def test_rms_includes_the_mean(bfv, waveform):
    """Parseval with the DC term: the reported RMS of every output equals the RMS of the
    periodic signal itself (the mean of its square over one period, by quadrature on 1024
    equally spaced points of s.at, exact for the square of a series of order 499 < 1024 / 2;
    s.at is what test_harmonic_superposition_equals_long_simulation ties
    to the simulation), and for the bowl's displacement, whose mean is the static gap of
    test_half_wave_static_part, the mean's share is far above the tolerance.
    Bug caught: the RMS summed over n >= 1 only (the DC term dropped: only the sine, which has
    none, was checked), or the DC term halved like the harmonics."""
    s = periodic_steady_state(bfv, 49.0, waveform=waveform)
    t = np.arange(1024) / (1024 * 49.0)
    for group in ("displacement", "acceleration", "floor_force"):
        for key in s.rms[group]:
            signal = s.at(group, key, t)
            quadrature = math.sqrt(np.mean(signal ** 2))
            assert s.rms[group][key] == pytest.approx(quadrature, rel=1e-9, abs=1e-15), key
    zp = s.at("displacement", "zp", t)
    ac_only = math.sqrt(np.mean((zp - np.mean(zp)) ** 2))
    assert s.rms["displacement"]["zp"] > (1 + 1e-3) * ac_only


@pytest.mark.parametrize("waveform", ["sine", "half_wave", "full_wave"])
def test_settling_time_equals_simulated(bfv, waveform):
    """The settling time from the modal decay (closed form) equals the last time the simulated
    bowl vertical acceleration differs from the periodic steady state by more than 2 % of its
    peak, to one sample (51 us). Catches a decay rate other than zeta omega, a deviation taken
    from the wrong initial state, and a criterion on the envelope instead of the signal."""
    result = settling_time(bfv, 49.0, waveform=waveform)
    run = bfv.simulate(3.0, RATE_49, 49.0, waveform=waveform)
    s = periodic_steady_state(bfv, 49.0, waveform=waveform)
    dev = bowl_vertical_deviation(s, run)
    last = run.time[np.flatnonzero(dev > 0.02 * s.peak["acceleration"]["bowl_vertical"])[-1]]
    assert last <= result.settling_time_s <= last + 1 / RATE_49
    assert 0.5 < result.settling_time_s < 1.5   # e^{-2.33 t}: about 1 s for the BFV at 49 Hz


def test_settling_time_from_a_state_after_a_ramp(bfv):
    """From the simulated state at the end of a 0.5 s ramp, the modal decay gives the same
    settling time as the simulation itself."""
    run = bfv.simulate(3.0, RATE_49, 49.0, ramp_s=0.5)
    i = int(np.searchsorted(run.time, 0.5))
    state = ([run.displacement[k][i] for k in ("zb", "theta_b", "zp")],
             [run.velocity[k][i] for k in ("zb", "theta_b", "zp")])
    result = settling_time(bfv, 49.0, start_time_s=run.time[i], state=state)
    s = periodic_steady_state(bfv, 49.0)
    dev = bowl_vertical_deviation(s, run)
    last = run.time[np.flatnonzero(dev > 0.02 * s.peak["acceleration"]["bowl_vertical"])[-1]]
    assert last <= result.settling_time_s <= last + 1 / RATE_49


def test_zero_force_settles_never_from_a_deviation_and_at_once_from_rest(bfv):
    """With the drive off (0 N) the steady state is rest (peak 0) and a tolerance of 2 % of it
    is zero: a bowl released 0.1 mm from rest decays as e^{-zeta omega t} and never gets within
    it (settling time infinite), while a bowl already at rest is settled from the start.
    Bug caught: the zero-amplitude steady state returned start_time_s whatever the state (the
    CLI guarded it, the core did not), or the rest case reported as never settling."""
    released = settling_time(bfv, 49.0, magnet_force=0.0, start_time_s=0.3,
                             state=([0.0, 0.0, 1e-4], [0.0, 0.0, 0.0]))
    assert released.settling_time_s == math.inf
    assert released.steady_peak == 0.0
    # the bound of the deviation holds at tau = 0: |a_zp(0)| = |(M^-1 (-K q))_zp| (Newton)
    b = bfv.basis
    a0 = np.linalg.solve(b.mass, -b.stiffness @ np.array([0.0, 0.0, 1e-4]))[2]
    assert released.initial_deviation >= abs(a0) * (1 - 1e-9) > 0.0
    at_rest = settling_time(bfv, 49.0, magnet_force=0.0, start_time_s=0.3)
    assert at_rest.settling_time_s == 0.3
    assert at_rest.initial_deviation == 0.0
    assert at_rest.slowest_decay_rate == math.inf   # no mode contributes


def test_summary_lists_the_harmonics_of_at_least_a_thousandth_of_the_force(bfv):
    """half_wave's cosine series (mean 1/4, 4/(3 pi), 1/4, then 4 / (pi n (n^2 - 4)) for odd
    n): |c_n| >= 1e-3 for n = 0, 1, 2, 3, 5, 7, 9 (c_9 = 1.83e-3, c_11 = 9.8e-4), so those
    orders are the table; each entry is |X_n| and arg X_n in degrees of the phasor, the force
    column F c_n, the period 1 / f. For the sine drive the table is order 1 alone and its
    phase is predict's (the receptance's) phase. Bugs caught: the threshold on a force not
    divided by the peak force, > for >=, amplitude and phase swapped or the phase in rad,
    the period as f, the wrong force column."""
    f, force = 49.0, 325.0
    s = periodic_steady_state(bfv, f, waveform="half_wave")
    d = s.to_dict()
    assert d["harmonics"]["order"] == [0, 1, 2, 3, 5, 7, 9]
    assert d["period_s"] == pytest.approx(1 / 49.0, rel=1e-15)
    assert (d["frequency_hz"], d["magnet_force_n"], d["waveform"]) == (f, force, "half_wave")
    hand = ([0.25, 4 / (3 * math.pi), 0.25]
            + [4 / (math.pi * n * (n * n - 4)) for n in (3, 5, 7, 9)])
    signs = [1, 1, 1, 1, -1, 1, -1]   # -sin(n pi / 2) for odd n >= 3: +, -, +, -
    assert d["harmonics"]["force_n"] == pytest.approx(
        [force * s_ * c for s_, c in zip(signs, hand)], rel=1e-12)
    zp = s.harmonics["displacement"]["zp"]
    assert d["harmonics"]["displacement"]["zp"]["amplitude"] == pytest.approx(
        [abs(zp[n]) for n in (0, 1, 2, 3, 5, 7, 9)], rel=1e-12)
    assert d["peak"] is s.peak and d["rms"] is s.rms and d["mean"] is s.mean
    sine = periodic_steady_state(bfv, f).to_dict()
    p = bfv.predict(f)
    assert sine["harmonics"]["order"] == [1]
    assert sine["harmonics"]["displacement"]["zp"]["phase_deg"][0] == pytest.approx(
        math.degrees(np.angle(p.response[2])), abs=1e-9)
    assert sine["harmonics"]["acceleration"]["bowl_vertical"]["amplitude"][0] == pytest.approx(
        p.accelerations["bowl_vertical"], rel=1e-9)


def test_settling_summary_numbers_and_bad_tolerances(bfv):
    """From rest at 49 Hz every mode is excited: the slowest decay rate is the smallest
    zeta_j omega_j of Table 1's damping and the model's natural frequencies (mode 1:
    0.046 x 2 pi f_1), the steady peak is predict's bowl vertical amplitude, and a looser
    tolerance settles sooner. A tolerance outside (0, 1) is refused naming it. Bugs caught:
    the decay rate of the fastest mode, omega_d for omega_n, the steady peak of another
    output, tolerance limits moved or the check dropped."""
    result = settling_time(bfv, 49.0)
    zeta = np.array(bfv.params.modal_damping)
    omega = 2 * np.pi * np.array(bfv.natural_frequencies)
    assert result.slowest_decay_rate == pytest.approx(float(np.min(zeta * omega)), rel=1e-12)
    assert result.steady_peak == pytest.approx(bfv.predict(49.0).accelerations["bowl_vertical"],
                                               rel=1e-6)
    assert result.tolerance == 0.02
    loose = settling_time(bfv, 49.0, tolerance=0.2)
    assert loose.settling_time_s < result.settling_time_s
    assert loose.steady_peak == result.steady_peak
    for bad in (0.0, 1.0, -0.1, 1.5, "0.02", None):
        with pytest.raises(SimulationError) as info:
            settling_time(bfv, 49.0, tolerance=bad)
        assert str(info.value) == f"tolerance={bad!r}: must be within (0, 1)"


def test_the_cycle_is_the_harmonic_sum_over_one_period(bfv):
    """``time`` is one period in CYCLE_POINTS equal steps (0 .. T - T/4096) and ``cycle`` is
    every output on it, equal to the direct sum of s.at (the FFT against the explicit
    series); a series longer than the cycle gets at least 4 points a period of its highest
    harmonic. Bugs caught: the time scaled by f instead of 1/f, the cycle or the time left
    out, fewer points than harmonics."""
    s = periodic_steady_state(bfv, 49.0, waveform="half_wave")
    assert s.time.size == 4096
    assert s.time[1] - s.time[0] == pytest.approx(1 / (4096 * 49.0), rel=1e-12)
    assert s.time[-1] == pytest.approx((1 - 1 / 4096) / 49.0, rel=1e-12)
    for group, key in (("displacement", "zp"), ("acceleration", "bowl_vertical"),
                       ("floor_force", "vertical")):
        direct = s.at(group, key, s.time[::8])
        assert s.cycle[group][key][::8] == pytest.approx(direct, abs=1e-9 * s.peak[group][key])
    long = periodic_steady_state(bfv, 49.0, waveform="half_wave", max_order=1500)
    assert long.time.size >= 4 * 1501
    assert long.peak["acceleration"]["bowl_vertical"] == pytest.approx(
        s.peak["acceleration"]["bowl_vertical"], rel=1e-6)


def test_table_is_relative_to_the_peak_force_for_a_small_force(bfv):
    """The table keeps the harmonics of at least 1e-3 of the peak force whatever the force:
    at 0.5 N the half wave's orders are those at 325 N. Bug caught: the threshold on the
    force in newtons (a divisor floored at 1 N instead of at 1e-300)."""
    small = periodic_steady_state(bfv, 49.0, 0.5, waveform="half_wave")
    assert small.table_orders().tolist() == [0, 1, 2, 3, 5, 7, 9]


def test_settled_from_the_start_when_the_state_is_the_steady_state(bfv):
    """Started in the steady state itself (at 0.3 s) the bowl is settled at once; started
    0.01 % off it, the deviation's bound (sum_j 2 |r_j|, at most 1e-4 of the response) is
    inside the 2 % tolerance from the start: settled at 0.3 s too. Both report the
    tolerance, predict's peak and the slowest decay of the modes excited. A state given as
    column vectors is the same state. Bugs caught: the tolerance or the peak dropped from
    these early returns, the peak as threshold x tolerance, the state's shape not
    flattened."""
    s = periodic_steady_state(bfv, 49.0)
    peak = bfv.predict(49.0).accelerations["bowl_vertical"]
    q = np.array([s.at("displacement", k, 0.3) for k in ("zb", "theta_b", "zp")])
    v = np.array([s.at("velocity", k, 0.3) for k in ("zb", "theta_b", "zp")])
    exact = settling_time(bfv, 49.0, start_time_s=0.3, state=(q, v), steady=s)
    assert (exact.settling_time_s, exact.tolerance, exact.initial_deviation) == (0.3, 0.02, 0.0)
    assert exact.steady_peak == pytest.approx(peak, rel=1e-6)
    near = settling_time(bfv, 49.0, start_time_s=0.3, state=(q * (1 + 1e-4), v), steady=s)
    assert (near.settling_time_s, near.tolerance) == (0.3, 0.02)
    assert near.steady_peak == pytest.approx(peak, rel=1e-6)
    assert 0.0 < near.initial_deviation < 0.02 * peak
    zeta = np.array(bfv.params.modal_damping)
    omega = 2 * np.pi * np.array(bfv.natural_frequencies)
    assert near.slowest_decay_rate == pytest.approx(float(np.min(zeta * omega)), rel=1e-12)
    column = settling_time(bfv, 49.0, start_time_s=0.3, state=(q.reshape(3, 1) * (1 + 1e-4),
                                                              v.reshape(3, 1)), steady=s)
    assert column.initial_deviation == near.initial_deviation


def test_release_in_mode_3_decays_at_its_own_rate(bfv):
    """Drive off, bowl released from rest in the shape of mode 3 alone: the deviation is
    that mode's free decay, a(t) = -omega_3^2 eta(t), whose envelope bound at t = 0 is
    |a(0)| / sqrt(1 - zeta_3^2) with a(0) = -omega_3^2 q_zp (K phi = omega^2 M phi), decaying
    at zeta_3 omega_3 (modes 1 and 2 not excited); never settled within a tolerance of zero.
    Bugs caught: the bound's factor 2 changed, the decay rate of a mode that is not excited,
    the tolerance or the decay rate dropped from the zero-amplitude return."""
    b = bfv.basis
    shape = b.mode_shapes[:3, 2]
    q = 1e-4 * shape / abs(shape[2])          # bowl 0.1 mm up, in mode 3's shape
    result = settling_time(bfv, 49.0, magnet_force=0.0, state=(q, np.zeros(3)))
    zeta3, omega3 = bfv.params.modal_damping[2], 2 * np.pi * bfv.natural_frequencies[2]
    hand = omega3 ** 2 * 1e-4 / math.sqrt(1 - zeta3 ** 2)
    assert result.initial_deviation == pytest.approx(hand, rel=1e-9)
    assert result.slowest_decay_rate == pytest.approx(zeta3 * omega3, rel=1e-12)
    assert (result.settling_time_s, result.tolerance, result.steady_peak) == (math.inf, 0.02, 0.0)


def test_tight_tolerance_settling_equals_simulated(bfv):
    """0.01 % of the peak (sine, 49 Hz; the integrator's error at 400 samples a period is
    below 1e-7 of it): the modal decay's settling time, past 2 s (so the bound, at least the
    deviation, is still above the tolerance at 2 s and its end must be searched beyond), is
    the simulated one to a sample. From rest the deviation's bound at t = 0 is at least the
    deviation itself,
    |a(0) - a_ss(0)| with a(0) = (M^-1 Q F)_zp (rest: only the force accelerates).
    Bugs caught: the search for the bound's end stuck at a fixed 2 s (an endless loop), the
    initial deviation left out of the result."""
    result = settling_time(bfv, 49.0, tolerance=1e-4)
    run = bfv.simulate(6.0, RATE_49, 49.0)
    s = periodic_steady_state(bfv, 49.0)
    dev = bowl_vertical_deviation(s, run)
    last = run.time[np.flatnonzero(dev > 1e-4 * s.peak["acceleration"]["bowl_vertical"])[-1]]
    assert 2.0 < last < 5.5
    assert last <= result.settling_time_s <= last + 1 / RATE_49
    b = bfv.basis
    a0 = np.linalg.solve(b.mass, b.excitation * 325.0)[2]
    assert result.initial_deviation >= abs(a0 - s.at("acceleration", "bowl_vertical", 0.0))


def test_a_bound_above_the_tolerance_with_a_deviation_within_it_is_settled(bfv):
    """From the steady state plus a velocity dv = 1 mm/s in mode 3's shape (zp component 1)
    the deviation is that mode's free decay, by hand a(tau) = dv omega^2 / omega_d
    e^{-sigma tau} sin(omega_d tau + psi), |sin psi| = 2 zeta sqrt(1 - zeta^2) = 0.026: the
    bound is dv omega^2 / omega_d at tau = 0 but the deviation reaches only
    e^{-sigma tau*} of it, about 0.98, at its first peak a quarter period later. With the
    tolerance at 0.995 of the bound the bowl is settled from the start; at 0.95 it is not.
    Bugs caught: the branch for a bound above and a deviation within the tolerance (no grid
    point above it) crashing, or returning no tolerance, peak or decay rate."""
    b = bfv.basis
    s = periodic_steady_state(bfv, 49.0)
    peak = s.peak["acceleration"]["bowl_vertical"]
    q = np.array([s.at("displacement", k, 0.3) for k in ("zb", "theta_b", "zp")])
    v = np.array([s.at("velocity", k, 0.3) for k in ("zb", "theta_b", "zp")])
    shape = b.mode_shapes[:3, 2] / b.mode_shapes[2, 2]
    zeta3, omega3 = bfv.params.modal_damping[2], 2 * np.pi * bfv.natural_frequencies[2]
    bound = 1e-3 * omega3 / math.sqrt(1 - zeta3 ** 2)   # dv omega^2 / omega_d
    state = (q, v + 1e-3 * shape)
    within = settling_time(bfv, 49.0, tolerance=0.995 * bound / peak, start_time_s=0.3,
                           state=state, steady=s)
    assert within.initial_deviation == pytest.approx(bound, rel=1e-6)
    assert within.settling_time_s == 0.3
    assert within.tolerance == 0.995 * bound / peak
    assert within.steady_peak == pytest.approx(peak, rel=1e-12)
    assert within.slowest_decay_rate == pytest.approx(zeta3 * omega3, rel=1e-12)
    outside = settling_time(bfv, 49.0, tolerance=0.95 * bound / peak, start_time_s=0.3,
                            state=state, steady=s)
    assert 0.3 < outside.settling_time_s < 0.3 + 0.02
