"""Drawings of cell paths and of detection curves (the analogues of the paper's figures 1-3,
11 and 12)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.survey import PathEvaluation, SurveyComparison

__all__ = ["comparison_figure", "paths_figure", "plot_cdf", "plot_path", "plot_pn"]

COLORS = {"lawnmower": "#1f77b4", "floodfill": "#ff7f0e", "probabilistic": "#2ca02c"}


def _color(name: str, index: int) -> str:
    return COLORS.get(name, f"C{index + 3}")


def plot_path(
    ax: Axes,
    cells: NDArray[np.int64],
    grid: Grid,
    *,
    title: str | None = None,
    numbers: bool | None = None,
) -> None:
    """Draw the grid and a cell path on it: the track, its start, its revisits.

    ``numbers`` writes each cell's first visit step in it (default: for grids of at most 100
    cells).
    """
    s = grid.cell_size
    width, height = grid.cols * s, grid.rows * s
    for x in np.arange(grid.cols + 1) * s:
        ax.plot([x, x], [0, height], color="0.85", lw=0.8, zorder=0)
    for y in np.arange(grid.rows + 1) * s:
        ax.plot([0, width], [y, y], color="0.85", lw=0.8, zorder=0)
    for r, c in grid.blocked:
        ax.add_patch(Rectangle((c * s, r * s), s, s, color="0.3"))
    xy = world_from_cells(cells, grid)
    ax.plot(xy[:, 0], xy[:, 1], color="#2b5d8a", lw=1.6, zorder=2)
    step = max(1, len(xy) // 40)
    for k in range(0, len(xy) - 1, step):
        ax.annotate(
            "",
            xy=xy[k + 1],
            xytext=xy[k],
            zorder=3,
            arrowprops={"arrowstyle": "->", "color": "#2b5d8a", "lw": 1.2},
        )
    seen: set[tuple[int, int]] = set()
    revisits = []
    for k, cell in enumerate(map(tuple, cells.tolist())):
        if cell in seen:
            revisits.append(k)
        seen.add(cell)
    if revisits:
        ax.scatter(
            xy[revisits, 0],
            xy[revisits, 1],
            s=36,
            facecolors="none",
            edgecolors="#c0392b",
            lw=1.2,
            zorder=4,
            label=f"revisits ({len(revisits)})",
        )
        ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    ax.scatter(xy[0, 0], xy[0, 1], s=60, color="#27ae60", zorder=5, marker="o", label="start")
    ax.scatter(xy[-1, 0], xy[-1, 1], s=60, color="#c0392b", zorder=5, marker="s", label="end")
    if numbers is None:
        numbers = grid.rows * grid.cols <= 100
    if numbers:
        first: dict[tuple[int, int], int] = {}
        for k, cell in enumerate(map(tuple, cells.tolist())):
            first.setdefault(cell, k)
        for (r, c), k in first.items():
            ax.text((c + 0.18) * s, (r + 0.22) * s, str(k), fontsize=6, color="0.35", zorder=6)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=9)


def plot_cdf(
    ax: Axes,
    evaluations: Sequence[PathEvaluation],
    *,
    limit_steps: float | None = None,
    montecarlo: bool = True,
) -> None:
    """Cumulative probability of detection against step, one curve per path.

    Monte Carlo empirical CDFs, where present, are drawn as dots over the exact curves;
    ``limit_steps`` draws Koopman's exhaustive-search line (slope 1 / (2 E[T])).
    """
    for i, e in enumerate(evaluations):
        color = _color(e.name, i)
        k = np.arange(len(e.cells))
        ax.step(
            k,
            e.cdf,
            where="post",
            color=color,
            lw=1.6,
            label=f"{e.name} (E[T] = {e.expected_steps:.2f} steps)",
        )
        if montecarlo and e.montecarlo is not None:
            every = max(1, len(k) // 30)
            ax.plot(k[::every], e.montecarlo.cdf[::every], ".", color=color, ms=3.5, alpha=0.8)
    if limit_steps is not None:
        end = 2 * limit_steps
        ax.plot(
            [0, end],
            [0, 1],
            color="0.4",
            ls="--",
            lw=1,
            label=f"Koopman limit (E[T] = {limit_steps:.2f})",
        )
    ax.set_xlabel("step (cells moved)")
    ax.set_ylabel("P(detected by step)")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")


def plot_pn(ax: Axes, evaluations: Sequence[PathEvaluation]) -> None:
    """The paper's P_n (its formula, verbatim) against the cell index n, one curve per path."""
    for i, e in enumerate(evaluations):
        ax.plot(
            np.arange(len(e.pn)),
            e.pn,
            marker=".",
            ms=3,
            lw=1.2,
            color=_color(e.name, i),
            label=e.name,
        )
    ax.set_xlabel("n (cells entered)")
    ax.set_ylabel("paper's $P_n$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def comparison_figure(comparison: SurveyComparison, *, title: str | None = None) -> Figure:
    """Two panels: the exact (and Monte Carlo) CDF of every path, and the paper's P_n."""
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    plot_cdf(ax1, comparison.evaluations, limit_steps=comparison.limit_steps)
    plot_pn(ax2, comparison.evaluations)
    g, t = comparison.grid, comparison.target
    ax1.set_title("cumulative probability of detection", fontsize=9)
    ax2.set_title("the paper's $P_n$ (verbatim formula)", fontsize=9)
    fig.suptitle(
        title
        or (f"{g.rows} x {g.cols} cells of {g.cell_size:g} m, object {t.dx:g} m x {t.dy:g} m"),
        fontsize=10,
    )
    return fig


def paths_figure(comparison: SurveyComparison) -> Figure:
    """The paths of a comparison side by side."""
    n = len(comparison.evaluations)
    fig = Figure(figsize=(3.6 * n, 3.6 * comparison.grid.rows / comparison.grid.cols + 0.8))
    axes = np.atleast_1d(fig.subplots(1, n))
    for ax, e in zip(axes, comparison.evaluations, strict=True):
        plot_path(
            ax,
            e.cells,
            comparison.grid,
            title=f"{e.name}: {e.shape.steps} steps, {e.shape.turns} turns",
        )
    return fig
