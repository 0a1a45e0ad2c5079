"""The controllers: the reference controller (resonance search, amplitude loop, frequency
tracking, load estimate), its voltage output, track control, supervision, and the closed loop
that runs them against a plant without ROS.

The plants and the sensing that lived here before are :mod:`feeder_model.plant` and
:mod:`feeder_model.sensing`; their old spellings (``feeder_model.control.lockin``, ...) keep
working: each is the same module object as its new one.
"""

import importlib as _importlib
import sys as _sys

#: old module name under control -> its package now
_MOVED = {"virtual_feeder": "plant", "virtual_supply": "plant", "station_feeder": "plant",
          "raw_link": "plant", "lockin": "sensing", "stream_lockin": "sensing",
          "stream_health": "sensing"}
for _name, _package in _MOVED.items():
    _module = _importlib.import_module(f"feeder_model.{_package}.{_name}")
    _sys.modules[f"{__name__}.{_name}"] = _module
    globals()[_name] = _module
del _name, _package, _module
