"""``robosurvey umbmark`` and ``robosurvey calibrate``: measure and correct systematic errors."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from robosurvey.cli.budgets import check_umbmark
from robosurvey.cli.common import (
    OneLineParser,
    emit,
    error_ratio,
    length,
    positive_int,
    seed,
    slip,
)
from robosurvey.cli.outputs import FIGURE, JSON, ROBOT_SPEC, add_input, add_output
from robosurvey.errors import InputError
from robosurvey.odometry.simulator import RobotErrors
from robosurvey.robot import PAPER_ROBOT, RobotSpec, resolve_robot, robot_to_toml

__all__ = ["add_parsers"]


def _output_arguments(parser: argparse.ArgumentParser, *, plot: bool = True) -> None:
    add_output(parser, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    if plot:
        add_output(
            parser,
            "--plot",
            kind=FIGURE,
            metavar="FILE.png",
            help="the UMBmark figure (return errors, centres of gravity)",
        )
    add_output(
        parser,
        "--write-spec",
        kind=ROBOT_SPEC,
        metavar="FILE.toml",
        help="write the corrected robot spec",
    )


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``umbmark`` and ``calibrate``."""
    umbmark = subparsers.add_parser(
        "umbmark",
        help="the bidirectional square-path test and its calibration",
        description="Borenstein and Feng's UMBmark: return errors of clockwise and "
        "counter-clockwise squares, E_max,syst, and the corrections of E_d and E_b.",
    )
    sub = umbmark.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    sim = sub.add_parser(
        "simulate",
        help="UMBmark on the ground-truth simulator, then again with the corrected odometry",
        description="Drive clockwise and counter-clockwise squares with a simulated robot "
        "whose wheels differ from the nominal ones (--ed, --eb, --slip), measure the return "
        "errors, correct the odometry (Borenstein and Feng 1996) and measure again.",
    )
    add_input(sim, "--robot", default="paper", help="paper or FILE.toml (default paper)")
    sim.add_argument("--side", type=length, default=4.0, help="square side (default 4m)")
    sim.add_argument("--runs", type=positive_int, default=5, help="runs per direction (default 5)")
    sim.add_argument("--ed", type=error_ratio, default=1.0, help="true D_R / D_L (default 1)")
    sim.add_argument(
        "--eb", type=error_ratio, default=1.0, help="true / nominal wheelbase (default 1)"
    )
    sim.add_argument(
        "--slip",
        type=slip,
        default=0.0,
        help="std of each wheel's relative slip per interval (0.002 is a lab floor; default 0)",
    )
    sim.add_argument(
        "--turns",
        choices=("spin", "pivot"),
        default="spin",
        help="on the spot (Borenstein, default) or on one wheel (the paper)",
    )
    sim.add_argument(
        "--iterations",
        type=positive_int,
        default=1,
        help="calibrate up to this many times, while E_max,syst improves (default 1)",
    )
    sim.add_argument("--seed", type=seed, default=1, help="slip noise seed (default 1)")
    _output_arguments(sim)
    sim.set_defaults(handler=run_simulate)

    cal = sub.add_parser(
        "calibrate",
        help="corrections from measured runs or return errors",
        description="UMBmark corrections E_d and E_b from hand-measured return errors "
        "(--errors) or from recorded runs with ground truth (--runs), and the corrected spec.",
    )
    source = cal.add_mutually_exclusive_group(required=True)
    add_input(
        source,
        "--errors",
        type=Path,
        metavar="FILE.csv",
        help="hand-measured returns: direction,x_error_m,y_error_m",
    )
    add_input(
        source,
        "--runs",
        type=Path,
        nargs="+",
        metavar="FILE",
        help="recorded runs with ground truth (with --format)",
    )
    cal.add_argument("--format", choices=("optiodom",), default=None, help="format of --runs")
    add_input(
        cal,
        "--robot",
        default=None,
        help="paper or FILE.toml (default: the data set's robot, or paper)",
    )
    cal.add_argument("--side", type=length, default=None, help="square side (if not in the data)")
    cal.add_argument(
        "--iterations",
        type=positive_int,
        default=1,
        help="calibrate up to this many times, while E_max,syst improves (default 1)",
    )
    _output_arguments(cal)
    cal.set_defaults(handler=run_calibrate)

    calibrate = subparsers.add_parser(
        "calibrate",
        help="odometry calibration beyond UMBmark",
        description="Calibrations of the wheel diameters and wheelbase from recorded runs.",
    )
    csub = calibrate.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    lsq = csub.add_parser(
        "lsq",
        help="least squares from runs with known start and end poses "
        "(Antonelli, Chiaverini & Fusco 2005)",
        description="Fit the wheel diameters and the wheelbase by linear least squares to "
        "pieces of recorded runs whose true start and end poses are known (Antonelli, "
        "Chiaverini and Fusco 2005).",
    )
    add_input(
        lsq,
        "--runs",
        type=Path,
        nargs="+",
        required=True,
        metavar="FILE",
        help="recorded runs with ground truth",
    )
    lsq.add_argument("--format", choices=("optiodom",), required=True, help="format of --runs")
    add_input(lsq, "--robot", default=None, help="FILE.toml (default: the data set's robot)")
    lsq.add_argument(
        "--pieces",
        type=positive_int,
        default=4,
        help="cut each run into this many pieces, each with its true start and "
        "end (default 4: a leg and a turn)",
    )
    _output_arguments(lsq, plot=False)
    lsq.set_defaults(handler=run_lsq)


def _finish(
    args: argparse.Namespace, doc: dict[str, Any], corrected: RobotSpec, figure: Any, summary: str
) -> int:
    if args.outputs.wanted("write_spec"):
        args.outputs.put("write_spec", robot_to_toml(corrected))
    return emit(args, doc, summary, figure)


def _summary(doc: dict[str, Any]) -> str:
    est = doc["estimate"]
    lines = [f"E_max,syst before: {doc['before']['emax_syst_m'] * 100:.3f} cm"]
    if doc.get("after") is not None:
        lines.append(
            f"E_max,syst after:  {doc['after']['emax_syst_m'] * 100:.3f} cm "
            f"(improvement {doc['improvement']:.1f}x)"
        )
    lines += [
        f"E_d = {est['ed']:.6f}, E_b = {est['eb']:.6f} (alpha {est['alpha_rad']:.3e} rad, "
        f"beta {est['beta_rad']:.3e} rad)",
        f"wheel diameters [m]: left {est['wheel_diameters_m'][0]:.6f}, "
        f"right {est['wheel_diameters_m'][1]:.6f}; wheelbase {est['wheelbase_m']:.6f} m",
        "ROS diff_drive_controller: " + ", ".join(f"{k} = {v:.6f}" for k, v in est["ros"].items()),
    ]
    return "\n".join(lines)


def run_simulate(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey umbmark simulate``."""
    from robosurvey.odometry.umbmark import calibrate_simulated

    spec = resolve_robot(args.robot)
    errors = RobotErrors(ed=args.ed, eb=args.eb, slip=args.slip)
    check_umbmark(spec, side=args.side, runs=args.runs, iterations=args.iterations)
    result = calibrate_simulated(
        spec,
        errors=errors,
        side=args.side,
        runs=args.runs,
        turns=args.turns,
        iterations=args.iterations,
        rng=args.seed,
    )
    doc = result.to_dict()
    doc["truth"] = {"ed": args.ed, "eb": args.eb, "slip": args.slip, "turns": args.turns}

    def figure() -> Any:
        from robosurvey.plot.umbmark import umbmark_figure

        return umbmark_figure([("before", result.before), ("after calibration", result.after)])

    return _finish(args, doc, result.corrected, figure, _summary(doc))


def _recorded(args: argparse.Namespace) -> tuple[RobotSpec, float | None, list[Any]]:
    from robosurvey.io.optiodom import read_optiodom

    if args.format is None:
        raise InputError("--runs needs --format (optiodom)")
    robot = resolve_robot(args.robot) if args.robot else None
    return read_optiodom(list(args.runs), robot=robot)


def run_calibrate(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey umbmark calibrate``."""
    from robosurvey.odometry.umbmark import (
        calibrate_recorded,
        estimate_corrections,
        umbmark_result,
    )

    if args.errors is not None:
        from robosurvey.io.returns import read_return_errors

        if args.side is None:
            raise InputError("--side is needed with --errors (the CSV does not carry it)")
        spec = resolve_robot(args.robot) if args.robot else PAPER_ROBOT
        cw, ccw = read_return_errors(args.errors)
        worst = float(np.max(np.hypot(*np.vstack([cw, ccw]).T), initial=0.0))
        if worst > args.side:
            raise InputError(
                f"--errors {args.errors}: a return error of {worst:g} m is larger than the "
                f"square's side {args.side:g} m; a run that misses by more than its side did "
                "not drive the square (check the units: metres)"
            )
        before = umbmark_result(cw, ccw)
        estimate = estimate_corrections(before, args.side, spec)
        doc = {
            "before": before.to_dict(),
            "after": None,
            "estimate": estimate.to_dict(spec),
            "improvement": None,
            "side_m": args.side,
        }

        def figure() -> Any:
            from robosurvey.plot.umbmark import umbmark_figure

            return umbmark_figure([("measured", before)])

        summary = (
            _summary(doc) + "\n(run UMBmark again with the corrected robot to measure the after)"
        )
        return _finish(args, doc, estimate.corrected, figure, summary)
    spec, side, runs = _recorded(args)
    side = args.side if args.side is not None else side
    if side is None:
        raise InputError("--side is needed: the data set does not state the square side")
    result = calibrate_recorded(runs, spec, side=side, iterations=args.iterations)
    doc = result.to_dict()
    doc["side_m"] = side
    doc["runs"] = [r.name for r in runs]

    def figure_recorded() -> Any:
        from robosurvey.plot.umbmark import umbmark_figure

        return umbmark_figure(
            [
                ("recorded, nominal odometry", result.before),
                ("same ticks, corrected odometry", result.after),
            ]
        )

    return _finish(args, doc, result.corrected, figure_recorded, _summary(doc))


def run_lsq(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey calibrate lsq``."""
    from robosurvey.odometry.calibration import calibrate_lsq
    from robosurvey.odometry.umbmark import umbmark_from_runs

    spec, side, runs = _recorded(args)
    pieces = [piece for run in runs for piece in run.pieces(args.pieces)]
    cal = calibrate_lsq(pieces, spec)
    doc: dict[str, Any] = {"estimate": cal.to_dict(spec), "pieces": len(pieces)}
    if side is not None:
        doc["emax_syst_before_m"] = umbmark_from_runs(runs, spec, side=side).emax_syst
        doc["emax_syst_after_m"] = umbmark_from_runs(runs, cal.corrected, side=side).emax_syst
    est = doc["estimate"]
    summary = (
        f"least squares on {len(pieces)} pieces of {len(runs)} runs: wheel diameters "
        f"{est['wheel_diameters_m'][0]:.6f} m (left), {est['wheel_diameters_m'][1]:.6f} m "
        f"(right), wheelbase {est['wheelbase_m']:.6f} m; E_d = {est['ed']:.6f}, "
        f"E_b = {est['eb']:.6f}"
    )
    if "emax_syst_after_m" in doc:
        summary += (
            f"\nUMBmark E_max,syst of the runs: {doc['emax_syst_before_m'] * 100:.3f} cm "
            f"nominal, {doc['emax_syst_after_m'] * 100:.3f} cm calibrated"
        )
    return _finish(args, doc, cal.corrected, None, summary)
