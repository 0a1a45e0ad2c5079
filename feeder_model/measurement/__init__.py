"""Real sensors and lab data: readers of measured records (UFF 58, CSV, ROS 2 bags), H1 FRF
estimation with coherence, modal identification (sdypy-EMA's LSCF/LSFD) and the
measured-data file of ``feeder-model calibrate``. No ROS here (the bags are read as files).
"""

from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.frf import FrfEstimate, estimate_h1
from feeder_model.measurement.identify import RESPONSE_QUANTITIES, Identification, identify
from feeder_model.measurement.modal import IdentifiedMode, identify_modes
from feeder_model.measurement.readers import read_csv, read_data, read_mcap, read_uff
from feeder_model.measurement.records import FrfRecord, TimeRecord

__all__ = ["FrfEstimate", "FrfRecord", "IdentifiedMode", "Identification", "MeasurementError",
           "RESPONSE_QUANTITIES", "TimeRecord", "estimate_h1", "identify", "identify_modes",
           "read_csv", "read_data", "read_mcap", "read_uff"]
