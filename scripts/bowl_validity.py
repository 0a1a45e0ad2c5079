"""Where the reduced flexible bowl stops being trusted (docs/bowl.md, "validity limit").

Prints, for the flexible presets: (a) the frequency below which the Craig-Bampton reduced
feeder's responses per newton (rim vertical, tangential, radial; zp, theta_p) are within 1 %
of the unreduced FE bowl on the feeder; (b) the kept clamped n = 0 modes on the default
mesh against a finer one. Run:  OPENBLAS_NUM_THREADS=1 python scripts/bowl_validity.py
"""

import dataclasses
import sys

import numpy as np

import feeder_model
from feeder_model.bowl import MeshSettings, reduced_bowl
from feeder_model.core.modal import compute_coupled_basis
from feeder_model.model_bowl import bowl_geometry, full_bowl_of

FINE = MeshSettings(layers=3, length_ratio=1.5, grading=1.5, corner_ratio=0.25,
                    max_elements_along=120)
ROWS = ("zp", "theta_p", "rim_vertical", "rim_tangential", "rim_radial")


def frf(basis, omega):
    """(5, n) response per newton: zp, theta_p and the rim's three."""
    inverse = 1.0 / basis.modal_denominators(omega)
    gain = np.vstack((basis.modal_gain[2:4], basis.flexible.rim_gain))
    return gain @ inverse.T


def first_departure(reduced, full, omega, tolerance=0.01):
    """Per row the lowest frequency (Hz) where |reduced - full| > tolerance |full|."""
    error = np.abs(reduced - full) / np.abs(full)
    out = []
    for row in error:
        bad = np.nonzero(row > tolerance)[0]
        out.append(omega[bad[0]] / (2 * np.pi) if bad.size else np.inf)
    return out


def main(presets=("bfv_flexible", "bft_flexible")):
    omega = 2 * np.pi * np.geomspace(1.0, 8000.0, 4000)
    for name in presets:
        model = feeder_model.load(name)
        params = model.params
        full = compute_coupled_basis(params, full_bowl_of(params))
        reduced = model.basis
        kept = np.asarray(reduced.flexible.bowl.frequencies_hz)
        print(f"{name}: kept clamped n=0 modes (Hz) {np.round(kept, 1).tolist()}")
        print("  reduced vs full, 1 % first exceeded at (Hz):",
              dict(zip(ROWS, np.round(first_departure(frf(reduced, omega), frf(full, omega),
                                                       omega), 1).tolist())))
        geometry = dataclasses.replace(bowl_geometry(params), mode_count=16)
        coarse = reduced_bowl(geometry)
        fine = reduced_bowl(geometry, settings=FINE)
        fc, ff = np.asarray(coarse.frequencies_hz), np.asarray(fine.frequencies_hz)
        print("  clamped n=0 default mesh (Hz):", np.round(fc, 1).tolist())
        print("  clamped n=0 fine mesh    (Hz):", np.round(ff, 1).tolist())
        print("  default vs fine (%):", np.round(100 * (fc / ff - 1), 3).tolist(),
              list(coarse.family))
        mc = compute_coupled_basis(params, coarse)
        mf = compute_coupled_basis(params, fine)
        print("  mesh: default vs fine response, 1 % first exceeded at (Hz):",
              dict(zip(ROWS, np.round(first_departure(frf(mc, omega), frf(mf, omega),
                                                       omega), 1).tolist())))
        sys.stdout.flush()


if __name__ == "__main__":
    main(*(sys.argv[1:] and [tuple(sys.argv[1:])]))
