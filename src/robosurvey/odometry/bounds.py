"""The position uncertainty inside one estimation interval (the paper's eq. 12-17).

Odometry sees only the pulses at the end of an interval, not when in the interval the robot
turned. The paper compares the two extreme orders of a turn on one wheel lasting ``x`` and a
straight run lasting ``T - x`` (section III.D): case 1 turns first (eq. 12-13), case 2 goes
straight first (eq. 14-15). ``E_max`` is the distance between their end points (eq. 16);
taking the midpoint of the two halves it (eq. 17). The paper does not say which ``x``; the
bound here is the largest over ``0 <= x <= T``.

Two kinematics are offered:

``paper``
    Eq. 12-15 as printed: during the turn the axle centre moves ``S C_w x / 120`` (half the
    driven wheel's travel) along the half-turn direction ``3 S D_w x / W`` degrees, and the
    heading after the turn is ``6 S D_w x / W`` degrees, the constant of eq. 4, which is twice
    the true turn (docs/paper.md, section 2).
``correct``
    The true turn on one wheel: the heading changes by ``v x / W`` (``v`` the wheel's surface
    speed) and the axle centre, at distance ``W / 2`` from the stopped wheel, moves along the
    chord ``W sin(A / 2)`` of its arc, in the half-turn direction.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.robot import RobotSpec
from robosurvey.units import RPM

__all__ = ["BoundRow", "ErrorBound", "Kinematics", "bound_table", "interval_error_bound"]

Kinematics = Literal["paper", "correct"]
KINEMATICS = get_args(Kinematics)


@dataclass(frozen=True, slots=True, kw_only=True)
class ErrorBound:
    """Worst-case position uncertainty inside one interval.

    Attributes
    ----------
    emax
        Eq. 16: distance between the turn-first and straight-first end points [m].
    emax_mid
        Eq. 17: half of it, the error left when the midpoint of the two cases is used [m].
    turn_time
        The turn duration x at which the two cases differ most [s].
    kinematics
        ``"paper"`` or ``"correct"``.
    """

    emax: float
    emax_mid: float
    turn_time: float
    kinematics: str


def _end_points(
    spec: RobotSpec, x: NDArray[np.float64], kinematics: str
) -> tuple[NDArray[np.float64], ...]:
    """End points ``(X1, Y1, X2, Y2)`` of the two cases for turn durations ``x`` [s]."""
    v = spec.straight_speed  # the driven wheel's surface speed, S C_w / 60
    straight = v * (spec.needed("interval", "the error bound") - x)
    if kinematics == "paper":
        rpm = spec.needed("speed", "the error bound") / RPM
        ratio = spec.wheel_diameter / spec.wheel_separation  # D_w / W, unitless
        half_turn = np.radians(3 * rpm * ratio * x)  # 3 S D_w x / W degrees
        full_turn = np.radians(6 * rpm * ratio * x)  # 6 S D_w x / W degrees (eq. 4)
        turn_travel = v * x / 2  # S C_w x / 120
    else:
        full_turn = v * x / spec.wheel_separation
        half_turn = full_turn / 2
        turn_travel = spec.wheel_separation * np.sin(half_turn)  # chord of the centre's arc
    x1 = turn_travel * np.cos(half_turn) + straight * np.cos(full_turn)  # eq. 12-13
    y1 = turn_travel * np.sin(half_turn) + straight * np.sin(full_turn)
    x2 = straight + turn_travel * np.cos(half_turn)  # eq. 14-15
    y2 = turn_travel * np.sin(half_turn)
    return x1, y1, x2, y2


def interval_error_bound(spec: RobotSpec, *, kinematics: Kinematics = "correct") -> ErrorBound:
    """The largest eq. 16 (and eq. 17) uncertainty over turn durations ``0 <= x <= T``.

    Examples
    --------
    >>> from robosurvey.robot import PAPER_ROBOT
    >>> b = interval_error_bound(PAPER_ROBOT, kinematics="paper")
    >>> round(b.emax * 100, 3), round(b.emax_mid * 100, 3)   # centimetres
    (0.513, 0.256)
    """
    if kinematics not in KINEMATICS:
        raise InputError(f"kinematics must be one of {', '.join(KINEMATICS)}, got {kinematics!r}")
    # The gap is smooth in x: a dense grid, then a golden-section refinement of its best cell.
    x = np.linspace(0.0, spec.needed("interval", "the error bound"), 2001)
    gap = _gap(spec, x, kinematics)
    i = int(np.argmax(gap))
    lo, hi = x[max(i - 1, 0)], x[min(i + 1, len(x) - 1)]
    for _ in range(60):
        a, b = lo + (hi - lo) * 0.381966, lo + (hi - lo) * 0.618034
        if _gap(spec, np.array([a]), kinematics)[0] < _gap(spec, np.array([b]), kinematics)[0]:
            lo = a
        else:
            hi = b
    best_x = 0.5 * (lo + hi)
    emax = float(max(_gap(spec, np.array([best_x]), kinematics)[0], gap[i]))
    return ErrorBound(emax=emax, emax_mid=emax / 2, turn_time=best_x, kinematics=kinematics)


def _gap(spec: RobotSpec, x: NDArray[np.float64], kinematics: str) -> NDArray[np.float64]:
    x1, y1, x2, y2 = _end_points(spec, x, kinematics)
    gap: NDArray[np.float64] = np.hypot(x2 - x1, y2 - y1)  # eq. 16
    return gap


@dataclass(frozen=True, slots=True, kw_only=True)
class BoundRow:
    """One row of :func:`bound_table`: a wheel speed [rpm], an interval [s] and both bounds."""

    rpm: float
    interval: float
    paper: ErrorBound
    correct: ErrorBound


def bound_table(
    spec: RobotSpec,
    *,
    rpms: tuple[float, ...] = (20, 40, 60, 80, 100, 120),
    intervals: tuple[float, ...] = (0.05, 0.1, 0.25, 0.5, 1.0),
) -> list[BoundRow]:
    """The bound of ``spec``'s robot at other wheel speeds [rpm] and intervals T [s]."""
    rows = []
    for rpm in rpms:
        for t in intervals:
            s = replace(spec, wheel_speed=rpm * RPM, interval=t)
            rows.append(
                BoundRow(
                    rpm=rpm,
                    interval=t,
                    paper=interval_error_bound(s, kinematics="paper"),
                    correct=interval_error_bound(s, kinematics="correct"),
                )
            )
    return rows
