"""Report sections on surveying: the paper's figures 1-3, 11 and 12, and the comparisons."""

from __future__ import annotations

from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.survey import SurveyComparison, compare_planners
from robosurvey.plot.coverage import comparison_figure, paths_figure
from robosurvey.report.build import Report
from robosurvey.report.html import table

__all__ = ["paper_areas"]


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
            "efficiency",
        ],
        rows,
        caption=f"{c.grid.rows} x {c.grid.cols} cells",
    )


def paper_areas(report: Report) -> None:
    """Figures 1-3 (paths) and 11-12 (probability trends) for the paper's 5 x 6 and 8 x 8."""
    opts = report.options
    trials = 4000 if opts.quick else 100_000
    page = report.page
    page.section("surveying", "Surveying: the paper's areas (figures 1-3, 11, 12)")
    page.text(
        "The paper compares its planner with lawn mower and flood fill on areas of 5 x 6 and "
        "8 x 8 cells. Its path figures and probability plots are lost; these are regenerated "
        "from the project's planners and its exact detection model (object half a cell by a "
        "quarter cell, random position and orientation, sensor range half a cell), each exact "
        "curve checked by Monte Carlo (dots)."
    )
    results = report.results.setdefault("surveying", {})
    for rows, cols, fig_paths, fig_curve in ((5, 6, "1-3", "11"), (8, 8, "1-3", "12")):
        grid = Grid(rows=rows, cols=cols, cell_size=0.3)
        target = Target.in_cells(0.5, 0.25, cell_size=grid.cell_size)
        comparison = compare_planners(
            grid, target, trials=trials, rng=opts.seed, progress=opts.progress
        )
        key = f"{rows}x{cols}"
        results[key] = comparison.to_dict()
        report.figure(
            f"fig{fig_paths.replace('-', '_')}_paths_{key}",
            paths_figure(comparison),
            f"Figures {fig_paths} (regenerated): the three paths on {rows} x {cols} cells. "
            "Numbers are the step at which each cell is first entered; red circles "
            "mark revisits.",
        )
        report.figure(
            f"fig{fig_curve}_probability_{key}",
            comparison_figure(comparison),
            f"Figure {fig_curve} (regenerated): left, the true cumulative probability "
            "of detection (lines exact, dots Monte Carlo, dashed Koopman's limit); "
            "right, the paper's P_n from its formula verbatim.",
        )
        page.raw(_comparison_table(comparison))
