"""The error type of the analysis toolkit.

Bad parameters and bad files keep using :class:`~feeder_model.core.errors.FeederConfigError` (the
message names the file and the key) and bad drive frequencies or forces
:class:`~feeder_model.core.errors.DriveCommandError`; :class:`AnalysisError` is for a request the
toolkit cannot meet (an empty sweep grid, tuning constraints no frequency satisfies, a file it
cannot write). All are :class:`~feeder_model.core.errors.FeederModelError`, so the command line
prints one line and exits with status 2.
"""

from feeder_model.core.errors import FeederModelError


class AnalysisError(FeederModelError):
    """An analysis request that cannot be met (bad grid, infeasible constraints, file errors)."""
