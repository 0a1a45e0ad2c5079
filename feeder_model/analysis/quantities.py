"""The scalar quantities of one operating point, by name and unit.

An :class:`OperatingPoint` is what a designer compares between two designs: the natural
frequencies, the shape of mode 3 (the leaf-spring mode the feeder is driven near) with the
paper's performance ratios ``zp/zb`` and ``theta_p/theta_b``, and the zero-to-peak
accelerations and floor forces at one drive frequency and magnet force.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from feeder_model.core.matrices import COORDINATES
from feeder_model.core.outputs import (ACCELERATION_KEYS, ACCELERATION_UNITS, FLOOR_FORCE_KEYS,
                                       FLOOR_FORCE_UNITS)
from feeder_model.model import FeederModel

#: Units of the mode-shape entries normalized to zb = 1 (zb in m): theta in rad/m, zp in m/m.
MODE_SHAPE_UNITS = ("-", "rad/m", "-", "rad/m")

#: Flat names of the scalar quantities of :meth:`OperatingPoint.scalars`, with their units.
SCALAR_UNITS: dict = {
    "natural_frequency_1": "Hz",
    "natural_frequency_2": "Hz",
    "natural_frequency_3": "Hz",
    "mode3_theta_b": "rad/m",
    "mode3_zp": "-",
    "mode3_theta_p": "rad/m",
    "mode3_zp_over_zb": "-",
    "mode3_theta_p_over_theta_b": "-",
    **{f"acceleration_{k}": u for k, u in zip(ACCELERATION_KEYS, ACCELERATION_UNITS)},
    **{f"floor_force_{k}": u for k, u in zip(FLOOR_FORCE_KEYS, FLOOR_FORCE_UNITS)},
}


@dataclass(frozen=True)
class OperatingPoint:
    """Modal data and the steady-state response of one design at one drive.

    Attributes
    ----------
    frequency_hz : float
        Drive frequency (Hz).
    magnet_force_n : float
        Force amplitude of one magnet (N, zero-to-peak).
    natural_frequencies_hz : tuple of float
        Modes 1-3 (Hz).
    mode3_shape : tuple of float
        Mode 3 ``(zb, theta_b, zp, theta_p)`` normalized to ``zb = 1`` (m/m, rad/m, m/m, rad/m),
        as in the paper's Table 5.
    acceleration : dict
        Zero-to-peak accelerations by :data:`~feeder_model.core.outputs.ACCELERATION_KEYS`
        (m/s^2, rad/s^2).
    floor_force : dict
        Zero-to-peak floor forces by :data:`~feeder_model.core.outputs.FLOOR_FORCE_KEYS` (N, N m).
    """

    frequency_hz: float
    magnet_force_n: float
    natural_frequencies_hz: tuple
    mode3_shape: tuple
    acceleration: dict
    floor_force: dict

    @property
    def mode3_ratios(self) -> dict:
        """The paper's performance ratios of mode 3: ``zp/zb`` and ``theta_p/theta_b`` (signed).

        Section 4: the bowl's motion is amplified relative to the base's when their absolute
        values are well above 1 (about 3 for the BFT, about 1 for the nominal BFV).
        """
        zb, theta_b, zp, theta_p = self.mode3_shape
        return {"zp/zb": zp / zb, "theta_p/theta_b": theta_p / theta_b}

    def scalars(self) -> dict:
        """Every scalar quantity by its flat name (see :data:`SCALAR_UNITS`)."""
        ratios = self.mode3_ratios
        out = {f"natural_frequency_{j + 1}": f for j, f in enumerate(self.natural_frequencies_hz)}
        out.update({"mode3_theta_b": self.mode3_shape[1], "mode3_zp": self.mode3_shape[2],
                    "mode3_theta_p": self.mode3_shape[3],
                    "mode3_zp_over_zb": ratios["zp/zb"],
                    "mode3_theta_p_over_theta_b": ratios["theta_p/theta_b"]})
        out.update({f"acceleration_{k}": v for k, v in self.acceleration.items()})
        out.update({f"floor_force_{k}": v for k, v in self.floor_force.items()})
        return out

    def to_dict(self) -> dict:
        """JSON-ready mapping (SI, zero-to-peak)."""
        return {
            "frequency_hz": self.frequency_hz,
            "magnet_force_n": self.magnet_force_n,
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
            "mode3_shape": dict(zip(COORDINATES, self.mode3_shape)),
            "mode3_ratios": self.mode3_ratios,
            "acceleration": dict(self.acceleration),
            "floor_force": dict(self.floor_force),
        }


def operating_point(model: FeederModel, frequency_hz: float,
                    magnet_force: Optional[float] = None) -> OperatingPoint:
    """The :class:`OperatingPoint` of ``model`` driven at ``frequency_hz`` (Hz).

    Parameters
    ----------
    model : FeederModel
    frequency_hz : float
        Drive frequency (Hz).
    magnet_force : float, optional
        Force amplitude of one magnet (N); default the model's ``magnet_force``.
    """
    prediction = model.predict(frequency_hz, magnet_force)
    return OperatingPoint(
        frequency_hz=prediction.frequency_hz,
        magnet_force_n=prediction.magnet_force_n,
        natural_frequencies_hz=tuple(model.natural_frequencies),
        mode3_shape=tuple(float(v) for v in model.mode_shapes[:, 2]),
        acceleration=prediction.accelerations,
        floor_force=prediction.floor_forces,
    )
