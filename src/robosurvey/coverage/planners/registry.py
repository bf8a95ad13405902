"""The planner registry: one name per planner, one request type, one lookup function."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal, TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import PLANNERS, TURN_KINDS, PlannerName, TurnKind
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.coverage.planners.walks import component_labels, components, turn_points
from robosurvey.errors import InputError, UnknownNameError, expect
from robosurvey.robot import RobotSpec

__all__ = [
    "IMPROVING",
    "MAX_BEAM",
    "MAX_BUDGET",
    "PLANNERS",
    "Improvement",
    "PlanOptions",
    "PlanRequest",
    "Planner",
    "PlannerName",
    "Start",
    "check_connected",
    "check_improvement",
    "check_registry",
    "default_start",
    "improvement",
    "plan",
    "plan_turns",
    "planner_record",
    "register",
    "register_turns",
]


MAX_BEAM: Final = 1 << 16
"""The widest beam a request may ask for (a layer of that many states fits in memory)."""
MAX_BUDGET: Final = 1e9
"""Longest time budget of a planner's improvement [s] (a budget of 31 years is a typo)."""

IMPROVING: Final[frozenset[PlannerName]] = frozenset({"probabilistic"})
"""The planners with an improvement step, which ``budget`` and ``beam`` steer."""

Start = tuple[int, int] | Literal["auto"]
"""A start cell ``(row, col)``, or ``"auto"``: the planner picks the start."""


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanRequest:
    """Everything a planner is asked, checked by :func:`plan`.

    Attributes
    ----------
    grid
        The area: free mask and prior.
    target
        The object the path is optimised for.
    sensor_range
        R [m].
    start
        The start cell, or ``"auto"``.
    robot, turn
        When ``robot`` is given, planners that optimise the detection time do so in seconds
        (moves at the robot's straight speed, turns of the given kind), else in steps.
    budget
        Seconds a planner may spend improving its walk after building it (the probabilistic
        planner's tries stop when they are up, so a smaller budget tries less; 0: none);
        ``None`` for the planner's default, a fixed effort that does not depend on the
        machine.
    beam
        The widest beam of the improvement step's search on small maps (reproducible, unlike
        a budget); ``None`` for the planner's default, 0 for no search.
    """

    grid: Grid
    target: Target
    sensor_range: float
    start: Start
    robot: RobotSpec | None = None
    turn: TurnKind = "pivot"
    budget: float | None = None
    beam: int | None = None

    def __post_init__(self) -> None:
        """Check every field (a request built by hand is held to what :func:`plan` checks),
        and store the start as a tuple of ints and the budget as a float.

        Raises
        ------
        WrongTypeError
            ``grid`` not a :class:`Grid`, ``target`` not a :class:`Target`, ``robot`` neither
            None nor a :class:`RobotSpec`.
        InputError
            ``sensor_range`` not positive and finite, ``start`` neither ``"auto"`` nor a
            free cell of the grid, ``turn`` not a turn kind, ``budget`` not None or a number
            of seconds from 0 to :data:`MAX_BUDGET`, ``beam`` not None or a whole number from
            0 to :data:`MAX_BEAM`.
        """
        expect(self.grid, Grid, "grid")
        expect(self.target, Target, "target")
        if self.sensor_range is None:
            raise InputError("sensor_range must be a number of metres, got None")
        object.__setattr__(self, "sensor_range", sensor_range_of(self.grid, self.sensor_range))
        object.__setattr__(self, "start", _check_start(self.start, self.grid))
        if self.robot is not None:
            expect(self.robot, RobotSpec, "robot")
        if self.turn not in TURN_KINDS:
            raise InputError(f"turn must be one of {', '.join(TURN_KINDS)}, got {self.turn!r}")
        object.__setattr__(self, "budget", _check_budget(self.budget))
        object.__setattr__(self, "beam", _check_beam(self.beam))


def _check_budget(budget: object) -> float | None:
    if budget is None:
        return None
    if isinstance(budget, bool) or not isinstance(budget, int | float | np.integer | np.floating):
        budget_ok = False
    else:
        budget_ok = bool(0 <= budget < MAX_BUDGET)  # False for NaN
    if not budget_ok:
        raise InputError(
            f"budget must be a number of seconds from 0 to {MAX_BUDGET:g}, got {budget!r}"
        )
    return float(budget)  # type: ignore[arg-type]


def _check_beam(beam: object) -> int | None:
    if beam is None:
        return None
    if (
        isinstance(beam, bool)
        or not isinstance(beam, int | np.integer)
        or not 0 <= int(beam) <= MAX_BEAM
    ):
        raise InputError(f"beam must be a whole number from 0 to {MAX_BEAM}, got {beam!r}")
    return int(beam)


class PlanOptions(TypedDict, total=False):
    """The keyword options :func:`plan` and :func:`plan_turns` share (see :func:`plan`)."""

    sensor_range: float | None
    start: Start | None
    robot: RobotSpec | None
    turn: TurnKind
    budget: float | None
    beam: int | None


class Improvement(TypedDict, total=False):
    """The options that steer a planner's improvement step (see :func:`improvement`)."""

    budget: float | None
    beam: int | None


Planner = Callable[[PlanRequest], NDArray[np.int64]]
TurnsPlanner = Callable[[PlanRequest], NDArray[np.int64] | None]
_REGISTRY: dict[str, Planner] = {}
_TURNS: dict[str, TurnsPlanner] = {}


def register(name: PlannerName) -> Callable[[Planner], Planner]:
    """Register a planner function under ``name`` (which :data:`PlannerName` must list)."""

    def decorate(func: Planner) -> Planner:
        if name in _REGISTRY:
            raise RuntimeError(f"planner {name!r} registered twice")
        _REGISTRY[name] = func
        return func

    return decorate


def register_turns(name: PlannerName) -> Callable[[TurnsPlanner], TurnsPlanner]:
    """Register a planner's *turns function*: its path's turn points built without the cells
    (:mod:`robosurvey.coverage.planners.turns`), or ``None`` for a request it cannot do so."""

    def decorate(func: TurnsPlanner) -> TurnsPlanner:
        _TURNS[name] = func
        return func

    return decorate


def check_registry() -> None:
    """Every listed name has exactly one registered function (run once at import)."""
    if set(_REGISTRY) != set(PLANNERS):
        raise RuntimeError(f"planners registered {sorted(_REGISTRY)} but listed {PLANNERS}")


def default_start(grid: Grid) -> tuple[int, int]:
    """The default start cell: ``(0, 0)`` when free, else the first free cell row by row."""
    if grid.is_free((0, 0)):
        return (0, 0)
    first = int(np.argmax(grid.free_mask().ravel()))
    return (first // grid.cols, first % grid.cols)


def _check_start(start: object, grid: Grid) -> Start:
    if isinstance(start, str):
        if start != "auto":
            raise InputError(f"start must be a (row, col) cell or 'auto', got {start!r}")
        return "auto"
    try:
        row, col = (int(v) for v in start)  # type: ignore[attr-defined]
        whole = all(not isinstance(v, bool) and v == int(v) for v in start)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        whole = False
    if not whole:  # (0.5, 0) was taken as (0, 0)
        raise InputError(f"start must be a (row, col) cell or 'auto', got {start!r}")
    if not (0 <= row < grid.rows and 0 <= col < grid.cols):
        raise InputError(f"start cell ({row}, {col}) is outside the {grid.rows}x{grid.cols} grid")
    if not grid.is_free((row, col)):
        raise InputError(f"start cell ({row}, {col}) is blocked")
    return (row, col)


def check_connected(grid: Grid) -> None:
    """Raise :class:`InputError` naming the parts when the free cells are not 4-connected
    (a walk cannot reach every free cell)."""
    if grid.is_open:
        return
    _, label = component_labels(grid.free_mask())
    if label.any():  # a run not labelled by the first run: two parts at least
        parts = components(grid.free_mask())
        shown = ", ".join(
            f"{sum(b - a + 1 for _, a, b in part)} cells at ({part[0][0]}, {part[0][1]})"
            for part in parts[:4]
        )
        more = f" and {len(parts) - 4} more" if len(parts) > 4 else ""
        raise InputError(
            f"the free cells form {len(parts)} separate areas ({shown}{more}); "
            "a walk covers one 4-connected area"
        )


def check_improvement(
    planners: Sequence[str], *, budget: float | None = None, beam: int | None = None
) -> None:
    """Refuse a ``budget`` or ``beam`` that none of ``planners`` can honour.

    They steer an improvement step, which only the planners in :data:`IMPROVING` have; given
    to the others they would be ignored without a word. 0 asks for no improvement, which
    every planner honours (a loop over the planners may pass ``beam=0`` to each).

    Raises
    ------
    InputError
        A budget or beam other than ``None`` or 0, and no planner of ``planners`` in
        :data:`IMPROVING`; the message names the values and the planners.
    """
    given = [f"budget {budget:g} s" if budget else "", f"beam {beam}" if beam else ""]
    given = [g for g in given if g]
    if not given or any(name in IMPROVING for name in planners):
        return
    if not planners:
        which = "no planner runs"
    elif len(planners) == 1:
        which = f"the {planners[0]} planner has none"
    else:
        which = f"the {', '.join(planners)} planners have none"
    raise InputError(
        f"{' and '.join(given)} steer{'' if len(given) > 1 else 's'} the "
        f"{' and '.join(sorted(IMPROVING))} planner's improvement step; {which}"
    )


def improvement(name: str, *, budget: float | None = None, beam: int | None = None) -> Improvement:
    """``budget`` and ``beam`` for the planner ``name`` if it has an improvement step
    (:data:`IMPROVING`), none for the others: for a loop over several planners that steers
    the one that improves (``plan(name, grid, **improvement(name, beam=THOROUGH_BEAM))``)."""
    return {"budget": budget, "beam": beam} if name in IMPROVING else {}


def planner_record(
    name: str, *, start: Start | None = None, budget: float | None = None, beam: int | None = None
) -> dict[str, Any]:
    """The planner and the options a path was planned with, JSON-ready, as ``plan --out``
    and ``mission --json`` record them: ``planner``, and ``planner_options`` with ``start``
    (``[row, col]``, ``"auto"``, or null for :func:`default_start`), ``budget_s`` and ``beam``
    (null: the planner's default)."""
    given = start if start is None or isinstance(start, str) else [int(v) for v in start]
    return {
        "planner": name,
        "planner_options": {
            "start": given,
            "budget_s": None if budget is None else float(budget),
            "beam": beam,
        },
    }


def _request(
    name: str,
    grid: Grid,
    target: Target | None,
    *,
    sensor_range: float | None = None,
    start: Start | None = None,
    robot: RobotSpec | None = None,
    turn: TurnKind = "pivot",
    budget: float | None = None,
    beam: int | None = None,
) -> PlanRequest:
    """The checked request of :func:`plan` and :func:`plan_turns`."""
    if name not in _REGISTRY:
        raise UnknownNameError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    expect(grid, Grid, "grid")
    if target is None:
        target = Target.in_cells(0.5, 0.25, cell_size=grid.cell_size)
    request = PlanRequest(
        grid=grid,
        target=target,
        sensor_range=sensor_range_of(grid, sensor_range),
        start=default_start(grid) if start is None else start,
        robot=robot,
        turn=turn,
        budget=budget,
        beam=beam,
    )
    check_improvement((name,), budget=request.budget, beam=request.beam)
    check_connected(grid)
    return request


def plan_turns(
    name: str, grid: Grid, target: Target | None = None, **options: Unpack[PlanOptions]
) -> NDArray[np.int64]:
    """The path of :func:`plan` (same arguments) as its turn points ``(M + 1, 2)`` (start,
    each cell where the heading changes, end), built without the cells when the planner has
    a turns function for the request (the lawn mower on an open rectangle from a corner),
    else from them."""
    request = _request(name, grid, target, **options)
    fast = _TURNS.get(name)
    points = fast(request) if fast is not None else None
    if points is not None:
        return points
    return turn_points(_planned(name, request))


def plan(
    name: str, grid: Grid, target: Target | None = None, **options: Unpack[PlanOptions]
) -> NDArray[np.int64]:
    """Plan a path with the planner registered as ``name`` (one of :data:`PLANNERS`).

    Parameters
    ----------
    name
        The planner.
    grid
        The area (any free mask whose free cells are 4-connected; any prior).
    target
        The object the path is optimised for; default half a cell by a quarter cell.
    **options
        Keywords (:class:`PlanOptions`), all optional:

        - ``sensor_range``: R [m]; ``None`` for S / 2;
        - ``start``: start cell ``(row, col)``; ``None`` for :func:`default_start`;
          ``"auto"`` lets the planner choose;
        - ``robot``, ``turn``: optimise the expected detection time in seconds for this
          robot and turn kind (default ``"pivot"``);
        - ``budget``: seconds the planner may spend improving its walk after building it
          (a bound: its tries stop when they are up; 0: none; ``None``: the planner's
          default, a fixed effort);
        - ``beam``: the widest beam of the improvement step's search on small maps
          (``None``: the planner's default; 0: none).

        ``budget`` and ``beam`` other than 0 are for the planners with an improvement step
        (:data:`IMPROVING`); the others refuse them (:func:`check_improvement`).

    Returns
    -------
    ``(K, 2)`` int64 path, checked: it starts at the start cell, moves between 4-neighbours,
    never enters a blocked cell and visits every free cell.

    Raises
    ------
    UnknownNameError
        ``name`` is not a planner.
    InputError
        The start cell is outside the grid or blocked, the budget is not a non-negative
        number of seconds, the beam not a whole number from 0 to :data:`MAX_BEAM`, a budget
        or beam is given to a planner without an improvement step, or the free cells are not
        4-connected.
    ResourceError
        The grid is too big to plan on in the memory available or the time limit
        (:func:`~robosurvey.budgets.check_planner`); raised before the planner starts.
    """
    return _planned(name, _request(name, grid, target, **options))


def _planned(name: str, request: PlanRequest) -> NDArray[np.int64]:
    """Run a planner and check its path (a failed check is the planner's defect)."""
    from robosurvey.budgets import check_planner

    grid = request.grid
    check_planner(grid)
    cells = check_cells(
        _REGISTRY[name](request), grid, start=None if request.start == "auto" else request.start
    )
    seen = np.zeros(grid.shape, dtype=bool)
    seen[cells[:, 0], cells[:, 1]] = True
    if not np.array_equal(seen, grid.free_mask()):  # a planner's defect, not the user's
        raise RuntimeError(f"planner {name!r} left {int((grid.free_mask() & ~seen).sum())} cells")
    return cells
