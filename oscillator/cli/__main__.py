"""``python -m oscillator.cli``: the ``frictionfmu`` console script."""

import sys

from .console import main

sys.exit(main())
