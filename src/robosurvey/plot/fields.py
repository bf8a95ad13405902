"""Drawings of real fields in their metric frame: the area's outline, the obstacles, the prior
as a shaded map, the blocked cells and paths."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from robosurvey.coverage.field import Field
from robosurvey.coverage.survey import PathEvaluation, SurveyComparison
from robosurvey.plot.coverage import _color, draw_arrows, limit_label, plot_cdf

__all__ = ["field_comparison_figure", "field_figure", "plot_field"]

OBSTACLE_COLOR = "#5dade2"


def _patch(geometry: BaseGeometry, **style: object) -> PathPatch | None:
    """One patch for a (Multi)Polygon, holes cut out (even-odd rule)."""
    vertices, codes = [], []
    for polygon in shapely.get_parts(geometry):
        if polygon.geom_type != "Polygon" or polygon.is_empty:
            continue
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords)
            vertices.append(xy)
            codes.append([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
    if not vertices:
        return None
    return PathPatch(MplPath(np.concatenate(vertices), np.concatenate(codes)), **style)


def _axis_labels(field: Field) -> tuple[str, str]:
    if field.frame.is_georeferenced:
        return ("x east [m]", "y north [m]")
    return ("x [m]", "y [m]")


def plot_field(
    ax: Axes,
    field: Field,
    cells: NDArray[np.int64] | None = None,
    *,
    title: str | None = None,
    color: str = "#2b5d8a",
    prior: bool = True,
    colorbar: bool = True,
    legend: bool = True,
) -> None:
    """Draw a field in its metric frame and, when given, a cell path on it.

    The free cells are shaded by the probability that the object lies in each (the
    normalised prior; one tint when uniform), blocked cells are grey, the area's outline is
    black, the obstacles are blue, the path runs through the cell centres from a green start
    to a red end.
    """
    g = field.grid
    corners = field.cell_corners()
    free = g.free_mask()
    weights = np.ma.masked_array(g.cell_weights(), mask=~free)
    ax.pcolormesh(
        corners[..., 0],
        corners[..., 1],
        np.ma.masked_array(np.ones(g.shape), mask=free),
        cmap="Greys",
        vmin=0,
        vmax=5,
        edgecolors="0.8",
        linewidth=0.3,
    )
    if prior and not g.is_uniform:
        mesh = ax.pcolormesh(
            corners[..., 0],
            corners[..., 1],
            weights,
            cmap="YlOrBr",
            vmin=0,
            edgecolors="0.8",
            linewidth=0.3,
        )
        if colorbar:
            ax.figure.colorbar(mesh, ax=ax, shrink=0.8, label="P(object in cell)")
    else:
        ax.pcolormesh(
            corners[..., 0],
            corners[..., 1],
            np.ma.masked_array(np.ones(g.shape), mask=~free),
            cmap="Greens",
            vmin=0,
            vmax=6,
            edgecolors="0.8",
            linewidth=0.3,
        )
    obstacles = _patch(field.obstacles, fc=OBSTACLE_COLOR, ec="#1b4f72", lw=1.0, alpha=0.7)
    if obstacles is not None:
        obstacles.set_label("obstacles")
        ax.add_patch(obstacles)
    outline = _patch(field.area, fc="none", ec="black", lw=1.4)
    if outline is not None:
        outline.set_label("area")
        ax.add_patch(outline)
    if cells is not None and len(cells):
        xy = field.metric_from_cells(cells)
        halo = [patheffects.withStroke(linewidth=3.2, foreground="white")]
        ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.4, zorder=3, path_effects=halo)
        draw_arrows(ax, xy, color=color, count=25)
        ax.scatter(xy[0, 0], xy[0, 1], s=50, color="#27ae60", zorder=5, label="start")
        ax.scatter(xy[-1, 0], xy[-1, 1], s=50, color="#c0392b", marker="s", zorder=5, label="end")
    x0, y0 = corners.reshape(-1, 2).min(axis=0)
    x1, y1 = corners.reshape(-1, 2).max(axis=0)
    ax0, ay0, ax1, ay1 = field.area.bounds
    pad = 0.5 * g.cell_size
    ax.set_xlim(min(x0, ax0) - pad, max(x1, ax1) + pad)
    ax.set_ylim(min(y0, ay0) - pad, max(y1, ay1) + pad)
    ax.set_aspect("equal")
    xlabel, ylabel = _axis_labels(field)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend(
            loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=4, fontsize=7, frameon=False
        )
    if title:
        ax.set_title(title, fontsize=9)


def field_figure(
    field: Field, cells: NDArray[np.int64] | None = None, *, title: str | None = None
) -> Figure:
    """One field (and path), with a caption line giving its grid."""
    g = field.grid
    x0, y0, x1, y1 = field.area.bounds
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    fig = Figure(figsize=(7.5, min(9.0, max(3.5, 6.0 * aspect + 1.0))))
    ax = fig.subplots()
    caption = f"{g.rows} x {g.cols} cells of {g.cell_size:g} m, {g.n_free} free" + (
        "" if g.is_uniform else ", shaded by the prior"
    )
    plot_field(ax, field, cells, title=f"{title}: {caption}" if title else caption)
    return fig


def field_comparison_figure(
    comparison: SurveyComparison, field: Field, *, title: str | None = None
) -> Figure:
    """The detection curves of a comparison beside each path drawn on the field."""
    evaluations: Sequence[PathEvaluation] = comparison.evaluations
    n = len(evaluations)
    x0, y0, x1, y1 = field.area.bounds
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    fig = Figure(figsize=(4.2 * max(n, 2), 3.6 + 4.0 * min(aspect, 1.6)), layout="constrained")
    grid = fig.add_gridspec(2, max(n, 2), height_ratios=[3.2, 4.0 * min(aspect, 1.6)])
    ax_cdf = fig.add_subplot(grid[0, :])
    plot_cdf(
        ax_cdf,
        evaluations,
        limit_steps=comparison.limit_steps,
        limit_label=limit_label(comparison),
    )
    ax_cdf.set_title("cumulative probability of detection", fontsize=9)
    for i, e in enumerate(evaluations):
        ax = fig.add_subplot(grid[1, i])
        plot_field(
            ax,
            field,
            e.cells,
            color=_color(e.name, i),
            title=f"{e.name}: E[T] = {e.expected_steps:.2f} steps, {e.shape.turns} turns",
            colorbar=i == n - 1,
            legend=False,
        )
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    g, t = comparison.grid, comparison.target
    fig.suptitle(
        title
        or (
            f"{g.n_free} free cells of {g.cell_size:g} m, object {t.dx:g} m x {t.dy:g} m"
            + ("" if g.is_uniform else ", prior map")
        ),
        fontsize=10,
    )
    return fig
