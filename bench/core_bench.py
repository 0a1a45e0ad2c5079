"""Core benchmarks: one prediction and a sweep, each against the baseline a user would write.

* Single prediction, modal basis cached (``model.predict``) against the naive approach that
  builds M, K, Q and solves the eigenproblem and the response on every call
  (:func:`naive_predict`).
* Sweep of many frequency points (``model.sweep``, every output) against python-control's
  ``frequency_response`` on the equivalent 6-state state-space model with the same modal
  damping (:func:`state_space_model`), and against a batched numpy direct solve of
  ``(K - w^2 M + i w C) q = F Q`` (:func:`direct_solve_sweep`).

Every comparison first asserts that both sides give the same numbers, then times them. The
functions take sizes as arguments so that ``tests/test_bench_smoke.py`` can run them tiny.
"""

from __future__ import annotations

import gc
import math
import time

import numpy as np
import scipy.linalg

import feeder_model
from feeder_model.core.matrices import (constraint_coefficient, excitation_per_newton, mass_matrix,
                                        stiffness_matrix)
from feeder_model.core.outputs import ACCELERATION_KEYS, FLOOR_FORCE_KEYS

TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------- baselines
def naive_predict(params, frequency_hz: float, magnet_force_n: float):
    """Everything from scratch, per call: M, K, Q, the eigenproblem, the modal sum, the outputs.

    Returns ``(response (4,) complex, acceleration (6,), floor_force (3,))`` in the order of
    :data:`~feeder_model.core.outputs.ACCELERATION_KEYS` and ``FLOOR_FORCE_KEYS``.
    """
    mass = mass_matrix(params)
    stiffness = stiffness_matrix(params)
    q_force = excitation_per_newton(params) * magnet_force_n
    eigenvalues, psi = scipy.linalg.eigh(stiffness, mass)  # M-orthonormal: modal masses 1
    omega = TWO_PI * frequency_hz
    w2 = omega * omega
    zeta = np.asarray(params.modal_damping, dtype=float)
    denominators = eigenvalues - w2 + 2j * zeta * np.sqrt(eigenvalues) * omega
    q = psi @ ((psi.T @ q_force) / denominators)
    a = constraint_coefficient(params)
    response = np.array([q[0], q[1], q[2], q[1] + a * (q[0] - q[2])])
    amplitude = np.abs(response)
    base_angular, bowl_angular = w2 * amplitude[1], w2 * amplitude[3]
    acceleration = np.array([w2 * amplitude[0], base_angular * params.base_sensor_radius_m,
                             base_angular, w2 * amplitude[2],
                             bowl_angular * params.bowl_sensor_radius_m, bowl_angular])
    horizontal = params.mount_count * params.mount_stiffness_horizontal
    floor_force = np.array([params.mount_count * params.mount_stiffness_vertical * amplitude[0],
                            horizontal * params.mount_radius * amplitude[1],
                            horizontal * params.mount_radius ** 2 * amplitude[1]])
    return response, acceleration, floor_force


def damping_matrix(model) -> np.ndarray:
    """``C = M Psi diag(2 zeta_j w_j / M_j) Psi^T M``: the damping matrix with the modal damping."""
    b = model.basis
    psi = b.mode_shapes[:3]
    return b.mass @ psi @ np.diag(2.0 * b.damping * b.omega_n / b.modal_masses) @ psi.T @ b.mass


def state_space_matrices(model, magnet_force_n: float):
    """``A, B, C, D`` of the 6-state model ``x = (q, q')``, outputs ``(zb, theta_b, zp, theta_p)``.

    ``M q'' + C q' + K q = F Q cos(w t)``; theta_p from the constraint (eq. 4).
    """
    b = model.basis
    m_inv = np.linalg.inv(b.mass)
    a_matrix = np.block([[np.zeros((3, 3)), np.eye(3)],
                         [-m_inv @ b.stiffness, -m_inv @ damping_matrix(model)]])
    b_matrix = np.concatenate([np.zeros(3), m_inv @ (b.excitation * magnet_force_n)])[:, None]
    c_matrix = np.zeros((4, 6))
    c_matrix[:3, :3] = np.eye(3)
    c_matrix[3, :3] = (b.constraint, 1.0, -b.constraint)
    return a_matrix, b_matrix, c_matrix, np.zeros((4, 1))


def state_space_model(model, magnet_force_n: float):
    """The python-control ``StateSpace`` of :func:`state_space_matrices`."""
    import control
    return control.ss(*state_space_matrices(model, magnet_force_n))


def outputs_from_response(model, frequency_hz, response):
    """What a user computes from complex coordinates: the same formulas as the model's docs."""
    omega = TWO_PI * np.asarray(frequency_hz, dtype=float)
    w2 = omega * omega
    amplitude = np.abs(response)
    p = model.params
    base_angular, bowl_angular = w2 * amplitude[1], w2 * amplitude[3]
    acceleration = {"base_vertical": w2 * amplitude[0],
                    "base_tangential": base_angular * p.base_sensor_radius_m,
                    "base_angular": base_angular,
                    "bowl_vertical": w2 * amplitude[2],
                    "bowl_tangential": bowl_angular * p.bowl_sensor_radius_m,
                    "bowl_angular": bowl_angular}
    horizontal = p.mount_count * p.mount_stiffness_horizontal
    floor_force = {"vertical": p.mount_count * p.mount_stiffness_vertical * amplitude[0],
                   "tangential": horizontal * p.mount_radius * amplitude[1],
                   "torque": horizontal * p.mount_radius ** 2 * amplitude[1]}
    return acceleration, floor_force


def control_sweep(system, model, frequency_hz):
    """python-control: ``frequency_response`` then the outputs with numpy."""
    import control
    response = control.frequency_response(system, TWO_PI * frequency_hz).complex[:, 0, :]
    acceleration, floor_force = outputs_from_response(model, frequency_hz, response)
    return response, acceleration, floor_force


def direct_solve_sweep(model, frequency_hz, magnet_force_n: float):
    """numpy: one batched complex 3x3 solve per point, ``(K - w^2 M + i w C) q = F Q``."""
    b = model.basis
    omega = TWO_PI * np.asarray(frequency_hz, dtype=float)
    dynamic = (b.stiffness[None] - (omega ** 2)[:, None, None] * b.mass[None]
               + 1j * omega[:, None, None] * damping_matrix(model)[None])
    rhs = np.broadcast_to((b.excitation * magnet_force_n)[:, None], (omega.size, 3, 1))
    q = np.linalg.solve(dynamic, rhs)[..., 0].T
    response = np.vstack([q, q[1] + b.constraint * (q[0] - q[2])])
    acceleration, floor_force = outputs_from_response(model, frequency_hz, response)
    return response, acceleration, floor_force


# ---------------------------------------------------------------------- agreement
def modal_term_scale(model, frequency_hz: float, magnet_force_n: float) -> np.ndarray:
    """Per coordinate, the size of the modal terms its response sums: ``F sum_j |g_kj / D_j|``.

    Rounding errors of a modal sum are relative to this, not to the sum: where terms cancel
    (zb of the BFT, theta_b near 0 Hz) the sum is small and its element-wise relative error
    large, in any implementation.
    """
    b = model.basis
    omega = TWO_PI * frequency_hz
    d = b.omega_n ** 2 - omega ** 2 + 2j * b.damping * b.omega_n * omega
    return magnet_force_n * (np.abs(b.modal_gain) @ (1.0 / np.abs(d)))


def check_predict_agreement(model, frequencies_hz, rtol: float = 1e-12) -> dict:
    """Assert ``model.predict`` equals :func:`naive_predict` to ``rtol``; the worst errors.

    Each complex coordinate, acceleration and floor force must agree to ``rtol`` times the size
    of the modal terms it comes from (:func:`modal_term_scale`; the same as relative to itself
    where they do not cancel). Returns that worst error and the worst plain element-wise
    relative error.
    """
    force = model.params.magnet_force
    g = model.geometry
    worst = {"relative_to_modal_terms": 0.0, "elementwise_relative": 0.0}
    for f in frequencies_hz:
        f = float(f)
        p = model.predict(f)
        response, acceleration, floor_force = naive_predict(model.params, f, force)
        scale = modal_term_scale(model, f, force)  # zb, theta_b, zp, theta_p
        w2 = (TWO_PI * f) ** 2
        scales = (
            scale,
            w2 * np.array([scale[0], g.base_sensor_radius * scale[1], scale[1], scale[2],
                           g.bowl_sensor_radius * scale[3], scale[3]]),
            np.array([g.vertical_mount_stiffness * scale[0],
                      g.tangential_mount_stiffness * scale[1],
                      g.torsional_mount_stiffness * scale[1]]))
        for ours, theirs, size in ((np.array(p.response), response, scales[0]),
                                   (np.array(p.acceleration), acceleration, scales[1]),
                                   (np.array(p.floor_force), floor_force, scales[2])):
            error = np.abs(ours - theirs) / size
            assert np.all(error <= rtol), (f, ours, theirs, error)
            worst["relative_to_modal_terms"] = max(worst["relative_to_modal_terms"],
                                                   float(error.max()))
            worst["elementwise_relative"] = max(worst["elementwise_relative"],
                                                float(np.max(np.abs(ours - theirs)
                                                             / np.abs(theirs))))
    return worst


def _worst_relative(sweep, response, acceleration, floor_force) -> float:
    pairs = [(sweep.response, response)]
    pairs += [(sweep.acceleration[k], acceleration[k]) for k in ACCELERATION_KEYS]
    pairs += [(sweep.floor_force[k], floor_force[k]) for k in FLOOR_FORCE_KEYS]
    return max(float(np.max(np.abs(ours - theirs) / np.abs(theirs))) for ours, theirs in pairs)


def check_sweep_agreement(model, frequencies_hz, rtol: float = 1e-9) -> dict:
    """Assert ``model.sweep`` equals python-control and the direct solve to ``rtol``, element-wise.

    Returns the worst relative error of each baseline.
    """
    force = model.params.magnet_force
    sweep = model.sweep(frequencies_hz)
    worst = {}
    for name, result in (("python_control",
                          control_sweep(state_space_model(model, force), model, frequencies_hz)),
                         ("numpy_direct_solve",
                          direct_solve_sweep(model, frequencies_hz, force))):
        response, acceleration, floor_force = result
        np.testing.assert_allclose(sweep.response, response, rtol=rtol, atol=0.0)
        for k in ACCELERATION_KEYS:
            np.testing.assert_allclose(sweep.acceleration[k], acceleration[k], rtol=rtol, atol=0.0)
        for k in FLOOR_FORCE_KEYS:
            np.testing.assert_allclose(sweep.floor_force[k], floor_force[k], rtol=rtol, atol=0.0)
        worst[name] = _worst_relative(sweep, response, acceleration, floor_force)
    return worst


# ---------------------------------------------------------------------- timing
def _percentiles(samples_ns) -> dict:
    a = np.sort(np.asarray(samples_ns, dtype=float))
    return {"median_us": float(np.median(a)) / 1e3, "p99_us": float(np.percentile(a, 99)) / 1e3,
            "mean_us": float(a.mean()) / 1e3, "samples": int(a.size)}


def time_calls(call, arguments, repeats: int) -> dict:
    """Time ``call(x)`` per call with ``perf_counter_ns``, cycling through ``arguments``.

    The figures include the timer's own cost (``timer_overhead_ns``, also reported).
    """
    clock = time.perf_counter_ns
    n = len(arguments)
    for x in arguments[:min(n, 200)]:  # warm up
        call(x)
    samples = [0] * repeats
    for i in range(repeats):
        x = arguments[i % n]
        t0 = clock()
        call(x)
        samples[i] = clock() - t0
    empty = [0] * min(repeats, 20000)
    for i in range(len(empty)):
        t0 = clock()
        empty[i] = clock() - t0
    result = _percentiles(samples)
    result["timer_overhead_ns"] = float(np.median(empty))
    return result


def bench_predict(model=None, repeats: int = 200_000, naive_repeats: int = 20_000,
                  check_points: int = 200) -> dict:
    """Section 1: ``model.predict`` against :func:`naive_predict`."""
    model = model or feeder_model.load("bfv")
    rng = np.random.default_rng(5)
    frequencies = [float(f) for f in rng.uniform(1.0, 200.0, 1000)]
    worst = check_predict_agreement(model, frequencies[:check_points])
    params, force = model.params, model.params.magnet_force
    cached = time_calls(model.predict, frequencies, repeats)
    naive = time_calls(lambda f: naive_predict(params, f, force), frequencies, naive_repeats)
    return {
        "what": "one prediction, every output (complex displacements, accelerations, floor "
                "forces), BFV, drive frequencies uniform in 1-200 Hz",
        "agreement_worst_error": worst, "agreement_rtol": 1e-12,
        "model_predict": cached, "naive_eigh_per_call": naive,
        "speedup_median": naive["median_us"] / cached["median_us"],
        "speedup_p99": naive["p99_us"] / cached["p99_us"],
        "targets": {"median_us_max": 5.0, "speedup_min": 10.0},
        "met": cached["median_us"] <= 5.0 and naive["median_us"] / cached["median_us"] >= 10.0,
    }


def _time_best(function, repeats: int) -> dict:
    """Wall time of ``function()``: median and best of ``repeats`` runs (results dropped)."""
    times = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - t0)
        del result
    times.sort()
    return {"median_s": times[len(times) // 2], "best_s": times[0], "runs": repeats}


def sweep_floor(points: int, repeats: int) -> dict:
    """The memory floor of a sweep: allocating and writing its outputs, nothing computed.

    A sweep returns 4 complex + 9 float arrays of ``points`` (17 doubles per point): here
    ``np.ones`` of that size, as 13 arrays.
    """
    def fill():
        return [np.ones(points, dtype=complex) for _ in range(4)] + [np.ones(points)
                                                                     for _ in range(9)]
    return _time_best(fill, repeats)


def bench_sweep(model=None, points: int = 1_000_000, repeats: int = 9,
                control_points: int = 100_000, control_repeats: int = 3,
                check_points: int = 2000) -> dict:
    """Section 2: ``model.sweep`` against python-control (and a numpy direct solve).

    python-control is timed on ``control_points`` points and scaled linearly to ``points``
    (it costs the same per point at every size: one 6x6 complex solve per point).
    """
    import control
    model = model or feeder_model.load("bfv")
    force = model.params.magnet_force
    check_f = np.geomspace(0.5, 500.0, check_points)
    worst = check_sweep_agreement(model, check_f)
    f = np.linspace(0.5, 200.0, points)
    ours = _time_best(lambda: model.sweep(f), repeats)
    ours_response = _time_best(lambda: model.response(f), repeats)
    floor = sweep_floor(points, repeats)
    system = state_space_model(model, force)
    fc = np.linspace(0.5, 200.0, control_points)
    theirs = _time_best(lambda: control_sweep(system, model, fc), control_repeats)
    direct = _time_best(lambda: direct_solve_sweep(model, fc, force), control_repeats)
    scale = points / control_points
    control_s = theirs["median_s"] * scale
    direct_s = direct["median_s"] * scale
    ours_s = ours["median_s"]
    return {
        "what": f"{points} drive frequencies, every output, BFV",
        "points": points,
        "agreement_worst_relative_error": worst, "agreement_rtol": 1e-9,
        "model_sweep": {**ours, "points_per_s": points / ours_s},
        "model_response_only": {**ours_response,
                                "points_per_s": points / ours_response["median_s"]},
        "memory_floor_alloc_and_write_outputs": {**floor,
                                                 "points_per_s": points / floor["median_s"]},
        "python_control": {**theirs, "timed_points": control_points, "scaled_s": control_s,
                           "points_per_s": control_points / theirs["median_s"],
                           "version": control.__version__},
        "numpy_direct_solve": {**direct, "timed_points": control_points, "scaled_s": direct_s,
                               "points_per_s": control_points / direct["median_s"]},
        "speedup_vs_python_control": control_s / ours_s,
        "speedup_vs_numpy_direct_solve": direct_s / ours_s,
        "fraction_of_memory_floor": floor["median_s"] / ours_s,
        "targets": {"speedup_vs_python_control_min": 100.0, "points_per_s_min": 5e6},
        "met": control_s / ours_s >= 100.0 and points / ours_s >= 5e6,
    }
