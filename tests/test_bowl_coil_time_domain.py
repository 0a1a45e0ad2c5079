"""The coil-driven time domain with a flexible bowl (issue 27: "under the half-wave drive in
the time domain the rim acceleration carries the bowl modes' frequencies").

References: the coil's periodic steady state (electromagnet/steady_state.py, a fixed point of
the gap solved in the frequency domain with every mode of the coupled model: an independent
path), and the rigid feeder's coil-driven run (the rigid limit of the coupled model).
"""

import numpy as np
import pytest

import feeder_model
from feeder_model.electromagnet.steady_state import periodic_supply_solution
from feeder_model.electromagnet.transient import SupplyStepper, modal_data

RATE_HZ = 5000.0
SUPPLY_HZ = 50.0


@pytest.fixture(scope="module")
def flexible():
    return feeder_model.load("bfv_flexible")


def _lines(signal: np.ndarray, seconds: float, rate: float = RATE_HZ) -> np.ndarray:
    """Amplitudes (zero-to-peak) of the supply's harmonics 0..8 over the last ``seconds``
    (a whole number of periods: no leakage between the lines)."""
    n = int(round(seconds * rate))
    spectrum = np.abs(np.fft.rfft(signal[-n:])) * 2.0 / n
    step = int(round(seconds * SUPPLY_HZ))
    return spectrum[0:9 * step:step]


def _steady_lines(model, gain_row: np.ndarray, supply_v: float) -> np.ndarray:
    """The same lines from the coil's periodic steady state: ``-(k w)^2 gain (1/D) F_k``."""
    solution = periodic_supply_solution(model, SUPPLY_HZ, supply_v)
    omega = 2.0 * np.pi * SUPPLY_HZ * np.arange(9)
    inverse = 1.0 / model.basis.modal_denominators(omega)
    return np.abs(-(omega ** 2) * (gain_row @ inverse.T) * solution.force_harmonics[:9])


@pytest.mark.slow
def test_the_rim_carries_the_bowl_mode_under_the_half_wave_supply(flexible):
    """Bug caught: the coil's time domain refusing a flexible bowl, or integrating the rigid
    three modes only (the rim then follows the support: no bowl-mode line), or closing the
    gap with the bowl's coordinates, or dropping the rim from the outputs.

    bfv_flexible on its half-wave 50 Hz supply, 2.5 s from rest (the slowest mode's decay time
    is 0.43 s), the last 1 s: the rim's vertical acceleration has lines at the harmonics; among
    100-200 Hz the rim's excess over the support is largest at 150 Hz, the harmonic nearest
    the bowl's umbrella mode (163 Hz), where the rim moves >10 times the support (the bowl
    mode amplifies it); each line within 1 % of the coil's periodic steady state."""
    supply = flexible.params.supply_voltage
    run = flexible.simulate(2.5, RATE_HZ, SUPPLY_HZ, supply_voltage=supply,
                            waveform="half_wave")
    assert run.first_contact_s is None
    rim = _lines(run.acceleration["rim_vertical"], 1.0)
    support = _lines(run.acceleration["bowl_vertical"], 1.0)
    excess = rim[2:5] / support[2:5]                    # 100, 150, 200 Hz
    bowl_mode = [f for f, kind in zip(flexible.basis.natural_frequencies_hz,
                                      flexible.basis.flexible.kinds) if kind == "bowl"][0]
    nearest = int(round(bowl_mode / SUPPLY_HZ))
    assert nearest == 3
    assert int(np.argmax(excess)) + 2 == nearest
    assert rim[nearest] > 10.0 * support[nearest]
    steady_rim = _steady_lines(flexible, flexible.basis.flexible.rim_gain[0], supply)
    steady_zp = _steady_lines(flexible, flexible.basis.modal_gain[2], supply)
    for k in (1, 2, 3):
        assert rim[k] == pytest.approx(steady_rim[k], rel=0.01), k
        assert support[k] == pytest.approx(steady_zp[k], rel=0.01), k


def test_a_stiff_bowl_gives_the_rigid_feeders_coil_run():
    """Bug caught: the coupled coil run drifting from the rigid one in the rigid limit (the
    bowl's mass counted twice, its coordinates closing the gap, the quasi-static modes' sign
    or scale wrong).

    bowl_youngs_modulus x 1000 (the bowl modes above 5 kHz: taken quasi-statically): every
    output of the coil-driven run equals the rigid bfv's within 1e-4 of its peak; the rim's
    vertical acceleration is the support's within 1e-3 (it keeps its quasi-static bending
    over the support, Gamma (f / f_bowl)^2 <= (100 / 5150)^2 = 4e-4 at the half-wave's
    100 Hz line: measured 1.3e-4, physics, not error). Both runs take the same RK4 step (the
    three feeder modes, 200 steps a period: error below 1e-6 of the amplitudes), so the
    tolerance measures the coupled model's own distance from the rigid one."""
    rigid = feeder_model.load("bfv")
    params = feeder_model.load("bfv_flexible").params
    stiff = feeder_model.FeederModel(params.replace(
        bowl_youngs_modulus=params.bowl_youngs_modulus * 1000.0))
    modes = modal_data(stiff)
    assert len(modes.b) == 3 and modes.dropped.size == 8
    supply = rigid.params.supply_voltage
    a = rigid.simulate(0.4, RATE_HZ, SUPPLY_HZ, supply_voltage=supply)
    b = stiff.simulate(0.4, RATE_HZ, SUPPLY_HZ, supply_voltage=supply)
    for group in ("displacement", "acceleration", "floor_force"):
        for key, ref in getattr(a, group).items():
            got = getattr(b, group)[key]
            assert np.max(np.abs(got - ref)) <= 1e-4 * np.max(np.abs(ref)), (group, key)
    for got, ref in ((b.current, a.current), (b.air_gap, a.air_gap)):
        assert np.max(np.abs(got - ref)) <= 1e-4 * np.max(np.abs(ref))
    vertical = a.acceleration["bowl_vertical"]
    assert np.max(np.abs(b.acceleration["rim_vertical"] - vertical)) \
        <= 1e-3 * np.max(np.abs(vertical))


def test_the_live_stepper_runs_the_flexible_feeder_as_the_run_from_rest(flexible):
    """Bug caught: SupplyStepper (feeder_sim_node's voltage drive) keeping the 7-entry state
    of three modes, or its chunks' outputs diverging from the run from rest.

    Chunks of 100 samples of a flexible feeder equal simulate's samples (same equations, same
    step) to 1e-9 of the peak, the rim included."""
    supply = flexible.params.supply_voltage
    run = flexible.simulate(0.1, RATE_HZ, SUPPLY_HZ, supply_voltage=supply)
    stepper = SupplyStepper(flexible, RATE_HZ, SUPPLY_HZ, supply)
    chunks = [stepper.advance(100) for _ in range(5)]
    rim = np.concatenate([c.acceleration["rim_vertical"] for c in chunks])
    ref = run.acceleration["rim_vertical"][1:501]
    assert np.max(np.abs(rim - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_the_integrated_modes_stop_at_the_band_and_the_validity_limit(flexible):
    """Bug caught: the step set by the bowl's 6 kHz mode (ten times the steps), or the
    modes above the band dropped without their static response.

    bfv_flexible: the modes up to min(2 kHz, the validity limit 1498 Hz) are integrated
    (8, 14, 52, 163, 1145 Hz), the other six quasi-statically; the integrated modes' and the
    dropped modes' static closure add up to the whole model's static gap closure per newton
    (Q^T K^-1 Q / n_e, from the coupled stiffness matrix: an independent reference)."""
    modes = modal_data(flexible)
    f = modes.omega_n / (2 * np.pi)
    assert f.max() < min(2000.0, flexible.validity_limit_hz)
    assert modes.kept.size == 5 and modes.dropped.size == 6
    from feeder_model.core.coupling import coupled_matrices
    from feeder_model.model_bowl import reduced_bowl_of
    _, stiffness, q, _ = coupled_matrices(flexible.params, reduced_bowl_of(flexible.params))
    static = q @ np.linalg.solve(stiffness, q) / flexible.params.magnet_count
    integrated = float(np.sum(modes.closure * modes.b / modes.omega_n ** 2))
    assert integrated + modes.static_closure == pytest.approx(static, rel=1e-9)


def test_the_cli_simulates_a_flexible_preset_by_voltage(capsys, tmp_path):
    """Bug caught: `feeder-model simulate ... --voltage` refusing a flexible preset, or its
    CSV without the rim's columns."""
    from feeder_model.cli import main
    path = tmp_path / "run.csv"
    assert main(["simulate", "bfv_flexible", "--frequency", "50", "--voltage", "300",
                 "--duration", "0.05", "--rate", "5000", "--csv", str(path)]) == 0
    header = path.read_text().splitlines()[0]
    assert "rim_vertical" in header and "current" in header
