"""``python -m swirl ARGS`` is ``swirl ARGS``."""

import sys

from studies.cli import main

sys.exit(main())
