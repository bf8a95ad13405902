"""Headings of wheel-encoder odometry as integer multiples of one angle.

With integer pulse counts, every heading odometry needs lies on a lattice. Let ``p_l``,
``p_r`` be the wheel travel per pulse and ``b`` the wheelbase; in interval k the right wheel
counts ``R_k`` pulses and the left ``L_k``. The heading changes by ``(R_k p_r - L_k p_l) /
b`` (the paper's eq. 3), which is ``2 h t_k + 2 e s_k`` with the turn count ``t_k = R_k -
L_k``, the travel count ``s_k = R_k + L_k``, the half step ``h = (p_r + p_l) / (4 b)`` and the
skew ``e = (p_r - p_l) / (4 b)`` (zero unless the wheels are calibrated apart). With the
integer running sums ``n_k = t_1 + ... + t_k`` and ``q_k = s_1 + ... + s_k``,

``theta(k) = theta(0) + h (2 n_k) + e (2 q_k)``,

and the heading mid-interval is ``theta(0) + h (n_{k-1} + n_k) + e (q_{k-1} + q_k)``: an
integer count of half steps. The sums are exact (integer arithmetic), so a heading is off by
the rounding of one product and one sum, however long the run: no rounding accumulates, as it
does when the heading is summed or turned interval by interval in floating point.

The unit vector of a heading is taken in two digits, ``m = 1024 j + i`` (``0 <= i < 1024``):
``e^(i (theta(0) + h m)) = e^(i (theta(0) + 1024 h j)) e^(i h i)``, the product of two
unit vectors each computed once (:class:`Digits`), so a run that turns a thousand times costs
no more cosines than one that wanders. :class:`Headings` caches those products over the
integers m a run spans; an integer heading is then one gather. Where the span is larger than
a run's intervals, the product is formed for each interval (two gathers and a complex
product). The product is the definition of the unit vector for every m, cached or not
(:class:`IntegerCache`), so a cache changes the speed, never a bit; its error is that of one
product of correctly rounded unit vectors, about an ulp, whatever the run's length. With
the wheels calibrated apart, the travel count's share ``e^(i e u)`` is one more such product.
For wheel travel given as real numbers (wheel scrub, joint angles), the headings are summed
instead (:mod:`~robosurvey.odometry.methods`) and :func:`unit_vectors` applied to them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Digits",
    "Headings",
    "IntegerCache",
    "Lattice",
    "chord_ratios",
    "rotate",
    "rotated",
    "unit_vectors",
]

Array = NDArray[np.float64]
Complexes = NDArray[np.complex128]
Integers = NDArray[np.int64]

_SLACK: Final = 1 << 10  # entries added beyond what a table is asked to cover, at least
_DIGIT: Final = 10  # bits of the low digit of a heading's count of half steps
_LOW: Final = (1 << _DIGIT) - 1


def unit_vectors(angles: Array, out: Complexes) -> Complexes:
    """``e^(i angle)`` of each of ``angles`` [rad] into ``out``: numpy's cosine and sine.

    The one place odometry takes the cosine and sine of a heading: batch and streaming both
    come here (the streaming form with one angle), so they agree to the bit."""
    np.cos(angles, out=out.real)
    np.sin(angles, out=out.imag)
    return out


def rotate(a: Complexes, b: Complexes, out: Complexes) -> Complexes:
    """The products ``a b`` into ``out``, each part rounded as Python's floats round
    ``a.real * b.real - a.imag * b.imag`` and ``a.real * b.imag + a.imag * b.real`` (no fused
    multiply-add), so that :func:`rotated` gives the same bits."""
    real = np.multiply(a.real, b.real)
    real -= np.multiply(a.imag, b.imag)
    imag = np.multiply(a.real, b.imag)
    imag += np.multiply(a.imag, b.real)
    out.real, out.imag = real, imag
    return out


def rotated(a: complex, b: complex) -> complex:
    """One product of :func:`rotate`."""
    return complex(a.real * b.real - a.imag * b.imag, a.real * b.imag + a.imag * b.real)


def chord_ratios(half: Array, out: Array) -> Array:
    """``sin(h) / h`` of each half heading change ``h`` [rad] (1 where ``h = 0``): the chord
    of a constant-curvature arc over its length."""
    out[:] = 1.0
    np.divide(np.sin(half), half, out=out, where=half != 0)
    return out


@dataclass(frozen=True, slots=True)
class Lattice:
    """The constants of integer headings for one robot (module docstring).

    ``step`` the half step h [rad per count of half steps], ``skew`` e [rad], and for the
    axle-centre travel ``D = s half_sum + t half_diff`` [m], ``half_sum = (p_l + p_r) / 4``
    and ``half_diff = (p_r - p_l) / 4`` (the sum and the difference of the per-pulse travels
    are each rounded once; their halves are exact)."""

    step: float
    skew: float
    half_sum: float
    half_diff: float

    @classmethod
    def of(cls, per_left: float, per_right: float, separation: float) -> Lattice:
        """The lattice of a robot with ``per_left``, ``per_right`` [m per pulse] and wheelbase
        ``separation`` [m]."""
        half_sum = 0.25 * (per_left + per_right)
        half_diff = 0.25 * (per_right - per_left)
        return cls(half_sum / separation, half_diff / separation, half_sum, half_diff)


class IntegerCache:
    """The values of an elementwise function of integers, cached over the span a run visits.

    ``function(m, out)`` writes the value of each integer of ``m`` into ``out`` (of
    ``dtype``), each entry a function of the same entry of ``m`` only. The cache grows on
    demand up to the ``limit`` a call gives; beyond it the function is applied directly, so the
    cache changes the speed, never a bit.
    """

    __slots__ = ("_function", "_lo", "_scalar", "_values")

    def __init__(
        self,
        function: Callable[[Integers, Any], Any],
        dtype: type[np.generic],
        scalar: Callable[[int], Any] | None = None,
    ):
        self._function = function
        self._scalar = scalar  # the function of one integer, if cheaper than of an array
        self._lo = 0
        self._values: NDArray[Any] = np.empty(0, dtype)

    def _covers(self, lo: int, hi: int, limit: int) -> bool:
        """Whether the cache holds every integer in ``[lo, hi]``, growing it if that keeps it
        within ``limit`` entries."""
        have_lo, have_hi = self._lo, self._lo + len(self._values)
        if have_lo <= lo and hi < have_hi:
            return True
        if not len(self._values):
            have_lo = have_hi = lo
        size = max(have_hi - have_lo, _SLACK)
        new_lo = min(lo, have_lo - size) if lo < have_lo else have_lo
        new_hi = max(hi + 1, have_hi + size) if hi >= have_hi else have_hi
        if new_hi - new_lo > limit:  # no slack then, only what is asked
            new_lo, new_hi = min(lo, have_lo), max(hi + 1, have_hi)
            if new_hi - new_lo > limit:
                return False
        values = np.empty(new_hi - new_lo, self._values.dtype)
        old = slice(have_lo - new_lo, have_hi - new_lo)
        values[old] = self._values
        for part in (slice(0, old.start), slice(old.stop, len(values))):
            if part.stop > part.start:
                self._function(np.arange(new_lo + part.start, new_lo + part.stop), values[part])
        self._lo, self._values = new_lo, values
        return True

    def take(self, m: Integers, out: NDArray[Any], scratch: Integers, limit: int) -> NDArray[Any]:
        """The value at each of ``m`` into ``out`` (``scratch``: int64, as long as ``m``)."""
        if len(m) and self._covers(int(m.min()), int(m.max()), limit):
            index = np.subtract(m, self._lo, out=scratch)
            return np.take(self._values, index, out=out, mode="clip")  # in range: checked
        self._function(m, out)
        return out

    def value(self, m: int, limit: int = 1 << 16) -> Any:
        """The value at one integer m (for streaming), as :meth:`take` gives it."""
        i = m - self._lo
        if not 0 <= i < len(self._values) and not self._covers(m, m, limit):
            if self._scalar is not None:
                return self._scalar(m)
            out = np.empty(1, self._values.dtype)
            self._function(np.array([m]), out)
            return out[0].item()
        return self._values[m - self._lo].item()


class Digits:
    """``e^(i (base + step m))`` for integers m as the product of two cached unit vectors,
    ``high(m >> 10) low(m & 1023)``: ``high(j) = e^(i (base + (1024 step) j))`` and
    ``low(i) = e^(i step i)``, each :func:`unit_vectors` of its angle."""

    __slots__ = ("_limit", "high", "low")

    def __init__(self, base: float, step: float, limit: int = 1 << 20):
        coarse = step * (1 << _DIGIT)  # exact: a power of two

        def high(j: Integers, out: Complexes) -> Complexes:
            return unit_vectors(np.add(np.multiply(j, coarse), base), out)

        def low(i: Integers, out: Complexes) -> Complexes:
            return unit_vectors(np.multiply(i, step), out)

        self.high = IntegerCache(high, np.complex128)
        self.low = IntegerCache(low, np.complex128)
        self._limit = limit

    def __call__(self, m: Integers, out: Complexes) -> Complexes:
        """The unit vector of each of ``m`` into ``out``."""
        scratch = np.empty(len(m), np.int64)
        high = self.high.take(m >> _DIGIT, np.empty(len(m), np.complex128), scratch, self._limit)
        low = self.low.take(m & _LOW, np.empty(len(m), np.complex128), scratch, self._limit)
        return rotate(high, low, out)

    def one(self, m: int) -> complex:
        """The unit vector of one m, as :meth:`__call__` gives it."""
        high: complex = self.high.value(m >> _DIGIT, self._limit)
        low: complex = self.low.value(m & _LOW, self._limit)
        return rotated(high, low)


@dataclass(frozen=True, slots=True)
class Headings:
    """The integer headings of one run: ``start + step m`` [rad] for a count m of half steps
    and their unit vectors (:class:`Digits`), the chord ratio of an interval of turn count t
    (half heading change ``step t``), and the unit vectors ``e^(i skew u)`` of a travel count
    u, each cached (:class:`IntegerCache`). The heading after a turn count n is ``start +
    full_step n`` (``full_step = 2 step``: the same number as ``step (2 n)``, since doubling
    is exact)."""

    start: float
    step: float
    full_step: float
    units: IntegerCache
    chords: IntegerCache
    skews: IntegerCache

    @classmethod
    def of(cls, start: float, step: float, skew: float = 0.0) -> Headings:
        """The headings from ``start`` [rad] in half steps of ``step`` [rad], and ``skew``
        [rad] per half step of the travel count (the wheels' calibrated difference)."""
        start += 0.0  # -0.0 as +0.0, so that no sign of zero depends on the path

        def chords(t: Integers, out: Array) -> Array:
            return chord_ratios(np.multiply(t, step), out)

        units, skews = Digits(start, step), Digits(0.0, skew)
        return cls(
            start,
            step,
            2.0 * step,
            IntegerCache(units, np.complex128, units.one),
            IntegerCache(chords, np.float64),
            IntegerCache(skews, np.complex128, skews.one),
        )
