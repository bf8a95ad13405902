"""Atomic file writes: a temporary file beside the target, then a rename.

An interrupted run never leaves a half-written file under the final name; a file that
existed is replaced only once the new one is complete.

Two levels:

- :func:`atomic_open`, :func:`write_text_atomic`, :func:`write_bytes_atomic` write one file.
- :func:`stage` writes the content into a temporary file beside the target and returns a
  :class:`Staged` whose :meth:`~Staged.publish` renames it into place (or
  :meth:`~Staged.discard` removes it). The command line's output writer
  (:mod:`robosurvey.cli.outputs`) stages every output of a command first and publishes them
  together, so a failure while writing the third file leaves the first two untouched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, BinaryIO

__all__ = [
    "Staged",
    "atomic_open",
    "release_cache",
    "stage",
    "stage_directory",
    "write_bytes_atomic",
    "write_text_atomic",
]


@dataclass(slots=True)
class Staged:
    """A complete temporary file (or folder) ``tmp`` waiting to replace ``target``."""

    tmp: Path
    target: Path
    is_dir: bool = False

    def publish(self) -> None:
        """Rename the temporary file onto the target (atomic on one file system)."""
        if self.is_dir:
            os.rename(self.tmp, self.target)  # the target must not exist
            with contextlib.suppress(OSError):
                self.tmp.parent.rmdir()
        else:
            os.replace(self.tmp, self.target)

    def discard(self) -> None:
        """Remove the temporary file; the target is left as it was."""
        if self.is_dir:
            shutil.rmtree(self.tmp.parent, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.tmp)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def release_cache(target: Path) -> None:
    """Ask the kernel to drop the cached pages of the regular file ``target`` (about to be
    replaced): its bytes on disk stay as they are, and nothing else is done (not a regular
    file, missing, or no ``posix_fadvise`` on the platform).

    The new file's pages are then taken from memory freed just before instead of after it is
    written. On the benchmark machine, a virtual machine whose host takes back the guest's
    free pages a few seconds after they are freed, ``odometry run`` writing 161 MB over its
    last output took 1.34 s median against 1.72 s without (10 interleaved runs each;
    ``docs/speed.md``, "odometry run").
    """
    advise = getattr(os, "posix_fadvise", None)
    try:
        if advise is None or not target.is_file():  # a FIFO is never opened here
            return
        fd = os.open(target, os.O_RDONLY | os.O_NONBLOCK)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            advise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
    finally:
        os.close(fd)


def stage(target: str | Path, write: Callable[[BinaryIO], Any]) -> Staged:
    """Write a temporary file beside ``target`` with ``write(handle)`` and return it staged.

    The file gets the usual permissions (0666 less the umask) and is flushed to disk. If
    ``write`` raises, the temporary file is removed and the error propagates. The cached
    pages of a file ``target`` replaces are dropped first (:func:`release_cache`).
    """
    target = Path(target)
    release_cache(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return Staged(tmp=Path(tmp), target=target)


def stage_directory(target: str | Path) -> Staged:
    """A fresh path ``<tmp folder>/<target name>`` beside ``target`` for a tool that writes a
    whole folder (a rosbag2 writer); :meth:`Staged.publish` renames it to ``target``."""
    target = Path(target)
    holder = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    return Staged(tmp=holder / target.name, target=target, is_dir=True)


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file for writing that replaces ``path`` when the block ends cleanly.

    ``mode`` is ``"w"`` (text, UTF-8, ``\\n`` line ends) or ``"wb"``. On an exception the
    temporary file is removed and ``path`` is left as it was. Missing parent folders are made.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    release_cache(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        if mode == "w":
            handle: IO[Any] = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        else:
            handle = os.fdopen(fd, "wb")
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_open(path, "w") as handle:
        handle.write(text)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)
