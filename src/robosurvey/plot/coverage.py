"""Drawings of cell paths and of detection curves (the analogues of the paper's figures 1-3,
11 and 12)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.survey import PathEvaluation, SurveyComparison

__all__ = [
    "comparison_figure",
    "draw_arrows",
    "grid_figure",
    "limit_label",
    "object_cases_figure",
    "paths_figure",
    "planner_sweep_figure",
    "plot_cdf",
    "plot_path",
    "plot_pn",
    "strips_figure",
    "traversal_figure",
    "walks_figure",
]

COLORS = {"lawnmower": "#1f77b4", "floodfill": "#ff7f0e", "probabilistic": "#2ca02c"}


def _color(name: str, index: int) -> str:
    return COLORS.get(name, f"C{index + 3}")


def draw_arrows(ax: Axes, xy: NDArray[np.float64], *, color: str, count: int) -> None:
    """About ``count`` arrows along a polyline ``(K, 2)``, one per move they sit on."""
    step = max(1, len(xy) // count)
    for k in range(0, len(xy) - 1, step):
        ax.annotate(
            "",
            xy=xy[k + 1],
            xytext=xy[k],
            zorder=4,
            arrowprops={"arrowstyle": "->", "color": color, "lw": 1.2},
        )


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
    for r, c in np.argwhere(~grid.free_mask()).tolist():
        ax.add_patch(Rectangle((c * s, r * s), s, s, color="0.3"))
    xy = world_from_cells(cells, grid)
    ax.plot(xy[:, 0], xy[:, 1], color="#2b5d8a", lw=1.6, zorder=2)
    draw_arrows(ax, xy, color="#2b5d8a", count=40)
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
    limit_label: str = "Koopman limit",
    montecarlo: bool = True,
) -> None:
    """Cumulative probability of detection against step, one curve per path.

    Monte Carlo empirical CDFs, where present, are drawn as dots over the exact curves;
    ``limit_steps`` draws Koopman's exhaustive-search line (slope 1 / (2 E[T])), labelled
    ``limit_label`` (see :func:`limit_label`).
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
            # open circles in the middle of each flat step, so they do not hide in its corner
            every = max(1, len(k) // 30)
            ax.plot(
                k[::every] + 0.5,
                e.montecarlo.cdf[::every],
                "o",
                mfc="white",
                mec=color,
                mew=1.2,
                ms=4.5,
                zorder=3,
                label=f"{e.name}, Monte Carlo ({e.montecarlo.trials} objects)",
            )
    if limit_steps is not None:
        end = 2 * limit_steps
        ax.plot(
            [0, end],
            [0, 1],
            color="0.4",
            ls="--",
            lw=1,
            label=f"{limit_label} (E[T] = {limit_steps:.2f})",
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


def limit_label(comparison: SurveyComparison) -> str:
    """The legend of Koopman's line: under a prior it is the uniform object's, and no bound."""
    if comparison.grid.is_uniform:
        return "Koopman limit"
    return "Koopman limit for a uniform object, no bound under the prior"


def comparison_figure(comparison: SurveyComparison, *, title: str | None = None) -> Figure:
    """Two panels: the exact (and Monte Carlo) CDF of every path, and the paper's P_n."""
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    plot_cdf(
        ax1,
        comparison.evaluations,
        limit_steps=comparison.limit_steps,
        limit_label=limit_label(comparison),
    )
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


def grid_figure(grid: Grid, *, sensor_range: float | None = None) -> Figure:
    """The paper's figure 4: the area as A x B cells of side S, the robot in cell 1.

    Cells carry the paper's numbers (1 at the start, row by row) and their (row, col) index;
    the robot sits at the centre of cell 1 with its sensor range R on each side.
    """
    fig = Figure(figsize=(6.2, 5.2))
    ax = fig.subplots()
    s = grid.cell_size
    r = s / 2 if sensor_range is None else sensor_range
    for row in range(grid.rows):
        for col in range(grid.cols):
            ax.add_patch(Rectangle((col * s, row * s), s, s, fill=False, ec="0.6", lw=0.8))
            ax.text(
                (col + 0.5) * s,
                (row + 0.62) * s,
                str(row * grid.cols + col + 1),
                ha="center",
                fontsize=9,
            )
            ax.text(
                (col + 0.5) * s,
                (row + 0.3) * s,
                f"({row},{col})",
                ha="center",
                fontsize=6,
                color="0.45",
            )
    ax.add_patch(Rectangle((s / 2 - r, s / 2 - r), 2 * r, 2 * r, color="#2ca02c", alpha=0.18))
    ax.annotate(
        "",
        xy=(s * 0.95, s / 2),
        xytext=(s / 2, s / 2),
        arrowprops={"arrowstyle": "-|>", "color": "#2ca02c", "lw": 2},
    )
    ax.plot(s / 2, s / 2, "o", color="#2ca02c", ms=8)
    ax.annotate(
        "",
        xy=(s * grid.cols, -0.35 * s),
        xytext=(0, -0.35 * s),
        arrowprops={"arrowstyle": "->", "color": "0.3"},
    )
    ax.annotate(
        "",
        xy=(-0.35 * s, s * grid.rows),
        xytext=(-0.35 * s, 0),
        arrowprops={"arrowstyle": "->", "color": "0.3"},
    )
    ax.text(s * grid.cols / 2, -0.55 * s, f"x: B = {grid.cols} columns", ha="center", fontsize=8)
    ax.text(
        -0.55 * s,
        s * grid.rows / 2,
        f"y: A = {grid.rows} rows",
        va="center",
        rotation=90,
        fontsize=8,
    )
    ax.text(s * 1.05, s * 0.12, f"S = {s:g} m, R = {r:g} m", fontsize=8, color="#2ca02c")
    ax.set_xlim(-0.8 * s, (grid.cols + 0.2) * s)
    ax.set_ylim(-0.8 * s, (grid.rows + 0.2) * s)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(
        "area discretised into cells; the robot starts at the centre of cell 1", fontsize=9
    )
    return fig


def _rect(ax: Axes, x: float, y: float, dx: float, dy: float, angle: float, color: str) -> None:
    c, s_ = np.cos(angle), np.sin(angle)
    local = np.array([[-dx, -dy], [dx, -dy], [dx, dy], [-dx, dy]]) / 2
    ax.add_patch(
        Polygon(
            np.array([x, y]) + local @ np.array([[c, s_], [-s_, c]]),
            closed=True,
            color=color,
            alpha=0.85,
        )
    )


def object_cases_figure(
    cases: Sequence[tuple[str, float, float, float, bool]],
    *,
    dx: float,
    dy: float,
    sensor_range: float,
    length: float,
) -> Figure:
    """The paper's figure 5: objects against the strip a robot sweeps along y = 0.

    ``cases`` are ``(label, x, y, angle, detected)``; detection is computed by the caller
    (the exact footprint test). The strip is 2R wide; dz is the object's projection across
    the strip's boundary.
    """
    fig = Figure(figsize=(10, 3.6))
    ax = fig.subplots()
    ax.add_patch(
        Rectangle((0, -sensor_range), length, 2 * sensor_range, color="#2ca02c", alpha=0.12)
    )
    for y in (-sensor_range, sensor_range):
        ax.plot([0, length], [y, y], color="#2ca02c", lw=1)
    ax.annotate(
        "",
        xy=(length, 0),
        xytext=(0, 0),
        arrowprops={"arrowstyle": "-|>", "color": "#2ca02c", "lw": 1.5},
    )
    for label, x, y, angle, detected in cases:
        _rect(ax, x, y, dx, dy, angle, "#2ca02c" if detected else "0.55")
        ax.text(
            x,
            y
            + 0.62 * sensor_range * (1 if y >= 0 else -1)
            + (0.1 if y >= 0 else -0.15) * sensor_range,
            label,
            ha="center",
            fontsize=8,
        )
    ax.text(length * 0.995, sensor_range * 1.05, "R", fontsize=8, ha="right", color="#2ca02c")
    ax.set_aspect("equal")
    ax.set_ylim(-2.5 * sensor_range, 3.0 * sensor_range)
    ax.set_xlim(-0.05 * length, 1.05 * length)
    ax.axis("off")
    ax.set_title(
        "objects against the swept strip: green detected, grey not (exact test)", fontsize=9
    )
    return fig


def strips_figure(
    widths: Sequence[tuple[str, float, float, float]], *, sensor_range: float
) -> Figure:
    """The paper's figure 6: effective strip widths, exact, against the argument.

    ``widths`` are ``(object label, 0 explored, 1 explored, 2 explored)`` widths in metres.
    """
    fig = Figure(figsize=(8, 3.8))
    ax = fig.subplots()
    cases = ["both neighbours\nunexplored", "one neighbour\nexplored", "both neighbours\nexplored"]
    x = np.arange(3)
    n = len(widths)
    for i, (label, *values) in enumerate(widths):
        ax.bar(
            x + (i - (n - 1) / 2) * 0.8 / n,
            np.array(values) / (2 * sensor_range),
            0.8 / n,
            label=label,
        )
    ax.axhline(1.0, color="0.3", lw=0.8)
    ax.set_xticks(x, cases)
    ax.set_ylabel("effective width / 2R")
    ax.legend(fontsize=7)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(
        "what a strip is worth: 2R + 2dz, 2R, 2R - 2dz with dz = (dx + dy) / pi", fontsize=9
    )
    return fig


def traversal_figure(
    grid: Grid,
    cells: NDArray[np.int64],
    step: int,
    *,
    dx: float,
    dy: float,
    angle: float,
    region: NDArray[np.float64] | None = None,
) -> Figure:
    """The paper's figure 7: the area divided while traversing.

    Cells explored by ``step`` are shaded; ``region`` (rings ``(K, 2)`` from the caller, the
    set of object centres already detected for one orientation) is outlined.
    """
    fig = Figure(figsize=(5.4, 5.2))
    ax = fig.subplots()
    s = grid.cell_size
    seen = {tuple(c) for c in cells[: step + 1].tolist()}
    for r in range(grid.rows):
        for c in range(grid.cols):
            ax.add_patch(
                Rectangle(
                    (c * s, r * s),
                    s,
                    s,
                    ec="0.7",
                    lw=0.6,
                    fc="#aed6f1" if (r, c) in seen else "white",
                )
            )
    if region is not None:
        ax.fill(
            region[:, 0],
            region[:, 1],
            fc="none",
            ec="#c0392b",
            lw=1.2,
            label=f"centres of {dx:g} x {dy:g} m objects at {np.degrees(angle):.0f} deg "
            "already detected",
        )
    xy = world_from_cells(cells[: step + 1], grid)
    ax.plot(xy[:, 0], xy[:, 1], color="#2b5d8a", lw=1.4)
    ax.plot(*xy[-1], "o", color="#2b5d8a")
    ax.set_aspect("equal")
    ax.set_xlim(-0.3 * s, (grid.cols + 0.3) * s)
    ax.set_ylim(-0.3 * s, (grid.rows + 0.3) * s)
    ax.set_xlabel("x [m] (along the columns)", fontsize=8)
    ax.set_ylabel("y [m] (along the rows)", fontsize=8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), frameon=False)
    ax.set_title(f"explored after step {step} of {len(cells) - 1}", fontsize=9)
    return fig


def planner_sweep_figure(sides: Sequence[int], margins: Mapping[str, Sequence[float]]) -> Figure:
    """Advantage of the probabilistic planner over the best baseline against the grid side."""
    fig = Figure(figsize=(7.6, 4), layout="constrained")
    ax = fig.subplots()
    for label, values in margins.items():
        ax.plot(sides, np.array(values) * 100, "-o", ms=3, label=label)
    ax.axhline(0, color="0.4", lw=0.8)
    ax.set_xlabel("grid side n (n x n cells)")
    ax.set_ylabel("E[T] advantage over the best baseline [%]")
    ax.grid(alpha=0.3)
    # beside the axes, so no curve runs under it
    ax.legend(
        fontsize=7,
        title="object (cells)",
        title_fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    ax.set_title("the probabilistic planner's E[T] advantage, by grid side", fontsize=9)
    return fig


def walks_figure(grid: Grid, walks: Sequence[tuple[str, NDArray[np.int64]]]) -> Figure:
    """Walks on one grid side by side, each with its title (an optimal walk beside a
    planner's, say)."""
    n = len(walks)
    fig = Figure(figsize=(3.8 * n, 3.8 * grid.rows / grid.cols + 0.8))
    axes = np.atleast_1d(fig.subplots(1, n))
    for ax, (title, cells) in zip(axes, walks, strict=True):
        plot_path(ax, cells, grid, title=title)
    return fig
