"""The flexible bowl: an axisymmetric finite-element model (scikit-fem), its Craig-Bampton
reduction at the hub, and its cache (docs/bowl.md).

====================  =====================================================================
:mod:`.geometry`      :class:`BowlGeometry`, the bowl's dimensions and material (validated)
:mod:`.mesh`          the meridian mesh (:class:`MeshSettings`)
:mod:`.fe`            axisymmetric solid elements with circumferential harmonics
:mod:`.modes`         clamped modes per harmonic
:mod:`.reduction`     Craig-Bampton at the hub
:mod:`.results`       :class:`BowlMode`, :class:`ReducedBowl` (plain data)
:mod:`.recovery`      displacements on the wall and the meridian
:mod:`.cache`         the on-disk cache
:mod:`.build`         :func:`~feeder_model.bowl.build.reduced_bowl`, ``full_bowl``,
                      :func:`~feeder_model.bowl.build.clamped_modes`
:mod:`.plots`         the 3-D mode-shape figure (imports matplotlib lazily)
====================  =====================================================================
"""

from feeder_model.bowl.build import clamped_modes, full_bowl, reduced_bowl
from feeder_model.bowl.cache import BowlCacheWarning, default_cache_dir
from feeder_model.bowl.geometry import DEFAULT_MODE_COUNT, BowlGeometry
from feeder_model.bowl.mesh import DEFAULT_MESH, MeshSettings
from feeder_model.bowl.plots import mode_title, plot_bowl_modes, plot_mode_shapes
from feeder_model.bowl.results import BowlMode, ReducedBowl

__all__ = [
    "BowlCacheWarning", "BowlGeometry", "BowlMode", "DEFAULT_MESH", "DEFAULT_MODE_COUNT",
    "MeshSettings", "ReducedBowl", "clamped_modes", "default_cache_dir", "full_bowl",
    "mode_title", "plot_bowl_modes", "plot_mode_shapes", "reduced_bowl",
]
