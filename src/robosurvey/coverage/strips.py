"""What one strip is worth: the paper's 2R + 2dz, 2R and 2R - 2dz, computed exactly.

The paper (section III.A, figures 6-7) argues that a strip whose two neighbouring strips are
unexplored detects a band of width 2R + 2dz (objects protruding into it from both sides),
one with one explored neighbour 2R, one between explored strips 2R - 2dz. These functions
measure the three with the exact detection model: the probability one step in the middle of a
long strip adds, times the area, over the step's length, is the strip's effective width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target

__all__ = ["StripWidths", "strip_widths"]


@dataclass(frozen=True, slots=True, kw_only=True)
class StripWidths:
    """Effective widths [m] of a strip with 0, 1 and 2 explored neighbours, and Cauchy's
    mean protrusion per side, the mean width over 2, ``(dx + dy) / pi``."""

    both_unexplored: float
    one_explored: float
    both_explored: float
    mean_protrusion: float


def row(r: int, cols: range) -> list[tuple[int, int]]:
    """The cells of row ``r`` in the order of ``cols``."""
    return [(r, c) for c in cols]


def _gain(
    cells: list[tuple[int, int]], grid: Grid, target: Target, sensor_range: float | None, step: int
) -> float:
    p = detection_probabilities(np.array(cells), grid, target, sensor_range=sensor_range)
    return float(p[step] * grid.area / grid.cell_size)  # area gained per metre of strip


def strip_widths(
    target: Target, *, cell_size: float = 1.0, sensor_range: float | None = None, length: int = 21
) -> StripWidths:
    """The three effective widths of the paper's strip argument, from the exact model.

    Three paths on a ``5 x length`` grid reach the middle of strip 2 (row 2) with rows 1 and 3
    unexplored, with row 1 explored, and with both explored.
    """
    grid = Grid(rows=5, cols=length, cell_size=cell_size)
    last = length - 1
    east, west = range(length), range(last, -1, -1)
    middle = length // 2
    # 0 explored: up column 0 to row 2, then east along row 2
    open_path = [(0, 0), (1, 0), *row(2, east)]
    # 1 explored: row 1 east, up at the end, row 2 west
    one_path = [(0, 0), *row(1, east), *row(2, west)]
    # 2 explored: row 1 east, up the last column to row 3, row 3 west, down, row 2 east
    two_path = [(0, 0), *row(1, east), (2, last), *row(3, west), (2, 0), *row(2, range(1, length))]

    def middle_step(path: list[tuple[int, int]]) -> int:
        return max(i for i, cell in enumerate(path) if cell == (2, middle))

    return StripWidths(
        both_unexplored=_gain(open_path, grid, target, sensor_range, middle_step(open_path)),
        one_explored=_gain(one_path, grid, target, sensor_range, middle_step(one_path)),
        both_explored=_gain(two_path, grid, target, sensor_range, middle_step(two_path)),
        mean_protrusion=(target.dx + target.dy) / np.pi,
    )
