"""Campaigns: experiment sweeps over named parameter axes, on local processes or a Dask cluster.

A campaign file names a study (:data:`~robosurvey.campaign.studies.STUDIES`) and the axes to
sweep; every combination is a case, keyed by a hash of its parameters and the project version
and seeded from that key. :func:`run_campaign` runs the cases not yet stored and appends their
rows to a Parquet dataset as they finish; :func:`summarize` reads it back into per-axis
tables. ``docs/campaigns.md`` explains the file and how to point a campaign at a cluster.
"""

from __future__ import annotations

from robosurvey.campaign.engine import CampaignRun, Progress, run_campaign
from robosurvey.campaign.runners import DaskRunner, LocalPool, make_runner
from robosurvey.campaign.spec import Campaign, Case, load_campaign, parse_campaign
from robosurvey.campaign.store import read_results
from robosurvey.campaign.studies import STUDIES, Study, get_study
from robosurvey.campaign.summary import CampaignSummary, summarize

__all__ = [
    "STUDIES",
    "Campaign",
    "CampaignRun",
    "CampaignSummary",
    "Case",
    "DaskRunner",
    "LocalPool",
    "Progress",
    "Study",
    "get_study",
    "load_campaign",
    "make_runner",
    "parse_campaign",
    "read_results",
    "run_campaign",
    "summarize",
]
