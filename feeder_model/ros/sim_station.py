"""The feeding station in ``feeder_sim_node``: its parameters and topics.

With a ``station`` mapping in its ``feeder_sim_node`` section (ROS parameters
``station.track_length``, ...; :class:`~feeder_model.station.settings.StationSettings`), the
virtual feeder feeds a station, one measurement period per tick
(:class:`~feeder_model.plant.station_feeder.StationFeeder`: the parts move at the vibration
the feeder runs at, noise-free; the sim's parts mass is the bowl's parts x
``station.part_mass``). ``parts_mass_rate`` must then be 0.

The sensors' places are the track-control keys of the ``feeder_controller_node`` section of
the sim's params files (``sensor_position_parts``, ``sensor_min_parts``,
``sensor_max_parts``, resolved for ``NS/feeder_controller_node``), where the controller reads
them: pass the sim the file the controller gets (one file serves the CLI and the three nodes,
``config/station_example.yaml``).

Topics (relative to the namespace; reliable, volatile):

* ``station/track_sensor`` (std_msgs/Bool; with ``min_max`` the min sensor),
  ``station/track_sensor_max`` (std_msgs/Bool, ``min_max`` only) and
  ``station/machine_starved`` (std_msgs/Bool): on every change, seen at the tick it happens
  in (``1 / measurement_rate`` of feeder time), and every ``station.sample_period_s`` of
  feeder time, as a PLC bridge publishes a sensor input: a late subscriber knows the state
  within a period.
* ``station/queue_length`` (std_msgs/UInt32: parts standing at the pick point),
  ``station/parts_on_track`` (std_msgs/UInt32: every part between the tooling's exit and the
  pick point, moving ones included), ``station/parts_in_bowl`` (std_msgs/UInt32),
  ``station/parts_added`` (std_msgs/UInt64: by the hopper so far) and
  ``station/parts_delivered`` (std_msgs/UInt64: taken by the machine so far): every
  ``station.sample_period_s`` of feeder time, all five in one tick.
* ``station/counts`` (std_msgs/UInt64MultiArray): the same counts, the hopper's and the
  machine's waiting (1) as one snapshot (:data:`SNAPSHOT_FIELDS`, in the layout's label), published first in that tick:
  ``station.initial_parts + parts_added = parts_delivered + parts_in_bowl + parts_on_track``
  holds in every message, whatever a subscriber missed (separate topics may be matched or
  lost separately).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Sequence

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from feeder_model.plant.station_feeder import StationFeeder
from feeder_model.core.errors import FeederConfigError
from feeder_model.files.config_files import read_yaml, resolve_node_parameters
from feeder_model.station.settings import (CONTROLLER_SECTION, STATION_PREFIX, StationSettings,
                                           from_sections, station_settings)

#: The station's publishers: reliable, volatile, the last 100 kept (a subscriber that falls
#: behind by a few seconds of feeder time loses no snapshot).
STATION_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST)
#: A sensor topic's subscriber: reliable, volatile, depth 10 (rclpy's default publisher and a
#: PLC bridge's are compatible with it).
SENSOR_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST)
#: Sensor name (:data:`~feeder_model.station.track_control.SENSORS`) -> topic.
SENSOR_TOPICS = {"single": "station/track_sensor", "min": "station/track_sensor",
                 "max": "station/track_sensor_max"}
#: The periodic counts, in the order they are published (one snapshot per period).
COUNT_TOPICS = ("station/queue_length", "station/parts_on_track", "station/parts_in_bowl",
                "station/parts_added", "station/parts_delivered")
STARVED_TOPIC = "station/machine_starved"
SNAPSHOT_TOPIC = "station/counts"
#: The fields of a ``station/counts`` message, in order.
SNAPSHOT_FIELDS = ("queue_length", "parts_on_track", "parts_in_bowl", "parts_added",
                   "parts_delivered", "parts_in_hopper", "machine_starved")


def declare_station(node) -> dict:
    """Declare the ``station.*`` parameters if the node is given any (read-only).

    Returns
    -------
    dict
        Dotted name -> value (``station.track_length``: 0.5, ...), every field of
        :class:`~feeder_model.station.settings.StationSettings`; empty without a station.

    Raises
    ------
    FeederConfigError
        For an unknown ``station.*`` key (with the closest known one), a wrong type or a bad
        value, one line, before anything is declared.
    """
    given = {name: p.value for name, p in node._parameter_overrides.items()
             if name.startswith(STATION_PREFIX)}
    if not given:
        return {}
    station_settings(given)          # every bad key or value, one line
    values = {}
    for f in dataclasses.fields(StationSettings):
        name = STATION_PREFIX + f.name
        node.declare_parameter(name, f.default, ParameterDescriptor(
            dynamic_typing=True, read_only=True,
            description="the feeding station (docs/station.md); read at start-up"))
        values[name] = node.get_parameter(name).value
    return values


def controller_section(files: Sequence[str], namespace: str) -> dict:
    """The parameters ``NAMESPACE/feeder_controller_node`` gets from the params files (files
    in order, later wins)."""
    fqn = namespace.rstrip("/") + "/" + CONTROLLER_SECTION
    merged = {}
    for path in files:
        merged.update(resolve_node_parameters(read_yaml(Path(path)), fqn))
    return merged


class SimStation:
    """The station of one ``feeder_sim_node`` and its topics (see the module).

    Parameters
    ----------
    node : rclpy.node.Node
        The sim node.
    files : sequence of str
        Its params files (for the controller's track-control keys).
    model : FeederModel
        The feeder (the prediction node's).
    station_values : dict
        :func:`declare_station`'s values.
    settings : SimSettings
        The sim's settings (its ``seed``; ``parts_mass_rate`` must be 0: the bowl's parts
        set the parts mass).

    Raises
    ------
    FeederConfigError
        One line for a bad setting of the station, the track control or the drive.
    """

    def __init__(self, node, files: Sequence[str], model, station_values: dict, settings):
        from std_msgs.msg import Bool, MultiArrayDimension, UInt32, UInt64, UInt64MultiArray
        if settings.parts_mass_rate > 0.0:
            raise FeederConfigError(
                f"parts_mass_rate={settings.parts_mass_rate!r}: must be 0 with a station (the "
                "bowl's parts set the parts mass: station.initial_parts x station.part_mass)")
        config = from_sections(model.params, station_values,
                               controller_section(files, node.get_namespace()),
                               ", ".join(files))
        st = config.station
        self.feeder = StationFeeder(config, model, settings.seed)
        self.model = self.feeder.model
        self.station = self.feeder.station
        self.period_s = st.sample_period_s
        self._next_publish_s = 0.0
        self._bool = Bool
        self._sensor_pubs = {name: node.create_publisher(Bool, SENSOR_TOPICS[name], STATION_QOS)
                             for name in self.station.slots}
        self._starved_pub = node.create_publisher(Bool, STARVED_TOPIC, STATION_QOS)
        types = (UInt32, UInt32, UInt32, UInt64, UInt64)
        self._count_pubs = [(node.create_publisher(kind, topic, STATION_QOS), kind)
                            for topic, kind in zip(COUNT_TOPICS, types)]
        self._snapshot = UInt64MultiArray()
        self._snapshot.layout.dim = [MultiArrayDimension(
            label=",".join(SNAPSHOT_FIELDS), size=len(SNAPSHOT_FIELDS),
            stride=len(SNAPSHOT_FIELDS))]
        self._snapshot_pub = node.create_publisher(UInt64MultiArray, SNAPSHOT_TOPIC,
                                                   STATION_QOS)
        self._published: dict = {}
        slots = ", ".join(f"{name} at {slot}" for name, slot in self.station.slots.items())
        node.get_logger().info(
            f"station: {st.initial_parts} parts in the bowl ({self.model.params.parts_mass:g} "
            f"kg), track {st.track_length:g} m ({st.capacity_parts} parts), machine every "
            f"{st.machine_cycle_s:g} s, sensors: {slots or 'none (track_control off)'}")

    def step(self, meas) -> float:
        """Advance the station to the measurement's feeder time at the vibration measured over
        the tick; publish; the parts mass in the bowl now (kg)."""
        parts_mass = self.feeder.step(meas.time_s, meas.true_vertical)
        st = self.station
        periodic = meas.time_s >= self._next_publish_s - 1e-9
        if periodic:
            self._next_publish_s += self.period_s
        states = {name: st.covered[name] for name in self._sensor_pubs}
        states[STARVED_TOPIC] = st.machine_starved
        for key, value in states.items():
            if periodic or self._published.get(key) != value:
                self._published[key] = value
                pub = self._starved_pub if key == STARVED_TOPIC else self._sensor_pubs[key]
                pub.publish(self._bool(data=bool(value)))
        if periodic:
            counts = (st.queue, self.feeder.parts_on_track, st.bowl, st.added, st.delivered)
            self._snapshot.data = [int(v) for v in counts + (st.hopper, st.machine_starved)]
            self._snapshot_pub.publish(self._snapshot)
            for (pub, kind), value in zip(self._count_pubs, counts):
                pub.publish(kind(data=int(value)))
        return parts_mass


def attach_station(node, files: Sequence[str], model, station_values: dict,
                   settings) -> tuple:
    """``(SimStation or None, the feeder model to simulate)``: the station's model (its parts
    mass the bowl's parts) with a station, ``model`` itself without."""
    if not station_values:
        return None, model
    station = SimStation(node, files, model, station_values, settings)
    return station, station.model


__all__ = ["COUNT_TOPICS", "SNAPSHOT_FIELDS", "SNAPSHOT_TOPIC", "SENSOR_QOS", "SENSOR_TOPICS", "STARVED_TOPIC", "STATION_QOS",
           "SimStation", "attach_station", "controller_section", "declare_station"]
