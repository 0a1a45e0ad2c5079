"""The reduced flexible bowl's validity limit (core/coupling.validity_limit, REDUCTION_MARGIN):
below it the Craig-Bampton model's responses are within 1 % of the unreduced FE bowl on the
feeder (``reduced=False``), the reference assembled from every clamped n = 0 mode of the mesh
(a nonsingular change of the FE coordinates: the FE model itself)."""

import tempfile

import numpy as np
import pytest

import feeder_model
from feeder_model.bowl import MeshSettings, full_bowl, reduced_bowl
from feeder_model.core.coupling import REDUCTION_MARGIN, validity_limit
from feeder_model.core.modal import compute_coupled_basis
from feeder_model.model_bowl import bowl_geometry

#: A lean mesh (one layer, elements six thicknesses long, uniform): the full model in ~1 s.
LEAN = MeshSettings(layers=1, length_ratio=6.0, grading=1.0, corner_ratio=1.0)
ROWS = ("zp", "theta_p", "rim_vertical", "rim_tangential")


def _responses(basis, omega: np.ndarray) -> np.ndarray:
    """Complex response per newton of one magnet: zp, theta_p, rim vertical, tangential."""
    inverse = 1.0 / basis.modal_denominators(omega)
    gain = np.vstack((basis.modal_gain[2:4], basis.flexible.rim_gain[:2]))
    return gain @ inverse.T


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["bfv_flexible", "bft_flexible"])
def test_the_reduced_response_is_within_1_percent_of_the_full_below_the_limit(preset):
    """Bug caught: a validity limit too generous (the old highest kept mode / 1.5: 3-4 kHz,
    where the reduced rim response is 5-20 % off the unreduced one) or wastefully low.

    The preset's bowl on a lean mesh (the limit is computed on the same mesh): at every
    frequency from 1 Hz to the limit the reduced feeder's support and rim responses are
    within 1 % of the unreduced FE bowl on the feeder, and the rim's vertical response departs
    by more than 1 % below 1.5 x the limit (the margin is not idle)."""
    params = feeder_model.load(preset).params
    geometry = bowl_geometry(params)
    with tempfile.TemporaryDirectory() as cache:
        reduced = reduced_bowl(geometry, settings=LEAN, cache_dir=cache)
        full = full_bowl(geometry, settings=LEAN, cache_dir=cache)
    limit = validity_limit(reduced)
    assert limit == pytest.approx(max(reduced.frequencies_hz) / REDUCTION_MARGIN)
    omega = 2.0 * np.pi * np.geomspace(1.0, 1.5 * limit, 3000)
    a = _responses(compute_coupled_basis(params, reduced), omega)
    b = _responses(compute_coupled_basis(params, full), omega)
    error = np.abs(a - b) / np.abs(b)
    below = omega <= 2.0 * np.pi * limit
    for row, name in enumerate(ROWS):
        assert error[row, below].max() < 0.01, name
    assert error[2, ~below].max() > 0.01
