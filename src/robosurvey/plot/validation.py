"""The held-out validation figure: median APE per path type and calibration method."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from robosurvey.odometry.validation import Validation

__all__ = ["plot_validation", "validation_figure"]


def plot_validation(ax: Axes, validation: Validation, *, measure: str = "ape") -> None:
    """Grouped bars: for each path type, the median held-out ``measure`` [cm] of each method,
    the runs of each held-out set as dots."""
    methods, types = validation.methods, validation.path_types
    width = 0.8 / len(methods)
    # nominal grey, then matplotlib's tab10 without its grey: ten methods, each its own
    colors = ["#7f7f7f", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    colors += ["#e377c2", "#bcbd22", "#17becf"]
    for k, method in enumerate(methods):
        x = np.arange(len(types)) + (k - (len(methods) - 1) / 2) * width
        medians = [validation.median(method, p, measure) * 100 for p in types]
        ax.bar(x, medians, width * 0.9, color=colors[k % len(colors)], label=method)
        for xi, p in zip(x, types, strict=True):
            values = [
                getattr(r.errors, measure) * 100
                for r in validation.rows
                if r.method == method and r.path_type == p
            ]
            ax.plot([xi] * len(values), values, ".", color="black", ms=3, alpha=0.6)
    ax.set_xticks(np.arange(len(types)), types)
    ax.set_yscale("log")
    ax.set_ylabel(f"held-out {measure.upper()} (cm, log scale)")
    ax.set_title(f"Leave-one-set-out {measure.upper()}: bars median, dots runs")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.grid(axis="y", which="both", alpha=0.3)


def validation_figure(validation: Validation) -> Figure:
    """APE and final-position error side by side."""
    fig = Figure(figsize=(12, 4.5), layout="constrained")
    axes = fig.subplots(1, 2)
    plot_validation(axes[0], validation, measure="ape")
    plot_validation(axes[1], validation, measure="final")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=9)
    return fig
