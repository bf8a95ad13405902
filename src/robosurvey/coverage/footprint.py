"""The sensor footprint of a path, shared by the exact and the Monte Carlo detection models.

With side proximity sensors of range R (docs/paper.md, section 1), the footprint of the k-th move
is every point within R, in both axes, of the robot's centre-line segment from cell k-1 to
cell k: an axis-aligned rectangle, the *edge rectangle* of the two cells. It is the union of
the two *node squares* (side 2R, centred on the cells) and, when R < S/2, the strip between
them. Step 0 explores the start cell's node square. The area explored by step k is therefore
the union of the node squares visited and the edge rectangles traversed up to step k, and the
first step at which each node and each edge is reached says everything about a path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid

__all__ = ["NEVER", "FirstSteps", "first_steps"]

NEVER: Final = np.iinfo(np.int64).max
"""First step of a node or edge the path never reaches."""


@dataclass(frozen=True, slots=True, kw_only=True)
class FirstSteps:
    """The step at which a path first reaches each node and edge of the grid.

    Attributes
    ----------
    nodes
        ``(rows, cols)``: first step in each cell, :data:`NEVER` if never visited.
    hedges
        ``(rows, cols - 1)``: first traversal of the edge between ``(r, c)`` and ``(r, c + 1)``.
    vedges
        ``(rows - 1, cols)``: first traversal of the edge between ``(r, c)`` and ``(r + 1, c)``.
    """

    nodes: NDArray[np.int64]
    hedges: NDArray[np.int64]
    vedges: NDArray[np.int64]


def first_steps(cells: NDArray[np.int64], grid: Grid) -> FirstSteps:
    """First visit of every cell and first traversal of every edge by a checked path.

    Parameters
    ----------
    cells
        ``(K, 2)`` path of ``(row, col)``, as returned by
        :func:`~robosurvey.coverage.grid.check_cells`.
    grid
        The grid the path lies on.
    """
    steps = np.arange(len(cells), dtype=np.int64)
    nodes = _first(cells[:, 0] * grid.cols + cells[:, 1], steps, grid.rows * grid.cols)
    prev, nxt = cells[:-1], cells[1:]
    low = np.minimum(prev, nxt)
    horizontal = prev[:, 0] == nxt[:, 0]
    hedges = _first(
        low[horizontal, 0] * max(grid.cols - 1, 1) + low[horizontal, 1],
        steps[1:][horizontal],
        grid.rows * max(grid.cols - 1, 1),
    )
    vedges = _first(
        low[~horizontal, 0] * grid.cols + low[~horizontal, 1],
        steps[1:][~horizontal],
        max(grid.rows - 1, 1) * grid.cols,
    )
    return FirstSteps(
        nodes=nodes.reshape(grid.rows, grid.cols),
        hedges=hedges.reshape(grid.rows, max(grid.cols - 1, 1))[:, : grid.cols - 1],
        vedges=vedges.reshape(max(grid.rows - 1, 1), grid.cols)[: grid.rows - 1],
    )


def _first(index: NDArray[np.int64], steps: NDArray[np.int64], size: int) -> NDArray[np.int64]:
    """For each flat index in ``[0, size)`` the smallest step at which it occurs."""
    out = np.full(size, NEVER, dtype=np.int64)
    unique, where = np.unique(index, return_index=True)
    out[unique] = steps[where]
    return out
