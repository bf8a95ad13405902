import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells
from robosurvey.coverage.planners import PLANNERS, floodfill, lawnmower, plan, probabilistic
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


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 13),
    cols=st.integers(1, 13),
    name=st.sampled_from(sorted(PLANNERS)),
    target=st.sampled_from(OBJECTS),
)
def test_every_planner_starts_at_the_corner_moves_to_neighbours_and_explores_every_cell(
    rows, cols, name, target
):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    cells = plan(name, grid, target)
    check_cells(cells, grid)  # starts at (0, 0), stays inside, 4-neighbour moves
    assert {tuple(c) for c in cells.tolist()} == {(r, c) for r in range(rows) for c in range(cols)}
    if name != "probabilistic":
        assert len(cells) == rows * cols  # enters every cell exactly once


def test_lawnmower_sweeps_along_the_longer_side_unless_told_otherwise():
    grid = Grid(rows=3, cols=5)
    assert lawnmower(grid)[:6].tolist() == [[0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [1, 4]]
    assert lawnmower(grid, along="short")[:4].tolist() == [[0, 0], [1, 0], [2, 0], [2, 1]]
    with pytest.raises(InputError, match="along"):
        lawnmower(grid, along="diagonal")


def test_floodfill_is_the_inward_spiral():
    assert floodfill(Grid(rows=3, cols=4)).tolist() == [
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


def test_planners_reject_blocked_cells_and_unknown_names():
    grid = Grid.with_blocked(rows=3, cols=3, blocked=[(1, 1)])
    for name in PLANNERS:
        with pytest.raises(InputError, match="blocked"):
            plan(name, grid)
    with pytest.raises(UnknownNameError, match="choose from lawnmower, floodfill, probabilistic"):
        plan("random-walk", Grid(rows=2, cols=2))


def test_probabilistic_interleaves_strips_on_the_paper_areas():
    cells = probabilistic(Grid(rows=5, cols=6, cell_size=1.0), Target(dx=0.5, dy=0.25))
    # phase one sweeps strips 0, 2, 4 (joined through an end cell of strips 1 and 3) ...
    assert cells[:20].tolist() == (
        [[0, c] for c in range(6)]
        + [[1, 5]]
        + [[2, c] for c in range(5, -1, -1)]
        + [[3, 0]]
        + [[4, c] for c in range(6)]
    )
    # ... and phase two comes back through strips 3 and 1, with two revisits
    assert len(cells) - 30 == 2


# every grid side that the tests sample from the required range 5 x 6 .. 64 x 64
SIDES = [5, 6, 7, 8, 9, 11, 16, 23, 32, 64]


@pytest.mark.parametrize("target", OBJECTS[1:], ids=lambda t: f"{t.dx}x{t.dy}")
def test_probabilistic_beats_both_baselines_for_objects_a_quarter_cell_and_larger(target):
    worst = np.inf
    for rows in SIDES:
        for cols in SIDES:
            if rows * cols < 30:
                continue
            grid = Grid(rows=rows, cols=cols, cell_size=1.0)
            e = {n: expected_steps(plan(n, grid, target), grid, target) for n in PLANNERS}
            margin = min(e["lawnmower"], e["floodfill"]) - e["probabilistic"]
            assert margin > 0, (rows, cols, e)
            worst = min(worst, margin / e["probabilistic"])
    assert worst > 0.005  # at least half a percent on the closest grid (6 x 6 for 0.25 x 0.25)


@pytest.mark.parametrize(("rows", "cols"), [(5, 6), (8, 8), (13, 7), (64, 64)])
def test_point_objects_give_every_planner_the_same_expected_step(rows, cols):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    point = Target(dx=0, dy=0)
    for name in PLANNERS:
        assert expected_steps(plan(name, grid, point), grid, point) == pytest.approx(
            (rows * cols - 1) / 2, abs=1e-9
        )
