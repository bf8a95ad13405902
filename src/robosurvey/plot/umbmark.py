"""The classic UMBmark figure: return errors of both directions, their centres of gravity."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from robosurvey.odometry.umbmark import UmbmarkResult

__all__ = ["plot_return_errors", "umbmark_figure"]


def plot_return_errors(
    ax: Axes, result: UmbmarkResult, *, title: str = "", unit: float = 0.01, unit_name: str = "cm"
) -> None:
    """Return-position errors (true - odometry) of every run, and each direction's centre of
    gravity with its distance from the origin (r_cg; E_max,syst is the larger)."""
    for errors, cg, color, name in (
        (result.errors_cw, result.cg_cw, "#1f77b4", "cw"),
        (result.errors_ccw, result.cg_ccw, "#d62728", "ccw"),
    ):
        ax.scatter(
            errors[:, 0] / unit,
            errors[:, 1] / unit,
            s=22,
            color=color,
            alpha=0.7,
            label=f"{name} runs",
        )
        r = float(np.hypot(*cg))
        ax.scatter(
            [cg[0] / unit],
            [cg[1] / unit],
            s=140,
            marker="X",
            color=color,
            edgecolor="black",
            lw=0.8,
            label=f"{name} centre, r = {r / unit:.2f} {unit_name}",
        )
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axvline(0, color="0.6", lw=0.8)
    ax.set_xlabel(f"x error [{unit_name}]")
    ax.set_ylabel(f"y error [{unit_name}]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{title}  E_max,syst = {result.emax_syst / unit:.2f} {unit_name}", fontsize=9)


def umbmark_figure(results: Sequence[tuple[str, UmbmarkResult]]) -> Figure:
    """One panel per result (before, after...), side by side."""
    fig = Figure(figsize=(4.6 * len(results), 4.4))
    axes = np.atleast_1d(fig.subplots(1, len(results)))
    for ax, (title, result) in zip(axes, results, strict=True):
        plot_return_errors(ax, result, title=title)
    return fig
