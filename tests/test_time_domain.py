"""Time domain (feeder_model.dynamics.time_domain): the modal recursion against an independent ODE solve
of M q'' + C q' + K q = Q u(t) (scipy's DOP853 on the 6-state first-order system, tight
tolerances, the continuous force), its order of convergence, the steady state of ``predict``,
the stepper's chunking, drive changes and model swaps, and the errors for bad runs."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import feeder_model
from feeder_model import SimulationError
from feeder_model.core.matrices import dependent_twist_map
from feeder_model.dynamics.time_domain import TimeStepper, sample_count, simulate

ACCEL_KEYS = ("base_vertical", "base_tangential", "base_angular",
              "bowl_vertical", "bowl_tangential", "bowl_angular")


@pytest.fixture(scope="module")
def bfv():
    return feeder_model.load("bfv")


def damping_matrix(model):
    """C = M Phi diag(2 zeta omega) Phi^T M, Phi mass-normalized (built here, not by the code)."""
    b = model.basis
    vectors = b.mode_shapes[:3]
    phi = vectors / np.sqrt(np.einsum("kj,kl,lj->j", vectors, b.mass, vectors))
    return b.mass @ phi @ np.diag(2.0 * b.damping * b.omega_n) @ phi.T @ b.mass


def ode_reference(model, force_of_t, times, max_step):
    """Independent solution: DOP853 with rtol 1e-11 on (q, q'), outputs from the ODE itself."""
    b = model.basis
    m, k, q_unit = b.mass, b.stiffness, b.excitation
    c = damping_matrix(model)
    m_inv = np.linalg.inv(m)

    def rhs(t, s):
        q, v = s[:3], s[3:]
        return np.concatenate((v, m_inv @ (q_unit * force_of_t(t) - c @ v - k @ q)))
    sol = solve_ivp(rhs, (0.0, times[-1]), np.zeros(6), t_eval=times, method="DOP853",
                    rtol=1e-11, atol=1e-15, max_step=max_step)
    assert sol.success
    q, v = sol.y[:3], sol.y[3:]
    force = np.array([force_of_t(t) for t in times])
    acc = m_inv @ (np.outer(q_unit, force) - c @ v - k @ q)
    twist = dependent_twist_map(b.constraint)
    q4, a4 = twist @ q, twist @ acc
    p = model.params
    rb, rp = p.base_sensor_radius_m, p.bowl_sensor_radius_m
    return {
        "zb": q4[0], "theta_b": q4[1], "zp": q4[2], "theta_p": q4[3],
        "base_vertical": a4[0], "base_tangential": rb * a4[1], "base_angular": a4[1],
        "bowl_vertical": a4[2], "bowl_tangential": rp * a4[3], "bowl_angular": a4[3],
        "floor_vertical": p.mount_count * p.mount_stiffness_vertical * q4[0],
        "floor_tangential": p.mount_count * p.mount_stiffness_horizontal * p.mount_radius * q4[1],
        "floor_torque": (p.mount_count * p.mount_stiffness_horizontal * p.mount_radius ** 2
                         * q4[1]),
    }


def worst_relative_error(result, ref):
    """Largest |sim - ref| / peak |ref| over every output."""
    sim = dict(result.displacement)
    sim.update(result.acceleration)
    sim.update({f"floor_{k}": v for k, v in result.floor_force.items()})
    return max(np.max(np.abs(sim[k] - ref[k])) / np.max(np.abs(ref[k])) for k in ref)


def continuous_force(waveform, frequency, force, ramp_s=0.0):
    """The force of one magnet as the issue defines it, written out independently."""
    def f(t):
        envelope = force * (min(1.0, t / ramp_s) if ramp_s > 0 else 1.0)
        c = math.cos(2 * math.pi * frequency * t)
        return envelope * {"sine": c, "half_wave": max(0.0, c) ** 2, "full_wave": c * c}[waveform]
    return f


@pytest.mark.parametrize("waveform,highest_harmonic", [("sine", 1), ("half_wave", 5),
                                                       ("full_wave", 2)])
def test_each_waveform_matches_ode_at_50_samples_per_period(bfv, waveform, highest_harmonic):
    """At 50 samples per period of the highest significant harmonic every output is within 1e-3
    of its peak of the ODE solution of the continuous force. Catches a wrong modal force b = Phi^T
    Q, a wrong hold weight, a sign of the damping, accelerations by differencing (they would
    lag), a wrong tangential radius or mount stiffness, and a waveform's formula."""
    f = 49.0
    rate = 50 * highest_harmonic * f
    result = simulate(bfv, 0.6, rate, f, waveform=waveform)
    ref = ode_reference(bfv, continuous_force(waveform, f, 325.0), result.time,
                        max_step=1 / (40 * highest_harmonic * f))
    assert worst_relative_error(result, ref) < 1e-3


def test_convergence_is_fourth_order_for_a_sine(bfv):
    """The piecewise-quadratic hold is exact but for the force's interpolation: the error falls
    as h^4 (measured rate 3.9-4.1). A first-order hold would give rate 2 and 1.3e-3 at 50
    samples a period; a bug in the recursion (e.g. a half-step shift) gives rate 1 or none."""
    f = 49.0
    errors = []
    rates = [1225.0, 2450.0, 4900.0]
    for rate in rates:
        result = simulate(bfv, 0.4, rate, f)
        ref = ode_reference(bfv, continuous_force("sine", f, 325.0), result.time,
                            max_step=1 / (60 * f))
        errors.append(np.max(np.abs(result.displacement["zp"] - ref["zp"]))
                      / np.max(np.abs(ref["zp"])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), (errors, orders)
    assert errors[1] < 1e-6   # 50 samples a period: far inside the 1e-3 of the issue


def test_ramp_matches_ode(bfv):
    """A 0.2 s soft start: the envelope F t / ramp_s, then F. Catches a ramp applied to the
    phase instead of the envelope, or one that ends at the wrong time."""
    f = 49.0
    result = simulate(bfv, 0.5, 50 * f, f, ramp_s=0.2)
    ref = ode_reference(bfv, continuous_force("sine", f, 325.0, ramp_s=0.2), result.time,
                        max_step=1 / (40 * f))
    assert worst_relative_error(result, ref) < 1e-3
    assert result.drive_envelope[result.time <= 0.2] == pytest.approx(
        325.0 * result.time[result.time <= 0.2] / 0.2, abs=1e-9)


def test_schedule_sweep_matches_ode(bfv):
    """A frequency sweep 40 -> 60 Hz with a force step, piecewise linear: the phase is the exact
    integral of the frequency (a phase f(t) t instead would double the chirp rate and fail)."""
    rows = [(0.0, 40.0, 200.0), (0.3, 52.0, 200.0), (0.31, 52.0, 325.0), (0.6, 60.0, 325.0)]

    def frequency(t):
        return np.interp(t, [r[0] for r in rows], [r[1] for r in rows])

    def force_of_t(t):
        # phase by numerical quadrature, independent of the code's closed form
        from scipy.integrate import quad
        knots = [0.0] + [r[0] for r in rows[1:] if r[0] < t] + [t]
        phase = sum(quad(frequency, a, b)[0] for a, b in zip(knots[:-1], knots[1:]))
        amplitude = np.interp(t, [r[0] for r in rows], [r[2] for r in rows])
        return amplitude * math.cos(2 * math.pi * phase)
    result = simulate(bfv, 0.6, 50 * 60.0, None, schedule=rows)
    ref = ode_reference(bfv, force_of_t, result.time, max_step=1 / (40 * 60.0))
    assert worst_relative_error(result, ref) < 1e-3
    assert result.drive_frequency[-1] == 60.0 and result.drive_envelope[0] == 200.0


@pytest.mark.parametrize("preset,frequency", [("bfv", 49.0), ("bft", 49.3)])
def test_long_sine_run_converges_to_predict(preset, frequency):
    """After 12 s (the slowest mode decays as e^{-zeta omega t} < 1e-9) every signal is
    Re(A e^{i omega t}) with A the complex amplitude of predict, to 1e-6 of its amplitude.
    Catches a phase reference other than F cos(omega t), a damping matrix that is not the modal
    one, and a sign error in any output."""
    model = feeder_model.load(preset)
    result = simulate(model, 12.0, 5000.0, frequency)
    p = model.predict(frequency)
    tail = result.time > 11.0
    omega = 2 * math.pi * frequency
    phasor = np.exp(1j * omega * result.time[tail])
    zb, theta_b, zp, theta_p = p.response
    g = model.geometry
    expected = {
        ("displacement", "zb"): zb, ("displacement", "theta_p"): theta_p,
        ("acceleration", "bowl_vertical"): -omega ** 2 * zp,
        ("acceleration", "bowl_tangential"): -omega ** 2 * theta_p * g.bowl_sensor_radius,
        ("acceleration", "base_tangential"): -omega ** 2 * theta_b * g.base_sensor_radius,
        ("floor_force", "vertical"): g.vertical_mount_stiffness * zb,
        ("floor_force", "torque"): g.torsional_mount_stiffness * theta_b,
    }
    for (group, key), amplitude in expected.items():
        sim = getattr(result, group)[key][tail]
        assert np.max(np.abs(sim - (amplitude * phasor).real)) < 1e-6 * abs(amplitude), key
    # the signed peaks over the last second are predict's zero-to-peak amplitudes
    assert np.max(np.abs(result.acceleration["bowl_vertical"][tail])) == pytest.approx(
        p.accelerations["bowl_vertical"], rel=1e-4)


def test_start_from_rest_first_sample(bfv):
    """Sample 0 is at rest with the force F cos 0 = F just applied: q = 0 and q'' = M^-1 Q F.
    Catches a run whose first sample is after one step, or a force applied a step late."""
    result = simulate(bfv, 0.01, 10_000.0, 49.0)
    assert result.time[0] == 0.0 and result.time[1] == pytest.approx(1e-4)
    assert result.displacement["zp"][0] == 0.0
    b = bfv.basis
    acc = np.linalg.solve(b.mass, b.excitation * 325.0)
    assert result.acceleration["bowl_vertical"][0] == pytest.approx(acc[2], rel=1e-12)
    assert result.drive_force[0] == 325.0


def test_stepper_chunks_equal_one_run(bfv):
    """Advancing in 10 ms chunks gives the same samples as one long advance (phase and state
    carried between chunks, to 1e-12): catches a phase restarting at 0 or a lost sample."""
    one = TimeStepper(bfv, 5000.0, 49.0, waveform="half_wave")
    whole = one.advance(1000)
    many = TimeStepper(bfv, 5000.0, 49.0, waveform="half_wave")
    parts = [many.advance(50) for _ in range(20)]
    joined = np.concatenate([c.acceleration["bowl_vertical"] for c in parts])
    peak = np.max(np.abs(whole.acceleration["bowl_vertical"]))
    assert np.max(np.abs(joined - whole.acceleration["bowl_vertical"])) < 1e-12 * peak
    assert np.concatenate([c.time for c in parts]) == pytest.approx(whole.time, abs=1e-12)
    assert many.time_s == pytest.approx(0.2)


def test_stepper_frequency_ramp_is_phase_continuous(bfv):
    """A chunk that ramps 49 -> 51 Hz: the phase is 2 pi (f0 t + (f1 - f0) t^2 / (2 T)), so the
    phase after the chunk is 2 pi (49 + 51) / 2 T. Catches a frequency jump at the chunk start."""
    stepper = TimeStepper(bfv, 10_000.0, 49.0)
    chunk = stepper.advance(1000, frequency_hz=51.0)
    expected_phase = 2 * math.pi * 50.0 * 0.1
    assert stepper.phase_rad == pytest.approx(math.fmod(expected_phase, 2 * math.pi), abs=1e-9)
    t = chunk.time
    phase = 2 * math.pi * (49.0 * t + 2.0 * t ** 2 / (2 * 0.1))
    assert chunk.drive_force == pytest.approx(325.0 * np.cos(phase), abs=1e-9)
    assert chunk.drive_frequency[-1] == 51.0


def test_set_model_keeps_physical_state(bfv):
    """Swapping the model keeps q and q' (not the modal coordinates, which differ between
    models); the next samples then follow the ODE of the new model from that state."""
    stepper = TimeStepper(bfv, 5000.0, 49.0)
    stepper.advance(500)
    q, v = stepper.state
    heavier = bfv.with_parameters(parts_mass=10.0)
    stepper.set_model(heavier)
    q2, v2 = stepper.state
    assert q2 == pytest.approx(q, rel=1e-12, abs=1e-18)
    assert v2 == pytest.approx(v, rel=1e-12, abs=1e-15)
    chunk = stepper.advance(500)
    # the new model's ODE from (q, v) at t = 0.1 s
    b = heavier.basis
    c = damping_matrix(heavier)
    m_inv = np.linalg.inv(b.mass)

    def rhs(t, s):
        return np.concatenate((s[3:], m_inv @ (b.excitation * 325.0 * math.cos(2 * math.pi * 49 * t)
                                               - c @ s[3:] - b.stiffness @ s[:3])))
    sol = solve_ivp(rhs, (0.1, chunk.time[-1]), np.concatenate((q, v)), t_eval=chunk.time,
                    method="DOP853", rtol=1e-11, atol=1e-15, max_step=1e-3)
    assert np.max(np.abs(chunk.displacement["zp"] - sol.y[2])) < 1e-6 * np.max(np.abs(sol.y[2]))


def test_sample_count_includes_both_ends():
    """10 s at 10 kHz is 100 001 samples, t = 0 ... 10 s (not 99 999 from float rounding)."""
    assert sample_count(10.0, 10_000.0) == 100_001
    assert sample_count(0.3, 10.0) == 4


@pytest.mark.parametrize("kwargs,start", [
    (dict(duration_s=0.0), "duration_s=0.0: must be positive"),
    (dict(duration_s=-1.0), "duration_s=-1.0: must be positive"),
    (dict(duration_s=float("nan")), "duration_s=nan"),
    (dict(sample_rate_hz=0.0), "sample_rate_hz=0.0: must be positive"),
    (dict(sample_rate_hz=90.0), "sample_rate_hz=90.0: below twice the highest significant "
                                "harmonic of the sine drive (49 Hz"),
    (dict(sample_rate_hz=400.0, waveform="half_wave"), "sample_rate_hz=400.0: below twice the "
                                                      "highest significant harmonic of the "
                                                      "half_wave drive (245 Hz"),
    (dict(waveform="square"), "waveform='square': unknown, expected one of sine, half_wave, "
                              "full_wave"),
    (dict(ramp_s=-0.1), "ramp_s=-0.1: must be within [0, 600] s"),
    (dict(duration_s=1e4, sample_rate_hz=1e4), "duration_s=10000.0, sample_rate_hz=10000.0: "
                                                "100000001 samples"),
])
def test_bad_runs_raise_one_simulation_error(bfv, kwargs, start):
    """Each bad argument is a SimulationError whose message starts with the argument."""
    args = dict(duration_s=1.0, sample_rate_hz=5000.0, frequency_hz=49.0)
    args.update(kwargs)
    with pytest.raises(SimulationError) as info:
        bfv.simulate(**args)
    assert str(info.value).startswith(start)
    assert "\n" not in str(info.value)


def test_schedule_with_frequency_is_ambiguous(bfv):
    with pytest.raises(SimulationError, match=r"^frequency_hz=49.0: give either"):
        bfv.simulate(1.0, 5000.0, 49.0, schedule=[(0.0, 49.0, 100.0)])


def test_time_domain_bench_runs_tiny():
    """bench/time_domain_bench.py on 0.2 s: lsim of the 6-state model agrees with simulate (to
    1e-3 of the peak, asserted inside) so the speed figure compares equal work. No timing."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "bench" / "time_domain_bench.py"
    if not path.is_file():
        pytest.skip("bench/ not in this tree")
    spec = importlib.util.spec_from_file_location("feeder_model_time_domain_bench", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    r = bench.bench_time_domain(duration_s=0.2, rate_hz=10_000.0, repeats=1, lsim_repeats=1)
    assert r["samples"] == 2001
    assert max(r["agreement_worst_relative_error"].values()) < 1e-3


def test_set_waveform_takes_the_new_force_at_once(bfv):
    """At rest at drive phase pi, a sine drive pushes -325 N; switched to the half wave before
    the first step, the force of the current sample is max(0, cos pi)^2 325 N = 0 (hand), and
    the next 400 samples follow the ODE of the half-wave force 325 max(0, cos(pi + w t))^2
    from rest (scipy, tight tolerances); switched to the full wave instead it pushes
    cos(pi)^2 325 = +325 N. Bug caught: ``set_waveform`` keeping the old waveform's force for the current sample (-325 N pushed through the first step: a kick the
    real drive never gave), or switching only from the next sample on."""
    stepper = TimeStepper(bfv, 5000.0, 49.0, magnet_force=325.0, phase_rad=math.pi)
    assert stepper.sample().drive_force[0] == pytest.approx(-325.0, rel=1e-12)
    stepper.set_waveform("half_wave")
    assert stepper.sample().drive_force[0] == pytest.approx(0.0, abs=1e-12)
    chunk = stepper.advance(400)
    omega = 2 * math.pi * 49.0

    def half_wave(t):
        return 325.0 * max(math.cos(math.pi + omega * t), 0.0) ** 2
    ref = ode_reference(bfv, half_wave, np.concatenate(([0.0], chunk.time)), 2e-5)
    peak = np.max(np.abs(ref["zp"]))
    assert np.max(np.abs(chunk.displacement["zp"] - ref["zp"][1:])) < 1e-5 * peak
    other = TimeStepper(bfv, 5000.0, 49.0, magnet_force=325.0, phase_rad=math.pi)
    other.set_waveform("full_wave")
    assert other.sample().drive_force[0] == pytest.approx(325.0, rel=1e-12)
