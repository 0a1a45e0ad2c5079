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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


# ---------------------------------------------------------------- issue 17: the module's mutants
# Each test below names the one-line bug it catches; every reference is independent of the code
# (a Gauss-Legendre quadrature, scipy's DOP853 at rtol 1e-11, a closed form or a hand value).

def _hold_weights_by_quadrature(z):
    """int_0^1 exp(z (1 - s)) L(s) ds for the Lagrange basis of s = 0, 1/2, 1, by 40-point
    Gauss-Legendre: the integrand is entire, so for |z| <= 10 the rule is exact to rounding."""
    x, w = np.polynomial.legendre.leggauss(40)
    s, w = 0.5 * (x + 1.0), 0.5 * w
    kernel = np.exp(z * (1.0 - s)) * w
    return tuple(np.sum(kernel * basis) for basis in (2 * s * s - 3 * s + 1, 4 * s - 4 * s * s,
                                                      2 * s * s - s))


def test_quadratic_hold_weights_are_the_exact_integrals(bfv):
    """The weights of u(0), u(h/2), u(h) in int_0^1 exp(z (1 - s)) u(s h) ds, for z = p h of
    every mode of BFV at 40 Hz to 10 kHz (both branches: the series below |z| = 0.5, the closed
    form above) and on either side of the switch, against a quadrature of the integral. Bug
    caught: a wrong closed form (e^z - 2 instead of e^z - 1, (e^z - 1 + z) for J1, J2 times z^3
    or divided by z times 3) that only runs for |p h| >= 0.5, i.e. below ~650 Hz for BFV's
    52 Hz mode, where the 50-samples-a-period tests never go."""
    from feeder_model.dynamics.time_domain import _quadratic_hold_weights
    b = bfv.basis
    poles = -b.damping * b.omega_n + 1j * b.omega_n * np.sqrt(1.0 - b.damping ** 2)
    zs = [p / rate for p in poles for rate in (40.0, 80.0, 400.0, 650.0, 5000.0, 10_000.0)]
    zs += [0.499j, 0.501j, -0.02 + 0.4999j, -0.02 + 0.5001j, -0.3 + 2.0j, -1.0 + 0.0j]
    assert min(abs(z) for z in zs) < 0.05 and max(abs(z) for z in zs) > 2.0
    for z in zs:
        got = _quadratic_hold_weights(z)
        want = _hold_weights_by_quadrature(z)
        # the closed form cancels near |z| = 0.5: (e^z - 1 - z - z^2/2) / z^3 loses ~2 digits
        assert np.max(np.abs(np.array(got) - np.array(want))) < 1e-12, z
        # a constant force: the three weights sum to J0 = (e^z - 1) / z (hand integral)
        assert sum(got) == pytest.approx((np.exp(z) - 1.0) / z, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("rate", [80.0, 400.0])
def test_modal_integrator_from_rest_is_exact_for_a_quadratic_force(bfv, rate):
    """A force that is a quadratic in time, u = 325 N (t / 0.25 s)^2, is its own piecewise-
    quadratic interpolant, so the modal recursion from rest (a fresh ModalIntegrator, as
    tests/lab_data.py and the electromagnet use it) is exact at any step, even 80 or 400 samples
    a second where |p h| > 0.5 (the hold weights' closed form): every output matches DOP853 to
    1e-8 of its peak. Bugs caught: a fresh integrator without the zero force at sample 0 (None:
    a TypeError), and a wrong closed form of the hold weights."""
    from feeder_model.dynamics.time_domain import OUTPUT_ROWS, ModalIntegrator

    def force_of_t(t):
        return 325.0 * (t / 0.25) ** 2
    n = int(round(0.25 * rate))
    times = np.arange(1, n + 1) / rate
    integrator = ModalIntegrator(bfv, rate)
    parts = integrator.advance(force_of_t(times - 0.5 / rate), force_of_t(times))
    rows = dict(zip(OUTPUT_ROWS, integrator.outputs(parts)))
    ref = ode_reference(bfv, force_of_t, np.concatenate(([0.0], times)), max_step=2e-3)
    names = {"zb": ("displacement", "zb"), "zp": ("displacement", "zp"),
             "theta_p": ("displacement", "theta_p"),
             "bowl_vertical": ("acceleration", "bowl_vertical"),
             "base_tangential": ("acceleration", "base_tangential"),
             "floor_torque": ("floor_force", "torque")}
    for key, row in names.items():
        assert np.max(np.abs(rows[row] - ref[key][1:])) < 1e-8 * np.max(np.abs(ref[key])), key


def test_single_sample_advances_follow_the_ode(bfv):
    """A live feeder advanced one sample per call (250 calls at 5 kHz, 49 Hz, 325 N) follows the
    ODE of 325 cos(2 pi 49 t) from rest to 1e-5 of the peak (the hold's error at 100 samples a
    period is ~1e-7). Bug caught: advance(1) indexing a second sample that is not there
    (``n >= 1`` for ``n > 1``: IndexError), or the force history not carried between calls."""
    stepper = TimeStepper(bfv, 5000.0, 49.0)
    chunks = [stepper.advance(1) for _ in range(250)]
    time = np.concatenate([c.time for c in chunks])
    zp = np.concatenate([c.displacement["zp"] for c in chunks])
    assert time == pytest.approx(np.arange(1, 251) / 5000.0, abs=1e-15)
    ref = ode_reference(bfv, continuous_force("sine", 49.0, 325.0),
                        np.concatenate(([0.0], time)), max_step=1 / (40 * 49.0))
    assert np.max(np.abs(zp - ref["zp"][1:])) < 1e-5 * np.max(np.abs(ref["zp"]))


def test_advance_ramps_the_force_linearly_to_the_new_value(bfv):
    """advance(500, magnet_force=300) from 100 N at 5 kHz: the envelope is 100 + 200 t / 0.1 s
    (hand), the force that envelope times cos(2 pi 49 t), and zp follows the ODE of that force
    from rest to 1e-5 of its peak. Bug caught: the envelope going the wrong way
    (a0 - (a1 - a0) t / T: 100 N down to -100 N while the stepper then reports 300 N)."""
    stepper = TimeStepper(bfv, 5000.0, 49.0, magnet_force=100.0)
    chunk = stepper.advance(500, magnet_force=300.0)
    t = chunk.time
    envelope = 100.0 + 200.0 * t / 0.1
    assert chunk.drive_envelope == pytest.approx(envelope, abs=1e-9)
    assert chunk.drive_force == pytest.approx(envelope * np.cos(2 * math.pi * 49.0 * t), abs=1e-9)
    assert stepper.magnet_force_n == 300.0

    def force_of_t(s):
        return (100.0 + 2000.0 * s) * math.cos(2 * math.pi * 49.0 * s)
    ref = ode_reference(bfv, force_of_t, np.concatenate(([0.0], t)), max_step=1 / (40 * 49.0))
    zp = chunk.displacement["zp"]
    assert np.max(np.abs(zp - ref["zp"][1:])) < 1e-5 * np.max(np.abs(ref["zp"]))


def test_advance_program_takes_the_program_waveform_frequency_and_phase(bfv):
    """A sine stepper driven by a half-wave program sweeping 40 -> 50 Hz and 200 -> 300 N over
    0.1 s: after 250 samples (t = 0.05 s) the force is (200 + 1000 t) max(0, cos phi)^2 with
    phi = 2 pi (40 t + 50 t^2) (the exact phase integral, by hand), the stepper has the half
    wave, 45 Hz, 250 N and phase phi(0.05) mod 2 pi = pi / 4, and its current sample is at
    0.05 s with force 250 cos(pi/4)^2 = 125 N. Bugs caught: the waveform switch dropped
    (set_waveform(None)), the chunk's drive frequency lost (None), the stepper keeping the
    frequency of the sample before the last (44.98 Hz), the envelope of the last midpoint
    (249.9 N) or the phase of the first new sample."""
    from feeder_model.dynamics.waveforms import drive_program
    program = drive_program("half_wave", None, 0.0, 0.0,
                            schedule=[(0.0, 40.0, 200.0), (0.1, 50.0, 300.0)])
    stepper = TimeStepper(bfv, 5000.0, 40.0, magnet_force=200.0)
    chunk = stepper.advance_program(250, program)
    t = chunk.time
    phase = 2 * math.pi * (40.0 * t + 50.0 * t * t)
    envelope = 200.0 + 1000.0 * t
    assert chunk.drive_force == pytest.approx(envelope * np.maximum(np.cos(phase), 0.0) ** 2,
                                              abs=1e-9)
    assert chunk.drive_envelope == pytest.approx(envelope, abs=1e-9)
    assert chunk.drive_frequency == pytest.approx(40.0 + 100.0 * t, abs=1e-9)
    assert stepper.waveform == "half_wave"
    assert stepper.frequency_hz == pytest.approx(45.0, abs=1e-12)
    assert stepper.magnet_force_n == pytest.approx(250.0, abs=1e-9)
    assert stepper.phase_rad == pytest.approx(math.pi / 4, abs=1e-9)
    now = stepper.sample()
    assert now.time[0] == pytest.approx(0.05, abs=1e-15)
    assert now.drive_force[0] == pytest.approx(125.0, abs=1e-9)
    assert now.drive_frequency[0] == pytest.approx(45.0, abs=1e-12)
    assert now.drive_envelope[0] == pytest.approx(250.0, abs=1e-9)


def test_sample_is_the_current_sample(bfv):
    """At rest at t = 0 the current sample has the force F cos(phase) (hand: 325 cos 1 N); after
    advance(250) at 5 kHz it is at t = 0.05 s with the force 325 cos(1 + 2 pi 49 0.05) and the
    same displacement as the last advanced sample. Bug caught: sample() without its time."""
    stepper = TimeStepper(bfv, 5000.0, 49.0, phase_rad=1.0)
    first = stepper.sample()
    assert first.time[0] == 0.0 and len(first) == 1
    assert first.drive_force[0] == pytest.approx(325.0 * math.cos(1.0), rel=1e-12)
    assert first.displacement["zp"][0] == 0.0
    chunk = stepper.advance(250)
    now = stepper.sample()
    assert now.time[0] == pytest.approx(0.05, abs=1e-15)
    assert now.drive_force[0] == pytest.approx(325.0 * math.cos(1.0 + 2 * math.pi * 49 * 0.05),
                                               abs=1e-9)
    assert now.displacement["zp"][0] == chunk.displacement["zp"][-1]
    assert now.drive_frequency[0] == 49.0 and now.drive_envelope[0] == 325.0


def test_stepper_reports_the_model_in_force(bfv):
    """``model`` is the model given, then the one swapped in (parts mass 10 kg). Bug caught: the
    integrator not keeping its model (a front end reading ``stepper.model`` gets None)."""
    stepper = TimeStepper(bfv, 5000.0, 49.0)
    assert stepper.model is bfv
    heavier = bfv.with_parameters(parts_mass=10.0)
    stepper.set_model(heavier)
    assert stepper.model is heavier and stepper.model.params.parts_mass == 10.0


def test_peaks_from_a_start_time_and_after_the_end(bfv):
    """peaks() of a 10 ms run at 10 kHz, 49 Hz: from t = 0 the drive force's peak is F cos 0 =
    325 N (sample 0; no later sample reaches it); from 5 ms on, every peak is the ODE's over the
    samples at t >= 5 ms (DOP853); after the end, the last sample alone (drive force
    325 |cos(2 pi 49 0.01)|). Bugs caught: samples at exactly start_s left out (> for >=), the
    after-the-end fallback broken (None mask, or no sample kept: an empty max), the floor
    forces missing from the peaks."""
    result = simulate(bfv, 0.01, 10_000.0, 49.0)
    ref = ode_reference(bfv, continuous_force("sine", 49.0, 325.0), result.time,
                        max_step=1 / (40 * 49.0))
    assert result.peaks()["drive_force"] == 325.0
    later = result.time >= 0.005
    peaks = result.peaks(0.005)
    for group, key, name in [("displacement", "zp", "zp"), ("displacement", "zb", "zb"),
                             ("acceleration", "bowl_vertical", "bowl_vertical"),
                             ("floor_force", "vertical", "floor_vertical"),
                             ("floor_force", "torque", "floor_torque")]:
        want = np.max(np.abs(ref[name][later]))
        assert peaks[group][key] == pytest.approx(want, rel=1e-6), key
    assert set(peaks["floor_force"]) == {"vertical", "tangential", "torque"}
    end = result.peaks(1.0)
    assert end["drive_force"] == pytest.approx(325.0 * abs(math.cos(2 * math.pi * 49 * 0.01)),
                                               rel=1e-12)
    assert end["floor_force"]["vertical"] == pytest.approx(abs(ref["floor_vertical"][-1]),
                                                           rel=1e-6)
    assert end["displacement"]["zp"] == pytest.approx(abs(ref["zp"][-1]), rel=1e-6)


@pytest.mark.parametrize("kwargs,message", [
    (dict(sample_rate_hz=2e7), "sample_rate_hz=20000000.0: above 1e+07 Hz"),
    (dict(sample_rate_hz="fast"), "sample_rate_hz='fast': must be a number (Hz)"),
    (dict(sample_rate_hz=-5.0), "sample_rate_hz=-5.0: must be positive and finite (Hz)"),
    # cos: the drive frequency itself; 50 samples a period of 49 Hz = 2450 Hz
    (dict(sample_rate_hz=90.0), "sample_rate_hz=90.0: below twice the highest significant "
                                "harmonic of the sine drive (49 Hz, the drive frequency); use at "
                                "least 2450 Hz (50 samples a period) for 1e-3 accuracy"),
    # cos^2 = (1 + cos 2 phi) / 2: harmonic 2, 98 Hz; 50 samples a period = 4900 Hz
    (dict(sample_rate_hz=150.0, waveform="full_wave"),
     "sample_rate_hz=150.0: below twice the highest significant harmonic of the full_wave "
     "drive (98 Hz, harmonic 2 of 49 Hz); use at least 4900 Hz (50 samples a period) for 1e-3 "
     "accuracy"),
])
def test_sample_rate_refusals_name_the_unit_and_the_harmonic(bfv, kwargs, message):
    """The whole one-line message of each refused sample rate: the unit is Hz, and the Nyquist
    refusal names the harmonic that sets it. Bugs caught: a garbled unit ("HZ"), and the sine
    drive's limit called "harmonic 1 of 49 Hz" while the full wave's is called "the drive
    frequency" (the test for ``order == 1``)."""
    args = dict(duration_s=1.0, sample_rate_hz=5000.0, frequency_hz=49.0)
    args.update(kwargs)
    with pytest.raises(SimulationError) as info:
        simulate(bfv, **args)
    assert str(info.value) == message


@pytest.mark.parametrize("count", [2.5, True, "3", 0, -1, 20_000_001, np.float64(3.0)])
def test_bad_sample_counts_are_refused_and_lose_nothing(bfv, count):
    """advance and advance_program refuse a count that is not an integer in [1, 2e7] with one
    line, and the stepper stays where it was (t = 0), so a following advance(np.int64(3)) lands
    at 3 / 5000 s. Bug caught: the type test dropped (``and`` for ``or``): 2.5 would advance 2
    samples, True one, "3" a TypeError."""
    from feeder_model.dynamics.waveforms import drive_program
    stepper = TimeStepper(bfv, 5000.0, 49.0)
    message = f"n_samples={count!r}: must be an integer in [1, 20000000]"
    with pytest.raises(SimulationError) as info:
        stepper.advance(count)
    assert str(info.value) == message
    with pytest.raises(SimulationError) as info:
        stepper.advance_program(count, drive_program("sine", 49.0, 325.0))
    assert str(info.value) == message
    assert stepper.time_s == 0.0
    stepper.advance(np.int64(3))
    assert stepper.time_s == pytest.approx(3 / 5000.0, abs=1e-15)


def test_a_run_of_exactly_the_sample_limit_is_accepted(bfv, monkeypatch):
    """The limit is inclusive ("more than MAX_SAMPLES" is refused): with the limit lowered to 101,
    20 ms at 5 kHz (t = 0 ... 0.02 s, 101 samples) runs and 20.2 ms (102) is refused naming the
    count; a stepper advances 101 samples at once and refuses 102. Bug caught: ``>=`` for ``>``
    (a run or an advance of exactly the limit refused)."""
    import feeder_model.dynamics.time_domain as time_domain
    monkeypatch.setattr(time_domain, "MAX_SAMPLES", 101)
    assert len(simulate(bfv, 0.02, 5000.0, 49.0)) == 101
    with pytest.raises(SimulationError, match=r"^duration_s=0.0202, sample_rate_hz=5000.0: 102 "
                                              r"samples, more than 101;"):
        simulate(bfv, 0.0202, 5000.0, 49.0)
    stepper = TimeStepper(bfv, 5000.0, 49.0)
    assert len(stepper.advance(101)) == 101
    with pytest.raises(SimulationError, match=r"^n_samples=102: must be an integer in \[1, 101\]$"):
        stepper.advance(102)


def test_simulate_schedule_starts_on_its_first_row_and_keeps_its_settings(bfv):
    """A schedule sweeping 40 -> 50 Hz over 0.1 s at 200 N, run for 50 ms at 5 kHz: the drive
    frequency is 40 + 100 t Hz at every sample, sample 0 included (40 Hz, 200 N, force 200 N),
    zp follows the ODE of 200 cos(2 pi (40 t + 50 t^2)) to 1e-5 of its peak, and the result
    keeps its sample rate; a 20 ms soft start keeps its ramp_s and its envelope 325 t / 0.02 s.
    Bugs caught: the first sample's frequency taken at t = 1 s (50 Hz), the chunks' frequency
    lost (nan), the result's sample_rate_hz or ramp_s dropped (None)."""
    result = simulate(bfv, 0.05, 5000.0, None, schedule=[(0.0, 40.0, 200.0), (0.1, 50.0, 200.0)])
    t = result.time
    assert result.drive_frequency == pytest.approx(40.0 + 100.0 * t, abs=1e-9)
    assert result.drive_frequency[0] == 40.0 and result.drive_envelope[0] == 200.0
    assert result.drive_force[0] == 200.0
    assert result.sample_rate_hz == 5000.0 and result.ramp_s == 0.0

    def force_of_t(s):
        return 200.0 * math.cos(2 * math.pi * (40.0 * s + 50.0 * s * s))
    ref = ode_reference(bfv, force_of_t, t, max_step=1 / (40 * 50.0))
    assert np.max(np.abs(result.displacement["zp"] - ref["zp"])) < 1e-5 * np.max(np.abs(ref["zp"]))
    ramped = simulate(bfv, 0.03, 5000.0, 49.0, ramp_s=0.02)
    assert ramped.ramp_s == 0.02 and ramped.sample_rate_hz == 5000.0
    assert ramped.drive_envelope == pytest.approx(325.0 * np.minimum(ramped.time / 0.02, 1.0),
                                                  abs=1e-9)


@pytest.mark.parametrize("kwargs,message", [
    (dict(duration_s=2e6), "duration_s=2000000.0: above 1e+06 s"),
    (dict(duration_s=float(np.nextafter(1e6, np.inf))),
     f"duration_s={float(np.nextafter(1e6, np.inf))!r}: above 1e+06 s"),
    (dict(duration_s="long"), "duration_s='long': must be a number (s)"),
    (dict(duration_s=True), "duration_s=True: must be a number (s)"),
    (dict(sample_rate_hz=True), "sample_rate_hz=True: must be a number (Hz)"),
    (dict(sample_rate_hz=float(np.nextafter(1e7, np.inf))),
     f"sample_rate_hz={float(np.nextafter(1e7, np.inf))!r}: above 1e+07 Hz"),
    # exactly 1e6 s passes the duration check and is refused for its sample count instead
    (dict(duration_s=1e6, sample_rate_hz=100.0), "duration_s=1000000.0, sample_rate_hz=100.0: "
                                                 "100000001 samples, more than 20000000; shorten "
                                                 "the run or lower the rate"),
    (dict(sample_rate_hz=97.9), "sample_rate_hz=97.9: below twice the highest significant "
                                "harmonic of the sine drive (49 Hz, the drive frequency); use at "
                                "least 2450 Hz (50 samples a period) for 1e-3 accuracy"),
    (dict(magnet_force=-5.0), "magnet_force_n=-5.0: must be positive or 0 (drive off)"),
])
def test_duration_and_rate_limits_are_inclusive_and_named(bfv, kwargs, message):
    """Each bound of a run, on its edge: a duration above 1e6 s or a rate one ulp above 1e7 Hz
    is refused with its unit, exactly 1e6 s is not (it fails on its sample count), True is not
    a number, a rate just under twice the drive frequency is refused, and a negative magnet
    force is one SimulationError with the drive check's reason. Bugs caught: a wrong unit, a
    bound made exclusive or moved, a bool taken for 1, the drive check's message lost."""
    args = dict(duration_s=1.0, sample_rate_hz=5000.0, frequency_hz=49.0)
    args.update(kwargs)
    with pytest.raises(SimulationError) as info:
        simulate(bfv, **args)
    assert str(info.value) == message


def test_rate_and_force_at_their_limits_are_accepted(bfv):
    """The accepted edges: 1e7 Hz exactly (as float), an integer rate, a rate of exactly twice
    the drive frequency (98 Hz for 49 Hz: 50 ms is samples 0 ... 4), and an explicit magnet
    force (100 N: the force at t = 0 is 100 cos 0 = 100 N, not the model's 325 N). Bugs caught:
    ``>=`` for ``>`` in the rate or Nyquist checks, the magnet_force argument ignored."""
    from feeder_model.dynamics.time_domain import check_sample_rate
    assert check_sample_rate(1e7) == 1e7
    rate = check_sample_rate(np.int64(5000))
    assert rate == 5000.0 and type(rate) is float
    assert len(simulate(bfv, 0.05, 98.0, 49.0)) == 5
    result = simulate(bfv, 0.01, 5000.0, 49.0, magnet_force=100.0)
    assert result.drive_force[0] == 100.0 and np.all(result.drive_envelope == 100.0)


def test_stepper_refuses_a_drive_change_it_cannot_sample(bfv):
    """A stepper at 200 Hz driving 49 Hz refuses to ramp to 120 Hz (twice 120 Hz is above its
    rate: the check uses the higher of the two frequencies) and a negative frequency, and stays
    at t = 0 and 49 Hz. Bugs caught: the Nyquist check on the lower end of the ramp, or on the
    old frequency only; the new frequency not checked."""
    from feeder_model.core.errors import DriveCommandError
    stepper = TimeStepper(bfv, 200.0, 49.0)
    with pytest.raises(SimulationError) as info:
        stepper.advance(10, frequency_hz=120.0)
    assert str(info.value).startswith("sample_rate_hz=200.0: below twice the highest "
                                      "significant harmonic of the sine drive (120 Hz,")
    with pytest.raises(DriveCommandError, match=r"^frequency_hz=-3.0: must be positive"):
        stepper.advance(10, frequency_hz=-3.0)
    with pytest.raises(DriveCommandError, match=r"^magnet_force_n=-1.0: must be positive"):
        stepper.advance(10, magnet_force=-1.0)
    assert stepper.time_s == 0.0 and stepper.frequency_hz == 49.0
    assert stepper.magnet_force_n == 325.0


def test_progress_is_reported_after_each_chunk(bfv):
    """A run of 2 s at 10 kHz (20 001 samples, more than one chunk) calls progress with the
    samples done after each chunk and the total: (1 + CHUNK, 20001), then (20001, 20001).
    Bugs caught: progress not called, called with a wrong count or total, or a chunk lost."""
    from feeder_model.dynamics.time_domain import CHUNK
    assert CHUNK < 20_000
    calls = []
    result = simulate(bfv, 2.0, 10_000.0, 49.0, progress=lambda done, total: calls.append(
        (done, total)))
    assert calls == [(1 + CHUNK, 20_001), (20_001, 20_001)]
    assert len(result) == 20_001 and result.time[-1] == 2.0
