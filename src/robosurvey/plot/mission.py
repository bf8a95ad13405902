"""The mission figure: true and estimated tracks, objects and where the robot reported them."""

from __future__ import annotations

from itertools import pairwise
from typing import Final

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import NDArray

from robosurvey.coverage.field import Field, field_of_grid
from robosurvey.mission import MissionResult
from robosurvey.plot.fields import plot_field
from robosurvey.plot.odometry import draw_ellipses

__all__ = ["mission_figure"]


def _corners(x: float, y: float, a: float, dx: float, dy: float) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    local = np.array([[-dx, -dy], [dx, -dy], [dx, dy], [-dx, dy]]) / 2
    corners: NDArray[np.float64] = np.array([x, y]) + local @ np.array([[c, s], [-s, c]])
    return corners


_BINS: Final = 300
"""Time bins of the drift curve on long runs (more samples than twice this)."""


def _envelope(
    times: NDArray[np.float64], drift: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The drift's largest value in each of :data:`_BINS` equal runs of samples, at the
    sample where it occurs, or every sample on short runs. Within each move the estimate
    falls up to a pulse behind the truth and meets it again at the stop, so a long run's
    drift swings between 0 and a pulse hundreds of times, too fast to draw."""
    if len(drift) <= 2 * _BINS:
        return times, drift
    edges = np.linspace(0, len(drift), _BINS + 1).astype(np.int64).tolist()
    where = [a + int(np.argmax(drift[a:b])) for a, b in pairwise(edges)]
    return times[where], drift[where]


def mission_figure(result: MissionResult, area: Field | None = None) -> Figure:
    """Left: the area (its outline, obstacles and prior, as :func:`plot_field` draws a
    field), the true track, the estimated track, objects and reports, in the area's metric
    frame. Right: the plan's and the true run's cumulative probability of detection over
    time, and the drift.

    ``area`` is the field the mission's grid was rasterised from (default: the grid as a
    field of its own, in the grid frame)."""
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.1, 1]})
    g = result.grid
    area = field_of_grid(g) if area is None else area
    to_area = area.placement.metric_from_grid
    s = g.cell_size
    plot_field(ax, area, legend=False, colorbar=not g.is_uniform)
    unit = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for r, c in result.missed_cells.tolist():
        corners = to_area((unit + np.array([c, r])) * s)
        ax.add_patch(Polygon(corners, closed=True, color="#f5b7b1", zorder=1))
    truth, est = to_area(result.simulation.poses[:, :2]), to_area(result.estimate[:, :2])
    ax.plot(truth[:, 0], truth[:, 1], color="black", lw=1.6, label="true track", zorder=2)
    ax.plot(est[:, 0], est[:, 1], "--", color="#1f77b4", lw=1.2, label="odometry estimate")
    t = result.target
    for o in result.objects:
        ax.add_patch(
            Polygon(
                to_area(_corners(*o.object, t.dx, t.dy)),
                closed=True,
                color="#2ca02c" if o.detected else "0.6",
                alpha=0.8,
                zorder=3,
            )
        )
        if o.true_point and o.reported_point:
            pair = to_area([o.true_point, o.reported_point])
            ax.plot(pair[:, 0], pair[:, 1], color="#d62728", lw=1, zorder=4)
            ax.plot(*pair[1], "x", color="#d62728", ms=6, zorder=5)
    ax.plot([], [], "s", color="#2ca02c", label="object (found)")
    if not all(o.detected for o in result.objects):
        ax.plot([], [], "s", color="0.6", label="object (not found)")
    ax.plot([], [], "x", color="#d62728", label="reported position")
    reported = [
        (o.reported_point, o.covariance)
        for o in result.objects
        if o.reported_point is not None and o.covariance is not None
    ]
    if reported:
        inside, found = result.ellipse_coverage or (0, 0)
        turn = area.placement.rotation()
        blocks = np.array([[[xx, xy], [xy, yy]] for _, (xx, xy, yy) in reported])
        draw_ellipses(
            ax,
            to_area([point for point, _ in reported]),
            turn @ blocks @ turn.T,
            color="#d62728",
            label=f"95 % ellipse ({inside} of {found} hold the object)",
        )
    if len(result.missed_cells):
        ax.plot([], [], "s", color="#f5b7b1", label="cell missed")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    shape = f"{g.rows} x {g.cols}" + ("" if g.is_open else f" ({g.n_free} free)")
    ax.set_title(
        f"{result.planner} on {shape}, {result.drive.replace('-', ' ')}: true and "
        "estimated tracks",
        fontsize=9,
    )
    (pt, pc), (tt, tc) = result.plan_curve, result.true_curve
    plan_label = "plan (exact, at the cells' arrival times)"
    ax2.step(pt, pc, where="post", color="#2ca02c", label=plan_label)
    ax2.plot(tt, tc, color="black", lw=1.2, label="true run (Monte Carlo)")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("P(detected by t)")
    ax2.set_ylim(0, 1.02)
    ax2.grid(alpha=0.3)
    twin = ax2.twinx()
    times, drift = _envelope(result.simulation.times, result.drift)
    whole = len(times) == len(result.drift)
    twin.plot(
        times,
        drift * 100,
        color="#d62728",
        lw=1,
        alpha=0.8,
        label="drift" if whole else f"drift (most per 1/{_BINS} of the run)",
    )
    twin.set_ylim(0, max(float(drift.max()) * 100 * 1.08, 1e-3))
    twin.set_ylabel("drift |estimate - truth| [cm]", color="#d62728")
    lines = ax2.get_legend_handles_labels()
    more = twin.get_legend_handles_labels()
    # below the axes, like the track panel's: inside, the drift curve runs through any spot
    ax2.legend(
        lines[0] + more[0],
        lines[1] + more[1],
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.13),
        ncol=3,
        frameon=False,
    )
    ax2.set_title("cumulative probability of detection, and drift", fontsize=9)
    return fig
