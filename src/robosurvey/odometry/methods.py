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
    ``theta(k) = theta(k-1) = phi(k)``: the method *is* the midpoint method (docs/paper.md,
    section 2). Both are computed from the closed form, so they give the same bits.
``recursive-half``
    ``Q = phi(k)`` with ``phi(k) = phi(k-1) + dtheta(k) / 2``: the average orientation itself
    accumulated, so it drifts to half the heading. This is the error the paper attributes to
    "Crowley's algorithm"; it is not what Crowley & Reignier wrote.

How headings are computed (a departure from the recursions as written, docs/odometry.md):
with integer pulse counts every heading above is ``theta(0)`` plus an integer count of half
steps of one fixed angle (:mod:`~robosurvey.odometry.headings`), from exact integer running
sums, so no heading carries the rounding of the intervals before it. Each method is then a
choice of that count: ``2 n(k-1)`` (euler), ``n(k-1) + n(k)`` (midpoint, exact, paper) or
``n(k)`` (recursive-half), with ``n(k)`` the running sum of ``P_right - P_left``. Wheel
travel given as real numbers (:func:`integrate_travel`, wheel scrub) has no such lattice:
its headings are summed in floating point.

Every method exists twice: a vectorised function over ``(N,)`` arrays, returning ``(N + 1, 3)``
poses, and a scalar step used by :class:`~robosurvey.odometry.streaming.Odometry` for a live
robot. The two perform the same floating-point operations and agree to the bit (tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.choices import METHOD_NAMES, MethodName
from robosurvey.errors import InputError, UnknownNameError, expect
from robosurvey.odometry.headings import Headings, Lattice, chord_ratios, rotate, unit_vectors
from robosurvey.odometry.scrub import scrubbed_travel
from robosurvey.robot import RobotSpec

__all__ = [
    "METHODS",
    "Block",
    "BlockObserver",
    "CountSource",
    "Method",
    "MethodName",
    "TravelSource",
    "check_counts",
    "classify_movements",
    "count_source",
    "get_method",
    "headings_of",
    "integrate",
    "integrate_travel",
    "lattice_of",
    "wheel_travel",
]


Pose = tuple[float, float, float]
Array = NDArray[np.float64]
Complexes = NDArray[np.complex128]
Integers = NDArray[np.int64]
Weights = tuple[int, int]

_CHUNK: Final = 1 << 13  # intervals per block: every intermediate stays in cache
_MIDDLE: Final[Weights] = (1, 1)


@dataclass(frozen=True, slots=True)
class Method:
    """One odometry method: the direction it moves the axle centre in each interval, as
    ``weights = (a, b)``: the heading ``theta(0) + (a (theta(k-1) - theta(0)) + b (theta(k) -
    theta(0))) / 2`` (in half steps, ``a n(k-1) + b n(k)``), and whether the distance is the
    arc's chord (``exact``) rather than D."""

    name: str
    weights: Weights
    summary: str
    chord: bool = False


METHODS: Final[dict[str, Method]] = {
    m.name: m
    for m in (
        Method("paper", _MIDDLE, "eq. 1-11 as written (equals midpoint)"),
        Method("midpoint", _MIDDLE, "heading theta(k-1) + dtheta/2"),
        Method("euler", (2, 0), "heading theta(k-1)"),
        Method("exact", _MIDDLE, "constant-curvature arc (chord)", chord=True),
        Method("recursive-half", (0, 1), "phi(k) = phi(k-1) + dtheta/2 (the paper's 'Crowley')"),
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


def _combine(weights: Weights, v: NDArray[Any], out: NDArray[Any]) -> NDArray[Any]:
    """``a v[:-1] + b v[1:]`` for ``weights = (a, b)``, one of the methods'."""
    a, b = weights
    if a == b == 1:
        np.add(v[:-1], v[1:], out=out)
    elif b == 0:
        np.multiply(v[:-1], a, out=out)
    elif a == 0:
        np.multiply(v[1:], b, out=out)
    else:
        raise ValueError(f"weights must be (1, 1), (a, 0) or (0, b), got {weights}")
    return out


@dataclass(frozen=True, slots=True)
class Block:
    """One block of intervals as the batch integrator has it, for quantities computed beside
    the poses while they are in cache (the covariance of :mod:`~robosurvey.odometry.uncertainty`).

    ``lo``, ``hi`` the block's intervals; ``wheel_left``, ``wheel_right`` each wheel's
    increments as the source has them (signed pulse counts, or travel [m] after wheel scrub:
    the travel a rigid robot would need) and ``per_unit`` the metres per increment of each, so
    that a wheel's travel is ``wheel * per_unit`` (made by whoever needs it, in the form it
    needs); ``middle`` e^(i (theta(k-1) + dtheta/2)), the heading mid-interval, whatever the
    method; ``x``, ``y`` the positions of the poses lo..hi (``hi - lo + 1`` each, contiguous
    rows of the poses). The arrays are valid during the call only.
    """

    lo: int
    hi: int
    wheel_left: NDArray[Any]
    wheel_right: NDArray[Any]
    per_unit: tuple[float, float]
    middle: Complexes
    x: Array
    y: Array


BlockObserver = Callable[[Block], None]


class CountSource:
    """The increments of integer pulse counts, block by block: headings on the lattice of
    :mod:`~robosurvey.odometry.headings`, their unit vectors from its caches.

    ``n`` and ``q`` are the running turn and travel counts (sums of ``R - L`` and ``R + L``)
    before the next block; ``headings`` (with the start heading) may be shared with a stream.
    """

    def __init__(
        self,
        left: Integers,
        right: Integers,
        lattice: Lattice,
        headings: Headings,
        *,
        n: int = 0,
        q: int = 0,
        per_pulse: tuple[float, float] = (0.0, 0.0),
    ):
        self.left, self.right = left, right
        self.lattice, self.headings = lattice, headings
        self.n, self.q = n, q
        self._per_pulse = per_pulse
        size = min(len(left), _CHUNK)
        self._limit = max(1 << 12, len(left) // 8)  # a cache that pays: entries reused
        self._counts = np.empty(size + 1, np.int64)
        self._travels = np.empty(size + 1, np.int64)
        self._turns = np.empty(size, np.int64)
        self._half_steps = np.empty(size, np.int64)
        self._scratch = np.empty(size, np.int64)
        self._sums = np.empty(size, np.int64)
        self._distance = np.empty(size)
        self._real = np.empty(size)
        self._ratio = np.empty(size)
        self._skewed = np.empty(size, np.complex128)

    def fill(self, lo: int, hi: int, method: Method, theta: Array, units: Complexes) -> Array:
        """Write the headings ``theta(lo+1..hi)`` into ``theta[1:]`` and the unit vector of
        each interval's direction into ``units``; return the distance of each interval."""
        k, limit, lat, h = hi - lo, self._limit, self.lattice, self.headings
        left, right = self.left[lo:hi], self.right[lo:hi]
        n = self._counts[: k + 1]  # n(lo) .. n(hi)
        n[0] = self.n
        np.subtract(right, left, out=n[1:])
        np.cumsum(n, out=n)
        self.n = int(n[-1])
        s = np.add(left, right, out=self._sums[:k])
        np.multiply(n[1:], h.full_step, out=theta[1:])  # theta(k): 2 n(k) half steps
        theta[1:] += h.start
        distance = np.multiply(s, lat.half_sum, out=self._distance[:k])
        q = None
        if lat.skew:  # wheels calibrated apart: the travel count adds skew * its half steps
            q = self._travels[: k + 1]
            q[0] = self.q
            q[1:] = s
            np.cumsum(q, out=q)
            self.q = int(q[-1])
            twice = np.add(q[1:], q[1:], out=self._scratch[:k])
            theta[1:] += np.multiply(twice, lat.skew, out=self._real[:k])
        self._directions(method.weights, n, q, units)
        if not (method.chord or lat.skew):
            return distance
        turns = np.subtract(n[1:], n[:-1], out=self._turns[:k])  # each interval's turn count
        if lat.skew:
            distance += np.multiply(turns, lat.half_diff, out=self._real[:k])
        if method.chord and not lat.skew:
            distance *= h.chords.take(turns, self._ratio[:k], self._scratch[:k], limit)
        elif method.chord:
            half = np.multiply(turns, h.step, out=self._real[:k])
            half += np.multiply(s, lat.skew, out=self._ratio[:k])
            distance *= chord_ratios(half, self._ratio[:k])
        return distance

    def _directions(
        self, weights: Weights, n: Integers, q: Integers | None, out: Complexes
    ) -> Complexes:
        """The unit vectors of the headings ``a n(k-1) + b n(k)`` half steps (and the travel
        count's ``a q(k-1) + b q(k)`` times the skew) into ``out``."""
        k, h, scratch = len(out), self.headings, self._scratch[: len(out)]
        m = _combine(weights, n, self._half_steps[:k])
        h.units.take(m, out, scratch, self._limit)
        if q is not None:
            u = _combine(weights, q, self._half_steps[:k])
            rotate(out, h.skews.take(u, self._skewed[:k], scratch, self._limit), out)
        return out

    def observed(
        self, lo: int, hi: int, method: Method, units: Complexes
    ) -> tuple[Integers, Integers, tuple[float, float], Complexes]:
        """The wheel counts, metres per pulse and mid-interval headings of the block
        :meth:`fill` just did."""
        k = hi - lo
        counts = self.left[lo:hi], self.right[lo:hi], self._per_pulse
        if method.weights == _MIDDLE:
            return (*counts, units)
        q = self._travels[: k + 1] if self.lattice.skew else None
        middle = self._directions(_MIDDLE, self._counts[: k + 1], q, np.empty(k, np.complex128))
        return (*counts, middle)


class TravelSource:
    """The increments of wheel travel given as real numbers [m], block by block: the heading
    changes summed in floating point (no lattice). ``theta`` is the heading before the next
    block, ``start`` the run's first (recursive-half's phi is halfway from it)."""

    def __init__(
        self, left: Array, right: Array, separation: float, *, start: float, theta: float
    ):
        self.left, self.right, self.separation = left, right, separation
        self.start, self.theta = start + 0.0, theta + 0.0
        size = min(len(left), _CHUNK)
        self._dtheta = np.empty(size)
        self._angles = np.empty(size)
        self._distance = np.empty(size)
        self._ratio = np.empty(size)

    def fill(self, lo: int, hi: int, method: Method, theta: Array, units: Complexes) -> Array:
        """As :meth:`CountSource.fill`."""
        k = hi - lo
        left, right = self.left[lo:hi], self.right[lo:hi]
        dtheta = np.subtract(right, left, out=self._dtheta[:k])
        dtheta /= self.separation
        theta[0] = self.theta
        theta[1:] = dtheta
        np.cumsum(theta, out=theta)
        self.theta = float(theta[-1])
        unit_vectors(self._direction(method.weights, theta, dtheta, k), units)
        distance = np.add(left, right, out=self._distance[:k])
        distance *= 0.5
        if method.chord:
            half = np.multiply(dtheta, 0.5, out=self._angles[:k])
            distance *= chord_ratios(half, self._ratio[:k])
        return distance

    def _direction(self, weights: Weights, theta: Array, dtheta: Array, k: int) -> Array:
        out = self._angles[:k]
        if weights == _MIDDLE:  # theta(k-1) + dtheta / 2
            return np.add(theta[:-1], np.multiply(dtheta, 0.5, out=out), out=out)
        if weights[1] == 0:  # theta(k-1)
            out[:] = theta[:-1]
            return out
        # halfway from the start: start + (theta(k) - start) / 2
        return np.add(np.multiply(theta[1:] - self.start, 0.5, out=out), self.start, out=out)

    def observed(
        self, lo: int, hi: int, method: Method, units: Complexes, theta: Array
    ) -> tuple[Array, Array, tuple[float, float], Complexes]:
        """The wheel travels [m] (so 1 m per unit) and mid-interval headings of the block
        :meth:`fill` just did."""
        k = hi - lo
        middle: Complexes = units
        if method.weights != _MIDDLE:
            angles = self._direction(_MIDDLE, theta, self._dtheta[:k], k)
            middle = unit_vectors(angles, np.empty(k, np.complex128))
        return self.left[lo:hi], self.right[lo:hi], (1.0, 1.0), middle


Source = CountSource | TravelSource


def run_blocks(
    method: Method,
    source: Source,
    n: int,
    columns: Array,
    position: complex,
    observe: BlockObserver | None = None,
) -> complex:
    """Integrate ``n`` intervals from ``source`` into ``columns`` ``(3, n + 1)`` (rows x, y,
    theta; column 0 holds the pose before, the rest is written), block by block; return the
    position after the last interval. ``observe`` (if given) sees each block once its poses
    are known.

    Each block: the source writes the headings and the directions' unit vectors; the steps
    ``distance * direction`` are summed from the carried position in one complex running sum,
    which adds x and y each in order, as the streaming form does."""
    size = min(n, _CHUNK)
    units = np.empty(size, np.complex128)
    path = np.empty(size + 1, np.complex128)
    for lo in range(0, n, _CHUNK):
        hi = min(n, lo + _CHUNK)
        k = hi - lo
        theta = columns[2, lo : hi + 1]
        direction = units[:k]
        distance = source.fill(lo, hi, method, theta, direction)
        positions = path[: k + 1]
        positions[0] = position
        np.multiply(direction.real, distance, out=positions[1:].real)
        np.multiply(direction.imag, distance, out=positions[1:].imag)
        np.cumsum(positions, out=positions)
        x, y = columns[0, lo : hi + 1], columns[1, lo : hi + 1]
        np.copyto(x, positions.real)
        np.copyto(y, positions.imag)
        position = complex(positions[-1])
        if observe is not None:
            extra: tuple[NDArray[Any], NDArray[Any], tuple[float, float], Complexes]
            if isinstance(source, TravelSource):
                extra = source.observed(lo, hi, method, direction, theta)
            else:
                extra = source.observed(lo, hi, method, direction)
            wheel_left, wheel_right, per_unit, middle = extra
            observe(Block(lo, hi, wheel_left, wheel_right, per_unit, middle, x, y))
    return position


def batch(
    method: Method, source: Source, n: int, pose: Pose, observe: BlockObserver | None = None
) -> Array:
    """``(N + 1, 3)`` poses from ``pose`` and ``source``; ``observe`` sees each :class:`Block`."""
    columns = np.empty((3, n + 1))  # x, y, theta each contiguous; returned transposed
    columns[:, 0] = pose
    run_blocks(method, source, n, columns, complex(pose[0], pose[1]), observe)
    poses: Array = columns.T
    return poses


def lattice_of(spec: RobotSpec) -> Lattice:
    """The integer-heading lattice of a robot's counts (:class:`Lattice`)."""
    return Lattice.of(*spec.meters_per_pulse, spec.wheel_separation)


def headings_of(lattice: Lattice, start: float) -> Headings:
    """The cached headings of one run from ``start`` [rad] on ``lattice``."""
    return Headings.of(start, lattice.step, lattice.skew)


_COUNT_LIMIT: Final = 2.0**53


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
        huge = np.flatnonzero(np.abs(values) > _COUNT_LIMIT)
        if huge.size:
            i = int(huge[0])
            raise InputError(
                f"{name} count of interval {i} is {array[i].item()!r}: counts must be at most "
                "2**53 in magnitude"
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


def count_source(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    directions: ArrayLike | None = None,
    start: float = 0.0,
    headings: Headings | None = None,
    n: int = 0,
    q: int = 0,
    theta: float | None = None,
) -> tuple[Source, int]:
    """The source of a batch integration of pulse counts (checked as :func:`integrate`
    checks them) and the number of intervals: a :class:`CountSource` from the running counts
    ``n``, ``q`` (with ``headings``, default new ones from ``start``), or with wheel scrub a
    :class:`TravelSource` of the scrubbed travel from the heading ``theta`` (default
    ``start``)."""
    if spec.scrub:  # an effective wheelbase that depends on the turn (odometry/scrub.py)
        dl, dr = scrubbed_travel(
            *wheel_travel(counts_left, counts_right, spec, directions=directions), spec.scrub
        )
        now = start if theta is None else theta
        return TravelSource(dl, dr, spec.wheel_separation, start=start, theta=now), dl.size
    left, right = _checked_pair(counts_left, counts_right, spec)
    sign = _check_directions(directions, left.size, spec.encoder == "quadrature")
    left = left.astype(np.int64, copy=False)
    right = right.astype(np.int64, copy=False)
    if sign is not None:
        wheel = sign.astype(np.int64)
        left, right = left * wheel[:, 0], right * wheel[:, 1]
    lattice = lattice_of(spec)
    source = CountSource(
        left,
        right,
        lattice,
        headings_of(lattice, start) if headings is None else headings,
        n=n,
        q=q,
        per_pulse=spec.meters_per_pulse,
    )
    return source, left.size


def travel_source(
    travel_left: ArrayLike,
    travel_right: ArrayLike,
    separation: float,
    *,
    start: float = 0.0,
) -> tuple[TravelSource, int]:
    """The source of a batch integration of wheel travel [m] (checked as
    :func:`integrate_travel` checks it) and the number of intervals."""
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    if dl.ndim != 1 or dl.shape != dr.shape:
        raise InputError(
            f"wheel travel must be two (N,) arrays, got shapes {dl.shape} and {dr.shape}"
        )
    return TravelSource(dl, dr, separation, start=start, theta=start), dl.size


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
    travel from other sources (joint angles times radius, say); the headings are the running
    sum of the heading changes. ``observe`` as in :func:`integrate`.
    """
    chosen = get_method(method)
    start = _pose(pose)
    source, n = travel_source(travel_left, travel_right, wheel_separation, start=start[2])
    return batch(chosen, source, n, start, observe)


def _pose(pose: Pose) -> Pose:
    x0, y0, theta0 = (float(v) for v in pose)
    return (x0, y0, theta0 + 0.0)  # -0.0 as +0.0: no sign of zero depends on the path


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
    start = _pose(pose)
    source, n = count_source(
        counts_left,
        counts_right,
        expect(spec, RobotSpec, "spec"),
        directions=directions,
        start=start[2],
    )
    return batch(chosen, source, n, start, observe)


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
