"""The exact detection model as a table over 3 x 3 blocks of cells, for R >= S / 2.

When the sensor range is at least half a cell, the node squares of the visited cells tile
the explored area (an edge rectangle is the union of its two node squares), so what a path
has explored by step k is a *set of cells* S_k, and the probability that the object is still
undetected is a function of that set alone::

    U(S) = sum over free cells x of  w_x * Phi(P_x(S))

where ``w_x`` is the prior weight of cell x (``1 / n_free`` without a prior) and ``P_x(S)``
the 9-bit pattern of which cells of the 3 x 3 block centred on x are in S. ``Phi(P)`` is the
fraction of a cell's object centres (mean over orientations) that no explored node square of
the block can see: the area of the unit cell minus the union of the Minkowski octagons
``node square + O(a)`` of the explored block cells. An object centred in cell x touches no
node square two cells away as long as ``R + h <= 1.5 S`` (``h`` the object's half diagonal),
so the block is the whole neighbourhood that matters, and the table has 512 entries that do
not depend on the grid, its mask (blocked or outside cells are never explored) or its prior.

The table is computed once per (R, object, orientations) with the same octagons, clipping
(shapely/GEOS) and midpoint rule as :mod:`robosurvey.coverage.exact`, so the two models agree
to rounding (tested to 1e-12); this one needs no geometry per path. For one orientation the
octagons cut the unit cell into pieces, each seen by a set T of block cells; Phi(P) is the
mean area of the pieces with T disjoint from P.

``E[T] = sum over steps k of U(S_k)`` (the probability of still searching before each move;
:func:`expected_sum`), which :mod:`robosurvey.coverage.optimum` minimises exactly and the
probabilistic planner's improvement step minimises locally.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Final

import numpy as np
import shapely
from numpy.typing import NDArray

from robosurvey.coverage.exact import DEFAULT_ORIENTATIONS, minkowski_octagons
from robosurvey.coverage.footprint import NEVER
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.errors import InputError

__all__ = [
    "BLOCK",
    "CENTRE",
    "BlockModel",
    "block_model",
    "block_model_support",
    "expected_sum",
    "uncovered_table",
]

BLOCK: Final = tuple((di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1))
"""Offsets ``(drow, dcol)`` of the 3 x 3 block; bit ``i`` of a pattern is ``BLOCK[i]``."""
CENTRE: Final = 4
"""The bit of the block's own cell."""

_TOL = 1e-9
_CHUNK = 1 << 16  # cells whose events are gathered at once (about 1 kB each)


def block_model_support(grid: Grid, target: Target, sensor_range: float | None) -> str | None:
    """``None`` when the block model is exact for this case, else the reason it is not."""
    s = grid.cell_size
    r = sensor_range_of(grid, sensor_range) / s
    if r < 0.5 - _TOL:
        return (
            f"the sensor range {r * s:g} m is below half a cell ({s / 2:g} m): what a path "
            "explores then depends on the edges it drives along, not only on its cells"
        )
    if r + target.circumradius / s > 1.5 + _TOL:
        return (
            f"the sensor range plus the object's half diagonal ({r * s + target.circumradius:g}"
            f" m) exceeds 1.5 cells ({1.5 * s:g} m): an object then reaches beyond a 3 x 3 block"
        )
    return None


@functools.lru_cache(maxsize=64)
def uncovered_table(r: float, dx: float, dy: float, orientations: int) -> NDArray[np.float64]:
    """``(512,)`` Phi: for each pattern of explored block cells, the mean fraction of the
    centre cell's object centres that none of them detects (all lengths in cells).

    ``Phi(0) = 1`` and ``Phi(P) = 0`` whenever P holds the centre cell (its node square
    covers the cell).
    """
    m = 1 if dx == dy == 0 else orientations
    angles = (np.arange(m, dtype=np.float64) + 0.5) * (np.pi / m)
    unit = np.full(m, shapely.box(0.0, 0.0, 1.0, 1.0), dtype=object)
    pieces: dict[int, NDArray[np.object_]] = {0: unit}
    for bit, (di, dj) in enumerate(BLOCK):
        if bit == CENTRE:
            continue
        box = (dj + 0.5 - r, di + 0.5 - r, dj + 0.5 + r, di + 0.5 + r)
        octagons = shapely.polygons(minkowski_octagons(box, dx, dy, angles))
        if not np.any(shapely.intersects(octagons, unit[0])):
            continue
        split: dict[int, NDArray[np.object_]] = {}
        for seen_by, geoms in pieces.items():
            inside = shapely.intersection(geoms, octagons)
            outside = shapely.difference(geoms, octagons)
            for key, part in ((seen_by | 1 << bit, inside), (seen_by, outside)):
                if np.any(shapely.area(part) > 0):
                    split[key] = part
        pieces = split
    areas = {key: float(np.mean(shapely.area(geoms))) for key, geoms in pieces.items()}
    patterns = np.arange(512)
    table = np.zeros(512)
    for key, area in areas.items():
        table[(patterns & key) == 0] += area
    table[(patterns >> CENTRE) & 1 == 1] = 0.0
    table.setflags(write=False)
    return table


@dataclass(frozen=True, slots=True, kw_only=True)
class BlockModel:
    """The block table and the cell weights of one (grid, object, sensor range).

    Attributes
    ----------
    grid
        The area.
    table
        ``(512,)`` Phi (:func:`uncovered_table`).
    weights
        ``(rows, cols)`` prior weight of each cell (0 on blocked cells; sums to 1).
    """

    grid: Grid
    table: NDArray[np.float64]
    weights: NDArray[np.float64]

    def probabilities(
        self, cells: NDArray[np.int64], *, from_step: int = 0
    ) -> NDArray[np.float64]:
        """``(K,)`` probability that each step of a path detects the object; equal to
        :func:`~robosurvey.coverage.exact.detection_probabilities` for the same case.

        For each free cell x the block cells are reached at their first visits; at each of
        those events Phi drops from its value before to its value after, and the drop times
        ``w_x`` is what that step detects of x's object centres.

        With ``from_step`` only the steps from it on are computed (the entries before are 0,
        as :func:`~robosurvey.coverage.exact.detection_probabilities` leaves them): only the
        cells x with an event at or after it, the cells within one of a cell first entered
        from it on. A step's probability depends
        only on the steps up to it, so two paths that share their first ``from_step`` cells
        share the probabilities of those steps, and a caller scoring many paths that differ
        from one known path after a shared prefix computes only the rest. The events are
        summed in the same order as for the whole path, so the entries computed are equal
        to its bit for bit.
        """
        cells = check_cells(cells, self.grid)
        first = _first_visits(cells, self.grid)
        out = np.zeros(len(cells))
        late = None if from_step <= 0 else _within_one((first >= from_step) & (first != NEVER))
        for times, weight in _block_times(first, self.weights, late):
            for bit in range(9):
                t = times[:, bit]
                before = np.zeros(len(t), dtype=np.int64)
                for other in range(9):
                    if other != bit:
                        before |= (times[:, other] < t).astype(np.int64) << other
                drop = self.table[before] - self.table[before | (1 << bit)]
                seen = t != NEVER
                out += np.bincount(t[seen], weights=(weight * drop)[seen], minlength=len(out))
        out[: max(from_step, 0)] = 0.0  # partial sums there: not the steps' probabilities
        return out


def block_model(
    grid: Grid,
    target: Target,
    sensor_range: float | None = None,
    *,
    orientations: int = DEFAULT_ORIENTATIONS,
) -> BlockModel:
    """The block model of a case.

    Raises
    ------
    InputError
        The case is outside the model (:func:`block_model_support` says why).
    """
    reason = block_model_support(grid, target, sensor_range)
    if reason is not None:
        raise InputError(f"the block model does not apply: {reason}")
    s = grid.cell_size
    r = sensor_range_of(grid, sensor_range) / s
    table = uncovered_table(
        round(r, 12), round(target.dx / s, 12), round(target.dy / s, 12), orientations
    )
    return BlockModel(grid=grid, table=table, weights=grid.cell_weights())


def expected_sum(probabilities: NDArray[np.float64]) -> float:
    """``sum over steps k < K - 1 of U(S_k)``: the expected number of moves before detection,
    counting an undetected object as found after the last move (``E[T]`` when the path
    detects every object)."""
    undetected = 1.0 - np.cumsum(probabilities)
    return float(math.fsum(undetected[:-1]))


def _first_visits(cells: NDArray[np.int64], grid: Grid) -> NDArray[np.int64]:
    """``(rows, cols)`` first step in each cell, :data:`NEVER` where never visited."""
    flat = cells[:, 0] * grid.cols + cells[:, 1]
    first = np.full(grid.rows * grid.cols, NEVER, dtype=np.int64)
    np.minimum.at(first, flat, np.arange(len(cells), dtype=np.int64))
    return first.reshape(grid.shape)


def _within_one(cells: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``(rows, cols)``: the cells whose 3 x 3 block holds one of ``cells``."""
    rows, cols = cells.shape
    padded = np.pad(cells, 1)
    out = np.zeros(cells.shape, dtype=bool)
    for di, dj in BLOCK:
        out |= padded[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols]
    return out


def _block_times(
    first: NDArray[np.int64],
    weights: NDArray[np.float64],
    only: NDArray[np.bool_] | None = None,
) -> Iterator[tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """Chunks of ``(times (n, 9), weights (n,))``: for the cells with a positive weight (and
    in ``only`` when given), the first visit of each cell of their block (:data:`NEVER`
    outside the grid). The chunks are those of all the cells with a positive weight, each
    restricted to ``only``, so the cells are met in the same order and groups either way."""
    cols = first.shape[1]
    padded = np.pad(first, 1, constant_values=NEVER)
    where = np.flatnonzero(weights.ravel() > 0)
    offsets = np.array([(di + 1) * (cols + 2) + dj + 1 for di, dj in BLOCK])
    for i in range(0, len(where), _CHUNK):
        part = where[i : i + _CHUNK]
        if only is not None:
            part = part[only.ravel()[part]]
        base = (part // cols) * (cols + 2) + part % cols
        yield padded.ravel()[base[:, None] + offsets[None, :]], weights.ravel()[part]
