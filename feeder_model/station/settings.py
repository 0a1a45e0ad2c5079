"""The feeding station's settings, read from the params file the nodes read.

One params file describes the station (``feeder-model station CONFIG``)::

    /**/feeder_model_node:          # the feeder (as config/bfv.yaml)
      ros__parameters: {...}
    /**/feeder_sim_node:
      ros__parameters:
        station:                    # ROS parameters station.track_length, ...
          part_mass: 0.012          # kg
          part_length: 0.020        # m
          track_length: 0.6         # m
          machine_cycle_s: 1.0      # s
          ...
    /**/feeder_controller_node:
      ros__parameters:
        target_bowl_acceleration: 10.0   # the drive the controller holds (as the node)
        track_control: single            # off | single | min_max
        sensor_position_parts: 12
        off_delay_s: 1.0
        ...

The ``station.*`` keys of the sim section and the track-control keys
(:data:`TRACK_CONTROL_KEYS`) of the controller section are read here; the other keys of those
sections belong to the nodes' settings (``SimSettings``, ``ControllerSettings``), of which the
drive keys (:data:`DRIVE_KEYS`) are read here too, with the controller's defaults.
Every bad value raises :class:`~feeder_model.core.errors.FeederConfigError` with one line naming
the section, the key, the value and the reason.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Mapping, Optional

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import FeederParameters
from feeder_model.core.typed_settings import typed_settings
from feeder_model.files.config_files import (PathLike, parameters_from_file, read_node_parameters,
                                             read_yaml, resolve_node_parameters)
from feeder_model.station.track_control import MODES, TrackControlSettings

SIM_SECTION = "feeder_sim_node"
CONTROLLER_SECTION = "feeder_controller_node"
#: The prefix of the station's keys in the sim section (a nested ``station:`` mapping).
STATION_PREFIX = "station."
NAN = float("nan")


@dataclass(frozen=True)
class StationSettings:
    """The station: parts, outlet track, machine, hopper (``station.*`` of the sim section).

    Attributes
    ----------
    part_mass : float
        Mass of one part (kg); the model's ``parts_mass`` is ``parts in the bowl x part_mass``.
    part_length : float
        Length of one part along the track (m): parts queue touching.
    track_length : float
        Outlet track from the orienting tooling's exit to the machine's pick point (m).
    machine_cycle_s : float
        The machine takes one part every cycle (s); its rate ``R_c = 1 / machine_cycle_s``.
    initial_parts : int
        Parts in the bowl at the start (the track starts empty).
    orientation_efficiency : float
        The orienting tooling's pass fraction theta, in (0, 1]; the rest fall back.
    machine_mtbf_s, machine_mttr_s : float
        Mean time between the machine's random stops and mean repair time (s, exponential,
        seeded); ``machine_mtbf_s`` 0 = no stops.
    hopper_capacity_parts : int
        Parts in the hopper (pre-feeder) at the start; 0 = no hopper.
    refill_rate_parts_per_s : float
        The hopper's top-up rate (parts/s).
    refill_below_parts : int
        The hopper tops the bowl up while it holds fewer parts than this (bowl level sensor).
    sensor_sees_passing_parts : bool
        True: a track sensor also sees parts moving past it (a real sensor; the delays then
        filter the stream); false: only the standing queue.
    sample_period_s : float
        Period of the recorded time series (s).
    """

    part_mass: float = NAN
    part_length: float = NAN
    track_length: float = NAN
    machine_cycle_s: float = NAN
    initial_parts: int = 0
    orientation_efficiency: float = 1.0
    machine_mtbf_s: float = 0.0
    machine_mttr_s: float = 0.0
    hopper_capacity_parts: int = 0
    refill_rate_parts_per_s: float = 0.0
    refill_below_parts: int = 0
    sensor_sees_passing_parts: bool = True
    sample_period_s: float = 1.0

    @property
    def capacity_parts(self) -> int:
        """Parts the outlet track holds: ``floor(track_length / part_length)``."""
        return int(math.floor(self.track_length / self.part_length * (1.0 + 1e-12)))

    @property
    def machine_rate_parts_per_s(self) -> float:
        """``R_c = 1 / machine_cycle_s`` (parts/s)."""
        return 1.0 / self.machine_cycle_s

    def check(self) -> None:
        """Raise :class:`FeederConfigError` for the first bad value (one line)."""
        where = f"{SIM_SECTION}: {STATION_PREFIX}"
        for name in ("part_mass", "part_length", "track_length", "machine_cycle_s"):
            value = getattr(self, name)
            if math.isnan(value):
                raise FeederConfigError(f"{where}{name}: missing, required for the station")
            if not value > 0.0:
                raise FeederConfigError(f"{where}{name}={value!r}: must be positive")
        if not 0.0 < self.orientation_efficiency <= 1.0:
            raise FeederConfigError(f"{where}orientation_efficiency="
                                    f"{self.orientation_efficiency!r}: must be in (0, 1]")
        for name in ("initial_parts", "machine_mtbf_s", "machine_mttr_s",
                     "hopper_capacity_parts", "refill_rate_parts_per_s", "refill_below_parts"):
            value = getattr(self, name)
            if value < 0:
                raise FeederConfigError(f"{where}{name}={value!r}: must be >= 0")
        if self.machine_mtbf_s > 0.0 and not self.machine_mttr_s > 0.0:
            raise FeederConfigError(f"{where}machine_mttr_s={self.machine_mttr_s!r}: must be "
                                    "positive with machine_mtbf_s > 0")
        if not self.sample_period_s > 0.0:
            raise FeederConfigError(f"{where}sample_period_s={self.sample_period_s!r}: must be "
                                    "positive")
        if self.capacity_parts < 1:
            raise FeederConfigError(f"{where}track_length={self.track_length!r}: shorter than "
                                    f"one part (part_length {self.part_length:g} m)")


@dataclass(frozen=True)
class DriveSettings:
    """The drive the controller holds while the feeder runs (the controller's keys).

    The controller tracks ``f_res (1 - resonance_offset)`` (``f_res`` the natural frequency of
    the current parts mass in ``frequency_band``) at the vertical bowl acceleration
    ``target_bowl_acceleration`` (the force limited to ``max_force``), and ramps the
    amplitude linearly over ``soft_start_s`` when switched on and ``soft_stop_s`` when off.
    These defaults are the controller's too: ``ControllerSettings`` takes its drive defaults
    from here (one definition).
    """

    target_bowl_acceleration: float = 10.0   # m/s^2, zero-to-peak
    resonance_offset: float = 0.02
    max_force: float = 400.0                 # N, one magnet
    frequency_band: tuple = (45.0, 56.0)     # Hz
    soft_start_s: float = 3.0                # s
    soft_stop_s: float = 1.0                 # s

    def check(self) -> None:
        where = f"{CONTROLLER_SECTION}: "
        for name in ("target_bowl_acceleration", "max_force"):
            if not getattr(self, name) > 0.0:
                raise FeederConfigError(f"{where}{name}={getattr(self, name)!r}: must be "
                                        "positive")
        for name in ("soft_start_s", "soft_stop_s"):
            if getattr(self, name) < 0.0:
                raise FeederConfigError(f"{where}{name}={getattr(self, name)!r}: must be >= 0")
        if not 0.0 <= self.resonance_offset < 0.5:
            raise FeederConfigError(f"{where}resonance_offset={self.resonance_offset!r}: must "
                                    "be in [0, 0.5)")
        lo, hi = self.frequency_band
        if not 0.0 < lo < hi:
            raise FeederConfigError(f"{where}frequency_band={list(self.frequency_band)!r}: "
                                    "must be 0 < min < max (Hz)")


@dataclass(frozen=True)
class ControlSettings:
    """Track control and its sensors' places (the controller's track-control keys).

    Attributes
    ----------
    track : TrackControlSettings
        The mode, delays and time-out.
    sensor_position_parts : int
        ``single``: the sensor's place, in parts from the pick point (covered when the queue
        holds at least this many parts).
    sensor_min_parts, sensor_max_parts : int
        ``min_max``: the low and high sensors' places (parts from the pick point).
    """

    track: TrackControlSettings = TrackControlSettings()
    sensor_position_parts: int = 0
    sensor_min_parts: int = 0
    sensor_max_parts: int = 0

    def sensor_slots(self) -> dict:
        """Sensor name -> place (parts from the pick point) for the mode's sensors."""
        mode = self.track.mode
        if mode == "single":
            return {"single": self.sensor_position_parts}
        if mode == "min_max":
            return {"min": self.sensor_min_parts, "max": self.sensor_max_parts}
        return {}

    def check(self, capacity_parts: int) -> None:
        """Raise :class:`FeederConfigError` for a bad value; ``capacity_parts`` is the track's."""
        where = f"{CONTROLLER_SECTION}: "
        t = self.track
        if t.mode not in MODES:
            raise FeederConfigError(f"{where}track_control={t.mode!r}: must be one of "
                                    f"{', '.join(MODES)}")
        for name in ("on_delay_s", "off_delay_s", "sensor_timeout_s"):
            if getattr(t, name) < 0.0:
                raise FeederConfigError(f"{where}{name}={getattr(t, name)!r}: must be >= 0")
        for name, slot in self.sensor_slots().items():
            key = "sensor_position_parts" if name == "single" else f"sensor_{name}_parts"
            if slot < 1:
                raise FeederConfigError(f"{where}{key}={slot!r}: must be >= 1 (parts from the "
                                        f"pick point) with track_control {t.mode}")
            if slot > capacity_parts:
                raise FeederConfigError(f"{where}{key}={slot!r}: beyond the track's capacity "
                                        f"({capacity_parts} parts = floor(track_length / "
                                        "part_length))")
        if t.mode == "min_max" and not self.sensor_min_parts < self.sensor_max_parts:
            raise FeederConfigError(f"{where}sensor_min_parts={self.sensor_min_parts!r}: must "
                                    f"be below sensor_max_parts ({self.sensor_max_parts!r})")


#: The controller section's keys read for track control (the rest are ``ControllerSettings``').
TRACK_CONTROL_KEYS = ("track_control", "sensor_position_parts", "sensor_min_parts",
                      "sensor_max_parts", "on_delay_s", "off_delay_s", "sensor_timeout_s",
                      "soft_stop_s")
#: The controller section's keys read for the drive (shared with ``ControllerSettings``).
DRIVE_KEYS = ("target_bowl_acceleration", "resonance_offset", "max_force", "frequency_band",
              "soft_start_s")


@dataclass(frozen=True)
class StationConfig:
    """Everything a station simulation needs.

    Attributes
    ----------
    feeder : FeederParameters
        The feeder (its ``parts_mass`` is replaced by the bowl's parts as they change).
    station : StationSettings
    control : ControlSettings
    drive : DriveSettings
    source : str
        The file read (for messages).
    """

    feeder: FeederParameters
    station: StationSettings
    control: ControlSettings
    drive: DriveSettings
    source: str = ""

    def check(self) -> None:
        """Check every part (one line for the first bad value)."""
        self.station.check()
        pitch = self.feeder.part_pitch
        if pitch is not None and self.station.part_length > pitch * (1.0 + 1e-12):
            raise FeederConfigError(
                f"{SIM_SECTION}: {STATION_PREFIX}part_length={self.station.part_length!r}: "
                f"longer than the feeder's part_pitch ({pitch:g} m, a part and its gap on the "
                "bowl's track)")
        self.drive.check()
        self.control.check(self.station.capacity_parts)


def _unknown(section: str, key: str, known) -> FeederConfigError:
    hint = difflib.get_close_matches(key, list(known), n=1)
    did_you_mean = f" (did you mean {hint[0]}?)" if hint else ""
    return FeederConfigError(f"{section}: {key}: unknown key{did_you_mean}")


def station_settings(sim_section: Mapping) -> StationSettings:
    """The :class:`StationSettings` of a resolved sim section (its ``station.*`` keys).

    Raises
    ------
    FeederConfigError
        For an unknown ``station.*`` key, a wrong type or a bad value.
    """
    keys = {f.name for f in fields(StationSettings)}
    values = {}
    for key, value in sim_section.items():
        if not str(key).startswith(STATION_PREFIX):
            continue
        name = key[len(STATION_PREFIX):]
        if name not in keys:
            raise _unknown(SIM_SECTION, key, (STATION_PREFIX + k for k in keys))
        values[name] = value
    try:
        settings = typed_settings(StationSettings, values, SIM_SECTION)
    except FeederConfigError as exc:
        raise FeederConfigError(f"{SIM_SECTION}: {STATION_PREFIX}{exc}") from None
    settings.check()
    return settings


def _mode(value) -> str:
    if value is False or value == "false":
        return "off"
    if isinstance(value, str) and value in MODES:
        return value
    raise FeederConfigError(f"{CONTROLLER_SECTION}: track_control={value!r}: must be one of "
                            f"{', '.join(MODES)} (a bare off reads as false: accepted)")


def control_settings(controller_section: Mapping) -> tuple:
    """(:class:`ControlSettings`, :class:`DriveSettings`) of a resolved controller section.

    Only :data:`TRACK_CONTROL_KEYS` and :data:`DRIVE_KEYS` are read; other keys are left to
    the controller's own settings. Values are not range-checked here
    (:meth:`StationConfig.check`).
    """
    raw = {k: controller_section[k] for k in TRACK_CONTROL_KEYS + DRIVE_KEYS
           if k in controller_section}
    mode = _mode(raw.pop("track_control", "off"))
    drive_values = {k: raw.pop(k) for k in DRIVE_KEYS + ("soft_stop_s",) if k in raw}
    try:
        drive = typed_settings(DriveSettings, drive_values, CONTROLLER_SECTION)
        track = typed_settings(TrackControlSettings,
                               {k: raw.pop(k) for k in ("on_delay_s", "off_delay_s",
                                                        "sensor_timeout_s") if k in raw},
                               CONTROLLER_SECTION)
        control = typed_settings(ControlSettings, raw, CONTROLLER_SECTION)
    except FeederConfigError as exc:
        raise FeederConfigError(f"{CONTROLLER_SECTION}: {exc}") from None
    return ControlSettings(TrackControlSettings(mode, track.on_delay_s, track.off_delay_s,
                                                track.sensor_timeout_s),
                           control.sensor_position_parts, control.sensor_min_parts,
                           control.sensor_max_parts), drive


def node_fqn(feeder_node: str, node_name: str) -> str:
    """The fully qualified name of ``node_name`` in the feeder node's namespace."""
    namespace = feeder_node.rsplit("/", 1)[0]
    return f"{namespace}/{node_name}"


def section_values(path: Path, feeder_node: str, node_name: str) -> dict:
    """The parameters the node ``node_name`` next to the feeder node gets from the file."""
    return resolve_node_parameters(read_yaml(path), node_fqn(feeder_node, node_name))


#: ``--set`` keys the station reads from the controller section (track control and drive).
CONTROLLER_OVERRIDE_KEYS = TRACK_CONTROL_KEYS + DRIVE_KEYS


def split_overrides(overrides: Optional[Mapping]) -> tuple:
    """``(feeder, sim, controller)`` overrides from one ``--set`` mapping.

    ``station.*`` keys go to the sim section, the track-control and drive keys
    (:data:`CONTROLLER_OVERRIDE_KEYS`) to the controller section, the rest to the feeder.

    Raises
    ------
    FeederConfigError
        For ``parts_mass``: the station sets it from the bowl's parts.
    """
    feeder, sim, controller = {}, {}, {}
    for key, value in (overrides or {}).items():
        if key == "parts_mass":
            raise FeederConfigError(
                f"--set parts_mass={value!r}: the station sets the parts mass itself (the "
                f"bowl's parts x {STATION_PREFIX}part_mass, as they change); set "
                f"{STATION_PREFIX}initial_parts or {STATION_PREFIX}part_mass instead")
        if str(key).startswith(STATION_PREFIX):
            sim[key] = value
        elif key in CONTROLLER_OVERRIDE_KEYS:
            controller[key] = value
        else:
            feeder[key] = value
    return feeder, sim, controller


def _name_set_as_source(text: str, overridden) -> str:
    """An error about an overridden key names ``--set`` as its source, not the section."""
    for section in (SIM_SECTION, CONTROLLER_SECTION):
        head = f"{section}: "
        if text.startswith(head):
            rest = text[len(head):]
            if any(rest.startswith((f"{key}=", f"{key}:")) for key in overridden):
                return f"--set {rest}"
    return text


def read_station_config(path_or_preset: PathLike, node: Optional[str] = None,
                        overrides: Optional[Mapping] = None) -> StationConfig:
    """Read and check a station's params file (or a shipped example by name).

    Parameters
    ----------
    path_or_preset : str or path
        A params file with the feeder, ``feeder_sim_node`` (``station``) and
        ``feeder_controller_node`` sections, or a shipped name (``station_example``).
    node : str, optional
        The feeder node (``--node``); the sim and controller nodes are taken in its
        namespace.
    overrides : Mapping, optional
        ``--set`` overrides (:func:`split_overrides`): feeder parameters, ``station.*`` keys
        of the sim section, track-control and drive keys of the controller section; not
        ``parts_mass``, which the station sets.

    Raises
    ------
    FeederConfigError
        One line naming the file (or ``--set``), the key, the value and the reason, before
        any simulation.
    """
    feeder_overrides, sim_overrides, controller_overrides = split_overrides(overrides)
    loaded = read_node_parameters(path_or_preset, node)
    try:
        feeder = parameters_from_file(loaded, feeder_overrides, "--set")
        sim = section_values(loaded.path, loaded.node, SIM_SECTION)
        controller = section_values(loaded.path, loaded.node, CONTROLLER_SECTION)
        sim.update(sim_overrides)
        controller.update(controller_overrides)
        config = from_sections(feeder, sim, controller, str(loaded.path))
    except FeederConfigError as exc:
        text = _name_set_as_source(str(exc), {**sim_overrides, **controller_overrides})
        raise FeederConfigError(text if text.startswith((str(loaded.path), "--set"))
                                else f"{loaded.path}: {text}") from None
    return config


def from_sections(feeder: FeederParameters, sim_section: Mapping, controller_section: Mapping,
                  source: str = "") -> StationConfig:
    """A checked :class:`StationConfig` from resolved sections (flat, dotted keys)."""
    control, drive = control_settings(controller_section)
    config = StationConfig(feeder, station_settings(sim_section), control, drive, source)
    config.check()
    return config
