"""The planners' targets (issues 10 and 12): quality against the exact optimum and against the
planner of commit 41bc3ef, speed and memory on 1000 x 1000, turn points.

Quality rows hold one value (the exact expected detection step is deterministic); timing rows
five runs, each against a reference measured in the same run.

- within 1 % of the exact optimum on every grid 4x4 .. 5x6 and object 0.25x0.25 .. 1x1, corner
  start (the optima: ``tests/data/optimum_small_grids.csv``, recomputed by ``optimum.py``);
- on 8x8 .. 64x64 at least 3 % below the planner of 41bc3ef for 0.5x0.5 objects and larger,
  and never above it (its numbers frozen below: its paths, scored by the same exact model,
  which gives the numbers of 41bc3ef bit for bit on grids without a prior);
- 1000 x 1000 open under 2 s and at most 10x the lawn mower; with obstacles and a prior under
  5 s; peak memory at most 64 bytes per cell;
- the lawn mower on 1000 x 1000 fields cut into many pieces (a checker, posts, a comb of
  ditches, a comb of one-cell teeth) under 5 s and at most 64 bytes per cell, its paths the
  ones pinned before its speed-ups;
- flood fill's E[T] on smaller fields with ponds at most 0.5 % above that of commit fe5dddd
  (before its fast transfers; frozen below);
- ``plan --format turns`` for a 1000 x 1000 lawn mower: at most 2x a C++ planner measured side
  by side. No C++ coverage planner installs here from PyPI: ``fields2cover`` 2.1.0 ships only
  a source archive whose build needs TinyXML2, GDAL, Eigen and GEOS (Debian has them) and the
  C++ OR-Tools, steering_functions and matplot++, which its CMake fetches from the network at
  build time (not reachable here). The row gives the absolute time, against the issue's
  0.004 s for the peer.

The "never worse than the lawn mower or flood fill on any grid 3x3 .. 64x64" target is
``planner_sweep.py`` (its full run takes long: give it ``3 64``).

Run: ``.venv/bin/python benchmarks/planners.py``
"""

from __future__ import annotations

import csv
import hashlib
from pathlib import Path

import numpy as np
import polars as pl

from _bench import Row, Target, main, peak_rss_mib, timed
from robosurvey.coverage.blocks import BLOCK, CENTRE, block_model
from robosurvey.coverage.bounds import detection_time_bound, piece_areas, revisit_charged_bound
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.grid import Target as ObjectSize
from robosurvey.coverage.planners import PLANNERS, plan, plan_turns
from robosurvey.coverage.planners.defer import _Walked, walk_through
from robosurvey.coverage.planners.improve import THOROUGH_BEAM
from robosurvey.coverage.planners.probabilistic import strip_layout
from robosurvey.coverage.planners.registry import PlanRequest
from robosurvey.coverage.planners.scoring import ExpectedTime, expected_time
from robosurvey.coverage.planners.walks import components
from robosurvey.coverage.walksearch import WalkProblem, search_walks
from robosurvey.io.paths import path_to_csv

# E[T] [steps] of the probabilistic planner of commit 41bc3ef, corner start, R = S / 2, by the
# exact model: (side, dx, dy) in cells -> expected detection step
BEFORE = {
    (8, 0.0, 0.0): 31.5,
    (8, 0.25, 0.25): 28.14557987189192,
    (8, 0.5, 0.25): 25.882879424994027,
    (8, 0.5, 0.5): 23.66451346093385,
    (8, 0.9, 0.4): 21.06960898825242,
    (8, 1.0, 1.0): 17.465030383090138,
    (16, 0.0, 0.0): 127.5,
    (16, 0.25, 0.25): 111.27180317738448,
    (16, 0.5, 0.25): 101.66600838687768,
    (16, 0.5, 0.5): 92.16265528316049,
    (16, 0.9, 0.4): 80.88507463979953,
    (16, 1.0, 1.0): 67.87020243271708,
    (32, 0.0, 0.0): 511.5,
    (32, 0.25, 0.25): 438.99136369968204,
    (32, 0.5, 0.25): 399.4052926037127,
    (32, 0.5, 0.5): 360.0355091725522,
    (32, 0.9, 0.4): 313.0324229946933,
    (32, 1.0, 1.0): 264.6166780517814,
    (64, 0.0, 0.0): 2047.5,
    (64, 0.25, 0.25): 1740.2072933200734,
    (64, 0.5, 0.25): 1579.5350293550437,
    (64, 0.5, 0.5): 1419.3053850986164,
    (64, 0.9, 0.4): 1227.4965342789828,
    (64, 1.0, 1.0): 1042.0718620840078,
    # objects larger than a cell, still within the block table (R + half diagonal = 1.35 and
    # 1.26 cells, at most 1.5)
    (32, 1.2, 1.2): 258.6743670541665,
    (32, 1.4, 0.6): 273.0814408915342,
    (64, 1.2, 1.2): 1030.0083873684373,
    (64, 1.4, 0.6): 1078.5841066245835,
}

OPTIMA = Path(__file__).resolve().parent.parent / "tests" / "data" / "optimum_small_grids.csv"


def expected_steps(cells: np.ndarray, grid: Grid, target: ObjectSize) -> float:
    p = detection_probabilities(cells, grid, target)
    return float(np.dot(np.arange(len(p)), p) / p.sum())


def quality_rows() -> list[Row]:
    out = []
    lines = [line for line in OPTIMA.read_text().splitlines() if not line.startswith("#")]
    for r in csv.DictReader(lines):
        rows, cols, dx, dy = int(r["rows"]), int(r["cols"]), float(r["dx"]), float(r["dy"])
        grid, target = Grid(rows=rows, cols=cols, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
        for label, beam in ((f"beam {THOROUGH_BEAM}", THOROUGH_BEAM), ("default", None)):
            value = expected_steps(plan("probabilistic", grid, target, beam=beam), grid, target)
            out.append(
                Row.once(
                    f"E[T] probabilistic ({label}) {rows}x{cols}, object {dx:g}x{dy:g}",
                    "steps",
                    value,
                    "exact optimum",
                    float(r["optimum"]),
                    targets=(Target(on="ratio", at_most=1.01),),
                )
            )
    for (side, dx, dy), before in BEFORE.items():
        grid, target = Grid(rows=side, cols=side, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
        value = expected_steps(plan("probabilistic", grid, target), grid, target)
        big = dx * dy >= 0.25
        out.append(
            Row.once(
                f"E[T] probabilistic {side}x{side}, object {dx:g}x{dy:g}",
                "steps",
                value,
                "planner of 41bc3ef",
                before,
                targets=(Target(on="ratio", at_most=0.97 if big else 1.0),),
            )
        )
    return out


def spacing_rows() -> list[Row]:
    """E[T] of the layout with strips four apart first against strips two apart, and the
    planner's time on 64 x 64 (both spacings and every other candidate scored)."""
    out = []
    for side in (32, 64):
        grid = Grid(rows=side, cols=side, cell_size=1.0)
        for dx, dy in ((0.5, 0.5), (0.9, 0.4), (1.0, 1.0)):
            target = ObjectSize(dx=dx, dy=dy)
            e = {
                k: expected_steps(
                    strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=k),
                    grid,
                    target,
                )
                for k in (2, 4)
            }
            out.append(
                Row.once(
                    f"E[T] strips four apart first, {side}x{side}, object {dx:g}x{dy:g}",
                    "steps",
                    e[4],
                    "strips two apart first",
                    e[2],
                )
            )
    grid = Grid(rows=64, cols=64, cell_size=1.0)
    for dx, dy in ((0.5, 0.5), (1.0, 1.0)):
        target = ObjectSize(dx=dx, dy=dy)
        out.append(
            timed(
                f"plan probabilistic 64x64, object {dx:g}x{dy:g}",
                lambda target=target: plan("probabilistic", grid, target),
                "plan lawnmower 64x64",
                lambda target=target: plan("lawnmower", grid, target),
            )
        )
    return out


def try_rows() -> list[Row]:
    """One try of ``left_for_the_end`` on 64 x 64 (0.5 x 0.5 objects; the set tried first, the
    walk's last dead end), rebuilt and scored from where it leaves the walk against rebuilt
    and scored whole (the planner's way before; CPU seconds, one thread). Measured on the
    loaded 2-core machine (2026-12-15): 0.0017 / 0.0018 s against 0.0048 / 0.0050 s best /
    median, 2.8x (the rest is the walk's and the score's fixed cost); the planner on 64 x 64
    1.17 / 1.24 s CPU before, 0.69 / 0.73 s after, the checker of one-cell holes 15.0 /
    16.7 s before, 11.1 / 11.6 s after (``docs/surveying.md``). After the one-goal
    transfers and the walks' cheaper setup (later the same day): 0.0014 / 0.0015 s against
    0.0034 / 0.0034 s (``docs/speed.md``)."""
    grid, target = Grid(rows=64, cols=64, cell_size=1.0), ObjectSize(dx=0.5, dy=0.5)
    request = PlanRequest(grid=grid, target=target, sensor_range=0.5, start=(0, 0))
    free = grid.free_mask()
    walk = plan("probabilistic", grid, target)
    score = ExpectedTime(request)
    current = _Walked(walk, score(walk), free)
    q = max(q for q in range(1, len(current.order) - 1) if not current.new[current.steps[q] + 1])
    x = current.order[q]
    blocked = free.copy()
    blocked[x] = False
    rest = [cell for cell in current.order if cell != x]

    def incremental() -> float:
        rebuilt, shared = current.rebuilt_to(q)
        cells = walk_through(rest[q:], blocked, walked=rebuilt[:shared])
        trial = np.concatenate([cells, walk_through([tuple(cells[-1]), x], free)[1:]])
        return score.changed(trial, rebuilt, shared)

    def whole() -> float:
        cells = walk_through(rest, blocked)
        return expected_time(
            np.concatenate([cells, walk_through([tuple(cells[-1]), x], free)[1:]]), request
        )

    assert incremental() == whole()
    return [
        timed(
            "a try of left_for_the_end 64x64, from where it leaves the walk (CPU, one thread)",
            incremental,
            "the same try rebuilt and scored whole",
            whole,
            clock="cpu",
        )
    ]


def bound_rows() -> list[Row]:
    """Lower bounds on E[T] (``coverage/bounds.py``) against the 3 % target where it is
    missed (32 x 32 and 64 x 64, 0.5 x 0.5 and 0.9 x 0.4 objects; 1 x 1 and larger span a cell,
    for which the bound is loose): a ratio above 1 puts the target out of reach of every walk
    of that kind."""
    out = []
    for (side, dx, dy), before in BEFORE.items():
        if side < 32 or (dx, dy) not in ((0.5, 0.5), (0.9, 0.4)):
            continue
        grid, target = Grid(rows=side, cols=side, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
        bound = detection_time_bound(grid, target)
        for kind, value in (
            ("entering each cell once", bound.once),
            ("any, revisits free", bound.any_walk),
            ("any, revisits charged", revisit_charged_bound(grid, target)),
        ):
            out.append(
                Row.once(
                    f"lower bound on E[T], walks {kind}, {side}x{side}, object {dx:g}x{dy:g}",
                    "steps",
                    value,
                    "3 % below 41bc3ef",
                    0.97 * before,
                )
            )
    for dx, dy in ((0.5, 0.5), (0.9, 0.4)):
        least, strips = relaxed_schedule(ObjectSize(dx=dx, dy=dy))
        needed = 0.97 * BEFORE[64, dx, dy] / 64**2
        for reference, value in (
            ("strips two apart", strips),
            ("3 % below 41bc3ef, 64x64", needed),
        ):
            out.append(
                Row.once(
                    f"counting relaxation, E[T] per cell, open plane, object {dx:g}x{dy:g}",
                    "cells",
                    least,
                    reference,
                    value,
                    note=""
                    if value == strips or dx != 0.5
                    else "a ratio below 1 against the target: this relaxation cannot rule it out",
                )
            )
    return out


MISSED = ((32, 0.5, 0.5), (64, 0.5, 0.5), (64, 0.9, 0.4))
"""(side, dx, dy) of the open squares where the 3 % target is missed (:func:`phase_rows`)."""


def phase_rows() -> list[Row]:
    """Where the planner's E[T] goes where the 3 % target is missed (:data:`MISSED`), by the
    exact block model, each of the walk's steps by the cell it enters: a first visit to an
    inner cell of the first phase's strips (the rows, or columns, of the walk's first inner
    cell's parity), to another inner cell (the joins of the first phase and the strips
    between), to the border ring, or a move through an explored cell.

    - detection per step of each kind (probability x free cells: cells' worth a step), against
      the most one step can detect far from the border, ``a0 + 3 b + 2 c``
      (:func:`cell_types`: a cell entered from an explored one with three unexplored
      neighbours carries its own pieces, three edges and at most two squares);
    - what the moves through explored cells cost (each delays every later detection by one
      step, so it adds exactly the probability still undetected before it), and the walk's
      E[T] with all of them free, against the target: above it, the walk's order of first
      visits cannot reach the target however it is joined.

    The note of each kind gives its share of the mass and of E[T] (``sum over its steps of the
    probability undetected before the step``)."""
    out = []
    for side, dx, dy in MISSED:
        grid, target = Grid(rows=side, cols=side, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
        walk = plan("probabilistic", grid, target)
        p = block_model(grid, target).probabilities(walk)
        before = np.concatenate([[1.0], 1.0 - np.cumsum(p)[:-1]])  # undetected before each
        cost = float(before[1:].sum())  # E[T] as expected_steps gives it (p sums to 1)
        flat = walk[:, 0] * side + walk[:, 1]
        first = np.zeros(len(walk), dtype=bool)
        first[np.unique(flat, return_index=True)[1]] = True
        inner = np.flatnonzero(first & (walk.min(axis=1) > 0) & (walk.max(axis=1) < side - 1))
        a, b = walk[inner[0]], walk[inner[1]]
        axis = 0 if a[0] == b[0] else 1  # the first strip runs along a row (0) or column
        on_strips = walk[:, axis] % 2 == a[axis] % 2
        ring = (walk.min(axis=1) == 0) | (walk.max(axis=1) == side - 1)
        kinds = {
            "phase one (inner strips)": first & ~ring & on_strips,
            "border ring": first & ring,
            "other inner cells (joins, strips between)": first & ~ring & ~on_strips,
        }
        a0, b_, c = cell_types(target)
        most = a0 + 3 * b_ + 2 * c
        case = f"{side}x{side}, object {dx:g}x{dy:g}"
        for kind, steps in kinds.items():
            steps[0] = False  # the start detects nothing by moving
            rate = float(p[steps].sum()) * grid.n_free / int(steps.sum())
            share = float(before[steps].sum()) / cost
            out.append(
                Row.once(
                    f"detection per step, {kind}, {case}",
                    "cells",
                    rate,
                    "most one step detects (a0 + 3b + 2c)",
                    most,
                    note=f"{int(steps.sum())} steps, {100 * float(p[steps].sum()):.1f} % of the "
                    f"mass, {100 * share:.1f} % of E[T]",
                )
            )
        through = ~first
        spent = float(before[through].sum())
        needed = 0.97 * BEFORE[side, dx, dy]
        out.append(
            Row.once(
                f"E[T] of the moves through explored cells, {case}",
                "steps",
                spent,
                "E[T] above the 3 % target",
                cost - needed,
                note=f"{int(through.sum())} moves",
            )
        )
        out.append(
            Row.once(
                f"E[T] with every move through explored cells free, {case}",
                "steps",
                cost - spent,
                "3 % below 41bc3ef",
                needed,
                note="above the target: no joining of this walk's first visits reaches it"
                if cost - spent > needed
                else "below the target: fewer moves through explored cells could reach it",
            )
        )
    return out


TORUS = (4, 6)
"""Rows and columns of the torus of :func:`torus_rows` (24 cells: both optima in about a
minute; a 4 x 8 torus takes 375 s for the paths entering each cell once alone)."""


def torus_problem(rows: int, cols: int, target: ObjectSize) -> WalkProblem:
    """The walk search over a ``rows x cols`` torus (each side wraps round to the other), R =
    S / 2, no prior: every cell is as far from a border as a cell can be, so what revisits
    buy there is not a border effect. The block table is the grid's (it depends on the object
    and R alone); each cell's 3 x 3 block and 4-neighbours are taken modulo the sides."""
    table = block_model(Grid(rows=3, cols=3, cell_size=1.0), target).table
    r, c = np.divmod(np.arange(rows * cols), cols)

    def index(dr: int, dc: int) -> np.ndarray:
        return ((r + dr) % rows) * cols + (c + dc) % cols

    return WalkProblem(
        neighbours=np.stack([index(*d) for d in ((0, 1), (1, 0), (0, -1), (-1, 0))], axis=1),
        xs_weight=np.full(rows * cols, 1 / (rows * cols)),
        xs_cells=np.stack([index(*d) for d in BLOCK], axis=1),
        xs_base=np.zeros(rows * cols, dtype=np.int64),
        table=table,
    )


def torus_rows() -> list[Row]:
    """The exact optimum over all walks against that over paths entering each cell once, on
    the :data:`TORUS` torus, from cell 0 (every cell alike): whether walks through explored
    cells gain far from any border (the 3 % target on 64 x 64 needs 1.3 % below the best path
    entering each cell once)."""
    out: list[Row] = []
    for dx, dy in ((0.5, 0.5), (0.9, 0.4)):
        problem = torus_problem(*TORUS, ObjectSize(dx=dx, dy=dy))
        start = np.zeros(1, dtype=np.int64)
        once = search_walks(problem, start, revisits=False)
        assert once is not None and once.exact
        walks = search_walks(problem, start, upper_bound=once.cost)
        assert walks is not None and walks.exact
        out.append(
            Row.once(
                f"exact optimum, any walk, {TORUS[0]}x{TORUS[1]} torus, object {dx:g}x{dy:g}",
                "steps",
                walks.cost,
                "exact optimum, paths entering each cell once",
                once.cost,
                note=f"{len(walks.walk) - len(walks.order)} moves through explored cells",
            )
        )
    return out


def cell_types(target: ObjectSize) -> tuple[float, float, float]:
    """Far from the border, with the block model's pieces (``coverage/bounds.py``): a cell's
    own pieces ``a0``, one edge's ``b`` (both cells' pieces on it) and one 2 x 2 square's
    ``c``, in cells' worth (``a0 + 2 b + c = 1``: a cell has two edges and one square)."""
    grid = Grid(rows=3, cols=3, cell_size=1.0)
    area = piece_areas(block_model(grid, target).table)
    neighbours = [k for k in range(9) if k != CENTRE]
    sides = sum(area[1 << i] for i, k in enumerate(neighbours) if 0 in BLOCK[k])
    return float(area[0]), float(sides / 2), float(1.0 - area[0] - sides)


def relaxed_schedule(target: ObjectSize, step: float = 1e-3) -> tuple[float, float]:
    """The least E[T] per cell on the open plane (continuum) of the *counting relaxation*
    found by a scan, and that of strips two apart in the same model.

    A cell entered with u neighbours not seen before carries its own pieces, the u edges to
    them and the squares it is the first to enter: u = 3 (entered from a seen cell) at most
    2 squares, u = 2 at most 1, u = 1 none; u = 0 (isolated) carries only its own pieces and
    costs a revisit after it (two steps). Every edge is carried once (3 x3 + 2 x2 + x1 = 2
    per cell, x_u the fraction of cells of each kind) and every square once; with the
    fractions fixed the best order is Smith's rule (most worth per step first). Every walk is
    such a schedule, so the relaxation's minimum bounds every walk far from the border; each
    point of the scan over (x3, x2) is a feasible schedule, so the least found is an upper end
    of that minimum: how far this relaxation can fall below strips (x3 = x1 = 1/2)."""
    a0, b, c = cell_types(target)
    x3, x2 = (g.ravel() for g in np.mgrid[0.5 : 2 / 3 + step : step, 0:1:step])
    x1 = 2 - 3 * x3 - 2 * x2
    x0 = 2 * x3 + x2 - 1  # >= 0 is also what carrying every square needs
    ok = (x1 >= -1e-12) & (x0 >= -1e-12)
    cost = _schedule(a0, b, c, x3[ok], x2[ok], np.maximum(x1[ok], 0), np.maximum(x0[ok], 0))
    half = np.array([0.5])
    strips = _schedule(a0, b, c, half, 0 * half, half, 0 * half)
    return float(cost.min()), float(strips[0])


def _schedule(a0: float, b: float, c: float, *x: np.ndarray) -> np.ndarray:
    """E[T] per cell of the relaxation's schedules with fractions ``x3, x2, x1, x0`` of each
    kind, squares to the cells with three fresh edges first, in Smith's order."""
    x3, x2, x1, x0 = x
    q3 = np.minimum(2 * x3, 1.0)
    mass = np.stack(
        [x3 * (a0 + 3 * b) + c * q3, x2 * (a0 + 2 * b) + c * (1 - q3), x1 * (a0 + b), x0 * a0],
        axis=1,
    )
    duration = np.stack([x3, x2, x1, 2 * x0], axis=1)
    density = np.where(duration > 0, mass / np.where(duration > 0, duration, 1.0), -1.0)
    order = np.argsort(-density, axis=1)
    mass, duration = (np.take_along_axis(v, order, axis=1) for v in (mass, duration))
    before = mass.sum(axis=1, keepdims=True) - np.cumsum(mass, axis=1) + mass
    result: np.ndarray = (duration * (before - mass / 2)).sum(axis=1)
    return result


def field_with_ponds(side: int) -> Grid:
    """A side x side field with 25 round ponds and a prior rising 10-fold across it, keeping
    the largest 4-connected part of the free cells."""
    rng = np.random.default_rng(3)
    r, c = np.mgrid[0:side, 0:side]
    free = np.ones((side, side), dtype=bool)
    for _ in range(25):
        cy, cx = rng.integers(side, size=2)
        radius = rng.integers(side // 100, side // 25)
        free &= (r - cy) ** 2 + (c - cx) ** 2 > radius**2
    kept = np.zeros_like(free)
    for row, a, b in components(free)[0]:
        kept[row, a : b + 1] = True
    prior = 1.0 + 9.0 * c / side
    return Grid(rows=side, cols=side, cell_size=0.3, free=kept, prior=prior)


PONDS_CODE = (
    "from planners import field_with_ponds, target_cells\n"
    "from robosurvey.coverage.planners import plan\n"
    "cells = plan({name!r}, field_with_ponds(1000), target_cells())"
)
"""Run in a fresh interpreter by :func:`peak_rss_mib` (the benchmarks folder is on its path)."""


def target_cells() -> ObjectSize:
    return ObjectSize.in_cells(0.5, 0.25, cell_size=0.3)


def memory_row(name: str, code: str, steps: int, *, note: str) -> Row:
    """Peak memory of running ``code`` (five fresh interpreters) on a 1000 x 1000 field, in
    bytes a cell, against its path of ``steps`` cells (K x 2 int64) and the 64-byte target."""
    memory = [peak_rss_mib(code) for _ in range(5)]
    return Row(
        name=name,
        unit="bytes/cell",
        figures=tuple(m * 2**20 / 1e6 for m in memory),
        reference="its path (K x 2 int64)",
        references=(steps * 16 / 1e6,) * len(memory),
        targets=(Target(on="figure", at_most=64.0),),
        note=note,
    )


def speed_rows() -> list[Row]:
    target = target_cells()
    big = Grid(rows=1000, cols=1000, cell_size=0.3)
    ponds = field_with_ponds(1000)
    memory = [
        peak_rss_mib(
            "from robosurvey.coverage.grid import Grid\n"
            "from robosurvey.coverage.planners import plan\n"
            "cells = plan('probabilistic', Grid(rows=1000, cols=1000, cell_size=0.3))"
        )
        for _ in range(5)
    ]
    path_mib = 1_001_000 * 16 / 2**20
    out = [
        timed(
            "plan probabilistic 1000x1000 open",
            lambda: plan("probabilistic", big, target),
            "plan lawnmower 1000x1000 open",
            lambda: plan("lawnmower", big, target),
            targets=(Target(on="figure", at_most=2.0), Target(on="ratio", at_most=10.0)),
        ),
        Row(
            name="peak memory, plan probabilistic 1000x1000",
            unit="bytes/cell",
            figures=tuple(m * 2**20 / 1e6 for m in memory),
            reference="its path (1,001,000 x 2 int64)",
            references=(path_mib * 2**20 / 1e6,) * len(memory),
            targets=(Target(on="figure", at_most=64.0),),
            note="peak resident memory over the imports, in a fresh interpreter",
        ),
    ]
    # every planner on a 1000 x 1000 field with obstacles and a prior: time and memory
    for name in PLANNERS:
        out.append(
            timed(
                f"plan {name} 1000x1000, 25 ponds ({ponds.n_free} free), prior",
                lambda name=name: plan(name, ponds, target),
                "plan lawnmower, same field",
                lambda: plan("lawnmower", ponds, target),
                targets=(Target(on="figure", at_most=5.0),),
            )
        )
        out.append(
            memory_row(
                f"peak memory, plan {name} 1000x1000, 25 ponds, prior",
                PONDS_CODE.format(name=name),
                len(plan(name, ponds, target)),
                note="peak resident memory over the imports (the field built in the run), in "
                "a fresh interpreter",
            )
        )
    lawn = plan("lawnmower", big, target)
    metric = world_from_cells(lawn, big)
    plain = {"step": np.arange(len(lawn)), "row": lawn[:, 0], "col": lawn[:, 1]}
    out.append(
        timed(
            "path_to_csv, 1,000,000 cells (plan --out path.csv)",
            lambda: path_to_csv(lawn, big),
            "polars write_csv of the same five columns",
            lambda: pl.DataFrame(plain | {"x_m": metric[:, 0], "y_m": metric[:, 1]}).write_csv(),
            note="before: 10.5 s best, 11.7 s median (Python string formatting, same machine)",
        )
    )
    out.append(
        timed(
            "plan_turns lawnmower 1000x1000 (2000 turn points)",
            lambda: plan_turns("lawnmower", big, target),
            "plan lawnmower 1000x1000 (1,000,000 cells)",
            lambda: plan("lawnmower", big, target),
            targets=(Target(on="figure", at_most=0.008),),
            note="target: 2x the issue's 0.004 s for a C++ planner (fields2cover does not "
            "install here; see the script's docstring)",
        )
    )
    return out


def fragmented(kind: str, side: int) -> Grid:
    """A side x side field cut into many pieces, its free cells 4-connected: ``"checker"``
    (every cell at an odd row and an odd column blocked), ``"posts"`` (one-cell posts every
    third row and column: an orchard, a solar farm), ``"ditches"`` (one-cell-wide ditches
    every tenth column from the top edge to one row short of the bottom: a comb of wide
    teeth), ``"comb"`` (the same every second column: teeth one cell wide)."""
    free = np.ones((side, side), dtype=bool)
    if kind == "checker":
        free[1::2, 1::2] = False
    elif kind == "posts":
        free[1::3, 1::3] = False
    elif kind == "ditches":
        free[:-1, 9::10] = False
    elif kind == "comb":
        free[1:, 1::2] = False
    else:
        raise ValueError(f"unknown kind {kind!r}")
    return Grid(rows=side, cols=side, cell_size=0.3, free=free)


# the lawn mower on fragmented(kind, 1000) before its speed-ups on such masks (one run each,
# same machine, load about 3): seconds, and the first 16 hex digits of the SHA-256 of its path
# (little-endian int64), which the speed-ups keep
FRAGMENTED_BEFORE = {
    "checker": (154.1, "15ea9dc38b606428"),
    "posts": (32.9, "4b730bb40a925f72"),
    "ditches": (10.2, "d18e9b701b50e401"),
    "comb": (61.0, "d88582d5ce7a2213"),
}
FRAGMENTED_CODE = (
    "from planners import fragmented\n"
    "from robosurvey.coverage.planners import plan\n"
    "cells = plan('lawnmower', fragmented({kind!r}, 1000))"
)


def fragmented_rows() -> list[Row]:
    """The lawn mower on 1000 x 1000 fields cut into many pieces: time against the lawn mower
    on the open 1000 x 1000 grid (issue 10: under 5 s with obstacles) and peak memory
    (at most 64 bytes per cell), with whether the path is still the one pinned before."""
    big = Grid(rows=1000, cols=1000, cell_size=0.3)
    out = []
    for kind, (before, digest) in FRAGMENTED_BEFORE.items():
        grid = fragmented(kind, 1000)
        path = plan("lawnmower", grid)
        same = hashlib.sha256(path.astype("<i8").tobytes()).hexdigest()[:16] == digest
        out.append(
            timed(
                f"plan lawnmower 1000x1000 {kind} ({grid.n_free} free, {len(path)} steps)",
                lambda grid=grid: plan("lawnmower", grid),
                "plan lawnmower 1000x1000 open",
                lambda: plan("lawnmower", big),
                targets=(Target(on="figure", at_most=5.0),),
                note=f"before: {before} s (one run); path {'the same as' if same else 'NOT'} "
                f"the one pinned before ({digest})",
            )
        )
        out.append(
            memory_row(
                f"peak memory, plan lawnmower 1000x1000 {kind}",
                FRAGMENTED_CODE.format(kind=kind),
                len(path),
                note="peak resident memory over the imports, in a fresh interpreter",
            )
        )
    return out


# E[T] [steps] of flood fill on field_with_ponds(side) at commit fe5dddd (before its fast
# transfers), object target_cells(), R = S / 2, by the exact model: (side, start) -> steps
FLOODFILL_BEFORE = {
    (100, "first free cell"): 5265.39920146355,
    (100, "middle free cell"): 5332.565221038577,
    (100, "free cell a third in"): 5308.47965365709,
    (150, "first free cell"): 12144.47123153962,
    (150, "middle free cell"): 12097.969685104119,
    (150, "free cell a third in"): 12310.539032511117,
    (200, "first free cell"): 21468.797465622876,
    (200, "middle free cell"): 21462.385559225288,
    (200, "free cell a third in"): 21664.343540622544,
}
FLOODFILL_AT_MOST = 1.005
"""Flood fill's E[T] on masks may be at most this fraction of its E[T] before its fast
transfers (their tie rule moves it both ways; issue 10 asks for no worse than a fraction of a
percent)."""


def floodfill_rows() -> list[Row]:
    """Flood fill's E[T] on smaller fields with ponds, from three starts (the free cells in
    row-major order: the first, the one a third in, the middle one), against commit fe5dddd."""
    out = []
    target = target_cells()
    for side in sorted({side for side, _ in FLOODFILL_BEFORE}):
        grid = field_with_ponds(side)
        cells = np.argwhere(grid.free_mask())
        at = {
            "first free cell": 0,
            "middle free cell": len(cells) // 2,
            "free cell a third in": len(cells) // 3,
        }
        for label, i in at.items():
            start = (int(cells[i, 0]), int(cells[i, 1]))
            value = expected_steps(plan("floodfill", grid, target, start=start), grid, target)
            out.append(
                Row.once(
                    f"E[T] floodfill, {side}x{side} with 25 ponds, from the {label}",
                    "steps",
                    value,
                    "flood fill of fe5dddd",
                    FLOODFILL_BEFORE[side, label],
                    targets=(Target(on="ratio", at_most=FLOODFILL_AT_MOST),),
                    note="" if out else f"target: ratio <= {FLOODFILL_AT_MOST} (0.5 % above)",
                )
            )
    return out


def rows() -> list[Row]:
    return (
        speed_rows()
        + fragmented_rows()
        + floodfill_rows()
        + quality_rows()
        + bound_rows()
        + phase_rows()
        + torus_rows()
        + spacing_rows()
        + try_rows()
    )


if __name__ == "__main__":
    main(rows)
