"""A study's parameters: name, column type, default, and how a campaign file's value is read.

A campaign file gives each parameter as TOML (``8``, ``"30cm"``, ``"paper"``). Its reader
checks the value once, before anything runs, and turns it into a *canonical* value: plain
JSON (a number, a string, ``None`` or a small mapping), the same for every spelling of the
same quantity (``"30cm"`` and ``0.3`` are both ``0.3``). Canonical values are what a case's
key hashes and what is sent to the workers, so they must hold everything a case needs: a
robot file is read on the machine that starts the campaign and travels as its TOML text.
"""

from __future__ import annotations

import hashlib
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from robosurvey.coverage.grid import Target
from robosurvey.data import OPTIODOM_SETS
from robosurvey.errors import InputError, RobosurveyError
from robosurvey.robot import resolve_robot, robot_to_toml
from robosurvey.units import parse_integer, parse_length

__all__ = [
    "ColumnType",
    "Parameter",
    "choice",
    "data_set",
    "field_file",
    "length",
    "object_sides",
    "real",
    "robot",
    "start_cell",
    "whole",
]

ColumnType = Literal["int", "float", "str"]
"""How a parameter or a measured figure is stored in the results (int64, float64, string)."""

Reader = Callable[[Any, Path], Any]
"""``(TOML value, folder of the campaign file) -> canonical value``; raises InputError."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Parameter:
    """One parameter of a study.

    Attributes
    ----------
    name
        As written in a campaign file's ``[axes]`` or ``[fixed]`` table.
    column
        Type of its results column.
    default
        The value when the campaign gives none (as TOML would give it; ``None``: the
        library's own default, e.g. a sensor range of half a cell).
    read
        Checks a TOML value and returns its canonical value.
    help
        What the parameter is, with its unit.
    label
        Canonical value to the value stored in its results column (default: itself).
    """

    name: str
    column: ColumnType
    default: Any
    read: Reader
    help: str
    label: Callable[[Any], Any] | None = None

    def canonical(self, value: Any, folder: Path) -> Any:
        """The canonical value of ``value`` (``None`` stays ``None``)."""
        if value is None:
            return None
        try:
            return self.read(value, folder)
        except RobosurveyError as err:
            raise InputError(f"{self.name} = {value!r}: {err}") from err

    def column_value(self, canonical: Any) -> Any:
        """What the results column holds for ``canonical``."""
        if canonical is None or self.label is None:
            return canonical
        return self.label(canonical)


def whole(minimum: int) -> Reader:
    """A whole number at least ``minimum``."""

    def read(value: Any, folder: Path) -> int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise InputError(f"must be a whole number, got {value!r}")
        if value < minimum:
            raise InputError(f"must be at least {minimum}, got {value}")
        return int(value)

    return read


def real(
    low: float, high: float = math.inf, *, low_open: bool = False, high_open: bool = True
) -> Reader:
    """A finite number between ``low`` and ``high``, each end included unless open."""

    def read(value: Any, folder: Path) -> float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise InputError(f"must be a number, got {value!r}")
        number = float(value)
        above = number > low if low_open else number >= low
        below = number < high if high_open else number <= high
        if not (math.isfinite(number) and above and below):
            left, right = "(" if low_open else "[", ")" if high_open else "]"
            raise InputError(f"must be in {left}{low:g}, {high:g}{right}, got {value!r}")
        return number

    return read


def length(value: Any, folder: Path) -> float:
    """A positive length: a number in metres or a string with its unit (``"30cm"``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real | str):
        raise InputError(f"must be a length such as 0.3 or '30cm', got {value!r}")
    metres = parse_length(value) if isinstance(value, str) else float(value)
    if not (math.isfinite(metres) and metres > 0):
        raise InputError(f"must be a positive length, got {value!r}")
    return metres


def choice(names: Sequence[str]) -> Reader:
    """One of ``names``."""

    def read(value: Any, folder: Path) -> str:
        if value not in names:
            raise InputError(f"must be one of {', '.join(names)}")
        return str(value)

    return read


def object_sides(value: Any, folder: Path) -> str:
    """An object ``DXxDY``, in cells when unitless (``"0.5x0.25"``) or with units."""
    if not isinstance(value, str):
        raise InputError(f"must be a string such as '0.5x0.25', got {value!r}")
    Target.from_text(value, cell_size=1.0)
    return value.strip()


def start_cell(value: Any, folder: Path) -> str:
    """A start cell ``"ROW,COL"`` (or the TOML array ``[ROW, COL]``), or ``"auto"``: the
    planner picks it. Whether the cell is free is checked when the case runs."""
    if value == "auto":
        return "auto"
    if isinstance(value, str):
        parts = value.split(",")
    elif isinstance(value, list):
        parts = value
    else:
        parts = []
    try:
        row, col = (whole(0)(parse_integer(p) if isinstance(p, str) else p, folder) for p in parts)
    except (ValueError, TypeError):
        raise InputError(
            f'must be ROW,COL (e.g. "0,0" or [0, 0]) or "auto", got {value!r}'
        ) from None
    return f"{row},{col}"


def robot(value: Any, folder: Path) -> dict[str, str]:
    """A robot preset (``"paper"``) or a robot TOML file (relative to the campaign file).

    The canonical value carries the spec's TOML text, so the workers need no file and a
    changed file makes new cases. The studies simulate and plan, so the robot must state its
    speed and interval (a robot file may leave them out for integrating timed logs): refused
    here, before any case runs.
    """
    if not isinstance(value, str):
        raise InputError(f"must be a preset name or a .toml file, got {value!r}")
    path = folder / value
    spec = resolve_robot(str(path) if value.endswith(".toml") or path.exists() else value)
    for key in ("speed", "interval"):
        spec.needed(key, "a campaign's robot")
    return {"robot": value, "spec": robot_to_toml(spec)}


def data_set(value: Any, folder: Path) -> dict[str, str]:
    """Recorded runs: a shipped OptiOdom set by name, or a folder of OptiOdom files.

    A folder is named by its absolute path (the workers of a cluster must see the same file
    system) and by a hash of its files, so changed data makes new cases.
    """
    if not isinstance(value, str):
        raise InputError(f"must be a shipped set name or a folder, got {value!r}")
    if value in OPTIODOM_SETS:
        return {"data": value, "set": value}
    path = (folder / value).resolve()
    files = sorted(path.glob("*.csv")) if path.is_dir() else []
    if not files:
        raise InputError(
            f"is neither a shipped set ({', '.join(OPTIODOM_SETS)}) nor a folder of CSV files"
        )
    return {"data": value, "folder": str(path), "sha256": _sha256(files)}


def _sha256(files: list[Path]) -> str:
    digest = hashlib.sha256()
    for file in files:
        digest.update(file.name.encode())
        try:
            digest.update(file.read_bytes())
        except OSError as err:
            raise InputError(f"cannot read {str(file)!r}: {err.strerror}") from err
    return digest.hexdigest()


def field_file(value: Any, folder: Path) -> dict[str, str]:
    """A file of the surveyed field (area, obstacles or prior, as ``--area``, ``--obstacles``
    and ``--prior`` read them), relative to the campaign file. Named by its absolute path (a
    cluster's workers must see the same file system) and by a hash of its content, so a
    changed file makes new cases; its content is read when a case runs."""
    if not isinstance(value, str) or not value:
        raise InputError(f"must be a file name, got {value!r}")
    path = (folder / value).resolve()
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a folder, not a file")
    if not path.is_file():
        raise InputError(f"no such file {str(path)!r}")
    return {"file": value, "path": str(path), "sha256": _sha256([path])}


def _label(key: str) -> Callable[[Any], Any]:
    def label(canonical: Any) -> Any:
        return canonical[key]

    return label


robot_label = _label("robot")
data_label = _label("data")
file_label = _label("file")
