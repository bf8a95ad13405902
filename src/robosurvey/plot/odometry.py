"""Figures of odometry: trajectories against the truth, the interval error bound."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from robosurvey.odometry.bounds import BoundRow
from robosurvey.odometry.square import SquareResult

__all__ = ["bound_figure", "plot_trajectories", "square_figure"]

METHOD_COLORS = {
    "paper": "#2ca02c",
    "midpoint": "#1f77b4",
    "euler": "#9467bd",
    "exact": "#17becf",
    "recursive-half": "#d62728",
}


def plot_trajectories(
    ax: Axes,
    truth: NDArray[np.float64],
    estimates: dict[str, NDArray[np.float64]],
    *,
    marks: NDArray[np.int64] | None = None,
) -> None:
    """True path (black) and each estimate, ``(N, 3)`` poses; ``marks`` are sample indices
    to mark (the readings of a table)."""
    ax.plot(truth[:, 0], truth[:, 1], color="black", lw=2.2, alpha=0.6, label="truth (simulator)")
    for i, (name, poses) in enumerate(estimates.items()):
        style = "--" if name == "paper" else "-"
        ax.plot(
            poses[:, 0],
            poses[:, 1],
            style,
            color=METHOD_COLORS.get(name, f"C{i}"),
            lw=1.2,
            label=name,
        )
        if marks is not None:
            ax.plot(
                poses[marks, 0], poses[marks, 1], "o", ms=3, color=METHOD_COLORS.get(name, f"C{i}")
            )
    if marks is not None:
        ax.plot(truth[marks, 0], truth[marks, 1], "ks", ms=4, mfc="none")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def square_figure(result: SquareResult) -> Figure:
    """The square path: every method's trajectory over the truth, and a zoom on the return."""
    fig = Figure(figsize=(10, 4.5))
    ax1, ax2 = fig.subplots(1, 2)
    truth = result.simulation.poses
    plot_trajectories(ax1, truth, result.estimates, marks=result.samples)
    ax1.set_title("unidirectional square path", fontsize=9)
    near = {k: v for k, v in result.estimates.items() if result.final_errors[k] < 0.2}
    plot_trajectories(ax2, truth[-12:], {k: v[-12:] for k, v in near.items()})
    ax2.plot([truth[-1, 0]], [truth[-1, 1]], "k*", ms=10)
    ax2.set_title("return to the start (methods within 20 cm)", fontsize=9)
    return fig


def bound_figure(rows: Sequence[BoundRow]) -> Figure:
    """E_max of eq. 16 and 17 against the interval T, one line per wheel speed."""
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2, sharey=True)
    rpms = sorted({r.rpm for r in rows})
    for ax, kind in zip(axes, ("paper", "correct"), strict=True):
        for i, rpm in enumerate(rpms):
            sel = [r for r in rows if r.rpm == rpm]
            t = [r.interval for r in sel]
            full = [getattr(r, kind).emax * 100 for r in sel]
            mid = [getattr(r, kind).emax_mid * 100 for r in sel]
            ax.plot(t, full, "-o", ms=3, color=f"C{i}", label=f"{rpm:g} rpm, eq. 16")
            ax.plot(t, mid, ":", color=f"C{i}", label=f"{rpm:g} rpm, eq. 17")
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.axhline(10.0, color="0.5", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("estimation interval T [s]")
        ax.grid(alpha=0.3, which="both")
        ax.set_title(
            "paper's constants (eq. 4)" if kind == "paper" else "correct kinematics", fontsize=9
        )
    axes[0].set_ylabel("worst-case error in one interval [cm]")
    axes[1].legend(fontsize=6, ncol=2)
    return fig
