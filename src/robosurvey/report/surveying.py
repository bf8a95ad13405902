"""Report sections on surveying: the paper's figures 1-7, 11 and 12, and what it lacks."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robosurvey.coverage.exact import detected_region
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.objects import objects_meet_box
from robosurvey.coverage.planners import PLANNERS, plan
from robosurvey.coverage.strips import strip_widths
from robosurvey.coverage.survey import SurveyComparison, SweepResult, compare_planners
from robosurvey.plot.coverage import (
    comparison_figure,
    grid_figure,
    object_cases_figure,
    paths_figure,
    planner_sweep_figure,
    strips_figure,
    traversal_figure,
)
from robosurvey.report.build import Report
from robosurvey.report.campaigns import campaign_rows, report_campaign
from robosurvey.report.html import table

__all__ = ["SURVEY_TRIALS", "model_figures", "paper_areas", "planner_sweep"]

CELL = 0.3
DEFAULT_OBJECT = (0.5, 0.25)


EFFICIENCY_NOTE = (
    "; an efficiency above 1 is not better than the limit: the grid model explores the start "
    "cell at time 0, a head start of about one cell that the continuous limit lacks"
)
"""Said under every table that shows a search efficiency."""


def SURVEY_TRIALS(quick: bool) -> int:  # noqa: N802 - a constant that depends on the mode
    """Monte Carlo objects per path in the paper-area comparisons."""
    return 4000 if quick else 100_000


def _comparison_table(c: SurveyComparison) -> str:
    rows = []
    for e in c.evaluations:
        mc = e.montecarlo
        ci = f"[{mc.ci95_steps[0]:.2f}, {mc.ci95_steps[1]:.2f}]" if mc else ""
        rows.append(
            [
                e.name,
                e.shape.steps,
                e.shape.turns,
                e.shape.revisits,
                e.expected_steps,
                mc.expected_steps if mc else "",
                ci,
                e.expected_s,
                e.efficiency,
            ]
        )
    rows.append(["Koopman limit", "", "", "", c.limit_steps, "", "", c.limit_s, 1.0])
    return table(
        [
            "path",
            "steps",
            "turns",
            "revisits",
            "E[T] exact (steps)",
            "E[T] Monte Carlo",
            "95 % CI",
            "E[T] (s)",
            "efficiency (steps)",
        ],
        rows,
        caption=f"{c.grid.rows} x {c.grid.cols} cells of {c.grid.cell_size:g} m" + EFFICIENCY_NOTE,
    )


def _mc_agreement(c: SurveyComparison) -> list[dict[str, float | str]]:
    """How far each Monte Carlo curve is from the exact one, in standard errors."""
    out: list[dict[str, float | str]] = []
    for e in c.evaluations:
        mc = e.montecarlo
        if mc is None:
            continue
        sigma = np.sqrt(np.clip(e.cdf * (1 - e.cdf), 1e-12, None) / mc.trials)
        half = (mc.ci95_steps[1] - mc.ci95_steps[0]) / 2
        out.append(
            {
                "path": e.name,
                "max_cdf_z": float(np.max(np.abs(mc.cdf - e.cdf) / sigma)),
                "expected_z": float(abs(mc.expected_steps - e.expected_steps) / (half / 1.96)),
            }
        )
    return out


def paper_areas(report: Report) -> None:
    """Figures 1-3 (paths) and 11-12 (probability trends) for the paper's 5 x 6 and 8 x 8."""
    opts = report.options
    page = report.page
    page.section("surveying", "Surveying: the paper's areas (figures 1-3, 11, 12)")
    page.text(
        "The paper compares its planner with lawn mower and flood fill on areas of 5 x 6 and "
        "8 x 8 cells. Its path figures and probability plots are lost; these are regenerated "
        "from the project's planners and its exact detection model (object half a cell by a "
        "quarter cell, random position and orientation, sensor range half a cell, the paper's "
        "robot for times), each exact curve checked by Monte Carlo (dots)."
    )
    results = report.results.setdefault("surveying", {})
    checks = []
    for rows, cols, fig_curve in ((5, 6, "11"), (8, 8, "12")):
        grid = Grid(rows=rows, cols=cols, cell_size=CELL)
        target = Target.in_cells(*DEFAULT_OBJECT, cell_size=CELL)
        comparison = compare_planners(
            grid, target, trials=SURVEY_TRIALS(opts.quick), rng=opts.seed, progress=opts.progress
        )
        key = f"{rows}x{cols}"
        results[key] = comparison.to_dict()
        report.figure(
            f"fig1_3_paths_{key}",
            paths_figure(comparison),
            f"Figures 1-3 (regenerated): lawn mower, flood fill and the probabilistic "
            f"planner on {rows} x {cols} cells. Numbers are the step at which each cell "
            "is first entered; red circles mark revisits.",
        )
        report.figure(
            f"fig{fig_curve}_probability_{key}",
            comparison_figure(comparison),
            f"Figure {fig_curve} (regenerated): left, the true cumulative probability "
            "of detection (lines exact, dots Monte Carlo, dashed Koopman's limit); "
            "right, the paper's P_n from its formula verbatim. The formula's "
            "denominator reaches zero and changes sign once the sum of a_i dz exceeds "
            "the remaining (AB - n) S, so P_n leaves [0, 1]: it is not a probability.",
        )
        page.raw(_comparison_table(comparison))
        for row in _mc_agreement(comparison):
            checks.append({"area": key, **row})
    results["montecarlo_check"] = checks
    page.heading("Monte Carlo check of every curve")
    page.text(
        "Each exact curve against its Monte Carlo estimate (independent code: random objects "
        "tested against the footprints by the separating-axis theorem), in standard errors: "
        "the largest deviation over all steps of the CDF, and the deviation of the expected "
        "detection step."
    )
    page.raw(
        table(
            ["area", "path", "max |CDF difference| / sigma", "|E[T] difference| / sigma"],
            [[c["area"], c["path"], c["max_cdf_z"], c["expected_z"]] for c in checks],
        )
    )


def model_figures(report: Report) -> None:
    """Figures 4 (grid), 5 (object cases), 6 (strip widths), 7 (area while traversing)."""
    page = report.page
    page.section("model", "The detection model (figures 4-7)")
    grid = Grid(rows=5, cols=6, cell_size=CELL)
    report.figure(
        "fig4_grid",
        grid_figure(grid),
        "Figure 4 (regenerated): the area as A x B cells of side S; the robot starts "
        "at the centre of cell 1 and explores, with side sensors of range R = S/2, the "
        "cell it is in. Cells are indexed (row, col) in the code; rows run along y.",
    )
    # figure 5: objects against the strip of a robot driving along y = 0
    target = Target.in_cells(*DEFAULT_OBJECT, cell_size=CELL)
    r = CELL / 2
    cases = [
        ("(i) inside", 0.15, 0.0, 0.3),
        ("(ii) on the left\nboundary", 0.45, r, 0.0),
        ("(iii) on the right\nboundary", 0.75, -r, 0.0),
        ("(iv) beyond the left\nboundary", 1.05, r + 0.6 * target.dx, 0.0),
        ("(v) beyond the right\nboundary", 1.35, -r - 0.6 * target.dx, 0.0),
        ("(a) dz = dx", 1.65, r + 0.45 * target.dx, math.pi / 2),
        ("(b) dz = dy", 1.95, r + 0.45 * target.dy, 0.0),
        ("(c) dz = dx cos a", 2.25, r + 0.4 * target.dx, 1.0),
    ]
    centres = np.array([(x, y) for _, x, y, _ in cases])
    angles = np.array([a for *_, a in cases])
    seen = objects_meet_box(centres, angles, target, (1.25, 0.0), (1.25, r))
    report.figure(
        "fig5_objects",
        object_cases_figure(
            [
                (label, x, y, a, bool(hit))
                for (label, x, y, a), hit in zip(cases, seen, strict=True)
            ],
            dx=target.dx,
            dy=target.dy,
            sensor_range=r,
            length=2.5,
        ),
        "Figure 5 (regenerated): the robot sweeps the strip between the green lines (width 2R). "
        "Objects inside it or on its boundary are detected (cases i-iii); beyond it they are not "
        "(iv, v), unless they protrude into it by their projection dz across the boundary (a-c).",
    )
    # figure 6: the strip widths, exact
    widths = []
    rows = []
    for dx, dy in ((0.25, 0.25), (0.5, 0.25), (0.5, 0.5), (1.0, 1.0)):
        t = Target.in_cells(dx, dy, cell_size=CELL)
        w = strip_widths(t, cell_size=CELL)
        widths.append((f"{dx:g} x {dy:g}", w.both_unexplored, w.one_explored, w.both_explored))
        rows.append(
            [
                f"{dx:g} x {dy:g}",
                w.both_unexplored / CELL,
                w.one_explored / CELL,
                w.both_explored / CELL,
                (CELL + 2 * w.mean_protrusion) / CELL,
                max(0.0, CELL - 2 * w.mean_protrusion) / CELL,
            ]
        )
    report.results["strip_widths_cells"] = [
        dict(
            zip(
                [
                    "object",
                    "both_unexplored",
                    "one_explored",
                    "both_explored",
                    "formula_both_unexplored",
                    "formula_both_explored",
                ],
                row,
                strict=True,
            )
        )
        for row in rows
    ]
    report.figure(
        "fig6_strips",
        strips_figure(widths, sensor_range=r),
        "Figure 6 (regenerated, with numbers): the effective width of a strip, from the "
        "exact model, for four objects. The paper's 2R + 2dz, 2R and 2R - 2dz hold "
        "exactly with dz = (dx + dy) / pi, half the object's mean width (its mean "
        "projection over uniform orientations), not the full projection the paper "
        "names; a strip between explored strips is worth nothing once 2dz > 2R.",
    )
    page.raw(
        table(
            [
                "object (cells)",
                "0 explored / S",
                "1 explored / S",
                "2 explored / S",
                "(2R + 2dz) / S",
                "(2R - 2dz) / S",
            ],
            rows,
            caption="strip widths in cells: exact model against the argument",
        )
    )
    big = Grid(rows=8, cols=8, cell_size=CELL)
    cells = plan("probabilistic", big, target)
    step = big.n_free // 2
    region = detected_region(cells, big, target, step, 0.5)
    report.figure(
        "fig7_traversal",
        traversal_figure(
            big, cells, step, dx=target.dx, dy=target.dy, angle=0.5, region=region[0]
        ),
        "Figure 7 (regenerated): the area while the probabilistic planner traverses it, "
        "half way through. Shaded cells are explored; the red outline encloses the "
        "centres of objects (at one orientation) already detected: they reach into the "
        "unexplored strips from both sides, which is what the strip order exploits.",
    )


def planner_sweep(report: Report) -> None:
    """The planners compared across grid sizes and object sizes: the campaigns
    ``planner-sweep`` and ``planner-sweep-full`` (:mod:`robosurvey.report.campaigns`)."""
    opts = report.options
    page = report.page
    page.section("sweep", "The planners across areas and objects (beyond the paper)")
    campaign = report_campaign("planner-sweep")
    if opts.quick:
        campaign = campaign.replaced(axes={"rows": [5, 8, 12], "cols": [5, 8, 12]})
    axes = dict(campaign.axes)
    sides = list(axes["rows"])
    frame = campaign_rows(report, campaign).set_index(["object", "rows", "planner"])
    measured = ("expected_steps", "expected_s", "efficiency", "efficiency_time")
    margins: dict[str, list[float]] = {}
    rows = []
    records = []
    for text in axes["object"]:
        dx, dy = (float(v) for v in text.split("x"))
        label = f"{dx:g} x {dy:g}" if dx or dy else "point"
        margins[label] = []
        for n in sides:
            e: dict[str, dict[str, float]] = {
                name: {m: float(frame.loc[(text, n, name), m]) for m in measured}
                for name in PLANNERS
            }
            base = min(e["lawnmower"]["expected_steps"], e["floodfill"]["expected_steps"])
            margin = (base - e["probabilistic"]["expected_steps"]) / base
            margins[label].append(margin)
            limit = float(frame.loc[(text, n, "lawnmower"), "limit_steps"])
            record: dict[str, Any] = {"object_cells": [dx, dy], "side": n, "limit_steps": limit}
            records.append({**record, **e})
            if n in (8, sides[-1]):
                rows.append(
                    [label, f"{n} x {n}"]
                    + [e[name]["expected_steps"] for name in PLANNERS]
                    + [e[name]["expected_s"] for name in PLANNERS]
                    + [e["probabilistic"]["efficiency"], margin * 100]
                )
    report.results["sweep"] = records
    report.figure(
        "planner_sweep",
        planner_sweep_figure(sides, margins),
        "The probabilistic planner's advantage in expected detection step over the "
        "better of lawn mower and flood fill, on square areas, for five objects (sides "
        "in cells). Point objects: every path that enters each cell once has the same "
        "curve, and the planner returns the lawn mower path.",
    )
    page.raw(
        table(
            [
                "object",
                "area",
                "E[T] lawn mower (steps)",
                "flood fill",
                "probabilistic",
                "E[T] lawn mower (s)",
                "flood fill (s)",
                "probabilistic (s)",
                "probabilistic efficiency",
                "advantage (%)",
            ],
            rows,
            caption="expected detection time in steps and in seconds (the paper's robot, "
            "turns on one wheel), search efficiency against Koopman's limit" + EFFICIENCY_NOTE,
        )
    )
    if opts.quick:
        return
    # every rectangular grid of the range, for the smallest required object and the
    # default one (benchmarks/planner_sweep.py runs all five objects)
    wide = report_campaign("planner-sweep-full")
    swept = campaign_rows(report, wide)
    full = []
    for text in dict(wide.axes)["object"]:
        expected: dict[tuple[int, int], dict[str, float]] = {}
        for row in swept[swept["object"] == text].itertuples():
            expected.setdefault((int(row.rows), int(row.cols)), {})[str(row.planner)] = float(
                row.expected_steps
            )
        target = Target.from_text(text, cell_size=CELL)
        full.append(SweepResult.from_expected_steps(target, expected))
    report.results["full_sweep"] = [
        {**f.to_dict(), "object_cells": [f.target.dx / CELL, f.target.dy / CELL]} for f in full
    ]
    summary = []
    for f in full:
        margin, (at_rows, at_cols) = f.smallest
        summary.append(
            f"for {f.target.dx / CELL:g} x {f.target.dy / CELL:g}-cell objects the probabilistic "
            f"planner is better than both baselines on {len(f.margins) - f.not_better} of "
            f"{len(f.margins)} grids (smallest margin {margin * 100:.1f} % on {at_rows} x "
            f"{at_cols})"
        )
    page.text(
        "Every grid from 5 x 5 to 64 x 64 (rows &lt;= cols; a transposed grid is planned as the "
        "transpose): "
        + "; ".join(summary)
        + ". In seconds the ranking can differ: revisits and turns cost time."
    )
