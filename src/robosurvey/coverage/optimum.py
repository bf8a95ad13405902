"""The exact optimum: the least expected detection time of any walk over a small map.

E[T] = sum over the walk's moves of the probability that the object is still undetected
before the move, and with R >= S / 2 that probability depends only on the set of cells
explored (:mod:`robosurvey.coverage.blocks`). So the optimum is a shortest path over states
(explored set, robot cell), searched layer by layer with bounds
(:mod:`robosurvey.coverage.walksearch`): exact, not a heuristic. Two optima are offered:

- over all walks (``revisits=True``): the robot may cross explored cells to reach the next
  new one, each such move costing the probability of not yet having found the object;
- over paths that enter each cell once (``revisits=False``), which may not exist from a given
  start (a Hamiltonian path of the free cells must).

From a given start cell, or from the best start (``start="auto"``).

What it supports: any free mask and prior with at most :data:`MAX_FREE` free cells, sensor
ranges R >= S / 2 and objects with ``R + half diagonal <= 1.5 S`` (which covers every object
up to 1.4 x 1.4 cells at R = S / 2). Below S / 2 what is explored depends on the edges a walk
drives along, not only its cells, so the state would have to hold the explored edges (about
twice as many bits and far more states); that is not offered.

How time and memory grow
------------------------
The states are the connected sets of free cells holding the start, times the cells of each
set. Their number grows exponentially, about 1.8-2.0x per free cell on grid-like maps (5,293
sets on 4 x 4, 53,340 on 4 x 5, 1,054,065 on 5 x 5 holding a corner; twice that from any
start), and a full search on 5 x 6 would hold some 20 million sets. The bounds (a planner's
walk above, a submodular bound below) cut this to 10,000-500,000 states on the grids of the
issue's table, and how far depends on how many orders are nearly optimal: small objects,
whose many orders tie closely, cut least. Memory is about ``9 n`` bytes per state kept plus
``24 n`` per state of the layer being expanded; time about 1-2 microseconds per state and
cell. Measured (``benchmarks/optimum.py``): 5 x 5 in 1-10 s, 5 x 6 in 2-60 s. Before the
search starts, the states are estimated from the worst growth measured (about 1.52x per free
cell, 8x from any start; :func:`estimate_optimum`), and a map whose estimate needs more memory
than is available, or longer than :data:`~robosurvey.resources.TIME_LIMIT`, is refused with
the estimate; a search whose layers outgrow the memory stops with the count it reached.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import MAX_FREE, THOROUGH_BEAM
from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.coverage.planners import PLANNERS, Start, improvement, plan
from robosurvey.coverage.planners.registry import check_connected
from robosurvey.coverage.walksearch import MAX_CELLS, WalkProblem, search_walks, whole_map
from robosurvey.errors import InputError
from robosurvey.resources import (
    available_memory,
    check_memory,
    check_time,
    format_bytes,
    format_seconds,
)

__all__ = ["MAX_FREE", "Optimum", "estimate_optimum", "optimum", "walk_problem"]


# The search's states, measured on the grids (benchmarks/optimum.py): at most 312,659
# on 5 x 6 (30 cells, 0.5 x 0.25 objects, the worst), 909 on 4 x 4; so about 1.52x per cell,
# and 8x more from any start (5 x 5: 120,403 against 14,236).
_STATES_AT_30: Final = 320_000.0
_GROWTH: Final = 1.52
_ANY_START: Final = 8.0
_STATE_BYTES: Final = 33  # bytes per state and cell: 9 kept, 24 while a layer is expanded
_STATE_SECONDS: Final = 7e-5  # seconds per state (19.5 s for the 312,659 above)


@dataclass(frozen=True, slots=True, kw_only=True)
class Optimum:
    """The optimal walk of a map.

    Attributes
    ----------
    expected_steps
        The least expected detection time [steps] (given detection; every walk that covers
        the map detects every object when R >= S / 2).
    cells
        ``(K, 2)`` an optimal walk.
    start
        Its start cell.
    revisits
        True for the optimum over all walks, False over paths entering each cell once.
    states
        States the search kept (its work).
    seconds
        Wall time of the search [s].
    """

    expected_steps: float
    cells: NDArray[np.int64]
    start: tuple[int, int]
    revisits: bool
    states: int
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (``robosurvey optimum --json``)."""
        return {
            "expected_detection_steps": self.expected_steps,
            "start": list(self.start),
            "revisits": self.revisits,
            "steps": len(self.cells) - 1,
            "cells": self.cells.tolist(),
            "states": self.states,
            "seconds": self.seconds,
        }


def walk_problem(
    grid: Grid, target: Target, sensor_range: float | None = None
) -> tuple[WalkProblem, NDArray[np.int64]]:
    """The walk search of a whole map and its free cells ``(n, 2)`` in index order."""
    return whole_map(grid, block_model(grid, target, sensor_range))


def estimate_optimum(grid: Grid, *, any_start: bool = False) -> tuple[float, float, float]:
    """Rough (states, bytes, seconds) of the optimum's search on ``grid``: the worst growth
    measured on the issue's grids, about 1.52x per free cell (8x from any start); infinite
    beyond what a float holds (some 1700 free cells)."""
    n = grid.n_free
    try:
        growth = _GROWTH ** (n - 30)
    except OverflowError:  # a float's range, not the machine's: the search is hopeless
        growth = math.inf
    states = _STATES_AT_30 * growth * (_ANY_START if any_start else 1.0)
    return states, states * n * _STATE_BYTES, states * _STATE_SECONDS


def optimum(
    grid: Grid,
    target: Target | None = None,
    *,
    sensor_range: float | None = None,
    start: Start | None = None,
    revisits: bool = True,
) -> Optimum:
    """The least expected detection time over all walks (or over paths entering each cell
    once) covering a small map, with an optimal walk.

    Parameters
    ----------
    grid
        The map: at most :data:`MAX_FREE` free cells, 4-connected, any prior.
    target
        The object; default half a cell by a quarter cell.
    sensor_range
        R [m], at least S / 2; ``None`` for S / 2.
    start
        A start cell, ``"auto"`` for the best one (the optimum over every start), ``None``
        for ``(0, 0)`` (or the first free cell row by row).
    revisits
        Allow walks through explored cells (the default); else paths entering each cell once.

    Raises
    ------
    InputError
        The case is outside what the optimum supports, the start is bad, or no path entering
        each cell once exists from the start.
    ResourceError
        The search would not fit in the memory available (refused before it starts, with the
        estimate), or outgrew it.

    Examples
    --------
    >>> from robosurvey.coverage.grid import Grid, Target
    >>> best = optimum(Grid(rows=2, cols=3, cell_size=1.0), Target(dx=0.5, dy=0.5))
    >>> round(best.expected_steps, 4), best.cells.tolist()
    (1.8256, [[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]])
    """
    started = time.perf_counter()
    target = Target.in_cells(0.5, 0.25, cell_size=grid.cell_size) if target is None else target
    r = sensor_range_of(grid, sensor_range)
    n = grid.n_free
    if n > min(MAX_FREE, MAX_CELLS):
        states, bytes_needed, seconds = estimate_optimum(grid, any_start=start == "auto")
        cost = (
            f"about {states:.2g} states, {format_bytes(bytes_needed)}, and take "
            f"{format_seconds(seconds)}"
            if math.isfinite(bytes_needed) and math.isfinite(seconds)
            else "over 1e308 bytes"
        )
        raise InputError(
            f"the optimum is for maps of at most {MAX_FREE} free cells, got {n} (its search "
            f"would hold {cost})"
        )
    check_connected(grid)
    states, bytes_needed, seconds = estimate_optimum(grid, any_start=start == "auto")
    what = f"the optimum of {n} free cells (about {states:.2g} states)"
    check_memory(bytes_needed, what)
    check_time(seconds, what)
    budget = available_memory()
    problem, cells = walk_problem(grid, target, r)
    index = {tuple(c): i for i, c in enumerate(cells.tolist())}
    candidates: list[Start]
    if start == "auto":
        starts = np.arange(n)
        candidates = ["auto"]
    else:
        first = plan("lawnmower", grid, target, sensor_range=r, start=start)[0]
        starts = np.array([index[(int(first[0]), int(first[1]))]])
        candidates = [(int(first[0]), int(first[1]))]
    upper = _upper_bound(grid, target, r, problem, starts, candidates[0], revisits=revisits)
    max_states = None if budget is None else int(0.8 * budget / (n * _STATE_BYTES))
    result = search_walks(
        problem, starts, revisits=revisits, upper_bound=upper, max_states=max_states
    )
    if result is None:
        where = "from any start" if start == "auto" else f"from {candidates[0]}"
        raise InputError(f"no path enters each of the {n} free cells once {where}")
    walk = check_cells(cells[result.walk], grid)
    return Optimum(
        expected_steps=result.cost,
        cells=walk,
        start=(int(walk[0, 0]), int(walk[0, 1])),
        revisits=revisits,
        states=result.states,
        seconds=time.perf_counter() - started,
    )


def _upper_bound(
    grid: Grid,
    target: Target,
    sensor_range: float,
    problem: WalkProblem,
    starts: NDArray[np.int64],
    start: Start,
    *,
    revisits: bool,
) -> float:
    """The search's upper bound: the lowest E[T] of the planners' walks (the probabilistic
    planner's with a thorough beam search, :data:`THOROUGH_BEAM`) or, for paths entering
    each cell once, of a beam search without revisits and the planners' paths that qualify;
    infinite when none does."""
    model = block_model(grid, target, sensor_range)
    best = math.inf
    for name in PLANNERS:
        cells = plan(
            name,
            grid,
            target,
            sensor_range=sensor_range,
            start=start,
            **improvement(name, beam=THOROUGH_BEAM),
        )
        if revisits or len(cells) == grid.n_free:
            best = min(best, expected_sum(model.probabilities(cells)))
    if not revisits:
        found = search_walks(problem, starts, revisits=False, beam=256)
        if found is not None:
            best = min(best, found.cost)
    return best
