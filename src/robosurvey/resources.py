"""The resource guard: refuse work too big for this machine before it starts.

Every piece of work whose size the user chooses (cells of a grid, Monte Carlo objects, runs,
samples of a simulation) estimates the bytes it will hold at its peak and, where it can run for
long, how many elementary steps it does; :func:`check_memory` compares the first with the
memory available now and raises :class:`~robosurvey.errors.ResourceError` with both numbers
("survey of 100000 x 100000 cells needs about 596 GiB, 22.4 GiB available") instead of letting
the machine swap or die; :func:`check_work` refuses step counts beyond a stated ceiling.

How a command or library function uses it::

    from robosurvey.resources import check_memory

    check_memory(rows * cols * BYTES_PER_CELL, f"a {rows} x {cols} grid")

Estimates are rough (a factor of two is fine): their job is to stop the hopeless cases, with a
message that says how far off they are, not to budget tightly. Work whose estimate is below
:data:`SMALL` bytes is never refused.

The available memory is ``MemAvailable`` of ``/proc/meminfo`` (Linux), capped by a cgroup v2
or v1 memory limit when one applies (containers), with ``os.sysconf`` as the fallback on other
systems; when nothing can be read the check is skipped rather than guessed. psutil is not a
dependency. A limit the system does not show (a shared machine's rule, a job scheduler's
share, a watchdog that kills large processes) is given in the environment variable
:data:`MEMORY_VARIABLE`: ``ROBOSURVEY_MEMORY=8GiB`` plans for at most 8 GiB.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Final

from robosurvey.errors import InputError, ResourceError

__all__ = [
    "MEMORY_VARIABLE",
    "SMALL",
    "TIME_LIMIT",
    "available_memory",
    "check_memory",
    "check_time",
    "check_work",
    "format_bytes",
    "format_seconds",
    "memory_cap",
]

TIME_LIMIT: Final = 3600.0
"""Work estimated to take longer than this [s] on a machine like the project's reference one
(2 cores) is refused by :func:`check_time`; shorter work shows progress and stops on Ctrl-C."""

SMALL: Final = 256 * 2**20
"""Estimates below this many bytes (256 MiB) are never refused."""

MEMORY_VARIABLE: Final = "ROBOSURVEY_MEMORY"
"""The environment variable that caps the memory the guard plans for: a byte count with an
optional unit, ``8GiB``, ``512MiB``, ``8e9`` (bytes), ``16GB`` (powers of 1000)."""

_UNITS: Final = {
    "B": 1,
    "KiB": 2**10,
    "MiB": 2**20,
    "GiB": 2**30,
    "TiB": 2**40,
    "kB": 10**3,
    "MB": 10**6,
    "GB": 10**9,
    "TB": 10**12,
}

_HEADROOM: Final = 0.8
"""Only this fraction of the available memory is planned for; the rest is the interpreter,
matplotlib, temporaries an estimate misses, and the other programs on the machine."""


def format_bytes(count: float) -> str:
    """A byte count as a person reads it: ``format_bytes(40 * 2**30) == "40 GiB"``.

    >>> format_bytes(1536), format_bytes(22.4 * 2**30), format_bytes(3e15)
    ('1.5 KiB', '22.4 GiB', '2.66 PiB')
    """
    value = float(count)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(value) < 1024:
            return f"{value:.3g} {unit}"
        value /= 1024
    return f"{value:.3g} PiB"


def _meminfo(path: Path = Path("/proc/meminfo")) -> int | None:
    try:
        text = path.read_text(encoding="ascii", errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            parts = line.split()
            if len(parts) >= 2 and parts[1].isdigit():
                return int(parts[1]) * 1024
    return None


def _cgroup_room() -> int | None:
    """Bytes left under a cgroup memory limit, or None when there is no limit."""
    candidates = (
        (Path("/sys/fs/cgroup/memory.max"), Path("/sys/fs/cgroup/memory.current")),
        (
            Path("/sys/fs/cgroup/memory/memory.limit_in_bytes"),
            Path("/sys/fs/cgroup/memory/memory.usage_in_bytes"),
        ),
    )
    for limit_file, usage_file in candidates:
        try:
            limit_text = limit_file.read_text(encoding="ascii").strip()
            usage_text = usage_file.read_text(encoding="ascii").strip()
        except OSError:
            continue
        if not (limit_text.isdigit() and usage_text.isdigit()):
            return None  # "max": no limit
        limit = int(limit_text)
        if limit >= 2**60:  # cgroup v1 writes "no limit" as a huge number
            return None
        return max(limit - int(usage_text), 0)
    return None


def memory_cap(text: str | None = None) -> int | None:
    """The bytes of :data:`MEMORY_VARIABLE` (or of ``text``), None when it is not set.

    >>> memory_cap("8GiB"), memory_cap("1.5 MB"), memory_cap("4096"), memory_cap("")
    (8589934592, 1500000, 4096, None)

    Raises
    ------
    InputError
        A value that is not a positive number of bytes with one of the units
        (B, KiB, MiB, GiB, TiB, kB, MB, GB, TB).
    """
    value = os.environ.get(MEMORY_VARIABLE) if text is None else text
    if value is None or not value.strip():
        return None
    body = value.strip()
    number = body.rstrip("BbKkMmGgTtIi ")
    unit = body[len(number) :].strip().upper()
    scales = {name.upper(): scale for name, scale in _UNITS.items()} | {"": 1}
    try:
        count = float(number) * scales[unit]
    except (ValueError, KeyError):
        count = math.nan
    if not (math.isfinite(count) and count >= 1):
        raise InputError(
            f"{MEMORY_VARIABLE} must be a positive amount of memory such as 8GiB or 512MiB "
            f"(units {', '.join(_UNITS)}), got {value!r}"
        )
    return int(count)


def available_memory() -> int | None:
    """Bytes of memory a new allocation can use now without swapping, or None if unknown;
    never more than :data:`MEMORY_VARIABLE` says."""
    found = _meminfo()
    if found is None:
        try:
            found = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            found = None
    for room in (_cgroup_room(), memory_cap()):
        if room is not None:
            found = room if found is None else min(found, room)
    return found


def check_memory(needed: float, what: str, *, available: int | None = None) -> None:
    """Refuse ``what`` if it needs more than the memory available (with some headroom).

    Parameters
    ----------
    needed
        Estimated peak bytes of the work (a float, so products of huge sizes do not overflow).
    what
        The work, as the message should name it: ``"survey of 10000 x 10000 cells"``.
    available
        Bytes available, as the caller knows them; default :func:`available_memory` now
        (capped by :data:`MEMORY_VARIABLE`).

    Raises
    ------
    ResourceError
        ``"<what> needs about 40 GiB, 22 GiB available"``.
    InputError
        :data:`MEMORY_VARIABLE` is set to something that is not an amount of memory (checked
        for small work too, so a typo is found at once).

    Examples
    --------
    >>> check_memory(2**40, "a 1 TiB array", available=16 * 2**30)
    Traceback (most recent call last):
    ...
    robosurvey.errors.ResourceError: a 1 TiB array needs about 1 TiB of memory, 16 GiB available
    """
    memory_cap()  # a bad ROBOSURVEY_MEMORY is refused whatever the size of the work
    if math.isfinite(needed) and needed <= SMALL:
        return
    room = available_memory() if available is None else available  # the former is capped
    if room is None:
        return
    if not math.isfinite(needed) or needed > _HEADROOM * room:
        shown = format_bytes(needed) if math.isfinite(needed) else "an unbounded amount"
        usable = "" if needed > room else f" ({format_bytes(_HEADROOM * room)} usable)"
        raise ResourceError(
            f"{what} needs about {shown} of memory, {format_bytes(room)} available{usable}"
        )


def check_work(steps: float, what: str, *, limit: float, unit: str = "steps") -> None:
    """Refuse ``what`` if it does more than ``limit`` elementary steps.

    Used where the time, not the memory, is what cannot be afforded: the message states the
    count and the ceiling, so the user can shrink the right option.

    >>> check_work(1e15, "1e15 objects", limit=1e10, unit="object-steps")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    robosurvey.errors.ResourceError: 1e15 objects needs about 1e+15 object-steps; ...
    """
    if not math.isfinite(steps) or steps > limit:
        raise ResourceError(
            f"{what} needs about {steps:.3g} {unit}; at most {limit:.3g} are allowed"
        )


def format_seconds(seconds: float) -> str:
    """A duration as a person reads it.

    >>> format_seconds(42), format_seconds(600), format_seconds(8280), format_seconds(3e6)
    ('42 s', '10 min', '2.3 h', '34.7 days')
    """
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 86400:.3g} days"


def check_time(seconds: float, what: str, *, limit: float = TIME_LIMIT) -> None:
    """Refuse ``what`` if its estimated duration exceeds ``limit`` seconds.

    The estimate comes from rates measured on the project's reference machine (see
    :mod:`robosurvey.budgets`); the message says so, and names the limit.

    >>> check_time(8280, "a mission")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    robosurvey.errors.ResourceError: a mission would take about 2.3 h (estimated); the limit ...
    """
    if not math.isfinite(seconds) or seconds > limit:
        shown = format_seconds(seconds) if math.isfinite(seconds) else "forever"
        raise ResourceError(
            f"{what} would take about {shown} (estimated); the limit is {format_seconds(limit)}"
        )
