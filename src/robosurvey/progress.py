"""Progress bars of long computations, on stderr, made only when they are shown.

A hidden bar is not a disabled ``tqdm`` but no ``tqdm`` at all: importing it costs every
command about 0.09 s, and its first bar makes a multiprocessing lock that a stopped campaign
worker leaves behind as a leaked semaphore.
"""

from __future__ import annotations

import contextlib
from typing import Any, Protocol

__all__ = ["Bar", "progress_bar"]


class Bar(Protocol):
    """What a computation may do with its bar."""

    def update(self, n: float = 1) -> object:
        """Advance by ``n`` units."""

    def set_description(self, desc: str) -> object:
        """Name the stage now running."""


class _NoBar:
    """A bar not shown."""

    def update(self, n: float = 1) -> None:
        """Nothing to advance."""

    def set_description(self, desc: str) -> None:
        """Nothing to name."""


def progress_bar(
    shown: bool, *, total: int, unit: str, unit_scale: bool = False
) -> contextlib.AbstractContextManager[Bar]:
    """A bar of ``total`` ``unit`` on stderr, cleared when done, or none when not ``shown``."""
    if not shown:
        return contextlib.nullcontext(_NoBar())
    from tqdm import tqdm

    bar: Any = tqdm(total=total, unit=unit, unit_scale=unit_scale, leave=False)
    return bar  # type: ignore[no-any-return]
