"""Measures of a cell path: its shape, its timing, the paper's P_n and Koopman's limit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.footprint import first_steps
from robosurvey.coverage.grid import Grid, Target
from robosurvey.robot import RobotSpec, TurnKind

__all__ = [
    "PathShape",
    "expected_value",
    "koopman_expected_time",
    "paper_pn",
    "path_shape",
    "step_times",
    "turns_per_step",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class PathShape:
    """Steps (moves), length [m], 90-degree turns, revisits and distinct cells of a path."""

    steps: int
    length: float
    turns: int
    revisits: int
    cells_visited: int


def turns_per_step(cells: NDArray[np.int64]) -> NDArray[np.int64]:
    """``(K,)`` number of 90-degree turns made in the cell a step leaves, before moving.

    Entry k counts the turns between move k-1 and move k (0 for a straight move, 1 for a
    90-degree change of heading, 2 for a reversal). The robot starts facing its first move,
    so entries 0 and 1 are 0.
    """
    moves = np.diff(cells, axis=0)
    out = np.zeros(len(cells), dtype=np.int64)
    if len(moves) > 1:
        dot = np.einsum("ij,ij->i", moves[1:], moves[:-1])
        out[2:] = np.where(dot == 1, 0, np.where(dot == 0, 1, 2))
    return out


def path_shape(cells: NDArray[np.int64], grid: Grid) -> PathShape:
    """Steps, length, turns (a reversal counts 2), revisits and distinct cells of a path."""
    steps = len(cells) - 1
    distinct = len(np.unique(cells[:, 0] * grid.cols + cells[:, 1]))
    return PathShape(
        steps=steps,
        length=steps * grid.cell_size,
        turns=int(turns_per_step(cells).sum()),
        revisits=len(cells) - distinct,
        cells_visited=distinct,
    )


def step_times(
    cells: NDArray[np.int64], grid: Grid, robot: RobotSpec, *, turn: TurnKind = "pivot"
) -> NDArray[np.float64]:
    """``(K,)`` time at which the robot reaches each step's cell centre [s].

    A move takes ``cell_size / straight_speed``; each 90-degree turn takes
    :meth:`RobotSpec.turn_time`; the robot starts at step 0 at time 0, facing its first move.
    """
    move = grid.cell_size / robot.straight_speed
    increments = np.full(len(cells), move)
    increments[0] = 0.0
    increments += turns_per_step(cells) * robot.turn_time(turn)
    return np.cumsum(increments)


def expected_value(probabilities: NDArray[np.float64], values: NDArray[np.float64]) -> float:
    """Mean of ``values`` (per step) weighted by detection ``probabilities``, given detection."""
    total = float(probabilities.sum())
    if total <= 0:
        return math.nan
    return float(np.dot(probabilities, values) / total)


def koopman_expected_time(grid: Grid, target: Target, sensor_range: float, speed: float) -> float:
    """Expected detection time of Koopman's exhaustive search [s] (docs/paper.md, section 1).

    A searcher with effective sweep width ``w`` that never overlaps its own track detects a
    uniformly placed object by time ``t`` with probability ``w v t / Area`` (Koopman 1946,
    *Search and Screening*, OEG Report 56; the "definite-range" exhaustive search). For a
    randomly oriented convex object ``w = 2R + mean width`` (Cauchy: a rectangle's mean width
    is ``2 (dx + dy) / pi``), so the detection time is uniform on ``[0, Area / (w v)]`` and
    its mean is ``Area / (2 w v)``. Divide by ``cell_size / speed`` for steps.

    In the grid model the start cell is explored at time 0, a head start the continuous limit
    does not have, so a planner's efficiency (limit / planner) can exceed 1 by about one
    over the number of cells; for a point object it is exactly ``n / (n - 1)``.
    """
    width = 2 * sensor_range + target.mean_width
    return grid.area / (2 * width * speed)


def paper_pn(cells: NDArray[np.int64], grid: Grid, target: Target) -> NDArray[np.float64]:
    """The paper's P_n for each newly entered cell, computed verbatim from its formula.

    ``P_n = (S - a_n dz) / ((A B - n) S - sum_{i<n} a_i dz)`` (section III.A), with ``A B`` the
    number of free cells (blocked cells hold no object), ``a_n``
    the number of covered sides of the n-th cell: of its two neighbours across the robot's
    direction of travel into it (the first move's direction for the start cell), those
    explored before it or outside the area (no object lies beyond the edge). ``dz`` is the
    object's projection across a strip boundary averaged over orientations, its mean width
    ``2 (dx + dy) / pi``. Cells entered again are skipped: ``n`` counts new cells only.

    docs/paper.md (section 1) explains why this is not the probability it claims to be: with
    both sides unexplored the numerator is S, not the 2R + 2dz the paper's own strip argument
    gives, and the denominator is not the undetected area. It is reported as the paper's
    curve, beside the exact cumulative probability of detection.

    Returns
    -------
    ``(n_cells,)`` one value per distinct cell in visiting order.
    """
    s, dz = grid.cell_size, target.mean_width
    nodes = first_steps(cells, grid).nodes
    steps = np.arange(len(cells))
    new = nodes[cells[:, 0], cells[:, 1]] == steps
    moves = np.diff(cells, axis=0)
    heading = np.vstack([moves[:1] if len(moves) else np.array([[0, 1]]), moves])
    padded = np.pad(nodes, 1, constant_values=-1)  # outside the area counts as covered
    padded[1:-1, 1:-1][~grid.free_mask()] = -1
    k, (r, c), (dr, dc) = steps[new], cells[new].T + 1, heading[new].T
    alpha = (padded[r + dc, c + dr] < k).astype(np.float64)  # neighbours across the heading
    alpha += padded[r - dc, c - dr] < k
    n = np.arange(len(alpha))
    before = np.concatenate([[0.0], np.cumsum(alpha)[:-1]])
    pn: NDArray[np.float64] = (s - alpha * dz) / ((grid.n_free - n) * s - before * dz)
    return pn
