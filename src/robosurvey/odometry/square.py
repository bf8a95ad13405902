"""The unidirectional square-path test of the paper's section III.E (its Tables 1 and 2).

The robot drives the four legs of a square in the fourth quadrant (start at the origin
heading along +x, right turns), turning on one wheel, with no systematic or random error.
The readings are taken "at the points where the robot movement changes": at the first
estimation instant at or after the end of each leg and each turn, for each odometry method,
beside the simulator's true pose at the same instant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_square
from robosurvey.errors import InputError
from robosurvey.odometry.methods import METHODS, get_method, integrate
from robosurvey.odometry.simulator import (
    NO_ERRORS,
    Move,
    RobotErrors,
    Segment,
    Simulation,
    odometry_driven_program,
    simulate,
)
from robosurvey.robot import RobotSpec, TurnKind

__all__ = ["Direction", "SquareResult", "run_square", "square_moves", "square_program"]

Direction = Literal["cw", "ccw"]


def square_moves(
    side: float, direction: Direction, turns: TurnKind, *, stops: bool = False
) -> list[Move]:
    """The four legs of ``side`` metres and four 90-degree turns (right for ``cw``) of a
    square path; with ``stops``, a stop of one estimation interval after each move (UMBmark's
    procedure; it also keeps any interval from mixing two moves)."""
    if not (math.isfinite(side) and side > 0):
        raise InputError(f"side must be a positive length, got {side!r}")
    if direction not in ("cw", "ccw"):
        raise InputError(f"direction must be 'cw' or 'ccw', got {direction!r}")
    if turns not in ("pivot", "spin"):
        raise InputError(f"turns must be 'pivot' or 'spin', got {turns!r}")
    angle = -math.pi / 2 if direction == "cw" else math.pi / 2
    leg: list[Move] = [("straight", side), (turns, angle)]
    if stops:
        leg = [leg[0], ("wait", 1.0), leg[1], ("wait", 1.0)]
    return leg * 4


def square_program(
    spec: RobotSpec, side: float, *, direction: Direction = "cw", turns: TurnKind = "pivot"
) -> list[Segment]:
    """The paper's theoretical square: each move exactly as the robot believes it."""
    moves = square_moves(side, direction, turns)
    return odometry_driven_program(moves, spec, stopping="interpolated")


@dataclass(frozen=True, slots=True, kw_only=True)
class SquareResult:
    """Readings of the square path.

    Attributes
    ----------
    labels
        ``(8,)`` the movement that just ended at each reading.
    samples
        ``(8,)`` index of each reading in the simulation's samples.
    truth
        ``(8, 3)`` true poses at the readings.
    corners
        Method name to its ``(8, 3)`` poses at the readings.
    final_errors
        Method name to the distance between its final position and the true one [m].
    simulation
        The whole run.
    estimates
        Method name to its ``(N + 1, 3)`` poses.
    """

    labels: tuple[str, ...]
    samples: NDArray[np.int64]
    truth: NDArray[np.float64]
    corners: dict[str, NDArray[np.float64]]
    final_errors: dict[str, float]
    simulation: Simulation
    estimates: dict[str, NDArray[np.float64]]

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``robosurvey odometry square``."""
        return {
            "readings": list(self.labels),
            "times_s": self.simulation.times[self.samples].tolist(),
            "truth": {"corners": self.truth.tolist(), "final": self.simulation.poses[-1].tolist()},
            "methods": [
                {
                    "name": name,
                    "final_error_m": self.final_errors[name],
                    "corners": self.corners[name].tolist(),
                    "final": self.estimates[name][-1].tolist(),
                }
                for name in self.corners
            ],
        }


def run_square(
    spec: RobotSpec,
    *,
    side: float = 1.0,
    direction: Direction = "cw",
    turns: TurnKind = "pivot",
    methods: Sequence[str] = tuple(METHODS),
    errors: RobotErrors = NO_ERRORS,
    rng: np.random.Generator | int | None = None,
) -> SquareResult:
    """Simulate the square path and integrate its pulses with each method (refused before
    it starts when too big: :func:`~robosurvey.budgets.check_square`)."""
    for name in methods:
        get_method(name)
    check_square(spec, side=side, methods=len(methods))
    program = square_program(spec, side, direction=direction, turns=turns)
    sim = simulate(program, spec, errors=errors, rng=rng)
    directions = None if spec.encoder == "quadrature" else sim.directions
    estimates = {
        name: integrate(
            sim.counts[:, 0], sim.counts[:, 1], spec, method=name, directions=directions
        )
        for name in methods
    }
    samples = sim.segment_ends
    return SquareResult(
        labels=tuple(s.label for s in program),
        samples=samples,
        truth=sim.poses[samples],
        corners={name: est[samples] for name, est in estimates.items()},
        final_errors={
            name: float(np.hypot(*(est[-1, :2] - sim.poses[-1, :2])))
            for name, est in estimates.items()
        },
        simulation=sim,
        estimates=estimates,
    )
