"""A campaign's cases held to the resource guard before any runs.

Each study stands for a command (``survey``, ``mission``, ``umbmark simulate``); a case is
refused, before the campaign starts, when the command's estimate
(:mod:`robosurvey.budgets`) says that it cannot fit on a worker like this machine, with the
case's parameters in the message. :func:`~robosurvey.campaign.run_campaign` and
``robosurvey campaign run`` both call :func:`check_cases`.
"""

from __future__ import annotations

import json
from typing import Any, Final

from robosurvey.budgets import check_mission, check_survey, check_umbmark
from robosurvey.campaign.spec import Campaign
from robosurvey.errors import InputError, ResourceError

__all__ = ["check_cases"]

_BUDGETED: Final[dict[str, tuple[str, ...]]] = {
    "survey": ("rows", "cols", "cell", "object", "sensor_range", "trials", "area"),
    "mission": ("rows", "cols", "cell", "object", "objects"),
    "umbmark": ("robot", "side", "runs", "iterations"),
}
"""The parameters the resource guard of each study's command reads."""


def _check_case(study: str, p: dict[str, Any]) -> None:
    """The resource check of the command a case stands for (``survey``, ``mission``,
    ``umbmark simulate``); a case that cannot even be built is left to fail when it runs."""
    from robosurvey.campaign.studies import _grid_and_target  # the grid the case runs on
    from robosurvey.robot import robot_from_toml

    if study == "umbmark":
        spec = robot_from_toml(p["robot"]["spec"])
        check_umbmark(spec, side=p["side"], runs=p["runs"], iterations=p["iterations"])
        return
    if p.get("area") or p.get("obstacles") or p.get("prior"):
        return  # reading the field's files is guarded where they are read
    try:
        grid, target = _grid_and_target(p)
    except InputError:
        return
    if study == "survey":
        check_survey(grid, target, sensor_range=p["sensor_range"], trials=p["trials"], paths=1)
    else:
        check_mission(grid, objects=p["objects"])


def check_cases(campaign: Campaign) -> None:
    """Refuse a campaign before it starts if one of its cases is too big for a worker like
    this machine, with that case's parameters and the estimate.

    Raises
    ------
    ResourceError
        ``case rows=100000, cols=100000, ...: a survey of ... needs about 596 GiB, ...``.
    """
    names = _BUDGETED.get(campaign.study.name)
    if names is None:
        return
    seen: set[str] = set()
    for params in campaign.parameter_sets():
        sizes = {n: params[n] for n in names}
        text = json.dumps(sizes, sort_keys=True)
        if text in seen:
            continue
        seen.add(text)
        try:
            _check_case(campaign.study.name, params)
        except ResourceError as err:
            shown = ", ".join(
                f"{n}={campaign.study.parameter(n).column_value(v)}" for n, v in sizes.items()
            )
            raise ResourceError(f"campaign case {shown}: {err}") from err
