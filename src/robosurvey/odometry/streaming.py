"""Streaming odometry: one encoder reading at a time, for a live robot, or one chunk at a
time, for a log larger than memory.

Each update costs a few scalar operations; a chunk (:meth:`Odometry.update_many`) runs the
batch integrator of :mod:`robosurvey.odometry.methods` from the running state. Either way the
poses are bit for bit those of one batch call over the whole log (tested).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.methods import Pose, State, count_fill, get_method, half_rotation
from robosurvey.robot import RobotSpec

__all__ = ["Odometry"]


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
        "_halves",
        "_per_left",
        "_per_right",
        "_scrub",
        "_separation",
        "_signed",
        "_state",
        "_step",
        "method",
        "spec",
    )

    def __init__(self, spec: RobotSpec, *, method: str = "midpoint", pose: Pose = (0.0, 0.0, 0.0)):
        chosen = get_method(method)
        self.spec = spec
        self.method = chosen.name
        self._step = chosen.step
        self._per_left, self._per_right = spec.meters_per_pulse
        self._separation = spec.wheel_separation
        self._scrub = spec.scrub
        self._signed = spec.encoder == "quadrature"
        self._halves: dict[float, tuple[complex, float]] = {}
        x, y, theta = (float(v) for v in pose)
        heading = complex(math.cos(theta), math.sin(theta))
        self._state: State = (x, y, theta, heading, heading, 1.0 + 0.0j)

    @property
    def pose(self) -> Pose:
        """The current ``(x, y, theta)``."""
        x, y, theta, *_ = self._state
        return (x, y, theta)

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
        if not (isinstance(p_left, int) and isinstance(p_right, int)):
            p_left, p_right = _as_count(p_left, "left"), _as_count(p_right, "right")
        if not self._signed:
            if p_left < 0 or p_right < 0:
                raise InputError(
                    f"single-channel encoder counts cannot be negative, got ({p_left}, {p_right})"
                )
            p_left *= directions[0]
            p_right *= directions[1]
        dl = p_left * self._per_left
        dr = p_right * self._per_right
        dtheta = (dr - dl) / self._separation
        if self._scrub and dtheta:  # the effective wheelbase (odometry/scrub.py)
            dtheta /= 1.0 + self._scrub * abs(dr - dl) / (abs(dl) + abs(dr))
        halves = self._halves.get(dtheta)
        if halves is None:  # pulse counts repeat: each half angle's trigonometry once
            if len(self._halves) > 1 << 16:
                self._halves.clear()
            halves = self._halves[dtheta] = half_rotation(dtheta)
        self._state = self._step(self._state, 0.5 * (dl + dr), dtheta, *halves)
        x, y, theta, *_ = self._state
        return (x, y, theta)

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
        fill, n = count_fill(counts_left, counts_right, self.spec, directions=directions)
        poses, self._state = get_method(self.method).resume(fill, n, self._state)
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
