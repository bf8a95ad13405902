"""The console script's entry point, kept free of heavy imports.

Importing the command line and then a command's implementation (numpy, polars, shapely, ...)
takes up to a few tenths of a second. A Ctrl-C in that moment must end like any other
interrupt, with one line and exit status 130, so the import happens inside :func:`run`, where
it can be caught (the implementation's, inside the handler, ends the same way:
:mod:`robosurvey.cli.failures`).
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
