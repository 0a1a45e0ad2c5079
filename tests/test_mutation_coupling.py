"""core/coupling's helpers by hand (issue 25, mutation): the hub map of eq. (4), the strain
energy classification, the damping per kind, the eigenproblem's refusals and the reduced
model's validity limit, each against a value worked out in the test."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from feeder_model.core.coupling import (ModeEntry, classify, hub_map, modal_damping_of,
                                        solve_coupled, support_observation, validity_limit)
from feeder_model.core.errors import FeederConfigError


def test_the_hub_follows_the_support_as_eq_4_says():
    """Catches the hub's twist built with a sign of eq. (4) wrong (theta_p = theta_b +
    a (zb - zp)), the hub's axial motion taken from zb, or a modal coordinate shifted: the
    coupled vector (zb, theta_b, zp, q1, q2) = (1, 2, 3, 4, 5) with a = 0.5 puts the hub at
    z = 3, theta = 2 + 0.5 (1 - 3) = 1, and the support's theta_p at 1 too."""
    r = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert hub_map(0.5, 2) @ r == pytest.approx([3.0, 1.0, 4.0, 5.0])
    assert support_observation(0.5, 2) @ r == pytest.approx([1.0, 2.0, 3.0, 1.0])
    assert hub_map(0.5, 0).shape == (2, 3)


def test_the_three_modes_least_strained_in_the_bowl_are_the_feeders():
    """Catches the share computed over the wrong coordinates (the bowl's are q, from index 3),
    the share not normalised by the mode's whole strain energy, more or fewer than three
    feeder modes, or the largest shares taken: K = diag(1, 1, 1, 4, 9) and five unit modes
    with known shares."""
    k = np.diag([1.0, 1.0, 1.0, 4.0, 9.0])
    shapes = np.array([[1.0, 0.0, 0.0, 0.0, 1.0],
                       [0.0, 1.0, 0.0, 0.0, 0.0],
                       [0.0, 0.0, 1.0, 0.0, 0.0],
                       [0.0, 0.0, 1.0, 1.0, 0.0],
                       [1.0, 0.0, 0.0, 0.0, 1.0]])
    kinds, share = classify(shapes, k)
    # mode 0: (zb, q2) -> 9 / (1 + 9); mode 1: theta_b only -> 0; mode 2: zp, q1 -> 4 / 5;
    # mode 3: q1 only -> 1; mode 4: zb, q2 -> 0.9
    assert share == pytest.approx([0.9, 0.0, 0.8, 1.0, 0.9])
    assert kinds == ("feeder", "feeder", "feeder", "bowl", "bowl")


def test_the_feeder_modes_take_modal_damping_in_order_and_the_bowls_theirs():
    """Catches the feeder modes' damping taken out of order or from the wrong list, and the
    bowl's modes given a feeder ratio."""
    params = SimpleNamespace(modal_damping=(0.01, 0.02, 0.03), bowl_damping_ratio=0.05)
    kinds = ("bowl", "feeder", "feeder", "bowl", "feeder")
    assert modal_damping_of(kinds, params) == pytest.approx([0.05, 0.01, 0.02, 0.05, 0.03])


def test_the_eigenproblems_refusals_are_one_line():
    """Catches a negative stiffness eigenvalue (an unstable coupled feeder) returned as a NaN
    frequency, and an indefinite mass matrix's LinAlgError escaping as a traceback."""
    omega, shapes = solve_coupled(np.diag([1.0, 4.0]), np.diag([4.0, 4.0]))
    assert omega == pytest.approx([1.0, 2.0])
    with pytest.raises(FeederConfigError) as error:
        solve_coupled(np.eye(2), np.diag([-1.0, 4.0]))
    assert str(error.value) == (
        "the feeder with its flexible bowl gives a non-positive or non-finite natural "
        "frequency (omega^2 = [-1.0, 4.0] rad^2/s^2): bowl_youngs_modulus and the feeder's "
        "stiffnesses are too far apart")
    with pytest.raises(FeederConfigError, match=r"non-positive or non-finite"):
        solve_coupled(np.eye(2), np.diag([0.0, 4.0]))
    with pytest.raises(FeederConfigError) as error:
        solve_coupled(np.diag([1.0, -1.0]), np.eye(2))
    assert str(error.value).startswith("the coupled eigenproblem K psi = w^2 M psi failed: ")
    assert "\n" not in str(error.value)


def test_the_validity_limit_is_the_highest_kept_mode_over_one_and_a_half():
    """Catches the limit taken from the lowest kept mode, another margin than 1.5, and a bowl
    without kept modes given a limit of 0 (every drive flagged) instead of none."""
    assert validity_limit(SimpleNamespace(frequencies_hz=[300.0, 120.0, 600.0])) == 400.0
    assert validity_limit(SimpleNamespace(frequencies_hz=[])) == math.inf


def test_a_mode_entrys_json_has_its_four_keys():
    """Catches a key misspelt or a value swapped in ``feeder-model bowl``'s JSON, and the
    family (not part of the JSON) leaking into it."""
    entry = ModeEntry(52.0, 0, 1, "bowl", "bending")
    assert entry.to_dict() == {"frequency_hz": 52.0, "harmonic": 0, "multiplicity": 1,
                               "kind": "bowl"}
    assert ModeEntry(1.0, 2, 2, "bowl").family == ""
