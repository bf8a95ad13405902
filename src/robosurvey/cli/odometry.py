"""``robosurvey odometry``: the square path, the interval error bound, logs to trajectories."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from robosurvey.cli.common import OneLineParser, length, write_json
from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.robot import TURN_KINDS, resolve_robot

__all__ = ["add_parsers"]


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``odometry`` and its subcommands."""
    odometry = subparsers.add_parser(
        "odometry",
        help="wheel-encoder odometry",
        description="Pulse counts to poses, the paper's square path and its error bound.",
    )
    sub = odometry.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )

    square = sub.add_parser(
        "square",
        help="the unidirectional square path (Tables 1 and 2)",
        description="Simulate the paper's square path and integrate its "
        "pulses with each method, beside the true poses.",
    )
    square.add_argument("--robot", default="paper", help="paper or FILE.toml")
    square.add_argument("--side", type=length, default=1.0, help="side length (default 1m)")
    square.add_argument("--direction", choices=("cw", "ccw"), default="cw")
    square.add_argument("--turns", choices=TURN_KINDS, default="pivot")
    square.add_argument(
        "--methods",
        default=",".join(METHODS),
        help=f"comma-separated (default {','.join(METHODS)})",
    )
    square.add_argument("--json", default=None, metavar="FILE|-")
    square.add_argument("--plot", type=Path, default=None, metavar="FILE.png")
    square.set_defaults(handler=run_square_cmd)

    bound = sub.add_parser("bound", help="the worst-case error inside one interval (eq. 12-17)")
    bound.add_argument("--robot", default="paper", help="paper or FILE.toml")
    bound.add_argument("--json", default=None, metavar="FILE|-")
    bound.set_defaults(handler=run_bound)

    run = sub.add_parser(
        "run",
        help="integrate a log of per-interval pulse counts",
        description="Read LOG.csv (columns left,right and optionally t) and "
        "write poses t,x,y,theta, the start pose first.",
    )
    run.add_argument("log", type=Path, metavar="LOG.csv")
    run.add_argument("--robot", required=True, help="paper or FILE.toml")
    run.add_argument("--method", default="paper", help=f"one of {', '.join(METHODS)}")
    run.add_argument("--out", type=Path, required=True, metavar="TRAJ.csv")
    run.set_defaults(handler=run_log)


def _methods(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        if name not in METHODS:
            raise UnknownNameError(
                f"unknown odometry method {name!r}; choose from {', '.join(METHODS)}"
            )
    if not names:
        raise UnknownNameError(f"--methods is empty; choose from {', '.join(METHODS)}")
    return names


def run_square_cmd(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry square``."""
    from robosurvey.odometry.square import run_square

    spec = resolve_robot(args.robot)
    result = run_square(
        spec,
        side=args.side,
        direction=args.direction,
        turns=args.turns,
        methods=_methods(args.methods),
    )
    if args.json is not None:
        write_json(result.to_dict(), args.json)
    if args.plot is not None:
        from robosurvey.plot import save_figure
        from robosurvey.plot.odometry import square_figure

        save_figure(square_figure(result), args.plot)
    if args.json != "-":
        print(
            f"square of {args.side:g} m, {args.direction}, {args.turns} turns, robot {spec.name}"
        )
        print(f"{'method':<16}{'final error [m]':>16}")
        for name, err in result.final_errors.items():
            print(f"{name:<16}{err:>16.4f}")
    return 0


def run_bound(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry bound``."""
    from robosurvey.odometry.bounds import bound_table, interval_error_bound

    spec = resolve_robot(args.robot)
    paper = interval_error_bound(spec, kinematics="paper")
    correct = interval_error_bound(spec, kinematics="correct")
    table = bound_table(spec)
    doc = {
        "robot": spec.name,
        "paper_constants": {
            "emax_m": paper.emax,
            "emax_mid_m": paper.emax_mid,
            "turn_time_s": paper.turn_time,
        },
        "corrected": {
            "emax_m": correct.emax,
            "emax_mid_m": correct.emax_mid,
            "turn_time_s": correct.turn_time,
        },
        "table": [
            {
                "rpm": row.rpm,
                "T": row.interval,
                "emax_m": row.correct.emax,
                "emax_mid_m": row.correct.emax_mid,
                "emax_paper_m": row.paper.emax,
                "emax_mid_paper_m": row.paper.emax_mid,
            }
            for row in table
        ],
    }
    if args.json is not None:
        write_json(doc, args.json)
    if args.json != "-":
        print(f"robot {spec.name}: error inside one interval of {spec.interval:g} s")
        print(
            f"  paper's constants (eq. 4): E_max {paper.emax * 100:.3f} cm, "
            f"midpoint (eq. 17) {paper.emax_mid * 100:.3f} cm"
        )
        print(
            f"  correct kinematics:        E_max {correct.emax * 100:.3f} cm, "
            f"midpoint (eq. 17) {correct.emax_mid * 100:.3f} cm"
        )
    return 0


def run_log(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry run``."""
    from robosurvey.io.logs import read_counts_csv
    from robosurvey.io.trajectories import write_trajectory_csv

    spec = resolve_robot(args.robot)
    if args.method not in METHODS:
        raise UnknownNameError(
            f"unknown odometry method {args.method!r}; choose from {', '.join(METHODS)}"
        )
    log = read_counts_csv(args.log)
    poses = integrate(log.left, log.right, spec, method=args.method)
    if log.t is None:
        times = np.arange(len(poses), dtype=np.float64) * spec.interval
    else:
        if np.any(np.diff(log.t) < 0):
            raise InputError(f"{args.log}: times go backwards")
        first = log.t[0] - (log.t[1] - log.t[0] if len(log.t) > 1 else spec.interval)
        times = np.concatenate([[first], log.t]).astype(np.float64)
    write_trajectory_csv(args.out, times, poses)
    return 0
