"""Supervision of a feeder controller's inputs (pure Python): measurement quality, silence.

:class:`NoiseMeter` estimates the sensor noise of a stream of lock-in measurements from
their second differences; :class:`Watchdog` counts the silence since the last measurement on
the node's clock (sim time under ``use_sim_time``), with a wall-clock backstop for a node
clock that stands still (a simulator whose ``/clock`` stopped with it).
"""

from __future__ import annotations

import cmath
import math
from typing import Optional

#: Measurements over which the noise estimate is averaged (an exponential mean; 1 s at 100 Hz).
NOISE_WINDOW = 100
#: Measurements before the noise estimate is trusted.
NOISE_MIN_SAMPLES = 20
#: Wall seconds a silence must last past the loss timeout (two watchdog periods of the node).
CONFIRM_S = 0.1


class NoiseMeter:
    """The standard deviation of the noise on each component of measured phasors.

    For phasors ``z_k = A_k e^{i theta_k}`` with independent Gaussian noise of standard
    deviation ``sigma`` on each component, the second difference ``z_k - 2 z_{k-1} + z_{k-2}``
    has a variance of ``6 sigma^2`` per component, so ``E|d2 z|^2 = 12 sigma^2``, whatever the
    signal does as long as it is smooth over three measurements (a sweep, a drain, a ramp:
    they cancel to second order). This assumes measurements with independent noise, as the
    virtual feeder's; a lock-in whose outputs overlap in time correlates their noise, and
    the estimate is then low.

    Parameters
    ----------
    window : int
        Measurements in the exponential mean of ``|d2 z|^2``.
    """

    def __init__(self, window: int = NOISE_WINDOW):
        self.window = int(window)
        self.reset()

    def reset(self) -> None:
        """Forget the measurements so far (a restarted feeder)."""
        self._z = []
        self._mean_square = 0.0
        self._amplitude = 0.0
        self._count = 0
        self.samples = 0

    def add(self, amplitude: float, phase_deg: float) -> None:
        """One measurement: amplitude (m/s^2) and phase (deg)."""
        z = cmath.rect(float(amplitude), math.radians(float(phase_deg)))
        self._count += 1
        self._amplitude += (max(1.0 / self.window, 1.0 / self._count)
                            * (float(amplitude) - self._amplitude))
        self._z.append(z)
        if len(self._z) > 3:
            self._z.pop(0)
        if len(self._z) < 3:
            return
        d2 = abs(self._z[2] - 2.0 * self._z[1] + self._z[0]) ** 2
        self.samples += 1
        a = max(1.0 / self.window, 1.0 / self.samples)
        self._mean_square += a * (d2 - self._mean_square)

    @property
    def amplitude(self) -> float:
        """The amplitude averaged over the same window (m/s^2)."""
        return self._amplitude

    def relative(self) -> Optional[float]:
        """``sigma`` over the averaged amplitude (None before it is known)."""
        sigma = self.sigma
        if sigma is None:
            return None
        return math.inf if self._amplitude <= 0.0 else sigma / self._amplitude

    @property
    def sigma(self) -> Optional[float]:
        """The noise's standard deviation per component (m/s^2); None before
        :data:`NOISE_MIN_SAMPLES` measurements."""
        if self.samples < NOISE_MIN_SAMPLES:
            return None
        return math.sqrt(self._mean_square / 12.0)


class Watchdog:
    """Seconds without a measurement, on the node's clock, for ``Controller.on_silence``.

    Under ``use_sim_time`` the node's clock is the feeder's: a feeder that slows down under
    load (fewer feeder seconds per wall second) is not silent, since its clock slows with it.
    A feeder that stops takes its clock with it: once the node's clock has stood still for
    ``clock_timeout_s`` of wall time, the silence counts as ``loss_timeout_s`` and grows with
    the wall clock from there (so the force still ramps down). Without sim time the node's
    clock never stands still and only the first rule applies.

    A silence past ``loss_timeout_s`` counts only once it has lasted ``confirm_s`` of wall
    time more: a node that was held back itself (a busy machine) finds its clock far ahead of
    the last measurement it processed, with the newer measurements still queued; they arrive
    within a few callbacks.

    Parameters
    ----------
    loss_timeout_s : float
        The controller's ``loss_timeout_s`` (s, node clock).
    clock_timeout_s : float
        Wall seconds of a node clock standing still that count as a lost feeder.
    confirm_s : float
        Wall seconds a silence past ``loss_timeout_s`` must last before it counts.
    """

    def __init__(self, loss_timeout_s: float, clock_timeout_s: float,
                 confirm_s: float = CONFIRM_S):
        self.loss_timeout_s = float(loss_timeout_s)
        self.clock_timeout_s = float(clock_timeout_s)
        self.confirm_s = float(confirm_s)
        self._measured_s: Optional[float] = None
        self._clock_s: Optional[float] = None
        self._clock_wall_s = 0.0
        self._over_since: Optional[float] = None

    def on_measurement(self, node_s: float, wall_s: float) -> None:
        """A measurement arrived at ``node_s`` (node clock, s) and ``wall_s`` (steady, s)."""
        self._measured_s = node_s
        self._clock_s, self._clock_wall_s = node_s, wall_s
        self._over_since = None

    def silent_s(self, node_s: float, wall_s: float) -> Optional[float]:
        """Seconds of silence now (None before the first measurement, and while a silence
        past ``loss_timeout_s`` awaits confirmation)."""
        if self._measured_s is None:
            return None
        if node_s != self._clock_s:
            self._clock_s, self._clock_wall_s = node_s, wall_s
        if node_s < self._measured_s:   # the node's clock went back (a restarted simulator)
            self._measured_s = node_s
        silent = node_s - self._measured_s
        stood_still = wall_s - self._clock_wall_s
        if stood_still >= self.clock_timeout_s:
            silent = max(silent, self.loss_timeout_s + stood_still - self.clock_timeout_s)
        if silent < self.loss_timeout_s:
            self._over_since = None
            return silent
        if self._over_since is None:
            self._over_since = wall_s
        return silent if wall_s - self._over_since >= self.confirm_s else None
