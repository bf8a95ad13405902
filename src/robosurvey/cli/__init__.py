"""The ``robosurvey`` command line: ``main(argv) -> exit status``, one module per subcommand.

Errors the user can fix (bad options, unreadable files, invalid values) print one line to
stderr and exit with status 2; no traceback reaches the user.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from robosurvey import __version__
from robosurvey.cli import calibration, field, mission, odometry, report, survey
from robosurvey.cli.common import OneLineParser
from robosurvey.errors import RobosurveyError

__all__ = ["build_parser", "main", "run"]


def build_parser() -> OneLineParser:
    """The argument parser with every subcommand."""
    parser = OneLineParser(
        prog="robosurvey",
        description="Mobile-robot surveying: coverage planners judged by the cumulative "
        "probability of detection, and wheel-encoder odometry.",
    )
    parser.add_argument("--version", action="version", version=f"robosurvey {__version__}")
    subparsers = parser.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    survey.add_parsers(subparsers)
    field.add_parsers(subparsers)
    odometry.add_parsers(subparsers)
    calibration.add_parsers(subparsers)
    mission.add_parsers(subparsers)
    report.add_parsers(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        status: int = args.handler(args)
    except SystemExit as exit_:  # argparse: --help, --version, usage errors
        return exit_.code if isinstance(exit_.code, int) else 0
    except RobosurveyError as err:
        print(f"robosurvey: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("robosurvey: interrupted", file=sys.stderr)
        return 130
    return status


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
