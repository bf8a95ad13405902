"""The surveyed area as a grid of square cells, the hidden object, and cell paths.

Conventions (see ``docs/conventions.md``): cell ``(row, col)`` is the square
``[col S, (col + 1) S] x [row S, (row + 1) S]`` in the area's metric frame (x along columns,
y along rows, metres); the robot starts at the centre of its start cell (by default
``(0, 0)``). A path is an ``(K, 2)`` integer array of ``(row, col)`` cells, one per step: step
0 is the start cell and step k the cell entered by the k-th move.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError, PathError
from robosurvey.units import parse_length, parse_number

__all__ = [
    "CELL_SIZE_RANGE",
    "Grid",
    "Target",
    "check_cells",
    "sensor_range_of",
    "world_from_cells",
]


CELL_SIZE_RANGE: Final = (1e-5, 1e4)
"""Allowed cell side [m]: 0.01 mm to 10 km (smaller or larger cells are typing or unit errors,
and their areas under- or overflow)."""


def _check_count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < 1:
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _check_length(name: str, value: object, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a number of metres, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = "non-negative" if allow_zero else "positive"
        raise InputError(f"{name} must be {bound} and finite, got {value!r}")
    return value


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Grid:
    """A ``rows x cols`` grid of square cells of side ``cell_size`` metres.

    Parameters
    ----------
    rows, cols
        Number of cells along y and along x.
    cell_size
        Side S of a cell [m].
    free
        ``(rows, cols)`` boolean mask, True where a cell is free: the robot may enter it and
        the object may lie in it. ``None`` (the default) is an open rectangle. At least one
        cell must be free. Stored read-only.
    prior
        ``(rows, cols)`` relative density of the object's centre per cell (non-negative,
        finite, positive somewhere on a free cell; the object's centre is uniform inside a
        cell). ``None`` (the default) is uniform over the free cells. Values on blocked cells
        are ignored. Stored read-only, as given (``None`` when it is the same on every free
        cell, as a mask with every cell free is); :meth:`cell_weights` normalises it.

    Grids compare by identity (they hold arrays); use :meth:`same_as` to compare contents.

    Examples
    --------
    >>> grid = Grid(rows=5, cols=6, cell_size=0.3)
    >>> grid.n_free, round(grid.area, 2)
    (30, 2.7)
    >>> walls = Grid.with_blocked(rows=3, cols=3, cell_size=1.0, blocked=[(1, 1)])
    >>> walls.n_free, walls.is_open
    (8, False)
    """

    rows: int
    cols: int
    cell_size: float = 0.3
    free: NDArray[np.bool_] | None = None
    prior: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", _check_count("rows", self.rows))
        object.__setattr__(self, "cols", _check_count("cols", self.cols))
        object.__setattr__(self, "cell_size", _check_length("cell size", self.cell_size))
        low, high = CELL_SIZE_RANGE
        if not low <= self.cell_size <= high:
            raise InputError(
                f"cell size must be between {low:g} m and {high:g} m, got {self.cell_size!r}"
            )
        if self.free is not None:
            given = np.asarray(self.free)
            if given.dtype != bool and given.size and not np.isin(given, (0, 1)).all():
                wrong = given[~np.isin(given, (0, 1))].flat[0].item()  # NaN or 2 read as free
                raise InputError(
                    f"the free mask holds {wrong!r}; it must be True/False (or 1/0) per cell"
                )
            free = np.array(self.free, dtype=bool, copy=True)
            if free.shape != self.shape:
                raise InputError(
                    f"the free mask must have the grid's shape {self.shape}, got {free.shape}"
                )
            if not free.any():
                raise InputError("the free mask has no free cell")
            free.setflags(write=False)
            object.__setattr__(self, "free", None if free.all() else free)
        if self.prior is not None:
            prior = np.array(self.prior, dtype=np.float64, copy=True)
            if prior.shape != self.shape:
                raise InputError(
                    f"the prior must have the grid's shape {self.shape}, got {prior.shape}"
                )
            mask = self.free_mask()
            bad = ~np.isfinite(prior) | (prior < 0)
            if np.any(bad & mask):
                r, c = (int(v) for v in np.argwhere(bad & mask)[0])
                raise InputError(
                    f"the prior must be finite and non-negative on free cells, got "
                    f"{float(prior[r, c])!r} at cell ({r}, {c})"
                )
            prior[~mask] = 0.0
            if not prior.max() > 0:
                raise InputError("the prior sums to zero over the free cells")
            prior.setflags(write=False)
            flat = np.all(prior[mask] == prior[mask][0])  # the same everywhere: uniform
            object.__setattr__(self, "prior", None if flat else prior)

    @classmethod
    def with_blocked(
        cls,
        *,
        rows: int,
        cols: int,
        cell_size: float = 0.3,
        blocked: ArrayLike,
        prior: NDArray[np.float64] | None = None,
    ) -> Grid:
        """A grid with the ``(row, col)`` cells of ``blocked`` (``(M, 2)``) not free."""
        cells = np.asarray(blocked, dtype=np.int64).reshape(-1, 2)
        rows_, cols_ = _check_count("rows", rows), _check_count("cols", cols)
        outside = (cells[:, 0] < 0) | (cells[:, 0] >= rows_) | (cells[:, 1] < 0)
        outside |= cells[:, 1] >= cols_
        if outside.any():
            cell = tuple(int(v) for v in cells[np.flatnonzero(outside)[0]])
            raise InputError(f"blocked cell {cell} lies outside the {rows_}x{cols_} grid")
        free = np.ones((rows_, cols_), dtype=bool)
        free[cells[:, 0], cells[:, 1]] = False
        return cls(rows=rows_, cols=cols_, cell_size=cell_size, free=free, prior=prior)

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    @property
    def is_open(self) -> bool:
        """True when every cell is free."""
        return self.free is None

    @property
    def is_uniform(self) -> bool:
        """True when the object's centre is uniform over the free area (no prior or a flat one)."""
        return self.prior is None

    @property
    def n_free(self) -> int:
        """Number of free cells."""
        return self.rows * self.cols if self.free is None else int(self.free.sum())

    @property
    def area(self) -> float:
        """Area where the object may lie: the free cells [m^2]."""
        return self.n_free * self.cell_size**2

    @property
    def long_side(self) -> float:
        """Length of the longer side of the grid [m]."""
        return max(self.rows, self.cols) * self.cell_size

    def free_mask(self) -> NDArray[np.bool_]:
        """``(rows, cols)`` boolean array, True where a cell is free (read-only)."""
        if self.free is not None:
            return self.free
        mask = np.ones(self.shape, dtype=bool)
        mask.setflags(write=False)
        return mask

    def cell_weights(self) -> NDArray[np.float64]:
        """``(rows, cols)`` probability that the object's centre lies in each cell (sums to 1;
        0 on blocked cells): the normalised prior, or ``1 / n_free`` on every free cell."""
        if self.prior is None:
            return self.free_mask() / float(self.n_free)
        prior = self.prior
        with np.errstate(over="ignore"):
            total = prior.sum()
        if not np.isfinite(total):  # finite values whose sum overflows (1e308 twice): scale
            prior = prior / prior.max()
            total = prior.sum()
        weights: NDArray[np.float64] = prior / total
        return weights

    def is_free(self, cell: tuple[int, int]) -> bool:
        """True when ``(row, col)`` lies inside the grid and is free."""
        r, c = cell
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            return False
        return self.free is None or bool(self.free[r, c])

    def same_as(self, other: Grid) -> bool:
        """True when both grids have the same shape, cell size, free mask and prior."""
        if (self.rows, self.cols, self.cell_size) != (other.rows, other.cols, other.cell_size):
            return False
        if not np.array_equal(self.free_mask(), other.free_mask()):
            return False
        if self.prior is None or other.prior is None:
            return self.prior is None and other.prior is None
        return bool(np.array_equal(self.prior, other.prior))


@dataclass(frozen=True, slots=True, kw_only=True)
class Target:
    """The hidden object: a ``dx x dy`` rectangle [m] with uniformly random centre and
    orientation (docs/paper.md, section 1). ``Target(dx=0, dy=0)`` is a point object.

    Examples
    --------
    >>> Target.in_cells(0.5, 0.25, cell_size=0.3)
    Target(dx=0.15, dy=0.075)
    """

    dx: float
    dy: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "dx", _check_length("object length dx", self.dx, allow_zero=True))
        object.__setattr__(self, "dy", _check_length("object width dy", self.dy, allow_zero=True))

    @classmethod
    def in_cells(cls, dx: float, dy: float, *, cell_size: float) -> Target:
        """A target given in cell sides, the default unit of ``--object``."""
        return cls(dx=dx * cell_size, dy=dy * cell_size)

    @classmethod
    def from_text(cls, text: str, *, cell_size: float, name: str = "object") -> Target:
        """Read ``DXxDY``: in cell sides when unitless (``0.5x0.25``), else with units on both
        sides (``15cmx7.5cm``); the form of ``--object`` and of a campaign's ``object`` axis.
        ``name`` is what error messages call the text.

        A side with a unit and one without (``15cmx7.5``) is refused, not guessed: the
        unitless side would be read in cells (7.5 cells, 2.25 m on 30 cm cells) where the
        writer most likely meant the other side's unit.

        >>> Target.from_text("15cmx7.5cm", cell_size=0.3)
        Target(dx=0.15, dy=0.075)
        """
        forms = "0.5x0.25 (cells) or 15cmx7.5cm"
        parts = text.lower().replace("\N{MULTIPLICATION SIGN}", "x").split("x")
        if len(parts) != 2 or not all(p.strip() for p in parts):
            raise InputError(f"{name} must look like {forms}, got {text!r}")
        sides: list[tuple[float, bool]] = []  # (metres, with a unit)
        for part in parts:
            word = part.strip().lower().lstrip("+-")
            unit = word[-1:].isalpha() or word.endswith("/")
            unit = unit and word not in ("inf", "infinity", "nan")
            try:
                if unit:
                    sides.append((parse_length(part.strip(), default_unit=None), True))
                else:
                    sides.append((parse_number(part) * cell_size, False))
            except InputError as err:
                raise InputError(f"{name} {text!r}: {err}") from None
        if sides[0][1] != sides[1][1]:
            raise InputError(
                f"{name} {text!r} gives one side a unit and the other none; write both sides "
                f"in cells or both with units, like {forms}"
            )
        return cls(dx=sides[0][0], dy=sides[1][0])

    @property
    def mean_width(self) -> float:
        """Mean caliper width over uniform orientations, 2 (dx + dy) / pi [m] (Cauchy)."""
        return 2.0 * (self.dx + self.dy) / math.pi

    @property
    def circumradius(self) -> float:
        """Half the diagonal [m]: no point of the object is farther from its centre."""
        return 0.5 * math.hypot(self.dx, self.dy)

    @property
    def is_point(self) -> bool:
        """True for a point object (dx = dy = 0)."""
        return self.dx == 0 and self.dy == 0

    def check_fits(self, grid: Grid) -> None:
        """Raise :class:`InputError` unless the object fits in the area (sides against sides)."""
        width, height = grid.cols * grid.cell_size, grid.rows * grid.cell_size
        if max(self.dx, self.dy) > max(width, height) or min(self.dx, self.dy) > min(
            width, height
        ):
            raise InputError(
                f"object {self.dx:g} m x {self.dy:g} m is larger than the "
                f"{width:g} m x {height:g} m area"
            )


def check_cells(
    cells: ArrayLike,
    grid: Grid,
    *,
    start: tuple[int, int] | None = None,
    lines: NDArray[np.int64] | None = None,
) -> NDArray[np.int64]:
    """Validate a cell path and return it as an ``(K, 2)`` int64 array of ``(row, col)``.

    The path must stay inside the grid, avoid blocked cells and move between 4-neighbours; it
    may start at any free cell, or must start at ``start`` when given. ``lines`` (one per
    cell) are file line numbers for the messages.

    Raises
    ------
    PathError
        Naming the first offending step (and its line when ``lines`` is given).
    """
    array = np.asarray(cells)
    if array.ndim != 2 or array.shape[1] != 2 or len(array) == 0:
        raise PathError(
            f"a path must be a non-empty (K, 2) array of (row, col), got shape {array.shape}"
        )
    if not np.issubdtype(array.dtype, np.integer) and (
        not np.all(np.isfinite(array)) or np.any(array != np.round(array))
    ):
        raise PathError("path cells must be integers")
    path = array.astype(np.int64, copy=False)

    def where(i: int) -> str:
        if lines is not None:
            return f"line {int(lines[i])}"
        return f"step {i}"

    def fail(i: int, what: str) -> PathError:
        return PathError(
            f"{where(i)}: {what}", index=i, line=None if lines is None else int(lines[i])
        )

    if start is not None and tuple(int(v) for v in path[0]) != tuple(start):
        raise fail(
            0, f"the path must start at cell {tuple(start)}, got {tuple(int(v) for v in path[0])}"
        )
    i = _first_bad(
        path,
        lambda p: (p[:, 0] < 0) | (p[:, 0] >= grid.rows) | (p[:, 1] < 0) | (p[:, 1] >= grid.cols),
    )
    if i is not None:
        raise fail(
            i, f"cell {tuple(int(v) for v in path[i])} is outside the {grid.rows}x{grid.cols} grid"
        )
    if not grid.is_open:
        free = grid.free_mask()
        i = _first_bad(path, lambda p: ~free[p[:, 0], p[:, 1]])
        if i is not None:
            raise fail(i, f"cell {tuple(int(v) for v in path[i])} is blocked")
    i = _first_bad(path, lambda p: np.abs(np.diff(p, axis=0)).sum(axis=1) != 1, overlap=1)
    if i is not None:
        i += 1
        raise fail(
            i,
            f"cell {tuple(int(v) for v in path[i])} is not a 4-neighbour of the previous cell "
            f"{tuple(int(v) for v in path[i - 1])}",
        )
    return path


_CHECK_CHUNK = 1 << 16  # path cells checked at once: bounded temporaries for long paths


def _first_bad(
    path: NDArray[np.int64],
    bad: Callable[[NDArray[np.int64]], NDArray[np.bool_]],
    *,
    overlap: int = 0,
) -> int | None:
    """Index of the first row where ``bad`` (on chunks of rows, each ``overlap`` rows longer)
    holds, or ``None``."""
    for lo in range(0, max(len(path) - overlap, 0), _CHECK_CHUNK):
        hits = np.flatnonzero(bad(path[lo : lo + _CHECK_CHUNK + overlap]))
        if hits.size:
            return lo + int(hits[0])
    return None


def world_from_cells(cells: ArrayLike, grid: Grid) -> NDArray[np.float64]:
    """Centres of cells ``(K, 2)`` ``(row, col)`` as metric ``(K, 2)`` ``(x, y)`` [m]."""
    cells = np.asarray(cells)
    return (cells[:, ::-1].astype(np.float64) + 0.5) * grid.cell_size


def sensor_range_of(grid: Grid, sensor_range: float | None) -> float:
    """The sensor range R [m] to use: ``sensor_range``, or the paper's S / 2 when ``None``.

    Raises
    ------
    InputError
        ``sensor_range`` is not positive and finite.
    """
    if sensor_range is None:
        return grid.cell_size / 2
    return _check_length("sensor range", sensor_range)
