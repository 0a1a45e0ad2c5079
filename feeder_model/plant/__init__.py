"""Stand-ins for hardware: the virtual feeder (time domain and its sensors), the virtual
supply (the coil driven by voltage), the station feeder (the feeder with its parts flow) and
the raw sensor link's faults. What a controller drives when no real feeder is there."""

from feeder_model.plant.raw_link import REBASE_S, Lockstep, RawFaults, StampBase
from feeder_model.plant.station_feeder import MIN_FRACTION, StationFeeder
from feeder_model.plant.virtual_feeder import SimSettings, VirtualFeeder
from feeder_model.plant.virtual_supply import STRIKE_STATUS_S, period_rms, VirtualSupplyFeeder

__all__ = ["Lockstep", "MIN_FRACTION", "period_rms", "RawFaults", "REBASE_S", "SimSettings",
           "StampBase", "StationFeeder", "STRIKE_STATUS_S", "VirtualFeeder", "VirtualSupplyFeeder"]
