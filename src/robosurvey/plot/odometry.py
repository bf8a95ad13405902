"""Figures of odometry: trajectories against the truth, the interval error bound."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import ArrayLike, NDArray

from robosurvey.odometry.bounds import BoundRow
from robosurvey.odometry.square import SquareResult
from robosurvey.odometry.uncertainty import ellipses
from robosurvey.robot import RobotSpec

__all__ = [
    "bound_figure",
    "chassis_figure",
    "draw_ellipses",
    "flowchart_figure",
    "left_turn_figure",
    "plot_trajectories",
    "square_figure",
    "trajectory_figure",
]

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


def draw_ellipses(
    ax: Axes,
    centres: ArrayLike,
    covariances: ArrayLike,
    *,
    probability: float = 0.95,
    color: str = "#1f77b4",
    label: str | None = None,
) -> None:
    """The ``probability`` ellipses of ``(M, 2)`` positions with their ``(M, 6)`` compact (or
    2x2, 3x3) covariances, outlined (:func:`robosurvey.odometry.uncertainty.ellipses`)."""
    axes = ellipses(covariances, probability).reshape(-1, 3)
    ax.add_collection(
        EllipseCollection(
            2 * axes[:, 0],
            2 * axes[:, 1],
            np.degrees(axes[:, 2]),
            units="xy",
            offsets=np.asarray(centres, dtype=np.float64).reshape(-1, 2),
            offset_transform=ax.transData,
            facecolors="none",
            edgecolors=color,
            linewidths=0.9,
            zorder=4,
        )
    )
    if label:
        ax.plot([], [], "o", mfc="none", color=color, label=label)


def trajectory_figure(
    poses: NDArray[np.float64],
    covariances: NDArray[np.float64] | None = None,
    *,
    title: str,
    truth: NDArray[np.float64] | None = None,
    ellipses_drawn: int = 12,
    probability: float = 0.95,
) -> Figure:
    """An odometry trajectory, start and end marked, with the ``probability`` position
    ellipses of ``ellipses_drawn`` poses spread evenly along it when ``covariances`` are given,
    and the true poses at the same instants (``truth``, dots at the ellipses' poses)."""
    fig = Figure(figsize=(6.4, 5.4))
    ax = fig.subplots()
    ax.plot(poses[:, 0], poses[:, 1], color="black", lw=1.2, label="odometry")
    if truth is not None:
        ax.plot(truth[:, 0], truth[:, 1], color="#ff7f0e", lw=1, alpha=0.8, label="truth")
    ax.plot(*poses[0, :2], "o", color="#2ca02c", ms=6, label="start")
    ax.plot(*poses[-1, :2], "s", color="#d62728", ms=6, label="end")
    if covariances is not None and len(poses) > 1:
        index = np.unique(np.linspace(0, len(poses) - 1, ellipses_drawn + 1).round().astype(int))
        index = index[index > 0]
        draw_ellipses(
            ax,
            poses[index, :2],
            covariances[index],
            probability=probability,
            label=f"{probability:.0%} position ellipse",
        )
        if truth is not None:
            ax.plot(*truth[index, :2].T, ".", color="#ff7f0e", ms=6, label="truth, same instants")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title, fontsize=9)
    return fig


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


def _draw_robot(
    ax: Axes,
    x: float,
    y: float,
    theta: float,
    spec: RobotSpec,
    *,
    alpha: float = 1.0,
    label: str | None = None,
    body: bool = True,
) -> None:
    """A differential-drive chassis: axle, two wheels, body, castor, reference point C."""
    w, d = spec.wheel_separation, spec.wheel_diameter
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, -s], [s, c]])

    def place(points: NDArray[np.float64]) -> NDArray[np.float64]:
        placed: NDArray[np.float64] = np.asarray(points) @ rot.T + np.array([x, y])
        return placed

    body_outline = np.array(
        [[-0.25 * w, -0.62 * w], [1.0 * w, -0.62 * w], [1.0 * w, 0.62 * w], [-0.25 * w, 0.62 * w]]
    )
    if body:
        ax.add_patch(
            Polygon(
                place(body_outline), closed=True, fc="#d6eaf8", ec="#2b5d8a", alpha=alpha, lw=1
            )
        )
    for side in (1, -1):
        wheel = np.array(
            [
                [-d / 2, side * w / 2 - 0.08 * w],
                [d / 2, side * w / 2 - 0.08 * w],
                [d / 2, side * w / 2 + 0.08 * w],
                [-d / 2, side * w / 2 + 0.08 * w],
            ]
        )
        ax.add_patch(Polygon(place(wheel), closed=True, color="0.2", alpha=alpha))
    axle = place(np.array([[0, -w / 2], [0, w / 2]]))
    ax.plot(axle[:, 0], axle[:, 1], color="0.3", lw=1, alpha=alpha)
    if body:
        castor = place(np.array([[0.85 * w, 0.0]]))[0]
        ax.plot(*castor, "o", ms=5, mfc="white", mec="0.2", alpha=alpha)
    ax.plot(x, y, "o", color="#c0392b", ms=5, alpha=alpha)
    if label:
        ax.text(x, y, label, fontsize=7, color="#c0392b", ha="right", va="top")


def chassis_figure(spec: RobotSpec) -> Figure:
    """The paper's figure 8: the robot, its wheel separation W, wheels of diameter D_w, the
    castor and the reference point C at the middle of the axle."""
    fig = Figure(figsize=(5, 4.2))
    ax = fig.subplots()
    _draw_robot(ax, 0.0, 0.0, 0.0, spec, label="C ")
    w, d = spec.wheel_separation, spec.wheel_diameter
    ax.annotate(
        "",
        xy=(-0.45 * w, w / 2),
        xytext=(-0.45 * w, -w / 2),
        arrowprops={"arrowstyle": "<->", "color": "0.3"},
    )
    ax.text(-0.5 * w, 0, f"W = {w * 100:g} cm", rotation=90, va="center", ha="right", fontsize=8)
    # the wheel diameter below the right wheel, clear of the y axis drawn up from C
    ax.annotate(
        "",
        xy=(d / 2, -0.75 * w),
        xytext=(-d / 2, -0.75 * w),
        arrowprops={"arrowstyle": "<->", "color": "0.3"},
    )
    ax.text(0, -0.8 * w, f"D_w = {d * 100:g} cm", ha="center", va="top", fontsize=8)
    # the body frame (REP 103): arrows from C along x and y, labels at their tips
    for tip, text, ha, va in (
        ((1.3 * w, 0.0), "x (forward)", "left", "center"),
        ((0.0, 1.05 * w), "y (left)", "center", "bottom"),
    ):
        ax.annotate(
            "",
            xy=tip,
            xytext=(0.0, 0.0),
            arrowprops={"arrowstyle": "->", "color": "#c0392b", "shrinkA": 0, "shrinkB": 0},
        )
        ax.text(tip[0] + 0.02 * w, tip[1] + 0.02 * w, text, fontsize=8, ha=ha, va=va)
    ax.set_aspect("equal")
    ax.set_xlim(-0.9 * w, 1.75 * w)
    ax.set_ylim(-1.0 * w, 1.25 * w)
    ax.axis("off")
    ax.set_title(f"robot chassis ({spec.name}): left wheel P1, right wheel P2", fontsize=9)
    return fig


def left_turn_figure(
    spec: RobotSpec,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    counts: NDArray[np.int64],
) -> Figure:
    """The paper's figure 9: a left turn on one wheel over consecutive intervals T, with the
    pulses P1 (left) and P2 (right) counted in each (from the simulator)."""
    fig = Figure(figsize=(6.4, 5))
    ax = fig.subplots()
    half = spec.wheel_separation / 2
    for k, pose in enumerate(poses):
        # C turns about the stopped left wheel: label each dot on the outside of that circle
        outward = np.array([np.sin(pose[2]), -np.cos(pose[2])])
        pivot = pose[:2] - half * outward
        direction = pose[:2] - pivot
        direction /= np.hypot(*direction)
        _draw_robot(
            ax,
            pose[0],
            pose[1],
            pose[2],
            spec,
            alpha=0.3 + 0.7 * k / max(len(times) - 1, 1),
            body=False,
        )
        ax.annotate(
            str(k),
            xy=pose[:2],
            xytext=tuple(9 * direction),
            textcoords="offset points",
            ha="center",
            va="center",
            fontsize=8,
            fontweight="bold",
            color="#c0392b",
        )
    ax.plot(poses[:, 0], poses[:, 1], color="#c0392b", lw=1.2, label="path of C; dot k at t = k T")
    table = "\n".join(
        f"interval {k + 1} (t = {times[k]:g} to {times[k + 1]:g} s): P1 = {counts[k, 0]}, "
        f"P2 = {counts[k, 1]}"
        for k in range(min(len(counts), len(times) - 1))
    )
    ax.text(
        0.02,
        0.98,
        table + f"\nP_max = {spec.p_max:.2f}, A_max = {np.degrees(spec.a_max):.0f} deg",
        transform=ax.transAxes,
        va="top",
        fontsize=8,
        color="#2b5d8a",
        bbox={"fc": "white", "ec": "0.8"},
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.3)
    ax.axis("off")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(
        f"a left turn on one wheel over {len(counts)} intervals of T = {spec.interval:g} s "
        "(left wheel inhibited)",
        fontsize=9,
    )
    return fig


def flowchart_figure() -> Figure:
    """The paper's figure 10: the coordinate computation every T, as the project implements it
    (``robosurvey.odometry.methods``, method ``paper``)."""
    fig = Figure(figsize=(7.5, 8.2))
    ax = fig.subplots()
    ax.axis("off")
    steps = [
        (0.5, 0.95, "read P1 (left) and P2 (right) pulses of the last interval T"),
        (0.5, 0.84, "P_avg = (P1 + P2) / 2 (eq. 1);  D = R P_avg (eq. 6)"),
        (0.5, 0.73, "P_diff = P1 - P2 (eq. 7);  dtheta = -R P_diff / W"),
        (0.5, 0.61, "P_diff = 0 ?"),
        (0.2, 0.48, "movement 1\n(straight)"),
        (0.5, 0.48, "|P_diff| >= P_max - 1 ?"),
        (0.5, 0.36, "movement 2\n(turn on one wheel)"),
        (0.8, 0.36, "movement 3\n(turn and straight)"),
        (
            0.5,
            0.24,
            "theta(k) = theta(k-1) + dtheta (eq. 8)\n"
            "phi(k) = phi(k-1) + dtheta(k)/2 + dtheta(k-1)/2 (eq. 9)",
        ),
        (
            0.5,
            0.12,
            "Q = theta (movement 1) or phi (movements 2, 3)\n"
            "x += D cos Q, y += D sin Q (eq. 10-11)",
        ),
    ]
    for x, y, text in steps:
        decision = text.endswith("?")
        ax.text(
            x,
            y,
            text,
            ha="center",
            va="center",
            fontsize=8,
            bbox={
                "boxstyle": "round,pad=0.4" if not decision else "darrow,pad=0.3",
                "fc": "#fdebd0" if decision else "#d6eaf8",
                "ec": "0.4",
            },
        )
    arrows = [
        ((0.5, 0.93), (0.5, 0.86)),
        ((0.5, 0.82), (0.5, 0.75)),
        ((0.5, 0.71), (0.5, 0.63)),
        ((0.45, 0.60), (0.22, 0.51)),
        ((0.5, 0.59), (0.5, 0.50)),
        ((0.5, 0.46), (0.5, 0.39)),
        ((0.56, 0.47), (0.78, 0.39)),
        ((0.2, 0.45), (0.45, 0.27)),
        ((0.5, 0.33), (0.5, 0.27)),
        ((0.8, 0.33), (0.55, 0.27)),
        ((0.5, 0.21), (0.5, 0.15)),
    ]
    for start, end in arrows:
        ax.annotate("", xy=end, xytext=start, arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.annotate(
        "",
        xy=(0.9, 0.95),
        xytext=(0.85, 0.12),
        arrowprops={
            "arrowstyle": "->",
            "color": "0.5",
            "connectionstyle": "arc3,rad=0.3",
            "ls": "--",
        },
    )
    ax.text(0.97, 0.55, "every T", fontsize=8, color="0.4", rotation=90)
    ax.text(
        0.5,
        0.02,
        "yes: left branches; no: right. With phi(0) = theta(0), eq. 9 is "
        "phi(k) = (theta(k) + theta(k-1)) / 2,\nthe midpoint heading, and in movement 1 "
        "theta(k) = phi(k): the classification never changes a pose.",
        ha="center",
        fontsize=7,
        color="0.3",
    )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_title("coordinate computation (the paper's flowchart, regenerated)", fontsize=9)
    return fig
