"""The ``robosurvey`` command line: ``main(argv) -> exit status``, one module per subcommand.

Errors the user can fix (bad options, unreadable files, invalid values, outputs that cannot be
written, work too big for the machine) print one line to stderr and exit with status 2; no
traceback reaches the user. Two modules make that hold for every command:

- :mod:`robosurvey.cli.outputs`: each command declares its outputs and inputs in its parser;
  they are checked before the handler runs and written after it returns.
- :mod:`robosurvey.cli.failures`: the one place that turns exceptions into the message and
  the exit status (2 for bad input, 130 for Ctrl-C).

A new subcommand is a module with ``add_parsers(subparsers)`` (options through
:func:`~robosurvey.cli.outputs.add_output` / :func:`~robosurvey.cli.outputs.add_input`) and a
handler ``(args) -> int`` that reads ``args.outputs``; register it in :func:`build_parser`.
The module imports at its top only what its parser needs (the standard library,
:mod:`robosurvey.choices` for the names and limits its help lists, ``cli.common``,
``cli.outputs``); the handler imports the implementation. So every command's parser and
``--help`` load no numpy, polars, shapely, pyproj or matplotlib, and a command pays only for
what it runs (``tests/test_core_light.py``, ``benchmarks/startup.py``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from robosurvey import __version__
from robosurvey.cli import (
    calibration,
    campaign,
    field,
    mission,
    odometry,
    optimum,
    report,
    survey,
)
from robosurvey.cli.common import OneLineParser
from robosurvey.cli.failures import run_command

__all__ = ["build_parser", "main"]


def build_parser() -> OneLineParser:
    """The argument parser with every subcommand."""
    parser = OneLineParser(
        prog="robosurvey",
        description="Mobile-robot surveying: coverage planners judged by the cumulative "
        "probability of detection, and wheel-encoder odometry.",
        epilog="Start with 'robosurvey survey --rows 5 --cols 6'; 'robosurvey COMMAND --help' "
        "lists a command's options with their defaults. Sizes take units (30cm, 0.3m; a bare "
        "number is metres, a bare time seconds); a robot is 'paper' or a TOML file with units "
        "(README.md). Bad input: one line on stderr and exit status 2.",
    )
    parser.add_argument("--version", action="version", version=f"robosurvey {__version__}")
    subparsers = parser.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    survey.add_parsers(subparsers)
    field.add_parsers(subparsers)
    optimum.add_parsers(subparsers)
    odometry.add_parsers(subparsers)
    calibration.add_parsers(subparsers)
    mission.add_parsers(subparsers)
    report.add_parsers(subparsers)
    campaign.add_parsers(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse: --help, --version, usage errors
        return exit_.code if isinstance(exit_.code, int) else 0
    except KeyboardInterrupt:
        print("robosurvey: interrupted", file=sys.stderr)
        return 130
    return run_command(args)
