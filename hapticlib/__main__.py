"""``python -m hapticlib``: see :mod:`hapticlib.cli`."""

import sys

from .cli import main

sys.exit(main())
