"""core/typed_settings: the settings sections of the sim, controller and accelerometer nodes
are typed by their dataclass defaults; every refusal is one whole line."""

import dataclasses
import math

import pytest

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.typed_settings import is_number, typed_settings, unknown_setting_error


@dataclasses.dataclass(frozen=True)
class Example:
    enabled: bool = True
    count: int = 3
    rate: float = 50.0
    band: tuple = (45.0, 56.0)
    mode: str = "single"


@pytest.mark.parametrize("value, expected", [
    (1, True), (2.5, True), (-3, True), (0.0, True),
    (True, False), (False, False), (math.nan, False), (math.inf, False), (-math.inf, False),
    ("1", False), (None, False), ([1.0], False)])
def test_a_number_is_a_finite_real_and_not_a_bool(value, expected):
    """Catches a bool taken for a number (YAML `true` for a rate) and a non-finite value
    accepted, or a crash on a string."""
    assert is_number(value) is expected


def test_each_value_takes_its_defaults_type():
    """Integers for a float become floats, a list of numbers a tuple of floats; the rest
    as given. Catches the tuple built from something else, its values left as ints."""
    s = typed_settings(Example, {"enabled": False, "count": 7, "rate": 39, "band": [40, 60],
                                 "mode": "min_max"}, "node")
    assert s == Example(False, 7, 39.0, (40.0, 60.0), "min_max")
    assert type(s.rate) is float and all(type(v) is float for v in s.band)
    assert typed_settings(Example, {"band": (1.5, 2.5)}, "node").band == (1.5, 2.5)


@pytest.mark.parametrize("key, value, message", [
    ("enabled", 1, "enabled=1: must be true or false"),
    ("count", 2.0, "count=2.0: must be an integer"),
    ("count", True, "count=True: must be an integer"),
    ("rate", "50", "rate='50': must be a finite number"),
    ("rate", math.nan, "rate=nan: must be a finite number"),
    ("band", [40.0, 50.0, 60.0], "band=[40.0, 50.0, 60.0]: must be a list of 2 finite numbers"),
    ("band", [40.0], "band=[40.0]: must be a list of 2 finite numbers"),
    ("band", [40.0, "x"], "band=[40.0, 'x']: must be a list of 2 finite numbers"),
    ("band", [40.0, math.inf], "band=[40.0, inf]: must be a list of 2 finite numbers"),
    ("band", 45, "band=45: must be a list of 2 finite numbers"),
    ("band", "ab", "band='ab': must be a list of 2 finite numbers"),
    ("mode", 3, "mode=3: must be a string"),
])
def test_a_value_of_the_wrong_type_is_refused_in_one_whole_line(key, value, message):
    """Catches a wrong length, a non-number or a non-list accepted in a tuple setting (or a
    crash on it), and a message lost or in capitals."""
    with pytest.raises(FeederConfigError) as error:
        typed_settings(Example, {key: value}, "node")
    assert str(error.value) == message


def test_unknown_settings_name_the_closest_or_list_the_known_and_the_others():
    """The first unknown key (sorted) with the closest known one, or the known ones when none
    is close, and every other unknown key. Catches the hint written without a match, the
    list's separator mangled, an unknown key dropped or the 'also' part shown for one."""
    known = ["band", "count", "rate"]
    assert str(unknown_setting_error(["rat"], known, "node")) == (
        "node: rat: unknown setting (did you mean 'rate'?)")
    assert str(unknown_setting_error(["zzz"], known, "node")) == (
        "node: zzz: unknown setting (known: band, count, rate)")
    assert str(unknown_setting_error(["zzz", "rat", "qqq"], known, "node")) == (
        "node: qqq: unknown setting (known: band, count, rate); also unknown: rat, zzz")
    assert str(unknown_setting_error(["zzz", "rat"], known, "node")) == (
        "node: rat: unknown setting (did you mean 'rate'?); also unknown: zzz")
    with pytest.raises(FeederConfigError) as error:
        typed_settings(Example, {"rat": 1.0, "mode": "x"}, "feeder_sim_node")
    assert str(error.value) == "feeder_sim_node: rat: unknown setting (did you mean 'rate'?)"
