"""The validation report: paper numbers from feeder_model.core.paper, model numbers computed."""

import json
import math

import numpy as np
import pytest

from feeder_model.core import paper
from feeder_model.analysis import frf_sum, point_inertance, validate


@pytest.fixture(scope="module")
def report():
    return validate()


def test_table4_rows_are_the_paper_and_the_model(report, feeders):
    rows = report.table("table4")
    assert len(rows) == 6
    for r in rows:
        j = int(r.quantity[1]) - 1
        assert r.paper == paper.TABLE4_NUMERICAL_HZ[r.feeder][j]
        assert r.experimental == paper.TABLE4_EXPERIMENTAL_HZ[r.feeder][j]
        assert r.model == pytest.approx(feeders[r.feeder].natural_frequencies[j], rel=1e-12)
        assert abs(r.difference) <= 0.1  # Table 4 reproduced to 0.1 Hz


def test_table5_flags_exactly_the_inconsistent_entry(report, feeders):
    rows = report.table("table5")
    assert len(rows) == 18  # 3 coordinates (zb is the normalization) x 3 modes x 2 feeders
    flagged = [(r.feeder, r.quantity) for r in rows if r.note]
    assert flagged == [("bft", "mode 2 theta_p")]
    for r in rows:
        if not r.note:
            assert abs(r.relative_difference) < 0.02 or abs(r.difference) < 0.01, r
    # The note's numbers follow eq. (4) with the paper's printed entries: 0.038 + a (1 - 1).
    note = [r.note for r in rows if r.note][0]
    assert "gives 0.038" in note and "-0.0632" in note


def test_table6_compares_peak_to_peak_at_mount_and_spring_radii(report, feeders):
    for r in report.table("table6"):
        model = feeders[r.feeder]
        acc = model.predict(paper.DRIVE_FREQUENCY_HZ[r.feeder]).accelerations
        direction, key = r.quantity.split()[0], r.quantity.split()[1].strip("()")
        assert r.paper == paper.TABLE6_NUMERICAL_G[r.feeder][direction]
        assert r.experimental == paper.TABLE6_EXPERIMENTAL_G[r.feeder][direction]
        assert r.model == pytest.approx(2 * acc[key] / 9.81, rel=1e-12)
        assert r.model_si == pytest.approx(acc[key], rel=1e-12)
        assert r.convention.startswith("peak-to-peak")
    bfv_bowl = [r for r in report.table("table6", "bfv") if r.quantity.startswith("theta_p")][0]
    assert "2.05 r_p" in bfv_bowl.note


def test_floor_forces_reproduce_section_4(report):
    rows = {r.quantity: r for r in report.table("floor_forces")}
    assert rows["vertical, phi_z = 100 deg"].paper == 56.0
    assert rows["vertical, phi_z = 100 deg"].relative_difference == pytest.approx(0, abs=0.01)
    assert rows["tangential, phi_z = 100 deg"].relative_difference == pytest.approx(0, abs=0.01)
    assert abs(rows["vertical, phi_z = 105 deg"].relative_difference) < 0.06
    assert abs(rows["tangential, phi_z = 105 deg"].relative_difference) < 0.07


def test_markdown_holds_paper_and_model_numbers_and_conventions(report, bfv, bft):
    md = report.to_markdown()
    nominal = 2 * bfv.predict(49.0).floor_forces["vertical"]
    modified = {k: 2 * v for k, v in
                bfv.with_parameters(spring_angle_deg=100.0).predict(49.0).floor_forces.items()}
    for text in (f"{nominal:.4g}", f"{modified['tangential']:.4g}",
                 f"{bft.natural_frequencies[2]:.2f}", f"{bfv.mode_shapes[1, 2]:.4g}",
                 f"{2 * bft.predict(49.3).accelerations['bowl_tangential'] / 9.81:.3g}"):
        assert text in md, text
    for value in (paper.TABLE6_NUMERICAL_G["bfv"]["theta_p"],
                  paper.TABLE4_EXPERIMENTAL_HZ["bft"][1],
                  paper.FLOOR_FORCES_BFV_N[105.0]["tangential"],
                  paper.DESIGN_STUDY_BFV["mode3_frequency_hz"]):
        assert f"| {value:.4g} |" in md, value
    assert "PEAK-TO-PEAK" in md and "mount radius r_m" in md and "spring radius r_p" in md
    assert "--paper-study mass-stiffness" in md


def test_model_numbers_are_computed_not_typed(bft, bfv):
    stiffer = bfv.with_parameters(spring_stiffness=1.21 * bfv.params.spring_stiffness)
    changed = validate({"bft": bft, "bfv": stiffer})
    f3 = [r for r in changed.table("table4", "bfv") if r.quantity == "f3"][0]
    assert f3.model == pytest.approx(stiffer.natural_frequencies[2])
    assert f3.model == pytest.approx(1.1 * bfv.natural_frequencies[2], rel=0.01)  # f ~ sqrt(k)


def test_paper_numbers_come_from_the_paper_module(monkeypatch):
    monkeypatch.setitem(paper.TABLE4_NUMERICAL_HZ, "bft", (5.9, 10.0, 99.25))
    md = validate().to_markdown()
    assert "| 99.25 |" in md


@pytest.mark.slow
def test_write_creates_markdown_and_small_figures(tmp_path, report):
    paths = report.write(tmp_path / "out")
    md = paths["markdown"].read_text()
    for key in ("mode_shapes", "frf_sum", "operating"):
        png = paths[key]
        assert png.parent == tmp_path / "out"
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) < 150_000
        assert f"]({png.name})" in md


def test_json_is_finite_and_marks_peak_to_peak_keys(report):
    data = json.loads(json.dumps(report.to_dict(), allow_nan=False))
    row = data["tables"]["floor_forces"][0]
    assert {"paper_pp", "model_pp", "model_si"} <= set(row)
    assert row["model_si"] == pytest.approx(row["model_pp"] / 2)
    t4 = data["tables"]["table4"][0]
    assert {"paper", "model", "experimental"} <= set(t4)
    assert [s["name"] for s in data["design_studies"]] == ["spring-angle", "mass-stiffness"]


@pytest.mark.parametrize("name", ["bfv", "bft"])
def test_frf_sum_peaks_at_the_natural_frequencies(feeders, name):
    model = feeders[name]
    for fn in model.natural_frequencies:
        f = np.linspace(0.9 * fn, 1.1 * fn, 4001)
        assert f[np.argmax(frf_sum(model, f))] == pytest.approx(fn, rel=0.01)


def test_point_inertance_is_reciprocal_and_vanishes_statically(bfv):
    inertance = point_inertance(bfv, [0.001, 0.002, 30.0])
    np.testing.assert_allclose(inertance, np.swapaxes(inertance, 1, 2), rtol=1e-10, atol=0)
    # Quasi-static: displacement per force is constant, so inertance ~ omega^2.
    ratio = np.abs(inertance[1]).sum() / np.abs(inertance[0]).sum()
    assert ratio == pytest.approx(4.0, rel=1e-4)
    # The vertical driving point of the base: inertance = -omega^2 H_zb,zb.
    h = bfv.receptance(30.0)[0, 0]
    assert inertance[2, 0, 0] == pytest.approx(-(2 * math.pi * 30.0) ** 2 * h, rel=1e-12)


def test_complex_sum_option(bfv):
    f = np.array([20.0, 40.0])
    total = point_inertance(bfv, f).sum(axis=(1, 2))
    np.testing.assert_allclose(frf_sum(bfv, f, kind="complex"), np.abs(total) / 9.80665)
    with pytest.raises(ValueError):
        frf_sum(bfv, f, kind="other")


@pytest.mark.slow
def test_figures_in_their_own_directory_are_linked_relatively(tmp_path, report):
    paths = report.write(tmp_path / "docs", tmp_path / "docs" / "img")
    md = paths["markdown"].read_text()
    assert paths["frf_sum"] == tmp_path / "docs" / "img" / "validation_frf_sum.png"
    assert "](img/validation_frf_sum.png)" in md
