"""Entry point of ``python -m wakeml``."""

import sys

from wakeml.cli import main

sys.exit(main())
