"""Conveying: the track's kinematics, the event-driven part motion, its fixed-step reference
and maps over drive frequency and force."""

from feeder_model.conveying.fixed_step import fixed_step_velocity
from feeder_model.conveying.maps import conveying_map, plot_map, write_csv
from feeder_model.conveying.solver import (MAX_CYCLES, REQUIRED_TRACK_KEYS, convey, convey_feeder,
                                           FeedResult, track_parameters)
from feeder_model.conveying.track import onsets, throw_number, track_axes, track_motion

__all__ = ["convey", "convey_feeder", "conveying_map", "FeedResult", "fixed_step_velocity",
           "MAX_CYCLES", "onsets", "plot_map", "REQUIRED_TRACK_KEYS", "throw_number", "track_axes",
           "track_motion", "track_parameters", "write_csv"]
