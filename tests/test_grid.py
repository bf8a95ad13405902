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
        ({"rows": 2, "cols": 3, "blocked": frozenset({(5, 5)})}, "outside"),
        ({"rows": 2, "cols": 3, "blocked": frozenset({(0, 0)})}, "start cell"),
    ],
)
def test_bad_grids_are_value_errors_naming_the_value(kwargs, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        Grid(**kwargs)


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
        ([(0, 1), (0, 0)], "step 0: the path must start at cell"),
        ([(0, 0), (0, 2)], "step 1: cell (0, 2) is not a 4-neighbour"),
        ([(0, 0), (1, 1)], "step 1: cell (1, 1) is not a 4-neighbour"),
        ([(0, 0), (0, 0)], "step 1: cell (0, 0) is not a 4-neighbour"),
        ([(0, 0), (0, 1), (0, 2), (0, 3)], "step 3: cell (0, 3) is outside"),
    ],
)
def test_bad_paths_name_the_step(cells, message):
    grid = Grid(rows=2, cols=3)
    with pytest.raises(PathError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        check_cells(cells, grid)
    assert info.value.index == int(message.split(":")[0].split()[1])


def test_bad_path_names_the_file_line():
    grid = Grid(rows=2, cols=3)
    with pytest.raises(PathError, match="line 7") as info:
        check_cells([(0, 0), (0, 1), (1, 2)], grid, lines=np.array([2, 5, 7]))
    assert info.value.line == 7
