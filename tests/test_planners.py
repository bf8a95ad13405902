import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells
from robosurvey.coverage.planners import PLANNERS, PlanRequest, plan
from robosurvey.coverage.planners.floodfill import peel, spiral
from robosurvey.coverage.planners.lawnmower import boustrophedon, decompose, sweep_runs, sweeps
from robosurvey.coverage.planners.walks import Walk, components, ring_depth
from robosurvey.errors import InputError, UnknownNameError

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
    cells = plan(name, grid, target, start=start, budget=0.05)
    check_cells(cells, grid, start=start)  # starts there, 4-neighbour moves, never blocked
    assert {tuple(c) for c in cells.tolist()} == {tuple(c) for c in np.argwhere(free).tolist()}


@settings(max_examples=30, deadline=None)
@given(rows=st.integers(1, 13), cols=st.integers(1, 13), name=st.sampled_from(PLANNERS))
def test_on_open_rectangles_the_baselines_enter_every_cell_once_from_any_corner(rows, cols, name):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    for start in ((0, 0), (0, cols - 1), (rows - 1, 0), (rows - 1, cols - 1)):
        cells = plan(name, grid, Target(dx=0.5, dy=0.25), start=start, budget=0)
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
    with pytest.raises(InputError, match="budget"):
        plan("probabilistic", grid, budget=-1)
    with pytest.raises(UnknownNameError, match="choose from lawnmower, floodfill, probabilistic"):
        plan("random-walk", Grid(rows=2, cols=2))
    split = Grid.with_blocked(rows=3, cols=3, blocked=[(0, 1), (1, 1), (2, 1)])
    with pytest.raises(InputError, match=r"2 separate areas \(3 cells at \(0, 0\), 3 cells"):
        plan("lawnmower", split)


def test_auto_start_is_no_worse_than_the_corner():
    grid = Grid(rows=5, cols=7, cell_size=1.0)
    target = Target(dx=0.5, dy=0.5)
    for name in PLANNERS:
        corner = expected_steps(plan(name, grid, target, budget=0), grid, target)
        auto = expected_steps(plan(name, grid, target, start="auto", budget=0), grid, target)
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
            e = {
                n: expected_steps(plan(n, grid, target, budget=0), grid, target) for n in PLANNERS
            }
            margin = min(e["lawnmower"], e["floodfill"]) - e["probabilistic"]
            assert margin > 0, (rows, cols, e)
            worst = min(worst, margin / e["probabilistic"])
    assert worst > 0.005  # at least half a percent on the closest grid


@pytest.mark.parametrize(("rows", "cols"), [(5, 6), (8, 8), (13, 7), (64, 64)])
def test_point_objects_give_every_planner_the_same_expected_step(rows, cols):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    point = Target(dx=0, dy=0)
    for name in PLANNERS:
        assert expected_steps(plan(name, grid, point), grid, point) == pytest.approx(
            (rows * cols - 1) / 2, abs=1e-9
        )


def test_probabilistic_is_within_one_percent_of_the_exact_optimum_on_small_grids():
    # the target's small-grid part: every grid 4x4 .. 5x6 and object, corner start, default
    # effort; the optimum (tests/data) is also a lower bound no walk can go below
    from test_optimum import reference_optima

    worst = 0.0
    for (rows, cols, dx, dy), best in reference_optima().items():
        grid = Grid(rows=rows, cols=cols, cell_size=1.0)
        target = Target(dx=dx, dy=dy)
        value = expected_steps(plan("probabilistic", grid, target), grid, target)
        assert value >= best - 1e-9
        worst = max(worst, value / best - 1)
    assert worst <= 0.01
