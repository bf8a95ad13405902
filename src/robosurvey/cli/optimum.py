"""``robosurvey optimum``: the exact least expected detection time of a small map."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from robosurvey.choices import MAX_FREE, PLANNERS
from robosurvey.cli.common import OneLineParser, start_cell, target_from_text
from robosurvey.cli.field import add_area_arguments, field_from_args
from robosurvey.cli.outputs import FIGURE, JSON, PATH, add_output
from robosurvey.errors import InputError

if TYPE_CHECKING:
    from robosurvey.coverage.grid import Grid, Target
    from robosurvey.coverage.optimum import Optimum
    from robosurvey.coverage.planners import Start

__all__ = ["add_parsers"]

DEFAULT_SHAPE = {"rows": 5, "cols": 6}


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``optimum``."""
    p = subparsers.add_parser(
        "optimum",
        help="the exact least expected detection time of a small map, and an optimal walk",
        description=f"Search every walk (or, with --once, every path entering each cell once) "
        f"over a map (default 5 x 6) of at most {MAX_FREE} free cells for the least exact "
        "expected detection time, print it beside each planner's, and write an optimal walk. "
        "Needs a sensor range of at least half a cell; refuses maps too big for the machine, "
        "with the estimate. With --bound, no search: each planner beside lower bounds on "
        "every walk, on maps of up to some 500,000 free cells (the bound's time grows with the "
        "square of the free cells: 0.2-0.7 s on 64 x 64).",
    )
    add_area_arguments(p)
    for action in p._actions:  # the optimum's default map is the paper's 5 x 6
        if action.dest in DEFAULT_SHAPE:
            action.help = f"cells along {'y' if action.dest == 'rows' else 'x'} (default "
            action.help += f"{DEFAULT_SHAPE[action.dest]}; not with --area)"
    p.add_argument(
        "--start",
        type=start_cell,
        default=None,
        metavar="ROW,COL|auto",
        help="start cell, or auto for the best start (default 0,0)",
    )
    p.add_argument(
        "--once",
        action="store_true",
        help="only paths that enter each cell once (no revisits)",
    )
    p.add_argument(
        "--bound",
        action="store_true",
        help="no exact search: print each planner's E[T] beside lower bounds on every walk "
        "and on every path entering each cell once, from any start (any map size the bound's "
        "time allows)",
    )
    add_output(p, "--json", kind=JSON, metavar="FILE|-", help="write the optimum as JSON")
    add_output(
        p,
        "--out",
        kind=PATH,
        metavar="path.csv|path.json|path.geojson",
        help="write an optimal walk",
    )
    add_output(p, "--plot", kind=FIGURE, metavar="FILE.png", help="draw the optimal walk")
    p.set_defaults(handler=run_optimum)


def run_optimum(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey optimum``."""
    from robosurvey.coverage.grid import sensor_range_of
    from robosurvey.coverage.optimum import optimum
    from robosurvey.io.paths import path_text
    from robosurvey.io.results import dumps

    if args.area is None:
        args.rows = DEFAULT_SHAPE["rows"] if args.rows is None else args.rows
        args.cols = DEFAULT_SHAPE["cols"] if args.cols is None else args.cols
    grid = field_from_args(args).grid
    target = target_from_text(args.object, grid)
    r = sensor_range_of(grid, args.sensor_range)
    if args.bound:
        return _run_bound(args, grid, target, r)
    best = optimum(grid, target, sensor_range=r, start=args.start, revisits=not args.once)
    planners = _planner_times(grid, target, r, best.start)
    doc = {**best.to_dict(), "planners_from_same_start": planners}
    outputs = args.outputs
    if outputs.wanted("json"):
        outputs.put("json", dumps(doc))
    if outputs.wanted("out"):
        outputs.put("out", path_text(outputs.format("out"), best.cells, grid, planner="optimum"))

    def figure() -> Any:
        from matplotlib.figure import Figure

        from robosurvey.plot.coverage import plot_path

        fig = Figure(figsize=(6, 6 * grid.rows / grid.cols + 0.5))
        plot_path(fig.subplots(), best.cells, grid, title=_title(best, grid))
        return fig

    outputs.put_figure("plot", figure)
    outputs.say(format_optimum(best, grid, planners))
    return 0


def _planner_times(grid: Grid, target: Target, r: float, start: Start | None) -> dict[str, float]:
    """Each planner's exact E[T] in steps from ``start`` (the block model)."""
    from robosurvey.coverage.blocks import block_model, expected_sum
    from robosurvey.coverage.planners import plan

    model = block_model(grid, target, r)
    return {
        name: expected_sum(
            model.probabilities(plan(name, grid, target, sensor_range=r, start=start))
        )
        for name in PLANNERS
    }


def _run_bound(args: argparse.Namespace, grid: Grid, target: Target, r: float) -> int:
    """``optimum --bound``: each planner's E[T] beside the lower bounds, no search."""
    from robosurvey.coverage.bounds import detection_time_bound, revisit_charged_bound
    from robosurvey.coverage.planners.registry import default_start
    from robosurvey.io.results import dumps

    outputs = args.outputs
    for dest in ("out", "plot"):
        if outputs.wanted(dest):
            raise InputError(f"--bound finds no walk, so it writes no --{dest}")
    any_walk = revisit_charged_bound(grid, target, r)
    once = detection_time_bound(grid, target, r).once
    start: Start | None = args.start
    planners = _planner_times(grid, target, r, start)
    doc = {
        "lower_bound_any_walk": any_walk,
        "lower_bound_paths_once": once,
        "start": "auto" if start == "auto" else list(start or default_start(grid)),
        "planners": planners,
    }
    if outputs.wanted("json"):
        outputs.put("json", dumps(doc))
    lines = [
        f"{grid.rows} x {grid.cols} cells, {grid.n_free} free; lower bounds on E[T] from any "
        f"start: every walk {any_walk:.4f} steps (revisits charged), every path entering each "
        f"cell once {once:.4f}",
        f"{'planner':<16}{'E[T] steps':>11}{'above the any-walk bound':>26}",
    ]
    for name, value in planners.items():
        gap = (value / any_walk - 1) * 100 if any_walk > 0 else 0.0
        lines.append(f"{name:<16}{value:>11.4f}{gap:>25.2f}%")
    outputs.say("\n".join(lines))
    return 0


def _title(best: Optimum, grid: Grid) -> str:
    kind = "walks" if best.revisits else "paths entering each cell once"
    return f"optimum over {kind}, {grid.rows} x {grid.cols}: E[T] = {best.expected_steps:.3f}"


def format_optimum(best: Optimum, grid: Grid, planners: dict[str, float]) -> str:
    """The optimum and each planner's expected detection time and gap, as text."""
    kind = "every walk (revisits allowed)" if best.revisits else "paths entering each cell once"
    lines = [
        f"{grid.rows} x {grid.cols} cells, {grid.n_free} free; optimum over {kind} from "
        f"({best.start[0]}, {best.start[1]}): E[T] = {best.expected_steps:.4f} steps "
        f"({len(best.cells) - 1} moves, {len(best.cells) - grid.n_free} revisits; "
        f"{best.states} states searched in {best.seconds:.1f} s)",
        f"{'planner':<16}{'E[T] steps':>11}{'above the optimum':>19}",
    ]
    for name, value in planners.items():
        gap = (value / best.expected_steps - 1) * 100 if best.expected_steps > 0 else 0.0
        lines.append(f"{name:<16}{value:>11.4f}{gap:>18.2f}%")
    return "\n".join(lines)
