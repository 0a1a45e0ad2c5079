"""The flexible bowl in lab data: its modes found (measurement/bowl_modes) and its plate and
wall fitted to them (analysis/bowl_fit); the tests written for their mutation samples
(docs/mutation_testing.md, issue 25).

References: closed forms only. The FRFs are sums of single-degree-of-freedom accelerances
``-omega^2 A / (omega_n^2 - omega^2 + 2 j zeta omega_n omega)`` with known poles; the pole
columns are typed by hand with a known common factor; the fit runs against a stand-in bowl
whose modes are a known power law of the fitted parameters (so the answer is exact, and the
bounds are the parameter table's and the fit's factor 20); the finite-element bowl's clamped
n >= 1 modes scale exactly as ``sqrt(E)`` (stiffness proportional to the modulus, mass not),
and its Craig-Bampton reduction against the unreduced section (docs/bowl.md: within 2e-5
below 500 Hz).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import feeder_model
from feeder_model.core.coupling import ModeEntry
from feeder_model.core.errors import FeederConfigError
from feeder_model.measurement.errors import MeasurementError
from feeder_model.measurement.modal_fit import PoleColumn


@pytest.fixture(scope="module")
def flexible():
    return feeder_model.load("bfv_flexible").params


# --------------------------------------------------------------------------- bowl_modes
def test_the_bowl_band_starts_a_window_below_the_lowest_model_mode():
    """The band is 100-500 Hz, its low end lowered to the lowest model mode over 1.25 (the
    search window) when that is below 100 Hz, and cut to the excited band. Catches the window
    applied the other way (x 1.25), ``max`` for ``min`` at either end, and the excited band's
    ends ignored."""
    from feeder_model.measurement.bowl_modes import bowl_band
    assert bowl_band([], (2.0, 400.0)) == (100.0, 400.0)
    assert bowl_band([110.0, 126.0], (2.0, 1000.0)) == (88.0, 500.0)
    assert bowl_band([130.0, 110.0], (2.0, 1000.0)) == (88.0, 500.0)   # the lowest one
    assert bowl_band([140.0], (2.0, 1000.0)) == (100.0, 500.0)          # 112 Hz: 100 stays
    assert bowl_band([110.0], (95.0, 300.0)) == (95.0, 300.0)


def _columns(*frequencies_hz):
    return [PoleColumn(f, 0.02, 20) for f in frequencies_hz]


def test_scaled_numbering_finds_the_common_factor_and_names_a_missing_mode():
    """Columns 8 % above the model's modes 1 and 3 (mode 2's pole missing, mode 4's scaled
    frequency 248 Hz above the band's 240): modes 1 and 3 numbered, the factor 1.08, one line
    for mode 2 with its model and scaled frequencies, none for mode 4. Catches the factor not
    common (each mode's own window: 126 x 1.08 = 136 Hz is then nobody's), the missing line's
    band test inverted, and another number than the model's."""
    from feeder_model.measurement.bowl_modes import select_scaled
    model = [110.0, 126.0, 165.0, 230.0]
    selected, missing, scale = select_scaled(_columns(1.08 * 165.0, 1.08 * 110.0),
                                             (88.0, 240.0), model)
    assert [(j, c.frequency_hz) for j, c in selected] == [(1, 1.08 * 110.0), (3, 1.08 * 165.0)]
    assert scale == pytest.approx(1.08, rel=1e-12)
    assert missing == ("bowl mode 2 (model 126 Hz, x 1.080: 136.1 Hz): no stable pole near it",)


def test_scaled_numbering_prefers_the_smaller_factor_and_takes_each_column_once():
    """Two columns 118 and 121 Hz for one model mode at 120 Hz: either factor matches one
    mode exactly, and the tie goes to the factor nearer 1 (121 / 120). Two model modes 100
    and 103 Hz and one column 101.5 Hz: the column is numbered once. Catches the factor's
    penalty with the wrong sign, and a column given to two model modes."""
    from feeder_model.measurement.bowl_modes import select_scaled
    selected, missing, scale = select_scaled(_columns(118.0, 121.0), (100.0, 500.0), [120.0])
    assert [(j, c.frequency_hz) for j, c in selected] == [(1, 121.0)]
    assert scale == pytest.approx(121.0 / 120.0, rel=1e-12) and missing == ()
    selected, missing, _ = select_scaled(_columns(101.5), (90.0, 500.0), [100.0, 103.0])
    assert len(selected) == 1 and len(missing) == 1


def test_scaled_numbering_picks_the_nearest_column_within_five_percent():
    """Model mode 120 Hz, columns 114.5 Hz (4.7 % low: inside the 5 % tolerance at the factor
    1) and 126.5 Hz: at the factor 120 / 126.5 ... each factor matches one; with a second model
    mode at 126.5 Hz both are matched at the factor 1 exactly, each to its own. Catches the
    tolerance test ``<`` mutated to accept any distance (the 114.5 Hz column taken by the
    126.5 Hz mode) and the nearest-column choice inverted."""
    from feeder_model.measurement.bowl_modes import select_scaled
    selected, missing, scale = select_scaled(_columns(114.5, 126.5, 120.0), (100.0, 500.0),
                                             [120.0, 126.5])
    assert [(j, c.frequency_hz) for j, c in selected] == [(1, 120.0), (2, 126.5)]
    assert scale == 1.0 and missing == ()


def test_without_a_model_every_column_is_numbered_ascending_and_no_match_has_no_factor():
    """No model: the columns sorted and numbered 1, 2, ...; no factor. A model mode no
    column can reach within the 1.25 window: nothing numbered, factor None, and the mode
    named as missing at the factor 1. Catches the columns left unsorted, numbering from 0,
    and a factor reported for an empty match."""
    from feeder_model.measurement.bowl_modes import select_scaled
    selected, missing, scale = select_scaled(_columns(180.0, 120.0), (100.0, 500.0))
    assert [(j, c.frequency_hz) for j, c in selected] == [(1, 120.0), (2, 180.0)]
    assert missing == () and scale is None
    selected, missing, scale = select_scaled(_columns(100.0), (90.0, 500.0), [300.0])
    assert selected == [] and scale is None
    assert missing == ("bowl mode 1 (model 300 Hz, x 1.000: 300 Hz): no stable pole near it",)


def _accelerance(f, poles):
    w = 2 * np.pi * f
    return sum(-(w ** 2) * a / ((2 * np.pi * fn) ** 2 - w ** 2 + 2j * z * (2 * np.pi * fn) * w)
               for fn, z, a in poles)


def test_identify_bowl_finds_known_poles_numbered_by_the_model():
    """An FRF of three modes 120, 138 and 180 Hz (2, 2 and 1.5 % damping) and a model 9 %
    lower (110, 126, 165 Hz): every pole found within 1e-4 in frequency and 1e-3 in damping,
    numbered 1, 2, 3, the band from 110 / 1.25 = 88 Hz to the excited 400 Hz. With mode 2's
    pole left out: modes 1 and 3, entry 2 None. Catches the band or the model not passed to
    the fit, the factor lost (scale None), and the numbering compacted over a missing mode."""
    from feeder_model.measurement.bowl_modes import identify_bowl
    f = np.arange(0.0, 600.0, 0.25)
    poles = [(120.0, 0.02, 1.0), (138.0, 0.02, 0.8), (180.0, 0.015, 0.6)]
    found = identify_bowl(f, {"rim_vertical": _accelerance(f, poles)}, {}, (2.0, 400.0),
                          "synthetic", [110.0, 126.0, 165.0])
    assert found.band_hz == (88.0, 400.0) and found.nominal_hz == (110.0, 126.0, 165.0)
    assert [m.number for m in found.modes] == [1, 2, 3]
    assert found.frequencies_hz == pytest.approx([120.0, 138.0, 180.0], rel=1e-4)
    assert [m.damping_ratio for m in found.modes] == pytest.approx([0.02, 0.02, 0.015],
                                                                   rel=1e-3)
    assert found.scale == pytest.approx(1.09, abs=0.005) and found.missing == ()
    data = found.to_dict()
    assert data["band_hz"] == [88.0, 400.0] and data["model_hz"] == [110.0, 126.0, 165.0]
    assert [m["mode"] for m in data["modes"]] == [1, 2, 3]
    assert data["modes"][0]["natural_frequency_hz"] == pytest.approx(120.0, rel=1e-4)
    # (m5b) each mode's record under the keys identify's JSON reads: catches a
    # key renamed
    assert set(data["modes"][0]) == {"mode", "natural_frequency_hz", "damping_ratio",
                                     "stable_orders", "resolved", "reason", "coherence"}
    assert data["modes"][0]["resolved"] is True
    assert data["modes"][0]["stable_orders"] == found.modes[0].stable_orders
    without = identify_bowl(f, {"rim_vertical": _accelerance(f, [poles[0], poles[2]])}, {},
                            (2.0, 400.0), "synthetic", [110.0, 126.0, 165.0])
    assert [m.number for m in without.modes] == [1, 3]
    assert without.frequencies_hz[1] is None
    assert without.frequencies_hz[0] == pytest.approx(120.0, rel=1e-4)
    assert len(without.missing) == 1 and without.missing[0].startswith("bowl mode 2 (model 126")


def test_a_bowl_band_outside_the_lines_names_the_bowl_band_option():
    """``--bowl-band 600 700`` on lines up to 599.75 Hz: one error naming ``--bowl-band``
    (not the feeder's ``--band``). Catches the option's name left as ``--band`` and a given
    band treated as the default (a silent "not searched")."""
    from feeder_model.measurement.bowl_modes import identify_bowl
    f = np.arange(0.0, 600.0, 0.25)
    with pytest.raises(MeasurementError) as info:
        identify_bowl(f, {"rim_vertical": np.ones(f.size, complex)}, {}, (2.0, 400.0),
                      "synthetic", [110.0], band_hz=(600.0, 700.0))
    assert str(info.value) == ("--bowl-band=600,700: must lie within the measured lines "
                               "0-599.75 Hz and span at least 10 of them (0.25 Hz apart)")


def test_a_band_without_poles_is_one_line_and_keeps_the_band_and_the_model():
    """(m5b) A flat FRF (no pole) in the band 88-400 Hz: no bowl mode, one line "bowl modes:"
    and the fit's own reason, the band and the model's modes still reported. Catches the
    fit's reason lost and the model's modes dropped from a search that found nothing."""
    from feeder_model.measurement.bowl_modes import identify_bowl
    f = np.arange(0.0, 600.0, 0.25)
    found = identify_bowl(f, {"rim_vertical": np.ones(f.size, complex)}, {}, (2.0, 400.0),
                          "synthetic", [110.0])
    assert found.band_hz == (88.0, 400.0) and found.nominal_hz == (110.0,)
    assert found.modes == () and len(found.missing) == 1
    assert found.missing[0].startswith("bowl modes: synthetic: no stable pole between 88 and "
                                       "400 Hz")


def test_the_stabilisation_diagram_of_the_bowl_band_is_kept():
    """(m5b) The poles of the three-mode FRF (120, 138, 180 Hz) are in the stabilisation
    diagram identify_bowl returns (the plot's data), each within 1e-6. Catches the diagram
    dropped (None: ``identify --plot`` draws no bowl band)."""
    from feeder_model.measurement.bowl_modes import identify_bowl
    f = np.arange(0.0, 600.0, 0.25)
    poles = [(120.0, 0.02, 1.0), (138.0, 0.02, 0.8), (180.0, 0.015, 0.6)]
    found = identify_bowl(f, {"rim_vertical": _accelerance(f, poles)}, {}, (2.0, 400.0),
                          "synthetic", [110.0, 126.0, 165.0])
    diagram = found.stabilisation
    for fn, _, _ in poles:
        assert np.min(np.abs(diagram.frequency_hz - fn)) < 1e-6 * fn


def test_scaled_numbering_lists_the_columns_by_frequency_when_numbers_cross():
    """(m5b) Model modes 114.2, 120.9, 122.0 Hz, columns 115.3, 116.6, 117.3 Hz: at the factor
    117.3 / 120.9 = 0.9702 the targets are 110.8, 117.3, 118.4 Hz; mode 1 takes 115.3 (3.9 %,
    within 5 %), mode 2 117.3 (exact), mode 3 the one left, 116.6 (-1.5 %). The selection is
    listed ascending in frequency (the docstring), numbers 1, 3, 2. Catches the list sorted by
    number instead."""
    from feeder_model.measurement.bowl_modes import select_scaled
    selected, missing, scale = select_scaled(_columns(116.6, 117.3, 115.3), (80.0, 500.0),
                                             [114.2, 120.9, 122.0])
    assert scale == pytest.approx(117.3 / 120.9, rel=1e-12) and missing == ()
    assert [(j, c.frequency_hz) for j, c in selected] == [(1, 115.3), (3, 116.6), (2, 117.3)]


def test_frequencies_by_number_skip_unresolved_modes_and_end_at_the_last_found():
    """``frequencies_hz`` lists resolved modes by number: an unresolved mode 2 is None, no
    trailing None after the last resolved one, and no resolved mode gives []. Catches
    unresolved modes counted, numbering from 0, and the list cut one short."""
    from feeder_model.measurement.bowl_modes import BowlIdentification

    def mode(number, f, resolved=True):
        return SimpleNamespace(number=number, natural_frequency_hz=f, resolved=resolved)
    found = BowlIdentification((88.0, 500.0), (110.0, 126.0, 165.0, 230.0),
                               (mode(1, 120.0), mode(2, 137.0, False), mode(3, 180.0),
                                mode(4, 250.0, False)), ())
    assert found.frequencies_hz == [120.0, None, 180.0]
    assert BowlIdentification(None, (), (mode(1, 120.0, False),), ()).frequencies_hz == []
    assert BowlIdentification(None, (), (), ()).to_dict() == {
        "band_hz": None, "model_hz": [], "scale": None, "modes": [], "missing": []}


# --------------------------------------------------------------------------- bowl_fit
_F = np.array([110.0, 140.0, 190.0, 260.0])       # the stand-in's modes at the start (Hz)
_A = np.array([1.0, 0.3, 0.8, 0.5])               # exponents of the plate thickness
_B = np.array([0.2, 0.9, 0.4, 0.7])               # of the wall thickness
_HARMONICS = (1, 2, 0, 3)


def _stand_in(start, calls, limit_plate=None, modulus_power=0.5):
    """Bowl modes ``F (h_p / h_p0)^A (h_w / h_w0)^B (E / E0)^e``: exact in log space (``e``
    1/2 as a plate's; smaller to reach the fit's bounds within the 1.5 matching factor)."""
    def modes(params, settings=None, cache_dir=None):
        calls.append(cache_dir)
        if limit_plate is not None and params.bowl_plate_thickness > limit_plate:
            raise FeederConfigError("bowl_plate_thickness: outside the stand-in's geometry")
        f = (_F * (params.bowl_plate_thickness / start.bowl_plate_thickness) ** _A
             * (params.bowl_wall_thickness / start.bowl_wall_thickness) ** _B
             * (params.bowl_youngs_modulus / start.bowl_youngs_modulus) ** modulus_power)
        return [ModeEntry(float(v), n, 2 if n else 1, "bowl", "coupled")
                for v, n in sorted(zip(f, _HARMONICS))]
    return modes


def _truth(plate, wall, modulus=1.0, modulus_power=0.5):
    return _F * plate ** _A * wall ** _B * modulus ** modulus_power


def test_the_fit_recovers_a_known_plate_and_wall_exactly(flexible, monkeypatch):
    """Modes of a bowl with a 12 % thicker plate and a 7 % thinner wall (three of the stand-in's
    four, given unsorted): the fit returns those thicknesses to 1e-6 with zero residuals;
    the record keeps the start, the measured modes sorted, their numbers 1-3, the start's and
    the fit's model modes, the harmonics, every evaluation counted, and fitted parameters.
    Catches the start or the fitted values swapped or taken out of log space, the modes
    matched to the wrong model mode (the index off by one), the evaluations not counted, the
    harmonics of the start, and the fitted parameters not applied."""
    from feeder_model.analysis import bowl_fit
    calls = []
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", _stand_in(flexible, calls))
    truth = _truth(1.12, 0.93)[:3]
    fit = bowl_fit.fit_bowl(flexible, [truth[2], truth[0], truth[1]])
    assert fit.keys == ("bowl_plate_thickness", "bowl_wall_thickness")
    assert fit.start == (flexible.bowl_plate_thickness, flexible.bowl_wall_thickness)
    assert fit.fitted == pytest.approx((1.12 * flexible.bowl_plate_thickness,
                                        0.93 * flexible.bowl_wall_thickness), rel=1e-6)
    assert fit.measured_hz == tuple(truth) and fit.mode_numbers == (1, 2, 3)
    assert fit.model_start_hz == pytest.approx(tuple(_F[:3]), rel=1e-12)
    assert fit.model_fitted_hz == pytest.approx(tuple(truth), rel=1e-6)
    assert max(abs(r) for r in fit.residuals_hz) < 1e-4
    assert fit.harmonics == (1, 2, 0)
    assert fit.evaluations == len(calls) and 3 < fit.evaluations <= 60
    assert fit.params.bowl_plate_thickness == fit.fitted[0]
    assert fit.params.bowl_wall_thickness == fit.fitted[1]
    assert len(set(calls)) == 1 and calls[0] is not None   # one temporary cache for the fit
    data = fit.to_dict()
    assert data["fitted"] == dict(zip(fit.keys, fit.fitted))
    assert data["start"] == dict(zip(fit.keys, fit.start))
    assert data["mode_numbers"] == [1, 2, 3] and data["harmonics"] == [1, 2, 0]
    assert data["residuals_hz"] == list(fit.residuals_hz)
    assert data["evaluations"] == fit.evaluations
    assert data["model_start_hz"] == list(fit.model_start_hz)


def test_numbered_modes_with_gaps_fit_the_model_modes_of_their_numbers(flexible, monkeypatch):
    """identify's numbering ``[None, f2, None, f4]``: modes 2 and 4 fitted as such (the
    wall-dominated mode 2 and mode 4), the result still exact. Catches the gaps compacted
    (f2 fitted as mode 1) and the numbers counted from 0."""
    from feeder_model.analysis import bowl_fit
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", _stand_in(flexible, []))
    truth = _truth(0.9, 1.1)
    fit = bowl_fit.fit_bowl(flexible, [None, truth[1], None, truth[3]])
    assert fit.mode_numbers == (2, 4) and fit.measured_hz == (truth[1], truth[3])
    assert fit.model_start_hz == pytest.approx((_F[1], _F[3]), rel=1e-12)
    assert fit.harmonics == (2, 3)
    assert fit.fitted == pytest.approx((0.9 * flexible.bowl_plate_thickness,
                                        1.1 * flexible.bowl_wall_thickness), rel=1e-6)


def test_the_fit_stops_at_a_factor_20_and_at_the_parameter_table(flexible, monkeypatch):
    """The modulus alone (a stand-in with ``f ~ E^0.1``): modes 0.7 x the start's ask for
    E / 35 and stop at E / 20; from a start of 1e14 Pa, modes 1.4 x ask for 2.9e15 Pa and stop
    at the table's 1e15 Pa (below 20 x 1e14); 1.1 x with ``f ~ sqrt(E)`` is 1.21 E, inside.
    Catches the factor 20 applied the wrong way, ``min`` for ``max`` in the bounds, and the
    table's limits ignored."""
    from feeder_model.analysis import bowl_fit
    modulus = flexible.bowl_youngs_modulus
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", _stand_in(flexible, []))
    fit = bowl_fit.fit_bowl(flexible, list(_truth(1.0, 1.0, 1.1 ** 2)[:2]),
                            keys=["bowl_youngs_modulus"])
    assert fit.fitted[0] == pytest.approx(1.21 * modulus, rel=1e-6)
    monkeypatch.setattr(bowl_fit, "model_bowl_modes",
                        _stand_in(flexible, [], modulus_power=0.1))
    fit = bowl_fit.fit_bowl(flexible, list(0.7 * _F[:2]), keys=["bowl_youngs_modulus"])
    assert fit.fitted[0] == pytest.approx(modulus / 20.0, rel=1e-6)
    stiff = flexible.replace(bowl_youngs_modulus=1e14)
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", _stand_in(stiff, [], modulus_power=0.1))
    fit = bowl_fit.fit_bowl(stiff, list(1.4 * _F[:2]), keys=["bowl_youngs_modulus"])
    assert fit.fitted[0] == pytest.approx(1e15, rel=1e-6)


def test_a_trial_outside_the_geometry_is_steered_away_from(flexible, monkeypatch):
    """A stand-in that refuses plates above 1.3 x the start (as the parameters refuse a plate
    thicker than the bowl): the fit still finds the 1.2 x plate. Catches the refusal
    propagated out of the fit (a traceback) or returned as no residual at all."""
    from feeder_model.analysis import bowl_fit
    monkeypatch.setattr(bowl_fit, "model_bowl_modes",
                        _stand_in(flexible, [], limit_plate=1.3 * flexible.bowl_plate_thickness))
    fit = bowl_fit.fit_bowl(flexible, list(_truth(1.2, 1.0)[:3]),
                            keys=["bowl_plate_thickness"])
    assert fit.fitted[0] == pytest.approx(1.2 * flexible.bowl_plate_thickness, rel=1e-6)


def test_a_trial_listing_fewer_modes_is_steered_away_from(flexible, monkeypatch):
    """(m5b) A stand-in whose bowl lists only its two lowest modes for walls thinner than the
    start (the third moved past the list's end, as a trial's modes past 2 kHz), fitting three
    modes of a 20 % thicker plate on the start's wall: the Jacobian's steps (towards thinner
    walls) meet the short lists and the fit still ends within 1e-3 of the truth. Catches the
    guard for a mode the trial does not list dropped (an IndexError out of the fit)."""
    from feeder_model.analysis import bowl_fit
    full = _stand_in(flexible, [])
    short_lists = []

    def short(params, settings=None, cache_dir=None):
        modes = full(params, settings, cache_dir)
        if params.bowl_wall_thickness < 0.9999 * flexible.bowl_wall_thickness:
            short_lists.append(params)
            return modes[:2]
        return modes
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", short)
    fit = bowl_fit.fit_bowl(flexible, list(_truth(1.2, 1.0)[:3]))
    assert short_lists
    assert fit.fitted == pytest.approx((1.2 * flexible.bowl_plate_thickness,
                                        flexible.bowl_wall_thickness), rel=1e-3)


def test_the_fit_s_jacobian_steps_over_a_ripple_of_the_model_s_frequencies(flexible,
                                                                          monkeypatch):
    """(m5b) The FE frequencies are not smooth on the scale of scipy's default difference step
    (1.5e-8 of the log thickness): a solver's round-off, a mesh that follows the dimensions.
    A stand-in with a ripple of 1e-7 (relative, fast in the thicknesses: 20x below the
    reduction's own 2e-5) on its exact power law: the fit's step of 1e-3 still recovers the
    12 % thicker plate and the 7 % thinner wall to 1e-6 (a default step differentiates the
    ripple: 1.5 % off, residuals of Hz). Catches ``diff_step`` dropped."""
    from feeder_model.analysis import bowl_fit
    exact = _stand_in(flexible, [])

    def rippled(params, settings=None, cache_dir=None):
        wave = 1.0 + 1e-7 * math.sin(3e7 * (math.log(params.bowl_plate_thickness)
                                             + math.log(params.bowl_wall_thickness)))
        return [ModeEntry(m.frequency_hz * wave, m.harmonic, m.multiplicity, m.kind, m.family)
                for m in exact(params, settings, cache_dir)]
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", rippled)
    fit = bowl_fit.fit_bowl(flexible, list(_truth(1.12, 0.93)[:3]))
    assert fit.fitted == pytest.approx((1.12 * flexible.bowl_plate_thickness,
                                        0.93 * flexible.bowl_wall_thickness), rel=1e-6)


@pytest.mark.parametrize("measured, message", [
    ([], "bowl modes=[]: need one or more positive, finite frequencies (Hz)"),
    ([None, None], "bowl modes=[None, None]: need one or more positive, finite frequencies "
                   "(Hz)"),
    ([110.0, True], "bowl modes=[110.0, True]: need one or more positive, finite frequencies "
                    "(Hz)"),
    ([110.0, math.nan], "bowl modes=[110.0, nan]: need one or more positive, finite "
                        "frequencies (Hz)"),
    ([110.0, 0.0], "bowl modes=[110.0, 0.0]: need one or more positive, finite frequencies "
                   "(Hz)"),
    ([None, "125"], "bowl modes=[None, '125']: need one or more positive, finite frequencies "
                    "(Hz)"),
    ([None, 130.0, 120.0], "bowl modes=[None, 130.0, 120.0]: numbered modes must ascend in "
                           "frequency (the model's bowl modes are numbered so)"),
])
def test_bad_measured_modes_are_one_line(flexible, measured, message):
    """Bad input, refused before any bowl is built: no mode, only gaps, a bool, NaN, zero, a
    string, gapped modes out of order. Catches each test of the list dropped or inverted
    (``and`` for ``or``, ``f < 0`` for ``f <= 0``) and the ascending check skipped."""
    from feeder_model.analysis.bowl_fit import fit_bowl
    with pytest.raises(FeederConfigError) as info:
        fit_bowl(flexible, measured)
    assert str(info.value) == message


def test_a_rigid_bowl_or_a_foreign_key_is_one_line(flexible):
    """The rigid BFV (no bowl group) and a key outside the bowl's: one line each, naming the
    key and the keys allowed. Catches the key check skipped and its message's list."""
    from feeder_model.analysis.bowl_fit import bowl_frequencies, fit_bowl, model_bowl_modes
    rigid = feeder_model.load("bfv").params
    text = "bowl_radius: not given, the bowl is rigid (a bowl fit needs the bowl's parameter group)"
    for call in (lambda: fit_bowl(rigid, [110.0]), lambda: model_bowl_modes(rigid),
                 lambda: bowl_frequencies(rigid)):
        with pytest.raises(FeederConfigError) as info:
            call()
        assert str(info.value) == text
    with pytest.raises(FeederConfigError) as info:
        fit_bowl(flexible, [110.0], keys=["bowl_plate_thickness", "spring_stiffness"])
    assert str(info.value) == ("spring_stiffness: not a bowl parameter a fit can vary (one of "
                               "bowl_plate_thickness, bowl_wall_thickness, bowl_wall_height, "
                               "bowl_radius, bowl_youngs_modulus)")


def test_a_mode_the_start_cannot_match_is_one_line(flexible, monkeypatch):
    """A measured mode 1.49 x its model mode is fitted; 1.51 x or 1 / 1.51 x is refused naming
    the mode, its number and the model's; a fifth mode where the model lists four names the
    count. Catches the factor's test one-sided (no ``abs``), ``>=`` moved off 1.5, and a
    fifth mode indexing past the list (IndexError)."""
    from feeder_model.analysis import bowl_fit
    monkeypatch.setattr(bowl_fit, "model_bowl_modes", _stand_in(flexible, []))
    bowl_fit.fit_bowl(flexible, [1.49 * 110.0], keys=["bowl_youngs_modulus"],
                      max_evaluations=3)
    for factor in (1.51, 1 / 1.51):
        with pytest.raises(FeederConfigError) as info:
            bowl_fit.fit_bowl(flexible, [factor * 110.0])
        assert str(info.value) == (
            f"bowl modes: {factor * 110.0:g} Hz (bowl mode 1) cannot be matched: the model's "
            "bowl mode 1 is 110 Hz, more than a factor 1.5 away (the model's bowl modes: 110, "
            "140, 190, 260 Hz ...); renumber the modes or start from closer dimensions")
    with pytest.raises(FeederConfigError) as info:
        bowl_fit.fit_bowl(flexible, [110.0, 140.0, 190.0, 260.0, 300.0])
    assert str(info.value) == ("bowl modes: 300 Hz (bowl mode 5) cannot be matched: the model "
                               "lists 4 bowl modes up to 2 kHz (110, 140, 190, 260 Hz ...)")


@pytest.fixture(scope="module")
def coarse():
    from feeder_model.bowl import MeshSettings
    return MeshSettings(layers=1, length_ratio=6.0, max_elements_along=12)


def test_the_reduced_bowl_modes_are_the_unreduced_section_s_below_500_hz(flexible, coarse,
                                                                         tmp_path):
    """The Craig-Bampton feeder's bowl modes (model_bowl_modes) against the whole FE
    section's (bowl_frequencies) below 500 Hz: the same harmonics and frequencies within
    1e-4 (docs/bowl.md: 2e-5), each list ascending, every entry of kind "bowl", and the
    reduced bowl cached where it was told. Catches the n >= 1 modes dropped (or n = 0 ones
    listed twice), the feeder modes listed as bowl modes, the list unsorted, the section's
    rigid hub fields not removed from its stiffness, and the cache folder ignored."""
    from feeder_model.analysis.bowl_fit import bowl_frequencies, model_bowl_modes
    reduced = model_bowl_modes(flexible, coarse, tmp_path / "cache")
    full = bowl_frequencies(flexible, coarse)
    assert any((tmp_path / "cache").iterdir())
    low = [m for m in reduced if m.frequency_hz < 500.0]
    reference = [m for m in full if m.frequency_hz < 500.0]
    # (bowl_frequencies stops at n = 4, model_bowl_modes at 2 kHz: n = 5's 487 Hz is only in
    # the latter)
    assert [m.harmonic for m in low] == [1, 2, 0, 3, 4, 5]
    assert [m.harmonic for m in reference] == [1, 2, 0, 3, 4]
    for a, b in zip(low, reference):
        assert a.frequency_hz == pytest.approx(b.frequency_hz, rel=1e-4)
    for modes in (reduced, full):
        assert [m.frequency_hz for m in modes] == sorted(m.frequency_hz for m in modes)
        assert {m.kind for m in modes} == {"bowl"}
        assert all(m.multiplicity == (2 if m.harmonic else 1) for m in modes)
        # (m5b) the n >= 1 modes are of the coupled bending-membrane family (bowl/results.py's
        # documented family), in the reference too: catches bowl_frequencies' family dropped
        assert {m.family for m in modes if m.harmonic} == {"coupled"}
    assert reduced[-1].frequency_hz > 1500.0           # up to the clamped list's 2 kHz
    # HARMONICS = 4: the n = 0 modes up to 2 x 4, two of each n = 1 ... 4
    assert sum(1 for m in full if m.harmonic == 0) == 8
    assert {m.harmonic for m in full} == {0, 1, 2, 3, 4}
    assert all(sum(1 for m in full if m.harmonic == n) == 2 for n in range(1, 5))


def test_the_clamped_bowl_modes_scale_as_the_square_root_of_the_modulus(flexible, coarse,
                                                                        tmp_path):
    """Clamped at the hub (the n >= 1 modes, which the 3-DOF support leaves clamped), the FE
    bowl's stiffness is proportional to E and its mass is not: a modulus 1.21 x gives every
    n >= 1 mode 1.1 x, in both lists. Catches a list's n >= 1 modes taken from the starting
    bowl instead of the trial's (the fit would then not move them) or from another harmonic."""
    from feeder_model.analysis.bowl_fit import bowl_frequencies, model_bowl_modes
    stiffer = flexible.replace(bowl_youngs_modulus=1.21 * flexible.bowl_youngs_modulus)
    # model_bowl_modes lists up to 2 kHz (13 n >= 1 modes stay below it at 1.1 x),
    # bowl_frequencies two of each n = 1 ... 4
    for listing, limit_hz, count in ((lambda p: model_bowl_modes(p, coarse, tmp_path),
                                      2000.0, 13),
                                     (lambda p: bowl_frequencies(p, coarse), math.inf, 8)):
        base = [m.frequency_hz for m in listing(flexible)
                if m.harmonic >= 1 and 1.1 * m.frequency_hz < limit_hz]
        scaled = [m.frequency_hz for m in listing(stiffer) if m.harmonic >= 1]
        assert len(base) == len(scaled) == count
        np.testing.assert_allclose(scaled, 1.1 * np.array(base), rtol=1e-6)
