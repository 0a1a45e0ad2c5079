"""The prediction service: what a feeder-model node does, in pure Python (no ROS import).

:class:`FeederService` holds the model in force, the drive state (commanded frequency and
magnet force), the counters and the status, and decides what a drive command or a parameter
update produces. The ROS front ends (``feeder_model_node``, the managed node, the line
process) only translate: message fields in, :class:`CommandOutcome` and :class:`Status` out.
Everything here is unit-tested without DDS.

Times are seconds on the node's clock (ROS time or sim time), passed in by the caller, so the
service never reads a clock itself.

>>> import feeder_model
>>> from feeder_model.core.status import Level
>>> from feeder_model.service import FeederService
>>> service = FeederService(feeder_model.load("bfv"))
>>> outcome = service.frequency_command(49.0, now_s=0.0)
>>> round(outcome.prediction.floor_forces["vertical"], 1)
65.4
>>> service.status(now_s=0.1).level is Level.OK
True
>>> service.amplitude_command(float("nan"), now_s=0.2).rejection
'drive/amplitude: magnet_force_n=nan: must be finite'
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Mapping, NamedTuple, Optional

from feeder_model.conveying.solver import REQUIRED_TRACK_KEYS, FeedResult, convey_feeder
from feeder_model.core.drive import (MAX_FREQUENCY_HZ, MIN_FREQUENCY_HZ, check_frequency,
                                     check_magnet_force)
from feeder_model.core.errors import DriveCommandError, FeederModelError
from feeder_model.core.monitoring import resonance_margin
from feeder_model.core.node_settings import NodeSettings
from feeder_model.core.outputs import Prediction
from feeder_model.core.parameters import parameters_from_mapping
from feeder_model.core.status import Finding, Level, Status, merge_findings
from feeder_model.model import FeederModel
from feeder_model.service.checks import FREQUENCY_TOPIC, STATUS_CHECKS

#: At most this many per-command ERROR reports a second (a flood of garbage must not flood
#: every diagnostics aggregator on the line); the counters stay exact and the full status
#: follows on the periodic diagnostics.
REJECTION_REPORTS_PER_S = 10.0
#: Drive periods the service's conveying simulates at most when the part's motion has no
#: periodic steady state (chaotic bouncing; ``period_cycles`` 0): 200 bounds one computation
#: to ~15 ms where the offline default (2000) took 140 ms at BFT 49.98 Hz and stalled a node's
#: command stream. Periodic motions converge long before; only the chaotic mean is coarser.
CONVEYING_MAX_CYCLES = 200
AMPLITUDE_TOPIC = "drive/amplitude"
VOLTAGE_TOPIC = "drive/voltage"
#: Default hammering margin (fraction of ``air_gap``) when the setting is 0.
DEFAULT_HAMMERING_FRACTION = 0.1


class CommandOutcome(NamedTuple):
    """What one drive command produced.

    Attributes
    ----------
    prediction : Prediction or None
        The new prediction to publish (None: nothing to publish).
    rejection : str or None
        Why the command was rejected (topic and reason); None if accepted.
    report_rejection : bool
        Publish a per-command ERROR now (False when rate-limited; see
        :data:`REJECTION_REPORTS_PER_S`).
    status_changed : bool
        The status level changed (resonance band entered or left, recovery from a
        rejection, validity limit crossed, drive switched on or off): publish the status now.
    """

    prediction: Optional[Prediction]
    rejection: Optional[str]
    report_rejection: bool
    status_changed: bool


@dataclass(frozen=True)
class Update:
    """A validated parameter update, ready for :meth:`FeederService.apply`.

    Attributes
    ----------
    model : FeederModel or None
        The new model (None: the feeder parameters are unchanged).
    settings : NodeSettings
        The settings in force after the update.
    changed : tuple of str
        The names that change.
    """

    model: Optional[FeederModel]
    settings: NodeSettings
    changed: tuple


class FeederService:
    """The state and the rules of a prediction node.

    Parameters
    ----------
    model : FeederModel
        The model in force at start.
    settings : NodeSettings, optional
        Node settings (defaults otherwise).
    """

    def __init__(self, model: FeederModel, settings: Optional[NodeSettings] = None):
        self.model = model
        self.settings = NodeSettings() if settings is None else settings
        self.frequency_hz: Optional[float] = None
        self.magnet_force_n: Optional[float] = None  # None: the magnet_force parameter
        # The newest drive command of either kind wins: a drive/voltage sets this (V
        # amplitude, half-wave), a drive/amplitude clears it.
        self.supply_voltage_v: Optional[float] = None
        self.supply = None  # SupplySteadyState of self.prediction under a voltage drive
        self.prediction: Optional[Prediction] = None
        self.accepted = 0
        self.rejected = 0
        self.last_rejection: Optional[str] = None
        self.last_command_s: Optional[float] = None
        self._last_report_s = -math.inf
        self._level_key = self._operating_key()
        self.feed: Optional[FeedResult] = None  # conveying of self.prediction, once computed
        self._feed_of = None  # the prediction self.feed belongs to
        self._conveying_key = None  # the conveying WARN last reported

    @classmethod
    def from_mappings(cls, feeder: Mapping, settings: Mapping = ()) -> "FeederService":
        """A service from a feeder-parameter mapping and a node-settings mapping (validated).

        Raises
        ------
        FeederConfigError
            Naming the first bad parameter or setting.
        """
        return cls(FeederModel(parameters_from_mapping(feeder)),
                   NodeSettings.from_mapping(dict(settings)))

    # ------------------------------------------------------------------ commands
    def frequency_command(self, value, now_s: float) -> CommandOutcome:
        """A ``drive/frequency`` command (Hz): predict, or reject keeping the last state."""
        # The common case in one comparison (NaN and inf fail it); the rest gets the full check.
        if not (type(value) is float and MIN_FREQUENCY_HZ <= value <= MAX_FREQUENCY_HZ):
            try:
                value = check_frequency(value)
            except DriveCommandError as exc:
                return self._reject(FREQUENCY_TOPIC, exc, now_s)
        self.frequency_hz = value
        return self._accept(now_s)

    def amplitude_command(self, value, now_s: float) -> CommandOutcome:
        """A ``drive/amplitude`` command (N per magnet, 0 = drive off)."""
        try:
            force = check_magnet_force(value)
        except DriveCommandError as exc:
            return self._reject(AMPLITUDE_TOPIC, exc, now_s)
        self.magnet_force_n = force
        self.supply_voltage_v = None
        return self._accept(now_s)

    def voltage_command(self, value, now_s: float) -> CommandOutcome:
        """A ``drive/voltage`` command (V, amplitude of a half-wave supply at the commanded
        frequency): the coils and the moving gap decide the force (needs the coil)."""
        from feeder_model.electromagnet.coil import check_supply_voltage, coil_from_parameters
        try:
            coil_from_parameters(self.model.params)
            voltage = check_supply_voltage(value)
        except FeederModelError as exc:
            return self._reject(VOLTAGE_TOPIC, exc, now_s)
        previous = self.supply_voltage_v
        self.supply_voltage_v = voltage
        try:
            return self._accept(now_s)
        except FeederModelError as exc:  # no steady state: keep the last valid state
            self.supply_voltage_v = previous
            return self._reject(VOLTAGE_TOPIC, exc, now_s)

    def _predict(self, model: FeederModel) -> Prediction:
        """The prediction of the current drive by ``model`` (and its supply steady state).

        Under a voltage drive the vibration topics carry the linear response to the force's
        harmonic at the vibration frequency (``equivalent_magnet_force_n``).
        """
        if self.supply_voltage_v is None:
            self.supply = None
            return model.predict(self.frequency_hz, self.magnet_force_n)
        with warnings.catch_warnings():  # saturation: reported in the diagnostics
            warnings.simplefilter("ignore", RuntimeWarning)
            supply = model.supply_steady_state(self.frequency_hz, self.supply_voltage_v)
        prediction = model.predict(supply.vibration_frequency_hz,
                                   supply.equivalent_magnet_force_n)
        self.supply = supply
        return prediction

    def _accept(self, now_s: float) -> CommandOutcome:
        prediction = None
        if self.frequency_hz is not None:
            # One reference: the whole prediction comes from one model.
            prediction = self._predict(self.model)
            self.prediction = prediction
        self.accepted += 1
        recovered = self.last_rejection is not None
        self.last_rejection = None
        self.last_command_s = now_s
        return CommandOutcome(prediction, None, False, self._level_changed() or recovered)

    def _reject(self, topic: str, exc: Exception, now_s: float) -> CommandOutcome:
        self.rejected += 1
        self.last_rejection = f"{topic}: {exc}"
        report = now_s - self._last_report_s >= 1.0 / REJECTION_REPORTS_PER_S
        if report:
            self._last_report_s = now_s
        return CommandOutcome(None, self.last_rejection, report, False)

    # ------------------------------------------------------------------ parameter updates
    def prepare(self, feeder: Optional[Mapping] = None, settings: Mapping = ()) -> Update:
        """Validate a parameter update without changing anything (a ROS on-set callback).

        Parameters
        ----------
        feeder : Mapping, optional
            The complete prospective feeder-parameter mapping (None: unchanged).
        settings : Mapping
            Node settings that change.

        Raises
        ------
        FeederModelError
            Naming the parameter; the service is unchanged.
        """
        changed = tuple(sorted(settings))
        new_settings = self.settings.replace(**settings) if settings else self.settings
        model = None
        if feeder is not None:
            model = FeederModel(parameters_from_mapping(feeder))
            old, new = self.model.params.to_mapping(), model.params.to_mapping()
            changed += tuple(sorted(k for k in old.keys() | new.keys()
                                    if old.get(k) != new.get(k)))
        return Update(model, new_settings, changed)

    def apply(self, update: Update) -> Optional[Prediction]:
        """Put a prepared update in force (one reference swap each); the new prediction.

        Returns the prediction for the current drive from the new model, or None when the
        feeder parameters did not change or no frequency has been commanded.
        """
        self.settings = update.settings
        if update.model is not None:
            self.model = update.model
            if self.supply_voltage_v is not None and not update.model.params.has_coil:
                # the coil is gone: back to the magnet_force drive (and no supply state of
                # the old coil left for the level's gap test, which needs the new air_gap)
                self.supply_voltage_v = None
                self.supply = None
        self._level_key = self._operating_key()
        if update.model is None or self.frequency_hz is None:
            return None
        self.prediction = self._predict(update.model)
        return self.prediction

    # ------------------------------------------------------------------ conveying
    @property
    def conveys(self) -> bool:
        """True when the model has the track parameters that conveying needs."""
        params = self.model.params
        return all(getattr(params, key) is not None for key in REQUIRED_TRACK_KEYS)

    def conveying(self) -> Optional[FeedResult]:
        """The parts' conveying at the current prediction (computed once per prediction).

        Returns None when no frequency has been commanded or the track is not configured.
        ~0.1-1 ms (an event-driven solution of the part's motion): the ROS front ends call it
        after the vibration is published, for the latest prediction only.
        """
        prediction = self.prediction
        if prediction is None or not self.conveys:
            return None
        if self._feed_of is not prediction:
            # predict() again inside (2 us): the same model, drive and numbers as prediction
            self.feed = convey_feeder(self.model, prediction.frequency_hz,
                                      prediction.magnet_force_n,
                                      max_cycles=CONVEYING_MAX_CYCLES)
            self._feed_of = prediction
        return self.feed

    def parts_angular_velocity(self, feed: FeedResult) -> float:
        """The parts' mean angular velocity about the bowl axis (rad/s, positive along
        +theta_p): the along-track velocity's horizontal part over the track radius. The track
        rises towards +theta_p for track_angle_deg >= 0, towards -theta_p below 0. Not for
        a runaway (``feed.runaway``: no mean velocity)."""
        params = self.model.params
        alpha = math.radians(params.track_angle_deg or 0.0)
        direction = 1.0 if alpha >= 0.0 else -1.0
        return direction * feed.mean_velocity * math.cos(alpha) / params.track_radius

    def conveying_level_changed(self) -> bool:
        """Whether the conveying WARN (backwards / not at all) started or ended with the
        latest :meth:`conveying` (publish the status at once)."""
        key = self._conveying_warning()
        if key != self._conveying_key:
            self._conveying_key = key
            return True
        return False

    def _conveying_warning(self) -> Optional[str]:
        """The conveying WARN message for the current prediction, or None."""
        feed = self.feed if self._feed_of is self.prediction else None
        if feed is None or feed.magnet_force_n == 0.0:
            return None
        if feed.runaway:
            params = self.model.params
            return (f"parts run away down the track at {feed.frequency_hz:g} Hz: the track "
                    f"({abs(params.track_angle_deg or 0.0):g} deg) is steeper than the friction "
                    f"angle atan(friction_coefficient={params.friction_coefficient:g}) = "
                    f"{math.degrees(math.atan(params.friction_coefficient)):.3g} deg, mean "
                    f"acceleration {feed.conveying.mean_acceleration:.3g} m/s^2: no feed rate")
        if feed.regime == "rest" or feed.mean_velocity == 0.0:
            return (f"parts do not move at {feed.frequency_hz:g} Hz (regime rest, throw number "
                    f"{feed.throw_number:.3g})")
        if feed.mean_velocity < 0.0:
            return (f"parts convey backwards, {1e3 * feed.mean_velocity:.3g} mm/s "
                    f"({feed.feed_rate:.3g} parts/min) at {feed.frequency_hz:g} Hz")
        return None

    # ------------------------------------------------------------------ status
    @property
    def magnet_force_in_force_n(self) -> float:
        """The force of the current drive (N): the last command, else the parameter."""
        if self.magnet_force_n is None:
            return self.model.params.magnet_force
        return self.magnet_force_n

    def _operating_key(self) -> tuple:
        """What decides the status level of the operating point (resonance band, validity
        limit, drive off), for noticing a change at once."""
        f = self.frequency_hz
        if f is None:
            return (None,)
        band = self.settings.resonance_warning_band
        near = resonance_margin(self.model.natural_frequencies, f).within(band)
        return (near, f > self.model.validity_limit_hz,
                self.magnet_force_in_force_n == 0.0, self._gap_level())

    def _gap_level(self):
        """``None`` (no voltage drive), ``"ok"``, ``"near"`` (within the hammering margin) or
        ``"contact"`` for the current supply steady state."""
        supply = self.supply
        if supply is None:
            return None
        if supply.hammering:
            return "contact"
        params = self.model.params
        margin = self.settings.hammering_margin or DEFAULT_HAMMERING_FRACTION * params.air_gap
        return "near" if supply.min_air_gap_m < params.gap_stop_m + margin else "ok"

    def _level_changed(self) -> bool:
        key = self._operating_key()
        if key != self._level_key:
            self._level_key = key
            return True
        return False

    def status(self, now_s: float, inactive: bool = False) -> Status:
        """The status at ``now_s``: OK, WARN (resonance band, above the validity limit,
        stale) or ERROR (the last command was rejected).

        Parameters
        ----------
        now_s : float
            The node's clock (s).
        inactive : bool
            A managed node that is not active: commands are not predicted (WARN).
        """
        findings = [check(self, now_s) for check in STATUS_CHECKS]
        if inactive:
            findings.append(Finding(Level.WARN, "inactive: drive commands are not predicted",
                                    overrides=True))
        return merge_findings(findings)

    def rejection_status(self) -> Status:
        """The lean ERROR status of a rejected command (the counters, the reason)."""
        return Status(Level.ERROR, f"rejected {self.last_rejection}",
                      (("commands_rejected", str(self.rejected)),
                       ("commands_accepted", str(self.accepted))))
