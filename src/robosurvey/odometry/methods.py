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
    ``theta(k) = phi(k)``: the method *is* the midpoint method (docs/paper.md, section 2).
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
from robosurvey.odometry.scrub import scrubbed_travel
from robosurvey.robot import RobotSpec

__all__ = [
    "METHODS",
    "Block",
    "BlockObserver",
    "MethodName",
    "check_counts",
    "classify_movements",
    "count_fill",
    "get_method",
    "half_rotation",
    "integrate",
    "integrate_travel",
    "wheel_travel",
]

MethodName = Literal["paper", "midpoint", "euler", "exact", "recursive-half"]
METHOD_NAMES: Final[tuple[str, ...]] = get_args(MethodName)

Pose = tuple[float, float, float]
Array = NDArray[np.float64]
Complexes = NDArray[np.complex128]
# streaming state: x, y, theta, heading e^(i theta), the method's own angle as e^(i phi), and
# the previous interval's half rotation e^(i dtheta / 2) (eq. 9 needs it)
State = tuple[float, float, float, complex, complex, complex]

_CHUNK = 1 << 13  # intervals per block, small enough for every intermediate to stay in cache


@dataclass(frozen=True, slots=True)
class _Increments:
    """What one block of intervals contributes beyond its heading changes and half rotations
    (which the source writes straight into the integrator's buffers), each entry a function
    of its interval only; computed on demand.

    ``d`` the axle-centre travel D [m], ``half`` the half rotation e^(i dtheta / 2),
    ``chord`` the chord of the constant-curvature arc [m], ``straight`` dtheta == 0.
    """

    d: Array
    halves: Callable[[], Complexes]
    chords: Callable[[], Array]
    straights: Callable[[], NDArray[np.bool_]]

    @property
    def half(self) -> Complexes:
        """The half rotation e^(i dtheta / 2) of each interval."""
        return self.halves()

    @property
    def chord(self) -> Array:
        """The chord of each interval's constant-curvature arc [m]."""
        return self.chords()

    @property
    def straight(self) -> NDArray[np.bool_]:
        """Intervals without a heading change (the paper's movement 1)."""
        return self.straights()


def _chords(d: Array, dtheta: Array, half: Complexes) -> Array:
    """``2 (D / dtheta) sin(dtheta / 2)``, and D where dtheta = 0."""
    h = 0.5 * dtheta
    ratio = np.ones_like(h)
    np.divide(half.imag, h, out=ratio, where=h != 0)
    chord: Array = d * ratio
    return chord


@dataclass(frozen=True, slots=True)
class _Computed:
    """Increments computed from wheel travel: D, dtheta and the half rotation."""

    d: Array
    dtheta: Array
    half: Complexes

    @property
    def chord(self) -> Array:
        return _chords(self.d, self.dtheta, self.half)


def _increments(dl: NDArray[Any], dr: NDArray[Any], separation: float) -> _Computed:
    d = 0.5 * (dl + dr)
    dtheta = (dr - dl) / separation
    half = np.empty(len(d), dtype=np.complex128)
    np.cos(0.5 * dtheta, out=half.real)
    np.sin(0.5 * dtheta, out=half.imag)
    return _Computed(d=d, dtheta=dtheta, half=half)


# Every method moves the axle centre by ``distance * direction`` in an interval, ``direction`` a
# unit complex number. The heading is carried as z = e^(i theta) and turned by the half
# rotation h = e^(i dtheta / 2) twice an interval: z(k-1) h is the midpoint direction and
# z(k-1) h h the new heading. No cosine of an accumulated angle is ever taken, only of the
# per-interval half angles, which integer pulse counts make few. The batch form multiplies
# in exactly the order of the streaming one (``numpy.multiply.accumulate`` and ``cumsum``
# round as Python does, one step after the other), so the two agree to the last bit.
#
# A source fills one block: it writes the heading changes into the theta row of the output
# (summed there in place) and the half rotations, twice each, into the heading product
# buffer, and returns the rest on demand.
Fill = Callable[[int, int, Array, Complexes], _Increments]
Carry = tuple[complex, complex, complex]  # the heading z, the method's e^(i phi), previous h
Direction = Callable[[_Increments, Complexes, complex, complex], tuple[Any, Any, complex, complex]]


def _dir_euler(inc: _Increments, z: Complexes, phi: complex, prev: complex) -> Any:
    return z[0:-1:2], inc.d, phi, prev  # theta(k-1)


def _dir_midpoint(inc: _Increments, z: Complexes, phi: complex, prev: complex) -> Any:
    return z[1::2], inc.d, phi, prev  # theta(k-1) + dtheta / 2


def _dir_exact(inc: _Increments, z: Complexes, phi: complex, prev: complex) -> Any:
    return z[1::2], inc.chord, phi, prev


def _dir_recursive_half(inc: _Increments, z: Complexes, phi: complex, prev: complex) -> Any:
    half = inc.half
    chain = np.empty(len(half) + 1, dtype=np.complex128)  # phi(k) = phi(k-1) + dtheta(k) / 2
    chain[0] = phi
    chain[1:] = half
    np.multiply.accumulate(chain, out=chain)
    return chain[1:], inc.d, complex(chain[-1]), prev


def _dir_paper(inc: _Increments, z: Complexes, phi: complex, prev: complex) -> Any:
    # eq. 9: phi(k) = phi(k-1) + dtheta(k) / 2 + dtheta(k-1) / 2, added in that order
    half = inc.half
    chain = np.empty(2 * len(half) + 1, dtype=np.complex128)
    chain[0] = phi
    chain[1::2] = half
    chain[2] = prev
    chain[4::2] = half[:-1]
    np.multiply.accumulate(chain, out=chain)
    phi, previous = complex(chain[-1]), complex(half[-1])
    direction = chain[2::2]  # phi(k), replaced in place where the method takes theta:
    np.copyto(direction, z[2::2], where=inc.straight)  # movement 1 (P_diff = 0), eq. 10-11
    return direction, inc.d, phi, previous


@dataclass(frozen=True, slots=True)
class Block:
    """One block of intervals as the batch integrator has it, for quantities computed beside
    the poses while they are in cache (the covariance of :mod:`~robosurvey.odometry.uncertainty`).

    ``lo``, ``hi`` the block's intervals; ``d`` the axle-centre travel [m] and ``dtheta`` the
    heading change [rad] of each (after wheel scrub); ``middle`` e^(i (theta(k-1) + dtheta/2)),
    the heading mid-interval; ``positions`` x + iy of the poses lo..hi (``hi - lo + 1``).
    """

    lo: int
    hi: int
    d: Array
    dtheta: Array
    middle: Complexes
    positions: Complexes


BlockObserver = Callable[[Block], None]


def _integrate_blocks(
    m: Method,
    fill: Fill,
    n: int,
    columns: Array,
    carry: Carry,
    observe: BlockObserver | None = None,
) -> Carry:
    """Integrate ``n`` intervals into ``columns`` ``(3, n + 1)`` (rows x, y, theta; column 0
    holds the start, the rest is written), block by block; returns the carry after the
    last interval. ``observe`` (if given) sees each block once its poses are known."""
    z, phi, previous = carry
    products = np.empty(2 * min(n, _CHUNK) + 1, dtype=np.complex128)
    for lo in range(0, n, _CHUNK):
        hi = min(n, lo + _CHUNK)
        theta = columns[2, lo : hi + 1]  # theta[0] is the carried heading, added to first
        halves = products[: 2 * (hi - lo) + 1]
        halves[0] = z
        inc = fill(lo, hi, theta[1:], halves[1:].reshape(hi - lo, 2))
        dtheta = theta[1:].copy() if observe is not None else None
        np.cumsum(theta, out=theta)
        np.multiply.accumulate(halves, out=halves)
        direction, distance, phi, previous = m.direction(inc, halves, phi, previous)
        for row, part in ((0, direction.real), (1, direction.imag)):
            line = columns[row, lo : hi + 1]  # line[0] is the carried coordinate
            np.multiply(part, distance, out=line[1:])
            np.cumsum(line, out=line)
        if observe is not None and dtheta is not None:
            positions = columns[0, lo : hi + 1] + 1j * columns[1, lo : hi + 1]
            observe(Block(lo, hi, inc.d, dtheta, halves[1::2], positions))
        z = complex(halves[-1])
    return z, phi, previous


def _start(pose: Pose) -> tuple[Array, Carry]:
    x0, y0, theta0 = (float(v) for v in pose)
    heading = complex(math.cos(theta0), math.sin(theta0))
    return np.array([x0, y0, theta0]), (heading, heading, 1.0 + 0.0j)


def half_rotation(dtheta: float) -> tuple[complex, float]:
    """e^(i dtheta / 2) and sin(h) / h for one interval, as :func:`_increments` computes them."""
    h = 0.5 * dtheta
    half = complex(math.cos(h), math.sin(h))
    return half, (half.imag / h if h != 0 else 1.0)


# The streaming forms: the same products and sums as the batch forms, one interval at a time.
# Each takes the state, D, dtheta, the half rotation and the chord ratio of the interval.
Step = Callable[[State, float, float, complex, float], State]


def _step_euler(s: State, d: float, dtheta: float, half: complex, ratio: float) -> State:
    x, y, theta, z, phi, _ = s
    after = (z * half) * half
    return (x + z.real * d, y + z.imag * d, theta + dtheta, after, phi, half)


def _step_midpoint(s: State, d: float, dtheta: float, half: complex, ratio: float) -> State:
    x, y, theta, z, phi, _ = s
    middle = z * half
    return (x + middle.real * d, y + middle.imag * d, theta + dtheta, middle * half, phi, half)


def _step_exact(s: State, d: float, dtheta: float, half: complex, ratio: float) -> State:
    x, y, theta, z, phi, _ = s
    middle = z * half
    length = d * ratio
    return (
        x + middle.real * length,
        y + middle.imag * length,
        theta + dtheta,
        middle * half,
        phi,
        half,
    )


def _step_recursive_half(s: State, d: float, dtheta: float, half: complex, ratio: float) -> State:
    x, y, theta, z, phi, _ = s
    phi = phi * half
    return (x + phi.real * d, y + phi.imag * d, theta + dtheta, (z * half) * half, phi, half)


def _step_paper(s: State, d: float, dtheta: float, half: complex, ratio: float) -> State:
    x, y, theta, z, phi, previous = s
    after = (z * half) * half
    phi = (phi * half) * previous  # eq. 9
    q = after if dtheta == 0 else phi
    return (x + q.real * d, y + q.imag * d, theta + dtheta, after, phi, half)


@dataclass(frozen=True, slots=True)
class Method:
    """One odometry method: the direction (and distance) it moves the axle centre each
    interval, and the same for one interval at a time (``step``, for streaming)."""

    name: str
    direction: Direction
    summary: str
    step: Step

    def batch(self, fill: Fill, n: int, pose: Pose, observe: BlockObserver | None = None) -> Array:
        """``(N + 1, 3)`` poses from ``fill``, the source of each block's increments;
        ``observe`` sees each :class:`Block`."""
        start, carry = _start(pose)
        columns = np.empty((3, n + 1))  # x, y, theta each contiguous; returned transposed
        columns[:, 0] = start
        _integrate_blocks(self, fill, n, columns, carry, observe)
        poses: Array = columns.T
        return poses

    def resume(self, fill: Fill, n: int, state: State) -> tuple[Array, State]:
        """``(N, 3)`` poses after ``state`` (a streaming state), and the state after them:
        batch integration carried on from where an earlier call (or stream) stopped, to the
        same bits."""
        x, y, theta, z, phi, previous = state
        columns = np.empty((3, n + 1))
        columns[:, 0] = (x, y, theta)
        z, phi, previous = _integrate_blocks(self, fill, n, columns, (z, phi, previous))
        last = columns[:, -1].tolist()
        poses: Array = columns[:, 1:].T
        return poses, (last[0], last[1], last[2], z, phi, previous)


METHODS: Final[dict[str, Method]] = {
    m.name: m
    for m in (
        Method("paper", _dir_paper, "eq. 1-11 as written (equals midpoint)", _step_paper),
        Method("midpoint", _dir_midpoint, "heading theta(k-1) + dtheta/2", _step_midpoint),
        Method("euler", _dir_euler, "heading theta(k-1)", _step_euler),
        Method("exact", _dir_exact, "constant-curvature arc (chord)", _step_exact),
        Method(
            "recursive-half",
            _dir_recursive_half,
            "phi(k) = phi(k-1) + dtheta/2, the paper's 'Crowley' error",
            _step_recursive_half,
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
    observe: BlockObserver | None = None,
) -> Array:
    """Poses from wheel travel per interval: ``(N,)`` and ``(N,)`` metres to ``(N + 1, 3)``.

    Row 0 is ``pose``; columns are x [m], y [m], theta [rad] (unwrapped). Use this for wheel
    travel from other sources (joint angles times radius, say). ``observe`` as in
    :func:`integrate`.
    """
    chosen = get_method(method)
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    if dl.ndim != 1 or dl.shape != dr.shape:
        raise InputError(
            f"wheel travel must be two (N,) arrays, got shapes {dl.shape} and {dr.shape}"
        )
    return chosen.batch(_travel_fill(dl, dr, wheel_separation), dl.size, pose, observe)


def integrate(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    method: str = "midpoint",
    directions: ArrayLike | None = None,
    pose: Pose = (0.0, 0.0, 0.0),
    observe: BlockObserver | None = None,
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
    observe
        Called with each :class:`Block` of intervals once its poses are known, so that
        quantities computed beside the poses reuse the integrator's headings and positions
        while they are in cache (the pose covariance does).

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
    fill, n = count_fill(counts_left, counts_right, spec, directions=directions)
    return chosen.batch(fill, n, pose, observe)


def count_fill(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    directions: ArrayLike | None = None,
) -> tuple[Fill, int]:
    """The source of a batch integration of pulse counts (checked as :func:`integrate`
    checks them), and the number of intervals."""
    if spec.scrub:  # an effective wheelbase that depends on the turn (odometry/scrub.py)
        dl, dr = scrubbed_travel(
            *wheel_travel(counts_left, counts_right, spec, directions=directions), spec.scrub
        )
        return _travel_fill(dl, dr, spec.wheel_separation), dl.size
    left, right = _checked_pair(counts_left, counts_right, spec)
    sign = _check_directions(directions, left.size, spec.encoder == "quadrature")
    if sign is not None:
        left, right = left * sign[:, 0], right * sign[:, 1]
    fill = _count_increments(
        left.astype(np.int64, copy=False), right.astype(np.int64, copy=False), spec
    )
    return fill, left.size


def _travel_fill(dl: NDArray[Any], dr: NDArray[Any], separation: float) -> Fill:
    """Each block's increments computed from the wheel travel."""

    def fill(lo: int, hi: int, dtheta: Array, pairs: Complexes) -> _Increments:
        inc = _increments(dl[lo:hi], dr[lo:hi], separation)
        return _filled(inc, dtheta, pairs)

    return fill


def _filled(inc: _Computed, dtheta: Array, pairs: Complexes) -> _Increments:
    dtheta[:] = inc.dtheta
    pairs[:, 0] = inc.half
    pairs[:, 1] = inc.half
    return _Increments(
        d=inc.d,
        halves=lambda: inc.half,
        chords=lambda: inc.chord,
        straights=lambda: inc.dtheta == 0,
    )


_TABLE_LIMIT: Final = 1 << 20


def _count_increments(left: NDArray[np.int64], right: NDArray[np.int64], spec: RobotSpec) -> Fill:
    """Increments of integer pulse counts, looked up in a table of every (left, right) pair
    that occurs between the extremes when that table is small: pulse counts take few values,
    so each half angle's cosine and sine are computed once, not once an interval."""
    per_left, per_right = spec.meters_per_pulse
    separation = spec.wheel_separation
    if left.size == 0:
        return _travel_fill(np.zeros(0), np.zeros(0), separation)
    lo_l, lo_r = int(left.min()), int(right.min())
    span_l, span_r = int(left.max()) - lo_l + 1, int(right.max()) - lo_r + 1
    if span_l * span_r > min(_TABLE_LIMIT, max(4096, left.size // 4)):
        return _travel_fill(left * per_left, right * per_right, separation)
    grid_l, grid_r = np.meshgrid(
        np.arange(lo_l, lo_l + span_l), np.arange(lo_r, lo_r + span_r), indexing="ij"
    )
    table = _increments(grid_l.ravel() * per_left, grid_r.ravel() * per_right, separation)
    pairs = np.repeat(table.half, 2).reshape(-1, 2)
    chords, straight = table.chord, table.dtheta == 0
    base = lo_l * span_r + lo_r
    scratch = np.empty(min(left.size, _CHUNK), dtype=np.int64)

    def lookup(lo: int, hi: int, dtheta: Array, pairs_out: Complexes) -> _Increments:
        index = scratch[: hi - lo]  # (left - lo_l) span_r + (right - lo_r)
        np.multiply(left[lo:hi], span_r, out=index)
        index += right[lo:hi]
        index -= base
        np.take(table.dtheta, index, out=dtheta, mode="clip")  # in range: no checks needed
        np.take(pairs, index, axis=0, out=pairs_out, mode="clip")
        return _Increments(
            d=table.d.take(index, mode="clip"),
            halves=lambda: table.half.take(index, mode="clip"),
            chords=lambda: chords.take(index, mode="clip"),
            straights=lambda: straight.take(index, mode="clip"),
        )

    return lookup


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
