"""Streaming odometry: one encoder reading at a time, for a live robot, or one chunk at a
time, for a log larger than memory.

Each update costs a few scalar operations: the running turn and travel counts are integers,
and the unit vector of a heading comes from the same cache of the integer headings the batch
integrator uses (:mod:`~robosurvey.odometry.headings`). A chunk (:meth:`Odometry.update_many`)
runs the batch integrator of :mod:`~robosurvey.odometry.methods` from the running state.
Either way the poses are bit for bit those of one batch call over the whole log (tested).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.headings import chord_ratios, rotated, unit_vectors
from robosurvey.odometry.methods import (
    CountSource,
    Pose,
    count_source,
    get_method,
    headings_of,
    lattice_of,
    run_blocks,
)
from robosurvey.odometry.scrub import scrubbed_pair
from robosurvey.robot import RobotSpec

__all__ = ["Odometry"]


def _unit(angle: float) -> complex:
    """:func:`~robosurvey.odometry.headings.unit_vectors` of one angle."""
    out = np.empty(1, np.complex128)
    unit_vectors(np.array([angle]), out)
    return complex(out[0])


def _chord(half: float) -> float:
    """:func:`~robosurvey.odometry.headings.chord_ratios` of one half angle."""
    out = np.empty(1)
    chord_ratios(np.array([half]), out)
    return float(out[0])


class Odometry:
    """A running pose estimate updated with each interval's pulse counts.

    Parameters
    ----------
    spec
        The robot.
    method
        One of :data:`~robosurvey.odometry.methods.METHODS`.
    pose
        Start pose ``(x [m], y [m], theta [rad])``.

    Examples
    --------
    >>> from robosurvey.robot import PAPER_ROBOT
    >>> odo = Odometry(PAPER_ROBOT, method="paper")
    >>> for _ in range(10):
    ...     pose = odo.update(7, 7)
    >>> [round(v, 6) for v in pose]
    [0.3808, 0.0, 0.0]
    """

    __slots__ = (
        "_chord",
        "_headings",
        "_lattice",
        "_method",
        "_n",
        "_per_left",
        "_per_right",
        "_q",
        "_signed",
        "_start",
        "_theta",
        "_weights",
        "_x",
        "_y",
        "method",
        "spec",
    )

    def __init__(self, spec: RobotSpec, *, method: str = "midpoint", pose: Pose = (0.0, 0.0, 0.0)):
        chosen = get_method(method)
        self.spec = spec
        self.method = chosen.name
        self._method = chosen
        self._weights = chosen.weights
        self._chord = chosen.chord
        self._per_left, self._per_right = spec.meters_per_pulse
        self._signed = spec.encoder == "quadrature"
        x, y, theta = (float(v) for v in pose)
        self._x, self._y = x, y
        self._start = self._theta = theta + 0.0
        self._n = self._q = 0  # running turn and travel counts (integer headings)
        # integer headings for counts; wheel scrub integrates the travel instead (no lattice)
        self._lattice = None if spec.scrub else lattice_of(spec)
        self._headings = None if self._lattice is None else headings_of(self._lattice, theta)

    @property
    def pose(self) -> Pose:
        """The current ``(x, y, theta)``."""
        return (self._x, self._y, self._theta)

    def update(
        self, p_left: float, p_right: float, *, directions: tuple[int, int] = (1, 1)
    ) -> Pose:
        """Add one interval's counts and return the new pose.

        ``directions`` are the commanded wheel directions (+1/-1) for a single-channel
        encoder, whose counts are unsigned.

        Raises
        ------
        InputError
            A count that is not a finite integer, or negative for a single-channel encoder.
        """
        if not (type(p_left) is int and type(p_right) is int):
            p_left, p_right = _as_count(p_left, "left"), _as_count(p_right, "right")
        if not self._signed:
            if p_left < 0 or p_right < 0:
                raise InputError(
                    f"single-channel encoder counts cannot be negative, got ({p_left}, {p_right})"
                )
            p_left *= directions[0]
            p_right *= directions[1]
        if self._headings is None:
            return self._update_travel(p_left * self._per_left, p_right * self._per_right)
        lattice, headings, (a, b) = self._lattice, self._headings, self._weights
        assert lattice is not None
        t, s = p_right - p_left, p_right + p_left
        n0, n1 = self._n, self._n + t
        distance = s * lattice.half_sum
        if lattice.skew:  # as CountSource.fill: the travel count's share, directly
            distance += t * lattice.half_diff
            q0, q1 = self._q, self._q + s
            self._q = q1
            self._theta = (headings.start + headings.full_step * n1) + (q1 + q1) * lattice.skew
            unit = rotated(
                headings.units.value(a * n0 + b * n1), headings.skews.value(a * q0 + b * q1)
            )
            if self._chord:
                distance *= _chord(t * headings.step + s * lattice.skew)
        else:
            self._theta = headings.start + headings.full_step * n1
            unit = headings.units.value(a * n0 + b * n1)
            if self._chord:
                distance *= headings.chords.value(t)
        self._n = n1
        self._x += unit.real * distance
        self._y += unit.imag * distance
        return (self._x, self._y, self._theta)

    def _update_travel(self, travel_left: float, travel_right: float) -> Pose:
        """One interval of wheel travel with wheel scrub (no lattice): as TravelSource.fill."""
        dl, dr = scrubbed_pair(travel_left, travel_right, self.spec.scrub)
        dtheta = (dr - dl) / self.spec.wheel_separation
        theta0 = self._theta
        theta1 = theta0 + dtheta
        a, b = self._weights
        if a == b:
            angle = theta0 + dtheta * 0.5
        elif b == 0:
            angle = theta0
        else:
            angle = (theta1 - self._start) * 0.5 + self._start
        unit = _unit(angle)
        distance = (dl + dr) * 0.5
        if self._chord:
            distance *= _chord(dtheta * 0.5)
        self._theta = theta1
        self._x += unit.real * distance
        self._y += unit.imag * distance
        return (self._x, self._y, self._theta)

    def update_many(
        self,
        counts_left: ArrayLike,
        counts_right: ArrayLike,
        *,
        directions: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Add ``(M,)`` intervals' counts at once; returns their ``(M, 3)`` poses (the pose
        after each), the last one becoming :attr:`pose`. Checked and integrated as
        :func:`~robosurvey.odometry.methods.integrate` does."""
        source, n = count_source(
            counts_left,
            counts_right,
            self.spec,
            directions=directions,
            start=self._start,
            headings=self._headings,
            n=self._n,
            q=self._q,
            theta=self._theta,
        )
        columns = np.empty((3, n + 1))
        columns[:, 0] = self.pose
        end = run_blocks(self._method, source, n, columns, complex(self._x, self._y))
        self._x, self._y, self._theta = end.real, end.imag, float(columns[2, -1])
        if isinstance(source, CountSource):
            self._n, self._q = source.n, source.q
        poses: NDArray[np.float64] = columns[:, 1:].T
        return poses

    def update_signed_many(
        self, counts_left: NDArray[np.int64], counts_right: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        """:meth:`update_many` for signed counts (differences of counter readings): for a
        single-channel encoder each sign is taken as the wheel's direction."""
        if self._signed:
            return self.update_many(counts_left, counts_right)
        left, right = np.asarray(counts_left), np.asarray(counts_right)
        directions = np.column_stack([np.where(left < 0, -1, 1), np.where(right < 0, -1, 1)])
        return self.update_many(np.abs(left), np.abs(right), directions=directions)

    def update_signed(self, p_left: int, p_right: int) -> Pose:
        """Add one interval's signed counts (differences of counter readings): for a
        single-channel encoder the sign is taken as the wheel's direction (the counter
        counted down), for a quadrature encoder the counts are used as they are."""
        if self._signed:
            return self.update(p_left, p_right)
        return self.update(
            abs(p_left),
            abs(p_right),
            directions=(1 if p_left >= 0 else -1, 1 if p_right >= 0 else -1),
        )


def _as_count(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        try:
            value = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise InputError(f"{name} count must be an integer, got {value!r}") from None
    if not (math.isfinite(value) and value == int(value)):
        raise InputError(f"{name} count must be a finite integer, got {value!r}")
    return int(value)
