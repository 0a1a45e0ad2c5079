"""The electromagnet's magnetic circuit (paper section 3.4, eq. 19) and the supply commands.

One coil per magnet, every coil fed the same voltage. With ``k = mu0 N^2 S`` (H m) and the
reluctance length ``a / mu_r + u`` (m) of the iron path and the air gap ``u``::

    L(u) = k / (a/mu_r + u),     F = 1/2 i^2 |dL/du| = 1/2 i^2 k / (a/mu_r + u)^2.

With the flux linkage ``lambda = L i`` (Wb) as the state, ``F = lambda^2 / (2 k)`` and
``i = lambda (a/mu_r + u) / k``; the voltage equation is ``d lambda/dt = V - R i``. The flux
density in the gap is ``B = lambda / (N S)`` (T).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from feeder_model.core.errors import DriveCommandError, FeederConfigError
from feeder_model.core.parameters import COIL_KEYS, FeederParameters

#: Vacuum permeability mu_0 (H/m), CODATA 2018 (4 pi 1e-7 to 1e-9).
MU0 = 1.25663706212e-6
#: The supplies: ``half_wave`` (series diode, or a thyristor fired at ``firing_angle_deg``)
#: and ``full_wave`` (bipolar AC, no rectifier: the bowl vibrates at twice the frequency).
SUPPLY_WAVEFORMS = ("half_wave", "full_wave")
#: Largest supply voltage amplitude accepted (V): beyond it a unit is wrong.
MAX_SUPPLY_VOLTAGE_V = 1e5


@dataclass(frozen=True)
class Coil:
    """The magnetic circuit of one electromagnet, SI units.

    Attributes
    ----------
    turns : int
        N_e.
    resistance_ohm : float
        R_b.
    pole_area_m2 : float
        S.
    air_gap_m : float
        Gap at rest u_0.
    iron_length_m : float
        ``a / mu_r``, the iron path as an equivalent air length.
    gap_stop_m : float
        Gap at which the armature strikes.
    saturation_t : float or None
        Flux density above which the linear circuit does not hold (None: unchecked).
    magnets : int
        n_e, coils fed in parallel.
    """

    turns: int
    resistance_ohm: float
    pole_area_m2: float
    air_gap_m: float
    iron_length_m: float
    gap_stop_m: float
    saturation_t: Optional[float]
    magnets: int

    @property
    def k(self) -> float:
        """``mu0 N^2 S`` (H m): ``L = k / (a/mu_r + u)``."""
        return MU0 * self.turns ** 2 * self.pole_area_m2

    def inductance(self, gap_m: float) -> float:
        """Inductance L(u) of one coil (H) at the gap ``gap_m`` (m)."""
        return self.k / (self.iron_length_m + gap_m)

    def time_constant(self, gap_m: float) -> float:
        """Electrical time constant L(u) / R (s)."""
        return self.inductance(gap_m) / self.resistance_ohm


def coil_from_parameters(params: FeederParameters) -> Coil:
    """The :class:`Coil` of a parameter set, or :class:`FeederConfigError` without one."""
    if not params.has_coil:
        raise FeederConfigError(
            f"{COIL_KEYS[0]}: missing, the supply-voltage drive needs the coil parameters "
            f"({', '.join(COIL_KEYS)})")
    return Coil(turns=params.coil_turns, resistance_ohm=params.coil_resistance,
                pole_area_m2=params.pole_area, air_gap_m=params.air_gap,
                iron_length_m=params.iron_path_length / params.iron_relative_permeability,
                gap_stop_m=params.gap_stop_m, saturation_t=params.saturation_flux_density,
                magnets=params.magnet_count)


def eq19_force(params: FeederParameters, voltage_v: float,
               air_gap_m: Optional[float] = None) -> float:
    """The paper's static force of one magnet (eq. 19), N, as printed.

    ``F = N_e^2 S mu0 V^2 / (2 R_b^2 (a/mu_r + u)^2)``: a DC current ``V / R_b`` through a coil
    at a fixed gap. The paper notes it cannot be used directly in operation (the gap moves and
    the inductance delays the current): compare :meth:`FeederModel.supply_steady_state`.

    Parameters
    ----------
    params : FeederParameters
        With the coil parameters.
    voltage_v : float
        Voltage across the coil (V), >= 0.
    air_gap_m : float, optional
        Gap u (m); default ``params.air_gap``.

    Raises
    ------
    FeederConfigError
        Without the coil parameters.
    DriveCommandError
        For a negative or non-finite voltage or gap.
    """
    coil = coil_from_parameters(params)
    voltage = check_supply_voltage(voltage_v)
    gap = coil.air_gap_m if air_gap_m is None else _check_gap(air_gap_m)
    return (coil.turns ** 2 * coil.pole_area_m2 * MU0 * voltage ** 2
            / (2.0 * coil.resistance_ohm ** 2 * (coil.iron_length_m + gap) ** 2))


def _number(name: str, value, unit: str) -> float:
    """``value`` as a finite float, or one :class:`DriveCommandError` naming ``name``.

    An array of any shape but 0-d is refused as not one number (issue 25 item 28: a
    one-element array reached ``float()`` and raised numpy's raw TypeError).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(
            value, "__float__"):
        raise DriveCommandError(f"{name}={value!r}: must be a number ({unit})")
    shape = getattr(value, "shape", ())
    if shape != ():
        raise DriveCommandError(f"{name}={value!r}: must be one number ({unit}), not an array "
                                f"of shape {tuple(shape)}")
    number = float(value)
    if not math.isfinite(number):
        raise DriveCommandError(f"{name}={number!r}: must be finite ({unit})")
    return number


def check_supply_voltage(voltage_v) -> float:
    """A supply voltage amplitude (V) in [0, :data:`MAX_SUPPLY_VOLTAGE_V`], as float."""
    number = _number("supply_voltage", voltage_v, "V")
    if not 0.0 <= number <= MAX_SUPPLY_VOLTAGE_V:
        raise DriveCommandError(f"supply_voltage={number!r}: must be in "
                                f"[0, {MAX_SUPPLY_VOLTAGE_V:g}] V (an amplitude)")
    return number


def check_firing_angle(firing_angle_deg) -> float:
    """A thyristor firing angle (deg) in [0, 180), as float."""
    number = _number("firing_angle_deg", firing_angle_deg, "deg")
    if not 0.0 <= number < 180.0:
        raise DriveCommandError(f"firing_angle_deg={number!r}: must be in [0, 180) deg "
                                "(the delay after the rising zero crossing of the voltage)")
    return number


def vibration_frequency_hz(waveform: str, frequency_hz: float) -> float:
    """The bowl's vibration frequency (Hz) under a supply, or a force waveform, of frequency f.

    ``full_wave`` (unrectified AC, force ~ cos^2): 2 f; ``half_wave`` and ``sine``: f. The one
    rule for every check made at the vibration frequency (the rigid-body validity limit, the
    margin to the natural frequencies).
    """
    return (2.0 if waveform == "full_wave" else 1.0) * frequency_hz


def check_supply_waveform(waveform) -> str:
    """A supply waveform name of :data:`SUPPLY_WAVEFORMS`."""
    if not isinstance(waveform, str) or waveform not in SUPPLY_WAVEFORMS:
        raise DriveCommandError(f"waveform={waveform!r}: unknown supply, expected one of "
                                f"{', '.join(SUPPLY_WAVEFORMS)}")
    return waveform


def _check_gap(gap_m) -> float:
    number = _number("air_gap_m", gap_m, "m")
    if number < 0.0:
        raise DriveCommandError(f"air_gap_m={number!r}: must be >= 0 m")
    return number
