"""``robosurvey survey`` and ``robosurvey plan``: compare planners, or write one planner's path."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosurvey.choices import PLANNERS, TURN_KINDS
from robosurvey.cli.common import (
    OneLineParser,
    check_sensor_range,
    emit,
    non_negative_int,
    progress_wanted,
    seed,
    target_from_text,
)
from robosurvey.cli.field import add_area_arguments, field_from_args, field_summary, uses_field
from robosurvey.cli.outputs import FIGURE, JSON, PATH, add_input, add_output
from robosurvey.cli.planning import add_planning_arguments, improvement_options
from robosurvey.errors import UnknownNameError

if TYPE_CHECKING:
    from robosurvey.coverage.grid import Grid
    from robosurvey.coverage.survey import SurveyComparison

__all__ = ["add_parsers"]


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``survey`` and ``plan``."""
    survey = subparsers.add_parser(
        "survey",
        help="compare coverage planners by the cumulative probability of detection",
        description="Plan each planner's path (or read yours with --path), compute its exact "
        "cumulative probability of detection, expected detection time and search efficiency, "
        "and check them by Monte Carlo.",
    )
    add_area_arguments(survey)
    add_planning_arguments(survey)
    survey.add_argument(
        "--planners",
        default=None,
        help=f"comma-separated planners (default: {','.join(PLANNERS)})",
    )
    add_input(
        survey,
        "--path",
        type=Path,
        default=None,
        metavar="FILE.csv",
        help="also (or, without --planners, only) evaluate this row,col path",
    )
    add_input(
        survey,
        "--robot",
        default="paper",
        help="paper or FILE.toml, for the speed and turn time (default paper)",
    )
    survey.add_argument(
        "--turns",
        choices=TURN_KINDS,
        default="pivot",
        help="turn kind for the time model (default pivot, on one wheel)",
    )
    survey.add_argument(
        "--trials",
        type=non_negative_int,
        default=20000,
        help="Monte Carlo objects per path (default 20000, 0 for none)",
    )
    survey.add_argument("--seed", type=seed, default=1, help="Monte Carlo seed (default 1)")
    add_output(survey, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    add_output(
        survey, "--plot", kind=FIGURE, metavar="FILE.png", help="write the detection-curve figure"
    )
    survey.add_argument("--quiet", action="store_true", help="no progress bar")
    survey.set_defaults(handler=run_survey)

    plan_parser = subparsers.add_parser(
        "plan",
        help="write one planner's path as cells and metric coordinates",
        description="Plan a coverage path and write it as CSV (step,row,col,x_m,y_m, plus "
        "lon,lat for a geo-referenced --area), JSON or GeoJSON (in the area's own frame).",
    )
    add_area_arguments(plan_parser)
    add_planning_arguments(plan_parser)
    plan_parser.add_argument(
        "--planner",
        default="probabilistic",
        help=f"one of {', '.join(PLANNERS)} (default probabilistic)",
    )
    plan_parser.add_argument(
        "--format",
        choices=("cells", "turns"),
        default="cells",
        help="cells: every step of the path; turns: only the start, the cells where the "
        "heading changes, and the end (built without the cells where the planner can: the "
        "lawn mower on an open rectangle from a corner) (default cells)",
    )
    add_output(
        plan_parser,
        "--out",
        kind=PATH,
        default="-",
        metavar="path.csv|path.json|path.geojson",
        help="the path, as CSV when on standard output",
    )
    add_output(plan_parser, "--plot", kind=FIGURE, metavar="FILE.png", help="draw the path")
    plan_parser.set_defaults(handler=run_plan)


def _planner_names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        if name not in PLANNERS:
            raise UnknownNameError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    if not names:
        raise UnknownNameError(f"--planners is empty; choose from {', '.join(PLANNERS)}")
    return names


def run_survey(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey survey``."""
    from robosurvey.budgets import check_survey
    from robosurvey.coverage.survey import compare_planners
    from robosurvey.io.paths import read_path_csv
    from robosurvey.robot import resolve_robot

    if args.planners is not None:
        names = _planner_names(args.planners)
    else:
        names = [] if args.path is not None else list(PLANNERS)
    improvement = improvement_options(args, names)

    def estimate(grid: Grid) -> None:
        target = target_from_text(args.object, grid)
        check_sensor_range(grid, args.sensor_range)  # its message before the estimate's
        check_survey(
            grid,
            target,
            sensor_range=args.sensor_range,
            trials=args.trials,
            paths=len(names) + (args.path is not None),
        )

    field = field_from_args(args, estimate)
    grid = field.grid
    target = target_from_text(args.object, grid)
    check_sensor_range(grid, args.sensor_range)
    robot = resolve_robot(args.robot)
    paths = [(args.path.stem, read_path_csv(args.path, grid))] if args.path is not None else []
    comparison = compare_planners(
        grid,
        target,
        planners=names,
        paths=paths,
        sensor_range=args.sensor_range,
        robot=robot,
        turn=args.turns,
        trials=args.trials,
        rng=args.seed,
        progress=progress_wanted(args.quiet),
        start=args.start,
        **improvement,
    )

    def figure() -> Any:
        if uses_field(args):
            from robosurvey.plot.fields import field_comparison_figure

            return field_comparison_figure(comparison, field)
        from robosurvey.plot.coverage import comparison_figure

        return comparison_figure(comparison)

    doc, summary = comparison.to_dict(), format_comparison(comparison)
    if uses_field(args):
        doc["field"] = field.to_dict()
        summary = field_summary(field, None if args.area is None else str(args.area)) + "\n"
        summary += format_comparison(comparison)
    return emit(args, doc, summary, figure)


def format_comparison(comparison: SurveyComparison) -> str:
    """A plain-text table of a comparison."""
    from robosurvey.coverage.survey import COMPLETE

    g, t, robot = comparison.grid, comparison.target, comparison.robot
    lines = [
        f"{g.rows} x {g.cols} cells of {g.cell_size:g} m; object {t.dx:g} m x {t.dy:g} m; "
        f"sensor range {comparison.sensor_range:g} m; robot {robot.name} "
        f"({robot.straight_speed:.3g} m/s)",
        f"{'path':<16}{'steps':>6}{'turns':>6}{'revisits':>9}{'P(detect)':>10}{'E[T] steps':>11}"
        f"{'E[T] s':>9}{'efficiency':>11}  Monte Carlo E[T] steps (95% CI)",
    ]
    partial = [e.name for e in comparison.evaluations if e.detection_probability < COMPLETE]
    for e in comparison.evaluations:
        mc = ""
        if e.montecarlo is not None:
            lo, hi = e.montecarlo.ci95_steps
            mc = (
                f"{e.montecarlo.expected_steps:.2f} [{lo:.2f}, {hi:.2f}] (n={e.montecarlo.trials})"
            )
        efficiency = f"{e.efficiency:>11.3f}" if math.isfinite(e.efficiency) else f"{'-':>11}"
        lines.append(
            f"{e.name:<16}{e.shape.steps:>6}{e.shape.turns:>6}{e.shape.revisits:>9}"
            f"{e.detection_probability:>10.3f}{e.expected_steps:>11.2f}{e.expected_s:>9.1f}"
            f"{efficiency}  {mc}"
        )
    lines.append(
        f"{'Koopman limit':<16}{'':>21}{1.0:>10.3f}{comparison.limit_steps:>11.2f}"
        f"{comparison.limit_s:>9.1f}{1.0:>11.3f}"
    )
    if not comparison.grid.is_uniform:
        lines.append(
            "efficiency: none under a prior (Koopman's limit assumes a uniformly placed "
            "object; the row above is that object's, for reference)"
        )
    if partial:
        lines.append(
            f"{', '.join(partial)}: explores only part of the area (coverage "
            + ", ".join(f"{e.coverage:.1%}" for e in comparison.evaluations if e.name in partial)
            + "): its E[T] is the mean over the objects it detects, and it has no efficiency"
        )
    return "\n".join(lines)


def run_plan(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey plan``."""
    from robosurvey.budgets import check_plan
    from robosurvey.coverage.planners import plan, plan_turns, planner_record
    from robosurvey.coverage.planners.walks import cells_from_turns
    from robosurvey.io.paths import path_text, turns_text

    improvement = improvement_options(args, [args.planner])
    outputs = args.outputs

    def estimate(grid: Grid) -> None:
        closed_form = args.planner == "lawnmower" and grid.is_open and not outputs.wanted("plot")
        if args.format != "turns" or not closed_form:
            check_plan(grid)  # the cells will be built

    field = field_from_args(args, estimate)
    grid = field.grid
    target = target_from_text(args.object, grid)
    options: dict[str, Any] = {
        "sensor_range": check_sensor_range(grid, args.sensor_range),
        "start": args.start,
        **improvement,
    }
    fmt = outputs.format("out")
    record = planner_record(args.planner, start=args.start, **improvement)
    if args.format == "turns":
        points = plan_turns(args.planner, grid, target, **options)
        outputs.put("out", turns_text(fmt, points, grid, field=field, **record))
        if outputs.wanted("plot"):
            cells = cells_from_turns(points)
    else:
        cells = plan(args.planner, grid, target, **options)
        outputs.put("out", path_text(fmt, cells, grid, field=field, **record))

    def figure() -> Any:
        if uses_field(args):
            from robosurvey.plot.fields import field_figure

            return field_figure(field, cells, title=args.planner)
        from matplotlib.figure import Figure

        from robosurvey.plot.coverage import plot_path

        fig = Figure(figsize=(6, 6 * grid.rows / grid.cols + 0.5))
        plot_path(fig.subplots(), cells, grid, title=f"{args.planner}, {grid.rows} x {grid.cols}")
        return fig

    outputs.put_figure("plot", figure)
    return 0
