"""The options every planning command shares (``survey``, ``plan``, ``mission``): the start
cell, and the probabilistic planner's improvement step (``--budget``, ``--beam``).

One function adds them to a parser, one reads them back, so the commands cannot drift apart
(``mission`` lacked ``--budget`` and ``--beam`` while ``plan`` had them).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from robosurvey.cli.common import non_negative_int, start_cell, time_budget
from robosurvey.coverage.planners.improve import DEFAULT_BEAM, DEFAULT_BEAM_CELLS, THOROUGH_BEAM
from robosurvey.errors import InputError

__all__ = ["add_planning_arguments", "improvement_options"]

IMPROVED = "probabilistic"
"""The planner whose improvement step ``--budget`` and ``--beam`` steer."""


def add_planning_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--start``, ``--budget`` and ``--beam`` to ``parser``."""
    parser.add_argument(
        "--start",
        type=start_cell,
        default=None,
        metavar="ROW,COL|auto",
        help="start cell (a free one), or auto to let the planner choose (default: 0,0, or "
        "the first free cell row by row)",
    )
    parser.add_argument(
        "--budget",
        type=time_budget,
        default=None,
        metavar="TIME",
        help="time the probabilistic planner may spend improving its walk once built, e.g. "
        "2s or 500ms: its tries stop when it is up, more time tries more (0: none; "
        "default: a fixed number of tries, by the size of the area, the same on any machine)",
    )
    parser.add_argument(
        "--beam",
        type=non_negative_int,
        default=None,
        metavar="STATES",
        help="widest beam of the probabilistic planner's search on areas of at most 64 free "
        f"cells: reproducible, unlike --budget (default: {DEFAULT_BEAM} up to "
        f"{DEFAULT_BEAM_CELLS} free cells, within 1 %% of the optimum on 4x4..5x6, none "
        f"beyond; {THOROUGH_BEAM} is within 0.2 %%; 0: no search)",
    )


def improvement_options(args: argparse.Namespace, planners: Sequence[str]) -> dict[str, Any]:
    """``budget`` and ``beam`` as given, for :func:`~robosurvey.coverage.planners.plan`.

    Raises
    ------
    InputError
        ``--budget`` or ``--beam`` is given but none of ``planners`` is the probabilistic
        planner, which alone has an improvement step (they were ignored without a word).
    """
    given = [o for o, v in (("--budget", args.budget), ("--beam", args.beam)) if v is not None]
    if given and IMPROVED not in planners:
        if not planners:
            which = "no planner runs (only --path is evaluated)"
        elif len(planners) == 1:
            which = f"the {planners[0]} planner has none"
        else:
            which = f"the {', '.join(planners)} planners have none"
        raise InputError(
            f"{' and '.join(given)} steer{'' if len(given) > 1 else 's'} the probabilistic "
            f"planner's improvement step; {which}"
        )
    return {"budget": args.budget, "beam": args.beam}
