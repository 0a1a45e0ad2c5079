"""identify's bookkeeping (measurement/identify): the ratios with the sensor radii, the default
band, the summary and the refusals; the tests written for the survivors of its mutation sample
(docs/mutation_testing.md).

Reference: the model's closed-form accelerance (its receptance times -w^2, per newton of one
magnet) as the measured FRFs, the tangential sensors at their radii, and the model's own mode
shapes (the eigen-solution, independent of the LSCF/LSFD chain under test): theta_b/zb,
theta_p/zb and theta_p/theta_b of mode 3 from its shape.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from feeder_model.measurement import identify
from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.records import FrfRecord

pytest.importorskip("sdypy.EMA")

CHANNELS = {"base_vertical": "bz", "bowl_vertical": "pz", "base_tangential": "bt",
            "bowl_tangential": "pt"}


def _record(model, coherence=True, level=(0.9, 0.8)):
    """The model's accelerances on 0.05 Hz lines to 99.95 Hz, as a lab's FRF file (the
    coherences of the vertical channels at ``level``)."""
    frequency = np.arange(0.0, 100.0, 0.05)
    f = np.maximum(frequency, 1e-3)
    accelerance = -(2 * np.pi * f) ** 2 * model.response(f) / model.params.magnet_force
    radius_b, radius_p = model.params.base_sensor_radius_m, model.params.bowl_sensor_radius_m
    frfs = {"bz": accelerance[0], "pz": accelerance[2], "bt": radius_b * accelerance[1],
            "pt": radius_p * accelerance[3]}
    coherences = {"bz": np.full(f.size, level[0]),
                  "pz": np.full(f.size, level[1])} if coherence else {}
    return FrfRecord("lab.uff", "1", frequency, frfs, coherences)


def test_the_four_ratios_of_mode_3_with_the_sensor_radii(bfv):
    """FRFs of the BFV, the tangential ones at the sensor radii: mode 3's theta_b/zb,
    theta_p/zb and theta_p/theta_b within 1 % of its mode shape (zp/zb too), the band the
    default's 2 Hz to the last line, the summary's resolution 0.05 Hz, no segment nor
    averages, the ratios' units, and the coherence at each mode the file's (0.9, 0.8) for the
    channels that have it, None for the others; the summary's excitation, responses and model
    orders (None without a diagram). Bug caught: a summary key misspelt, the model orders'
    None test inverted, a ratio's radius scale inverted
    or dropped (theta_p/theta_b without r_b / r_p), the default band not cut at 2 Hz, the
    coherence read from the wrong channel."""
    p = bfv.params
    result = identify(_record(bfv), "1", CHANNELS, base_sensor_radius=p.base_sensor_radius_m,
                      bowl_sensor_radius=p.bowl_sensor_radius_m)
    shape = bfv.mode_shapes[:, 2]               # zb, theta_b, zp, theta_p of mode 3
    expected = {"zp/zb": shape[2] / shape[0], "theta_b/zb": shape[1] / shape[0],
                "theta_p/zb": shape[3] / shape[0], "theta_p/theta_b": shape[3] / shape[1]}
    got = {r["ratio"]: r["value"] for r in result.mode_ratios if r["mode"] == 3}
    assert got == pytest.approx(expected, rel=0.01)
    assert result.band_hz == (2.0, 99.95)
    summary = result.to_dict()
    assert summary["resolution_hz"] == pytest.approx(0.05, rel=1e-9)
    assert summary["segment_s"] is None and summary["averages"] is None
    assert summary["excitation"] == "1" and summary["responses"] == CHANNELS
    assert summary["source"] == "lab.uff"
    assert summary["model_orders"] == result.stabilisation.orders >= 2
    assert dataclasses.replace(result, stabilisation=None).to_dict()["model_orders"] is None
    units = {r["ratio"]: r["unit"] for r in summary["mode_ratios"] if r["mode"] == 3}
    assert units == {"zp/zb": "-", "theta_b/zb": "rad/m", "theta_p/zb": "rad/m",
                     "theta_p/theta_b": "-"}
    assert result.coherence_at_modes() == [
        {"base_vertical": 0.9, "bowl_vertical": 0.8, "base_tangential": None,
         "bowl_tangential": None}] * 3
    assert result.natural_frequencies_hz == pytest.approx(bfv.natural_frequencies, rel=0.005)
    assert result.mode_numbers == (1, 2, 3)


def test_no_radius_no_rotation_ratio(bfv):
    """Without the sensor radii only zp/zb (the tangential channels need their radius to be
    rotations); with the base's alone, theta_b/zb too. Bug caught: a rotation ratio made
    without its radius (a tangential acceleration taken as an angle)."""
    record = _record(bfv, coherence=False)
    bare = identify(record, "1", CHANNELS)
    assert {r["ratio"] for r in bare.mode_ratios} == {"zp/zb"}
    base = identify(record, "1", CHANNELS, base_sensor_radius=bfv.params.base_sensor_radius_m)
    assert {r["ratio"] for r in base.mode_ratios} == {"zp/zb", "theta_b/zb"}
    assert bare.coherence_at_modes() == [{"base_vertical": None, "bowl_vertical": None,
                                          "base_tangential": None,
                                          "bowl_tangential": None}] * 3


@pytest.mark.parametrize("kwargs, message", [
    (dict(responses={}), r"^--response: give at least one QUANTITY=CHANNEL$"),
    (dict(responses={"bowl_radial": "pz"}),
     r"^--response bowl_radial=\.\.\.: unknown quantity 'bowl_radial' \(expected one of "
     r"base_vertical, bowl_vertical, base_tangential, bowl_tangential, rim_vertical, "
     r"rim_tangential, rim_radial\)$"),
    (dict(base_sensor_radius=0.0), r"^--base-sensor-radius=0\.0: must be a positive radius "
                                   r"\(m\)$"),
    (dict(bowl_sensor_radius=-0.2), r"^--bowl-sensor-radius=-0\.2: must be a positive "
                                    r"radius \(m\)$"),
    (dict(bowl_sensor_radius=float("nan")), r"^--bowl-sensor-radius=nan: must be a positive "
                                            r"radius \(m\)$"),
    (dict(excitation="2"), r"^lab\.uff: --excitation '2': the FRFs are referred to node "
                           r"'1'$"),
])
def test_bad_arguments_are_one_line(bfv, kwargs, message):
    """Bug caught: a refusal's text or its checks lost (a zero radius dividing a ratio, NaN
    passing `> 0` as False only through `not`), an FRF file's reference not checked."""
    arguments = dict(excitation="1", responses=CHANNELS)
    arguments.update(kwargs)
    with pytest.raises(MeasurementError, match=message):
        identify(_record(bfv), arguments.pop("excitation"), arguments.pop("responses"),
                 **arguments)


def test_a_record_of_another_type_is_a_type_error():
    """Bug caught: anything but a time or FRF record identified as one."""
    with pytest.raises(TypeError, match=r"^identify: expected a TimeRecord or FrfRecord, got "
                                        r"'data\.csv'$"):
        identify("data.csv", "force", {"bowl_vertical": "z"})


def test_a_record_whose_every_mode_is_incoherent_is_one_line(bfv):
    """Coherence 0.3 on both channels: the three modes found, none resolved, one line naming
    each with its frequency (the model's, to 4 digits) and reason. Bug caught: the reasons
    left out of the line (None in the message), a mode taken as resolved below the
    coherence limit."""
    f1, f2, f3 = (f"{f:.4g}" for f in bfv.natural_frequencies)
    reason = r"coherence 0\.30 below 0\.8"
    with pytest.raises(MeasurementError,
                       match=rf"^lab\.uff: the record resolves no mode \({f1} Hz: {reason}; "
                             rf"{f2} Hz: {reason}; {f3} Hz: {reason}\)$"):
        identify(_record(bfv, level=(0.3, 0.3)), "1", CHANNELS)
