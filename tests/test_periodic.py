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
    hand = [0.25, 4 / (3 * math.pi), 0.25] + [4 / (math.pi * n * (n * n - 4)) for n in (3, 5, 7, 9)]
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
