"""``python -m ripna_events.run``: the command line, kept at this name for the user.

The command line itself is :mod:`ripna_events.app.cli`; this module only starts it.
"""

import sys

from .app.cli import main

__all__: list[str] = []  # the command line is ripna_events.app.cli.main

if __name__ == "__main__":
    sys.exit(main())
