"""The console script's entry point, kept free of heavy imports.

Importing the command line takes a noticeable fraction of a second (numpy, shapely, polars,
...). A Ctrl-C in that moment must end like any other interrupt, with one line and exit status
130, so the import happens inside :func:`run`, where it can be caught.
"""

from __future__ import annotations

import sys

__all__ = ["run"]


def run() -> None:
    """Console-script entry point: ``sys.exit(robosurvey.cli.main())``."""
    try:
        from robosurvey.cli import main
    except KeyboardInterrupt:
        print("robosurvey: interrupted", file=sys.stderr)
        sys.exit(130)
    sys.exit(main())
