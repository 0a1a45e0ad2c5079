"""Real sensors and lab data: readers of measured records (UFF 58, CSV, ROS 2 bags), H1 FRF
estimation with coherence, modal identification (sdypy-EMA's LSCF/LSFD) and the
measured-data file of ``feeder-model calibrate``. No ROS here (the bags are read as files).

The modules are :mod:`.frf_estimation` (H1), :mod:`.modal_fit` (LSCF/LSFD, the stabilisation
diagram), :mod:`.bowl_modes` (a flexible bowl's modes above the feeder's band) and
:mod:`.identification` (:func:`identify`); their old spellings
``feeder_model.measurement.frf``, ``.modal`` and ``.identify`` are the same modules under their
old names (``.identify`` through ``sys.modules``: the face's ``identify`` is the function).
"""

from feeder_model.core.old_spellings import alias_modules as _alias_modules

from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.frf_estimation import FrfEstimate, estimate_h1
from feeder_model.measurement.identification import RESPONSE_QUANTITIES, Identification, identify
from feeder_model.measurement.modal_fit import IdentifiedMode, identify_modes
from feeder_model.measurement.readers import read_csv, read_data, read_mcap, read_uff
from feeder_model.measurement.records import FrfRecord, TimeRecord

#: Old module name under measurement -> the module it is now (issue 26).
MOVED_MODULES = {"frf": "feeder_model.measurement.frf_estimation",
                 "modal": "feeder_model.measurement.modal_fit",
                 "identify": "feeder_model.measurement.identification"}
_alias_modules(__name__, MOVED_MODULES, globals(), shadowed=("identify",))

__all__ = ["FrfEstimate", "FrfRecord", "IdentifiedMode", "Identification", "MeasurementError",
           "RESPONSE_QUANTITIES", "TimeRecord", "estimate_h1", "identify", "identify_modes",
           "read_csv", "read_data", "read_mcap", "read_uff"]
