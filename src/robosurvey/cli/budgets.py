"""The commands' resource checks: the library's own (:mod:`robosurvey.budgets`), which the
API's functions call too, so the command line and the API refuse the same work with the same
estimate. Handlers call them first, before reading or computing anything."""

from __future__ import annotations

from robosurvey.budgets import (
    MISSION_SECONDS_PER_OBJECT,
    check_field,
    check_mission,
    check_plan,
    check_square,
    check_survey,
    check_umbmark,
)

__all__ = [
    "MISSION_SECONDS_PER_OBJECT",
    "check_field",
    "check_mission",
    "check_plan",
    "check_square",
    "check_survey",
    "check_umbmark",
]
