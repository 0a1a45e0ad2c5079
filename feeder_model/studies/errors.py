"""The error of a tolerance study's input (spec file, sample count, scheduler address)."""

from feeder_model.core.errors import FeederModelError


class StudyError(FeederModelError):
    """A tolerance spec, a study option or a Dask scheduler is unusable.

    The message starts with the key and its value, e.g.
    ``parameters.spring_stiffness.normal.sigma_rel=-0.05: must be > 0``.
    """
