"""The project's exceptions.

Every error robosurvey raises on purpose derives from :class:`RobosurveyError`; errors caused
by bad input also derive from :class:`ValueError`, so ``except ValueError`` keeps working for
callers who do not know this module. The command line catches :class:`RobosurveyError`, prints
its message on one line and exits with status 2.
"""

from __future__ import annotations

from typing import TypeVar

__all__ = [
    "InputError",
    "LogFormatError",
    "OutputError",
    "PathError",
    "ResourceError",
    "RobosurveyError",
    "SpecError",
    "UnitError",
    "UnknownNameError",
    "WrongTypeError",
    "expect",
]

T = TypeVar("T")


class RobosurveyError(Exception):
    """Root of every exception raised by robosurvey."""


class InputError(RobosurveyError, ValueError):
    """A value given by the user is not allowed; the message names it and what is allowed."""


class UnitError(InputError):
    """A quantity such as ``"15cm"`` or ``"60rpm"`` cannot be read or has the wrong unit."""


class SpecError(InputError):
    """A robot specification (or its TOML file) is incomplete or inconsistent."""


class UnknownNameError(InputError):
    """A planner, odometry method or other registered name does not exist."""


class PathError(InputError):
    """A cell path jumps, leaves the grid or enters a blocked cell.

    ``index`` is the position of the offending cell in the path (0-based), ``line`` the line of
    the file it came from when there was one (1-based).
    """

    def __init__(self, message: str, *, index: int | None = None, line: int | None = None):
        super().__init__(message)
        self.index = index
        self.line = line


class LogFormatError(InputError):
    """A log or data file cannot be read; ``line`` is the 1-based line number when known."""

    def __init__(self, message: str, *, line: int | None = None):
        super().__init__(message)
        self.line = line


class OutputError(InputError):
    """An output location cannot be written (a folder, a read-only or missing place, a file
    that is also an input, an unsupported suffix); raised before any computing starts."""


class ResourceError(RobosurveyError):
    """Work too big for this machine, refused before it starts; the message gives the estimate
    and what is available ("needs about 40 GiB, 22 GiB available")."""


class WrongTypeError(InputError, TypeError):
    """An argument of the wrong type (``None`` for a grid, a string for a target): a
    :class:`TypeError`, as Python's convention has it, and an :class:`InputError` (so a
    :class:`ValueError`), as every bad input from the API is; raised by :func:`expect`."""


def expect(value: object, kind: type[T], name: str) -> T:
    """``value`` if it is a ``kind``, else :class:`WrongTypeError` naming the argument, the
    type expected and the type given (one check at each public entry point, not scattered).

    >>> expect("0.5", float, "sensor_range")
    Traceback (most recent call last):
    ...
    robosurvey.errors.WrongTypeError: sensor_range must be a float, got str '0.5'
    """
    if not isinstance(value, kind):
        shown = repr(value)
        shown = shown if len(shown) <= 40 else shown[:37] + "..."
        given = shown if value is None else f"{type(value).__name__} {shown}"
        raise WrongTypeError(f"{name} must be a {kind.__name__}, got {given}")
    return value
