"""PlanRequest checks its own fields: a request built by hand is held to what plan() checks."""

import numpy as np
import pytest

from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners.registry import MAX_BEAM, MAX_BUDGET, PlanRequest, plan
from robosurvey.errors import InputError, WrongTypeError
from robosurvey.robot import PAPER_ROBOT

GRID = Grid(rows=3, cols=4, cell_size=1.0)
BLOCKED = Grid.with_blocked(rows=3, cols=4, cell_size=1.0, blocked=[(0, 0)])
GOOD = {"grid": GRID, "target": Target(dx=0.5, dy=0.25), "sensor_range": 0.5, "start": (0, 0)}


def made(**changes):
    return PlanRequest(**{**GOOD, **changes})


def test_a_good_request_is_normalised():
    request = made(start=[np.int64(1), 2], budget=3, beam=np.int32(64), robot=PAPER_ROBOT)
    assert request.start == (1, 2) and all(type(v) is int for v in request.start)
    assert request.budget == 3.0 and type(request.budget) is float
    assert request.beam == 64 and type(request.beam) is int
    assert made(start="auto", budget=0, beam=0).start == "auto"
    assert made(sensor_range=2).sensor_range == 2.0


@pytest.mark.parametrize(
    ("field", "value", "error", "words"),
    [
        ("grid", None, WrongTypeError, "grid must be a Grid, got None"),
        ("grid", np.ones((3, 4), bool), WrongTypeError, "grid must be a Grid"),
        ("target", (0.5, 0.25), WrongTypeError, "target must be a Target, got tuple"),
        ("sensor_range", None, InputError, "sensor_range must be a number of metres"),
        ("sensor_range", -0.5, InputError, "must be positive and finite, got -0.5"),
        ("sensor_range", float("nan"), InputError, "positive and finite"),
        ("sensor_range", "0.5", InputError, "must be a number of metres, got '0.5'"),
        ("start", (3, 0), InputError, "start cell (3, 0) is outside the 3x4 grid"),
        ("start", (0, -1), InputError, "outside"),
        ("start", (0.5, 0), InputError, "start must be a (row, col) cell or 'auto'"),
        ("start", "corner", InputError, "got 'corner'"),
        ("start", None, InputError, "got None"),
        ("start", (True, 0), InputError, "got (True, 0)"),
        ("robot", "paper", WrongTypeError, "robot must be a RobotSpec, got str"),
        ("turn", "skid", InputError, "turn must be one of pivot, spin, got 'skid'"),
        ("budget", -1.0, InputError, f"seconds from 0 to {MAX_BUDGET:g}, got -1.0"),
        ("budget", float("nan"), InputError, "got nan"),
        ("budget", MAX_BUDGET, InputError, "budget must be"),
        ("budget", "10", InputError, "got '10'"),
        ("budget", True, InputError, "got True"),
        ("beam", -1, InputError, f"beam must be a whole number from 0 to {MAX_BEAM}, got -1"),
        ("beam", MAX_BEAM + 1, InputError, f"got {MAX_BEAM + 1}"),
        ("beam", 2.0, InputError, "got 2.0"),
        ("beam", False, InputError, "got False"),
    ],
)
def test_each_bad_field_is_refused_naming_it(field, value, error, words):
    with pytest.raises(error) as caught:
        made(**{field: value})
    assert isinstance(caught.value, ValueError)
    assert words in str(caught.value)


def test_the_limits_themselves_are_allowed():
    assert made(beam=MAX_BEAM).beam == MAX_BEAM
    assert made(budget=0.0).budget == 0.0
    assert made(budget=np.nextafter(MAX_BUDGET, 0)).budget < MAX_BUDGET


def test_a_blocked_start_is_refused():
    with pytest.raises(InputError, match=r"start cell \(0, 0\) is blocked"):
        made(grid=BLOCKED)
    assert made(grid=BLOCKED, start=(0, 1)).start == (0, 1)


def test_plan_gives_the_same_messages_as_the_request():
    for options, words in [
        ({"budget": -1.0}, "budget must be a number of seconds"),
        ({"beam": 2.5}, "beam must be a whole number"),
        ({"start": (9, 9)}, "outside the 3x4 grid"),
        ({"turn": "skid"}, "turn must be one of"),
        ({"budget": "x"}, "got 'x'"),
    ]:
        with pytest.raises(InputError, match=words):
            plan("probabilistic", GRID, **options)
