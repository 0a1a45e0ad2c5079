"""The drive as it is: electromagnets fed by a supply voltage (paper section 3.4, eq. 19).

The coil (:mod:`~feeder_model.electromagnet.coil`), the periodic steady state of the coupled
coil and mechanics (:mod:`~feeder_model.electromagnet.steady_state`) and the run from rest
(:mod:`~feeder_model.electromagnet.transient`).
"""

from feeder_model.electromagnet.coil import (MAX_SUPPLY_VOLTAGE_V, MU0, SUPPLY_WAVEFORMS,
                                             check_firing_angle, check_supply_voltage,
                                             check_supply_waveform, Coil, coil_from_parameters,
                                             eq19_force, vibration_frequency_hz)
from feeder_model.electromagnet.steady_state import periodic_supply_solution, supply_steady_state
from feeder_model.electromagnet.transient import run_from_rest, simulate_supply, SupplyStepper

__all__ = ["check_firing_angle", "check_supply_voltage", "check_supply_waveform", "Coil",
           "coil_from_parameters", "eq19_force", "MAX_SUPPLY_VOLTAGE_V", "MU0",
           "periodic_supply_solution", "run_from_rest", "simulate_supply", "supply_steady_state",
           "SUPPLY_WAVEFORMS", "SupplyStepper", "vibration_frequency_hz"]
