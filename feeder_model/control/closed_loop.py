"""The virtual feeder and the reference controller in one plain-Python loop (no ROS).

The loop of ``feeder_sim_node`` and ``feeder_controller_node`` without DDS: every measurement
of :class:`~feeder_model.plant.virtual_feeder.VirtualFeeder` goes to
:class:`~feeder_model.control.controller.Controller`, whose commands drive the feeder. Deterministic
(seeded noise), so the tests and the README's figure run the acceptance case of the virtual
feeder issue with it.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from feeder_model.control.controller import Controller, ControllerSettings
from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder

#: The acceptance case: the BFV's parts load drains from 5.1 kg to 1.0 kg at 0.05 kg/s, sensor
#: noise 0.1 m/s^2 (seeded) ...
ACCEPTANCE_SIM = SimSettings(sensor_noise=0.1, parts_mass_rate=0.05, parts_mass_min=1.0, seed=7)
#: ... target 10 m/s^2, band 45-56 Hz, 400 N, 2 % below the resonance.
ACCEPTANCE_CONTROLLER = ControllerSettings(
    target_bowl_acceleration=10.0, frequency_band=(45.0, 56.0), max_force=400.0,
    search_force=20.0, resonance_offset=0.02, soft_start_s=3.0, estimate_load=True)
RUN_KEYS = ("t", "measured", "true", "frequency", "force", "parts_mass", "estimate")


def run_closed_loop(model, duration_s: float = 90.0, sim: Optional[SimSettings] = None,
                    controller: Optional[ControllerSettings] = None, *,
                    ctl: Optional[Controller] = None, feeder: Optional[VirtualFeeder] = None,
                    on_tick: Optional[Callable] = None):
    """Run the loop for ``duration_s`` of feeder time, one row per measurement.

    Parameters
    ----------
    model : FeederModel
    duration_s : float
        Feeder time to run to (s, the feeder's clock).
    sim, controller : SimSettings, ControllerSettings, optional
        Default: the acceptance case.
    ctl, feeder : Controller, VirtualFeeder, optional
        Carry on with these (e.g. a controller whose feeder restarted) instead of new ones.
    on_tick : callable, optional
        ``on_tick(measurement, ctl)`` after the controller has seen each measurement (a
        setting changed at some time, what it would send to the prediction node).

    Returns
    -------
    run : dict of ndarray
        ``t`` (s), ``measured`` and ``true`` bowl vertical amplitude (m/s^2, with and without
        sensor noise), ``frequency`` (Hz) and ``force`` (N) the feeder ran at, ``parts_mass``
        (kg, truth), ``estimate`` (kg, the controller's), ``state`` (the controller's).
    ctl : Controller
        The controller at the end of the run.
    """
    from feeder_model.plant.virtual_supply import virtual_feeder
    from feeder_model.control.voltage_drive import make_controller
    feeder = feeder or virtual_feeder(model, sim or ACCEPTANCE_SIM)
    ctl = ctl or make_controller(model, controller or ACCEPTANCE_CONTROLLER)
    voltage = hasattr(ctl, "on_coil_current")   # a supply voltage drive
    rows = []
    while feeder.time_s < duration_s - 1e-9:
        m = feeder.tick()
        if voltage:
            ctl.on_coil_current(feeder.coil_current_rms_a)
        command = ctl.on_measurement(m.time_s, m.vertical, m.vertical_phase_deg)
        if command is not None:
            feeder.command_frequency(command.frequency_hz)
            if voltage:
                feeder.command_voltage(command.supply_voltage_v)
            else:
                feeder.command_force(command.magnet_force_n)
        if on_tick is not None:
            on_tick(m, ctl)
        rows.append((m.time_s, m.vertical, m.true_vertical, m.frequency_hz, m.magnet_force_n,
                     m.parts_mass, ctl.parts_mass_estimate, ctl.state.value))
    columns = list(zip(*rows))
    run = {key: np.array(column) for key, column in zip(RUN_KEYS, columns)}
    run["state"] = np.array(columns[len(RUN_KEYS)])
    return run, ctl


def resonance_of_load(model, parts_mass) -> np.ndarray:
    """The model's mode-3 natural frequency (Hz) for each parts mass (kg; one model per mass
    rounded to 0.1 g)."""
    cache = {}
    masses = np.round(np.asarray(parts_mass, dtype=float), 4)
    out = np.empty(masses.shape)
    for i, mass in enumerate(masses.flat):
        if mass not in cache:
            cache[mass] = model.with_parameters(parts_mass=float(mass)).natural_frequencies[2]
        out.flat[i] = cache[mass]
    return out


def run_station_loop(model, config, duration_s: float, sim: SimSettings,
                     controller: ControllerSettings, seed: int = 0,
                     on_tick: Optional[Callable] = None):
    """The station's loop of ``feeder_sim_node`` and ``feeder_controller_node`` without DDS.

    Each tick: the virtual feeder's measurement drives the station
    (:class:`~feeder_model.plant.station_feeder.StationFeeder`), the bowl's parts set the
    feeder's parts mass, the sensors' states go to the track control at the tick's time and
    the measurement to the controller behind it
    (:class:`~feeder_model.control.track_drive.TrackDrive`), whose command drives the feeder.

    Parameters
    ----------
    model : FeederModel
        The feeder (the prediction node's; the controller's model).
    config : StationConfig
        The station, its sensors and track control (``config.control``) and the soft stop
        (``config.drive.soft_stop_s``).
    duration_s : float
        Feeder time (s).
    sim : SimSettings
        The virtual feeder (``parts_mass_rate`` 0: the bowl sets the parts mass).
    controller : ControllerSettings
    seed : int
        The station's seed.
    on_tick : callable, optional
        ``on_tick(measurement, command, ctl, drive, feeder)`` each tick (``command`` None when
        none was sent).

    Returns
    -------
    (StationFeeder, Controller, TrackDrive)
        At the end of the run.
    """
    from feeder_model.plant.station_feeder import StationFeeder
    from feeder_model.control.track_drive import TrackDrive
    feeder = StationFeeder(config, model, seed)
    virtual = VirtualFeeder(feeder.model, sim)
    ctl = Controller(model, controller)
    drive = TrackDrive(config.control.track, config.drive.soft_stop_s)
    station = feeder.station
    while virtual.time_s < duration_s - 1e-9:
        m = virtual.tick()
        virtual.parts_mass = feeder.step(m.time_s, m.true_vertical)
        for name, covered in station.covered.items():
            drive.sensor(name, covered, m.time_s)
        drive.advance(m.time_s)
        command = drive.on_measurement(ctl, m.time_s, m.vertical, m.vertical_phase_deg)
        if command is not None:
            virtual.command_frequency(command.frequency_hz)
            virtual.command_force(command.magnet_force_n)
        if on_tick is not None:
            on_tick(m, command, ctl, drive, feeder)
    return feeder, ctl, drive
