"""The report's sweeps as campaigns: shipped campaign files, run on a local process pool.

The planner sweeps and the simulated UMBmark table of the report are campaigns
(:mod:`robosurvey.campaign`); their files are in ``report/campaigns/`` beside this module,
so ``robosurvey campaign run`` runs the same studies (with a results folder to resume and
summarise). The report runs them into a temporary folder on one pool of worker processes
(``ReportOptions.workers``, default one per core), started at the first campaign and
stopped when the report is done, and reads the rows back.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Final

from robosurvey.campaign import Campaign, load_campaign, read_results, run_campaign
from robosurvey.errors import RobosurveyError

if TYPE_CHECKING:
    import pandas as pd

    from robosurvey.report.build import Report

__all__ = ["CAMPAIGNS", "campaign_rows", "report_campaign"]

CAMPAIGNS: Final = Path(__file__).resolve().parent / "campaigns"
"""The report's campaign files."""


def report_campaign(name: str) -> Campaign:
    """The shipped campaign ``name`` (``planner-sweep``, ``planner-sweep-full``,
    ``umbmark-simulated``)."""
    return load_campaign(CAMPAIGNS / f"{name}.toml")


def campaign_rows(report: Report, campaign: Campaign) -> pd.DataFrame:
    """Run ``campaign`` on the report's pool and return its rows (sorted by key).

    Raises
    ------
    RobosurveyError
        A case failed: the report states no figure computed from part of a sweep.
    """
    campaign.check_size(yes=True)
    with tempfile.TemporaryDirectory(prefix="robosurvey-report-") as folder:
        run_campaign(campaign, Path(folder) / campaign.name, report.pool())
        frame = read_results(Path(folder) / campaign.name)
    failed = frame[frame["status"] != "ok"]
    if len(failed):
        raise RobosurveyError(
            f"report campaign {campaign.name}: {len(failed)} of {len(frame)} cases failed, "
            f"the first with {failed['error'].iloc[0]}"
        )
    return frame
