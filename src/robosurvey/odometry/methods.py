"""Odometry: wheel-encoder pulse counts to poses, five ways, each batch and streaming.

A differential-drive robot's reference point is the midpoint of its wheel axle (the paper's
C, section III.B). In one estimation interval the left and right wheels travel ``d_l`` and
``d_r``; the axle centre travels ``D = (d_l + d_r) / 2`` (eq. 1, 6) and the heading changes
by ``dtheta = (d_r - d_l) / W`` (eq. 3 per pulse; counter-clockwise positive, so the paper's
positive ``P_diff = P1 - P2`` is a right turn, eq. 7). The methods differ in the direction
``Q`` in which they add ``D`` (eq. 10-11):

``euler``
    ``Q = theta(k-1)``: first order.
``midpoint``
    ``Q = theta(k-1) + dtheta / 2``: second order; Crowley & Reignier (1992) as usually read.
``exact``
    The chord of the constant-curvature arc, ``2 (D / dtheta) sin(dtheta / 2)``, along
    ``theta(k-1) + dtheta / 2``: exact whenever the wheel speeds are constant in the interval.
``paper``
    Eq. 1-11 as written: movement classified from ``P_diff`` (1 straight, 2 turn on one
    wheel, 3 both), ``theta`` by eq. 8, the computation angle ``phi`` by eq. 9,
    ``Q = theta`` for movement 1 and ``phi`` otherwise. With ``phi(0) = theta(0)``, eq. 9 gives
    ``phi(k) = (theta(k) + theta(k-1)) / 2`` by induction, and in movement 1 (``P_diff = 0``)
    ``theta(k) = phi(k)``: the method *is* the midpoint method (NOTES.md section 2).
``recursive-half``
    ``Q = phi(k)`` with ``phi(k) = phi(k-1) + dtheta(k) / 2``: the average orientation itself
    accumulated, so it drifts to half the heading. This is the error the paper attributes to
    "Crowley's algorithm"; it is not what Crowley & Reignier wrote.

Every method exists twice: a vectorised function over ``(N,)`` arrays, returning ``(N + 1, 3)``
poses, and a scalar step used by :class:`~robosurvey.odometry.streaming.Odometry` for a live
robot. The two agree to 1e-12 m (tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError, UnknownNameError
from robosurvey.robot import RobotSpec

__all__ = [
    "METHODS",
    "MethodName",
    "check_counts",
    "classify_movements",
    "get_method",
    "integrate",
    "integrate_travel",
    "wheel_travel",
]

MethodName = Literal["paper", "midpoint", "euler", "exact", "recursive-half"]
METHOD_NAMES: Final[tuple[str, ...]] = get_args(MethodName)

Pose = tuple[float, float, float]
# streaming state: x, y, theta, phi (computation angle), previous dtheta
State = tuple[float, float, float, float, float]
Array = NDArray[np.float64]


_CHUNK = 1 << 14  # intervals per block, small enough for every intermediate to stay in cache


@dataclass(frozen=True, slots=True)
class _Block:
    """Slices of one block of intervals, as a method's direction function sees them."""

    d: Array  # axle-centre travel D [m]
    dtheta: Array  # heading change [rad]
    theta_before: Array  # theta(k-1)
    theta_after: Array  # theta(k)
    phi: Array | None  # the method's accumulated angle, when it has one


def _q_euler(b: _Block) -> tuple[Array, Array]:
    return b.theta_before, b.d


def _q_midpoint(b: _Block) -> tuple[Array, Array]:
    return b.theta_before + 0.5 * b.dtheta, b.d


def _q_exact(b: _Block) -> tuple[Array, Array]:
    # the chord 2 (D / dtheta) sin(dtheta / 2), and D where dtheta = 0
    half = 0.5 * b.dtheta
    ratio = np.ones_like(half)
    np.divide(np.sin(half), half, out=ratio, where=half != 0)
    return b.theta_before + half, b.d * ratio


def _q_recursive_half(b: _Block) -> tuple[Array, Array]:
    assert b.phi is not None
    return b.phi, b.d


def _q_paper(b: _Block) -> tuple[Array, Array]:
    assert b.phi is not None
    straight = b.dtheta == 0  # movement 1: P_diff = 0, Q = theta (eq. 10-11); else Q = phi
    return np.where(straight, b.theta_after, b.phi), b.d


def _phi_half(dtheta: Array, previous: float) -> Array:
    """Increments of phi(k) = phi(k-1) + dtheta(k) / 2 (``previous`` unused)."""
    return 0.5 * dtheta


def _phi_paper(dtheta: Array, previous: float) -> Array:
    """Increments of eq. 9, phi(k) = phi(k-1) + dtheta(k) / 2 + dtheta(k-1) / 2, for a block
    whose interval before it turned by ``previous`` (0 before the first interval)."""
    increments = 0.5 * dtheta
    increments[0] += 0.5 * previous
    increments[1:] += 0.5 * dtheta[:-1]
    return increments


TravelSource = Callable[[int, int], tuple[Array, Array]]


def _running_sum(start: float | complex, increments: NDArray[Any], out: NDArray[Any]) -> None:
    """``out[i] = start + increments[0] + ... + increments[i]``, added one by one from ``start``
    exactly as the streaming estimator adds them (so both round alike)."""
    buffer = np.empty(len(increments) + 1, dtype=increments.dtype)
    buffer[0] = start
    buffer[1:] = increments
    np.cumsum(buffer, out=buffer)
    out[...] = buffer[1:]


def _integrate_blocks(
    m: Method, travel: TravelSource, n: int, separation: float, pose0: Pose
) -> Array:
    """Poses ``(N + 1, 3)`` from wheel travel, block by block.

    Blocks of :data:`_CHUNK` intervals keep every intermediate array in cache; the heading,
    the method's accumulated angle and the position are carried from block to block.
    """
    x0, y0, theta0 = pose0
    poses = np.empty((n + 1, 3))
    poses[0] = pose0
    theta_carry, phi_carry, xy_carry = theta0, theta0, complex(x0, y0)
    previous = 0.0  # heading change of the interval before the block (eq. 9)
    for lo in range(0, n, _CHUNK):
        hi = min(n, lo + _CHUNK)
        dl, dr = travel(lo, hi)
        d = 0.5 * (dl + dr)
        dtheta = (dr - dl) / separation
        before = np.empty(hi - lo)
        before[0] = theta_carry
        _running_sum(theta_carry, dtheta, poses[lo + 1 : hi + 1, 2])
        after = poses[lo + 1 : hi + 1, 2]
        before[1:] = after[:-1]
        phi = None
        if m.phi is not None:
            phi = np.empty(hi - lo)
            _running_sum(phi_carry, m.phi(dtheta, previous), phi)
            phi_carry = float(phi[-1])
        q, distance = m.direction(_Block(d, dtheta, before, after, phi))
        z = np.empty(hi - lo, dtype=np.complex128)
        np.cos(q, out=z.real)
        np.sin(q, out=z.imag)
        z.real *= distance
        z.imag *= distance
        _running_sum(xy_carry, z, z)
        poses[lo + 1 : hi + 1, 0] = z.real
        poses[lo + 1 : hi + 1, 1] = z.imag
        theta_carry, xy_carry, previous = float(after[-1]), complex(z[-1]), float(dtheta[-1])
    return poses


def _step_euler(s: State, d: float, dtheta: float) -> State:
    x, y, theta, phi, _ = s
    return (x + d * math.cos(theta), y + d * math.sin(theta), theta + dtheta, phi, dtheta)


def _step_midpoint(s: State, d: float, dtheta: float) -> State:
    x, y, theta, phi, _ = s
    q = theta + 0.5 * dtheta
    return (x + d * math.cos(q), y + d * math.sin(q), theta + dtheta, phi, dtheta)


def _step_exact(s: State, d: float, dtheta: float) -> State:
    x, y, theta, phi, _ = s
    half = 0.5 * dtheta
    chord = d if dtheta == 0 else d * math.sin(half) / half
    q = theta + half
    return (x + chord * math.cos(q), y + chord * math.sin(q), theta + dtheta, phi, dtheta)


def _step_recursive_half(s: State, d: float, dtheta: float) -> State:
    x, y, theta, phi, _ = s
    phi = phi + 0.5 * dtheta
    return (x + d * math.cos(phi), y + d * math.sin(phi), theta + dtheta, phi, dtheta)


def _step_paper(s: State, d: float, dtheta: float) -> State:
    x, y, theta, phi, previous = s
    theta = theta + dtheta
    phi = phi + (0.5 * dtheta + 0.5 * previous)
    q = theta if dtheta == 0 else phi
    return (x + d * math.cos(q), y + d * math.sin(q), theta, phi, dtheta)


@dataclass(frozen=True, slots=True)
class Method:
    """One odometry method.

    ``direction`` gives, for a block of intervals, the angle Q along which the axle centre
    moves and the distance it moves; ``phi`` the accumulated angle the method needs (if any);
    ``step`` the same method for one interval, for the streaming estimator.
    """

    name: str
    direction: Callable[[_Block], tuple[Array, Array]]
    step: Callable[[State, float, float], State]
    summary: str
    phi: Callable[[Array, float], Array] | None = None

    def batch(self, travel: TravelSource, n: int, separation: float, pose: Pose) -> Array:
        """``(N + 1, 3)`` poses from ``travel(lo, hi)``, the wheel travel of intervals lo..hi."""
        return _integrate_blocks(self, travel, n, separation, pose)


METHODS: Final[dict[str, Method]] = {
    m.name: m
    for m in (
        Method(
            "paper", _q_paper, _step_paper, "eq. 1-11 as written (equals midpoint)", _phi_paper
        ),
        Method("midpoint", _q_midpoint, _step_midpoint, "heading theta(k-1) + dtheta/2"),
        Method("euler", _q_euler, _step_euler, "heading theta(k-1)"),
        Method("exact", _q_exact, _step_exact, "constant-curvature arc (chord)"),
        Method(
            "recursive-half",
            _q_recursive_half,
            _step_recursive_half,
            "phi(k) = phi(k-1) + dtheta/2, the paper's 'Crowley' error",
            _phi_half,
        ),
    )
}
"""Odometry methods by name; the one list the API, CLI, report and tests use."""

assert tuple(METHODS) == METHOD_NAMES


def get_method(name: str) -> Method:
    """The registered method ``name``; :class:`UnknownNameError` lists the others."""
    try:
        return METHODS[name]
    except KeyError:
        raise UnknownNameError(
            f"unknown odometry method {name!r}; choose from {', '.join(METHODS)}"
        ) from None


def check_counts(counts: ArrayLike, name: str, *, signed: bool) -> NDArray[Any]:
    """Validate pulse counts: a 1-D array of finite integers, non-negative unless ``signed``.

    Returns an integer array as it is, anything else as float64 (exact below 2**53).

    Raises
    ------
    InputError
        Naming the first bad interval and its value.
    """
    array = np.asarray(counts)
    if array.ndim != 1:
        raise InputError(f"{name} counts must be a 1-D array, got shape {array.shape}")
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.number)):
        raise InputError(f"{name} counts must be integers, got dtype {array.dtype}")
    values = array if np.issubdtype(array.dtype, np.integer) else array.astype(np.float64)
    if not np.issubdtype(array.dtype, np.integer):
        bad = np.flatnonzero(~np.isfinite(values) | (values != np.round(values)))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{name} count of interval {i} must be a finite integer, got {array[i].item()!r}"
            )
    if not signed and values.size and values.min() < 0:
        i = int(np.flatnonzero(values < 0)[0])
        raise InputError(
            f"{name} count of interval {i} is {array[i].item()!r}: a single-channel encoder "
            "counts pulses without sign (give the direction separately, or use a quadrature spec)"
        )
    return values


def _check_directions(directions: ArrayLike | None, n: int, signed: bool) -> Array | None:
    if directions is None:
        return None
    if signed:
        raise InputError(
            "directions apply to single-channel encoders; quadrature counts are signed"
        )
    sign = np.asarray(directions, dtype=np.float64)
    if sign.shape != (n, 2) or not np.all(np.abs(sign) == 1):
        raise InputError(f"directions must be an ({n}, 2) array of +1/-1, got shape {sign.shape}")
    return sign


def _checked_pair(
    counts_left: ArrayLike, counts_right: ArrayLike, spec: RobotSpec
) -> tuple[NDArray[Any], NDArray[Any]]:
    signed = spec.encoder == "quadrature"
    left = check_counts(counts_left, "left", signed=signed)
    right = check_counts(counts_right, "right", signed=signed)
    if left.shape != right.shape:
        raise InputError(f"left and right counts differ in length: {left.size} and {right.size}")
    return left, right


def wheel_travel(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    directions: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Distances travelled by the left and right wheel in each interval [m].

    Parameters
    ----------
    counts_left, counts_right
        ``(N,)`` pulses per interval (the paper's P1 and P2): unsigned for a single-channel
        encoder, signed for a quadrature one.
    spec
        The robot; its per-wheel travel per pulse includes calibration.
    directions
        ``(N, 2)`` of +1/-1, the commanded direction of each wheel, for single-channel
        encoders (default: both forward). Not allowed with quadrature encoders, whose counts
        carry their sign.
    """
    left, right = _checked_pair(counts_left, counts_right, spec)
    sign = _check_directions(directions, left.size, spec.encoder == "quadrature")
    per_left, per_right = spec.meters_per_pulse
    dl, dr = left * per_left, right * per_right
    if sign is not None:
        dl *= sign[:, 0]
        dr *= sign[:, 1]
    return dl, dr


def integrate_travel(
    travel_left: ArrayLike,
    travel_right: ArrayLike,
    wheel_separation: float,
    *,
    method: str = "midpoint",
    pose: Pose = (0.0, 0.0, 0.0),
) -> Array:
    """Poses from wheel travel per interval: ``(N,)`` and ``(N,)`` metres to ``(N + 1, 3)``.

    Row 0 is ``pose``; columns are x [m], y [m], theta [rad] (unwrapped). Use this for wheel
    travel from other sources (joint angles times radius, say).
    """
    chosen = get_method(method)
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    if dl.ndim != 1 or dl.shape != dr.shape:
        raise InputError(
            f"wheel travel must be two (N,) arrays, got shapes {dl.shape} and {dr.shape}"
        )
    x0, y0, t0 = (float(v) for v in pose)
    return chosen.batch(
        lambda lo, hi: (dl[lo:hi].copy(), dr[lo:hi].copy()),
        dl.size,
        wheel_separation,
        (x0, y0, t0),
    )


def integrate(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    method: str = "midpoint",
    directions: ArrayLike | None = None,
    pose: Pose = (0.0, 0.0, 0.0),
) -> Array:
    """Poses from pulse counts per interval, by the named method.

    Parameters
    ----------
    counts_left, counts_right
        ``(N,)`` pulse counts per interval of the left and right encoders.
    spec
        The robot (encoder kind, travel per pulse, wheel separation).
    method
        One of :data:`METHODS`.
    directions
        ``(N, 2)`` commanded wheel directions for single-channel encoders.
    pose
        Start pose ``(x [m], y [m], theta [rad])``.

    Returns
    -------
    ``(N + 1, 3)`` poses, the start first.

    Examples
    --------
    Ten intervals of 7 pulses on both wheels of the paper's robot drive 70 x 0.544 cm ahead:

    >>> from robosurvey.robot import PAPER_ROBOT
    >>> poses = integrate([7] * 10, [7] * 10, PAPER_ROBOT)
    >>> poses[-1].round(6).tolist()
    [0.3808, 0.0, 0.0]
    """
    chosen = get_method(method)
    left, right = _checked_pair(counts_left, counts_right, spec)
    sign = _check_directions(directions, left.size, spec.encoder == "quadrature")
    per_left, per_right = spec.meters_per_pulse

    def travel(lo: int, hi: int) -> tuple[Array, Array]:
        dl, dr = left[lo:hi] * per_left, right[lo:hi] * per_right
        if sign is not None:
            dl *= sign[lo:hi, 0]
            dr *= sign[lo:hi, 1]
        return dl, dr

    x0, y0, t0 = (float(v) for v in pose)
    return chosen.batch(travel, left.size, spec.wheel_separation, (x0, y0, t0))


def classify_movements(
    counts_left: ArrayLike, counts_right: ArrayLike, p_max: float, *, tolerance: float = 1.0
) -> NDArray[np.int64]:
    """The paper's movement of each interval from ``P_diff = P1 - P2`` (eq. 7).

    1: straight (``P_diff = 0``); 2: turn on one wheel (``|P_diff|`` within ``tolerance``
    pulses of ``P_max``, eq. 5, since integer counts rarely equal the non-integer P_max);
    3: a turn and a straight stretch in the same interval. The class selects the paper's Q
    (eq. 10-11) but never changes a pose: in movement 1 ``theta(k) = phi(k)``.
    """
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise InputError(f"tolerance must be a non-negative number of pulses, got {tolerance!r}")
    left = np.asarray(counts_left, dtype=np.float64)
    right = np.asarray(counts_right, dtype=np.float64)
    p_diff = np.abs(left - right)
    return np.where(p_diff == 0, 1, np.where(p_diff >= p_max - tolerance, 2, 3)).astype(np.int64)
