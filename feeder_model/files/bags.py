"""ROS 2 bags of time-domain runs: MCAP files (rosbag2's default storage in Jazzy).

One message per sample on each topic, stamped (header and log time) with the simulation time
from 0, instantaneous signed values, SI:

==============================  ===========================  ===================================
topic                           type                         content
==============================  ===========================  ===================================
/simulation/bowl_acceleration   geometry_msgs/AccelStamped   ``accel.linear.z`` vertical,
/simulation/base_acceleration                                ``accel.linear.y`` tangential at the
                                                             sensor radius (m/s^2),
                                                             ``accel.angular.z`` angular (rad/s^2)
/simulation/floor_force         geometry_msgs/WrenchStamped  ``wrench.force.z`` vertical,
                                                             ``wrench.force.y`` tangential (N,
                                                             summed over the mounts),
                                                             ``wrench.torque.z`` (N m)
/simulation/drive_force         std_msgs/Float64             force of one magnet (N)
/simulation/drive_frequency     std_msgs/Float64             drive frequency (Hz)
==============================  ===========================  ===================================

(``namespace`` replaces the leading ``/``.) The container is written by the MCAP project's
Python writer (``mcap``) with the ``ros2`` profile, the messages CDR-encoded by
``mcap-ros2-support``'s encoder from ``ros2msg`` schemas: each type's ``.msg`` text followed by
its dependencies in the concatenated ``===``/``MSG:`` form that rosbag2 writes. The ``.msg``
files come from an installed ROS 2 (``<prefix>/share/<package>/msg``, e.g. the
``ros-jazzy-*-msgs`` wheels) or, failing that, the standard definitions below. Each channel has
the ``offered_qos_profiles`` entry the ros2 profile requires (empty: ``ros2 bag play`` then
offers its default QoS) and the file a ``rosbag2`` metadata record with ``ROS_DISTRO``
(read by ``ros2 bag info``), plus a ``feeder_model`` record describing the run.

The writer classes come from ``mcap`` and ``mcap_ros2``: install the extra ``mcap``
(``pip install feeder_model[mcap]``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from feeder_model.core.errors import SimulationError

ROS_DISTRO = "jazzy"

#: Standard definitions (comments stripped), used when no ROS 2 share/ directory has them.
STANDARD_MSG = {
    "geometry_msgs/AccelStamped": "std_msgs/Header header\nAccel accel\n",
    "geometry_msgs/Accel": "Vector3  linear\nVector3  angular\n",
    "geometry_msgs/WrenchStamped": "std_msgs/Header header\nWrench wrench\n",
    "geometry_msgs/Wrench": "Vector3  force\nVector3  torque\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Float64": "float64 data\n",
}
#: Dependencies of each type, in the order rosbag2 lists them.
DEPENDENCIES = {
    "geometry_msgs/AccelStamped": ("std_msgs/Header", "builtin_interfaces/Time",
                                   "geometry_msgs/Accel", "geometry_msgs/Vector3"),
    "geometry_msgs/WrenchStamped": ("std_msgs/Header", "builtin_interfaces/Time",
                                    "geometry_msgs/Wrench", "geometry_msgs/Vector3"),
    "std_msgs/Float64": (),
}
SEPARATOR = "=" * 80
TOPICS = {
    "simulation/bowl_acceleration": "geometry_msgs/msg/AccelStamped",
    "simulation/base_acceleration": "geometry_msgs/msg/AccelStamped",
    "simulation/floor_force": "geometry_msgs/msg/WrenchStamped",
    "simulation/drive_force": "std_msgs/msg/Float64",
    "simulation/drive_frequency": "std_msgs/msg/Float64",
}


def _share_dirs():
    """Where ROS 2 packages keep share/<package>: AMENT_PREFIX_PATH and this Python's prefix."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / "share" for p in prefixes]


def msg_text(name: str) -> str:
    """The ``.msg`` text of ``package/Type``: an installed file if found, else the standard one."""
    package, message = name.split("/")
    for share in _share_dirs():
        path = share / package / "msg" / f"{message}.msg"
        if path.is_file():
            try:
                return path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError):
                continue
    return STANDARD_MSG[name]


def schema_text(name: str) -> str:
    """The ros2msg schema of ``package/Type`` with its dependencies (rosbag2's layout)."""
    parts = [msg_text(name).rstrip("\n")]
    for dependency in DEPENDENCIES[name]:
        parts.append(f"{SEPARATOR}\nMSG: {dependency}\n{msg_text(dependency).rstrip()}")
    return "\n".join(parts) + "\n"


def _import_mcap():
    try:
        from mcap.writer import CompressionType, Writer
        from mcap_ros2._dynamic import serialize_dynamic
    except ImportError:
        raise SimulationError("mcap: writing ROS 2 bags needs the packages mcap and "
                              "mcap-ros2-support (pip install 'feeder_model[mcap]')") from None
    return Writer, CompressionType, serialize_dynamic


def write_mcap(result, path, frame_id: str = "feeder_base", namespace: str = "/",
               description: Optional[dict] = None,
               progress: Optional[Callable[[int, int], None]] = None) -> Path:
    """Write a :class:`~feeder_model.dynamics.time_domain.SimulationResult` as a ROS 2 bag (MCAP).

    Parameters
    ----------
    result : SimulationResult or TimeSignals
    path : str or path
        The ``.mcap`` file to write (replaced if it exists).
    frame_id : str
        ``header.frame_id`` of the stamped messages.
    namespace : str
        Prefix of the topics (``"/"`` gives ``/simulation/...``).
    description : dict, optional
        String entries of the ``feeder_model`` metadata record (e.g. the run's arguments).
    progress : callable, optional
        ``progress(samples_done, samples_total)`` every 4096 samples.

    Raises
    ------
    SimulationError
        If mcap is not installed or the file cannot be written.
    """
    Writer, CompressionType, serialize_dynamic = _import_mcap()
    path = Path(path)
    prefix = namespace.rstrip("/") + "/"
    try:
        stream = open(path, "wb")
    except OSError as exc:
        raise SimulationError(f"mcap={str(path)!r}: cannot write: {exc.strerror or exc}") from None
    with stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library=f"feeder_model, {_mcap_library()}")
        channels, encoders = {}, {}
        for topic, type_name in TOPICS.items():
            short = type_name.replace("/msg/", "/")
            text = schema_text(short)
            if type_name not in encoders:
                schema_id = writer.register_schema(type_name, "ros2msg", text.encode())
                encoders[type_name] = (schema_id, serialize_dynamic(type_name, text)[type_name])
            schema_id, encoder = encoders[type_name]
            channel = writer.register_channel(prefix + topic, "cdr", schema_id,
                                              metadata={"offered_qos_profiles": ""})
            channels[topic] = (channel, encoder)
        writer.add_metadata("rosbag2", {"ROS_DISTRO": ROS_DISTRO})
        if description:
            writer.add_metadata("feeder_model", {str(k): str(v) for k, v in description.items()})
        _write_messages(writer, channels, result, frame_id, progress)
        writer.finish()
    return path


def _mcap_library() -> str:
    try:
        from importlib.metadata import version
        return f"mcap-python/{version('mcap')}, mcap-ros2-support/{version('mcap-ros2-support')}"
    except Exception:  # noqa: BLE001 - metadata is decoration only
        return "mcap-python"


def _write_messages(writer, channels, result, frame_id, progress) -> None:
    time_ns = np.rint(np.asarray(result.time) * 1e9).astype(np.int64)
    acc, floor = result.acceleration, result.floor_force
    columns = {
        "bowl": (acc["bowl_tangential"], acc["bowl_vertical"], acc["bowl_angular"]),
        "base": (acc["base_tangential"], acc["base_vertical"], acc["base_angular"]),
        "floor": (floor["tangential"], floor["vertical"], floor["torque"]),
    }
    rows = {k: np.column_stack(v).tolist() for k, v in columns.items()}
    force = np.asarray(result.drive_force).tolist()
    frequency = np.asarray(result.drive_frequency).tolist()
    bowl_channel, bowl_encode = channels["simulation/bowl_acceleration"]
    base_channel, base_encode = channels["simulation/base_acceleration"]
    floor_channel, floor_encode = channels["simulation/floor_force"]
    force_channel, float_encode = channels["simulation/drive_force"]
    frequency_channel, _ = channels["simulation/drive_frequency"]
    # One message object per type, refilled for every sample.
    stamp = {"sec": 0, "nanosec": 0}
    header = {"stamp": stamp, "frame_id": frame_id}
    linear = {"x": 0.0, "y": 0.0, "z": 0.0}
    angular = {"x": 0.0, "y": 0.0, "z": 0.0}
    accel_msg = {"header": header, "accel": {"linear": linear, "angular": angular}}
    wrench_msg = {"header": header, "wrench": {"force": linear, "torque": angular}}
    scalar = {"data": 0.0}
    add = writer.add_message
    total = len(time_ns)
    for i, t in enumerate(time_ns.tolist()):
        stamp["sec"], stamp["nanosec"] = divmod(t, 1_000_000_000)
        for channel, encode, message, key in (
                (bowl_channel, bowl_encode, accel_msg, "bowl"),
                (base_channel, base_encode, accel_msg, "base"),
                (floor_channel, floor_encode, wrench_msg, "floor")):
            linear["y"], linear["z"], angular["z"] = rows[key][i]
            add(channel_id=channel, log_time=t, publish_time=t, sequence=i,
                data=encode(message))
        scalar["data"] = force[i]
        add(channel_id=force_channel, log_time=t, publish_time=t, sequence=i,
            data=float_encode(scalar))
        scalar["data"] = frequency[i]
        add(channel_id=frequency_channel, log_time=t, publish_time=t, sequence=i,
            data=float_encode(scalar))
        if progress is not None and (i + 1) % 4096 == 0:
            progress(i + 1, total)
    if progress is not None:
        progress(total, total)
