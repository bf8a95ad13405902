import re

import numpy as np
import pytest

from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of, world_from_cells
from robosurvey.errors import InputError, PathError


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rows": 0, "cols": 3}, "rows must be a positive integer, got 0"),
        ({"rows": 2.5, "cols": 3}, "rows must be a positive integer, got 2.5"),
        ({"rows": 2, "cols": True}, "cols must be a positive integer"),
        ({"rows": 2, "cols": 3, "cell_size": -1.0}, "cell size must be positive"),
        ({"rows": 2, "cols": 3, "cell_size": float("nan")}, "cell size must be positive"),
        ({"rows": 2, "cols": 3, "free": np.ones((3, 2), bool)}, "shape (2, 3), got (3, 2)"),
        ({"rows": 2, "cols": 3, "free": np.zeros((2, 3), bool)}, "no free cell"),
        ({"rows": 1, "cols": 2, "prior": [[1.0, -0.5]]}, "-0.5 at cell (0, 1)"),
        ({"rows": 1, "cols": 2, "prior": [[1.0, np.nan]]}, "nan at cell (0, 1)"),
        ({"rows": 1, "cols": 2, "prior": [[0.0, 0.0]]}, "sums to zero"),
        (
            {"rows": 1, "cols": 2, "free": [[True, False]], "prior": [[0.0, 5.0]]},
            "sums to zero",
        ),
    ],
)
def test_bad_grids_are_value_errors_naming_the_value(kwargs, message):
    with pytest.raises(InputError, match=re.escape(message)):
        Grid(**kwargs)


def test_blocked_cells_and_priors():
    grid = Grid.with_blocked(rows=2, cols=3, cell_size=1.0, blocked=[(0, 1), (1, 1)])
    assert grid.n_free == 4
    assert grid.area == 4.0
    assert not grid.is_free((0, 1))
    assert grid.is_free((1, 2))
    assert not grid.is_free((2, 0))
    np.testing.assert_allclose(grid.cell_weights(), [[0.25, 0, 0.25], [0.25, 0, 0.25]])
    with pytest.raises(InputError, match=r"blocked cell \(5, 5\) lies outside"):
        Grid.with_blocked(rows=2, cols=3, blocked=[(5, 5)])
    prior = [[1.0, 9.0, 1.0], [2.0, 9.0, 4.0]]  # the 9s lie on blocked cells: ignored
    weighted = Grid.with_blocked(
        rows=2, cols=3, cell_size=1.0, blocked=[(0, 1), (1, 1)], prior=prior
    )
    np.testing.assert_allclose(weighted.cell_weights(), [[0.125, 0, 0.125], [0.25, 0, 0.5]])
    assert not weighted.same_as(grid)
    assert grid.same_as(Grid.with_blocked(rows=2, cols=3, cell_size=1.0, blocked=[(1, 1), (0, 1)]))
    with pytest.raises(ValueError, match="read-only"):
        grid.free_mask()[0, 0] = False
    assert Grid(rows=2, cols=2, free=np.ones((2, 2), bool)).is_open


def test_world_frame_puts_columns_on_x_and_rows_on_y():
    grid = Grid(rows=2, cols=3, cell_size=0.5)
    np.testing.assert_allclose(
        world_from_cells([(0, 0), (1, 2)], grid), [[0.25, 0.25], [1.25, 0.75]]
    )


def test_object_larger_than_the_area_is_rejected():
    grid = Grid(rows=2, cols=3, cell_size=1.0)
    Target(dx=3.0, dy=2.0).check_fits(grid)
    with pytest.raises(InputError, match="larger than"):
        Target(dx=3.5, dy=0.1).check_fits(grid)
    with pytest.raises(InputError, match="non-negative"):
        Target(dx=-1.0, dy=0.1)


def test_sensor_range_defaults_to_half_a_cell():
    grid = Grid(rows=2, cols=2, cell_size=0.3)
    assert sensor_range_of(grid, None) == 0.15
    with pytest.raises(InputError, match="sensor range"):
        sensor_range_of(grid, 0.0)


@pytest.mark.parametrize(
    ("cells", "message"),
    [
        ([(0, 1), (0, 0)], "step 0: the path must start at cell (0, 0), got (0, 1)"),
        ([(0, 0), (0, 2)], "step 1: cell (0, 2) is not a 4-neighbour"),
        ([(0, 0), (1, 1)], "step 1: cell (1, 1) is not a 4-neighbour"),
        ([(0, 0), (0, 0)], "step 1: cell (0, 0) is not a 4-neighbour"),
        ([(0, 0), (0, 1), (0, 2), (0, 3)], "step 3: cell (0, 3) is outside"),
    ],
)
def test_bad_paths_name_the_step(cells, message):
    grid = Grid(rows=2, cols=3)
    with pytest.raises(PathError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        check_cells(cells, grid, start=(0, 0))
    assert info.value.index == int(message.split(":")[0].split()[1])


def test_paths_may_start_at_any_free_cell():
    grid = Grid.with_blocked(rows=2, cols=3, blocked=[(1, 1)])
    assert check_cells([(1, 2), (0, 2), (0, 1)], grid).tolist() == [[1, 2], [0, 2], [0, 1]]
    with pytest.raises(PathError, match=r"step 0: cell \(1, 1\) is blocked"):
        check_cells([(1, 1), (0, 1)], grid)


def test_bad_path_names_the_file_line():
    grid = Grid(rows=2, cols=3)
    with pytest.raises(PathError, match="line 7") as info:
        check_cells([(0, 0), (0, 1), (1, 2)], grid, lines=np.array([2, 5, 7]))
    assert info.value.line == 7


@pytest.mark.parametrize("text", ["15cmx7.5", "0.5x2cm", "15 cm x 7.5"])
def test_an_object_with_a_unit_on_one_side_only_is_refused(text):
    # the unitless side would be read in cells (7.5 cells, not 7.5 cm): refused, not guessed
    with pytest.raises(ValueError, match="both sides in cells or both with units"):
        Target.from_text(text, cell_size=0.3)
    assert Target.from_text("15cmx7.5cm", cell_size=0.3) == Target(dx=0.15, dy=0.075)
    assert Target.from_text("0.5x0.25", cell_size=0.3) == Target(dx=0.15, dy=0.075)
