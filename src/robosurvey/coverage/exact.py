"""The exact cumulative probability of detection of a path (``docs/surveying.md``).

An object (a ``dx x dy`` rectangle, orientation ``a`` uniform in ``[0, pi)``, centre uniform
inside a free cell, the cell drawn with the grid's prior) is detected at step k when the
footprint of step k (see :mod:`robosurvey.coverage.footprint`) is the first to intersect it.
For a fixed orientation the object meets a rectangle F exactly when its centre lies in the
Minkowski sum F + O(a), an octagon, so the probability that step k detects it is::

    P_k = E_a[ sum_c w_c area((B_k + O(a)) n C_c \\ U_j<k (F_j + O(a))) ]

where B_k is the part of step k's footprint not covered by the cell it came from, C_c the
square of free cell c and w_c its prior weight per unit area (``1 / area`` without a prior,
when the sum is one clipped area over the area's size). Each octagon piece is weighted by the
prior of the cell it lies in. The octagon areas are computed exactly with polygon clipping
(shapely/GEOS) and the mean over orientations by the midpoint rule on ``orientations`` equally
spaced angles, whose error is second order in their spacing (about 1e-5 on the CDF for 128
angles; measured in the tests).

Speed comes from locality. Only footprints within two object radii of B_k can overlap its
octagon, and only cells within one radius hold centres it can detect, so P_k depends only on
a small *pattern*: which nearby cells and edges were explored before step k, and which nearby
cells are inside the area. Patterns are rotated so that every move arrives from the west
(the orientation average is invariant under the rotation), gathered for all steps at once
with numpy, and the geometry is computed once per distinct pattern. With a prior, a pattern
stores the area it detects in each cell of its window, and each step weights those areas by
the prior of the cells they lie in, so patterns are shared by every prior.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from robosurvey.budgets import check_detection
from robosurvey.coverage.footprint import FirstSteps, first_steps
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.errors import expect

__all__ = [
    "DEFAULT_ORIENTATIONS",
    "detected_region",
    "detection_cdf",
    "detection_probabilities",
    "minkowski_octagons",
]

DEFAULT_ORIENTATIONS = 128
"""Orientation samples of the midpoint rule over ``[0, pi)``."""

_TOL = 1e-9
_CHUNK = 1 << 15  # steps weighted at once (about 16 kB each)
Box = tuple[float, float, float, float]  # x0, y0, x1, y1 in cell units


def minkowski_octagons(
    box: Box, dx: float, dy: float, angles: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Vertices of ``box + O(a)`` for a ``dx x dy`` rectangle O rotated by each angle.

    Parameters
    ----------
    box
        Axis-aligned rectangle ``(x0, y0, x1, y1)``.
    dx, dy
        Sides of the object, along its own axes at angle 0.
    angles
        ``(M,)`` orientations in ``[0, pi)`` [rad].

    Returns
    -------
    ``(M, 9, 2)`` closed rings, counter-clockwise. A rectangle turned by ``a >= pi/2`` is the
    rectangle with its sides swapped turned by ``a - pi/2``; below ``pi/2`` its vertices, from
    the bottom one counter-clockwise, are ``-p2, p1, p2, -p1`` and the octagon adds each of them
    to the box corner whose outer normal cone it spans.
    """
    swap = angles >= np.pi / 2
    a = np.where(swap, angles - np.pi / 2, angles)
    hx = np.where(swap, dy, dx)[:, None] / 2
    hy = np.where(swap, dx, dy)[:, None] / 2
    u = np.stack([np.cos(a), np.sin(a)], axis=-1)
    v = np.stack([-np.sin(a), np.cos(a)], axis=-1)
    p1 = hx * u - hy * v  # rightmost vertex
    p2 = hx * u + hy * v  # topmost vertex
    x0, y0, x1, y1 = box
    bl, br, tr, tl = (np.array(p) for p in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
    ring = [br - p2, br + p1, tr + p1, tr + p2, tl + p2, tl - p1, bl - p1, bl - p2, br - p2]
    return np.stack(ring, axis=1)


def _gap(a: Box, b: Box) -> tuple[float, float]:
    """Distance between two boxes along x and along y (0 where they overlap)."""
    return (max(0.0, a[0] - b[2], b[0] - a[2]), max(0.0, a[1] - b[3], b[1] - a[3]))


def _node_box(i: int, j: int, r: float) -> Box:
    return (j - r, i - r, j + r, i + r)


def _edge_box(a: int, b: int, r: float) -> Box:
    """Edge rectangle of the edge at doubled coordinates ``(a, b)`` (one of them odd)."""
    if a % 2 == 0:  # horizontal: between columns (b - 1) / 2 and (b + 1) / 2
        return ((b - 1) / 2 - r, a / 2 - r, (b + 1) / 2 + r, a / 2 + r)
    return (b / 2 - r, (a - 1) / 2 - r, b / 2 + r, (a + 1) / 2 + r)


@dataclass(frozen=True, slots=True)
class _Window:
    """The neighbourhood that decides one step's detection probability, in cell units.

    The step enters the cell at the origin from the west (or is step 0 when ``first``).
    ``area_cells`` are the cells whose being inside the area matters, ``prior_nodes`` and
    ``prior_edges`` (doubled coordinates) the footprints whose being explored matters.
    """

    first: bool
    r: float
    dx: float
    dy: float
    orientations: int
    area_cells: tuple[tuple[int, int], ...]
    prior_nodes: tuple[tuple[int, int], ...]
    prior_edges: tuple[tuple[int, int], ...]

    @property
    def new_box(self) -> Box:
        """The part of the step's footprint not already covered by the cell it came from."""
        if self.first:
            return (-self.r, -self.r, self.r, self.r)
        return (-1 + self.r, -self.r, self.r, self.r)

    @property
    def reach(self) -> int:
        """Largest |offset| (in cells) of any cell or edge in the window."""
        offsets = [abs(v) for cell in self.area_cells + self.prior_nodes for v in cell]
        offsets += [(abs(v) + 1) // 2 for edge in self.prior_edges for v in edge]
        return max(offsets, default=0)


@functools.lru_cache(maxsize=256)
def _window(first: bool, r: float, dx: float, dy: float, orientations: int) -> _Window:
    h = 0.5 * math.hypot(dx, dy)
    probe = _Window(first, r, dx, dy, orientations, (), (), ())
    new = probe.new_box
    n = math.ceil(2 * r + 2 * h + 2)
    span = range(-n, n + 1)

    def near(box: Box, distance: float) -> bool:
        gx, gy = _gap(box, new)
        return gx <= distance + _TOL and gy <= distance + _TOL

    area = tuple(
        (i, j) for i in span for j in span if near((j - 0.5, i - 0.5, j + 0.5, i + 0.5), h)
    )
    nodes = tuple((i, j) for i in span for j in span if near(_node_box(i, j, r), 2 * h))
    edges: tuple[tuple[int, int], ...] = ()
    if 2 * r < 1 and not first:  # wider footprints make edge rectangles unions of node squares
        doubled = range(-2 * n, 2 * n + 1)
        edges = tuple(
            (a, b)
            for a in doubled
            for b in doubled
            if (a + b) % 2 == 1 and near(_edge_box(a, b, r), 2 * h)
        )
    if first:  # nothing is explored before step 0
        nodes = ()
    return _Window(first, r, dx, dy, orientations, area, nodes, edges)


def _merge_boxes(boxes: list[Box]) -> list[Box]:
    """Merge boxes that share a whole side (fewer, larger octagons for the same union)."""
    boxes = list(boxes)
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                same_rows = abs(a[1] - b[1]) < _TOL and abs(a[3] - b[3]) < _TOL
                same_cols = abs(a[0] - b[0]) < _TOL and abs(a[2] - b[2]) < _TOL
                touch_x = a[0] <= b[2] + _TOL and b[0] <= a[2] + _TOL
                touch_y = a[1] <= b[3] + _TOL and b[1] <= a[3] + _TOL
                if (same_rows and touch_x) or (same_cols and touch_y):
                    boxes[i] = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return boxes


def _newly_detected(window: _Window, key: tuple[int, ...]) -> tuple[_Region | None, list[Box]]:
    """The centres the step newly detects (before clipping to the area), and the boxes of
    the window's cells that are inside the area (empty, and no region, when none is)."""
    n_area, n_nodes = len(window.area_cells), len(window.prior_nodes)
    bits = _key_bits(key, n_area + n_nodes + len(window.prior_edges))
    in_area = bits[:n_area].astype(bool)
    explored_nodes = bits[n_area : n_area + n_nodes].astype(bool)
    explored_edges = bits[n_area + n_nodes : n_area + n_nodes + len(window.prior_edges)].astype(
        bool
    )
    cells = [
        (j - 0.5, i - 0.5, j + 0.5, i + 0.5)
        for (i, j), inside in zip(window.area_cells, in_area, strict=True)
        if inside
    ]
    if not cells:
        return None, []
    r = window.r
    priors = [
        _node_box(i, j, r)
        for (i, j), e in zip(window.prior_nodes, explored_nodes, strict=True)
        if e
    ]
    priors += [
        _edge_box(a, b, r)
        for (a, b), e in zip(window.prior_edges, explored_edges, strict=True)
        if e
    ]
    m = 1 if window.dx == window.dy == 0 else window.orientations
    explored = _relevant_boxes(priors, window.new_box, math.hypot(window.dx, window.dy))
    return _Region(window.new_box, explored, window.dx, window.dy, m), cells


@dataclass(frozen=True, slots=True)
class _Region:
    """The centres one step newly detects, per orientation, as the boxes that define them:
    the octagons of ``new`` less those of ``explored`` (:func:`_relevant_boxes`), for a
    ``dx x dy`` object at ``m`` orientations; hashable, so results are cached by it."""

    new: Box
    explored: tuple[Box, ...]
    dx: float
    dy: float
    m: int

    def geometry(self) -> Any:
        """``(m,)`` polygons of the region (:func:`_new_region`)."""
        return _new_region(self.new, self.explored, self.dx, self.dy, self.m)


def _angles(m: int) -> NDArray[np.float64]:
    """The midpoint rule's ``m`` orientations on ``[0, pi)``."""
    return (np.arange(m, dtype=np.float64) + 0.5) * (np.pi / m)


def _octagons(box: Box, dx: float, dy: float, m: int) -> Any:
    """``(m,)`` polygons ``box + O(a)`` at the midpoint rule's orientations."""
    return shapely.polygons(minkowski_octagons(box, dx, dy, _angles(m)))


def _relevant_boxes(boxes: list[Box], new: Box, reach: float) -> tuple[Box, ...]:
    """The explored footprints as far as they matter to the octagons of ``new``: each box
    clipped to ``new`` widened by ``reach`` (the object's diameter, ``2 h``), the boxes held
    inside another dropped, the rest merged (:func:`_merge_boxes`).

    The same set of centres, so the same newly detected region: an object centre ``x`` in
    both ``new + O`` and ``b + O`` has ``x = n + o = p + o'`` with ``n`` in ``new``, ``p`` in
    ``b`` and ``|o - o'| <= 2 h``, so ``p`` lies in ``b`` clipped as above; and a box inside
    another adds nothing to the union. With a wide sensor range most of a window's explored
    footprints overlap the same few cells around the step, and the union of their octagons,
    the costly part of the model, then has a few members instead of dozens (``robosurvey
    mission --range 1m`` on 8 x 8: 9.3 s of planning -> 1.2 s, ``docs/surveying.md``).
    """
    ex0, ey0, ex1, ey1 = new[0] - reach, new[1] - reach, new[2] + reach, new[3] + reach
    clipped = {
        (max(b[0], ex0), max(b[1], ey0), min(b[2], ex1), min(b[3], ey1))
        for b in boxes
        if b[0] <= ex1 and b[2] >= ex0 and b[1] <= ey1 and b[3] >= ey0
    }
    kept = [
        a
        for a in clipped
        if not any(
            b != a and b[0] <= a[0] and b[1] <= a[1] and b[2] >= a[2] and b[3] >= a[3]
            for b in clipped
        )
    ]
    return tuple(sorted(_merge_boxes(sorted(kept))))


@functools.lru_cache(maxsize=1 << 10)
def _new_region(new: Box, explored: tuple[Box, ...], dx: float, dy: float, m: int) -> Any:
    """``(m,)`` per orientation, the centres that the octagon of ``new`` holds and those of
    ``explored`` do not; cached, since with :func:`_relevant_boxes` many patterns share
    their explored neighbourhood (31 distinct ones among 687 patterns in that mission, 91
    among 701 on a 40 x 40 mask with two walls). An entry holds about 1400 vertices at 128
    orientations (some 60 kB), so at most 1024 are kept (about 60 MB)."""
    region = _octagons(new, dx, dy, m)
    if not explored:
        return region
    angles = _angles(m)
    rings = np.stack([minkowski_octagons(b, dx, dy, angles) for b in explored])
    return shapely.difference(region, shapely.union_all(shapely.polygons(rings), axis=0))


@functools.lru_cache(maxsize=1 << 16)
def _pattern_probability(window: _Window, key: tuple[int, ...]) -> float:
    """Mean over orientations of the area (in cell areas) newly detected in one pattern."""
    new, cells = _newly_detected(window, key)
    if new is None:
        return 0.0
    return _mean_area_inside(new, tuple(cells))


@functools.lru_cache(maxsize=1 << 12)
def _mean_area_inside(new: _Region, cells: tuple[Box, ...]) -> float:
    """Mean over orientations of the area of ``new`` inside the union of ``cells``; cached,
    since patterns that differ only far from the step share it."""
    area = shapely.union_all([shapely.box(*cell) for cell in cells])
    return float(np.mean(shapely.area(shapely.intersection(new.geometry(), area))))


@functools.lru_cache(maxsize=1 << 14)
def _pattern_cell_areas(window: _Window, key: tuple[int, ...]) -> NDArray[np.float64]:
    """``(len(window.area_cells),)`` mean over orientations of the area (in cell areas)
    newly detected inside each of the window's cells (0 for cells outside the area)."""
    out = np.zeros(len(window.area_cells))
    new, cells = _newly_detected(window, key)
    if new is None:
        return out
    inside = _key_bits(key, len(window.area_cells))
    region = new.geometry()
    pieces = np.stack([_area_in_box(region, cell) for cell in cells])
    out[np.flatnonzero(inside)] = pieces.mean(axis=1)
    out.setflags(write=False)
    return out


def _area_in_box(region: Any, box: Box) -> NDArray[np.float64]:
    """``(m,)`` area of each orientation's region inside ``box``.

    GEOS's ``clip_by_rect`` is fast but not robust: on a sliver ring that the difference of
    octagons can leave (three distinct points; found on a 6 x 8 mask with a prior, a 1.4 x 0.6
    object and R = 0.3 S) it raises instead of clipping. Only then the regions are cut by the
    full overlay (``intersection``), which gives the same areas up to rounding."""
    try:
        area: NDArray[np.float64] = shapely.area(shapely.clip_by_rect(region, *box))
    except shapely.errors.GEOSException:
        area = shapely.area(shapely.intersection(region, shapely.box(*box)))
    return area


# Canonical offsets (row, col), move arriving from the west, to actual offsets for each move
# direction (drow, dcol): a rotation of the grid taking (0, 1) to the direction.
_ROTATIONS: dict[tuple[int, int], NDArray[np.int64]] = {
    (0, 1): np.array([[1, 0], [0, 1]]),
    (0, -1): np.array([[-1, 0], [0, -1]]),
    (1, 0): np.array([[0, 1], [-1, 0]]),
    (-1, 0): np.array([[0, -1], [1, 0]]),
}


@dataclass(frozen=True, slots=True)
class _Padded:
    """The grid's free mask and the path's first steps, padded and flattened for ``np.take``.

    Cell ``(r, c)`` is at flat index ``(r + pad) * width + c + pad``; the edge planes follow
    each other (horizontal edges first), ``plane`` elements apart.
    """

    pad: int
    width: int
    plane: int
    free: NDArray[np.bool_]
    nodes: NDArray[np.int64]
    edges: NDArray[np.int64]

    @classmethod
    def build(cls, free: NDArray[np.bool_], reached: FirstSteps, pad: int) -> _Padded:
        never = np.iinfo(np.int64).max
        free_p = np.pad(free, pad, constant_values=False)
        edges = np.full((2, *free_p.shape), never, dtype=np.int64)
        h, v = reached.hedges, reached.vedges
        edges[0, pad : pad + h.shape[0], pad : pad + h.shape[1]] = h
        edges[1, pad : pad + v.shape[0], pad : pad + v.shape[1]] = v
        return cls(
            pad=pad,
            width=free_p.shape[1],
            plane=free_p.size,
            free=free_p.ravel(),
            nodes=np.pad(reached.nodes, pad, constant_values=never).ravel(),
            edges=edges.ravel(),
        )


def _pattern_keys(
    window: _Window,
    steps: NDArray[np.int64],
    cells: NDArray[np.int64],
    rotation: NDArray[np.int64],
    padded: _Padded,
) -> NDArray[np.int64]:
    """Pattern bits of steps that share one move direction, packed ``(len(steps), n_words)``.

    Bit ``i`` of a pattern is bit ``i % 63`` of word ``i // 63``; the bits are the window's
    area cells (inside the area), then its prior nodes and prior edges (explored before the
    step), in the order :class:`_Window` lists them.
    """
    w = padded.width
    base = (cells[steps, 0] + padded.pad) * w + cells[steps, 1] + padded.pad
    flat_bits: list[tuple[NDArray[np.bool_] | NDArray[np.int64], NDArray[np.int64], bool]] = []
    if window.area_cells:
        off = np.array(window.area_cells) @ rotation.T
        flat_bits.append((padded.free, off[:, 0] * w + off[:, 1], False))
    if window.prior_nodes:
        off = np.array(window.prior_nodes) @ rotation.T
        flat_bits.append((padded.nodes, off[:, 0] * w + off[:, 1], True))
    if window.prior_edges:
        doubled = np.array(window.prior_edges) @ rotation.T
        vertical = doubled[:, 0] % 2 == 1
        erow = np.where(vertical, (doubled[:, 0] - 1) // 2, doubled[:, 0] // 2)
        ecol = np.where(vertical, doubled[:, 1] // 2, (doubled[:, 1] - 1) // 2)
        flat_bits.append((padded.edges, vertical * padded.plane + erow * w + ecol, True))
    n_bits = sum(len(offsets) for _, offsets, _ in flat_bits)
    words = np.zeros((len(steps), max(1, -(-n_bits // 63))), dtype=np.int64)
    i = 0
    for source, offsets, before_step in flat_bits:
        for offset in offsets:
            values = np.take(source, base + offset)
            bit = values < steps if before_step else values
            words[:, i // 63] |= bit.astype(np.int64) << (i % 63)
            i += 1
    return words


def _key_bits(key: tuple[int, ...], n_bits: int) -> NDArray[np.bool_]:
    """Unpack a pattern key made by :func:`_pattern_keys`."""
    return np.array([(key[i // 63] >> (i % 63)) & 1 for i in range(n_bits)], dtype=bool)


def _unique_rows(words: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Indices of one representative of each distinct row, and each row's group number."""
    if words.shape[1] == 1:
        _, first, inverse = np.unique(words[:, 0], return_index=True, return_inverse=True)
        return first, inverse.ravel()
    order = np.lexsort(words.T[::-1])
    ordered = words[order]
    new_group = np.ones(len(words), dtype=bool)
    new_group[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    inverse = np.empty(len(words), dtype=np.int64)
    inverse[order] = np.cumsum(new_group) - 1
    return order[new_group], inverse


def _already_covered(cells: NDArray[np.int64], reached: FirstSteps, r: float) -> NDArray[np.bool_]:
    """Steps whose whole footprint was explored before them (they detect nothing)."""
    k = np.arange(1, len(cells))
    prev, nxt = cells[:-1], cells[1:]
    low = np.minimum(prev, nxt)
    horizontal = prev[:, 0] == nxt[:, 0]
    edge_first = np.where(
        horizontal,
        reached.hedges[low[:, 0], np.minimum(low[:, 1], reached.hedges.shape[1] - 1)]
        if reached.hedges.size
        else np.iinfo(np.int64).max,
        reached.vedges[np.minimum(low[:, 0], reached.vedges.shape[0] - 1), low[:, 1]]
        if reached.vedges.size
        else np.iinfo(np.int64).max,
    )
    covered = edge_first < k
    if 2 * r >= 1:
        covered |= reached.nodes[nxt[:, 0], nxt[:, 1]] < k
    return np.concatenate([[False], covered])


def detection_probabilities(
    cells: NDArray[np.int64],
    grid: Grid,
    target: Target,
    *,
    sensor_range: float | None = None,
    orientations: int = DEFAULT_ORIENTATIONS,
    from_step: int = 0,
) -> NDArray[np.float64]:
    """Probability that each step of a path is the one that detects the object.

    Parameters
    ----------
    cells
        ``(K, 2)`` path of ``(row, col)`` cells (checked with
        :func:`~robosurvey.coverage.grid.check_cells`).
    grid, target
        The area and the hidden object.
    sensor_range
        R [m]; ``None`` for the paper's R = S / 2.
    orientations
        Number of object orientations averaged (midpoint rule on ``[0, pi)``); an even
        number keeps the result invariant under the grid's rotations.
    from_step
        Compute only the steps from this one on (the entries before are 0). A step's
        probability depends only on the path up to it, so two paths that share their first
        ``from_step`` cells share the probabilities of those steps; each step's value is
        its pattern's, the same bit for bit whichever steps are computed.

    Returns
    -------
    ``(K,)`` probabilities summing to the probability that the path detects the object at all
    (1 for a path that explores every free cell with R >= S / 2).

    Raises
    ------
    ResourceError
        The path and the grid are too big for the memory available or the time limit
        (:func:`~robosurvey.budgets.check_detection`); raised before anything is computed.
    """
    cells = check_cells(cells, grid)
    expect(target, Target, "target")
    check_detection(grid, target, steps=len(cells), sensor_range=sensor_range)
    s = grid.cell_size
    r = sensor_range_of(grid, sensor_range) / s
    dx, dy = target.dx / s, target.dy / s
    reached = first_steps(cells, grid)
    out = np.zeros(len(cells))
    first = _window(True, r, dx, dy, orientations)
    window = _window(False, r, dx, dy, orientations)
    padded = _Padded.build(grid.free_mask(), reached, max(first.reach, window.reach) + 1)
    weights = (
        None
        if grid.is_uniform
        else np.pad(grid.cell_weights(), padded.pad, constant_values=0.0).ravel()
    )
    groups = [(first, np.array([0]), _ROTATIONS[(0, 1)])] if from_step <= 0 else []
    if len(cells) > 1:
        moves = np.diff(cells, axis=0)
        active = ~_already_covered(cells, reached, r)
        active[: max(from_step, 0)] = False
        for direction, rotation in _ROTATIONS.items():
            steps = 1 + np.flatnonzero(
                (moves[:, 0] == direction[0]) & (moves[:, 1] == direction[1])
            )
            steps = steps[active[steps]]
            if steps.size:
                groups.append((window, steps, rotation))
    for win, steps, rotation in groups:
        keys = _pattern_keys(win, steps, cells, rotation, padded)
        representatives, group = _unique_rows(keys)
        patterns = [tuple(int(v) for v in keys[i]) for i in representatives]
        if weights is None:
            values = np.array([_pattern_probability(win, key) for key in patterns])
            out[steps] = values[group]
        else:
            areas = np.stack([_pattern_cell_areas(win, key) for key in patterns])
            out[steps] = _weighted(areas, group, win, steps, cells, rotation, padded, weights)
    if weights is None:
        out /= grid.n_free
    return out


def _weighted(
    areas: NDArray[np.float64],
    group: NDArray[np.int64],
    window: _Window,
    steps: NDArray[np.int64],
    cells: NDArray[np.int64],
    rotation: NDArray[np.int64],
    padded: _Padded,
    weights: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Detection probability of each step: the areas its pattern detects in each window cell
    (``areas[group]``, in cell areas) times the prior weight of those cells."""
    w = padded.width
    base = (cells[steps, 0] + padded.pad) * w + cells[steps, 1] + padded.pad
    off = np.array(window.area_cells) @ rotation.T
    flat = off[:, 0] * w + off[:, 1]
    out = np.empty(len(steps))
    for i in range(0, len(steps), _CHUNK):
        part = slice(i, i + _CHUNK)
        cell_weights = np.take(weights, base[part, None] + flat[None, :])
        out[part] = np.einsum("ij,ij->i", areas[group[part]], cell_weights)
    return out


def detection_cdf(
    cells: NDArray[np.int64],
    grid: Grid,
    target: Target,
    *,
    sensor_range: float | None = None,
    orientations: int = DEFAULT_ORIENTATIONS,
) -> NDArray[np.float64]:
    """Cumulative probability of detection ``CDF(k) = P(detected at or before step k)``.

    ``(K,)``, non-decreasing; see :func:`detection_probabilities` for the parameters.

    Examples
    --------
    A point object on a path that enters each of the 6 cells once is found at each step with
    probability 1/6:

    >>> from robosurvey.coverage.grid import Grid, Target
    >>> grid = Grid(rows=2, cols=3, cell_size=1.0)
    >>> path = [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)]
    >>> detection_cdf(path, grid, Target(dx=0, dy=0)).round(4).tolist()
    [0.1667, 0.3333, 0.5, 0.6667, 0.8333, 1.0]
    """
    return np.cumsum(
        detection_probabilities(
            cells, grid, target, sensor_range=sensor_range, orientations=orientations
        )
    )


def detected_region(
    cells: NDArray[np.int64],
    grid: Grid,
    target: Target,
    step: int,
    angle: float,
    *,
    sensor_range: float | None = None,
) -> list[NDArray[np.float64]]:
    """Centres of objects at ``angle`` already detected by ``step``, inside the area.

    The union of the Minkowski octagons of every node square visited (and edge rectangle
    traversed) up to ``step``, clipped to the area: the region whose area the exact CDF
    integrates. Returns its exterior rings, ``(K, 2)`` arrays in metres.
    """
    cells = check_cells(cells, grid)
    r = sensor_range_of(grid, sensor_range)
    boxes: list[Box] = []
    for k in range(min(step, len(cells) - 1) + 1):
        (r0, c0), (r1, c1) = cells[max(k - 1, 0)], cells[k]
        lo, hi = (min(c0, c1), min(r0, r1)), (max(c0, c1), max(r0, r1))
        s = grid.cell_size
        boxes.append(
            (
                (lo[0] + 0.5) * s - r,
                (lo[1] + 0.5) * s - r,
                (hi[0] + 0.5) * s + r,
                (hi[1] + 0.5) * s + r,
            )
        )
    rings = np.stack(
        [
            minkowski_octagons(b, target.dx, target.dy, np.array([angle]))[0]
            for b in _merge_boxes(boxes)
        ]
    )
    union = shapely.union_all(shapely.polygons(rings))
    area = shapely.union_all(
        [
            shapely.box(
                c * grid.cell_size,
                r_ * grid.cell_size,
                (c + 1) * grid.cell_size,
                (r_ + 1) * grid.cell_size,
            )
            for r_, c in np.argwhere(grid.free_mask()).tolist()
        ]
    )
    clipped = shapely.intersection(union, area)
    parts = getattr(clipped, "geoms", [clipped])
    return [np.asarray(part.exterior.coords) for part in parts if not part.is_empty]
