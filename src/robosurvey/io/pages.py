"""Memory pages mapped before they are written, by a thread of their own.

On this project's benchmark machine (a virtual machine whose host takes back the guest's free
memory) and on any Linux whose kernel compacts memory for huge pages on a fault, the first
write to fresh memory costs far more than the write: 330 MB of fresh arrays filled batch by
batch took 0.65-2.0 s against 0.3-0.4 s populated at once, and 100 MB written to a new file
took 0.7-1.5 s a few seconds after the previous run freed its pages, against 0.05-0.07 s at
once (``docs/speed.md``). Three tools move that cost off the writer's path:

- :func:`fresh_array`: an array in fresh, unpopulated small pages of its own;
- :func:`populate_behind`: those pages mapped by a background thread while the caller fills
  them from the front (``madvise(MADV_POPULATE_WRITE)``, which lets go of the interpreter);
- :func:`file_pages_ahead`: the same for the page cache of a file being written, through a
  shared mapping of the part about to be written (the log reader's output arrays and
  ``odometry run``'s output file use these).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import mmap
import os
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any, BinaryIO, Final, cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["POPULATE_STEP", "file_pages_ahead", "fresh_array", "populate_behind"]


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

    thread = threading.Thread(target=run, name="populate", daemon=True)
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


@contextlib.contextmanager
def file_pages_ahead(handle: BinaryIO, size: int) -> Iterator[threading.Thread | None]:
    """Have the page cache hold the next ``size`` bytes of the file behind ``handle`` (a new
    file written from its end, opened for reading and writing underneath, as
    :func:`tempfile.mkstemp` opens it) before the caller writes them.

    The file is extended to ``size`` bytes beyond the handle's position, that part mapped
    shared and populated by :func:`populate_behind` while the caller writes; on leaving, the
    file is cut where the handle then stands, so its bytes are exactly those written whether
    ``size`` was too large or too small (past ``size`` the writes take their pages as usual).
    Where the advice is not available, or the handle is no file's (a pipe, a buffer in
    memory) or cannot be mapped, nothing is done.
    """
    try:
        handle.flush()
        fd, start = handle.fileno(), handle.tell()
    except (OSError, ValueError):  # not a file of its own (io.UnsupportedOperation), a pipe
        fd = start = -1
    if fd < 0 or _madvise() is None or size < 1 << 20 or os.fstat(fd).st_size > start:
        yield None
        return
    base = start - start % mmap.ALLOCATIONGRANULARITY
    os.ftruncate(fd, start + size)
    try:
        mapping = mmap.mmap(fd, start + size - base, flags=mmap.MAP_SHARED, offset=base)
    except OSError:
        mapping = None
    thread = None
    try:
        if mapping is not None:
            thread = populate_behind([np.frombuffer(mapping, np.uint8)])
        yield thread
    finally:
        if thread is not None:
            thread.join()
        if mapping is not None:
            with contextlib.suppress(BufferError):  # a view still held: unmapped when freed
                mapping.close()
        handle.flush()
        os.ftruncate(fd, max(handle.tell(), start))
