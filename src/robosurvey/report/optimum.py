"""Report section: every planner against the exact optimum on the small grids."""

from __future__ import annotations

from typing import Any

from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.bounds import detection_time_bound, revisit_charged_bound
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.optimum import Optimum, estimate_optimum, optimum
from robosurvey.coverage.planners import PLANNERS, improvement, plan
from robosurvey.coverage.planners.improve import DEFAULT_BEAM, THOROUGH_BEAM
from robosurvey.plot.coverage import walks_figure
from robosurvey.report.build import Report
from robosurvey.report.html import table

__all__ = ["GAP_TARGET", "any_walk_gaps", "optimum_section", "places_every_piece"]

GAP_TARGET = 0.01
"""The probabilistic planner's target: within 1 % of the optimum (issue 10)."""

OBJECTS = ((0.25, 0.25), (0.5, 0.25), (0.5, 0.5), (0.9, 0.4), (1.0, 1.0))
LARGE = ((32, 32, 0.5, 0.5), (32, 32, 0.9, 0.4), (64, 64, 0.5, 0.5), (64, 64, 0.9, 0.4))
"""Grids too big for the exact optimum, held against the lower bounds instead."""
_LARGE_SECONDS = {32: 3.0, 64: 15.0}  # the planner's time on each (for the pool's balance)


def places_every_piece(grid: Grid, target: Target) -> bool:
    """Whether the lower bounds place every piece of the object's probability: no piece is
    seen from cells farther apart than a 2 x 2 square (the bound's own classification,
    :attr:`~robosurvey.coverage.bounds.DetectionBound.spanning` is 0). Where some pieces
    span a cell the bounds count them as found at the first step and are loose for them.

    This is what the object does, not its size along x: a 0.9 x 1.2-cell object, or a
    0.71 x 0.71 one turned by 45 degrees (1.004 cells across), spans a cell; a 0.9 x 0.4 one
    (0.985 across at most) never does.
    """
    return detection_time_bound(grid, target).spanning == 0.0


def any_walk_gaps(records: list[dict[str, Any]]) -> list[float]:
    """How far below the optimum the any-walk bound is, ``1 - bound / optimum``, on the small
    grids' records whose objects the bound places whole (:func:`places_every_piece`)."""
    return [
        1 - rec["lower_bound_any_walk"] / rec["optimum"]
        for rec in records
        if rec["bound_places_every_piece"]
    ]


def optimum_section(report: Report) -> None:
    """The planners and the exact optimum on every grid 4x4 .. 5x6 (quick: 4x4 and 4x5)."""
    quick = report.options.quick
    page = report.page
    page.section("optimum", "The planners against the exact optimum (small grids)")
    page.text(
        "With a sensor range of half a cell what a walk has explored is a set of cells, and "
        "the expected detection time is the sum, over the walk's moves, of the probability "
        "that the object is still undetected before the move. The exact optimum is the "
        "cheapest walk through (explored set, robot cell) states, found by a layered search "
        "cut by a planner's walk above and a submodular bound below (robosurvey optimum; "
        "docs/surveying.md). Cells of side 1, the robot starting in the corner (0, 0); "
        "E[T] in steps, exact. 'Paths once' is the optimum over paths that enter each cell "
        "once; 'any start' the optimum when the robot may start anywhere. The planners run "
        f"with a beam of {THOROUGH_BEAM} states (plan --beam {THOROUGH_BEAM}, tenths of a "
        "second a map); the last column is the probabilistic planner at its default (beams "
        f"up to {DEFAULT_BEAM} states, a fifth of a second a map)."
    )
    grids = ((4, 4), (4, 5)) if quick else ((4, 4), (4, 5), (4, 6), (5, 5), (5, 6))
    cases = [(r, c, dx, dy) for r, c in grids for dx, dy in OBJECTS]
    large = [case for case in LARGE if not quick or case[0] <= 32]
    solved, planned = _solve_on_pool(report, cases, large)
    rows: list[list[object]] = []
    records: list[dict[str, Any]] = []
    for r, c, dx, dy in cases:
        planners, default, best, once, anywhere = solved[(r, c, dx, dy)]
        case_grid, case_target = _open_case(r, c, dx, dy)
        bound = revisit_charged_bound(case_grid, case_target)
        gap = planners["probabilistic"] / best.expected_steps - 1
        default_gap = default / best.expected_steps - 1
        records.append(
            {
                "grid": [r, c],
                "object_cells": [dx, dy],
                "planners": planners,
                "optimum": best.expected_steps,
                "optimum_paths_once": once,
                "optimum_any_start": None if anywhere is None else anywhere.expected_steps,
                "lower_bound_any_walk": bound,
                "bound_places_every_piece": places_every_piece(case_grid, case_target),
                "any_start_cell": None if anywhere is None else list(anywhere.start),
                "probabilistic_gap": gap,
                "probabilistic_default": default,
                "probabilistic_default_gap": default_gap,
                "search_states": best.states,
                "search_seconds": best.seconds,
            }
        )
        rows.append(
            [
                f"{r} x {c}",
                f"{dx:g} x {dy:g}",
                *(planners[name] for name in PLANNERS),
                best.expected_steps,
                "" if once is None else once,
                "" if anywhere is None else anywhere.expected_steps,
                bound,
                f"{gap * 100:+.2f} %",
                f"{default_gap * 100:+.2f} %",
            ]
        )
    worst = max(records, key=lambda rec: rec["probabilistic_gap"])
    met = worst["probabilistic_gap"] <= GAP_TARGET
    worst_default = max(rec["probabilistic_default_gap"] for rec in records)
    report.results["optimum"] = {
        "grids": records,
        "rule": f"probabilistic within {GAP_TARGET:.0%} of the optimum on every grid",
        "worst_gap": worst["probabilistic_gap"],
        "worst_at": {"grid": worst["grid"], "object_cells": worst["object_cells"]},
        "met": met,
        "beam": THOROUGH_BEAM,
        "worst_default_gap": worst_default,
        "default_met": worst_default <= GAP_TARGET,
    }
    page.raw(
        table(
            [
                "grid",
                "object (cells)",
                *(f"{name} E[T]" for name in PLANNERS),
                "optimum E[T]",
                "optimum, paths once",
                "optimum, any start",
                "lower bound, any walk",
                "probabilistic above the optimum",
                "default beam above the optimum",
            ],
            rows,
            caption="expected detection step of each planner and of the exact optima",
        )
    )
    _large_grids(report, planned, records)
    page.text(
        f"Rule: the probabilistic planner meets its target when it is within "
        f"{GAP_TARGET:.0%} of the optimum on every grid. Its largest gap is "
        f"{worst['probabilistic_gap'] * 100:.3f} % ({worst['grid'][0]} x {worst['grid'][1]}, "
        f"object {worst['object_cells'][0]:g} x {worst['object_cells'][1]:g} cells): target "
        f"{'met' if met else 'missed'}. At the default beam the largest gap is "
        f"{worst_default * 100:.3f} %: the target is "
        f"{'met' if worst_default <= GAP_TARGET else 'missed'} there."
    )
    r, c, dx, dy = (4, 5, 0.5, 0.5) if quick else (5, 6, 1.0, 1.0)
    grid, target = _open_case(r, c, dx, dy)
    best = solved[(r, c, dx, dy)][2]
    lawn = plan("lawnmower", grid, target)
    mine = plan("probabilistic", grid, target, beam=THOROUGH_BEAM)
    model = block_model(grid, target)
    report.figure(
        "optimum_walks",
        walks_figure(
            grid,
            [
                (f"exact optimum: E[T] = {best.expected_steps:.3f}", best.cells),
                (
                    f"probabilistic: E[T] = {expected_sum(model.probabilities(mine)):.3f}",
                    mine,
                ),
                (f"lawn mower: E[T] = {expected_sum(model.probabilities(lawn)):.3f}", lawn),
            ],
        ),
        f"An optimal walk on {r} x {c} cells for {dx:g} x {dy:g}-cell objects beside the "
        "probabilistic planner's and the lawn mower's. Numbers are the step at which each "
        "cell is first entered; red circles mark revisits. The optimum sweeps every second "
        "strip of the inner rectangle first, leaves the border ring for later (no object lies "
        "outside the area, so border cells are worth less), and fills the strips between last.",
    )


Case = tuple[int, int, float, float]
Solved = tuple[dict[str, float], float, Optimum, float | None, Optimum | None]


def _large_grids(report: Report, planned: dict[Case, float], small: list[dict[str, Any]]) -> None:
    """The probabilistic planner against the lower bounds where the optimum is out of reach;
    ``small``: the small grids' records, whose optima show how loose the any-walk bound is."""
    below = any_walk_gaps(small)
    rows: list[list[object]] = []
    records: list[dict[str, Any]] = []
    for (r, c, dx, dy), value in planned.items():
        grid, target = _open_case(r, c, dx, dy)
        any_walk_bound = revisit_charged_bound(grid, target)
        paths_once_bound = detection_time_bound(grid, target).once
        records.append(
            {
                "grid": [r, c],
                "object_cells": [dx, dy],
                "probabilistic": value,
                "lower_bound_any_walk": any_walk_bound,
                "lower_bound_paths_once": paths_once_bound,
            }
        )
        rows.append(
            [
                f"{r} x {c}",
                f"{dx:g} x {dy:g}",
                value,
                any_walk_bound,
                paths_once_bound,
                f"{(value / any_walk_bound - 1) * 100:+.2f} %",
                f"{(value / paths_once_bound - 1) * 100:+.2f} %",
            ]
        )
    report.results["optimum"]["large_grids"] = records
    report.page.text(
        "Beyond some 30 cells the exact optimum is out of reach; the lower bounds of "
        "robosurvey.coverage.bounds hold the planner instead. 'Lower bound, any walk' is below "
        "the expected detection time of every walk from any start: it charges the move "
        "through explored cells that follows each cell entered with no unexplored neighbour, "
        "and takes the least over every sequence of such cells. 'Paths once' is below every "
        "path that enters each cell once. On the small grids above the any-walk bound is "
        f"{min(below) * 100:.1f}-{max(below) * 100:.1f} % below the optimum for the objects "
        "that never span a cell (every piece of their probability seen from within a 2 x 2 "
        "square of cells; it knows what each cell can carry, not where the cells lie), so "
        "a planner's distance from it is an upper end of its distance from the optimum."
    )
    report.page.raw(
        table(
            [
                "grid",
                "object (cells)",
                "probabilistic E[T]",
                "lower bound, any walk",
                "lower bound, paths once",
                "probabilistic above the any-walk bound",
                "above the paths-once bound",
            ],
            rows,
            caption="expected detection step of the probabilistic planner (corner start, "
            "default beam) and the lower bounds (any start)",
        )
    )


def _open_case(rows: int, cols: int, dx: float, dy: float) -> tuple[Grid, Target]:
    """A case's open grid of cells of side 1 and its object, ``dx`` x ``dy`` cells."""
    return Grid(rows=rows, cols=cols, cell_size=1.0), Target(dx=dx, dy=dy)


def plan_case(rows: int, cols: int, dx: float, dy: float) -> float:
    """E[T] of the probabilistic planner at its default on an open grid, corner start."""
    grid, target = _open_case(rows, cols, dx, dy)
    return expected_sum(
        block_model(grid, target).probabilities(plan("probabilistic", grid, target))
    )


def solve_case(rows: int, cols: int, dx: float, dy: float) -> Solved:
    """One grid and object (cells of side 1, corner start): each planner's E[T] with the
    thorough beam, the probabilistic planner's at its default, the optimum, and on maps of at
    most 20 cells the optimum over paths entering each cell once and over every start."""
    grid, target = _open_case(rows, cols, dx, dy)
    model = block_model(grid, target)
    planners: dict[str, float] = {
        name: expected_sum(
            model.probabilities(plan(name, grid, target, **improvement(name, beam=THOROUGH_BEAM)))
        )
        for name in PLANNERS
    }
    default = expected_sum(model.probabilities(plan("probabilistic", grid, target)))
    best = optimum(grid, target)
    small = grid.n_free <= 20
    once = optimum(grid, target, revisits=False).expected_steps if small else None
    anywhere = optimum(grid, target, start="auto") if small else None
    return planners, default, best, once, anywhere


def _solve_on_pool(
    report: Report, cases: list[Case], large: list[Case]
) -> tuple[dict[Case, Solved], dict[Case, float]]:
    """:func:`solve_case` for every case and :func:`plan_case` for every large one on the
    report's worker processes, each to the slot with the least estimated work so far (the
    optimum's own time estimate, the planner's measured time), the largest first; the
    results do not depend on where a case ran."""
    pool = report.pool()
    cost = {
        (case, "solve"): estimate_optimum(Grid(rows=case[0], cols=case[1], cell_size=1.0))[2]
        for case in cases
    }
    cost.update({(case, "plan"): _LARGE_SECONDS[case[0]] for case in large})
    load = [0.0] * pool.workers
    futures = {}
    for job in sorted(cost, key=lambda k: -cost[k]):
        slot = load.index(min(load))
        load[slot] += cost[job]
        futures[job] = pool.submit(slot, solve_case if job[1] == "solve" else plan_case, *job[0])
    solved = {case: futures[(case, "solve")].result() for case in cases}
    planned = {case: futures[(case, "plan")].result() for case in large}
    return solved, planned
