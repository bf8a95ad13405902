"""Figures of a campaign summary: each headline figure against one axis, with 95 % intervals."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from robosurvey.campaign.summary import AxisTable

__all__ = ["axis_figure", "plot_axis"]


def plot_axis(ax: Axes, table: AxisTable, metric: str) -> None:
    """Draw ``metric``'s mean against the axis's values, its 95 % interval as error bars.

    A numeric axis is drawn as lines (one per value of the table's ``by`` axis), a named
    axis as groups of bars.
    """
    series = list(dict.fromkeys(r.by for r in table.rows))
    values = list(dict.fromkeys(r.value for r in table.rows))
    width = 0.8 / len(series)
    for k, label in enumerate(series):
        rows = [r for r in table.rows if r.by == label]
        means = np.array([r.estimates[metric].mean for r in rows])
        low = np.array([r.estimates[metric].low for r in rows])
        high = np.array([r.estimates[metric].high for r in rows])
        errors = np.nan_to_num(np.stack([means - low, high - means]), nan=0.0)
        name = None if label is None else str(label)
        if table.numeric:
            x = np.array([r.value for r in rows], dtype=np.float64)
            ax.errorbar(x, means, yerr=errors, fmt="-o", ms=3, capsize=2, lw=1.2, label=name)
        else:
            x = (
                np.array([values.index(r.value) for r in rows])
                + (k - (len(series) - 1) / 2) * width
            )
            ax.bar(x, means, width=width, yerr=errors, capsize=2, label=name)
    if not table.numeric:
        ax.set_xticks(range(len(values)), [str(v) for v in values], rotation=20, fontsize=8)
    ax.set_xlabel(table.axis)
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3)
    if table.by is not None:
        ax.legend(fontsize=7, title=table.by, title_fontsize=7)


def axis_figure(table: AxisTable, *, title: str | None = None) -> Figure:
    """One panel per headline figure of ``table``, side by side."""
    n = len(table.metrics)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.2 * cols, 3.4 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, metric in zip(axes, table.metrics, strict=False):
        plot_axis(ax, table, metric)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title or f"against {table.axis}: mean and 95 % interval", fontsize=10)
    return fig
