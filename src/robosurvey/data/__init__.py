"""Data shipped with robosurvey: the OptiOdom runs (Sousa et al. 2022, MIT License) and example
survey fields.

Eight data sets of one differential-drive robot with motion-capture ground truth: UMBmark
squares, circles, a free path and Ivanjko's calibration paths. ``optiodom/README.md`` says
what each holds; ``optiodom/LICENSE`` is the data's licence and travels with it.

Examples
--------
>>> "square-230620202317" in OPTIODOM_SETS
True
>>> len(optiodom_runs("square-230620202317"))
10
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

from robosurvey.errors import UnknownNameError

__all__ = [
    "DATA_DIR",
    "FIELDS_DIR",
    "OPTIODOM_DIR",
    "OPTIODOM_SETS",
    "optiodom_runs",
    "optiodom_set",
]

DATA_DIR: Final = Path(__file__).resolve().parent
"""The folder of the shipped data, inside the installed package."""

FIELDS_DIR: Final = DATA_DIR / "fields"
"""Example survey fields (``fields/README.md``): an L-shaped field in lon/lat
(``l-field.geojson``), its pond (``l-field-pond.geojson``) and a prior that is higher near its
south edge (``l-field-prior.geojson``)."""

OPTIODOM_DIR: Final = DATA_DIR / "optiodom"
"""The OptiOdom data sets, one folder ``<path type>-<id>`` each."""

OPTIODOM_SETS: Final[tuple[str, ...]] = tuple(
    sorted(p.name for p in OPTIODOM_DIR.iterdir() if p.is_dir() and not p.name.startswith("_"))
)
"""Names of the shipped OptiOdom sets, e.g. ``square-230620202317``, ``circular-231220200121``."""


def optiodom_set(name: str) -> Path:
    """The folder of the shipped OptiOdom set ``name`` (one of :data:`OPTIODOM_SETS`).

    Raises
    ------
    UnknownNameError
        ``name`` is not a shipped set.
    """
    if name not in OPTIODOM_SETS:
        raise UnknownNameError(
            f"unknown OptiOdom data set {name!r}; shipped sets are {', '.join(OPTIODOM_SETS)}"
        )
    return OPTIODOM_DIR / name


def optiodom_runs(name: str) -> list[Path]:
    """The run files ``<id>_run-NN.csv`` of the shipped set ``name``, in run order."""
    return sorted(optiodom_set(name).glob("*_run-*.csv"))
