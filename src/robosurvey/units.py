"""Quantities with units, read at the edges of the library and converted to SI once.

Inside robosurvey every length is in metres, every time in seconds, every angle in radians and
every angular speed in radians per second. The paper states its robot in centimetres and rpm;
those units appear only here, in the presets, on the command line (``--cell 30cm``) and in
report tables.

Examples
--------
>>> parse_length("15cm")
0.15
>>> round(parse_angular_speed("60rpm"), 6)
6.283185
>>> parse_length("0.3")
0.3
>>> parse_length("0.3", default_unit=None)
Traceback (most recent call last):
...
robosurvey.errors.UnitError: length '0.3' needs a unit (one of m, cm, mm, um, km)
"""

from __future__ import annotations

import math
import re
from typing import Final, Literal

from robosurvey.errors import UnitError

__all__ = [
    "CM",
    "DEG",
    "MM",
    "RPM",
    "format_length",
    "parse_angle",
    "parse_angular_speed",
    "parse_integer",
    "parse_length",
    "parse_number",
    "parse_quantity",
    "parse_time",
]

CM: Final = 0.01
"""One centimetre in metres."""
MM: Final = 0.001
"""One millimetre in metres."""
RPM: Final = 2.0 * math.pi / 60.0
"""One revolution per minute in radians per second."""
DEG: Final = math.pi / 180.0
"""One degree in radians."""

Kind = Literal["length", "time", "angle", "angular speed"]

_UNITS: Final[dict[str, dict[str, float]]] = {
    "length": {"m": 1.0, "cm": CM, "mm": MM, "um": 1e-6, "km": 1000.0},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0, "h": 3600.0},
    "angle": {"rad": 1.0, "deg": DEG},
    "angular speed": {"rad/s": 1.0, "rpm": RPM, "deg/s": DEG},
}
_DEFAULT_UNIT: Final[dict[str, str]] = {
    "length": "m",
    "time": "s",
    "angle": "rad",
    "angular speed": "rad/s",
}
_NUMBER: Final = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
"""A plain decimal number: ASCII digits, an optional sign, point and exponent. Python's
float() and int() take more that nobody types meaning a number here: digits grouped by
underscores (``1_0`` is 10), ``inf``, ``nan``, ``infinity`` and other scripts' digits."""
_QUANTITY = re.compile(rf"^\s*({_NUMBER})\s*([a-zA-Z/]*)\s*$", re.ASCII)
_PLAIN_NUMBER = re.compile(rf"^\s*{_NUMBER}\s*$", re.ASCII)
_WHOLE = re.compile(r"^\s*[-+]?\d+\s*$", re.ASCII)
_NOT_FINITE = re.compile(r"^\s*[-+]?(?:infinity|inf|nan)\s*([a-zA-Z/]*?)\s*$", re.IGNORECASE)
"""What float() reads as infinite or not a number, with an optional unit after it."""
_PLAIN: Final = str.maketrans({"\u2212": "-", "\u00b5": "u", "\u03bc": "u"})
"""The typographic minus sign (U+2212, as documents and PDFs print it) read as '-'; the micro
sign and the Greek mu as u, as the unit tables write it (um, us)."""


def parse_quantity(text: str | float, kind: Kind, *, default_unit: str | None = "") -> float:
    """Read a number with an optional unit and return it in SI units.

    Parameters
    ----------
    text
        ``"15cm"``, ``"0.25 s"``, ``"60rpm"``; a bare number (or a float) is taken in
        ``default_unit``.
    kind
        The physical quantity expected: ``"length"`` (to m), ``"time"`` (to s), ``"angle"``
        (to rad) or ``"angular speed"`` (to rad/s).
    default_unit
        Unit of a bare number. The empty string (the default) means the SI unit of ``kind``;
        ``None`` means a unit is required, as in TOML robot files.

    Raises
    ------
    UnitError
        The text is not a number with a unit of that kind, or a unit is missing where one is
        required.
    """
    units = _UNITS[kind]
    allowed = ", ".join(units)
    if isinstance(text, bool):
        raise UnitError(f"{kind} must be a number with a unit ({allowed}), got {text!r}")
    if isinstance(text, int | float):
        number, unit = float(text), ""
    else:
        match = _QUANTITY.match(str(text).translate(_PLAIN))
        word = _NOT_FINITE.match(str(text))
        if match is None and word is not None and word.group(1) in ("", *units):
            raise UnitError(f"{kind} must be finite, got {text!r}")
        if match is None:
            raise UnitError(
                f"cannot read {kind} {text!r}: expected a number and a unit ({allowed})"
            )
        number, unit = float(match.group(1)), match.group(2)
    if not unit:
        if default_unit is None:
            raise UnitError(f"{kind} {text!r} needs a unit (one of {allowed})")
        unit = default_unit or _DEFAULT_UNIT[kind]
    if unit not in units:
        raise UnitError(f"unknown unit {unit!r} for {kind} {text!r}: use one of {allowed}")
    value = number * units[unit]
    if not math.isfinite(value):
        raise UnitError(f"{kind} must be finite, got {text!r}")
    return value


def parse_number(text: str) -> float:
    """Read a plain, finite decimal number (``"0.5"``, ``"-2e-3"``, ``".5"``).

    Unlike :class:`float`, refuses underscores (``"1_0"``), ``"inf"``, ``"nan"``, digits of
    other scripts and a number too large for a float (``"1e400"``).

    >>> parse_number("2.5e-1")
    0.25
    >>> parse_number("1_0")
    Traceback (most recent call last):
    ...
    robosurvey.errors.UnitError: expected a number written plainly, such as 0.5 or 2e-3, got '1_0'
    """
    plain = str(text).translate(_PLAIN)
    if _PLAIN_NUMBER.match(plain) is None:
        word = _NOT_FINITE.match(plain)
        if word is not None and not word.group(1):
            raise UnitError(f"must be finite, got {text!r}")
        raise UnitError(f"expected a number written plainly, such as 0.5 or 2e-3, got {text!r}")
    value = float(plain)
    if not math.isfinite(value):
        raise UnitError(f"must be finite, got {text!r}")
    return value


def parse_integer(text: str) -> int:
    """Read a whole number written in ASCII digits with an optional sign (``"12"``, ``"-3"``).

    Unlike :class:`int`, refuses underscores (``"1_0"``) and digits of other scripts.

    >>> parse_integer(" 12 ")
    12
    """
    plain = str(text).translate(_PLAIN)
    if _WHOLE.match(plain) is None:
        raise UnitError(f"expected a whole number such as 12, got {text!r}")
    return int(plain)


def parse_length(text: str | float, *, default_unit: str | None = "m") -> float:
    """Read a length (``"30cm"``, ``"0.3m"``, ``0.3``) and return metres."""
    return parse_quantity(text, "length", default_unit=default_unit)


def parse_time(text: str | float, *, default_unit: str | None = "s") -> float:
    """Read a duration (``"0.25s"``, ``"250ms"``) and return seconds."""
    return parse_quantity(text, "time", default_unit=default_unit)


def parse_angle(text: str | float, *, default_unit: str | None = "rad") -> float:
    """Read an angle (``"90deg"``, ``"1.57rad"``) and return radians."""
    return parse_quantity(text, "angle", default_unit=default_unit)


def parse_angular_speed(text: str | float, *, default_unit: str | None = "rad/s") -> float:
    """Read a wheel speed (``"60rpm"``, ``"6.28rad/s"``) and return radians per second."""
    return parse_quantity(text, "angular speed", default_unit=default_unit)


def format_length(metres: float) -> str:
    """Write a length with the unit a person would choose: ``0.3 -> "30cm"``.

    >>> format_length(0.3), format_length(4.0), format_length(0.00544)
    ('30cm', '4m', '0.544cm')
    """
    if metres != 0 and abs(metres) < 1.0:
        return f"{metres / CM:.6g}cm"
    return f"{metres:.6g}m"
