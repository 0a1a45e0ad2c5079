"""The file modules (feeder_model.files) against the formats' own rules: the YAML 1.1/1.2 spec as
rcl reads parameters files, the ROS 2 parameters file layout, the measured file calibrate reads.
Written for the survivors of scripts/mutation.sh (issue 25); each test names the bug it catches."""

import math
import os

import pytest

import feeder_model
from feeder_model.core.errors import FeederConfigError
from feeder_model.core.parameters import PARAMETER_SPECS
from feeder_model.files.params_writer import (node_settings, render_params_file, write_text,
                                              yaml_scalar)
from feeder_model.files.rcl_yaml import load_yaml


# ------------------------------------------------------------------- params_writer
@pytest.mark.parametrize("value, text, back", [
    (39.0, "39.0", 39.0),                      # a whole float keeps its dot (rcl: int "39")
    (1.0 / 3.0, "0.333333333", 0.333333333),   # 9 significant digits
    (350000.123456789, "350000.123", 350000.123),
    (1.5e-05, "1.5e-05", 1.5e-05),
    (3, "3", 3),
    (True, "true", True),
    (False, "false", False),
    ("vertical", "vertical", "vertical"),
    ([1.0, 2, 0.5], "[1.0, 2, 0.5]", [1.0, 2, 0.5]),
    ((7.5, 14.0), "[7.5, 14.0]", [7.5, 14.0]),
])
def test_a_scalar_reads_back_as_the_same_type_by_rcl_s_rules(value, text, back):
    """Catches a float written without its dot (ROS then types ``39`` as an integer and
    refuses it for a double parameter), a bool written as an int, the 9 digits not applied
    or a list's items not each typed: the text read back as rcl_yaml_param_parser reads a
    plain scalar (int64 first, then double) gives the value and its type."""
    assert yaml_scalar(value) == text
    read = load_yaml(f"k: {text}\n")["k"]
    assert read == back
    assert type(read) is type(back)
    if isinstance(back, list):
        assert [type(v) for v in read] == [type(v) for v in back]


def test_the_params_file_has_the_ros_2_layout_and_every_parameter_with_its_unit(tmp_path):
    """Catches the file not in the ROS 2 params layout (the node section, then
    ``ros__parameters``, its keys indented under it), a parameter missing or out of the
    specs' order, a comment without its unit, or the header written without ``#``: read back
    with the rcl rules it is the model's own mapping."""
    params = feeder_model.load("bfv").params
    text = render_params_file(params, header=["made by a test", ""])
    lines = text.splitlines()
    assert lines[0] == "# made by a test" and lines[1] == "#"
    assert lines[2] == "/**/feeder_model_node:" and lines[3] == "  ros__parameters:"
    assert text.endswith("\n") and not text.endswith("\n\n")
    doc = load_yaml(text)
    assert list(doc) == ["/**/feeder_model_node"]
    section = doc["/**/feeder_model_node"]["ros__parameters"]
    mapping = params.to_mapping()
    assert list(section) == [s.name for s in PARAMETER_SPECS if s.name in mapping]
    for key, value in mapping.items():
        assert section[key] == pytest.approx(value, rel=1e-9) if isinstance(value, float) \
            else section[key] == value
    base = next(line for line in lines if line.startswith("    base_mass:"))
    spec = next(s for s in PARAMETER_SPECS if s.name == "base_mass")
    assert base == f"{'    base_mass: 39.0'.ljust(44)} # {spec.unit}, {spec.description}"
    assert base.index("#") == 45
    # written to a file, the package's own reader gives back the same parameters
    path = tmp_path / "bfv_copy.yaml"
    path.write_text(text, encoding="utf-8")
    assert feeder_model.load(str(path)).params.to_mapping() == mapping


def test_node_settings_go_below_the_parameters_and_the_node_name_is_the_one_given():
    """Catches the node-only settings left out, written without their type (a string frame
    id unquoted into a number) or above the model's parameters, or the node name ignored."""
    params = feeder_model.load("bfv").params
    text = render_params_file(params, settings={"frame_id": "bowl", "publish_rate": 50.0},
                              node_name="feeder_a")
    lines = text.splitlines()
    assert lines[0] == "feeder_a:"
    assert lines[-3:] == ["    # Node settings (ignored by the core)", "    frame_id: bowl",
                          "    publish_rate: 50.0"]
    section = load_yaml(text)["feeder_a"]["ros__parameters"]
    assert section["frame_id"] == "bowl" and section["publish_rate"] == 50.0
    assert "# Node settings" not in render_params_file(params, settings={})


def test_node_settings_are_read_from_a_params_file_and_a_bad_file_gives_none(tmp_path):
    """Catches the node's settings not carried over from the file calibrate starts from, or
    a bad file raising where a missing convenience should give nothing."""
    text = render_params_file(feeder_model.load("bfv").params, settings={"frame_id": "f"})
    path = tmp_path / "p.yaml"
    path.write_text(text, encoding="utf-8")
    assert node_settings(str(path)) == {"frame_id": "f"}
    bad = tmp_path / "bad.yaml"
    bad.write_text("[1, 2\n", encoding="utf-8")
    assert node_settings(str(bad)) == {}


def test_a_file_that_cannot_be_written_is_one_line_naming_it(tmp_path):
    """Catches an OSError traceback (a missing folder, a read-only place) instead of one line
    naming the path and the reason; a good path is written in UTF-8 and returned."""
    target = tmp_path / "missing" / "p.yaml"
    with pytest.raises(FeederConfigError) as info:
        write_text(target, "x")
    assert str(info.value) == f"{target}: cannot write: No such file or directory"
    good = write_text(str(tmp_path / "ok.yaml"), "m\u00b2\n")
    assert good == tmp_path / "ok.yaml"
    assert good.read_bytes() == "m\u00b2\n".encode("utf-8")
