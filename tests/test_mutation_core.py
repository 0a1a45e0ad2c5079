"""The core's small modules by hand (issue 25, mutation): the resonance margin and validity
note (core/monitoring), the node's own settings (core/node_settings) and the old module
spellings (core/old_spellings). Each expected value is worked out in the test from the
definition the module's docstring gives."""

from __future__ import annotations

import math
import sys
import types

import pytest

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.monitoring import ResonanceMargin, resonance_margin, validity_note
from feeder_model.core.node_settings import (NODE_SETTING_NAMES, NodeSettings,
                                             validate_setting)
from feeder_model.core.old_spellings import alias_modules


# --- core/monitoring ---------------------------------------------------------------------------

def test_the_nearest_mode_is_nearest_in_relative_terms():
    """Catches the margin measured in hertz instead of relative to f_n (40 Hz is 30 Hz from a
    10 Hz mode but 0.6 of a 100 Hz one: the 100 Hz mode is the nearer), a 0-based mode
    index, and the distance's sign (negative below the mode)."""
    margin = resonance_margin([10.0, 100.0], 40.0)
    assert margin == ResonanceMargin(2, 100.0, -0.6)
    margin = resonance_margin((8.0, 14.0, 52.0), 52.52)
    assert (margin.mode, margin.natural_frequency_hz) == (3, 52.0)
    assert margin.relative_distance == pytest.approx(0.01, rel=1e-9)
    tie = resonance_margin([10.0, 30.0], 15.0)        # 0.5 from both: the first is kept
    # 20 Hz is 1.0 above the 10 Hz mode and 0.8 below the 100 Hz one
    assert resonance_margin([10.0, 100.0], 20.0) == ResonanceMargin(2, 100.0, -0.8)
    assert tie.mode == 1


def test_the_warning_band_is_closed_and_a_zero_band_never_matches():
    """Catches ``<`` for ``<=`` at the band's edge, the distance's sign kept (a drive below
    the mode never warned), and a zero band that warns at exact resonance."""
    assert ResonanceMargin(1, 50.0, 0.02).within(0.02)
    assert ResonanceMargin(1, 50.0, -0.02).within(0.02)
    assert not ResonanceMargin(1, 50.0, -0.0201).within(0.02)
    assert not ResonanceMargin(1, 50.0, 0.0).within(0.0)
    assert ResonanceMargin(1, 50.0, 0.0).within(1e-12)


def test_the_validity_note_starts_above_the_limit_and_names_the_model():
    """Catches a note at the limit itself (``<`` for ``<=``), the rigid and the flexible texts
    swapped or losing the frequencies, and the flexible model's advice (raise
    bowl_mode_count) lost."""
    assert validity_note(100.0, 100.0) is None
    assert validity_note(100.0, 100.0, flexible=True) is None
    assert validity_note(100.0, 100.5) == (
        "100.5 Hz is above the rigid-body validity limit 100 Hz (rigid_body_limit_hz): the "
        "bowl's own modes are not modelled, the prediction is not trusted")
    assert validity_note(333.3, 400.0, flexible=True) == (
        "400 Hz is above the reduced flexible bowl's validity limit 333.3 Hz (its highest "
        "kept mode / 4; raise bowl_mode_count): the prediction is not trusted")
    assert validity_note(100.0, 150.0, False) == validity_note(100.0, 150.0)


# --- core/node_settings --------------------------------------------------------------------------

@pytest.mark.parametrize("name, value, line", [
    ("publish_rate", 1000.5, "publish_rate=1000.5: must be in [0, 1000] Hz"),
    ("publish_rate", -0.5, "publish_rate=-0.5: must be in [0, 1000] Hz"),
    ("publish_rate", math.nan, "publish_rate=nan: must be in [0, 1000] Hz"),
    ("publish_rate", math.inf, "publish_rate=inf: must be in [0, 1000] Hz"),
    ("publish_rate", True, "publish_rate=True: must be a number (Hz)"),
    ("resonance_warning_band", 1.5, "resonance_warning_band=1.5: must be in [0, 1]"),
    ("resonance_warning_band", "a", "resonance_warning_band='a': must be a number (-)"),
    ("stale_timeout", 86400.5, "stale_timeout=86400.5: must be in [0, 86400] s"),
    ("hammering_margin", 0.06, "hammering_margin=0.06: must be in [0, 0.05] m"),
    ("frame_id", 3, "frame_id=3: must be a string"),
    ("frame_id", "", "frame_id='': must be a non-empty name without spaces"),
    ("frame_id", "feeder base", "frame_id='feeder base': must be a non-empty name without spaces"),
    ("frame_id", "base\t", "frame_id='base\\t': must be a non-empty name without spaces"),
])
def test_each_bad_setting_is_refused_in_one_line(name, value, line):
    """Catches a range end off by its spec, NaN or infinity let through, a bool taken as a
    number, a frame_id with a space or a tab (not a valid TF frame), and a line that loses the
    key, the value or the unit."""
    with pytest.raises(FeederConfigError) as error:
        validate_setting(name, value)
    assert str(error.value) == line


def test_the_settings_ends_are_accepted_as_floats():
    """Catches an open range end, and an integer kept as int (the node compares it with
    floats and the parameter type is double)."""
    for name, value in (("publish_rate", 0), ("publish_rate", 1000), ("resonance_warning_band", 1),
                        ("stale_timeout", 86400), ("hammering_margin", 0.05)):
        got = validate_setting(name, value)
        assert got == value and type(got) is float
    assert validate_setting("frame_id", "base_link") == "base_link"


def test_the_settings_from_a_mapping_default_the_rest_and_refuse_an_unknown_name():
    """Catches a default changed (frame feeder_base, no republishing, a 2 % resonance band, no
    stale or hammering check), an unknown name accepted silently, and ``replace`` without the
    checks."""
    assert NodeSettings() == NodeSettings("feeder_base", 0.0, 0.02, 0.0, 0.0)
    settings = NodeSettings.from_mapping({"publish_rate": 10})
    assert settings == NodeSettings(publish_rate=10.0)
    with pytest.raises(FeederConfigError) as error:
        NodeSettings.from_mapping({"publish_rat": 10})
    assert str(error.value) == "publish_rat: not a node setting"
    assert settings.replace(stale_timeout=2) == NodeSettings(publish_rate=10.0, stale_timeout=2.0)
    with pytest.raises(FeederConfigError, match="^stale_timeout=-2: "):
        settings.replace(stale_timeout=-2)
    assert NODE_SETTING_NAMES == ("frame_id", "publish_rate", "resonance_warning_band",
                                  "stale_timeout", "hammering_margin")


# --- core/old_spellings ----------------------------------------------------------------------------

def test_an_old_spelling_is_the_very_module_and_a_shadowed_name_stays():
    """Catches the alias registered as a copy or under the wrong dotted name, the package
    attribute not set, or a shadowed name (a function of the package's face) overwritten by
    the module."""
    namespace = {"shadow": "the face's function"}
    package = "feeder_model_test_package"
    try:
        alias_modules(package, {"old": "json", "shadow": "math"}, namespace, shadowed=["shadow"])
        import json
        assert sys.modules[f"{package}.old"] is json
        assert sys.modules[f"{package}.shadow"] is math
        assert namespace["old"] is json and namespace["shadow"] == "the face's function"
        alias_modules(package, {"plain": "types"}, namespace)
        assert namespace["plain"] is types
    finally:
        for name in ("old", "shadow", "plain"):
            sys.modules.pop(f"{package}.{name}", None)
