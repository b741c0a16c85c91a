"""``python -m hepsopt``."""

import sys

from .cli import main

sys.exit(main())
