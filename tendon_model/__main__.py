"""``python -m tendon_model``: the ``tendon`` command line."""

import sys

from tendon_model.cli.app import main

sys.exit(main())
