"""Settings of the ROS node that are not feeder parameters (pure Python, no ROS import).

They live in the same params file as the feeder parameters; the core's loader skips them and
the node declares them with these specs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import ParameterSpec

#: The node settings (not feeder parameters): name, type, default, range, description.
NODE_SETTING_SPECS: tuple = (
    ParameterSpec("frame_id", "str", "", "frame_id of the stamped predictions "
                  "(REP-103: z up along the feeder axis)"),
    ParameterSpec("publish_rate", "float", "Hz", "Rate at which the last prediction is "
                  "republished; 0 = publish only when a command or parameter changes",
                  low=0.0, high=1000.0),
    ParameterSpec("resonance_warning_band", "float", "", "Diagnostics WARN when the drive "
                  "frequency is within this fraction of a natural frequency, |f - fn| / fn "
                  "(0.02 = 2 %; 0 disables)", low=0.0, high=1.0),
    ParameterSpec("stale_timeout", "float", "s", "Diagnostics WARN when no drive command has "
                  "arrived for this long (0 disables)", low=0.0, high=86400.0),
    ParameterSpec("hammering_margin", "float", "m", "Under a drive/voltage command, diagnostics "
                  "WARN when the least air gap comes this close to gap_stop (0 = 10 % of "
                  "air_gap); ERROR when the armature strikes", low=0.0, high=0.05),
)
NODE_SETTING_DEFAULTS = {"frame_id": "feeder_base", "publish_rate": 0.0,
                         "resonance_warning_band": 0.02, "stale_timeout": 0.0,
                         "hammering_margin": 0.0}
#: The names of :data:`NODE_SETTING_SPECS`.
NODE_SETTING_NAMES = tuple(spec.name for spec in NODE_SETTING_SPECS)
_SPECS = {spec.name: spec for spec in NODE_SETTING_SPECS}


def validate_setting(name: str, value: Any) -> Any:
    """Validate one node setting; :class:`FeederConfigError` naming it otherwise."""
    spec = _SPECS[name]
    if spec.kind == "str":
        if not isinstance(value, str):
            raise FeederConfigError(f"{name}={value!r}: must be a string")
        if name == "frame_id" and (not value or any(c.isspace() for c in value)):
            raise FeederConfigError(f"{name}={value!r}: must be a non-empty name without spaces")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FeederConfigError(f"{name}={value!r}: must be a number ({spec.unit or '-'})")
    number = float(value)
    if not math.isfinite(number) or not spec.low <= number <= spec.high:
        raise FeederConfigError(f"{name}={value!r}: must be in {spec.range_text} {spec.unit}".rstrip())
    return number


@dataclass(frozen=True)
class NodeSettings:
    """The node's own settings, validated (see :data:`NODE_SETTING_SPECS` for units).

    Attributes
    ----------
    frame_id : str
        frame_id of the stamped predictions.
    publish_rate : float
        Republishing rate of the last prediction (Hz), 0 = on change only.
    resonance_warning_band : float
        Relative band around each natural frequency that gives a WARN (dimensionless).
    stale_timeout : float
        Age of the last command that gives a WARN (s), 0 = never.
    hammering_margin : float
        Least gap above the stop that gives a WARN under a voltage drive (m), 0 = 10 % of
        ``air_gap``.
    """

    frame_id: str = NODE_SETTING_DEFAULTS["frame_id"]
    publish_rate: float = NODE_SETTING_DEFAULTS["publish_rate"]
    resonance_warning_band: float = NODE_SETTING_DEFAULTS["resonance_warning_band"]
    stale_timeout: float = NODE_SETTING_DEFAULTS["stale_timeout"]
    hammering_margin: float = NODE_SETTING_DEFAULTS["hammering_margin"]

    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "NodeSettings":
        """Validated settings from a mapping of some of the setting names (others default).

        Raises
        ------
        FeederConfigError
            For an unknown name or an invalid value, naming it.
        """
        values = {}
        for name, value in mapping.items():
            if name not in _SPECS:
                raise FeederConfigError(f"{name}: not a node setting")
            values[name] = validate_setting(name, value)
        return cls(**values)

    def replace(self, **changes) -> "NodeSettings":
        """A validated copy with some settings changed."""
        return NodeSettings.from_mapping({**dataclasses.asdict(self), **changes})
