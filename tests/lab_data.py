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


IMU_SCHEMA = "\n".join([
    "std_msgs/Header header", "geometry_msgs/Quaternion orientation",
    "float64[9] orientation_covariance", "geometry_msgs/Vector3 angular_velocity",
    "float64[9] angular_velocity_covariance", "geometry_msgs/Vector3 linear_acceleration",
    "float64[9] linear_acceleration_covariance",
    "=" * 80, "MSG: std_msgs/Header", "builtin_interfaces/Time stamp", "string frame_id",
    "=" * 80, "MSG: builtin_interfaces/Time", "int32 sec", "uint32 nanosec",
    "=" * 80, "MSG: geometry_msgs/Quaternion", "float64 x", "float64 y", "float64 z",
    "float64 w",
    "=" * 80, "MSG: geometry_msgs/Vector3", "float64 x", "float64 y", "float64 z", ""])


def write_imu_bag(signals, path):
    """A bag as a lab's ROS graph records it: sensor_msgs/Imu on /sensor/bowl_imu (bowl
    vertical on linear_acceleration.z, tangential on .x) and the force on /drive/force
    (std_msgs/Float64, log time only), one message a sample."""
    from mcap_ros2.writer import Writer
    with open(path, "wb") as stream:
        writer = Writer(stream)
        imu = writer.register_msgdef("sensor_msgs/msg/Imu", IMU_SCHEMA)
        scalar = writer.register_msgdef("std_msgs/msg/Float64", "float64 data\n")
        zeros9 = [0.0] * 9
        for t, f, z, x in zip(signals.time.tolist(), signals.drive_force.tolist(),
                              signals.acceleration["bowl_vertical"].tolist(),
                              signals.acceleration["bowl_tangential"].tolist()):
            ns = int(round(t * 1e9))
            sec, nanosec = divmod(ns, 1_000_000_000)
            writer.write_message("/sensor/bowl_imu", imu, {
                "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": "bowl"},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                "orientation_covariance": zeros9,
                "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0},
                "angular_velocity_covariance": zeros9,
                "linear_acceleration": {"x": x, "y": 0.0, "z": z},
                "linear_acceleration_covariance": zeros9}, log_time=ns, publish_time=ns)
            writer.write_message("/drive/force", scalar, {"data": f}, log_time=ns,
                                 publish_time=ns)
        writer.finish()
    return path
