import dataclasses
import hashlib
import importlib
from unittest import mock

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells
from robosurvey.coverage.planners import PLANNERS, PlanRequest, improvement, plan
from robosurvey.coverage.planners.floodfill import floodfill, peel, spiral
from robosurvey.coverage.planners.improve import THOROUGH_BEAM
from robosurvey.coverage.planners.lawnmower import boustrophedon, decompose, sweep_runs, sweeps
from robosurvey.coverage.planners.meeting import fewest_turns_meeting
from robosurvey.coverage.planners.probabilistic import EVALUATED, strip_layout
from robosurvey.coverage.planners.registry import MAX_BEAM, default_start
from robosurvey.coverage.planners.scoring import expected_time
from robosurvey.coverage.planners.starts import strip_frame
from robosurvey.coverage.planners.walks import (
    MOVES,
    STEER,
    Walk,
    _to_box,
    _z_turn,
    components,
    ring_depth,
)
from robosurvey.errors import InputError, UnknownNameError

FLOODFILL = importlib.import_module("robosurvey.coverage.planners.floodfill")

OBJECTS = [
    Target(dx=0, dy=0),
    Target(dx=0.25, dy=0.25),
    Target(dx=0.5, dy=0.25),
    Target(dx=1, dy=1),
]


def expected_steps(cells, grid, target):
    p = detection_probabilities(cells, grid, target)
    return float(np.dot(np.arange(len(p)), p) / p.sum())


@st.composite
def connected_masks(draw, max_side=9):
    """A random free mask (its largest 4-connected part) and a free start cell in it."""
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.55, 0.75, 0.9, 1.0]))
    seed = draw(st.integers(0, 2**32 - 1))
    mask = np.random.default_rng(seed).random((rows, cols)) < density
    if not mask.any():
        mask[rows // 2, cols // 2] = True
    free = np.zeros((rows, cols), dtype=bool)
    for r, a, b in components(mask)[0]:
        free[r, a : b + 1] = True
    cells = np.argwhere(free)
    start = tuple(int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])
    return free, start


@settings(max_examples=80, deadline=None)
@given(
    case=connected_masks(),
    name=st.sampled_from(PLANNERS),
    target=st.sampled_from(OBJECTS),
)
def test_every_planner_covers_any_connected_mask_from_any_start(case, name, target):
    free, start = case
    grid = Grid(rows=free.shape[0], cols=free.shape[1], cell_size=1.0, free=free)
    cells = plan(name, grid, target, start=start, **improvement(name, budget=0.05))
    check_cells(cells, grid, start=start)  # starts there, 4-neighbour moves, never blocked
    assert {tuple(c) for c in cells.tolist()} == {tuple(c) for c in np.argwhere(free).tolist()}


@settings(max_examples=30, deadline=None)
@given(rows=st.integers(1, 13), cols=st.integers(1, 13), name=st.sampled_from(PLANNERS))
def test_on_open_rectangles_the_baselines_enter_every_cell_once_from_any_corner(rows, cols, name):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    for start in ((0, 0), (0, cols - 1), (rows - 1, 0), (rows - 1, cols - 1)):
        cells = plan(name, grid, Target(dx=0.5, dy=0.25), start=start, beam=0)
        check_cells(cells, grid, start=start)
        if name != "probabilistic":
            assert len(cells) == rows * cols


def test_lawnmower_sweeps_along_the_longer_side_unless_told_otherwise():
    grid = Grid(rows=3, cols=5)
    assert plan("lawnmower", grid)[:6].tolist() == [[0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [1, 4]]
    request = PlanRequest(grid=grid, target=Target(dx=0, dy=0), sensor_range=0.15, start=(0, 0))
    assert sweeps(request, along="short")[:4].tolist() == [[0, 0], [1, 0], [2, 0], [2, 1]]
    with pytest.raises(InputError, match="along"):
        sweeps(request, along="diagonal")


def test_floodfill_is_the_inward_spiral():
    assert plan("floodfill", Grid(rows=3, cols=4)).tolist() == [
        [0, 0],
        [0, 1],
        [0, 2],
        [0, 3],
        [1, 3],
        [2, 3],
        [2, 2],
        [2, 1],
        [2, 0],
        [1, 0],
        [1, 1],
        [1, 2],
    ]


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (1, 5), (2, 2), (3, 4), (6, 5), (7, 9)])
def test_the_general_walks_reproduce_the_closed_forms_on_open_rectangles(rows, cols):
    free = np.ones((rows, cols), dtype=bool)
    walk = Walk(free, (0, 0))
    walk.heading = (0, 1)
    peel(walk, ring_depth(free))
    np.testing.assert_array_equal(walk.cells(), spiral(rows, cols))
    walk = Walk(free, (0, 0))
    sweep_runs(walk, decompose(free))
    np.testing.assert_array_equal(walk.cells(), boustrophedon(rows, cols))


def test_rings_and_decomposition_of_a_field_with_a_pond():
    free = np.ones((6, 7), dtype=bool)
    free[2:4, 3:5] = False  # a pond
    depth = ring_depth(free)
    assert depth[0].tolist() == [0] * 7
    assert depth[2, 2] == 0 and depth[1, 1] == 1 and depth[4, 1] == 1 and depth[2, 3] == -1
    cells = decompose(free)
    # above the pond, left of it, right of it, below it
    assert [len(c) for c in cells] == [2, 2, 2, 2]
    assert cells[1] == [(2, 0, 2), (3, 0, 2)] and cells[2] == [(2, 5, 6), (3, 5, 6)]


def test_bad_requests_are_refused():
    grid = Grid.with_blocked(rows=3, cols=3, blocked=[(1, 1)])
    with pytest.raises(InputError, match=r"start cell \(1, 1\) is blocked"):
        plan("lawnmower", grid, start=(1, 1))
    with pytest.raises(InputError, match=r"start cell \(3, 0\) is outside the 3x3 grid"):
        plan("floodfill", grid, start=(3, 0))
    with pytest.raises(InputError, match="start must be"):
        plan("floodfill", grid, start="corner")
    for budget in (-1, -0.001, float("nan"), float("inf"), 1e9, True, "2s"):
        with pytest.raises(InputError, match=f"budget must be .*, got {budget!r}"):
            plan("probabilistic", grid, budget=budget)
    with pytest.raises(UnknownNameError, match="choose from lawnmower, floodfill, probabilistic"):
        plan("random-walk", Grid(rows=2, cols=2))
    split = Grid.with_blocked(rows=3, cols=3, blocked=[(0, 1), (1, 1), (2, 1)])
    with pytest.raises(InputError, match=r"2 separate areas \(3 cells at \(0, 0\), 3 cells"):
        plan("lawnmower", split)


def test_auto_start_is_no_worse_than_the_corner():
    grid = Grid(rows=5, cols=7, cell_size=1.0)
    target = Target(dx=0.5, dy=0.5)
    for name in PLANNERS:
        corner = expected_steps(plan(name, grid, target, beam=0), grid, target)
        auto = expected_steps(plan(name, grid, target, start="auto", beam=0), grid, target)
        assert auto <= corner + 1e-12


def test_probabilistic_leaves_the_border_ring_for_later_on_the_paper_area():
    cells = plan("probabilistic", Grid(rows=5, cols=6, cell_size=1.0), Target(dx=1.0, dy=1.0))
    first_visit = {}
    for k, cell in enumerate(map(tuple, cells.tolist())):
        first_visit.setdefault(cell, k)
    inner = [k for (r, c), k in first_visit.items() if 0 < r < 4 and 0 < c < 5]
    border = [k for (r, c), k in first_visit.items() if not (0 < r < 4 and 0 < c < 5)]
    # most of the ring is explored after most of the inner rectangle
    assert np.median(border) > np.median(inner)


# every grid side that the tests sample from the required range 5 x 6 .. 64 x 64
SIDES = [5, 6, 7, 8, 9, 11, 16, 23, 32, 64]


@pytest.mark.parametrize("target", OBJECTS[1:], ids=lambda t: f"{t.dx}x{t.dy}")
def test_probabilistic_beats_both_baselines_for_objects_a_quarter_cell_and_larger(target):
    worst = np.inf
    for rows in SIDES:
        for cols in SIDES:
            if rows * cols < 30 or rows > cols:
                continue
            grid = Grid(rows=rows, cols=cols, cell_size=1.0)
            e = {n: expected_steps(plan(n, grid, target, beam=0), grid, target) for n in PLANNERS}
            margin = min(e["lawnmower"], e["floodfill"]) - e["probabilistic"]
            assert margin > 0, (rows, cols, e)
            worst = min(worst, margin / e["probabilistic"])
    assert worst > 0.005  # at least half a percent on the closest grid


def test_probabilistic_at_its_default_is_never_worse_than_a_baseline_on_small_grids():
    # the sweep's target on a sample (benchmarks/planner_sweep.py counts every grid 3x3 ..
    # 64x64): the default effort, every object, the smallest grids where ties are likeliest
    for rows, cols in [(3, 3), (3, 4), (3, 7), (4, 4), (5, 5), (4, 7), (6, 6)]:
        grid = Grid(rows=rows, cols=cols, cell_size=1.0)
        for target in OBJECTS:
            e = {n: expected_steps(plan(n, grid, target), grid, target) for n in PLANNERS}
            assert e["probabilistic"] <= min(e["lawnmower"], e["floodfill"]) + 1e-9, (rows, cols)


@pytest.mark.parametrize(("rows", "cols"), [(5, 6), (8, 8), (13, 7), (64, 64)])
def test_point_objects_give_every_planner_the_same_expected_step(rows, cols):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    point = Target(dx=0, dy=0)
    for name in PLANNERS:
        assert expected_steps(plan(name, grid, point), grid, point) == pytest.approx(
            (rows * cols - 1) / 2, abs=1e-9
        )


def test_probabilistic_is_within_one_percent_of_the_exact_optimum_on_small_grids(stored_optima):
    # the target's small-grid part: every grid 4x4 .. 5x6 and object, corner start, with the
    # default (measured: worst +0.38 %) and with the thorough beam (+0.11 %; never above the
    # default, which is never above the layouts alone); the optimum (tests/data) is a lower
    # bound of all
    worst = worst_default = 0.0
    for (rows, cols, dx, dy), best in stored_optima.items():
        grid = Grid(rows=rows, cols=cols, cell_size=1.0)
        target = Target(dx=dx, dy=dy)
        value = expected_steps(
            plan("probabilistic", grid, target, beam=THOROUGH_BEAM), grid, target
        )
        default = expected_steps(plan("probabilistic", grid, target), grid, target)
        layouts = expected_steps(plan("probabilistic", grid, target, beam=0), grid, target)
        assert best - 1e-9 <= value <= default + 1e-9
        assert default <= layouts + 1e-9
        worst = max(worst, value / best - 1)
        worst_default = max(worst_default, default / best - 1)
    assert worst <= 0.01
    assert worst_default <= 0.01


def test_the_beam_option_is_checked_and_widens_the_search():
    grid, target = Grid(rows=4, cols=4, cell_size=1.0), Target(dx=1.0, dy=1.0)
    for bad in (-1, 1.5, True, MAX_BEAM + 1):
        with pytest.raises(InputError, match="beam"):
            plan("probabilistic", grid, target, beam=bad)
    steps = [
        expected_steps(plan("probabilistic", grid, target, beam=b), grid, target)
        for b in (0, 16, 256)
    ]
    assert steps[0] > steps[1] > steps[2]  # measured: 4.245, 4.133, 3.975


@st.composite
def transfer_cases(draw):
    """A connected mask, a start cell in it, the heading before a transfer (a MOVES index or
    None) and the transfer's goals (free cells other than the start)."""
    free, start = draw(connected_masks(max_side=11))
    heading = draw(st.sampled_from([None, 0, 1, 2, 3]))
    picks = draw(st.lists(st.integers(0, 10**6), min_size=1, max_size=STEER))
    cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
    goals = {cells[p % len(cells)] for p in picks} - {start}
    assume(goals)
    return free, start, heading, goals


def fewest_turns_reference(free, start, heading, goals):
    """(steps, turns) of the best path to the nearest goal: plain Dijkstra on (cell, heading)
    with the cost (steps, turns), a reversal two turns; heading None before any move."""
    import heapq

    moves = [(0, 1), (1, 0), (0, -1), (-1, 0)]
    best = {(start, heading): (0, 0)}
    queue = [((0, 0), start, heading)]
    while queue:
        cost, cell, came = heapq.heappop(queue)
        if cost != best[(cell, came)]:
            continue
        if cell != start and cell in goals:
            return cost
        for k, (dr, dc) in enumerate(moves):
            nxt = (cell[0] + dr, cell[1] + dc)
            if not (0 <= nxt[0] < free.shape[0] and 0 <= nxt[1] < free.shape[1]):
                continue
            if not free[nxt]:
                continue
            turn = 0 if came in (None, k) else 2 if (came - k) % 4 == 2 else 1
            new = (cost[0] + 1, cost[1] + turn)
            if new < best.get((nxt, k), (np.inf, np.inf)):
                best[(nxt, k)] = new
                heapq.heappush(queue, (new, nxt, k))
    raise AssertionError("no goal reachable")


def walk_to_transfer(case):
    """For a transfer case: a walk at its start with its heading, and the goals' indices
    (sorted)."""
    free, start, heading, goals = case
    walk = Walk(free, start)
    walk.heading = None if heading is None else MOVES[heading]
    return walk, np.array(sorted(walk.index(g) for g in goals))


def ready_to_transfer(case):
    """:func:`walk_to_transfer` with the reference (steps, turns) first."""
    free, start, heading, goals = case
    return fewest_turns_reference(free, start, heading, goals), *walk_to_transfer(case)


def path_cost(walk, start_index, heading, indices):
    """(steps, turns) of a path of walk indices from start_index, checking its moves."""
    turns, came = 0, heading
    for a, b in zip([start_index, *indices[:-1]], indices, strict=True):
        assert walk.free_at[b], "a transfer enters a blocked cell"
        k = walk.offsets.index(b - a)  # raises unless a 4-neighbour move
        turns += 0 if came in (None, k) else 2 if (came - k) % 4 == 2 else 1
        came = k
    return (len(indices), turns)


@settings(max_examples=300, deadline=None)
@given(case=transfer_cases())
def test_the_search_from_both_ends_walks_the_layers_own_path(case):
    walk, indices = walk_to_transfer(case)
    met = fewest_turns_meeting(
        walk.free_at, walk.offsets, walk.at, walk.heading_index, indices.tolist()
    )
    assert met is not None  # an 11 x 11 mask stays within the slack
    assert met == walk._fewest_turns_by_layers(indices).tolist()


def fragmented_mask(kind, side):
    """The fragmented fields of benchmarks/planners.py, small: a comb of one-cell teeth, a
    comb of ditches every tenth column, a checker, posts every third cell."""
    free = np.ones((side, side), dtype=bool)
    blocked = {"comb": np.s_[1:, 1::2], "ditches": np.s_[:-1, 9::10], "checker": np.s_[1::2, 1::2]}
    free[blocked.get(kind, np.s_[1::3, 1::3])] = False
    return free


@pytest.mark.parametrize("kind", ["comb", "ditches", "checker", "posts"])
def test_the_search_from_both_ends_walks_the_layers_own_path_up_and_down_teeth(kind):
    # the long transfers of the lawn mower on fragmented masks, at 60 x 60: the two
    # searches meet, and their path is the layers' own
    walk = Walk(fragmented_mask(kind, 60), (0, 0))
    cases = [
        ((0, 4), (0, 2), 2),
        ((59, 0), (59, 58), 1),
        ((30, 0), (0, 59), 0),
        ((0, 8), (0, 10), 4),
    ]
    for start, goal, heading in cases:
        walk.at, walk.heading_index = walk.index(start), heading
        goals = np.array([walk.index(goal)])
        if not (walk.free_at[walk.at] and walk.free_at[goals[0]]):
            continue
        met = fewest_turns_meeting(walk.free_at, walk.offsets, walk.at, heading, goals.tolist())
        assert met is not None
        assert met == walk._fewest_turns_by_layers(goals).tolist()


def test_the_search_from_both_ends_gives_up_on_wide_fronts_and_unreachable_goals():
    walk = Walk(np.ones((200, 200), dtype=bool), (0, 0))
    far = [walk.index((199, 199))]
    assert fewest_turns_meeting(walk.free_at, walk.offsets, walk.at, 4, far) is None
    assert walk.transfer(far[0].__eq__, lambda: np.array(far)) == far[0]  # by the layers
    free = np.ones((5, 5), dtype=bool)
    free[:, 2] = False
    walk = Walk(free, (0, 0))
    assert (
        fewest_turns_meeting(walk.free_at, walk.offsets, walk.at, 4, [walk.index((0, 4))]) is None
    )


@settings(max_examples=150, deadline=None)
@given(case=transfer_cases())
def test_every_transfer_search_finds_a_shortest_path_with_the_fewest_turns(case):
    _, _, heading, goals = case
    reference, walk, indices = ready_to_transfer(case)
    at = walk.at
    # the dynamic program alone, the exact A* alone, and the transfer that chains them
    found = walk._fewest_turns(indices).tolist()
    assert walk.cell(found[-1]) in goals
    assert path_cost(walk, at, heading, found) == reference
    rows, cols = np.divmod(indices, walk.width)
    box = _to_box((rows.min(), rows.max(), cols.min(), cols.max()), walk.width)
    searched = walk._search(set(indices.tolist()).__contains__, box, budget=10**9)
    assert path_cost(walk, at, heading, searched[1:]) == reference
    reached = walk.transfer(set(indices.tolist()).__contains__, lambda: indices)
    assert walk.cell(reached) in goals
    walked = walk.path_indices(1).tolist()
    assert path_cost(walk, at, heading, walked) == reference


def test_the_steering_estimate_is_consistent_and_zero_in_its_box():
    # consistency, move by move: estimate(x, h) <= cost of the move + estimate(y, move),
    # costs packed as steps << 32 | turns (so integer order is the (steps, turns) order);
    # rows and columns are those of the walk's indices: index = row * width + col, and the
    # cells tried lie one in from the edge of a 9 x 9 board so no move wraps to another row
    width = 9
    for box in [(3, 3, 4, 4), (2, 5, 1, 3), (1, 7, 6, 6), (4, 4, 1, 7), (1, 1, 1, 1)]:
        estimate = _to_box(box, width)
        for r in range(1, 8):
            for c in range(1, 8):
                index = r * width + c
                for heading in range(5):
                    here = estimate(index, heading)
                    inside = box[0] <= r <= box[1] and box[2] <= c <= box[3]
                    assert (here == 0) == inside
                    for k, offset in enumerate((1, width, -1, -width)):
                        turn = 0 if heading in (k, 4) else 2 if (heading - k) % 4 == 2 else 1
                        assert here <= (1 << 32 | turn) + estimate(index + offset, k)


# sha256 of the int64 path bytes of today's flood fill on open rectangles (commit bd0707b),
# object 0.5x0.5: a change to ring peeling on masks must leave these bit for bit
FLOODFILL_OPEN = {
    (7, 9, (0, 0)): "4b3eb0927f247fad",
    (7, 9, (3, 4)): "342a7f40d969503c",
    (7, 9, (1, 2)): "29fb6420862f2e57",
    (64, 64, (32, 32)): "135661dcdf1649e4",
    (64, 64, (1, 2)): "1e29697331ae6580",
    (5, 30, (2, 15)): "094ce99ee726c839",
}


@pytest.mark.parametrize(("rows", "cols", "start"), list(FLOODFILL_OPEN))
def test_floodfill_on_open_rectangles_is_unchanged_bit_for_bit(rows, cols, start):
    cells = plan(
        "floodfill", Grid(rows=rows, cols=cols, cell_size=1.0), Target(dx=0.5, dy=0.5), start=start
    )
    assert hashlib.sha256(cells.tobytes()).hexdigest()[:16] == FLOODFILL_OPEN[rows, cols, start]


# --- flood fill on masks, fast (issue 10's 1000 x 1000 target) --------------------------


def pond_field(side, ponds, seed):
    """A side x side field with round ponds and a prior rising across it (the largest
    4-connected part of the free cells), like the benchmark's field, small."""
    rng = np.random.default_rng(seed)
    r, c = np.mgrid[0:side, 0:side]
    free = np.ones((side, side), dtype=bool)
    for _ in range(ponds):
        cy, cx = rng.integers(side, size=2)
        free &= (r - cy) ** 2 + (c - cx) ** 2 > rng.integers(1, max(2, side // 6)) ** 2
    kept = np.zeros_like(free)
    for row, a, b in components(free)[0]:
        kept[row, a : b + 1] = True
    return Grid(rows=side, cols=side, cell_size=1.0, free=kept, prior=1.0 + c / side)


@st.composite
def pond_fields(draw):
    """A field with ponds and a free start cell in it."""
    grid = pond_field(draw(st.integers(6, 36)), draw(st.integers(0, 8)), draw(st.integers(0, 999)))
    cells = np.argwhere(grid.free_mask())
    return grid, tuple(int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])


# sha256 of the int64 path bytes of the lawn mower and the probabilistic planner (beam 0)
# on pond fields, from the code without the fast transfers (lawn mower: commit fe5dddd; the
# probabilistic planner as main has it at commit 6210288, then with its lone first visits
# collected on the way, planners/defer.py: E[T] 195.47, 519.90, 1108.81 -> 195.44, 519.26,
# 1106.33; then with the first visits beside its moves through explored cells left for the
# end, same module: -> 195.19, 512.57, 1096.75; then with the cells left for the end
# collected in a short latency order, same module: -> 194.96, 512.33, 1096.06): a transfer
# of straight legs is taken only when it is the searches' own, so these stay bit for bit
OTHERS_ON_PONDS = {
    (24, 4, 1, "lawnmower"): "c05c2cfc17f3754e",
    (24, 4, 1, "probabilistic"): "2729b0111d455dba",
    (40, 6, 2, "lawnmower"): "e42ec5539ede1e67",
    (40, 6, 2, "probabilistic"): "9e5090edd6aa6234",
    (61, 9, 3, "lawnmower"): "be6c6fd38401a0bf",
    (61, 9, 3, "probabilistic"): "54562994505b6674",
}


@pytest.mark.parametrize(("side", "ponds", "seed", "name"), list(OTHERS_ON_PONDS))
def test_the_other_planners_on_pond_fields_are_unchanged_bit_for_bit(side, ponds, seed, name):
    cells = plan(name, pond_field(side, ponds, seed), Target(dx=0.5, dy=0.5), beam=0)
    digest = hashlib.sha256(cells.tobytes()).hexdigest()[:16]
    assert digest == OTHERS_ON_PONDS[side, ponds, seed, name]


@settings(max_examples=60, deadline=None)
@given(case=pond_fields())
def test_floodfill_covers_pond_fields_from_any_start(case):
    grid, start = case
    # the planner itself, not plan(), whose own check would fail first
    request = PlanRequest(
        grid=grid, target=Target(dx=0.5, dy=0.25), sensor_range=0.5 * grid.cell_size, start=start
    )
    cells = floodfill(request)
    check_cells(cells, grid, start=start)  # starts there, 4-neighbour moves, never blocked
    seen = np.zeros(grid.shape, dtype=bool)
    seen[cells[:, 0], cells[:, 1]] = True
    np.testing.assert_array_equal(seen, grid.free_mask())


@settings(max_examples=60, deadline=None)
@given(case=pond_fields())
def test_the_forced_runs_walk_what_the_rule_walks_cell_by_cell(case):
    grid, start = case
    free = grid.free_mask()
    depth = ring_depth(free)

    def peeled():
        walk = Walk(free, start)
        walk.heading = (0, 1)
        peel(walk, depth, ties="ends")
        return walk.cells()

    fast = peeled()
    with mock.patch.object(FLOODFILL, "_forced_run", return_value=([], 0)):
        slow = peeled()
    np.testing.assert_array_equal(fast, slow)


def peeled_with(grid, start, ties):
    """Flood fill's rings walked from ``start`` with one tie rule (the planner's frame)."""
    frame = strip_frame(grid, grid.cols >= grid.rows)
    return frame.back(FLOODFILL._floodfill_from(frame.free, frame.to(start), ties))


def test_floodfill_keeps_the_better_tie_rule_on_the_axis_aligned_l_field_with_its_prior(
    shipped_l_field,
):
    # the report's L-field with its prior on a grid along the map's axes (no --grid-angle),
    # from its first free cell as plan() starts: flood fill's own tie rule walks to E[T]
    # 79.302 steps, the searches' rule to 77.962
    field = shipped_l_field()
    start = default_start(field.grid)
    request = PlanRequest(
        grid=field.grid,
        target=Target.in_cells(0.5, 0.25, cell_size=5.0),
        sensor_range=2.5,
        start=start,
    )
    scores = {
        ties: expected_time(peeled_with(field.grid, start, ties), request)
        for ties in ("ends", "search")
    }
    assert scores == pytest.approx({"ends": 79.302, "search": 77.962}, abs=5e-4)
    assert expected_time(floodfill(request), request) == pytest.approx(scores["search"], 1e-12)


@settings(max_examples=40, deadline=None)
@given(case=pond_fields(), rising=st.booleans())
def test_floodfill_is_never_worse_than_either_tie_rule_on_small_maps(case, rising):
    grid, start = case
    if not rising:
        grid = dataclasses.replace(grid, prior=None)
    request = PlanRequest(grid=grid, target=Target(dx=0.5, dy=0.25), sensor_range=0.5, start=start)
    chosen = expected_time(floodfill(request), request)
    for ties in ("ends", "search"):
        assert chosen <= expected_time(peeled_with(grid, start, ties), request) + 1e-9


def test_floodfill_walks_only_its_own_tie_rule_beyond_the_scored_size():
    # a 20 x 20 field where the searches' tie rule is better: E[T] 178.498 against 179.961
    grid = pond_field(20, 6, 2)
    request = PlanRequest(
        grid=grid, target=Target(dx=0.5, dy=0.25), sensor_range=0.5, start=(0, 0)
    )
    own, searches = (peeled_with(grid, (0, 0), ties) for ties in ("ends", "search"))
    assert expected_time(own, request) == pytest.approx(179.961, abs=5e-4)
    assert expected_time(searches, request) == pytest.approx(178.498, abs=5e-4)
    np.testing.assert_array_equal(floodfill(request), searches)
    with mock.patch.object(FLOODFILL, "SCORED_TIES", grid.n_free - 1):
        np.testing.assert_array_equal(floodfill(request), own)


@settings(max_examples=150, deadline=None)
@given(case=transfer_cases())
def test_a_transfer_of_straight_legs_is_the_searches_own_path(case):
    def transferred(direct):
        walk, indices = walk_to_transfer(case)
        with mock.patch.object(Walk, "_direct", direct):
            walk.transfer(set(indices.tolist()).__contains__, lambda: indices)
        return walk.cells()

    np.testing.assert_array_equal(
        transferred(Walk._direct), transferred(lambda self, goal, goals, ties, only=None: None)
    )


@settings(max_examples=150, deadline=None)
@given(case=transfer_cases())
def test_a_transfer_to_one_cell_is_the_searches_own_path(case):
    free, start, heading, goals = case
    goal = min(goals)

    def transferred(direct):
        walk, _ = walk_to_transfer((free, start, heading, {goal}))
        with mock.patch.object(Walk, "_direct", direct):
            walk.transfer_to(goal)
        return walk.cells()

    searched = transferred(lambda self, goal, goals, ties, only=None: None)
    np.testing.assert_array_equal(transferred(Walk._direct), searched)
    walk, _ = walk_to_transfer((free, start, heading, {goal}))  # and as a set of one goal
    walk.transfer(walk.index(goal).__eq__, lambda: np.array([walk.index(goal)]))
    np.testing.assert_array_equal(walk.cells(), searched)


@settings(max_examples=200, deadline=None)
@given(case=transfer_cases())
def test_flood_fill_transfers_are_shortest_paths_to_a_nearest_goal(case):
    _, _, heading, goals = case
    reference, walk, indices = ready_to_transfer(case)
    at = walk.at
    wanted = set(indices.tolist())
    # straight legs, when taken: the cheapest transfer (steps, then turns)
    direct = walk._direct(wanted.__contains__, lambda: indices, "ends")
    if direct is not None:
        assert walk.cell(int(direct[-1])) in goals
        assert path_cost(walk, at, heading, direct.tolist()) == reference
    # the breadth-first trace: a shortest path to a nearest goal
    traced = walk._traced(indices).tolist()
    assert walk.cell(traced[-1]) in goals
    assert path_cost(walk, at, heading, traced)[0] == reference[0]
    # the transfer itself, whichever way it goes
    walk.transfer(wanted.__contains__, lambda: indices, ties="ends")
    walked = walk.path_indices(1).tolist()
    assert walk.cell(walked[-1]) in goals
    assert path_cost(walk, at, heading, walked)[0] == reference[0]


def test_a_z_turns_as_late_as_the_free_cells_allow():
    free = np.ones((5, 7), dtype=bool)
    free[1:4, 5] = False  # a wall in column 5: the Z from (0, 0) to (4, 6) turns before it
    assert _z_turn(free, 0, 0, 4, 6) == 4
    free[1:4, 1:5] = False  # and now only the column right of the start is clear
    assert _z_turn(free, 0, 0, 4, 6) is None  # column 0 or 6 would be an L, not a Z
    free[1:4, 2] = True
    assert _z_turn(free, 0, 0, 4, 6) == 2
    assert _z_turn(free, 4, 6, 0, 0) == 2  # the same Z walked back


def test_a_transfer_of_straight_legs_is_taken_only_when_nothing_else_costs_as_little():
    # from (0, 0) heading east to (3, 3) with (0, 3) blocked: the L down first costs two
    # turns (one onto its first move), as much as a Z that leaves straight ahead: the
    # searches' tie rules decide ("search"), or the fewer legs ("ends")
    free = np.ones((4, 5), dtype=bool)
    free[0, 3] = False
    walk = Walk(free, (0, 0))
    walk.heading = (0, 1)
    goal = walk.index((3, 3))
    assert walk._direct(goal.__eq__, lambda: np.array([goal]), "search") is None
    ends = walk._direct(goal.__eq__, lambda: np.array([goal]), "ends")
    assert [walk.cell(i) for i in ends.tolist()] == [
        (1, 0),
        (2, 0),
        (3, 0),
        (3, 1),
        (3, 2),
        (3, 3),
    ]
    # from (4, 4) heading east, goals (6, 6) and (2, 2) four moves away: every L and Z to
    # (6, 6) is blocked but a staircase east, south, east, south (3 turns) is free; to
    # (2, 2) only the Z west first (a reversal and two turns: 4) is free. The cheapest is
    # the staircase, which is not listed, so the searches must decide
    free = np.ones((9, 9), dtype=bool)
    for cell in [(4, 6), (6, 4), (6, 5), (5, 4), (3, 2), (2, 4)]:
        free[cell] = False
    walk = Walk(free, (4, 4))
    walk.heading = (0, 1)
    goals = np.array(sorted([walk.index((6, 6)), walk.index((2, 2))]))
    wanted = set(goals.tolist())
    assert walk._direct(wanted.__contains__, lambda: goals, "ends") is None
    assert fewest_turns_reference(free, (4, 4), 0, {(6, 6), (2, 2)}) == (4, 3)
    at = walk.at
    walk.transfer(wanted.__contains__, lambda: goals, ties="ends")
    walked = walk.path_indices(1).tolist()
    assert path_cost(walk, at, 0, walked) == (4, 3)


def test_strips_four_apart_first_pay_only_for_objects_that_reach_across_a_cell():
    # a 1 x 1 object turned by 45 degrees spans 1.41 cells: the second pass of spacing 4 sees
    # from the side what the first left of the rows beside it; a 0.5 x 0.5 object never does
    grid = Grid(rows=32, cols=32, cell_size=1.0)
    free = grid.free_mask()
    for target, four_lower in ((Target(dx=1, dy=1), True), (Target(dx=0.5, dy=0.5), False)):
        e = {
            k: expected_steps(
                strip_layout(free, (0, 0), parity=1, sense=1, spacing=k), grid, target
            )
            for k in (2, 4)
        }
        assert (e[4] < 0.98 * e[2]) if four_lower else (e[4] > e[2]), (target, e)
        assert (
            expected_steps(plan("probabilistic", grid, target), grid, target)
            <= min(e.values()) + 1e-9
        )


def test_maps_too_large_to_score_take_the_spacing_that_wins_on_the_proxy():
    grid = Grid(rows=201, cols=201, cell_size=1.0)  # 40,401 free cells: not scored
    assert grid.n_free > EVALUATED
    for target, spacing in ((Target(dx=1, dy=1), 4), (Target(dx=0.5, dy=0.5), 2)):
        expected = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=spacing)
        np.testing.assert_array_equal(plan("probabilistic", grid, target), expected)
