"""``robosurvey mission``: the surveying robot end to end."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from robosurvey.choices import DRIVES, METHOD_NAMES, PLANNERS
from robosurvey.cli.common import (
    OneLineParser,
    angle_std,
    check_sensor_range,
    emit,
    error_ratio,
    length,
    non_negative_int,
    probability,
    progress_wanted,
    seed,
    slip,
    target_from_text,
)
from robosurvey.cli.field import add_area_arguments, field_from_args, field_summary, uses_field
from robosurvey.cli.outputs import FIGURE, JSON, add_input, add_output
from robosurvey.cli.planning import add_planning_arguments, improvement_options
from robosurvey.errors import UnknownNameError

if TYPE_CHECKING:
    from robosurvey.mission import MissionResult

__all__ = ["add_parsers"]


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``mission``."""
    p = subparsers.add_parser(
        "mission",
        help="plan, drive, count pulses, estimate, detect and report objects",
        description="A surveying mission on the ground-truth simulator: the planned path is "
        "driven by the true robot, steering by its odometry from cell to cell (--drive), its "
        "pulses integrated by the odometry, hidden objects (placed by --prior, never under "
        "an obstacle) found by the true sensor footprint and reported at the estimated pose, "
        "also in the area's own frame with the field options (--area, --obstacles, --prior). A "
        "progress bar shows on a terminal (--quiet).",
    )
    add_area_arguments(p)
    p.add_argument(
        "--planner",
        default="probabilistic",
        help=f"one of {', '.join(PLANNERS)} (default probabilistic)",
    )
    add_planning_arguments(p)
    add_input(
        p,
        "--robot",
        default="paper",
        help="paper or FILE.toml: what the robot believes (default paper)",
    )
    add_input(
        p,
        "--built",
        default=None,
        metavar="ROBOT",
        help="the robot as built, before --ed/--eb (default: --robot without its "
        "calibration multipliers); give the nominal spec with a calibrated --robot",
    )
    p.add_argument(
        "--turns",
        choices=("pivot", "spin"),
        default="pivot",
        help="pivot on one wheel (the paper) or spin on the spot (default pivot)",
    )
    p.add_argument(
        "--drive",
        choices=DRIVES,
        default="closed-loop",
        help="closed-loop: steer by the odometry from cell to cell (default); open-loop: "
        "relative moves, each turn's pulse quantization adding up",
    )
    p.add_argument(
        "--method",
        default="exact",
        help=f"odometry: one of {', '.join(METHOD_NAMES)} (default exact)",
    )
    p.add_argument("--ed", type=error_ratio, default=1.0, help="true D_R / D_L (default 1)")
    p.add_argument(
        "--eb", type=error_ratio, default=1.0, help="true / nominal wheelbase (default 1)"
    )
    p.add_argument(
        "--slip", type=slip, default=0.0, help="relative slip std per interval (default 0)"
    )
    p.add_argument(
        "--bump-rate", type=probability, default=0.0, help="bumps per interval (default 0)"
    )
    p.add_argument(
        "--bump-heading",
        type=angle_std,
        default=0.0,
        help="bump heading std [rad] (default 0)",
    )
    p.add_argument(
        "--wheel-noise",
        type=length,
        default=None,
        metavar="K",
        help="Chong-Kleeman wheel noise of the true robot, a length such as 2e-5m (metres; each "
        "wheel's travel variance per metre; default 0); the estimate's covariance and each "
        "report's 95 %% ellipse use the robot spec's wheel_noise, or this when the spec has none",
    )
    p.add_argument(
        "--objects",
        type=non_negative_int,
        default=10,
        help="hidden objects, placed at random by the prior (default 10)",
    )
    p.add_argument("--seed", type=seed, default=1, help="random seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_output(p, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    add_output(
        p,
        "--plot",
        kind=FIGURE,
        metavar="FILE.png",
        help="the mission figure: the area, obstacles and prior, tracks, objects",
    )
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey mission``."""
    from robosurvey.budgets import check_mission
    from robosurvey.mission import run_mission
    from robosurvey.odometry.simulator import RobotErrors
    from robosurvey.robot import resolve_robot

    if args.planner not in PLANNERS:
        raise UnknownNameError(
            f"unknown planner {args.planner!r}; choose from {', '.join(PLANNERS)}"
        )
    if args.method not in METHOD_NAMES:
        raise UnknownNameError(
            f"unknown odometry method {args.method!r}; choose from {', '.join(METHOD_NAMES)}"
        )
    improvement = improvement_options(args, [args.planner])
    json = args.outputs.wanted("json")
    field = field_from_args(args, lambda g: check_mission(g, objects=args.objects, json=json))
    grid = field.grid
    target = target_from_text(args.object, grid)
    check_sensor_range(grid, args.sensor_range)
    errors = RobotErrors(
        ed=args.ed,
        eb=args.eb,
        slip=args.slip,
        bump_rate=args.bump_rate,
        bump_heading=args.bump_heading,
        wheel_noise=args.wheel_noise or 0.0,
    )
    spec = resolve_robot(args.robot)
    assumed = spec.wheel_noise or args.wheel_noise or 0.0
    result = run_mission(
        grid,
        spec,
        wheel_noise=assumed,
        truth=resolve_robot(args.built) if args.built else None,
        planner=args.planner,
        target=target,
        sensor_range=args.sensor_range,
        start=args.start,
        **improvement,
        turns=args.turns,
        drive=args.drive,
        errors=errors,
        method=args.method,
        objects=args.objects,
        rng=args.seed,
        progress=progress_wanted(args.quiet),
    )
    # the JSON of a million objects takes longer than the mission: built only when asked for
    doc = (
        result.to_dict(field if uses_field(args) else None)
        if args.outputs.wanted("json")
        else None
    )
    reporting, drift = result.reporting_errors, result.drift
    found = len(reporting)
    error_line = (
        f"reporting error mean {reporting.mean() * 100:.2f} cm, max {reporting.max() * 100:.2f} cm"
        if found
        else "no reporting error (nothing found)"
    )
    explored = (
        f"explored: {result.explored_fraction * 100:.1f} % of the area (the plan driven "
        f"exactly: {result.planned_fraction * 100:.1f} %); cells it sweeps left less than "
        f"half explored: {len(result.missed_cells)}"
    )
    shape = f"{grid.rows} x {grid.cols}" + ("" if grid.is_open else f" ({grid.n_free} free)")
    lines = [
        f"mission: {args.planner} on {shape}, {args.drive.replace('-', ' ')}, "
        f"{result.simulation.times[-1]:.0f} s",
        f"objects found: {found} of {len(result.objects)}; {error_line}",
        _coverage_line(result),
        f"drift of the estimate from the truth: final {drift[-1] * 100:.2f} cm, "
        f"max {drift.max() * 100:.2f} cm",
        explored,
    ]
    if uses_field(args):
        lines.insert(0, field_summary(field, None if args.area is None else str(args.area)))
    summary = "\n".join(lines)

    def figure() -> Any:
        from robosurvey.plot.mission import mission_figure

        return mission_figure(result, field)

    return emit(args, doc, summary, figure)


def _coverage_line(result: MissionResult) -> str:
    coverage = result.ellipse_coverage
    if coverage is None:
        return (
            "95 % ellipses: none (no wheel noise: give --wheel-noise or wheel_noise in the spec)"
        )
    inside, found = coverage
    if not found:
        return "95 % ellipses: no object found"
    axes = result.ellipses
    assert axes is not None  # a coverage means covariances
    sizes = axes[:, 0]
    return (
        f"95 % ellipses (semi-major {sizes.min() * 100:.2f}-{sizes.max() * 100:.2f} cm) hold "
        f"the true point of {inside} of {found} found objects ({inside / found * 100:.0f} %)"
    )
