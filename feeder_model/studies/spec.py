"""The tolerance spec (TOL.yaml): per-parameter distributions, the operating point, criteria.

::

    parameters:                      # each: one distribution, optional truncate: [lo, hi]
      spring_stiffness: {normal: {sigma_rel: 0.05}}        # or sigma (unit), mean (default
                                                           #   the config's value)
      bowl_mass: {uniform: {rel: 0.03}}                    # or plus_minus (unit), or low, high
      mount_stiffness_vertical: {lognormal: {sigma_rel: 0.15}, truncate: [1.0e5, 3.0e5]}
    operating_point: {frequency_hz: 50.0, magnet_force: 325.0}
    # or: {frequency_hz: 50.0, target_bowl_acceleration: 20.0, max_magnet_force: 400.0}
    criteria:
      mode3_window_hz: [50.5, 53.0]
      max_floor_force_n: 120.0       # vertical and tangential (or {vertical: ., tangential: .})
      min_bowl_acceleration: 15.0    # m/s^2, bowl_vertical (or {bowl_tangential: ., ...})
      min_feed_rate: 60.0            # parts/min (needs the track parameters)
    out_of_range: count              # or truncate (samples outside the physical ranges)
    retune_springs: 2                # retune_share for adding/removing 1..2 springs
    seed: 1                          # default 0; --seed overrides

``normal``: mean (default the config's value) and ``sigma`` or ``sigma_rel`` (x mean).
``uniform``: ``rel`` (+- rel x nominal), ``plus_minus`` (+- in the unit) or ``low``/``high``.
``lognormal``: mean (default nominal) and ``sigma_rel`` (coefficient of variation), or
``median`` and ``sigma_log`` (of ln x). ``choice``: ``values`` and their probabilities ``p``
(default equally likely), e.g. ``spring_count: {choice: {values: [4, 5], p: [0.95, 0.05]}}``;
a count (``spring_count``, ``mount_count``, ``magnet_count``) takes only a choice. The damping
ratio of mode j is ``modal_damping_j`` (j = 1, 2, 3; nominal the config's
``modal_damping[j-1]``). A sample outside its parameter's physical range
(:mod:`feeder_model.core.parameters`) is counted as a failed build (``out_of_range: count``,
the default: ``failures.outside_physical_range``) or the distribution is truncated to the
range (``truncate``); it is never evaluated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from feeder_model.batch.arrays import (DAMPING_KEYS, nominal_values, outside_physical_range,
                                       sample_spec)
from feeder_model.core.outputs import ACCELERATION_KEYS
from feeder_model.core.parameters import FeederParameters, unknown_key_error
from feeder_model.studies.distributions import KINDS, Distribution, lognormal_from_mean
from feeder_model.studies.errors import StudyError

TOP_KEYS = ("parameters", "operating_point", "criteria", "out_of_range", "retune_springs",
            "seed")
OPERATING_KEYS = ("frequency_hz", "magnet_force", "target_bowl_acceleration", "target_output",
                  "max_magnet_force")
CRITERIA_KEYS = ("mode3_window_hz", "max_floor_force_n", "min_bowl_acceleration",
                 "min_feed_rate")
FLOOR_CRITERION_KEYS = ("vertical", "tangential")
OUT_OF_RANGE = ("count", "truncate")
_DISTRIBUTION_KEYS = {"normal": ("mean", "sigma", "sigma_rel"),
                      "uniform": ("rel", "plus_minus", "low", "high"),
                      "lognormal": ("mean", "sigma_rel", "median", "sigma_log"),
                      "choice": ("values", "p")}


@dataclass(frozen=True)
class OperatingPoint:
    """The drive of every build.

    Attributes
    ----------
    frequency_hz : float
        Drive frequency (Hz), e.g. 50 for a mains half-wave drive.
    magnet_force : float or None
        Fixed force amplitude of one magnet (N); None: the config's ``magnet_force`` (or
        its toleranced value per build), or a target.
    target_bowl_acceleration : float or None
        Each build's force is set to reach this zero-to-peak acceleration of
        ``target_output`` (m/s^2), up to ``max_magnet_force``.
    target_output : str
        An acceleration key (default ``bowl_vertical``).
    max_magnet_force : float or None
        The drive's force limit (N), required with a target.
    """

    frequency_hz: float
    magnet_force: Optional[float] = None
    target_bowl_acceleration: Optional[float] = None
    target_output: str = "bowl_vertical"
    max_magnet_force: Optional[float] = None


@dataclass(frozen=True)
class Criteria:
    """What a good build is (every criterion optional).

    Attributes
    ----------
    mode3_window_hz : tuple or None
        ``(lo, hi)`` for mode 3 (Hz).
    max_floor_force : tuple
        ``(floor-force key, largest zero-to-peak value N)`` pairs (keys ``vertical``,
        ``tangential``).
    min_acceleration : tuple
        ``(acceleration key, smallest zero-to-peak value m/s^2)`` pairs.
    min_feed_rate : float or None
        Parts/min.
    """

    mode3_window_hz: Optional[tuple] = None
    max_floor_force: tuple = ()
    min_acceleration: tuple = ()
    min_feed_rate: Optional[float] = None


@dataclass(frozen=True)
class ToleranceSpec:
    """A parsed TOL.yaml (see the module docstring)."""

    parameters: tuple
    operating_point: OperatingPoint
    criteria: Criteria
    out_of_range: str = "count"
    retune_springs: int = 2
    seed: Optional[int] = None

    @property
    def names(self) -> tuple:
        """The toleranced parameters, in spec order."""
        return tuple(name for name, _ in self.parameters)

    @property
    def needs_feed_rate(self) -> bool:
        """Whether the (slow) conveying solver must run for every build."""
        return self.criteria.min_feed_rate is not None


def _fail(path: str, value, reason: str) -> StudyError:
    return StudyError(f"{path}={value!r}: {reason}")


def _number(path: str, value, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, value, "must be a number")
    number = float(value)
    if not math.isfinite(number):
        raise _fail(path, value, "must be finite")
    if positive and number <= 0.0:
        raise _fail(path, value, "must be > 0")
    if nonnegative and number < 0.0:
        raise _fail(path, value, "must be >= 0")
    return number


def _mapping(path: str, value, allowed) -> Mapping:
    if not isinstance(value, Mapping):
        raise _fail(path, value, "must be a mapping")
    for key in value:
        if key not in allowed:
            raise StudyError(f"{path}.{key}: unknown key (expected one of {', '.join(allowed)})")
    return value


def _pair(path: str, value) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise _fail(path, value, "must be a list [lo, hi]")
    lo, hi = (_number(f"{path}[{i}]", v) for i, v in enumerate(value))
    if lo >= hi:
        raise _fail(path, list(value), "lo must be < hi")
    return lo, hi


def _distribution(name: str, entry, nominal: float) -> Distribution:
    path = f"parameters.{name}"
    entry = _mapping(path, entry, KINDS + ("truncate",))
    kinds = [k for k in entry if k in KINDS]
    if len(kinds) != 1:
        raise _fail(path, dict(entry), f"needs exactly one distribution ({', '.join(KINDS)})")
    kind = kinds[0]
    path = f"{path}.{kind}"
    args = _mapping(path, entry[kind], _DISTRIBUTION_KEYS[kind])
    if kind == "choice":
        if "truncate" in entry:
            raise _fail(f"parameters.{name}.truncate", entry["truncate"],
                        "a choice lists its values: no truncation")
        return _choice(name, path, args)
    if kind == "normal":
        mean = _number(f"{path}.mean", args.get("mean", nominal))
        if ("sigma" in args) == ("sigma_rel" in args):
            raise _fail(path, dict(args), "needs one of sigma, sigma_rel")
        if "sigma" in args:
            sigma = _number(f"{path}.sigma", args["sigma"], positive=True)
        else:
            sigma = abs(mean) * _number(f"{path}.sigma_rel", args["sigma_rel"], positive=True)
            if sigma <= 0.0:
                raise _fail(f"{path}.mean", mean, "sigma_rel of a zero mean is no spread: "
                                                  "give sigma")
        dist = Distribution("normal", mean, sigma)
    elif kind == "uniform":
        if "rel" in args or "plus_minus" in args:
            if len(args) != 1:
                raise _fail(path, dict(args), "needs one of rel, plus_minus, or low and high")
            if "rel" in args:
                half = abs(nominal) * _number(f"{path}.rel", args["rel"], positive=True)
                if half <= 0.0:
                    raise _fail(f"{path}.rel", args["rel"], "of a zero nominal is no spread: "
                                                            "give plus_minus")
            else:
                half = _number(f"{path}.plus_minus", args["plus_minus"], positive=True)
            lo, hi = nominal - half, nominal + half
        else:
            if set(args) != {"low", "high"}:
                raise _fail(path, dict(args), "needs one of rel, plus_minus, or low and high")
            lo, hi = _pair(f"{path}.low/high", [args["low"], args["high"]])
        dist = Distribution("uniform", lo, hi)
    else:
        if "sigma_log" in args:
            if "sigma_rel" in args or "mean" in args:
                raise _fail(path, dict(args), "sigma_log goes with median, not mean/sigma_rel")
            median = _number(f"{path}.median", args.get("median", nominal), positive=True)
            s = _number(f"{path}.sigma_log", args["sigma_log"], positive=True)
        else:
            if "sigma_rel" not in args or "median" in args:
                raise _fail(path, dict(args), "needs sigma_rel (with an optional mean) or "
                                              "sigma_log (with an optional median)")
            mean = _number(f"{path}.mean", args.get("mean", nominal), positive=True)
            median, s = lognormal_from_mean(
                mean, _number(f"{path}.sigma_rel", args["sigma_rel"], positive=True))
        dist = Distribution("lognormal", median, s)
    if "truncate" in entry:
        lo, hi = _pair(f"parameters.{name}.truncate", entry["truncate"])
        dist = dist.truncated(lo, hi)
        kept = dist.cdf_bounds()
        if kept[1] - kept[0] <= 1e-12:
            raise _fail(f"parameters.{name}.truncate", list(entry["truncate"]),
                        "keeps no probability of the distribution")
    _check_inside_physical_range(name, path, dist)
    return dist


#: A law keeping at most this probability inside the physical range lies outside it.
NO_PROBABILITY = 1e-12


def _describe(dist: Distribution) -> str:
    names = {"normal": ("mean", "sigma"), "uniform": ("low", "high"),
             "lognormal": ("median", "sigma_log")}[dist.kind]
    text = f"{names[0]} {dist.location:g}, {names[1]} {dist.spread:g}"
    if dist.low is not None or dist.high is not None:
        text += f", truncated to [{dist.low if dist.low is not None else '-inf':g}, " \
                f"{dist.high if dist.high is not None else 'inf':g}]"
    return text


def _check_inside_physical_range(name: str, path: str, dist: Distribution) -> None:
    """Refuse a law with no probability in the parameter's physical range: every build
    would be out of range (a "yield 0 %" that is a spec error, not a production's)."""
    meta = sample_spec(name)
    inside = dist.truncated(meta.low, meta.high).cdf_bounds()
    if not inside[1] - inside[0] > NO_PROBABILITY:
        raise StudyError(f"{path}: the distribution ({_describe(dist)}) lies entirely "
                         f"outside the physical range {meta.range_text} "
                         f"{meta.unit}".rstrip())


def _choice(name: str, path: str, args) -> Distribution:
    """``{values: [...], p: [...]}`` (p optional: equally likely), each value in the
    parameter's physical range (an integer for a count), the p >= 0 summing to 1."""
    values = args.get("values")
    if not isinstance(values, (list, tuple)) or not values:
        raise _fail(f"{path}.values", values, "must be a non-empty list")
    numbers = [_number(f"{path}.values[{i}]", v) for i, v in enumerate(values)]
    if len(set(numbers)) != len(numbers):
        raise _fail(f"{path}.values", list(values), "lists a value twice")
    bad = outside_physical_range(name, np.array(numbers))
    if bad.any():
        meta = sample_spec(name)
        kind = "an integer " if meta.kind == "int" else ""
        raise _fail(f"{path}.values", list(values),
                    f"{numbers[int(np.flatnonzero(bad)[0])]:g} is not {kind}in the physical "
                    f"range {meta.range_text} {meta.unit}".rstrip())
    if "p" not in args:
        return Distribution.choice(numbers, [1.0 / len(numbers)] * len(numbers))
    p = args["p"]
    if not isinstance(p, (list, tuple)) or len(p) != len(numbers):
        raise _fail(f"{path}.p", p, f"must be a list of {len(numbers)} probabilities, one "
                                    "per value")
    probabilities = [_number(f"{path}.p[{i}]", v, nonnegative=True) for i, v in enumerate(p)]
    if abs(sum(probabilities) - 1.0) > 1e-9:
        raise _fail(f"{path}.p", list(p), f"must sum to 1 (sum {sum(probabilities):.12g})")
    return Distribution.choice(numbers, probabilities)


def _operating_point(value, base: FeederParameters) -> OperatingPoint:
    op = _mapping("operating_point", value, OPERATING_KEYS)
    if "frequency_hz" not in op:
        raise StudyError("operating_point.frequency_hz: missing (the drive frequency, Hz)")
    frequency = _number("operating_point.frequency_hz", op["frequency_hz"], positive=True)
    if "target_bowl_acceleration" in op:
        if "magnet_force" in op:
            raise StudyError("operating_point: give magnet_force or target_bowl_acceleration, "
                             "not both")
        if "max_magnet_force" not in op:
            raise StudyError("operating_point.max_magnet_force: missing, required with "
                             "target_bowl_acceleration (the drive's force limit, N)")
        target_output = op.get("target_output", "bowl_vertical")
        if target_output not in ACCELERATION_KEYS:
            raise _fail("operating_point.target_output", target_output,
                        f"must be one of {', '.join(ACCELERATION_KEYS)}")
        return OperatingPoint(
            frequency, None,
            _number("operating_point.target_bowl_acceleration", op["target_bowl_acceleration"],
                    positive=True), target_output,
            _number("operating_point.max_magnet_force", op["max_magnet_force"], positive=True))
    for key in ("target_output", "max_magnet_force"):
        if key in op:
            raise StudyError(f"operating_point.{key}: only with target_bowl_acceleration")
    force = op.get("magnet_force")
    if force is not None:
        force = _number("operating_point.magnet_force", force, nonnegative=True)
    return OperatingPoint(frequency, force)


def _limits(path: str, value, default_keys, allowed) -> tuple:
    if isinstance(value, Mapping):
        _mapping(path, value, allowed)
        items = value.items()
    else:
        items = ((key, value) for key in default_keys)
    return tuple((key, _number(f"{path}.{key}" if isinstance(value, Mapping) else path, v,
                               positive=True)) for key, v in items)


def _criteria(value) -> Criteria:
    c = _mapping("criteria", value, CRITERIA_KEYS)
    window = _pair("criteria.mode3_window_hz", c["mode3_window_hz"]) \
        if "mode3_window_hz" in c else None
    floor = _limits("criteria.max_floor_force_n", c["max_floor_force_n"],
                    FLOOR_CRITERION_KEYS, FLOOR_CRITERION_KEYS) \
        if "max_floor_force_n" in c else ()
    accel = _limits("criteria.min_bowl_acceleration", c["min_bowl_acceleration"],
                    ("bowl_vertical",), ACCELERATION_KEYS) \
        if "min_bowl_acceleration" in c else ()
    feed = _number("criteria.min_feed_rate", c["min_feed_rate"]) \
        if "min_feed_rate" in c else None
    return Criteria(window, floor, accel, feed)


def parse_spec(mapping, base: FeederParameters) -> ToleranceSpec:
    """Validate a tolerance spec against the feeder it applies to.

    Parameters
    ----------
    mapping : Mapping
        The spec (see the module docstring).
    base : FeederParameters
        The nominal feeder (the default means and the scale of ``sigma_rel``/``rel``).

    Raises
    ------
    StudyError
        Naming the first offending key and value (an unknown parameter, a sigma <= 0, a
        range with lo >= hi, ...).
    """
    spec = _mapping("spec", mapping, TOP_KEYS)
    params = spec.get("parameters")
    if params is not None and not isinstance(params, Mapping):
        raise _fail("parameters", params, "must be a mapping of parameter: distribution")
    if not params:
        raise StudyError("parameters: missing, the spec needs at least one toleranced "
                         "parameter")
    nominal = nominal_values(base)
    parsed = []
    for name, entry in params.items():
        meta = sample_spec(name)
        if meta is None:
            raise unknown_key_error(name)
        if name == "modal_damping":
            raise _fail(f"parameters.{name}", entry, "toleranced per mode: give "
                                                     f"{', '.join(DAMPING_KEYS)}")
        if meta.kind == "int" and not (isinstance(entry, Mapping) and "choice" in entry):
            raise _fail(f"parameters.{name}", entry,
                        "a count takes a choice distribution: {choice: {values: [...], "
                        "p: [...]}}")
        if meta.kind not in ("float", "int", "float_list"):
            raise _fail(f"parameters.{name}", entry,
                        f"a {meta.kind} parameter has no tolerance (only numeric ones)")
        if nominal.get(name) is None:
            raise StudyError(f"parameters.{name}: not set in the config, no nominal value")
        parsed.append((name, _distribution(name, entry, nominal[name])))
    out_of_range = spec.get("out_of_range", "count")
    if out_of_range not in OUT_OF_RANGE:
        raise _fail("out_of_range", out_of_range, f"must be one of {', '.join(OUT_OF_RANGE)}")
    retune = spec.get("retune_springs", 2)
    if isinstance(retune, bool) or not isinstance(retune, int) or not 0 <= retune <= 10:
        raise _fail("retune_springs", retune, "must be an integer in [0, 10]")
    seed = spec.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise _fail("seed", seed, "must be an integer >= 0")
    if "operating_point" not in spec:
        raise StudyError("operating_point: missing (frequency_hz and magnet_force, or a "
                         "target_bowl_acceleration)")
    op = _operating_point(spec["operating_point"], base)
    if "magnet_force" in params and (op.magnet_force is not None
                                     or op.target_bowl_acceleration is not None):
        raise StudyError("parameters.magnet_force: the operating point sets the force; a "
                         "toleranced magnet force needs an operating point with "
                         "frequency_hz only")
    return ToleranceSpec(tuple(parsed), op, _criteria(spec.get("criteria", {})),
                         out_of_range, retune, seed)


def load_spec(path, base: FeederParameters) -> ToleranceSpec:
    """Read and validate a TOL.yaml file (see :func:`parse_spec`).

    Numbers are read as the params files read them
    (:func:`feeder_model.files.rcl_yaml.load_yaml`, rcl's rules): ``1e4`` and ``35e4`` are
    numbers, not YAML 1.1's strings; a key given twice in one mapping is an error; plain
    ``null`` is None.
    """
    import yaml

    from feeder_model.files.rcl_yaml import load_yaml
    try:
        with open(path, encoding="utf-8") as handle:
            data = load_yaml(handle.read(), nulls=True)
    except OSError as exc:
        raise StudyError(f"{path}: cannot read the tolerance spec: "
                         f"{exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise StudyError(f"{path}: not valid YAML: {str(exc).splitlines()[0]}") from None
    return parse_spec(data if data is not None else {}, base)
