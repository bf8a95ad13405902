"""Where the rules write a log's intervals: slots for each batch, in arrays that outlive it.

The file reader's whole-log result (:meth:`~robosurvey.io.logs.EncoderLog.gather`) has the
rules write every batch's counts, lines and times straight into the final arrays
(:class:`Columns`), sized once from the first batch's density, instead of into arrays of
their own that are then copied; a stream of batches gets fresh arrays for each
(:func:`fresh_slots`).
"""

from __future__ import annotations

import ctypes
import functools
import math
import mmap
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any, Final, NamedTuple, cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["Columns", "Slots", "fresh_array", "fresh_slots", "populate_behind"]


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


def fresh_array(dtype: type[np.generic], size: int) -> NDArray[Any]:
    """An uninitialised array of ``size`` values in fresh memory of small pages, mapped but not
    yet populated where the platform can (an anonymous ``mmap``, for 1 MiB or more), else
    ``np.empty``. The pages a caller never writes take no memory (the room a grown array keeps
    in reserve), and :func:`populate_behind` can populate them while the caller works.

    A large array filled batch by batch otherwise takes its pages one fault at a time, and
    numpy asks for huge pages there: when the kernel compacts memory to find them (its default
    on a fault in such a range) the 330 MB of a 10M-line log took 0.65-2.0 s to fill on the
    benchmark machine, against 0.3-0.4 s to populate small pages at once and fill them.
    """
    nbytes = np.dtype(dtype).itemsize * size
    if not hasattr(mmap, "MAP_ANONYMOUS") or nbytes < 1 << 20:
        return np.empty(size, dtype=dtype)
    flags = mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS
    return np.frombuffer(mmap.mmap(-1, nbytes, flags=flags), dtype=dtype)


def populate_behind(arrays: Sequence[NDArray[Any]]) -> threading.Thread | None:
    """Populate the pages of ``arrays`` (fresh, unpopulated mappings from :func:`fresh_array`)
    in a thread of their own, front to back in steps of :data:`POPULATE_STEP` bytes taken from
    each array in turn, so that a caller filling them from the front finds its pages there.

    The thread asks the kernel through ``madvise(MADV_POPULATE_WRITE)`` (Linux 5.14 on), called
    through ``ctypes``, which lets go of the interpreter during the call; ``mmap`` with
    ``MAP_POPULATE`` holds it for the whole 0.1-0.2 s that 330 MB take, stopping every other
    thread's Python (the log's parser threads) meanwhile. The advice maps pages without
    touching their contents, so the caller may write the arrays while the thread runs (a page
    the thread has not reached yet the caller's write maps itself). Where the advice is not
    available nothing is done (None), and the caller's writes map the pages as they go.
    """
    madvise = _madvise()
    if madvise is None:
        return None
    views = [a.reshape(-1).view(np.uint8) for a in arrays if a.nbytes >= 1 << 20]

    def run() -> None:
        longest = max((len(v) for v in views), default=0)
        for offset in range(0, longest, POPULATE_STEP):
            for view in views[:]:
                part = view[offset : offset + POPULATE_STEP]
                if part.size and madvise(part.ctypes.data, part.size, MADV_POPULATE_WRITE):
                    views.remove(view)  # refused (not a mapping of ours): left to the caller

    thread = threading.Thread(target=run, name="log-populate", daemon=True)
    thread.start()
    return thread


POPULATE_STEP: Final = 8 << 20
"""Bytes of one array populated at a time by :func:`populate_behind`."""

MADV_POPULATE_WRITE: Final = 23
"""Linux's advice to map pages writable (``<linux/mman.h>``, from Linux 5.14; Python's
``mmap`` module names it only from 3.14)."""


@functools.cache
def _madvise() -> Callable[[int, int, int], int] | None:
    """libc's ``madvise``, on Linux (None elsewhere, or without a libc to load)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = ctypes.CDLL(None, use_errno=True).madvise
    except (OSError, AttributeError):
        return None
    function.argtypes = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int)
    function.restype = ctypes.c_int
    return cast(Callable[[int, int, int], int], function)
