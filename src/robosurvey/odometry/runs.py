"""Runs with ground truth: encoder ticks beside the true poses, simulated or recorded."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.methods import integrate
from robosurvey.odometry.simulator import Simulation
from robosurvey.robot import RobotSpec

__all__ = [
    "DRIVE",
    "SPIN",
    "STILL",
    "TruthRun",
    "motion_breaks",
    "motion_classes",
    "repeated_paths",
]

STILL, DRIVE, SPIN = 0, 1, 2
"""Motion classes of an interval: both wheels still; both rolling the same way (lines and
arcs); rolling opposite ways (turns on the spot)."""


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
    data_set
        The data set the run belongs to ("" when unknown).
    path_type
        What the robot drove: ``square``, ``circular``, ``free``, ``ivanjko``, ... ("" when
        unknown).
    side
        The square side [m] of a UMBmark run, None for other paths.
    """

    name: str
    ticks: NDArray[np.int64]
    truth: NDArray[np.float64]
    times: NDArray[np.float64]
    directions: NDArray[np.int64] | None = None
    data_set: str = ""
    path_type: str = ""
    side: float | None = None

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
        each with its own true start and end (at most one piece an interval).

        Equal time chunks cut wherever the clock says, often in the middle of a leg or a turn,
        where the truth's and the encoders' time bases disagree most (see
        :meth:`motion_pieces`, which cuts where the motion changes)."""
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise InputError(f"pieces must be a positive integer, got {count!r}")
        if count > len(self.ticks):  # empty pieces: 10^8 of them ran out of memory
            raise InputError(
                f"pieces {count} is more than the {len(self.ticks)} intervals of run "
                f"{self.name}; give at most {len(self.ticks)} (one interval a piece)"
            )
        bounds = np.linspace(0, len(self.ticks), count + 1).round().astype(int)
        return self._cut(bounds)

    def motion_pieces(self, *, min_intervals: int = 5) -> list[TruthRun]:
        """The run cut at its motion's own breaks: in the middle of every stop and where it
        changes between driving (both wheels one way: lines, arcs) and turning on the spot
        (wheels opposite), as found in the ticks (:func:`motion_breaks`).

        A UMBmark square becomes its four legs and four turns; a circle or a free path without
        stops stays whole. Cutting where the robot stands still or changes motion keeps each
        piece's true start and end pose clear of the motion, so a small offset between the
        truth's and the encoders' clocks barely changes them.
        """
        return self._cut(np.array([0, *motion_breaks(self.ticks, min_intervals), len(self.ticks)]))

    def _cut(self, bounds: NDArray[np.int64]) -> list[TruthRun]:
        count = len(bounds) - 1
        return [
            replace(
                self,
                name=f"{self.name} [{k + 1}/{count}]",
                ticks=self.ticks[lo:hi],
                truth=self.truth[lo : hi + 1],
                times=self.times[lo : hi + 1],
                directions=None if self.directions is None else self.directions[lo:hi],
            )
            for k, (lo, hi) in enumerate(itertools.pairwise(bounds.tolist()))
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


def motion_classes(ticks: NDArray[np.int64]) -> NDArray[np.int64]:
    """:data:`STILL`, :data:`DRIVE` or :data:`SPIN` for each ``(left, right)`` tick pair.

    An interval with one wheel still and the other turning (a start, a stop, a pivot) is
    given the class of the motion nearest it in time, so that it never forms a piece alone.
    """
    ticks = np.asarray(ticks)
    product = ticks[:, 0].astype(np.float64) * ticks[:, 1]
    still = ~np.any(ticks != 0, axis=1)
    classes = np.where(product > 0, DRIVE, np.where(product < 0, SPIN, -1))
    classes[still] = STILL
    known = np.flatnonzero(classes >= 0)
    if known.size == 0:
        return np.full(len(ticks), DRIVE, dtype=np.int64)
    unknown = np.flatnonzero(classes < 0)
    if unknown.size:  # one wheel moving: the nearest interval whose motion is clear
        moving = known[classes[known] != STILL]
        source = moving if moving.size else known
        after = np.clip(np.searchsorted(source, unknown), 0, len(source) - 1)
        before = np.clip(after - 1, 0, len(source) - 1)
        nearer = np.where(
            np.abs(source[before] - unknown) <= np.abs(source[after] - unknown), before, after
        )
        classes[unknown] = classes[source[nearer]]
    return classes.astype(np.int64)


def motion_breaks(ticks: NDArray[np.int64], min_intervals: int = 5) -> list[int]:
    """Sample indices where a run's motion breaks: the middle of each stop between two
    motions, and each change between driving and turning on the spot.

    Parameters
    ----------
    ticks
        ``(N, 2)`` signed (left, right) counts per interval.
    min_intervals
        A motion or stop shorter than this many intervals is part of its neighbours (a
        controller's transition, not a move).

    Examples
    --------
    A leg, a stop, a turn on the spot, a leg without a stop:

    >>> leg, stop, turn = [[5, 5]] * 8, [[0, 0]] * 6, [[-5, 5]] * 6
    >>> motion_breaks(np.array(leg + stop + turn + leg))
    [11, 20]
    """
    if isinstance(min_intervals, bool) or not isinstance(min_intervals, int) or min_intervals < 1:
        raise InputError(f"min_intervals must be a positive integer, got {min_intervals!r}")
    classes = motion_classes(ticks)
    n = len(classes)
    # a stretch shorter than min_intervals (a stop inside a motion, a motion between stops)
    # takes the class of the stretch before it (or after it, at the start)
    stretches = _stretches(classes)
    for _, lo, hi in stretches:
        if hi - lo < min_intervals and lo > 0 and hi < n:
            classes[lo:hi] = classes[lo - 1]
    stretches = _stretches(classes)
    candidates = []
    for (a, _, end_a), (b, lo_b, hi_b) in itertools.pairwise(stretches):
        if b == STILL and a != STILL and hi_b < n:
            candidates.append((lo_b + hi_b) // 2)  # the middle of a stop between motions
        elif STILL not in (a, b) and a != b:
            candidates.append(end_a)  # driving to turning on the spot, or back
    # every piece keeps at least min_intervals intervals of motion
    moved = np.concatenate([[0], np.cumsum(classes != STILL)])
    breaks: list[int] = []
    for cut in candidates:
        if moved[cut] - moved[breaks[-1] if breaks else 0] >= min_intervals:
            breaks.append(cut)
    if breaks and moved[n] - moved[breaks[-1]] < min_intervals:
        breaks.pop()
    return breaks


def _stretches(classes: NDArray[np.int64]) -> list[tuple[int, int, int]]:
    """(class, first interval, end) of each stretch of one class."""
    starts = np.flatnonzero(np.diff(classes, prepend=-1)).tolist()
    return [(int(classes[a]), a, b) for a, b in itertools.pairwise([*starts, len(classes)])]


def repeated_paths(runs: Sequence[TruthRun], *, tolerance: float = 0.05) -> list[list[TruthRun]]:
    """The runs grouped into repetitions of one path: runs of one data set whose interval
    counts and signed tick totals of each wheel differ from the group's first run's by at most
    the fraction ``tolerance`` (of its interval count, and of its mean absolute tick total).

    What a run drives is judged by its encoders, not its truth, whose scatter is what
    repetition measures. A data set may hold several paths (UMBmark's two directions,
    Ivanjko's straights and turns, two different free runs); a run that repeats none stays
    alone.
    """
    groups: list[list[TruthRun]] = []
    for run in runs:
        totals = run.ticks.sum(axis=0)
        for group in groups:
            first = group[0]
            reference = first.ticks.sum(axis=0)
            scale = tolerance * float(np.mean(np.abs(reference)))
            if (
                (run.data_set or run.name) == (first.data_set or first.name)
                and abs(len(run.ticks) - len(first.ticks)) <= tolerance * len(first.ticks)
                and bool(np.all(np.abs(totals - reference) <= scale))
            ):
                group.append(run)
                break
        else:
            groups.append([run])
    return groups
