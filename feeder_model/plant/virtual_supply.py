"""The virtual feeder fed by a supply voltage (``feeder_sim_node`` with ``drive_input: voltage``).

Pure Python (no ROS): :class:`VirtualSupplyFeeder` is the
:class:`~feeder_model.plant.virtual_feeder.VirtualFeeder` whose drive is the supply voltage
amplitude ``U`` (V) of :class:`~feeder_model.electromagnet.transient.SupplyStepper`: the
coils and the moving air gap make the force, live. Each tick it also measures, over the last
drive period (the supply phase's last 2 pi, interpolated between samples):

* the RMS current of one coil (A): what a current transducer on a coil's lead and an RMS
  converter read (``measurement/coil_current``);
* the least air gap (m) and the peak force of one magnet (N), ground truth for tests;
* the strikes of the armature on its stop so far (an inelastic impact, see
  :mod:`feeder_model.electromagnet.transient`).

The lock-in's reference is the supply voltage ``U cos(phase)``: the measured phases are those
of the bowl's acceleration relative to the voltage (the force's first harmonic lags it by
the coil's delay, about 86 deg for the BFV's coil at 50 Hz). With the full-wave supply the
bowl vibrates at twice the supply frequency and the lock-in demodulates there.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

import numpy as np

from feeder_model.sensing.lockin import SampleBuffer
from feeder_model.plant.virtual_feeder import (Measurement, SimSettings, VirtualFeeder,
                                                 check_supply_settings)
from feeder_model.core.errors import DriveCommandError
from feeder_model.core.status import Level, Status
from feeder_model.dynamics.waveforms import TWO_PI

#: The status is an ERROR for this long (s of feeder time) after a strike.
STRIKE_STATUS_S = 1.0


def period_rms(time_s: np.ndarray, phase_rad: np.ndarray, values: np.ndarray) -> float:
    """RMS of ``values`` over the last drive period: the samples' ``phase_rad`` last 2 pi.

    The trapezoidal integral of ``values^2`` over time, its start interpolated at the phase
    one period before the last sample (so a period that is not a whole number of samples
    is neither cut short nor padded). NaN with less than a period of samples.
    """
    if phase_rad.size < 2 or phase_rad[-1] - phase_rad[0] < TWO_PI:
        return math.nan
    square = values * values
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (square[1:] + square[:-1])
                                                  * np.diff(time_s))))
    start_phase = phase_rad[-1] - TWO_PI
    t0 = float(np.interp(start_phase, phase_rad, time_s))
    c0 = float(np.interp(t0, time_s, cumulative))
    return math.sqrt(max(0.0, cumulative[-1] - c0) / (time_s[-1] - t0))


class VirtualSupplyFeeder(VirtualFeeder):
    """The virtual feeder driven by a supply voltage (see the module docstring).

    Parameters
    ----------
    model : FeederModel
        With the coil parameters.
    settings : SimSettings
        ``drive_input`` ``voltage``, ``waveform`` ``half_wave`` or ``full_wave``,
        ``firing_angle_deg``.

    Raises
    ------
    FeederConfigError
        Without the coil parameters or for a bad supply setting.
    """

    def __init__(self, model, settings: Optional[SimSettings] = None):
        from feeder_model.electromagnet.coil import coil_from_parameters
        from feeder_model.electromagnet.transient import SupplyStepper
        settings = SimSettings(drive_input="voltage", waveform="half_wave") \
            if settings is None else settings
        check_supply_settings(settings)
        coil_from_parameters(model.params)
        super().__init__(model, settings.replace(waveform="sine", drive_input="force"))
        self.settings = settings
        self.stepper = SupplyStepper(model, self.sample_rate_hz, settings.initial_frequency,
                                     0.0, settings.waveform, settings.firing_angle_deg)
        self.harmonic = 1 if settings.waveform == "half_wave" else 2
        self._coil_stop_m = model.params.gap_stop_m
        self.voltage_command_v = 0.0
        capacity = int(self.sample_rate_hz * 1.0) + self.samples_per_tick
        self._coil_buffer = SampleBuffer(capacity, ("time", "phase", "current", "gap",
                                                    "force"))
        #: RMS current of one coil over the last drive period (A); NaN before a period.
        self.coil_current_rms_a = math.nan
        #: Least air gap over the last drive period (m); NaN before a period.
        self.least_gap_m = math.nan
        #: Peak force of one magnet over the last drive period (N); NaN before a period.
        self.peak_force_n = math.nan
        self._strikes_seen = 0
        self._last_strike_s = -math.inf

    # ------------------------------------------------------------------ commands
    def command_force(self, magnet_force_n) -> None:
        """Refused: this feeder is driven by its supply voltage (:meth:`command_voltage`)."""
        raise DriveCommandError(f"magnet_force={magnet_force_n!r}: this feeder is driven by "
                                "its supply voltage (drive_input voltage): send drive/voltage")

    def command_voltage(self, supply_voltage) -> None:
        """The supply voltage amplitude to reach at the end of the next tick (V, 0 = off)."""
        from feeder_model.electromagnet.coil import check_supply_voltage
        self.voltage_command_v = check_supply_voltage(supply_voltage)

    def _drive_command(self) -> float:
        return self.voltage_command_v

    @property
    def strikes(self) -> int:
        """Strikes of the armature on its stop since time 0."""
        return self.stepper.strikes

    @property
    def first_contact_s(self) -> Optional[float]:
        return self.stepper.first_contact_s

    # ------------------------------------------------------------------ stepping
    def tick(self) -> Measurement:
        """Advance one measurement period: the lock-in output, and the coil's period values
        (:attr:`coil_current_rms_a`, :attr:`least_gap_m`, :attr:`peak_force_n`)."""
        meas = super().tick()
        sig = self.last_signals
        buffer = self._coil_buffer
        buffer.extend(time=sig.time, phase=sig.phase_rad, current=sig.current,
                      gap=sig.air_gap, force=sig.drive_force)
        time, phase = buffer.get("time"), buffer.get("phase")
        self.coil_current_rms_a = period_rms(time, phase, buffer.get("current"))
        if phase.size and phase[-1] - phase[0] >= TWO_PI:
            last = phase >= phase[-1] - TWO_PI
            self.least_gap_m = float(np.min(buffer.get("gap")[last]))
            self.peak_force_n = float(np.max(buffer.get("force")[last]))
        if self.strikes != self._strikes_seen:
            self._strikes_seen = self.strikes
            self._last_strike_s = self.time_s
        return replace(meas, magnet_force_n=self.peak_force_n)

    def status(self) -> Status:
        """ERROR "armature strikes" while it struck its stop within the last
        :data:`STRIKE_STATUS_S` of feeder time, else OK; the coil's values."""
        st = self.stepper
        values = (("supply_voltage_v", f"{st.supply_voltage_v:.6g}"),
                  ("drive_frequency_hz", f"{st.frequency_hz:.6g}"),
                  ("coil_current_rms_a", f"{self.coil_current_rms_a:.6g}"),
                  ("least_air_gap_m", f"{self.least_gap_m:.6g}"),
                  ("strikes", str(self.strikes)),
                  ("first_contact_s", "" if self.first_contact_s is None
                   else f"{self.first_contact_s:.6g}"))
        drive = (f"{st.supply_voltage_v:.1f} V at {st.frequency_hz:.2f} Hz: "
                 f"{self.coil_current_rms_a:.3f} A RMS per coil, least air gap "
                 f"{1e3 * self.least_gap_m:.3f} mm")
        if self.time_s - self._last_strike_s <= STRIKE_STATUS_S:
            return Status(Level.ERROR, f"armature strikes its stop (gap_stop "
                          f"{self._coil_stop_m:g} m): {self.strikes} strikes since the start, "
                          f"the first at {self.first_contact_s:.3f} s; {drive}", values)
        return Status(Level.OK, f"supply {drive}; {self.strikes} strikes", values)


def virtual_feeder(model, settings: Optional[SimSettings] = None) -> VirtualFeeder:
    """The virtual feeder of ``settings.drive_input``: force or supply voltage."""
    if settings is not None and settings.drive_input == "voltage":
        return VirtualSupplyFeeder(model, settings)
    return VirtualFeeder(model, settings)
