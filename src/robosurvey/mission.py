"""The surveying robot end to end: plan, drive, count pulses, estimate, detect, report.

The paper's conclusion couples its two halves, "the surveying algorithm coupled with the
coordinate mapping technique". Here the planned cell path becomes a motion program, the
ground-truth simulator drives the true robot (with the error models of
:mod:`robosurvey.odometry.simulator`), its encoders are integrated by the chosen odometry
method, and hidden objects are detected when the *true* sensor footprint reaches them. The
robot reports the object's nearest point placed with its *estimated* pose, so the reporting
error is the odometry error at that moment.

With a wheel noise (Chong & Kleeman 1997; the robot spec's ``wheel_noise``) the estimate
carries its covariance (:mod:`robosurvey.odometry.uncertainty`), and each report its 95 %
ellipse: the pose's position covariance, with the heading's turning the sensor's offset added
(:func:`~robosurvey.odometry.uncertainty.point_covariances`). The mission counts the found
objects whose true point lies inside it (the normalised estimation error squared within the
chi-square 95 % quantile), which is about 95 % when the simulated noise is the one the robot
assumes and nothing else disturbs it.

Turns on one wheel move the axle centre off the line: a 90-degree pivot about the inner
wheel ends W/2 further along the old heading and W/2 along the new one. The robot therefore
stops W/2 short of the cell centre, pivots, and finds itself on the new centre line W/2
past the centre, so it drives W/2 less on the next leg: it stays on its tracks. A reversal
on one wheel is pivot, back up W, pivot. Turns on the spot need no compensation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_mission
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of, world_from_cells
from robosurvey.coverage.objects import first_contacts, nearest_points, random_objects
from robosurvey.coverage.planners import Start, plan, planner_record
from robosurvey.errors import InputError, expect
from robosurvey.odometry.simulator import (
    NO_ERRORS,
    STOP,
    STRAIGHT,
    Move,
    RobotErrors,
    Segment,
    Simulation,
    odometry_driven_program,
    simulate,
    wait,
)
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    Ellipse,
    ellipse,
    ellipses,
    integrate_with_covariance,
    nees,
    point_covariances,
)
from robosurvey.odometry.waypoints import DRIVES, Drive, Waypoint, waypoint_program
from robosurvey.progress import progress_bar
from robosurvey.robot import RobotSpec, TurnKind

__all__ = [
    "DRIVES",
    "Drive",
    "MissionResult",
    "ObjectReport",
    "path_moves",
    "path_waypoints",
    "run_mission",
    "started_on_the_clock",
]

if TYPE_CHECKING:
    from robosurvey.coverage.field import Field

Rng = np.random.Generator | int | None

_CHUNK = 100_000
"""Objects detected and reported at a time: a step of the progress bar."""


def _check_turns(grid: Grid, spec: RobotSpec, turns: str) -> None:
    """Refuse a turn kind other than pivot or spin, and pivots in cells too narrow for them."""
    if turns not in ("pivot", "spin"):
        raise InputError(f"turns must be 'pivot' or 'spin', got {turns!r}")
    if turns == "pivot" and grid.cell_size <= spec.wheel_separation:
        raise InputError(
            f"turns on one wheel need cells longer than the robot is wide ({grid.cell_size:g} m "
            f"<= {spec.wheel_separation:g} m); use spin turns"
        )


def path_moves(
    cells: NDArray[np.int64], grid: Grid, spec: RobotSpec, *, turns: TurnKind
) -> list[Move]:
    """The cell path as straight legs and 90-degree turns, compensated for pivot turns.

    Consecutive moves in one direction make one leg. The robot starts facing its first move.
    With single-channel encoders, a stop of one estimation interval is made before and after
    any move that runs a wheel backwards (a spin, a back-up), so that no interval mixes a
    wheel's directions, which such encoders cannot tell apart.
    """
    return _legs(cells, grid, spec, turns=turns)[0]


@dataclass(frozen=True, slots=True, kw_only=True)
class _Leg:
    """One straight leg of :func:`path_moves`: its length [m] and how far along it [m] lies
    the centre of each cell it enters (a cell side apart, less a pivot's compensation)."""

    length: float
    centres: NDArray[np.float64]


def _legs(
    cells: NDArray[np.int64], grid: Grid, spec: RobotSpec, *, turns: TurnKind
) -> tuple[list[Move], list[_Leg]]:
    """:func:`path_moves` and its legs, in order."""
    moves = np.diff(cells, axis=0)
    if len(moves) == 0:
        return [], []
    _check_turns(grid, spec, turns)
    s, half = grid.cell_size, spec.wheel_separation / 2
    # legs: (direction, number of cells)
    legs: list[tuple[tuple[int, int], int]] = []
    for m in map(tuple, moves.tolist()):
        if legs and legs[-1][0] == m:
            legs[-1] = (m, legs[-1][1] + 1)
        else:
            legs.append((m, 1))
    pause = spec.encoder == "single"
    out: list[Move] = []
    straights: list[_Leg] = []
    shorten_next = 0.0
    for i, (direction, count) in enumerate(legs):
        length = count * s - shorten_next
        centres = np.arange(1.0, count + 1) * s - shorten_next
        shorten_next = 0.0
        turn = _turn(direction, legs[i + 1][0]) if i + 1 < len(legs) else 0
        if turn and turns == "pivot":
            length -= half
            shorten_next = half
        out.append(("straight", length))
        straights.append(_Leg(length=length, centres=centres))
        if not turn:
            continue
        if turns == "spin":
            out += _paused([("spin", turn * math.pi / 2)], pause)
        elif abs(turn) == 1:
            out.append(("pivot", turn * math.pi / 2))
        else:  # reversal on one wheel: pivot, back up W, pivot
            out += _paused(
                [("pivot", math.pi / 2), ("straight", -2 * half), ("pivot", math.pi / 2)], pause
            )
    return out, straights


_HAIR: Final = 1e-9
"""How long after an estimation instant [s] a move started on the clock begins, so that
floating-point rounding of the summed durations never puts its start before the instant."""


def started_on_the_clock(program: Sequence[Segment], interval: float) -> list[Segment]:
    """``program`` with every move started at an estimation instant ``k T``: a wait fills the
    rest of the interval in which the move before ended (none when it ended on an instant).

    A controller that runs on the estimator's clock starts each move at a tick; the move
    still ends at the pulse that completes it (:func:`~robosurvey.odometry.simulator.end_move`).
    So no estimation interval holds two moves: each is one arc followed, at most, by a stop,
    which the odometry integrates without the error of an interval that is no arc (eq. 16's
    bound each). The waits change no pulse and no pose, only when things happen.
    """
    return _timed(program, interval)[0]


def _timed(
    program: Sequence[Segment], interval: float | None
) -> tuple[list[Segment], NDArray[np.float64]]:
    """``program`` as the robot drives it, and when ``(len(program),)`` each of its segments
    ends [s]: with the waits of :func:`started_on_the_clock` when ``interval`` [s] is given,
    as it is driven otherwise (each segment started when the one before ends)."""
    out: list[Segment] = []
    ends: list[float] = []
    t = 0.0  # summed as the simulator sums the durations
    for segment in program:
        if interval is not None and segment.movement != STOP and segment.duration > 0:
            k = math.floor(t / interval)
            if t - k * interval > 2 * _HAIR:  # after the tick by more than a hair: wait
                gap = (k + 1) * interval + _HAIR - t
                out.append(wait(gap))
                t += gap
        out.append(segment)
        t += segment.duration
        ends.append(t)
    return out, np.array(ends, dtype=np.float64)


def _arrivals_closed_loop(
    waypoints: Sequence[Waypoint], reached: NDArray[np.int64], ends: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(K,)`` when the robot reaches each cell of the path [s], the start cell at 0: the end
    of the last segment driven on reaching the cell's waypoint (the back-up waypoints of a
    reversal are no cell's), from ``ends`` (:func:`_timed`) and
    :attr:`~robosurvey.odometry.waypoints.WaypointDrive.reached`."""
    steps = reached[[not w.backward for w in waypoints]]
    driven = np.concatenate([[0.0], ends])
    return np.concatenate([[0.0], driven[steps]])


def _arrivals_open_loop(
    legs: Sequence[_Leg], program: Sequence[Segment], ends: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(K,)`` when the robot reaches each cell of the path [s], the start cell at 0: along
    each leg's straight segment (the forward straights of ``program``, one a leg, in order),
    at constant wheel rates, the time is in proportion to the distance to the cell's centre,
    up to the leg's end (a pivot's stop, W/2 short of the centre)."""
    forward = [
        i for i, g in enumerate(program) if g.movement == STRAIGHT and g.left > 0 and g.right > 0
    ]
    if len(forward) != len(legs):  # pragma: no cover - a leg shorter than half a pulse
        raise InputError(
            f"a leg of the path is too short for the encoder to drive ({len(forward)} straight "
            f"segments for {len(legs)} legs)"
        )
    times = [0.0]
    for leg, i in zip(legs, forward, strict=True):
        duration = program[i].duration
        start = ends[i] - duration
        times += (start + np.minimum(leg.centres / leg.length, 1.0) * duration).tolist()
    return np.array(times, dtype=np.float64)


def _turn(a: tuple[int, int], b: tuple[int, int]) -> int:
    """Quarter turns from move a to move b: +1 left, -1 right, 2 reversal, 0 none.

    Moves are (drow, dcol); rows run along +y and columns along +x, so a move's heading
    vector is (dcol, drow) and the cross product gives the sense."""
    cross = a[1] * b[0] - a[0] * b[1]
    dot = a[0] * b[0] + a[1] * b[1]
    if dot == 1:
        return 0
    if dot == -1:
        return 2
    return 1 if cross > 0 else -1


def _paused(moves: list[Move], pause: bool) -> list[Move]:
    return [("wait", 1.0), *moves, ("wait", 1.0)] if pause else moves


def path_waypoints(
    cells: NDArray[np.int64], grid: Grid, spec: RobotSpec, *, turns: TurnKind
) -> list[Waypoint]:
    """The cell path as waypoints for :func:`~robosurvey.odometry.waypoints.waypoint_program`.

    Every cell centre the path enters is a waypoint, so that the robot re-aims at each cell
    (the heading correction along a leg), turning on one wheel to keep its heading; heading
    corrections are pivots whatever ``turns`` says, since a pivot never runs a wheel
    backwards. At a corner a robot that pivots stops W/2 short of the centre, pivots towards
    the next waypoint and arrives on the new centre line W/2 past the centre (the
    compensation of :func:`path_moves`); a reversal on one wheel is a pivot, a back-up to the
    point W/2 on the right of the centre, and a pivot. A robot that spins turns at the centre.
    """
    _check_turns(grid, spec, turns)
    half = spec.wheel_separation / 2
    centres = world_from_cells(cells, grid)
    steps = np.diff(cells, axis=0).tolist()
    out: list[Waypoint] = []
    kind: TurnKind = "pivot"
    nominal = 0.0  # the planned turn before heading for the next waypoint
    for i in range(1, len(cells)):
        centre = centres[i]
        a, b = steps[i - 1]
        turn = _turn((a, b), (steps[i][0], steps[i][1])) if i < len(steps) else 0
        if turn == 0 or turns == "spin":
            out.append(Waypoint(point=(centre[0], centre[1]), turn=kind, nominal=nominal))
        else:
            ux, uy = float(b), float(a)  # the leg's heading: a move (drow, dcol) is (dcol, drow)
            stop = (centre[0] - half * ux, centre[1] - half * uy)
            out.append(Waypoint(point=stop, turn=kind, nominal=nominal))
            if turn == 2:  # pivot left, back up W, pivot left
                back = (centre[0] + half * uy, centre[1] - half * ux)
                out.append(Waypoint(point=back, nominal=math.pi / 2, backward=True))
        kind = turns if turn else "pivot"
        nominal = {0: 0.0, 1: math.pi / 2, -1: -math.pi / 2, 2: math.pi}[turn]
        if turn == 2 and turns == "pivot":
            nominal = math.pi / 2
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class ObjectReport:
    """One hidden object: where it is, when it was found, where the robot says it is."""

    object: tuple[float, float, float]
    detected: bool
    detection_time: float | None
    true_point: tuple[float, float] | None
    reported_point: tuple[float, float] | None
    covariance: tuple[float, float, float] | None = None
    """(xx, xy, yy) [m^2] of the reported point, when the robot knows its wheel noise."""

    @property
    def ellipse(self) -> Ellipse | None:
        """The reported point's 95 % ellipse."""
        if self.covariance is None:
            return None
        xx, xy, yy = self.covariance
        return ellipse([[xx, xy], [xy, yy]])

    @property
    def inside(self) -> bool | None:
        """Whether the true point lies inside the reported point's 95 % ellipse."""
        if self.covariance is None or self.true_point is None or self.reported_point is None:
            return None
        xx, xy, yy = self.covariance
        error = np.subtract(self.true_point, self.reported_point)
        return bool(nees(error[None], [[[xx, xy], [xy, yy]]])[0] <= CHI2_2D_95)

    @property
    def error(self) -> float | None:
        """Distance between the reported and the true nearest point [m]."""
        if self.true_point is None or self.reported_point is None:
            return None
        return math.dist(self.true_point, self.reported_point)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        e = self.ellipse
        return _report_dict(self, None if e is None else (e.major, e.minor, e.angle), self.inside)


def _report_dict(
    report: ObjectReport, axes: tuple[float, float, float] | None, inside: bool | None
) -> dict[str, Any]:
    """The JSON of one report, given its 95 % ellipse's (semi-major [m], semi-minor [m],
    angle [rad]) and whether it holds the true point (computed for many reports at once by
    :meth:`MissionResult.to_dict`)."""
    return {
        "object_xy_angle": list(report.object),
        "detected": report.detected,
        "detection_time_s": report.detection_time,
        "true_xy_m": None if report.true_point is None else list(report.true_point),
        "reported_xy_m": None if report.reported_point is None else list(report.reported_point),
        "error_m": report.error,
        "covariance_xx_xy_yy_m2": None if report.covariance is None else list(report.covariance),
        "ellipse_95": None
        if axes is None
        else {"semi_major_m": axes[0], "semi_minor_m": axes[1], "angle_rad": axes[2]},
        "inside_ellipse_95": inside,
    }


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionResult:
    """Everything a mission produced; see :func:`run_mission`."""

    grid: Grid
    target: Target
    planner: str
    drive: Drive
    cells: NDArray[np.int64]
    moves: list[Move]
    simulation: Simulation
    estimate: NDArray[np.float64]
    objects: tuple[ObjectReport, ...]
    explored_fraction: float
    planned_fraction: float
    missed_cells: NDArray[np.int64]
    plan_curve: tuple[NDArray[np.float64], NDArray[np.float64]]
    """``(K,)`` when the driven program reaches each cell of the path [s], and the plan's
    exact probability of detection by then (the cumulative sum over the cells)."""
    true_curve: tuple[NDArray[np.float64], NDArray[np.float64]]
    """``(N + 1,)`` the estimation instants [s], and the fraction of the Monte Carlo objects
    the true footprint had met by each."""
    covariances: NDArray[np.float64] | None = None
    """``(N + 1, 6)`` compact covariances of the estimate, when the robot knows its noise."""
    start: Start | None = None
    """The start cell the planner was given (None: its default; ``cells[0]`` is the cell it
    started from), with ``budget`` and ``beam``: the planner's options, as the JSON records
    them (:func:`~robosurvey.coverage.planners.planner_record`)."""
    budget: float | None = None
    beam: int | None = None
    found_covariances: NDArray[np.float64] | None = field(init=False, repr=False, compare=False)
    """``(M, 2, 2)`` covariances [m^2] of the found objects' reported points (from each
    report's (xx, xy, yy), built once with the result), or None when the robot knows no
    wheel noise: what :attr:`ellipses`, :attr:`ellipse_coverage` and :meth:`to_dict` use."""

    def __post_init__(self) -> None:
        blocks = None
        if self.covariances is not None:
            compact = np.array(
                [o.covariance for o in self.objects if o.detected], dtype=np.float64
            ).reshape(-1, 3)
            blocks = np.empty((len(compact), 2, 2))
            blocks[:, 0, 0], blocks[:, 1, 1] = compact[:, 0], compact[:, 2]
            blocks[:, 0, 1] = blocks[:, 1, 0] = compact[:, 1]
        object.__setattr__(self, "found_covariances", blocks)

    @property
    def found(self) -> NDArray[np.intp]:
        """``(M,)`` indices into :attr:`objects` of the found objects, in order."""
        return np.flatnonzero([o.detected for o in self.objects])

    def _inside(self, blocks: NDArray[np.float64]) -> NDArray[np.bool_]:
        """``(M,)`` whether each found object's true point lies inside its 95 % ellipse
        (:attr:`ObjectReport.inside`, all found objects at once)."""
        points = [(o.true_point, o.reported_point) for o in self.objects if o.detected]
        pairs = np.array(points, dtype=np.float64).reshape(-1, 2, 2)
        inside: NDArray[np.bool_] = nees(pairs[:, 0] - pairs[:, 1], blocks) <= CHI2_2D_95
        return inside

    @property
    def ellipses(self) -> NDArray[np.float64] | None:
        """``(M, 3)`` semi-major [m], semi-minor [m] and angle [rad] of the found objects'
        95 % ellipses (:attr:`ObjectReport.ellipse`, one eigen-decomposition of them all),
        or None when the robot knows no wheel noise."""
        blocks = self.found_covariances
        return None if blocks is None else ellipses(blocks)

    @property
    def ellipse_coverage(self) -> tuple[int, int] | None:
        """(found objects whose true point is inside their 95 % ellipse, found objects)."""
        blocks = self.found_covariances
        if blocks is None:
            return None
        return int(np.count_nonzero(self._inside(blocks))), len(blocks)

    @property
    def reporting_errors(self) -> NDArray[np.float64]:
        """The reporting error [m] of each found object, in order."""
        return np.array([o.error for o in self.objects if o.error is not None], dtype=np.float64)

    @property
    def drift(self) -> NDArray[np.float64]:
        """``(N + 1,)`` distance between estimated and true position at each sample [m]."""
        d: NDArray[np.float64] = np.hypot(*(self.estimate[:, :2] - self.simulation.poses[:, :2]).T)
        return d

    def to_dict(self, area: Field | None = None) -> dict[str, Any]:
        """The JSON of ``robosurvey mission``.

        Positions are in the grid frame (cell (0, 0)'s outer corner at the origin, x along the
        columns). With ``area``, the field the grid was rasterised from, each object also
        carries ``area_frame``: its centre, true and reported points in the area's metric
        frame (``*_xy_m``; the input's own metres for a local area) and, for a geo-referenced
        area, in the input's frame (``*_world``, axes ``world_axes``), as ``plan --out``
        writes a path; the object's angle turned by the grid's (``angle_rad``).
        """
        drift = self.drift
        errors = self.reporting_errors
        # the found objects' ellipses and inside tests in one pass; None for the others
        axes: list[tuple[float, float, float] | None] = [None] * len(self.objects)
        inside: list[bool | None] = [None] * len(self.objects)
        coverage = None
        blocks = self.found_covariances
        if blocks is not None:
            held = self._inside(blocks)
            rows = zip(self.found.tolist(), ellipses(blocks).tolist(), held.tolist(), strict=True)
            for i, a, h in rows:
                axes[i], inside[i] = (a[0], a[1], a[2]), h
            count, found = int(np.count_nonzero(held)), len(held)
            coverage = {
                "inside": count,
                "found": found,
                "fraction": count / found if found else None,
            }
        reports = [
            _report_dict(o, a, h) for o, a, h in zip(self.objects, axes, inside, strict=True)
        ]
        frames: dict[str, Any] = {}
        if area is not None:
            if not area.grid.same_as(self.grid):
                raise InputError("the field's grid is not the grid the mission surveyed")
            frames["field"] = area.to_dict()
            if area.frame.is_georeferenced:
                frames["world_axes"] = list(area.frame.world_axes)
            for report, in_area in zip(reports, _in_area(self.objects, area), strict=True):
                report["area_frame"] = in_area
        return {
            "grid": {
                "rows": self.grid.rows,
                "cols": self.grid.cols,
                "cell_size_m": self.grid.cell_size,
            },
            **frames,
            **planner_record(self.planner, start=self.start, budget=self.budget, beam=self.beam),
            "start_cell": self.cells[0].tolist(),
            "drive": self.drive,
            "duration_s": float(self.simulation.times[-1]),
            "objects": reports,
            "reporting_error_m": {
                "mean": float(np.mean(errors)) if len(errors) else None,
                "max": float(np.max(errors)) if len(errors) else None,
            },
            "drift": {"final_m": float(drift[-1]), "max_m": float(drift.max())},
            "ellipse_coverage": coverage,
            "explored": {
                "plan_fraction": self.planned_fraction,
                "true_fraction": self.explored_fraction,
                "missed_cells": self.missed_cells.tolist(),
            },
            "curves": {
                "plan": {
                    "time_s": self.plan_curve[0].tolist(),
                    "cdf": self.plan_curve[1].tolist(),
                },
                "true": {
                    "time_s": self.true_curve[0].tolist(),
                    "cdf": self.true_curve[1].tolist(),
                },
            },
        }


def _in_area(objects: Sequence[ObjectReport], area: Field) -> list[dict[str, Any]]:
    """Each report's positions in the area's frames (:meth:`MissionResult.to_dict`), every
    point transformed at once."""
    names = ("object", "true", "reported")
    points = [[o.object[:2], o.true_point, o.reported_point] for o in objects]
    given = np.array([[p is not None for p in row] for row in points], dtype=bool).reshape(-1, 3)
    xy = np.array([p for row in points for p in row if p is not None], dtype=np.float64)
    metric = area.placement.metric_from_grid(xy.reshape(-1, 2))
    world = area.frame.world_from_metric(metric) if area.frame.is_georeferenced else None
    out: list[dict[str, Any]] = []
    k = 0
    for o, row in zip(objects, given.tolist(), strict=True):
        doc: dict[str, Any] = {"angle_rad": o.object[2] + area.placement.angle}
        for name, present in zip(names, row, strict=True):
            doc[f"{name}_xy_m"] = metric[k].round(9).tolist() if present else None
            if world is not None:
                doc[f"{name}_world"] = world[k].round(12).tolist() if present else None
            k += present
        out.append(doc)
    return out


def _coverage(
    grid: Grid, poses: NDArray[np.float64], reach: float, per_cell: int = 8
) -> NDArray[np.float64]:
    """Per free cell (in :func:`numpy.argwhere` order), the fraction of it that the footprint
    squares at ``poses`` covered, sampled at ``per_cell x per_cell`` points."""
    offsets = (np.arange(per_cell) + 0.5) / per_cell
    free = np.argwhere(grid.free_mask())
    gx, gy = np.meshgrid(offsets, offsets)
    unit = np.stack([gx.ravel(), gy.ravel()], axis=1)
    points = ((free[:, None, ::-1] + unit[None]) * grid.cell_size).reshape(-1, 2)
    as_objects = np.column_stack([points, np.zeros(len(points))])
    hit = first_contacts(as_objects, Target(dx=0, dy=0), poses, reach, grid.cell_size) >= 0
    covered: NDArray[np.float64] = hit.reshape(len(free), -1).mean(axis=1)
    return covered


def run_mission(
    grid: Grid,
    spec: RobotSpec,
    *,
    planner: str = "probabilistic",
    target: Target | None = None,
    sensor_range: float | None = None,
    start: Start | None = None,
    budget: float | None = None,
    beam: int | None = None,
    turns: TurnKind = "pivot",
    truth: RobotSpec | None = None,
    errors: RobotErrors = NO_ERRORS,
    method: str = "exact",
    wheel_noise: float | None = None,
    objects: int = 10,
    curve_objects: int = 5000,
    drive: Drive = "closed-loop",
    on_the_clock: bool = True,
    rng: Rng = None,
    progress: bool = False,
) -> MissionResult:
    """Plan, drive, estimate and detect.

    Parameters
    ----------
    grid, spec
        The area and the robot as it believes itself to be (calibration included).
    truth
        The robot as built, before ``errors`` (default: ``spec`` with its wheel-diameter
        multipliers reset; give the nominal spec when ``spec`` carries a calibrated wheelbase).
    planner, target, sensor_range
        As for :func:`robosurvey.coverage.planners.plan`; ``target`` defaults to half a cell by
        a quarter cell. The planner is given the robot and the turn kind, so a planner that
        optimises the detection time does so in seconds, turns included.
    start
        The start cell ``(row, col)``, ``"auto"`` for the planner's choice, or None for the
        planner's default (:func:`~robosurvey.coverage.planners.plan`'s ``start``).
    budget, beam
        The probabilistic planner's improvement step, as for
        :func:`~robosurvey.coverage.planners.plan` (None: its own choice).
    turns
        ``pivot`` (one wheel, compensated to stay on track) or ``spin``.
    method
        Odometry method.
    wheel_noise
        The wheel noise the estimate's covariance assumes [m] (default the spec's); 0 gives
        no covariance and no ellipses. The simulated robot's own noise is
        ``errors.wheel_noise``.
    objects
        Hidden objects to find and report.
    curve_objects
        Objects drawn (from an independent stream) for the true run's detection curve.
    drive
        ``closed-loop`` (default): the robot steers by its odometry from waypoint to
        waypoint (:func:`path_waypoints`, :func:`~robosurvey.odometry.waypoints.waypoint_program`);
        ``open-loop``: it drives the relative moves of :func:`path_moves`, each ended at the
        pulse nearest its goal, and the turns' quantization adds up.
    on_the_clock
        Start every move at an estimation instant (:func:`started_on_the_clock`), as a
        controller running on the estimator's clock does (default); False starts each move
        the moment the one before ends, so that an estimation interval can hold the end of
        one move and the start of the next, which the odometry integrates as one arc.
    rng
        Seed or Generator for slip, bumps and objects.
    progress
        Show a bar of the mission's stages on stderr (plan, drive and estimate, detect the
        objects a hundred thousand at a time, the explored area, the detection curve).

    Raises
    ------
    ResourceError
        The mission would not fit in the memory available or take longer than the time
        limit (:func:`~robosurvey.budgets.check_mission`); raised before it plans.
    """
    if isinstance(objects, bool) or not isinstance(objects, int) or objects < 0:
        raise InputError(f"objects must be a non-negative integer, got {objects!r}")
    if drive not in DRIVES:
        raise InputError(f"drive must be one of {', '.join(DRIVES)}, got {drive!r}")
    expect(grid, Grid, "grid")
    expect(spec, RobotSpec, "spec")
    expect(errors, RobotErrors, "errors")
    check_mission(grid, objects=objects)
    generator = np.random.default_rng(rng)
    target = Target.in_cells(0.5, 0.25, cell_size=grid.cell_size) if target is None else target
    expect(target, Target, "target").check_fits(grid)
    reach = sensor_range_of(grid, sensor_range)
    stages = ("plan", "drive and estimate", "detect objects", "explored area", "detection curve")
    chunks = max(1, -(-objects // _CHUNK))  # the objects are detected a chunk at a time
    with progress_bar(progress, total=len(stages) - 1 + chunks, unit="step") as bar:
        bar.set_description(stages[0])
        cells = check_cells(
            plan(
                planner,
                grid,
                target,
                sensor_range=reach,
                start=start,
                robot=spec,
                turn=turns,
                budget=budget,
                beam=beam,
            ),
            grid,
        )
        if len(cells) < 2:
            raise InputError("a one-cell area needs no mission")
        start_xy = world_from_cells(cells[:1], grid)[0]
        heading = math.atan2(*(cells[1] - cells[0]))  # (drow, dcol)
        pose = (float(start_xy[0]), float(start_xy[1]), heading)
        bar.update()
        bar.set_description(stages[1])
        waypoints = path_waypoints(cells, grid, spec, turns=turns)
        clock = spec.needed("interval", "a mission on the clock") if on_the_clock else None
        if drive == "closed-loop":
            driven = waypoint_program(waypoints, spec, pose=pose)
            moves = driven.moves
            program, ends = _timed(driven.program, clock)
            plan_times = _arrivals_closed_loop(waypoints, driven.reached, ends)
        else:
            moves, legs = _legs(cells, grid, spec, turns=turns)
            untimed = odometry_driven_program(moves, spec)
            program, ends = _timed(untimed, clock)
            plan_times = _arrivals_open_loop(legs, untimed, ends)
        exact = replace(spec, left_scale=1.0, right_scale=1.0)  # the spec without wheel error
        truth_spec = truth if truth is not None else exact
        sim = simulate(program, truth_spec, errors=errors, pose=pose, rng=generator)
        directions = None if spec.encoder == "quadrature" else sim.directions
        noise = spec.wheel_noise if wheel_noise is None else wheel_noise
        estimate, propagated = integrate_with_covariance(
            sim.counts[:, 0],
            sim.counts[:, 1],
            spec,
            method=method,
            directions=directions,
            pose=pose,
            wheel_noise=noise,
        )
        covariances = propagated if noise > 0 else None
        bar.update()
        bar.set_description(stages[2])
        hidden = random_objects(grid, objects, generator)
        reports: list[ObjectReport] = []
        for chunk in range(chunks):
            part = hidden[chunk * _CHUNK : (chunk + 1) * _CHUNK]
            reports.extend(_reports(part, target, reach, grid, sim, estimate, covariances))
            bar.update()
        bar.set_description(stages[3])
        # explored area: the true run against the plan driven exactly (on the cell centre lines,
        # the turns compensated, no pulse quantization, no wheel error), so that what drift and
        # quantization cost is separated from the corners that pivot turns leave anyway
        ideal = waypoint_program(waypoints, exact, pose=pose, stopping="interpolated").program
        planned = simulate(ideal, exact, pose=pose)
        covered = _coverage(grid, sim.poses, reach)
        reference = _coverage(grid, planned.poses, reach)
        missed = np.argwhere(grid.free_mask())[(reference >= 0.5) & (covered < 0.5)]
        bar.update()
        bar.set_description(stages[4])
        # detection curves over time: the plan's exact curve, the true run's by Monte Carlo
        p = detection_probabilities(cells, grid, target, sensor_range=reach)
        curve_rng = np.random.default_rng(generator.integers(2**63))
        sample = random_objects(grid, curve_objects, curve_rng)
        hit = first_contacts(sample, target, sim.poses, reach, grid.cell_size)
        found_times = np.sort(sim.times[hit[hit >= 0]])
        grid_times = sim.times
        true_cdf = np.searchsorted(found_times, grid_times, side="right") / max(curve_objects, 1)
        bar.update()
        return MissionResult(
            grid=grid,
            target=target,
            planner=planner,
            drive=drive,
            cells=cells,
            moves=moves,
            simulation=sim,
            estimate=estimate,
            objects=tuple(reports),
            explored_fraction=float(covered.mean()),
            planned_fraction=float(reference.mean()),
            missed_cells=missed,
            plan_curve=(plan_times, np.cumsum(p)),
            true_curve=(grid_times, true_cdf),
            covariances=covariances,
            start=start,
            budget=budget,
            beam=beam,
        )


def _reports(
    hidden: NDArray[np.float64],
    target: Target,
    reach: float,
    grid: Grid,
    sim: Simulation,
    estimate: NDArray[np.float64],
    covariances: NDArray[np.float64] | None,
) -> tuple[ObjectReport, ...]:
    """Each hidden object's report: found at the first sample whose true footprint meets it,
    its nearest point measured from the true pose (in the robot's frame, as the sensor sees
    it) and placed with the estimated pose; all found objects at once."""
    first = first_contacts(hidden, target, sim.poses, reach, grid.cell_size)
    found = first >= 0
    k = first[found]
    true_pose, est_pose = sim.poses[k], estimate[k]
    points = nearest_points(hidden[found], target, true_pose[:, :2])
    offsets = _turned(points - true_pose[:, :2], -true_pose[:, 2])  # what the sensor measures
    seen = _turned(offsets, est_pose[:, 2])
    reported = est_pose[:, :2] + seen
    point_cov = None if covariances is None else point_covariances(covariances[k], seen)
    times = sim.times[k]
    out = []
    j = 0
    for obj, hit in zip(hidden.tolist(), found.tolist(), strict=True):
        if not hit:
            out.append(
                ObjectReport(
                    object=tuple(obj),
                    detected=False,
                    detection_time=None,
                    true_point=None,
                    reported_point=None,
                )
            )
            continue
        covariance = None
        if point_cov is not None:
            (xx, xy), (_, yy) = point_cov[j].tolist()
            covariance = (xx, xy, yy)
        out.append(
            ObjectReport(
                object=tuple(obj),
                detected=True,
                detection_time=float(times[j]),
                true_point=tuple(points[j].tolist()),
                reported_point=tuple(reported[j].tolist()),
                covariance=covariance,
            )
        )
        j += 1
    return tuple(out)


def _turned(v: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(M, 2)`` vectors turned by ``(M,)`` angles [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)
