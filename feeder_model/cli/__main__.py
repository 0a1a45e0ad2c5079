"""``python -m feeder_model.cli``: the ``feeder-model`` command line."""

import sys

from feeder_model.cli.main import main

sys.exit(main())
