"""The controller's load estimate (``estimate_load``): the parts mass from the measured phase.

The phase at the drive frequency, low-passed over ``estimate_tau_s`` (a running mean until
that is covered), is inverted through the model's phase as a function of the parts mass
(:func:`scipy.optimize.brentq`, :meth:`LoadEstimator.invert_phase`): near resonance the phase
moves about 1 deg per kg for the BFV, where its resonance moves only 0.07 % per kg. The phase
is paired with the frequency it reflects, the command of ``1/(zeta omega)`` plus half a
lock-in window ago. An estimate whose standard error (:meth:`LoadEstimator.estimate_error`:
the phase noise through the low-pass over the model's phase change per kilogram) is above
``estimate_max_error``, or that no parts mass explains, is held at the last good one (a WARN,
its ``warning``), never sent to the prediction node.
"""

from __future__ import annotations

import cmath
import collections
import math
from typing import Optional

import numpy as np
from scipy.optimize import brentq

from feeder_model.control.model_terms import phase_at
from feeder_model.sensing.lockin import DEFAULT_PERIODS, wrap_deg

#: Seconds of tracking before the load estimate starts averaging the phase (about four time
#: constants 1/(zeta omega) of the BFV's mode 3).
ESTIMATE_SETTLE_S = 1.0
#: Measurements averaged for the first estimate (at 100 Hz and 0.1 m/s^2 noise on 10 m/s^2:
#: 0.18 deg of phase, 0.2 kg); then every estimate_period_s.
ESTIMATE_FIRST_SAMPLES = 10


class LoadEstimator:
    """The parts-mass estimate, its standard error and its updates to the prediction node.

    Parameters
    ----------
    settings : ControllerSettings
        ``estimate_load``, ``estimate_tau_s``, ``estimate_period_s``, ``estimate_max_error``,
        ``parameter_step``.
    model : FeederModel
        The model the parts masses are set on; its parts mass is the first estimate.
    """

    def __init__(self, settings, model):
        self.settings = settings
        self.base_model = model
        #: The parts-mass estimate (kg) and its standard error (kg; None before the first).
        self.parts_mass = float(model.params.parts_mass)
        self.error: Optional[float] = None
        #: An estimate since the last search (only those are sent); why one is held ('').
        self.fresh = False
        self.warning = ""
        self.last_sent_s = -math.inf
        self._sent = self.parts_mass
        self._models = {}
        #: The low-passed frequency (Hz) and the variance factor of the low-pass (1/n for
        #: a mean of n independent samples).
        self.freq_avg = math.nan
        self.variance_factor = 1.0
        self.begin(-math.inf)

    def set_base_model(self, model) -> None:
        """A new model from outside; without ``estimate_load`` its parts mass is taken."""
        self.base_model = model
        self._models = {}
        if not self.settings.estimate_load:
            self.parts_mass = float(model.params.parts_mass)

    def begin(self, now_s: float) -> None:
        """Tracking starts at ``now_s`` (s): a new average after ESTIMATE_SETTLE_S."""
        self._phase_avg = None
        self._last_estimate_s = now_s
        self._tracking_since = now_s
        self._history = collections.deque()

    def lagged_frequency(self, now_s: float, frequency_hz: float, tau_s: float) -> float:
        """The drive frequency the measurement at ``now_s`` reflects (Hz): the command of
        ``tau_s + half a lock-in window`` ago, ``tau_s = 1/(zeta omega)`` (s; the bowl's
        envelope and the window lag the drive; while the phase loop moves the frequency,
        pairing the measured phase with the frequency now would read the lag as a load)."""
        history = self._history
        history.append((now_s, frequency_hz))
        lag = tau_s + 0.5 * DEFAULT_PERIODS / frequency_hz
        while len(history) > 2 and history[1][0] <= now_s - lag:
            history.popleft()
        t = now_s - lag
        if t <= history[0][0]:
            return history[0][1]
        times = [h[0] for h in history]
        return float(np.interp(t, times, [h[1] for h in history]))

    def _average(self, phase_deg: float, dt: float, frequency_hz: float) -> None:
        unit = cmath.exp(1j * math.radians(phase_deg))
        if self._phase_avg is None:
            self._phase_avg, self.freq_avg, self._averaged = unit, frequency_hz, 1
            self.variance_factor = 1.0
            return
        # a running mean until estimate_tau_s is covered, then a first-order low-pass: the
        # first estimate comes after ESTIMATE_SETTLE_S + estimate_period_s, not 2 tau
        self._averaged += 1
        a = max(min(1.0, dt / self.settings.estimate_tau_s), 1.0 / self._averaged)
        self._phase_avg += a * (unit - self._phase_avg)
        self.freq_avg += a * (frequency_hz - self.freq_avg)
        # variance of the mean of independent samples: 1/n for the running mean
        self.variance_factor = (1.0 - a) ** 2 * self.variance_factor + a * a

    def step(self, now_s: float, phase_deg: float, dt: float, frequency_hz: float,
             tau_s: float, relative_noise: Optional[float]):
        """One measured phase (deg) at ``now_s`` while tracking at ``frequency_hz``: the
        model for a new estimate, or None (none due, or held)."""
        s = self.settings
        frequency = self.lagged_frequency(now_s, frequency_hz, tau_s)
        if now_s - self._tracking_since < ESTIMATE_SETTLE_S:
            return None  # the frequency has just stopped ramping: the mode's transient is in it
        self._average(phase_deg, dt, frequency)
        first = self._averaged == ESTIMATE_FIRST_SAMPLES
        if not first and (self._averaged < ESTIMATE_FIRST_SAMPLES
                          or now_s - self._last_estimate_s < s.estimate_period_s):
            return None
        self._last_estimate_s = now_s
        measured = math.degrees(cmath.phase(self._phase_avg))
        estimate = self.invert_phase(self.freq_avg, measured)
        if estimate is None:
            self.warning = (f"load estimate held at {self.parts_mass:.3f} "
                            f"kg: no parts mass gives the phase {measured:.2f} deg")
            return None
        error = self.estimate_error(estimate, relative_noise)
        if error is not None and error > s.estimate_max_error:
            self.warning = (
                f"load estimate held at {self.parts_mass:.3f} kg: {estimate:.3f} kg "
                f"+- {error:.2f} kg is less certain than estimate_max_error "
                f"{s.estimate_max_error:g} kg")
            return None
        self.warning = ""
        self.fresh = True
        self.parts_mass = estimate
        self.error = error
        return self.model_for(estimate)

    def estimate_error(self, parts_mass: float, relative_noise: Optional[float]
                       ) -> Optional[float]:
        """The standard error of a load estimate at ``parts_mass`` (kg): the measured phase
        noise (``relative_noise``, the noise over the amplitude: rad) through the average,
        over the model's phase change per kilogram at the averaged frequency; None before the
        noise is known."""
        if relative_noise is None:
            return None
        phase_sigma = math.degrees(relative_noise) * math.sqrt(self.variance_factor)
        dm = 0.05
        low, high = max(0.0, parts_mass - dm), parts_mass + dm
        slope = wrap_deg(phase_at(self.model_for(high), self.freq_avg)
                         - phase_at(self.model_for(low), self.freq_avg)) / (high - low)
        return math.inf if slope == 0.0 else phase_sigma / abs(slope)

    def invert_phase(self, frequency_hz: float, phase_deg: float) -> Optional[float]:
        """The parts mass (kg) for which the model's acceleration phase at ``frequency_hz`` is
        ``phase_deg``, or None when no parts mass in [0, 10 x bowl mass] gives it (searched
        in the :func:`brackets` around the last estimate)."""
        def residual(mass):
            return wrap_deg(phase_at(self.model_for(mass), frequency_hz) - phase_deg)
        for a, b in brackets(self.parts_mass, 10.0 * self.base_model.params.bowl_mass):
            try:
                ra, rb = residual(a), residual(b)
            except Exception:  # noqa: BLE001 - a parts mass the parameters refuse
                continue
            if ra * rb <= 0.0 and abs(ra - rb) < 90.0:
                return float(brentq(residual, a, b, xtol=1e-3))
        return None

    def model_for(self, parts_mass: float):
        """The model for a parts mass, on a 1 g grid, cached (a model costs ~0.5 ms; an
        estimate evaluates ~10, mostly the same ones as the last estimate's)."""
        key = round(parts_mass, 3)
        cache = self._models
        model = cache.get(key)
        if model is None:
            if len(cache) > 2000:
                cache.clear()
            model = cache[key] = self.base_model.with_parameters(parts_mass=key)
        return model

    def take_update(self, now_s: float, tracking: bool) -> Optional[float]:
        """The parts mass to set on the prediction node now (None: in step already, not
        ``tracking``, or no estimate good enough)."""
        s = self.settings
        if not s.estimate_load or not self.fresh or not tracking:
            return None
        if (abs(self.parts_mass - self._sent) >= s.parameter_step
                and now_s - self.last_sent_s >= s.estimate_period_s):
            self._sent = self.parts_mass
            self.last_sent_s = now_s
            return self.parts_mass
        return None


def brackets(guess: float, high: float):
    """The parts-mass brackets (kg) a phase is inverted in, nearest first: +-1 kg and +-4 kg
    around ``guess``, then 4 kg steps outward to 0 and ``high``. Each is small enough that a
    root changes the phase residual by far less than 90 deg across it, while a wrap of the
    residual jumps by nearly 360 deg: one bracket over the whole range (the BFV's phase at
    51 Hz changes by 109 deg from 0 to 240 kg) would be refused as a wrap."""
    for width in (1.0, 4.0):
        yield max(0.0, guess - width), min(high, guess + width)
    k = 1
    while guess + 4.0 * k < high or guess - 4.0 * k > 0.0:
        if guess + 4.0 * k < high:
            yield guess + 4.0 * k, min(high, guess + 4.0 * (k + 1))
        if guess - 4.0 * k > 0.0:
            yield max(0.0, guess - 4.0 * (k + 1)), guess - 4.0 * k
        k += 1
