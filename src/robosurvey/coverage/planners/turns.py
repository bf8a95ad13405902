"""Paths as turn points: the start, every cell where the heading changes, and the end.

A cell path of K cells made of M straight legs is stored in M + 1 turn points; the cells are
the points joined by straight runs (:func:`cells_from_turns`). Peers that plan for vehicles
(Fields2Cover, for one) hand out only these, so ``robosurvey plan --format turns`` writes them,
and a planner may register a *turns function* that builds them without building the cells (the
lawn mower on an open rectangle: two points a strip, O(strips) time and memory).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.registry import PlanRequest, register_turns
from robosurvey.coverage.planners.starts import corner_flip
from robosurvey.coverage.planners.walks import cells_from_turns, turn_points

__all__ = ["boustrophedon_turns", "cells_from_turns", "turn_points"]  # the last two from walks


def boustrophedon_turns(rows: int, cols: int) -> NDArray[np.int64]:
    """Turn points of :func:`~robosurvey.coverage.planners.lawnmower.boustrophedon`: each row
    from one end to the other, alternately east and west."""
    if cols == 1:
        return np.array([[0, 0], [rows - 1, 0]] if rows > 1 else [[0, 0]], dtype=np.int64)
    r = np.repeat(np.arange(rows, dtype=np.int64), 2)
    c = np.tile(np.array([0, cols - 1], dtype=np.int64), rows)
    odd = (r % 2) == 1
    c[odd] = cols - 1 - c[odd]
    return np.stack([r, c], axis=1)


@register_turns("lawnmower")
def _lawnmower_turns(request: PlanRequest) -> NDArray[np.int64] | None:
    """The open rectangle from a corner, in closed form; ``None`` otherwise."""
    grid = request.grid
    if not grid.is_open or request.start == "auto":
        return None
    rows_first = grid.cols >= grid.rows
    rows, cols = (grid.rows, grid.cols) if rows_first else (grid.cols, grid.rows)
    start = request.start if rows_first else (request.start[1], request.start[0])
    flip = corner_flip(start, rows, cols)
    if flip is None:
        return None
    points = flip(boustrophedon_turns(rows, cols))
    return points if rows_first else points[:, ::-1].copy()
