"""Parameter files and validation: every class of bad input gets one clear error naming the key."""

import math

import pytest
import yaml

import feeder_model
from feeder_model import FeederConfigError, load_parameters, parameters_from_mapping
from feeder_model.files.config_files import preset_directories, read_parameter_mapping, resolve_config
from feeder_model.core.parameters import PARAMETER_SPECS, SPECS_BY_NAME


@pytest.fixture()
def bfv_mapping():
    return read_parameter_mapping(resolve_config("bfv"))


def _write(tmp_path, data, name="feeder.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def test_presets_load_with_paper_values():
    bfv = load_parameters("bfv")
    assert (bfv.architecture, bfv.base_mass, bfv.bowl_total_mass) == ("vertical", 39.0, 29.1)
    assert bfv.spring_stiffness == 350e3 and bfv.modal_damping == (0.046, 0.048, 0.013)
    bft = load_parameters("bft")
    assert (bft.architecture, bft.magnet_count, bft.magnet_radius) == ("tangential", 3, 0.150)
    assert bft.bowl_total_mass == pytest.approx(31.6)


def test_preset_resolves_from_source_checkout():
    assert any((d / "bft.yaml").is_file() for d in preset_directories())
    assert {"bfv", "bft"} <= set(feeder_model.preset_names())
    # the shipped examples for other nodes are no feeder presets (they still resolve by name)
    assert not any(name.endswith("_example") for name in feeder_model.preset_names())
    assert feeder_model.files.config_files.resolve_config("line_example").name == "line_example.yaml"


@pytest.mark.parametrize("node_key", ["feeder_model_node", "/**", "/line1/feeder_model_node"])
def test_ros_params_file_node_keys_are_accepted(tmp_path, bfv_mapping, node_key):
    path = _write(tmp_path, {node_key: {"ros__parameters": bfv_mapping}})
    assert load_parameters(path) == load_parameters("bfv")


def test_flat_mapping_is_accepted(tmp_path, bfv_mapping):
    assert load_parameters(_write(tmp_path, bfv_mapping)) == load_parameters("bfv")


def test_integer_yaml_value_for_a_float_parameter_is_accepted(tmp_path, bfv_mapping):
    bfv_mapping["base_mass"] = 39  # YAML `39`, an integer
    params = load_parameters(_write(tmp_path, bfv_mapping))
    assert params.base_mass == 39.0 and isinstance(params.base_mass, float)


def test_node_settings_in_the_file_are_ignored_by_the_core(tmp_path, bfv_mapping):
    bfv_mapping.update(frame_id="bowl", publish_rate=10.0, use_sim_time=True)
    assert load_parameters(_write(tmp_path, bfv_mapping)) == load_parameters("bfv")


def test_overrides_replace_file_values():
    assert load_parameters("bfv", {"spring_angle_deg": 100}).spring_angle_deg == 100.0


def test_replace_validates():
    params = load_parameters("bfv")
    with pytest.raises(FeederConfigError, match="base_mass"):
        params.replace(base_mass=-1.0)
    assert params.replace(base_mass=78.0).base_mass == 78.0


# ------------------------------------------------------------------------ file-level errors
@pytest.mark.parametrize("content, message", [
    ("", "empty"),
    ("feeder_model_node: {ros__parameters: {a: [1, 2}}", "malformed YAML"),
    ("- 1\n- 2\n", "expected a mapping"),
    ("other_node:\n  ros__parameters:\n    base_mass: 1.0\n", "no parameters for node"),
])
def test_bad_files(tmp_path, content, message):
    with pytest.raises(FeederConfigError, match=message):
        load_parameters(_write(tmp_path, content))


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(FeederConfigError, match="no such file"):
        load_parameters(tmp_path / "absent.yaml")
    with pytest.raises(FeederConfigError, match="is a directory"):
        load_parameters(tmp_path)
    with pytest.raises(FeederConfigError, match="no such file or preset"):
        load_parameters("bfx")


# ------------------------------------------------------------------------ key-level errors
def _error_for(mapping):
    with pytest.raises(FeederConfigError) as info:
        parameters_from_mapping(mapping)
    return str(info.value)


def test_unknown_key_is_named_with_a_suggestion(bfv_mapping):
    bfv_mapping["sprng_count"] = 4
    message = _error_for(bfv_mapping)
    assert message.startswith("sprng_count") and "spring_count" in message


def test_an_unknown_key_like_none_gets_no_suggestion(bfv_mapping):
    """The whole message when no key is close: no hint, no filler. Catches a hint text
    written where there is no suggestion."""
    bfv_mapping["qqqq"] = 4
    assert _error_for(bfv_mapping) == "qqqq: unknown parameter"


@pytest.mark.parametrize("spec", [s for s in PARAMETER_SPECS if s.required], ids=lambda s: s.name)
def test_missing_required_key_is_named(bfv_mapping, spec):
    del bfv_mapping[spec.name]
    assert _error_for(bfv_mapping).startswith(spec.name)


def test_tangential_needs_magnet_radius(bfv_mapping):
    bfv_mapping["architecture"] = "tangential"
    assert _error_for(bfv_mapping).startswith("magnet_radius")


NUMERIC = [s.name for s in PARAMETER_SPECS if s.kind in ("float", "int")]
BAD_NUMBERS = [math.nan, math.inf, -math.inf, -1.0, 0.0, "12", True, None, [1.0], 1e300,
               10 ** 400]


def _physical(key, value) -> bool:
    """Values of BAD_NUMBERS that are in fact valid for ``key`` (left out of the table)."""
    spec = SPECS_BY_NAME[key]
    if value == 0.0 and spec.low is not None and spec.low <= 0.0 and not spec.low_open:
        return True  # e.g. parts_mass = 0 (an empty bowl), magnet_force = 0 (drive off)
    if value == -1.0 and spec.low is not None and spec.low <= -1.0:
        return True  # e.g. spring_twist_deg, track_angle_deg (the mirror helix)
    return value is None and not spec.required  # None unsets an optional parameter


@pytest.mark.parametrize("key, bad", [(key, bad) for key in NUMERIC for bad in BAD_NUMBERS
                                      if not _physical(key, bad)])
def test_bad_numeric_values_are_rejected_naming_the_key(bfv_mapping, key, bad):
    bfv_mapping[key] = bad
    assert _error_for(bfv_mapping).startswith(f"{key}=")


@pytest.mark.parametrize("key", ["spring_count", "mount_count", "magnet_count"])
def test_counts_must_be_integers(bfv_mapping, key):
    bfv_mapping[key] = 3.5
    assert "integer" in _error_for(bfv_mapping)


@pytest.mark.parametrize("angle", [89.0, 89.5, 90.0, 90.0 + 1e-9, 90.99])
def test_spring_angle_within_1_deg_of_90_is_singular(bfv_mapping, angle):
    # tan(radians(90)) is finite in floating point (1.6e16): the check is explicit.
    assert math.isfinite(math.tan(math.radians(90.0)))
    bfv_mapping["spring_angle_deg"] = angle
    message = _error_for(bfv_mapping)
    assert message.startswith("spring_angle_deg=") and "singular" in message


@pytest.mark.parametrize("twist", [89.5, 90.0, -90.0, -89.2])
def test_twist_within_1_deg_of_90_is_singular(bfv_mapping, twist):
    bfv_mapping["spring_twist_deg"] = twist
    assert _error_for(bfv_mapping).startswith("spring_twist_deg=")


@pytest.mark.parametrize("angle", [88.9, 91.1, 45.0, 135.0])
def test_spring_angles_away_from_90_are_accepted(bfv_mapping, angle):
    bfv_mapping["spring_angle_deg"] = angle
    assert parameters_from_mapping(bfv_mapping).spring_angle_deg == angle


@pytest.mark.parametrize("damping", [[0.01, 0.02, 1.0], [0.01, -0.1, 0.02], [0.01, 0.02],
                                     [0.01, 0.02, 0.03, 0.04], "0.01", 0.02,
                                     [0.01, math.nan, 0.02], [0.01, "x", 0.02]])
def test_modal_damping_must_be_three_ratios_in_0_1(bfv_mapping, damping):
    bfv_mapping["modal_damping"] = damping
    assert _error_for(bfv_mapping).startswith("modal_damping")


def test_zero_parts_is_physical_and_damping_has_a_floor(bfv_mapping):
    """An empty bowl is a valid feeder; zero damping is not (an undamped resonance would
    divide by zero at f = f_n): the floor is 0.1 %, and 0 is refused naming the entry."""
    bfv_mapping.update(modal_damping=[0.001, 0.001, 0.001], parts_mass=0)
    params = parameters_from_mapping(bfv_mapping)
    assert params.modal_damping == (0.001, 0.001, 0.001) and params.parts_mass == 0.0
    bfv_mapping.update(modal_damping=[0, 0.01, 0.01])
    assert _error_for(bfv_mapping).startswith("modal_damping[0]=0")


@pytest.mark.parametrize("value", ["horizontal", "", 1, None])
def test_architecture_must_be_vertical_or_tangential(bfv_mapping, value):
    bfv_mapping["architecture"] = value
    assert _error_for(bfv_mapping).startswith("architecture")


def test_extreme_but_valid_values_build_a_finite_model(bfv_mapping):
    # The ranges are chosen so that nothing inside them overflows the matrices.
    bfv_mapping.update(spring_angle_deg=88.9, spring_twist_deg=88.9, spring_radius=1e-3,
                       bowl_inertia=1e5)
    try:
        model = feeder_model.FeederModel(parameters_from_mapping(bfv_mapping))
    except FeederConfigError as exc:  # an ill-posed eigenproblem is reported, not raised raw
        assert "natural frequency" in str(exc) or "mass matrix" in str(exc)
    else:
        assert all(math.isfinite(f) and f > 0 for f in model.natural_frequencies)


def test_file_error_names_the_file_and_the_key(tmp_path, bfv_mapping):
    bfv_mapping["spring_angle_deg"] = 90
    path = _write(tmp_path, bfv_mapping)
    with pytest.raises(FeederConfigError, match=r"feeder\.yaml: spring_angle_deg=90"):
        load_parameters(path)


# ------------------------------------------------------------------------ drive commands
@pytest.mark.parametrize("frequency", [math.nan, math.inf, -math.inf, 0.0, -49.0, 5e-324, 1e308,
                                       "49"])
def test_bad_drive_frequency_is_rejected(bfv, frequency):
    with pytest.raises(feeder_model.DriveCommandError, match="frequency_hz"):
        bfv.predict(frequency)


# 0 N is "drive off" (valid); a negative, non-finite or absurd force is not.
@pytest.mark.parametrize("force", [math.nan, math.inf, -325.0, -5e-324, 1e308])
def test_bad_magnet_force_is_rejected(bfv, force):
    with pytest.raises(feeder_model.DriveCommandError, match="magnet_force_n"):
        bfv.predict(49.0, force)


def test_bad_entry_in_a_sweep_is_named(bfv):
    with pytest.raises(feeder_model.DriveCommandError, match=r"frequencies_hz\[2\]"):
        bfv.sweep([10.0, 20.0, math.nan])


# ---------------------------------------------------------------- whole messages (issue 17)
COIL = ("coil_turns", "coil_resistance", "pole_area", "air_gap", "iron_path_length",
        "iron_relative_permeability", "supply_voltage")  # docs/electromagnet.md, in file order
NEEDED = "needed: " + ", ".join(COIL)


def _without_coil(mapping):
    for key in COIL + ("gap_stop", "saturation_flux_density"):
        mapping.pop(key, None)
    return mapping


def test_a_feeder_without_a_coil_needs_none_of_its_keys(bfv_mapping):
    """Catches the coil group checked although no coil key is given (every force-driven
    feeder would be refused)."""
    params = parameters_from_mapping(_without_coil(bfv_mapping))
    assert params.coil_turns is None and params.air_gap is None


@pytest.mark.parametrize("given, message", [
    ({"coil_turns": 800}, "coil_resistance: missing, the coil parameters go together "
                          f"(coil_turns is given; {NEEDED})"),
    ({"gap_stop": 0.0002}, "coil_turns: missing, the coil parameters go together "
                           f"(gap_stop is given; {NEEDED})"),
    ({"supply_voltage": 325.3, "pole_area": 0.003756},
     f"coil_turns: missing, the coil parameters go together (pole_area is given; {NEEDED})"),
])
def test_coil_keys_go_together_and_the_message_names_the_first_missing(bfv_mapping, given,
                                                                       message):
    """The whole one-line message: the first missing key in file order, the first given one,
    the full list. Catches a partial coil accepted (only the optional keys, or a check
    skipped when no optional key is given), the wrong key named, a message lost."""
    mapping = _without_coil(bfv_mapping)
    mapping.update(given)
    with pytest.raises(FeederConfigError) as error:
        parameters_from_mapping(mapping)
    assert str(error.value) == message


def test_the_gap_at_rest_must_be_above_the_stop(bfv_mapping):
    """air_gap 0.2 mm with gap_stop 0.2 mm: the armature would rest on its stop. Catches the
    key or its value misnamed and the reason lost."""
    bfv_mapping.update(air_gap=0.0002, gap_stop=0.0002)
    with pytest.raises(FeederConfigError) as error:
        parameters_from_mapping(bfv_mapping)
    assert str(error.value) == ("air_gap=0.0002: must be > gap_stop (0.0002 m): the armature "
                                "would rest on the pole")


@pytest.mark.parametrize("key, value, message", [
    ("iron_relative_permeability", "2000", "iron_relative_permeability='2000': must be a "
                                           "number (dimensionless), got str"),
    ("air_gap", "1.5 mm", "air_gap='1.5 mm': must be a number (m), got str"),
    ("spring_stiffness", 10 ** 400, f"spring_stiffness={10 ** 400!r}: too large to be a number"),
    ("bowl_mass", math.inf, "bowl_mass=inf: must be finite"),
])
def test_bad_number_messages_are_whole(bfv_mapping, key, value, message):
    """Catches the unit (or "dimensionless") lost, the value dropped from the message, the
    reason in capitals."""
    bfv_mapping[key] = value
    with pytest.raises(FeederConfigError) as error:
        parameters_from_mapping(bfv_mapping)
    assert str(error.value) == message


def test_to_mapping_writes_lists_as_lists(bfv_mapping):
    """modal_damping (a float_list) comes back as a YAML-ready list, not a tuple. Catches the
    float_list kind misread (a tuple is dumped by PyYAML as a python/tuple tag)."""
    out = parameters_from_mapping(bfv_mapping).to_mapping()
    assert type(out["modal_damping"]) is list
    assert out["modal_damping"] == list(bfv_mapping["modal_damping"])
    assert "!!python" not in yaml.dump(out)
