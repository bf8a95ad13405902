"""Shared pieces of the command line: a parser that errs on one line, argument types, output.

Outputs are declared with :func:`robosurvey.cli.outputs.add_output` and written through
``args.outputs``; :func:`emit` finishes the usual command (JSON, a figure, a summary).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn

from robosurvey.errors import InputError, RobosurveyError
from robosurvey.units import parse_integer, parse_length, parse_number, parse_time

if TYPE_CHECKING:
    from robosurvey.coverage.grid import Grid, Target
    from robosurvey.coverage.planners.registry import Start

__all__ = [
    "OneLineParser",
    "add_cell_arguments",
    "angle_std",
    "cell_size",
    "check_sensor_range",
    "checked",
    "duration",
    "emit",
    "error_ratio",
    "length",
    "non_negative",
    "non_negative_int",
    "positive_int",
    "probability",
    "progress_wanted",
    "ratio",
    "seed",
    "slip",
    "start_cell",
    "target_from_text",
    "time_budget",
]


class OneLineParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line: ``prog: error: ...``.

    A word that starts with a minus and a digit (``-1,0``, ``-2cm``, ``-1e-3``, ``-.5``) is a
    value, never an option, so ``--start -1,0`` reaches the option's own check and its
    message naming the value. Python 3.11's argparse takes only plain negative numbers
    (``-3``, ``-0.5``) as values and reads any other such word as an unknown option
    ("expected one argument"); later CPython versions use the rule here. No robosurvey option
    looks like a negative number (argparse would switch the rule off for a parser with one).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"-\.?\d")

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def checked(
    what: str, parse: Callable[[str], Any], allowed: Callable[[Any], bool], rule: str
) -> Callable[[str], Any]:
    """An argparse type: ``parse`` the text, then require ``allowed(value)`` (``rule`` says how).

    Errors read ``invalid <what> '<text>': <reason>``; argparse prints them on one line.
    """

    def convert(text: str) -> Any:
        try:
            value = parse(text)
            if not allowed(value):
                raise InputError(rule)
        except (RobosurveyError, ValueError, OverflowError) as err:
            shown = text if len(text) <= 40 else text[:20] + "..." + text[-8:]
            raise argparse.ArgumentTypeError(f"invalid {what} {shown!r}: {err}") from None
        return value

    convert.__name__ = what
    return convert


_LARGEST_WHOLE = 10**15


def _integer(text: str) -> int:
    if len(text.strip()) > 24:
        raise InputError("too many digits")
    return parse_integer(text)


def _whole(text: str) -> int:
    value = _integer(text)
    if abs(value) > _LARGEST_WHOLE:
        raise InputError(f"too large; at most {_LARGEST_WHOLE:.0e}")
    return value


positive_int = checked("positive integer", _whole, lambda v: v >= 1, "must be at least 1")
non_negative_int = checked("count", _whole, lambda v: v >= 0, "must be at least 0")
length = checked(
    "length", parse_length, lambda v: 0 < v <= 1e6, "must be positive and at most 1000km"
)


def _cell_size_allowed(value: float) -> bool:
    from robosurvey.coverage.grid import CELL_SIZE_RANGE  # numpy: only once a cell is given

    return CELL_SIZE_RANGE[0] <= value <= CELL_SIZE_RANGE[1]


def _error_ratio_allowed(value: float) -> bool:
    from robosurvey.odometry.simulator import ERROR_RATIO_RANGE  # numpy: only once one is given

    return ERROR_RATIO_RANGE[0] <= value <= ERROR_RATIO_RANGE[1]


cell_size = checked(
    "cell size", parse_length, _cell_size_allowed, "must be between 0.01mm and 10km"
)
duration = checked("duration", parse_time, lambda v: v > 0, "must be positive")
time_budget = checked("time budget", parse_time, lambda v: v >= 0, "must be at least 0")
ratio = checked("ratio", parse_number, lambda v: v > 0, "must be positive")
non_negative = checked("number", parse_number, lambda v: v >= 0, "must be at least 0")
slip = checked("slip", parse_number, lambda v: 0 <= v < 0.5, "must be in [0, 0.5)")
error_ratio = checked(
    "ratio",
    parse_number,
    _error_ratio_allowed,
    "must be between 0.5 and 2 (a true wheel or wheelbase within a factor 2 of nominal)",
)
probability = checked("probability", parse_number, lambda v: 0 <= v <= 1, "must be in [0, 1]")
angle_std = checked("angle", parse_number, lambda v: 0 <= v <= math.pi, "must be in [0, pi] rad")
seed = checked(
    "seed", _integer, lambda v: 0 <= v < 2**64, "must be a whole number from 0 to 2**64 - 1"
)


def add_cell_arguments(parser: argparse.ArgumentParser) -> None:
    """``--cell``, ``--object`` and ``--range``: the grid's cell, the object and the sensor
    range, as every command that plans or surveys a grid takes them."""
    parser.add_argument(
        "--cell",
        type=cell_size,
        default=0.3,
        metavar="SIZE",
        help="cell side, e.g. 30cm or 0.3 (metres; default 0.3)",
    )
    parser.add_argument(
        "--object",
        default="0.5x0.25",
        metavar="DXxDY",
        help="object sides, in cells when unitless (default 0.5x0.25)",
    )
    parser.add_argument(
        "--range",
        type=length,
        default=None,
        dest="sensor_range",
        metavar="R",
        help="sensor range, e.g. 15cm (metres, not cells; default: half a cell)",
    )


def start_cell(text: str) -> Start:
    """``--start``: ``ROW,COL`` or ``auto``."""
    if text.strip().lower() == "auto":
        return "auto"
    parts = text.split(",")
    try:
        row, col = (parse_integer(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid start {text!r}: expected ROW,COL (e.g. 0,0) or auto"
        ) from None
    return (row, col)


def target_from_text(text: str, grid: Grid) -> Target:
    """Read ``--object``: ``DXxDY`` in cells when unitless (``0.5x0.25``) or with units
    (``15cmx7.5cm``), and check that it fits in ``grid``."""
    from robosurvey.coverage.grid import Target

    target = Target.from_text(text, cell_size=grid.cell_size, name="--object")
    target.check_fits(grid)
    return target


def check_sensor_range(grid: Grid, sensor_range: float | None) -> float:
    """``--range`` as metres (default half a cell), refused when it exceeds the area's
    diagonal: the sensor would see every object from the start cell, so there is nothing to
    plan and no metric means anything."""
    from robosurvey.coverage.grid import sensor_range_of

    r = sensor_range_of(grid, sensor_range)
    diagonal = math.hypot(grid.rows, grid.cols) * grid.cell_size
    if r > diagonal:
        raise InputError(
            f"--range {r:g} m is larger than the area ({grid.rows} x {grid.cols} cells of "
            f"{grid.cell_size:g} m, diagonal {diagonal:.3g} m): every object would be seen "
            "from the start cell"
        )
    return r


def progress_wanted(quiet: bool) -> bool:
    """Progress bars go to stderr, only when it is a terminal and ``--quiet`` is not given."""
    return not quiet and sys.stderr.isatty()


def emit(
    args: argparse.Namespace, doc: Any, summary: str, figure: Callable[[], Any] | None = None
) -> int:
    """Finish a command: JSON to ``--json`` (file or ``-``), the figure to ``--plot`` (built
    only when asked for), and the text summary; all written by the output writer after the
    handler returns (see :mod:`robosurvey.cli.outputs`)."""
    from robosurvey.io.results import dumps  # numpy: results hold arrays

    outputs = args.outputs
    if outputs.wanted("json"):
        outputs.put("json", dumps(doc))
    if figure is not None:
        outputs.put_figure("plot", figure)
    outputs.say(summary)
    return 0
