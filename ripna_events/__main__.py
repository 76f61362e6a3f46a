"""``python -m ripna_events`` is the same as ``python -m ripna_events.run``."""

import sys

from .app.cli import main

sys.exit(main())
