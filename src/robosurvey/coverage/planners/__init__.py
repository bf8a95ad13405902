"""Coverage planners: lawn mower, flood fill and the probabilistic surveying planner.

Every planner is one function registered under its name (:func:`register`) that takes a
:class:`PlanRequest` and returns the path as an ``(K, 2)`` int64 array of ``(row, col)``
cells, starting at the requested cell, moving between 4-neighbours, never entering a blocked
cell, and visiting every free cell. :func:`plan` is the one typed entry point; :data:`PLANNERS`
lists the names once for the API, the command line, the report and the tests.

Examples
--------
>>> from robosurvey.coverage.grid import Grid
>>> plan("lawnmower", Grid(rows=2, cols=3)).tolist()
[[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]]
>>> plan("floodfill", Grid(rows=3, cols=3), start=(2, 2))[:4].tolist()
[[2, 2], [2, 1], [2, 0], [1, 0]]
"""

from __future__ import annotations

from robosurvey.coverage.planners.registry import (
    IMPROVING,
    PLANNERS,
    Planner,
    PlannerName,
    PlanRequest,
    Start,
    check_improvement,
    improvement,
    plan,
    plan_turns,
    planner_record,
    register,
    register_turns,
)

# importing the modules registers their planners
from robosurvey.coverage.planners import floodfill as _floodfill  # noqa: F401  # isort: skip
from robosurvey.coverage.planners import lawnmower as _lawnmower  # noqa: F401  # isort: skip
from robosurvey.coverage.planners import probabilistic as _probabilistic  # noqa: F401  # isort: skip
from robosurvey.coverage.planners import turns as _turns  # noqa: F401  # isort: skip
from robosurvey.coverage.planners.registry import check_registry  # isort: skip

check_registry()

__all__ = [
    "IMPROVING",
    "PLANNERS",
    "PlanRequest",
    "Planner",
    "PlannerName",
    "Start",
    "check_improvement",
    "improvement",
    "plan",
    "plan_turns",
    "planner_record",
    "register",
    "register_turns",
]
