"""``robosurvey report``: regenerate the paper's figures and tables and judge its claims."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from robosurvey.cli.common import OneLineParser, progress_wanted

__all__ = ["add_parsers"]


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``report``."""
    parser = subparsers.add_parser(
        "report",
        help="write the full report (HTML, results.json, PNG figures)",
        description="Regenerate every figure and table of the paper, add what it lacks, and "
        "judge its claims. Writes index.html, results.json and PNG files into --out.",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("report"), help="output folder (default report/)"
    )
    parser.add_argument("--quick", action="store_true", help="small Monte Carlo runs (for tests)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    parser.set_defaults(handler=run_report)


def run_report(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey report``."""
    from robosurvey.report import SECTIONS
    from robosurvey.report.build import ReportOptions, build_report

    started = time.perf_counter()
    options = ReportOptions(quick=args.quick, seed=args.seed, progress=progress_wanted(args.quiet))
    build_report(args.out, options, SECTIONS)
    if not args.quiet:
        seconds = time.perf_counter() - started
        print(f"report written to {args.out / 'index.html'} in {seconds:.0f} s", file=sys.stderr)
    return 0
