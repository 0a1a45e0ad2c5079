"""The prediction service: what a feeder-model node does, in pure Python (no ROS import).

:class:`FeederService` holds the model in force, the drive state, the counters and the status;
the ROS front ends (``feeder_model_node``, the managed node, the line) only translate. Its
status is composed of small checks (:mod:`feeder_model.service.checks`), merged by level.
"""

from feeder_model.core.status import Level, Status
from feeder_model.service.checks import FREQUENCY_TOPIC, STATUS_CHECKS
from feeder_model.service.feeder_service import (AMPLITUDE_TOPIC, CONVEYING_MAX_CYCLES,
                                                 DEFAULT_HAMMERING_FRACTION,
                                                 REJECTION_REPORTS_PER_S, VOLTAGE_TOPIC,
                                                 CommandOutcome, FeederService, Update)

__all__ = ["FeederService", "CommandOutcome", "Update", "STATUS_CHECKS", "FREQUENCY_TOPIC",
           "AMPLITUDE_TOPIC", "VOLTAGE_TOPIC", "REJECTION_REPORTS_PER_S", "CONVEYING_MAX_CYCLES",
           "DEFAULT_HAMMERING_FRACTION", "Level", "Status"]
