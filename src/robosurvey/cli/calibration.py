"""``robosurvey umbmark`` and ``robosurvey calibrate``: measure and correct systematic errors."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosurvey.choices import VALIDATION_NAMES
from robosurvey.cli.common import (
    OneLineParser,
    emit,
    error_ratio,
    length,
    positive_int,
    progress_wanted,
    seed,
    slip,
)
from robosurvey.cli.outputs import FIGURE, JSON, ROBOT_SPEC, add_input, add_output
from robosurvey.errors import InputError

if TYPE_CHECKING:
    from robosurvey.robot import RobotSpec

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
    sim.add_argument(
        "--side", type=length, default=4.0, help="square side, e.g. 4m (metres; default 4m)"
    )
    sim.add_argument("--runs", type=positive_int, default=5, help="runs per direction (default 5)")
    sim.add_argument(
        "--ed",
        type=error_ratio,
        default=1.0,
        help="true D_R / D_L, 0.5 to 2; far from 1 the squares do not close and UMBmark "
        "refuses (default 1)",
    )
    sim.add_argument(
        "--eb",
        type=error_ratio,
        default=1.0,
        help="true / nominal wheelbase, 0.5 to 2, as --ed (default 1)",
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
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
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
        help="paper or FILE.toml (default with --runs: the data set's robot, or paper; "
        "needed with --errors)",
    )
    cal.add_argument(
        "--side",
        type=length,
        default=None,
        help="square side, e.g. 1.7m (metres; default: the data set's)",
    )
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
        type=_pieces,
        default="breaks",
        metavar="breaks|N",
        help="how to cut each run into pieces, each with its true start and end: 'breaks' "
        "(default) at the motion's own breaks found in the ticks (the middle of each stop, "
        "and each change between driving and turning on the spot: a square's legs and "
        "turns); N: N equal time chunks",
    )
    lsq.add_argument(
        "--offset",
        choices=("auto", "yes", "no"),
        default="auto",
        help="estimate the truth's reference point on the robot: 'auto' (default) keeps it "
        "only when it exceeds 3 standard errors",
    )
    _output_arguments(lsq, plot=False)
    lsq.set_defaults(handler=run_lsq)

    fit = csub.add_parser(
        "fit",
        help="wheel diameters and wheelbase fitted to whole trajectories of any runs "
        "(OptiOdom's idea, Sousa et al. 2022)",
        description="Integrate each run's odometry from its true start and fit the wheel "
        "diameters and wheelbase (and, with --model scrub, a wheel-scrub constant) to "
        "every true position: circles, free paths and squares together. With runs of 2 or "
        "more data sets, the calibration's own error is estimated from the scatter of the "
        "leave-one-set-out fits and written as the spec's calibration_covariance.",
    )
    _run_sources(fit)
    fit.add_argument(
        "--model",
        choices=("constant", "scrub", "auto"),
        default="auto",
        help="constant wheelbase, wheel scrub, or 'auto' (default): the fit (model, --cost "
        "and --clock together, each of validate's fit methods) with the lowest median "
        "leave-one-set-out APE (needs runs of 2 or more data sets; else constant, start, none)",
    )
    fit.add_argument(
        "--cost",
        choices=("start", "aligned"),
        help="with --model constant or scrub: positions from each run's true start (default) "
        "or aligned to the truth by a rigid motion (the APE's own cost)",
    )
    fit.add_argument(
        "--clock",
        choices=("none", "offset", "drift"),
        help="with --model constant or scrub: each run's truth clock offset (and rate, "
        "'drift') fitted as nuisance parameters beside the wheel constants (default none)",
    )
    _output_arguments(fit, plot=False)
    fit.set_defaults(handler=run_fit)

    val = csub.add_parser(
        "validate",
        help="leave-one-set-out: held-out APE, RPE and final error per path type and method",
        description="Hold out each data set in turn, calibrate with every method on the "
        "others, and measure the held-out runs: APE (Umeyama-aligned, as evo), RPE over "
        "--delta frames and the final-position error, per path type, beside the nominal spec; "
        "the APE again against each held-out run's truth moved onto the encoders' clock (by "
        "its own clock offset, its offset and rate, the training runs' mean offset and rate), "
        "and the clock rate's spread per data set.",
    )
    _run_sources(val)
    val.add_argument(
        "--methods",
        default="all",
        help="comma-separated, or 'all' (default): " + ", ".join(VALIDATION_NAMES),
    )
    val.add_argument(
        "--delta", type=positive_int, default=20, help="RPE pair distance in frames (default 20)"
    )
    val.add_argument(
        "--coverage",
        action="store_true",
        help="also test the 95 %% position ellipses on the held-out runs: the best method's "
        "spec, the wheel noise estimated from the training sets' repeated runs, with and "
        "without the calibration's own error (the scatter of the training sets' "
        "leave-one-set-out calibrations), then against the truth with its own error (marker, "
        "yaw and clock offsets, jitter, estimated from the training sets' truth)",
    )
    add_output(val, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    add_output(
        val,
        "--plot",
        kind=FIGURE,
        metavar="FILE.png",
        help="held-out APE and final error per path type and method",
    )
    val.set_defaults(handler=run_validate)


def _run_sources(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--sets",
        nargs="+",
        metavar="NAME",
        help="shipped OptiOdom data sets by name (robosurvey.data.OPTIODOM_SETS), or 'all'",
    )
    add_input(source, "--runs", type=Path, nargs="+", metavar="FILE", help="OptiOdom run files")
    parser.add_argument(
        "--format", choices=("optiodom",), default="optiodom", help="of --runs (default optiodom)"
    )
    add_input(parser, "--robot", default=None, help="FILE.toml (default: the data sets' robot)")


def _pieces(text: str) -> str | int:
    if text == "breaks":
        return text
    value: int = positive_int(text)
    return value


def _warn(args: argparse.Namespace, messages: Any) -> None:
    for message in messages:
        args.outputs.say(f"robosurvey: warning: {message}", to_stderr=True)


def _finish(
    args: argparse.Namespace, doc: dict[str, Any], corrected: RobotSpec, figure: Any, summary: str
) -> int:
    from robosurvey.robot import robot_to_toml

    if args.outputs.wanted("write_spec"):
        args.outputs.put("write_spec", robot_to_toml(corrected))
    return emit(args, doc, summary, figure)


def _summary(doc: dict[str, Any]) -> str:
    from robosurvey.odometry.umbmark import NOTHING_TO_CORRECT

    est = doc["estimate"]
    lines = [f"E_max,syst before: {doc['before']['emax_syst_m'] * 100:.3f} cm"]
    if doc.get("after") is not None:
        factor = doc["improvement"]
        if math.isnan(factor):
            said = f"nothing to correct: E_max,syst before is below {NOTHING_TO_CORRECT:g} m"
        elif math.isinf(factor):
            said = "corrected to 0"
        else:
            said = f"improvement {factor:.1f}x"
        lines.append(f"E_max,syst after:  {doc['after']['emax_syst_m'] * 100:.3f} cm ({said})")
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
    from robosurvey.budgets import check_umbmark
    from robosurvey.odometry.simulator import RobotErrors
    from robosurvey.odometry.umbmark import calibrate_simulated
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    errors = RobotErrors(ed=args.ed, eb=args.eb, slip=args.slip)
    check_umbmark(spec, side=args.side, runs=args.runs, iterations=args.iterations)
    try:
        result = calibrate_simulated(
            spec,
            errors=errors,
            side=args.side,
            runs=args.runs,
            turns=args.turns,
            iterations=args.iterations,
            rng=args.seed,
            progress=progress_wanted(args.quiet),
        )
    except InputError as err:
        raise InputError(
            f"--ed {args.ed:g} --eb {args.eb:g} --slip {args.slip:g} on a {args.side:g} m "
            f"square: {err}; UMBmark needs errors small enough for the square to close: "
            "give --ed and --eb closer to 1, or a shorter --side"
        ) from err
    doc = result.to_dict()
    doc["truth"] = {"ed": args.ed, "eb": args.eb, "slip": args.slip, "turns": args.turns}

    def figure() -> Any:
        from robosurvey.plot.umbmark import umbmark_figure

        return umbmark_figure([("before", result.before), ("after calibration", result.after)])

    return _finish(args, doc, result.corrected, figure, _summary(doc))


def _recorded(args: argparse.Namespace) -> tuple[RobotSpec, float | None, list[Any]]:
    from robosurvey.data import OPTIODOM_SETS, optiodom_runs
    from robosurvey.io.optiodom import read_optiodom
    from robosurvey.robot import resolve_robot

    if getattr(args, "sets", None):
        if "all" in args.sets and len(set(args.sets)) > 1:
            raise InputError(
                f"--sets {' '.join(args.sets)}: 'all' names every shipped set, so it stands "
                "alone; give all, or the sets' names"
            )
        names = list(OPTIODOM_SETS) if "all" in args.sets else list(dict.fromkeys(args.sets))
        paths = [path for name in names for path in optiodom_runs(name)]
    else:
        if args.format is None:
            raise InputError("--runs needs --format (optiodom)")
        paths = list(args.runs)
    robot = resolve_robot(args.robot) if args.robot else None
    return read_optiodom(paths, robot=robot)


def run_calibrate(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey umbmark calibrate``."""
    import numpy as np

    from robosurvey.odometry.umbmark import (
        calibrate_recorded,
        estimate_corrections,
        umbmark_result,
    )
    from robosurvey.robot import resolve_robot

    if args.errors is not None:
        from robosurvey.io.returns import read_return_errors

        if args.side is None:
            raise InputError("--side is needed with --errors (the CSV does not carry it)")
        cw, ccw = read_return_errors(args.errors)
        worst = float(np.max(np.hypot(*np.vstack([cw, ccw]).T), initial=0.0))
        if worst > args.side:
            raise InputError(
                f"--errors {args.errors}: a return error of {worst:g} m is larger than the "
                f"square's side {args.side:g} m; a run that misses by more than its side did "
                "not drive the square (check the units: metres)"
            )
        if args.robot is None:  # it was the paper's robot: a spec for a robot one never had
            raise InputError(
                "--robot is needed with --errors: the corrections and the corrected spec are "
                "of the robot that drove the squares (its wheelbase and wheels); give "
                "FILE.toml, or paper for the paper's robot"
            )
        spec = resolve_robot(args.robot)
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
    from robosurvey.io.optiodom import common_side

    spec, _, runs = _recorded(args)
    side = args.side if args.side is not None else common_side(runs)
    if side is None:
        raise InputError("--side is needed: the data set does not state the square side")
    result = calibrate_recorded(runs, spec, side=side, iterations=args.iterations)
    doc = result.to_dict()
    doc["side_m"] = side
    doc["runs"] = [r.name for r in runs]
    doc["data_sets"] = sorted({r.data_set for r in runs})
    _warn(args, result.before.warnings)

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
    from robosurvey.io.text import counted
    from robosurvey.odometry.calibration import calibrate_lsq
    from robosurvey.odometry.umbmark import umbmark_from_runs

    spec, side, runs = _recorded(args)
    pieces = [
        piece
        for run in runs
        for piece in (run.motion_pieces() if args.pieces == "breaks" else run.pieces(args.pieces))
    ]
    cal = calibrate_lsq(pieces, spec, offset={"auto": None, "yes": True, "no": False}[args.offset])
    doc: dict[str, Any] = {
        "estimate": cal.to_dict(spec),
        "pieces": len(pieces),
        "cut": args.pieces,
        "data_sets": sorted({r.data_set for r in runs}),
    }
    directions = {run.direction for run in runs if run.side is not None}
    if side is not None and directions == {"cw", "ccw"}:  # UMBmark squares of one side
        before = umbmark_from_runs([r for r in runs if r.side is not None], spec, side=side)
        after = umbmark_from_runs(
            [r for r in runs if r.side is not None], cal.corrected, side=side
        )
        doc["emax_syst_before_m"] = before.emax_syst
        doc["emax_syst_after_m"] = after.emax_syst
        _warn(args, before.warnings)
    est = doc["estimate"]
    summary = (
        f"least squares on {counted(len(pieces), 'piece')} of {counted(len(runs), 'run')}: "
        "wheel diameters "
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


def run_fit(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey calibrate fit``."""
    from robosurvey.io.text import counted
    from robosurvey.odometry.trajectory_fit import fit_trajectories
    from robosurvey.odometry.validation import (
        FIT_METHODS,
        calibration_scatter,
        fit_trainer,
        validate,
    )

    spec, _, runs = _recorded(args)
    if args.model == "auto" and (args.cost is not None or args.clock is not None):
        raise InputError(
            "--cost and --clock need --model constant or scrub; --model auto chooses them"
        )
    choice, chosen_by = (args.model, args.cost or "start", args.clock or "none"), "given"
    validation = None
    if args.model == "auto":
        if len({r.data_set for r in runs}) >= 2:
            validation = validate(runs, spec, methods=("nominal", *FIT_METHODS))
            best = validation.best(validation.path_types, among=tuple(FIT_METHODS))
            choice = FIT_METHODS[best]
            chosen_by = (
                "lowest median leave-one-set-out APE of the fits that make no path type worse"
                if not validation.made_worse(best)
                else "lowest median leave-one-set-out APE (every fit makes a path type worse)"
            )
        else:
            choice = ("constant", "start", "none")
            chosen_by = "one data set: no held-out choice, constant"
    model, cost, clock = choice
    fit = fit_trajectories(runs, spec, model=model, cost=cost, clock=clock)
    left_out = None
    name = next((m for m, c in FIT_METHODS.items() if c == choice), None)
    if validation is not None and name is not None:
        left_out = {held: by.get(name) for held, by in validation.specs.items()}
    method = name if name is not None else fit_trainer(model, cost, clock)
    scatter = calibration_scatter(
        runs, spec, method=method, pooled=fit.corrected, left_out=left_out
    )
    # the new calibration's own error: estimated, or unknown (never the given spec's)
    corrected = replace(fit.corrected, calibration_covariance=None)
    if scatter is not None:
        rows = scatter.covariance.tolist()
        corrected = replace(
            corrected, calibration_covariance=tuple((r[0], r[1], r[2]) for r in rows)
        )
    doc: dict[str, Any] = {
        "estimate": fit.to_dict(spec),
        "model_chosen_by": chosen_by,
        "fit_method": name,
        "data_sets": sorted({r.data_set for r in runs}),
        "calibration_scatter": None if scatter is None else scatter.to_dict(),
    }
    if validation is not None:
        doc["held_out_ape_median_m"] = {
            m: validation.pooled_median(m, validation.path_types) for m in validation.methods
        }
    est = doc["estimate"]
    summary = (
        f"trajectory fit ({model}, cost {cost}, clock {clock}; {chosen_by}) on "
        f"{counted(len(runs), 'run')} of "
        f"{counted(len(doc['data_sets']), 'data set')}: wheel diameters "
        f"{est['wheel_diameters_m'][0]:.6f} m (left), {est['wheel_diameters_m'][1]:.6f} m "
        "(right), wheelbase "
        f"{est['wheelbase_m']:.6f} m, scrub {est['scrub']:.5f}; position RMS "
        f"{est['rms_before_m'] * 100:.2f} cm before, {est['rms_m'] * 100:.2f} cm after"
    )
    if scatter is not None:
        sd = doc["calibration_scatter"]["relative_sd"]
        summary += (
            f"\ncalibration's own error (scatter of the {len(scatter.sets)} leave-one-set-out "
            f"fits): relative sd {sd[0] * 100:.2f} % (left wheel), {sd[1] * 100:.2f} % (right), "
            f"{sd[2] * 100:.2f} % (wheelbase), written as calibration_covariance"
        )
    else:
        summary += "\ncalibration's own error: not estimated (needs runs of 2 or more data sets)"
    return _finish(args, doc, corrected, None, summary)


def run_validate(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey calibrate validate``."""
    from robosurvey.odometry.validation import (
        RIG_RATE_RULE,
        clock_corrected_ape,
        clock_rate_spread,
        coverage_summary,
        held_out_coverage,
        rate_is_the_rigs,
        validate,
    )

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        raise InputError(
            f"--methods {args.methods!r} names no method; choose from "
            + ", ".join(VALIDATION_NAMES)
        )
    if methods == ["all"]:
        methods = list(VALIDATION_NAMES)
    for name in methods:
        if name not in VALIDATION_NAMES:
            raise InputError(
                f"unknown method {name!r} in --methods; choose from " + ", ".join(VALIDATION_NAMES)
            )
    if "nominal" not in methods:
        methods.insert(0, "nominal")
    spec, _, runs = _recorded(args)
    result = validate(runs, spec, methods=methods, delta=args.delta)
    doc = result.to_dict()
    width = max(len(p) for p in result.path_types) + 2
    name = max(len(m) for m in result.methods) + 2
    lines = [
        "median held-out APE / RPE / final-position error [cm], leave-one-set-out over "
        f"{len({r.data_set for r in runs})} data sets",
        f"{'method':<{name}}" + "".join(f"{p:>{max(width, 22)}}" for p in result.path_types),
    ]
    for method in result.methods:
        cells = [
            f"{result.median(method, p) * 100:.2f} / {result.median(method, p, 'rpe') * 100:.2f}"
            f" / {result.median(method, p, 'final') * 100:.2f}"
            for p in result.path_types
        ]
        lines.append(f"{method:<{name}}" + "".join(f"{c:>{max(width, 22)}}" for c in cells))
    for method in doc["made_worse"]:
        worse = result.worse_by(method)
        lines.append(
            f"{method}: "
            + (
                "worse than nominal on "
                + ", ".join(f"{p} (+{v * 100:.2g} %)" for p, v in worse.items())
                if worse
                else "no path type made worse"
            )
            + " (rule: median held-out APE above the nominal spec's)"
        )
    best = result.best(result.path_types)
    lines.append(f"best over every path type (lowest median held-out APE): {best}")
    clock = {m: clock_corrected_ape(result, runs, m) for m in result.methods}
    rates = clock_rate_spread(result, runs, best)
    doc["ape_on_encoder_clock"] = clock
    doc["clock_rates"] = {
        "method": best,
        "sets": rates,
        "rate_is_the_rigs": rate_is_the_rigs(rates),
        "rule": RIG_RATE_RULE,
    }
    lines += _clock_lines(clock, rates, best)
    lines.append(
        f"the clock rate is the rig's: {'yes' if doc['clock_rates']['rate_is_the_rigs'] else 'no'}"
        f" (rule: {RIG_RATE_RULE})"
    )

    if args.coverage:
        rows = held_out_coverage(runs, spec, method=best, validation=result)
        doc["ellipse_coverage"] = {"method": best, **coverage_summary(rows)}
        doc["ellipse_coverage"]["ape_on_encoder_clock"] = clock[best]
        lines += _coverage_lines(doc["ellipse_coverage"])

    def figure() -> Any:
        from robosurvey.plot.validation import validation_figure

        return validation_figure(result)

    return emit(args, doc, "\n".join(lines), figure)


def _clock_lines(
    clock: dict[str, dict[str, dict[str, float]]], rates: dict[str, dict[str, Any]], best: str
) -> list[str]:
    lines = [
        "median held-out APE [cm] against the truth as recorded -> moved onto the encoders' "
        "clock by each run's own offset -> its own offset and rate -> the training runs' mean "
        "offset and rate"
    ]
    for method, by_type in clock.items():
        lines.append(
            f"  {method}: "
            + ", ".join(
                f"{p} {c['recorded'] * 100:.2f} -> {c['encoder_clock'] * 100:.2f} -> "
                f"{c['encoder_clock_rate'] * 100:.2f} -> {c['training_clock'] * 100:.2f}"
                for p, c in by_type.items()
            )
        )
    lines.append(
        f"clock rate per data set [ms/s] ({best}; mean, sd between runs, their own standard "
        "error): "
        + "; ".join(
            f"{n} {r['mean'] * 1e3:.2f}, sd {r['sd'] * 1e3:.2f}, se {r['se'] * 1e3:.2f} "
            f"({len(r['rates'])} of {r['runs']})"
            for n, r in rates.items()
        )
    )
    return lines


def _coverage_lines(coverage: dict[str, Any]) -> list[str]:
    from robosurvey.io.text import counted
    from robosurvey.odometry.validation import COVERAGE_LABELS

    every = coverage["all"]
    lines = [
        f"95 % ellipses of the held-out end positions ({coverage['method']}; wheel noise from "
        "the training sets' repeated runs, the calibration's error from the scatter of their "
        "leave-one-set-out calibrations, the truth's error (marker offset, yaw offset, clock "
        f"offset, jitter) from their truth); rule: {coverage['rule']}"
    ]
    for model, label in COVERAGE_LABELS.items():
        c = every[model]
        lines.append(
            f"  {label}: {c['ends_inside']} of {every['runs']} inside "
            f"({c['end_fraction'] * 100:.0f} %), {c['sampled_fraction'] * 100:.0f} % of "
            f"positions sampled along the runs; {c['verdict']}; 95 % of the ends would need "
            f"{c['noise_factor']:.1f}x the covariance"
        )
    for path_type, c in coverage["by_path_type"].items():
        lines.append(
            f"  {path_type} ({counted(c['runs'], 'run')}), ends / sampled inside: "
            + "; ".join(
                f"{label} {c[model]['ends_inside']} / {c[model]['sampled_fraction'] * 100:.0f} % "
                f"({c[model]['verdict']})"
                for model, label in COVERAGE_LABELS.items()
            )
        )
    models = list(coverage["truth_error"].values())
    if models:

        def span(key: str, scale: float, index: int | None = None) -> str:
            values = [m[key] if index is None else m[key][index] for m in models]
            return f"{min(values) * scale:.2g}..{max(values) * scale:.2g}"

        lines.append(
            "  the truth's error, per held-out set: marker offset ("
            f"{span('marker_offset_m', 1e3, 0)}, {span('marker_offset_m', 1e3, 1)}) mm, sd "
            f"({span('marker_sd_m', 1e3, 0)}, {span('marker_sd_m', 1e3, 1)}) mm; yaw offset "
            f"{span('yaw_offset_rad', 1e3)} mrad, sd {span('yaw_sd_rad', 1e3)} mrad; clock offset "
            f"{span('clock_offset_s', 1e3)} ms, sd {span('clock_sd_s', 1e3)} ms; jitter "
            f"{span('position_sd_m', 1e3)} mm, {span('heading_sd_rad', 1e3)} mrad"
        )
    clock = coverage.get("ape_on_encoder_clock", {})
    if clock:
        lines.append(
            "  median held-out APE with each run's truth on the encoders' clock [cm], as "
            "recorded -> offset -> offset and rate: "
            + ", ".join(
                f"{p} {c['recorded'] * 100:.2f} -> {c['encoder_clock'] * 100:.2f} -> "
                f"{c['encoder_clock_rate'] * 100:.2f}"
                for p, c in clock.items()
            )
        )
    return lines
