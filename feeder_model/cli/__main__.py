"""``python -m feeder_model.cli``: the ``feeder-model`` command line."""

import sys

from .main import main

sys.exit(main())
