"""The ``feeder-model`` command line (see :mod:`feeder_model.cli.main` for its structure).

``python -m feeder_model.cli`` and the ``feeder-model`` console script run :func:`main`.
"""

from feeder_model.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
