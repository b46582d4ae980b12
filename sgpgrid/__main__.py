"""``python -m sgpgrid``: the command line."""

import sys

from sgpgrid.app.cli import main

sys.exit(main())
