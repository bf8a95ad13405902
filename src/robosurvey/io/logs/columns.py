"""Where the rules write a log's intervals: slots for each batch, in arrays that outlive it.

The file reader's whole-log result (:meth:`~robosurvey.io.logs.EncoderLog.gather`) has the
rules write every batch's counts, lines and times straight into the final arrays
(:class:`Columns`), sized once from the first batch's density, instead of into arrays of
their own that are then copied; a stream of batches gets fresh arrays for each
(:func:`fresh_slots`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from robosurvey.io.pages import fresh_array, populate_behind

__all__ = ["Columns", "Slots", "fresh_slots"]


class Slots(NamedTuple):
    """Room for ``n`` intervals: counts, the line ending each, its end time (None without)."""

    left: NDArray[np.int64]
    right: NDArray[np.int64]
    lines: NDArray[np.int64]
    times: NDArray[np.float64] | None


def fresh_slots(n: int, timed: bool) -> Slots:
    """Arrays of their own for ``n`` intervals."""
    times = np.empty(n) if timed else None
    return Slots(np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64), times)


class Columns:
    """The intervals of a whole log, batch after batch: :meth:`take` hands out the next
    slots, views of four arrays allocated at the first batch at the size ``expect(n)``
    predicts from it (grown by half, into new arrays, when that was short), :meth:`result`
    the filled part. ``times`` holds one more value: the time the first interval starts."""

    def __init__(self, expect: Callable[[int], int]) -> None:
        self._expect = expect
        self._arrays: Slots | None = None
        self.size = 0

    def take(self, n: int, timed: bool) -> Slots:
        """Slots for the next ``n`` intervals."""
        if not n:
            return fresh_slots(0, timed)
        if self._arrays is None:
            self._arrays = _allocated(max(n, self._expect(n)), timed, populate=True)
        elif self.size + n > len(self._arrays.left):
            room = max(self.size + n, len(self._arrays.left) * 3 // 2)
            grown = _allocated(room, timed, populate=False)  # slots handed out view the old
            for old, new in zip(self._arrays[:3], grown[:3], strict=True):
                new[: self.size] = old[: self.size]
            if self._arrays.times is not None and grown.times is not None:
                grown.times[: self.size + 1] = self._arrays.times[: self.size + 1]
            self._arrays = grown
        start, end = self.size, self.size + n
        self.size = end
        left, right, lines, times = self._arrays
        ends = times[start + 1 : end + 1] if times is not None else None
        return Slots(left[start:end], right[start:end], lines[start:end], ends)

    def result(self, start: float | None) -> Slots | None:
        """The filled part (``times`` starting with ``start``); None if nothing was taken."""
        if self._arrays is None:
            return None
        left, right, lines, times = self._arrays
        n = self.size
        if times is not None:
            times[0] = math.nan if start is None else start  # a timed log's first start
            times = times[: n + 1]
        return Slots(left[:n], right[:n], lines[:n], times)


def _allocated(room: int, timed: bool, *, populate: bool) -> Slots:
    left, right, lines = (fresh_array(np.int64, room) for _ in range(3))
    times = fresh_array(np.float64, room + 1) if timed else None
    slots = Slots(left, right, lines, times)
    if populate:
        populate_behind([a for a in slots if a is not None])
    return slots
