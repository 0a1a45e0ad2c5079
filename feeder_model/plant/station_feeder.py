"""A feeding station driven by a feeder's vibration: the station part of ``feeder_sim_node``.

Pure Python (no ROS). :class:`StationFeeder` advances a
:class:`~feeder_model.station.simulation.Station` whose feeder command is external with a
(virtual) feeder's time and vibration:

* **the drive is the feeder's**: the parts move at the conveying velocity of the vibration the
  feeder runs at: the bowl's vertical acceleration over the held drive's
  (:class:`~feeder_model.station.feed.FeedTable`, at the bowl's parts count), clipped to
  [0, 1], is the station's drive fraction (below :data:`MIN_FRACTION`: 0). The soft start
  and stop are the controller's; a feeder at 0 N moves no part. Off the held frequency this is the velocity at the held
  frequency with the same bowl acceleration (the conveying follows the acceleration at a
  fixed frequency; the controller keeps the frequency within a fraction of a hertz of the
  held one);
* **the bowl's parts are the feeder's load**: :meth:`StationFeeder.step` returns the parts
  mass ``parts in the bowl x part_mass`` for the feeder to take (the virtual feeder swaps its
  model every ``model_update_s``), so the resonance moves as the bowl empties and the hopper
  tops it up.
"""

from __future__ import annotations

import numpy as np

from feeder_model.station.settings import StationConfig
from feeder_model.station.simulation import Station

#: Drive fractions below this are a stopped feeder (the ring-down after a stop: the resonant
#: mode's envelope decays as exp(-zeta omega t), 0.23 s for the BFV's mode 3, and would count
#: as vibrating for seconds; the parts stand still long before).
MIN_FRACTION = 1e-3


class StationFeeder:
    """A station on a feeder's vibration (see the module).

    Parameters
    ----------
    config : StationConfig
        Checked settings (its track control's sensors are the station's sensors; the
        station's own track control is not used: the command is the feeder's vibration).
    model : FeederModel
        The feeder (its ``parts_mass`` is replaced by the bowl's).
    seed : int
        Seed of the tooling's draws and the machine's stops.
    """

    def __init__(self, config: StationConfig, model, seed: int = 0):
        st = config.station
        self.part_mass = st.part_mass
        #: The feeder at the bowl's initial parts (``initial_parts x part_mass``).
        self.model = model.with_parameters(parts_mass=st.initial_parts * st.part_mass)
        # A node runs for days: the KPIs only, no time series (constant memory).
        self.station = Station(config, seed, self.model, control=None, record_series=False)
        self.station.drive_at(0.0)
        table = self.station.table
        self._counts = table.counts
        self._held_vertical = np.array([d.bowl_vertical for d in table.drives])

    def drive_fraction(self, bowl_vertical: float) -> float:
        """The drive as a fraction of the held drive at the bowl's parts count now: the bowl's
        vertical acceleration ``bowl_vertical`` (m/s^2, zero-to-peak) over the held drive's."""
        # held > 0: the feed table refuses a held drive whose parts do not climb
        held = float(np.interp(self.station.bowl, self._counts, self._held_vertical))
        fraction = bowl_vertical / held
        return fraction if fraction >= MIN_FRACTION else 0.0

    def step(self, time_s: float, bowl_vertical: float) -> float:
        """Advance the station to ``time_s`` (s, the feeder's clock) at the vibration
        ``bowl_vertical`` (m/s^2) measured over the step; the parts mass in the bowl now (kg)."""
        station = self.station
        station.drive_at(self.drive_fraction(bowl_vertical))
        station.advance_to(time_s)
        return station.bowl * self.part_mass

    @property
    def parts_on_track(self) -> int:
        """Every part between the tooling's exit and the pick point (queue and moving)."""
        return self.station.queue + len(self.station.moving)
