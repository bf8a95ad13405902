"""Where a planner works and starts: the strip frame, start corners, ``start="auto"``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid
from robosurvey.coverage.planners.registry import PlanRequest
from robosurvey.coverage.planners.scoring import expected_time

__all__ = ["StripFrame", "best_of_starts", "corner_flip", "free_corners", "strip_frame"]

Cell = tuple[int, int]


@dataclass(frozen=True, slots=True)
class StripFrame:
    """The free mask with strips along rows (transposed when the strips are columns)."""

    free: NDArray[np.bool_]
    transposed: bool

    def to(self, cell: Cell) -> Cell:
        """A grid cell in this frame."""
        return (cell[1], cell[0]) if self.transposed else (cell[0], cell[1])

    def back(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        """A path in this frame as grid cells."""
        return cells[:, ::-1].copy() if self.transposed else cells

    def weights(self, grid: Grid) -> NDArray[np.float64]:
        """The grid's cell weights in this frame."""
        w = grid.cell_weights()
        return w.T if self.transposed else w


def strip_frame(grid: Grid, rows_first: bool) -> StripFrame:
    """The frame whose rows are the strips: the grid's rows, or its columns."""
    free = grid.free_mask()
    return StripFrame(free=free if rows_first else free.T, transposed=not rows_first)


def corner_flip(
    start: Cell, rows: int, cols: int
) -> Callable[[NDArray[np.int64]], NDArray[np.int64]] | None:
    """For a start in a corner of a ``rows x cols`` grid, the reflection taking a path that
    starts at ``(0, 0)`` to one that starts there; ``None`` for any other start."""
    r, c = start
    if r not in (0, rows - 1) or c not in (0, cols - 1):
        return None
    flip_rows, flip_cols = r != 0, c != 0

    def flip(cells: NDArray[np.int64]) -> NDArray[np.int64]:
        out = cells.copy()
        if flip_rows:
            out[:, 0] = rows - 1 - out[:, 0]
        if flip_cols:
            out[:, 1] = cols - 1 - out[:, 1]
        return out

    return flip


def free_corners(grid: Grid) -> list[Cell]:
    """The free cells extreme along the four diagonals (the four corners of an open
    rectangle), without repeats, in the order top-left, top-right, bottom-left, bottom-right."""
    cells = np.argwhere(grid.free_mask())
    out: list[Cell] = []
    for sr, sc in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        key = sr * cells[:, 0] + sc * cells[:, 1]
        best = cells[np.flatnonzero(key == key.min())]
        r, c = (int(v) for v in best[np.argmin(sr * best[:, 0])])
        if (r, c) not in out:
            out.append((r, c))
    return out


def best_of_starts(
    request: PlanRequest,
    build: Callable[[Cell], NDArray[np.int64]],
    candidates: Sequence[Cell] | None = None,
) -> NDArray[np.int64]:
    """``build(request.start)``; for ``start="auto"``, the built path from each candidate
    start (default: :func:`free_corners`) with the lowest expected detection time, the first
    among equals."""
    if request.start != "auto":
        return build(request.start)
    starts = free_corners(request.grid) if candidates is None else list(candidates)
    paths = [build(start) for start in starts]
    if len(paths) == 1:
        return paths[0]
    scores = [expected_time(cells, request) for cells in paths]
    return paths[int(np.argmin(scores))]
