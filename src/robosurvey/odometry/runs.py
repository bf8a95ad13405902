"""Runs with ground truth: encoder ticks beside the true poses, simulated or recorded."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.methods import integrate
from robosurvey.odometry.simulator import Simulation
from robosurvey.robot import RobotSpec

__all__ = ["TruthRun"]


@dataclass(frozen=True, slots=True, kw_only=True)
class TruthRun:
    """Encoder ticks of a run and the true poses at the same instants.

    Attributes
    ----------
    name
        A label (the file, or "simulated cw 3").
    ticks
        ``(N, 2)`` (left, right) encoder counts per interval.
    truth
        ``(N + 1, 3)`` true poses at the start and at the end of each interval.
    times
        ``(N + 1,)`` [s].
    directions
        ``(N, 2)`` commanded wheel directions for single-channel encoders, else None.
    """

    name: str
    ticks: NDArray[np.int64]
    truth: NDArray[np.float64]
    times: NDArray[np.float64]
    directions: NDArray[np.int64] | None = None

    @classmethod
    def from_simulation(cls, sim: Simulation, spec: RobotSpec, name: str) -> TruthRun:
        """A simulated run; directions kept for single-channel encoders."""
        truth = sim.poses.copy()
        truth[-1] = sim.end_pose  # the robot stands still after the program's end
        return cls(
            name=name,
            ticks=sim.counts,
            truth=truth,
            times=sim.times,
            directions=None if spec.encoder == "quadrature" else sim.directions,
        )

    @property
    def start(self) -> NDArray[np.float64]:
        """True start pose."""
        start: NDArray[np.float64] = self.truth[0]
        return start

    @property
    def end(self) -> NDArray[np.float64]:
        """True end pose."""
        end: NDArray[np.float64] = self.truth[-1]
        return end

    @property
    def heading_change(self) -> float:
        """Total true turn [rad], unwrapped (about -2 pi for a clockwise square)."""
        return float(np.unwrap(self.truth[:, 2])[-1] - self.truth[0, 2])

    @property
    def direction(self) -> str:
        """``"cw"`` or ``"ccw"``, from the sign of the true turn."""
        return "cw" if self.heading_change < 0 else "ccw"

    def pieces(self, count: int) -> list[TruthRun]:
        """The run cut into ``count`` consecutive runs of (nearly) equal length in intervals,
        each with its own true start and end; for calibration from ground truth inside a run."""
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise InputError(f"pieces must be a positive integer, got {count!r}")
        n = len(self.ticks)
        bounds = np.linspace(0, n, count + 1).round().astype(int)
        return [
            TruthRun(
                name=f"{self.name} [{k + 1}/{count}]",
                ticks=self.ticks[lo:hi],
                truth=self.truth[lo : hi + 1],
                times=self.times[lo : hi + 1],
                directions=None if self.directions is None else self.directions[lo:hi],
            )
            for k, (lo, hi) in enumerate(itertools.pairwise(bounds))
            if hi > lo
        ]

    def odometry(self, spec: RobotSpec, method: str = "midpoint") -> NDArray[np.float64]:
        """``(N + 1, 3)`` poses the odometry computes from the ticks, from the true start."""
        x, y, theta = (float(v) for v in self.start)
        return integrate(
            self.ticks[:, 0],
            self.ticks[:, 1],
            spec,
            method=method,
            directions=self.directions,
            pose=(x, y, theta),
        )

    def return_error(self, spec: RobotSpec, method: str = "midpoint") -> NDArray[np.float64]:
        """UMBmark's ``eps = true end position - odometry end position`` [m]."""
        return self.end[:2] - self.odometry(spec, method)[-1, :2]
