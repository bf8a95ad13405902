"""Hidden objects against sensor footprints: random objects and separating-axis contact tests.

The object model (``docs/surveying.md``): a ``dx x dy`` rectangle whose centre follows the
grid's prior (uniform inside each free cell, cells weighted by
:meth:`~robosurvey.coverage.grid.Grid.cell_weights`) and whose orientation is uniform in
``[0, pi)``. Two rectangles are disjoint exactly when one of their four side directions
separates them (the separating-axis theorem for convex polygons; Gottschalk, Lin and Manocha
1996), which is how every contact below is decided, with no polygon clipping:

- :func:`objects_meet_boxes`: objects against axis-aligned boxes, the footprints of the
  grid model (node squares and edge rectangles), used by the Monte Carlo check;
- :func:`first_contacts`: objects against square footprints turned with the robot's heading,
  the footprints of a simulated mission.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_objects
from robosurvey.coverage.grid import Grid, Target
from robosurvey.errors import InputError

__all__ = [
    "first_contacts",
    "nearest_points",
    "objects_meet_box",
    "objects_meet_boxes",
    "random_objects",
]


def random_objects(grid: Grid, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
    """``(n, 3)`` objects ``(x [m], y [m], angle [rad])`` drawn from the grid's object model.

    The cell is drawn first (uniformly among the free cells when the grid has no prior, else
    with the probabilities of :meth:`~robosurvey.coverage.grid.Grid.cell_weights`), then the
    position inside it, then the angle in ``[0, pi)``: the same draws, in the same order, for
    the Monte Carlo check and for missions, so a seed fixes both.

    Raises
    ------
    ResourceError
        The objects would not fit in the memory available
        (:func:`~robosurvey.budgets.check_objects`); raised before any is drawn.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
        raise InputError(f"the number of objects must be a whole number >= 0, got {n!r}")
    check_objects(grid, int(n))
    free = np.argwhere(grid.free_mask())
    if grid.is_uniform:
        cells = free[rng.integers(len(free), size=n)]
    else:
        cumulative = np.cumsum(grid.cell_weights()[free[:, 0], free[:, 1]])
        u = rng.random(n) * cumulative[-1]
        cells = free[np.minimum(np.searchsorted(cumulative, u, side="right"), len(free) - 1)]
    xy = (cells[:, ::-1] + rng.random((n, 2))) * grid.cell_size
    return np.column_stack([xy, rng.random(n) * np.pi])


def objects_meet_boxes(
    offsets: NDArray[np.float64],
    angles: NDArray[np.float64],
    target: Target,
    box_half: tuple[float, float],
) -> NDArray[np.bool_]:
    """Separating-axis test of objects against axis-aligned boxes of one size.

    Parameters
    ----------
    offsets
        ``(N, M, 2)`` object centre minus box centre [m], ``M`` boxes per object.
    angles
        ``(N,)`` object orientations [rad].
    target
        The object's sides.
    box_half
        Half sides of the boxes along x and y [m].

    Returns
    -------
    ``(N, M)`` True where object n meets box m (touching counts).
    """
    cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
    c, s = np.abs(cos), np.abs(sin)
    hx, hy = target.dx / 2, target.dy / 2
    bx, by = box_half
    ex, ey = hx * c + hy * s, hx * s + hy * c
    d = offsets
    ok: NDArray[np.bool_] = np.abs(d[..., 0]) <= bx + ex
    ok &= np.abs(d[..., 1]) <= by + ey
    ok &= np.abs(d[..., 0] * cos + d[..., 1] * sin) <= hx + bx * c + by * s
    ok &= np.abs(d[..., 1] * cos - d[..., 0] * sin) <= hy + bx * s + by * c
    return ok


def objects_meet_box(
    centres: NDArray[np.float64],
    angles: NDArray[np.float64],
    target: Target,
    box_centre: tuple[float, float],
    box_half: tuple[float, float],
) -> NDArray[np.bool_]:
    """Whether each object (``(N, 2)`` centres [m], ``(N,)`` angles [rad]) meets one
    axis-aligned box (centre and half sides [m]): :func:`objects_meet_boxes` for one box."""
    d = (np.asarray(centres, dtype=np.float64) - np.asarray(box_centre))[:, None, :]
    hit: NDArray[np.bool_] = objects_meet_boxes(d, np.asarray(angles), target, box_half)[:, 0]
    return hit


def _oriented_hits(
    objects: NDArray[np.float64],
    half: tuple[float, float],
    poses: NDArray[np.float64],
    reach: float,
) -> NDArray[np.bool_]:
    """True where object ``(4, ...)`` meets the footprint square of half-side ``reach``
    centred on pose ``(4, ...)`` and turned with it (separating axes of two rectangles); the
    four rows are x [m], y [m], cos and sin of the angle (:func:`_with_turns`), and the two
    arrays broadcast, element by element."""
    x, y, ca, sa = objects
    px, py, ct, st = poses
    dx, dy = x - px, y - py
    hx, hy = half
    cross_c = np.abs(ca * ct + sa * st)  # |cos(a - t)|
    cross_s = np.abs(sa * ct - ca * st)  # |sin(a - t)|
    # footprint axes
    along = np.abs(dx * ct + dy * st)
    side = np.abs(-dx * st + dy * ct)
    ok: NDArray[np.bool_] = along <= reach + hx * cross_c + hy * cross_s
    ok &= side <= reach + hx * cross_s + hy * cross_c
    # object axes
    u = np.abs(dx * ca + dy * sa)
    v = np.abs(-dx * sa + dy * ca)
    ok &= u <= hx + reach * (cross_c + cross_s)
    ok &= v <= hy + reach * (cross_s + cross_c)
    return ok


def _with_turns(xya: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(N, 3)`` rows (x, y, angle [rad]) as ``(4, N)`` rows x, y, cos, sin, for
    :func:`_oriented_hits`."""
    return np.stack([xya[:, 0], xya[:, 1], np.cos(xya[:, 2]), np.sin(xya[:, 2])])


_PAIRS = 1 << 12
"""Object-pose pairs tested at a time by :func:`first_contacts`: few enough that the test's
temporaries stay in the processor's cache (2.3x faster than 2**18 at a time, measured with
``benchmarks/mission.py``'s 8 x 8 detection)."""


def first_contacts(
    objects: NDArray[np.float64],
    target: Target,
    poses: NDArray[np.float64],
    reach: float,
    cell: float,
) -> NDArray[np.int64]:
    """Index of the first pose whose footprint meets each object, -1 if none.

    Objects are ``(N, 3)`` (x, y, angle); poses ``(M, 3)`` (x, y, heading); each footprint is
    the square of half side ``reach`` [m] centred on the pose and turned with its heading.
    Poses and objects are binned by cells of side ``cell``; an object can meet a footprint
    only if their centres are within ``reach sqrt 2`` plus the object's circumradius, so each
    object is tested only against the poses of the bins within that distance of its own
    (:func:`_near_poses`, a sorted index of the poses' bins): an object costs what the poses
    near it cost, however many poses lie elsewhere. The result is that of testing every pair.
    """
    out = np.full(len(objects), -1, dtype=np.int64)
    if len(objects) == 0 or len(poses) == 0:
        return out
    half = (target.dx / 2, target.dy / 2)
    near = reach * math.sqrt(2) + target.circumradius
    span = math.ceil(near / cell)
    order, starts, stops = _near_poses(
        np.floor(poses[:, :2] / cell).astype(np.int64),
        np.floor(objects[:, :2] / cell).astype(np.int64),
        span,
    )
    lengths = stops - starts
    turned_objects, turned_poses = _with_turns(objects), _with_turns(poses)
    before = np.concatenate([[0], np.cumsum(lengths.sum(axis=1))])  # pairs before each object
    a = 0
    while a < len(objects):  # objects a batch at a time, at most _PAIRS pairs (or one object)
        b = max(a + 1, int(np.searchsorted(before, before[a] + _PAIRS, side="right")) - 1)
        b = min(b, len(objects))
        pose = order[_ranges(starts[a:b].ravel(), lengths[a:b].ravel())]
        counts = before[a + 1 : b + 1] - before[a:b]
        hit = _oriented_hits(
            np.repeat(turned_objects[:, a:b], counts, axis=1), half, turned_poses[:, pose], reach
        )
        some = np.flatnonzero(counts)  # objects with poses near them; pairs grouped by object
        if some.size:
            candidates = np.where(hit, pose, len(poses))
            first = np.minimum.reduceat(candidates, (before[a:b] - before[a])[some])
            out[a + some] = np.where(first < len(poses), first, -1)
        a = b
    return out


def _near_poses(
    pose_bins: NDArray[np.int64], bins: NDArray[np.int64], span: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """The poses whose bin (``(M, 2)`` ``pose_bins``) is within ``span`` of each of the
    ``(N, 2)`` ``bins`` along both axes: ``order[starts[n, r]:stops[n, r]]`` over the
    ``2 span + 1`` rows ``r`` are those of bin n.

    The bins are numbered row by row with room for ``span`` on every side, so the bins of
    one row within ``span`` of a bin have consecutive numbers: the poses sorted by bin
    number (``order``) give them as one slice per row, two binary searches each.
    """
    both = np.concatenate([pose_bins, bins])
    low = both.min(axis=0) - span
    width = int(both[:, 1].max() - low[1]) + span + 1
    pose_keys = (pose_bins[:, 0] - low[0]) * width + (pose_bins[:, 1] - low[1])
    order = np.argsort(pose_keys, kind="stable")
    sorted_keys = pose_keys[order]
    rows = np.arange(-span, span + 1)
    firsts = (bins[:, :1] + rows - low[0]) * width + (bins[:, 1:] - span - low[1])
    starts = np.searchsorted(sorted_keys, firsts, side="left")
    stops = np.searchsorted(sorted_keys, firsts + 2 * span, side="right")
    return order, starts, stops


def _ranges(starts: NDArray[np.intp], lengths: NDArray[np.intp]) -> NDArray[np.intp]:
    """``concatenate([arange(s, s + n) for s, n in zip(starts, lengths)])``, without a loop."""
    ends = np.cumsum(lengths)
    steps: NDArray[np.intp] = np.arange(int(ends[-1]) if len(ends) else 0) + np.repeat(
        starts - (ends - lengths), lengths
    )
    return steps


def nearest_points(
    objects: NDArray[np.float64], target: Target, positions: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The point of each object (x, y, angle) nearest to the matching position ``(N, 2)``."""
    c, s = np.cos(objects[:, 2]), np.sin(objects[:, 2])
    d = positions - objects[:, :2]
    local = np.stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c], axis=1)
    local = np.clip(local, [-target.dx / 2, -target.dy / 2], [target.dx / 2, target.dy / 2])
    return objects[:, :2] + np.stack(
        [local[:, 0] * c - local[:, 1] * s, local[:, 0] * s + local[:, 1] * c], axis=1
    )
