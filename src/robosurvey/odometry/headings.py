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

:class:`Headings` holds ``theta(0) + h m`` and its unit vector ``e^(i (theta(0) + h m))``
for the integers m a run spans, each computed once; integer headings are then one gather.
Where the span is larger than a run's intervals the values are computed directly
(:class:`IntegerCache`), with the same formula, so a table changes the speed, never a bit.
For wheel travel given as real numbers (wheel scrub, joint angles), the headings are summed
instead (:mod:`~robosurvey.odometry.methods`) and the same :func:`unit_vectors` applied.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

__all__ = ["Headings", "IntegerCache", "Lattice", "chord_ratios", "unit_vectors"]

Array = NDArray[np.float64]
Complexes = NDArray[np.complex128]
Integers = NDArray[np.int64]

_SLACK: Final = 1 << 10  # entries added beyond what a table is asked to cover, at least


def unit_vectors(angles: Array, out: Complexes) -> Complexes:
    """``e^(i angle)`` of each of ``angles`` [rad] into ``out``: numpy's cosine and sine.

    The one place odometry takes the cosine and sine of a heading: batch and streaming both
    come here (the streaming form with one angle), so they agree to the bit."""
    np.cos(angles, out=out.real)
    np.sin(angles, out=out.imag)
    return out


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

    __slots__ = ("_function", "_lo", "_values")

    def __init__(self, function: Callable[[Integers, Any], Any], dtype: type[np.generic]):
        self._function = function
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
            out = np.empty(1, self._values.dtype)
            self._function(np.array([m]), out)
            return out[0].item()
        return self._values[m - self._lo].item()


@dataclass(frozen=True, slots=True)
class Headings:
    """The integer headings of one run: ``start + step m`` [rad] for a count m of half steps,
    their unit vectors, and the chord ratio of an interval of turn count t (half heading
    change ``step t``), each cached (:class:`IntegerCache`). The heading after a turn count n
    is ``start + full_step n`` (``full_step = 2 step``: the same number as ``step (2 n)``,
    since doubling is exact)."""

    start: float
    step: float
    full_step: float
    angles: IntegerCache
    units: IntegerCache
    chords: IntegerCache

    @classmethod
    def of(cls, start: float, step: float) -> Headings:
        """The headings from ``start`` [rad] in half steps of ``step`` [rad]."""
        start += 0.0  # -0.0 as +0.0, so that no sign of zero depends on the path

        def angles(m: Integers, out: Array) -> Array:
            return np.add(np.multiply(m, step, out=out), start, out=out)

        def units(m: Integers, out: Complexes) -> Complexes:
            return unit_vectors(angles(m, np.empty(len(m))), out)

        def chords(t: Integers, out: Array) -> Array:
            return chord_ratios(np.multiply(t, step), out)

        return cls(
            start,
            step,
            2.0 * step,
            IntegerCache(angles, np.float64),
            IntegerCache(units, np.complex128),
            IntegerCache(chords, np.float64),
        )
