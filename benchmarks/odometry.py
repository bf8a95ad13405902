"""Batch odometry against the memory floor; streaming odometry against a bare Python loop.

Targets: batch integration of 10,000,000 intervals, median at most 2.5x the memory floor for
every method (issue 12); the floor is one numpy pass that reads the same two count arrays and
writes the same ``(N + 1, 3)`` output. Streaming at least 300,000 updates per second
(issue 3). Two rows without a target show the paths the random counts do not take: wheels
calibrated apart (a second heading factor per interval) and a robot spinning for the whole
run (headings beyond the cache: the two-digit product per interval).

Run: ``.venv/bin/python benchmarks/odometry.py``
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from _bench import Row, Target, main, timed
from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.odometry.simulator import RobotErrors, pivot, simulate, straight
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT

INTERVALS = 10_000_000
UPDATES = 200_000


def memory_floor(left: NDArray[np.int64], right: NDArray[np.int64]) -> NDArray[np.float64]:
    """One pass: read both count arrays once and write every value of the output once."""
    poses = np.empty((left.size + 1, 3))
    poses[0] = 0.0
    np.add(left, right, out=poses[1:, 0])
    np.subtract(right, left, out=poses[1:, 1])
    poses[1:, 2] = poses[1:, 1]
    return poses


def rows() -> list[Row]:
    rng = np.random.default_rng(1)
    left, right = rng.integers(0, 9, INTERVALS), rng.integers(0, 9, INTERVALS)
    out = [
        timed(
            f"batch odometry {name}, {INTERVALS / 1e6:g}M intervals (CPU time)",
            lambda name=name: integrate(left, right, PAPER_ROBOT, method=name),
            "memory floor (one numpy pass)",
            lambda: memory_floor(left, right),
            targets=(Target(on="ratio", at_most=2.5),),
            clock="cpu",
        )
        for name in METHODS
    ]
    calibrated = dataclasses.replace(PAPER_ROBOT, left_scale=1.01, right_scale=0.995)
    spin_left = np.zeros(INTERVALS, np.int64)
    out += [
        timed(
            f"batch odometry midpoint, {INTERVALS / 1e6:g}M intervals, {what} (CPU time)",
            figure,
            "memory floor (one numpy pass)",
            lambda: memory_floor(left, right),
            clock="cpu",
        )
        for what, figure in (
            ("wheels calibrated apart", lambda: integrate(left, right, calibrated)),
            ("spinning on the spot", lambda: integrate(spin_left, right, PAPER_ROBOT)),
        )
    ]
    ll, rr = left[:UPDATES].tolist(), right[:UPDATES].tolist()

    def bare_loop() -> None:
        total = 0
        for a, b in zip(ll, rr, strict=True):
            total += a - b

    for name in ("paper", "midpoint"):

        def stream(name: str = name) -> None:
            odo = Odometry(PAPER_ROBOT, method=name)
            for a, b in zip(ll, rr, strict=True):
                odo.update(a, b)

        out.append(
            timed(
                f"streaming odometry {name}",
                stream,
                "a bare Python loop over the counts",
                bare_loop,
                per=UPDATES,
                unit="updates/s",
                targets=(Target(on="figure", at_least=300_000),),
            )
        )
    program = [  # squares of 4 m with pivot turns: about 280,000 intervals
        seg
        for _ in range(1000)
        for seg in (straight(PAPER_ROBOT, 4.0), pivot(PAPER_ROBOT, -math.pi / 2))
    ]
    errors = RobotErrors(ed=1.001, eb=0.995, slip=0.01, bump_rate=0.01, bump_heading=0.01)
    counts = simulate(program, PAPER_ROBOT, errors=errors, rng=1).counts
    out.append(
        timed(
            f"simulator, {len(counts)} intervals",
            lambda: simulate(program, PAPER_ROBOT, errors=errors, rng=1),
            "batch odometry midpoint of its counts",
            lambda: integrate(counts[:, 0], counts[:, 1], PAPER_ROBOT),
        )
    )
    return out


if __name__ == "__main__":
    main(rows)
