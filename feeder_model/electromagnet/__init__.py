"""The drive as it is: electromagnets fed by a supply voltage (paper section 3.4, eq. 19).

The coil (:mod:`~feeder_model.electromagnet.coil`), the periodic steady state of the coupled
coil and mechanics (:mod:`~feeder_model.electromagnet.steady_state`) and the run from rest
(:mod:`~feeder_model.electromagnet.transient`).
"""

from feeder_model.electromagnet.coil import MU0, SUPPLY_WAVEFORMS, Coil, eq19_force

__all__ = ["MU0", "SUPPLY_WAVEFORMS", "Coil", "eq19_force"]
