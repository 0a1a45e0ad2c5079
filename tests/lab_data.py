"""Lab data synthesized by the package's own time domain, for the identification tests.

* an impact series: half-sine hammer hits at random instants, integrated exactly by the
  modal integrator of :mod:`feeder_model.dynamics.time_domain` (the force as sampled, with
  its exact midpoints);
* a slow sweep: :meth:`FeederModel.simulate` with a linear frequency schedule.

Noise: independent Gaussian noise on every channel, a fraction of the channel's RMS.
Writers: CSV (``name [unit]`` header), UFF dataset 58 time records (pyuff) and the
package's own ROS 2 bag writer (:func:`feeder_model.files.bags.write_mcap`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from feeder_model.core.outputs import ACCELERATION_KEYS
from feeder_model.dynamics.time_domain import OUTPUT_ROWS, ModalIntegrator, TimeSignals

CHANNELS = ("base_vertical", "bowl_vertical", "base_tangential", "bowl_tangential")


def impact_series(model, duration_s=96.0, rate_hz=1000.0, hits=24, pulse_s=0.008,
                  peak_n=400.0, seed=1):
    """TimeSignals of hammer hits (half-sine pulses) at random instants, from rest."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s * rate_hz))
    spacing = duration_s / hits
    starts = (np.arange(hits) + rng.uniform(0.05, 0.45, hits)) * spacing
    amplitude = peak_n * rng.uniform(0.7, 1.3, hits)

    def force_at(t):
        f = np.zeros_like(t)
        for t0, a in zip(starts, amplitude):
            inside = (t >= t0) & (t <= t0 + pulse_s)
            f[inside] += a * np.sin(math.pi * (t[inside] - t0) / pulse_s)
        return f

    t = np.arange(n) / rate_hz
    force = force_at(t)
    mid = force_at(t - 0.5 / rate_hz)
    integrator = ModalIntegrator(model, rate_hz)
    parts = integrator.advance(mid[1:], force[1:])
    rows = np.concatenate([integrator.outputs(np.zeros((7, 1))), integrator.outputs(parts)],
                          axis=1)
    groups = {"displacement": {}, "velocity": {}, "acceleration": {}, "floor_force": {}}
    for (group, key), row in zip(OUTPUT_ROWS, rows):
        groups[group][key] = row
    zeros = np.zeros(n)
    return TimeSignals(time=t, drive_force=force, drive_frequency=zeros, drive_envelope=zeros,
                       **groups)


def slow_sweep(model, f0=4.0, f1=70.0, rate_hz_per_s=0.5, sample_rate=1000.0, force=325.0):
    """SimulationResult of a linear sine sweep of the magnet force from rest."""
    duration = (f1 - f0) / rate_hz_per_s
    return model.simulate(duration + 4.0, sample_rate,
                          schedule=[(0.0, f0, force), (duration, f1, force),
                                    (duration + 4.0, f1, 0.0)])


def with_noise(signals, fraction=0.01, seed=2):
    """A copy of the signals with Gaussian noise of ``fraction`` x RMS on the force and on every
    acceleration."""
    rng = np.random.default_rng(seed)

    def noisy(x):
        return x + fraction * np.sqrt(np.mean(x * x)) * rng.standard_normal(x.shape)

    acceleration = {k: noisy(signals.acceleration[k]) for k in ACCELERATION_KEYS}
    return TimeSignals(time=signals.time, displacement=signals.displacement,
                       velocity=signals.velocity, acceleration=acceleration,
                       floor_force=signals.floor_force, drive_force=noisy(signals.drive_force),
                       drive_frequency=signals.drive_frequency,
                       drive_envelope=signals.drive_envelope)


def write_csv(signals, path):
    columns = [("time [s]", signals.time), ("force [N]", signals.drive_force)]
    columns += [(f"{k} [m/s^2]", signals.acceleration[k]) for k in CHANNELS]
    with open(path, "w", encoding="utf-8") as stream:
        stream.write("# synthesized by tests/lab_data.py\n")
        stream.write(",".join(h for h, _ in columns) + "\n")
        np.savetxt(stream, np.column_stack([c for _, c in columns]), delimiter=",",
                   fmt="%.10g")
    return path


def write_uff_time(signals, path):
    """UFF dataset 58 time records: ``force`` (node 1, +Z) and the four accelerations."""
    import pyuff
    Path(path).unlink(missing_ok=True)  # pyuff adds to an existing file
    uff = pyuff.UFF(str(path))
    dt = float(signals.time[1] - signals.time[0])
    records = [("force", 1, 3, signals.drive_force, 13)]
    records += [(k, 2 + i, 3, signals.acceleration[k], 12) for i, k in enumerate(CHANNELS)]
    for name, node, direction, data, ordinate in records:
        uff.write_sets(pyuff.prepare_58(
            binary=0, id1=name, func_type=1, rsp_node=node, rsp_dir=direction, ref_node=1,
            ref_dir=3, data=np.asarray(data, dtype=float), x=np.asarray(signals.time),
            abscissa_spacing=1, abscissa_inc=dt, abscissa_spec_data_type=17, ordinate_spec_data_type=ordinate,
            orddenom_spec_data_type=0),
            mode="add")
    return path


def write_uff_frf(frequency, frfs, coherence, path):
    """UFF dataset 58 FRF records (function type 4) with coherence (type 6), reference node 1."""
    import pyuff
    Path(path).unlink(missing_ok=True)  # pyuff adds to an existing file
    uff = pyuff.UFF(str(path))
    df = float(frequency[1] - frequency[0])
    for i, (name, h) in enumerate(frfs.items()):
        for func_type, data in ((4, np.asarray(h, dtype=complex)),
                                (6, np.asarray(coherence[name], dtype=float))):
            uff.write_sets(pyuff.prepare_58(
                binary=0, id1=name, func_type=func_type, rsp_node=2 + i, rsp_dir=3,
                ref_node=1, ref_dir=3, data=data, x=np.asarray(frequency),
                abscissa_spacing=1, abscissa_inc=df, abscissa_spec_data_type=18,
                ordinate_spec_data_type=12, orddenom_spec_data_type=13), mode="add")
    return path
