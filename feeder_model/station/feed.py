"""The feeder's conveying as the bowl empties and the drive ramps: a table to interpolate.

The controller holds the drive at ``f_res (1 - resonance_offset)`` (``f_res``: the natural
frequency of the current parts mass inside ``frequency_band``) and the vertical bowl
acceleration at ``target_bowl_acceleration`` (the force limited to ``max_force``); a soft
start or stop scales the force by the ramp's fraction ``r`` in [0, 1]. The conveying
velocity at each (parts mass, r) comes from the conveying model
(:func:`feeder_model.conveying.solver.convey_feeder`) on a grid, and is interpolated
bilinearly in between, so an hour of station time costs a table, not a conveying solution
per part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from feeder_model.conveying.solver import convey_feeder, track_parameters
from feeder_model.core.errors import ConveyingError, FeederConfigError
from feeder_model.core.outputs import ACCELERATION_KEYS
from feeder_model.model import FeederModel

#: Index of the bowl's vertical acceleration in ``Prediction.acceleration``.
BOWL_VERTICAL = ACCELERATION_KEYS.index("bowl_vertical")
#: Ramp fractions of the table (finer near the start of conveying, where it turns on).
RAMP_POINTS = 21
MASS_POINTS = 6


@dataclass(frozen=True)
class Drive:
    """The drive the controller holds at one parts mass, at full amplitude.

    Attributes
    ----------
    parts_mass : float
        kg.
    frequency_hz : float
        ``f_res (1 - resonance_offset)`` (Hz).
    magnet_force_n : float
        Peak force of one magnet for the target acceleration, at most ``max_force`` (N).
    bowl_vertical : float
        The bowl's vertical acceleration at that force (m/s^2, zero-to-peak).
    force_limited : bool
        The target acceleration needs more than ``max_force``: the force is held at the
        limit and ``bowl_vertical`` is below the target (the controller's "force-limited").
    target_bowl_acceleration : float
        The target (m/s^2).
    max_force : float
        The force limit (N).
    """

    parts_mass: float
    frequency_hz: float
    magnet_force_n: float
    bowl_vertical: float
    force_limited: bool = False
    target_bowl_acceleration: float = float("nan")
    max_force: float = float("nan")

    def force_limited_text(self, part_mass: float) -> str:
        """One line as the controller's WARN says it, with the bowl's parts count."""
        return (f"force-limited: target_bowl_acceleration {self.target_bowl_acceleration:g} "
                f"m/s^2 needs more than max_force {self.max_force:g} N at "
                f"{self.frequency_hz:.2f} Hz with {self.parts_mass / part_mass:.0f} parts in "
                f"the bowl; the station ran at {self.bowl_vertical:.2f} m/s^2")


def held_drive(model: FeederModel, drive) -> Drive:
    """The full-amplitude drive the controller holds for ``model`` (its parts mass).

    Parameters
    ----------
    model : FeederModel
    drive : DriveSettings

    Raises
    ------
    FeederConfigError
        If no natural frequency of the model lies in ``frequency_band``.
    """
    lo, hi = drive.frequency_band
    inside = [f for f in model.natural_frequencies if lo <= f <= hi]
    if not inside:
        raise FeederConfigError(
            f"frequency_band={list(drive.frequency_band)!r}: no natural frequency of the "
            f"feeder at parts_mass {model.params.parts_mass:g} kg in it (natural frequencies "
            f"{', '.join(f'{f:.2f}' for f in model.natural_frequencies)} Hz)")
    centre = 0.5 * (lo + hi)
    f_res = min(inside, key=lambda f: abs(f - centre))
    frequency = f_res * (1.0 - drive.resonance_offset)
    per_newton = model.predict(frequency, 1.0).acceleration[BOWL_VERTICAL]
    needed = drive.target_bowl_acceleration / per_newton
    force = min(drive.max_force, needed)
    return Drive(model.params.parts_mass, frequency, force, force * per_newton,
                 needed > drive.max_force, drive.target_bowl_acceleration, drive.max_force)


class FeedTable:
    """Conveying velocity over (parts in the bowl, ramp fraction), from the conveying model.

    Parameters
    ----------
    model : FeederModel
        The feeder (its ``parts_mass`` is replaced by ``count x part_mass``).
    drive : DriveSettings
    part_mass : float
        kg per part.
    counts : sequence of int
        Parts counts that must be grid nodes (the initial and the hopper's level); the grid
        spans 0 to their maximum.

    Raises
    ------
    ConveyingError
        If the track parameters are missing, or the parts do not climb at full drive.
    """

    def __init__(self, model: FeederModel, drive, part_mass: float, counts):
        self.part_pitch = track_parameters(model.params).part_pitch
        top = max(max(counts), 1)
        grid = set(np.linspace(0.0, top, MASS_POINTS).round(6).tolist())
        grid.update(float(c) for c in counts)
        self.counts = np.array(sorted(grid))
        self.ramp = np.linspace(0.0, 1.0, RAMP_POINTS)
        self.drives = []
        velocity = np.empty((self.counts.size, self.ramp.size))
        for i, count in enumerate(self.counts):
            loaded = model.with_parameters(parts_mass=float(count) * part_mass)
            held = held_drive(loaded, drive)
            self.drives.append(held)
            for j, r in enumerate(self.ramp):
                velocity[i, j] = 0.0 if r == 0.0 else convey_feeder(
                    loaded, held.frequency_hz, r * held.magnet_force_n).mean_velocity
            if not velocity[i, -1] > 0.0:
                raise ConveyingError(
                    f"target_bowl_acceleration={drive.target_bowl_acceleration:g}: the parts "
                    f"do not climb the track at {held.frequency_hz:.2f} Hz with "
                    f"{int(count)} parts in the bowl (mean velocity "
                    f"{velocity[i, -1] * 1e3:.3g} mm/s); raise the target")
        #: Velocities are clipped at 0: a part does not slide back down onto the tooling.
        self.velocity = np.maximum(velocity, 0.0)
        #: The held drives that the force limit keeps below the target (by parts count).
        self.force_limited = tuple(d for d in self.drives if d.force_limited)
        self._counts = self.counts.tolist()
        self._rows = self.velocity.tolist()
        self._last_count = None

    def velocity_at(self, count: float, ramp: float) -> float:
        """Conveying velocity (m/s) with ``count`` parts in the bowl at ramp fraction ``ramp``."""
        counts = self._counts
        if count <= counts[0]:
            i, u = 0, 0.0
        elif count >= counts[-1]:
            i, u = len(counts) - 2, 1.0
        else:
            i = int(np.searchsorted(self.counts, count, side="right")) - 1
            u = (count - counts[i]) / (counts[i + 1] - counts[i])
        x = min(max(ramp, 0.0), 1.0) * (RAMP_POINTS - 1)
        j = min(int(x), RAMP_POINTS - 2)
        w = x - j
        a, b = self._rows[i], self._rows[i + 1]
        low = a[j] + w * (a[j + 1] - a[j])
        high = b[j] + w * (b[j + 1] - b[j])
        return low + u * (high - low)

    def feed_rate_at(self, count: float, ramp: float) -> float:
        """Parts leaving the bowl onto the tooling (parts/s): velocity / ``part_pitch``."""
        return self.velocity_at(count, ramp) / self.part_pitch
