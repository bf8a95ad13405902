"""Driving to waypoints on the robot's own odometry: the closed loop of a surveying robot.

A program of relative moves (:func:`~robosurvey.odometry.simulator.odometry_driven_program`:
a straight of so many metres, a turn of so many degrees) is open loop: each move ends at the
encoder pulse nearest its goal, so every turn leaves a heading error of up to half a pulse
(R / W, 2.1 degrees on the paper's robot) and the errors of successive turns add up. A robot
that surveys a grid steers by its position estimate instead. For each waypoint, from the pose
its odometry estimates, it

1. turns so that it heads for the waypoint: to the absolute heading of the line from its
   position to the waypoint (a spin), or of the line through the waypoint tangent to the
   circle its axle centre describes about the stopped wheel (a pivot, which moves the axle
   centre as it turns);
2. drives the distance its estimate says is left, measured along its heading.

Both moves end at the pulse whose odometry reading is nearest their goal (none at all when
that is nearer, so a heading that is already right within half a pulse is kept), as
:func:`~robosurvey.odometry.simulator.end_move` says. Waypoints a cell apart along a straight
leg therefore make the heading correction along the leg: each one re-aims at the next, so the
heading is never off by more than the quantization of one aim and the error in the estimate.

The controller runs faster than the estimation interval T (as the simulator's stopping
assumes): it reads the pulses at the end of each move and integrates them as one arc (the
exact method; a move runs its wheels at constant rates, so the arc is what its pulses say).
Encoders count the wheels' rotation, which the commands fix, so the controller's estimate
and its every decision depend on the commands alone: wheel errors (E_d, E_b, slip, bumps,
wheel noise) move the true robot away from the estimate without the controller seeing it,
and the whole program can be planned here and driven once by
:func:`~robosurvey.odometry.simulator.simulate` from the true start pose, which is the same
as driving it leg by leg from each leg's true end state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import DRIVES, TURN_KINDS, Drive, TurnKind
from robosurvey.errors import InputError
from robosurvey.odometry.methods import Pose, integrate_travel
from robosurvey.odometry.scrub import scrubbed_pair
from robosurvey.odometry.simulator import (
    Move,
    Segment,
    Stopping,
    check_stopping,
    end_move,
    pulse_count,
    wait,
)
from robosurvey.robot import RobotSpec

__all__ = ["DRIVES", "Drive", "Waypoint", "WaypointDrive", "waypoint_program"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Waypoint:
    """A point the axle centre is to reach next, and how the robot turns towards it.

    Attributes
    ----------
    point
        ``(x, y)`` [m].
    turn
        ``"pivot"`` (on one wheel, the inner one stopped) or ``"spin"`` (on the spot).
    nominal
        The turn the plan makes before heading for the point [rad]: 0 straight on, +-pi/2,
        pi. It says the sense of the turn and, for a pivot, the wheel that stops; the turn
        made is ``nominal`` plus the correction the estimate asks for, within
        ``(-pi, pi]`` of it. With 0 a pivot turns towards the side the point lies on.
    backward
        Reach the point backing up, the robot's tail towards it.
    """

    point: tuple[float, float]
    turn: TurnKind = "pivot"
    nominal: float = 0.0
    backward: bool = False

    def __post_init__(self) -> None:
        if self.turn not in TURN_KINDS:
            raise InputError(f"turn must be one of {', '.join(TURN_KINDS)}, got {self.turn!r}")
        if not all(math.isfinite(v) for v in (*self.point, self.nominal)):
            raise InputError(f"waypoint must be finite, got {self.point!r}, {self.nominal!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class WaypointDrive:
    """What :func:`waypoint_program` planned.

    Attributes
    ----------
    program
        The motion segments, to be driven by :func:`~robosurvey.odometry.simulator.simulate`.
    moves
        The moves made, as ``(kind, goal)`` with the goal the controller set (turns [rad],
        straights [m], waits [intervals]); moves of no pulse are left out.
    estimates
        ``(K + 1, 3)`` the controller's pose estimate at the start and on reaching each of the
        ``K`` waypoints (x [m], y [m], theta [rad], unwrapped).
    counts
        ``(2,)`` pulses (left, right) the encoders count over the program (of the absolute
        rotation for single-channel encoders), as the simulator counts them.
    reached
        ``(K,)`` segments of :attr:`program` driven on reaching each waypoint (the robot is
        at waypoint k when ``program[: reached[k]]`` has been driven).
    """

    program: list[Segment]
    moves: list[Move]
    estimates: NDArray[np.float64]
    counts: NDArray[np.int64]
    reached: NDArray[np.int64]


def waypoint_program(
    waypoints: Sequence[Waypoint],
    belief: RobotSpec,
    *,
    pose: Pose,
    stopping: Stopping = "pulse",
) -> WaypointDrive:
    """Motion segments that take the robot to each waypoint in turn, steering by its odometry.

    Parameters
    ----------
    waypoints
        Where to go, in order.
    belief
        What the robot believes about itself (calibration included): the moves are built
        and ended by it, and its odometry is the estimate steered by.
    pose
        The start pose, known exactly ``(x [m], y [m], theta [rad])``.
    stopping
        How each move ends (:func:`~robosurvey.odometry.simulator.end_move`).

    With single-channel encoders, which cannot tell a wheel's directions apart, the robot
    stands still for one estimation interval before and after any move that runs a wheel
    backwards, so that no interval mixes a wheel's directions.

    Raises
    ------
    InputError
        A waypoint a pivot cannot head for (within half a wheelbase of the stopped wheel).
    """
    check_stopping(stopping)
    phase = np.zeros(2)
    x, y, theta = (float(v) for v in pose)
    state: Pose = (x, y, theta)
    program: list[Segment] = []
    moves: list[Move] = []
    estimates = [state]
    reached: list[int] = []
    for waypoint in waypoints:
        turn = _aim(state, waypoint, belief)
        phase, state = _drive(waypoint.turn, turn, belief, phase, state, stopping, program, moves)
        straight = _remaining(state, waypoint.point)
        phase, state = _drive("straight", straight, belief, phase, state, stopping, program, moves)
        estimates.append(state)
        reached.append(len(program))
    return WaypointDrive(
        program=program,
        moves=moves,
        estimates=np.array(estimates, dtype=np.float64),
        counts=pulse_count(phase),
        reached=np.array(reached, dtype=np.int64),
    )


def _drive(
    kind: str,
    goal: float,
    belief: RobotSpec,
    phase: NDArray[np.float64],
    state: Pose,
    stopping: Stopping,
    program: list[Segment],
    moves: list[Move],
) -> tuple[NDArray[np.float64], Pose]:
    """One move, appended to ``program`` and ``moves`` (with the stops a single-channel
    encoder needs around a wheel running backwards); the encoder phase and estimate after."""
    end = end_move(kind, goal, belief, phase, stopping=stopping)
    if end.segment is None:
        return phase, state
    pause = belief.encoder == "single" and (end.segment.left < 0 or end.segment.right < 0)
    if pause and not (moves and moves[-1][0] == "wait"):
        program.append(wait(belief.needed("interval", "simulating")))
        moves.append(("wait", 1.0))
    program.append(end.segment)
    moves.append((kind, goal))
    if pause:
        program.append(wait(belief.needed("interval", "simulating")))
        moves.append(("wait", 1.0))
    return end.phase, _advance(state, end.travel, belief)


def _aim(pose: Pose, waypoint: Waypoint, belief: RobotSpec) -> float:
    """The turn [rad] after which the robot, from ``pose``, heads for the waypoint."""
    x, y, theta = pose
    qx, qy = waypoint.point
    if waypoint.turn == "spin":
        target = math.atan2(qy - y, qx - x) + (math.pi if waypoint.backward else 0.0)
    else:
        half = belief.wheel_separation / 2
        if waypoint.nominal:
            side = 1.0 if waypoint.nominal > 0 else -1.0
        else:  # towards the side the point lies on
            side = 1.0 if math.cos(theta) * (qy - y) - math.sin(theta) * (qx - x) >= 0 else -1.0
        # the stopped wheel; the axle centre stays on a circle of radius W/2 about it, so
        # the line to follow is the tangent from the waypoint to that circle
        cx, cy = x - side * half * math.sin(theta), y + side * half * math.cos(theta)
        reach = math.hypot(qx - cx, qy - cy)
        if reach <= half:
            raise InputError(
                f"waypoint {waypoint.point!r} is within half a wheelbase ({half:g} m) of the "
                "wheel a pivot turns about; a pivot cannot head for it"
            )
        along = math.sqrt(reach * reach - half * half) * (-1.0 if waypoint.backward else 1.0)
        target = math.atan2(qy - cy, qx - cx) + side * math.atan2(half, along)
    return waypoint.nominal + math.remainder(target - theta - waypoint.nominal, 2 * math.pi)


def _remaining(pose: Pose, point: tuple[float, float]) -> float:
    """The distance [m] to ``point`` along the heading of ``pose`` (negative: behind)."""
    x, y, theta = pose
    return (point[0] - x) * math.cos(theta) + (point[1] - y) * math.sin(theta)


def _advance(pose: Pose, travel: tuple[float, float], belief: RobotSpec) -> Pose:
    """The estimate after one move: its wheel travel [m] integrated as one arc (the exact
    method of :mod:`robosurvey.odometry.methods`, with the robot's wheel scrub)."""
    dl, dr = travel
    if belief.scrub:
        dl, dr = scrubbed_pair(dl, dr, belief.scrub)
    end = integrate_travel([dl], [dr], belief.wheel_separation, method="exact", pose=pose)[-1]
    return (float(end[0]), float(end[1]), float(end[2]))
