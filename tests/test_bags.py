"""ROS 2 bags (feeder_model.files.bags): MCAP written by the mcap writer, read back with the MCAP
project's own reader and mcap_ros2's CDR decoder, compared sample by sample with the run."""

import re

import numpy as np
import pytest

import feeder_model
from feeder_model.files import bags

mcap_reader = pytest.importorskip("mcap.reader")
ros2_decoder = pytest.importorskip("mcap_ros2.decoder")


@pytest.fixture(scope="module")
def run():
    return feeder_model.load("bfv").simulate(0.05, 2000.0, 49.0, waveform="half_wave")


def read_bag(path):
    with open(path, "rb") as stream:
        reader = mcap_reader.make_reader(stream, decoder_factories=[ros2_decoder.DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
    return header, summary, metadata, messages


def test_bag_round_trip(run, tmp_path):
    """Every sample is one message on each topic, stamped with the simulation time (header and
    log time), the values those of the run (AccelStamped linear.z vertical, linear.y tangential,
    angular.z angular; WrenchStamped force.z, force.y, torque.z; every axis of both
    accelerations and the drive frequency compared). Catches swapped axes, a dropped first
    sample, stamps in s instead of ns, a lost sign, and the drive frequency carrying the
    force."""
    path = bags.write_mcap(run, tmp_path / "run.mcap", description={"waveform": "half_wave"})
    header, summary, metadata, messages = read_bag(path)
    assert header.profile == "ros2"
    assert set(messages) == {"/simulation/bowl_acceleration", "/simulation/base_acceleration",
                             "/simulation/floor_force", "/simulation/drive_force",
                             "/simulation/drive_frequency"}
    n = len(run.time)
    assert all(len(v) == n for v in messages.values())
    bowl = messages["/simulation/bowl_acceleration"]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in bowl])
    assert stamps == pytest.approx(run.time, abs=1e-9)
    assert [t for t, _ in bowl] == [round(t * 1e9) for t in run.time]
    a = run.acceleration
    assert [m.accel.linear.z for _, m in bowl] == a["bowl_vertical"].tolist()
    assert [m.accel.linear.y for _, m in bowl] == a["bowl_tangential"].tolist()
    assert [m.accel.angular.z for _, m in bowl] == a["bowl_angular"].tolist()
    base = messages["/simulation/base_acceleration"]
    assert [m.accel.linear.z for _, m in base] == a["base_vertical"].tolist()
    assert [m.accel.linear.y for _, m in base] == a["base_tangential"].tolist()
    assert [m.accel.angular.z for _, m in base] == a["base_angular"].tolist()
    floor = messages["/simulation/floor_force"]
    assert [m.wrench.force.z for _, m in floor] == run.floor_force["vertical"].tolist()
    assert [m.wrench.force.y for _, m in floor] == run.floor_force["tangential"].tolist()
    assert [m.wrench.torque.z for _, m in floor] == run.floor_force["torque"].tolist()
    assert [m.data for _, m in messages["/simulation/drive_force"]] == run.drive_force.tolist()
    # the commanded 49 Hz (hand), not the force nor another column
    assert [m.data for _, m in messages["/simulation/drive_frequency"]] == [49.0] * n
    assert bowl[0][1].header.frame_id == "feeder_base"
    # what rosbag2 needs: ros2msg schemas, cdr channels with offered_qos_profiles, ROS_DISTRO
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert "offered_qos_profiles" in channel.metadata
    names = {s.name: s for s in summary.schemas.values()}
    assert set(names) == {"geometry_msgs/msg/AccelStamped", "geometry_msgs/msg/WrenchStamped",
                          "std_msgs/msg/Float64"}
    assert all(s.encoding == "ros2msg" for s in names.values())
    text = names["geometry_msgs/msg/AccelStamped"].data.decode()
    assert re.findall(r"^MSG: (\S+)$", text, flags=re.M) == [
        "std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Accel",
        "geometry_msgs/Vector3"]
    assert metadata["rosbag2"] == {"ROS_DISTRO": "jazzy"}
    assert metadata["feeder_model"] == {"waveform": "half_wave"}
    assert summary.statistics.message_count == 5 * n


def fields(text):
    return [line.split("#")[0].split() for line in text.splitlines()
            if line.split("#")[0].strip()]


@pytest.mark.parametrize("name", sorted(bags.STANDARD_MSG))
def test_embedded_definitions_equal_installed_ros_msgs(name, monkeypatch):
    """The fallback .msg texts have the fields of the installed ROS 2 Jazzy definitions (the
    ros-jazzy-*-msgs wheels' share/), so a bag written without ROS decodes the same."""
    installed = bags.msg_text(name)
    if installed is bags.STANDARD_MSG[name]:
        pytest.skip("no ROS 2 share/ directory with the .msg files")
    assert fields(installed) == fields(bags.STANDARD_MSG[name])


def test_unwritable_path_is_one_line_error(run, tmp_path):
    with pytest.raises(feeder_model.SimulationError, match=r"^mcap='.*': cannot write"):
        bags.write_mcap(run, tmp_path / "missing" / "run.mcap")


def test_bag_of_a_swept_drive_carries_the_schedule(tmp_path):
    """A sweep 45 -> 50 Hz and 100 -> 200 N over 40 ms: /simulation/drive_frequency is
    45 + 125 t Hz at every sample (the schedule's straight line, by hand), the force channel
    the run's force, whose envelope is 100 + 2500 t N. Bugs caught: the frequency channel
    carrying the force (or the envelope), a frequency written once and held, stamps and
    values shifted by a sample."""
    run = feeder_model.load("bfv").simulate(
        0.04, 5000.0, schedule=[(0.0, 45.0, 100.0), (0.04, 50.0, 200.0)])
    path = bags.write_mcap(run, tmp_path / "sweep.mcap")
    _, _, _, messages = read_bag(path)
    frequency = messages["/simulation/drive_frequency"]
    t = np.array([stamp * 1e-9 for stamp, _ in frequency])
    assert t == pytest.approx(np.arange(201) / 5000.0, abs=1e-12)
    assert [m.data for _, m in frequency] == pytest.approx(45.0 + 125.0 * t, rel=1e-12)
    force = [m.data for _, m in messages["/simulation/drive_force"]]
    assert force == run.drive_force.tolist()
    assert np.all(np.abs(force) <= 100.0 + 2500.0 * t + 1e-9)
