import math

import numpy as np
import pytest

from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.metrics import (
    koopman_expected_time,
    paper_pn,
    path_shape,
    step_times,
    turns_per_step,
)
from robosurvey.coverage.planners import plan
from robosurvey.robot import PAPER_ROBOT

U_PATH = np.array([(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)])


def test_turns_count_quarter_turns_and_reversals_twice():
    cells = np.array([(0, 0), (0, 1), (1, 1), (1, 2), (1, 1), (1, 0)])
    assert turns_per_step(cells).tolist() == [0, 0, 1, 1, 2, 0]
    shape = path_shape(cells, Grid(rows=2, cols=3, cell_size=0.5))
    assert (shape.steps, shape.turns, shape.revisits, shape.cells_visited) == (5, 4, 1, 5)
    assert shape.length == pytest.approx(2.5)


def test_step_times_add_moves_and_turns():
    grid = Grid(rows=2, cols=3, cell_size=0.3)
    move = 0.3 / PAPER_ROBOT.straight_speed
    turn = PAPER_ROBOT.turn_time("pivot")
    expected = np.cumsum([0, move, move, move + turn, move + turn, move])
    np.testing.assert_allclose(step_times(U_PATH, grid, PAPER_ROBOT), expected, rtol=1e-12)


def test_paper_pn_matches_the_hand_computed_2x3_case():
    # Lawn mower on 2 x 3 with S = 1 and dz = 0.1. Covered sides (neighbours across the
    # heading, explored or outside): cells 0-3 have one (the edge), cells 4-5 two.
    # P_n = (S - a_n dz) / ((6 - n) S - sum_{i<n} a_i dz):
    # P = [0.9/6, 0.9/4.9, 0.9/3.8, 0.9/2.7, 0.8/1.6, 0.8/0.4]
    target = Target(dx=0.05 * math.pi, dy=0.0)  # mean width 2 (dx + dy) / pi = 0.1
    pn = paper_pn(U_PATH, Grid(rows=2, cols=3, cell_size=1.0), target)
    np.testing.assert_allclose(
        pn, [0.9 / 6, 0.9 / 4.9, 0.9 / 3.8, 0.9 / 2.7, 0.8 / 1.6, 0.8 / 0.4]
    )


def test_paper_pn_of_a_point_object_is_the_conditional_probability_one_over_remaining_cells():
    grid = Grid(rows=5, cols=6, cell_size=0.3)
    pn = paper_pn(plan("lawnmower", grid), grid, Target(dx=0, dy=0))
    np.testing.assert_allclose(pn, 1 / (30 - np.arange(30)))


def test_koopman_limit_for_the_default_object():
    # w = 2R + 2 (dx + dy) / pi = 1 + 1.5 / pi cells; E[T] = A / (2 w v), here in steps (v = 1)
    grid = Grid(rows=8, cols=8, cell_size=1.0)
    limit = koopman_expected_time(grid, Target(dx=0.5, dy=0.25), 0.5, speed=1.0)
    assert limit == pytest.approx(64 / (2 * (1 + 1.5 / math.pi)), rel=1e-12)


def test_paper_pn_counts_only_free_cells():
    # A 2 x 3 area with cell (1, 1) blocked: a U-shaped walk through the five free cells. For a
    # point object P_n = 1 / (free cells left), ending at 1 on the last cell (not 1/2, as the
    # count of all six cells gave).
    grid = Grid.with_blocked(rows=2, cols=3, cell_size=1.0, blocked=[(1, 1)])
    walk = np.array([(1, 0), (0, 0), (0, 1), (0, 2), (1, 2)])
    pn = paper_pn(walk, grid, Target(dx=0, dy=0))
    np.testing.assert_allclose(pn, 1 / (5 - np.arange(5)))
