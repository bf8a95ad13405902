"""The options every planning command shares (``survey``, ``plan``, ``mission``): the start
cell, and the probabilistic planner's improvement step (``--budget``, ``--beam``).

One function adds them to a parser, one reads them back, so the commands cannot drift apart
(``mission`` lacked ``--budget`` and ``--beam`` while ``plan`` had them).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from robosurvey.choices import DEFAULT_BEAM, DEFAULT_BEAM_CELLS, THOROUGH_BEAM
from robosurvey.cli.common import non_negative_int, start_cell, time_budget

__all__ = ["add_planning_arguments", "improvement_options"]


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
    """``budget`` and ``beam`` as given, for :func:`~robosurvey.coverage.planners.plan`,
    checked before any work by the planners' own rule
    (:func:`~robosurvey.coverage.planners.check_improvement`, which ``plan`` applies too).

    Raises
    ------
    InputError
        ``--budget`` or ``--beam`` (other than 0) is given but none of ``planners`` has an
        improvement step.
    """
    from robosurvey.coverage.planners import check_improvement

    check_improvement(planners, budget=args.budget, beam=args.beam)
    return {"budget": args.budget, "beam": args.beam}
