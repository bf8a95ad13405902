"""The project's exceptions.

Every error robosurvey raises on purpose derives from :class:`RobosurveyError`; errors caused
by bad input also derive from :class:`ValueError`, so ``except ValueError`` keeps working for
callers who do not know this module. The command line catches :class:`RobosurveyError`, prints
its message on one line and exits with status 2.
"""

from __future__ import annotations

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
]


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
