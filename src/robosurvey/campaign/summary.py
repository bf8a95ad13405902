"""Summaries of stored campaign results: per-axis tables of means with confidence intervals.

For each axis of the campaign, the successful cases are grouped by the axis's value (and, with
``by``, by the value of a second axis too), and each headline figure of the study is given as
its mean over the group with a 95 % confidence interval of that mean,
``mean +- 1.96 s / sqrt(n)`` (normal approximation: with fewer than about 30 cases in a
group it is narrower than Student's t interval; with one case there is none). The mean runs
over every other axis's values, so it answers "how does this figure move with this axis, on
average over the rest of the campaign". The tables are computed by pandas on the Parquet
files; DuckDB or polars read the same files for anything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

from robosurvey import __version__
from robosurvey.campaign.store import StoreError, read_manifest, read_results
from robosurvey.campaign.studies import get_study
from robosurvey.errors import InputError

__all__ = ["Z95", "AxisRow", "AxisTable", "CampaignSummary", "Estimate", "summarize"]

Z95: Final = 1.959963984540054
"""The standard normal's 97.5 % quantile."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Estimate:
    """Mean of ``n`` values and its 95 % confidence interval (nan when ``n < 2``)."""

    mean: float
    low: float
    high: float
    n: int

    @classmethod
    def of(cls, mean: float, std: float, n: int) -> Estimate:
        """From a group's mean, sample standard deviation and count."""
        if n < 2 or not math.isfinite(std):
            return cls(mean=mean, low=math.nan, high=math.nan, n=n)
        half = Z95 * std / math.sqrt(n)
        return cls(mean=mean, low=mean - half, high=mean + half, n=n)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (nan as null)."""
        return {
            "mean": _finite(self.mean),
            "ci95": [_finite(self.low), _finite(self.high)],
            "n": self.n,
        }


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisRow:
    """One value of an axis (and of the ``by`` axis): case counts and the estimates."""

    value: Any
    by: Any
    cases: int
    failed: int
    estimates: dict[str, Estimate]


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisTable:
    """The headline figures against one axis, in the order of the axis's values."""

    axis: str
    by: str | None
    metrics: tuple[str, ...]
    numeric: bool
    rows: tuple[AxisRow, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {
            "axis": self.axis,
            "by": self.by,
            "rows": [
                {
                    "value": r.value,
                    **({"by": r.by} if self.by else {}),
                    "cases": r.cases,
                    "failed": r.failed,
                    **{m: e.to_dict() for m, e in r.estimates.items()},
                }
                for r in self.rows
            ],
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignSummary:
    """What ``robosurvey campaign summary`` prints and draws."""

    name: str
    study: str
    folder: Path
    cases: int
    failed: int
    versions: tuple[str, ...]
    tables: tuple[AxisTable, ...]
    failures: tuple[dict[str, Any], ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (``campaign summary --json``)."""
        return {
            "campaign": self.name,
            "study": self.study,
            "cases": self.cases,
            "ok": self.cases - self.failed,
            "failed": self.failed,
            "versions": list(self.versions),
            "confidence_interval": "95 %, mean +- 1.96 s / sqrt(n)",
            "tables": [t.to_dict() for t in self.tables],
            "failures": list(self.failures),
        }


def _python(value: Any) -> Any:
    """A pandas/numpy scalar as a plain Python value."""
    return value.item() if hasattr(value, "item") else value


def summarize(
    folder: str | Path, *, by: str | None = None, all_versions: bool = False
) -> CampaignSummary:
    """Per-axis tables of the campaign stored in ``folder``.

    Parameters
    ----------
    folder
        A campaign's results folder.
    by
        An axis to split every other axis's table by (for example ``planner``).
    all_versions
        Use rows of every robosurvey version (default: only this version's rows).

    Raises
    ------
    StoreError
        ``folder`` holds no campaign or no rows of this version.
    InputError
        ``by`` is not an axis of the campaign.
    """
    folder = Path(folder)
    frame = read_results(folder)
    manifest = read_manifest(folder)
    assert manifest is not None
    study = get_study(manifest["study"])
    axes: list[tuple[str, list[Any]]] = []
    for name, listed in manifest["axes"]:
        extra = sorted(set(frame[name].dropna()) - set(listed)) if len(frame) else []
        axes.append((name, [*listed, *(_python(v) for v in extra)]))
    names = [n for n, _ in axes]
    if by is not None and by not in names:
        raise InputError(
            f"--by {by!r} is not an axis of this campaign; its axes are {', '.join(names)}"
        )
    versions = tuple(sorted(frame["robosurvey_version"].dropna().unique())) if len(frame) else ()
    if not all_versions and len(frame):
        frame = frame[frame["robosurvey_version"] == __version__]
        if not len(frame):
            raise StoreError(
                f"{folder} holds results of robosurvey {', '.join(versions)} only, this is "
                f"{__version__}: run the campaign again, or pass --all-versions"
            )
    ok = frame[frame["status"] == "ok"]
    metrics = study.headline
    order = dict(axes)
    tables = []
    for axis, values in axes:
        if axis == by or len(values) < 2:
            continue
        keys = [axis] if by is None else [axis, by]
        counts = frame.groupby(keys, dropna=False).size()
        failed = frame[frame["status"] != "ok"].groupby(keys, dropna=False).size()
        grouped = ok.groupby(keys, dropna=False)[list(metrics)]
        means, stds, ns = grouped.mean(), grouped.std(), grouped.count()
        rows = []
        combos: list[tuple[Any, Any]] = (
            [(v, None) for v in values]
            if by is None
            else [(v, b) for v in values for b in order[by]]
        )
        for combo in combos:
            index = combo[0] if by is None else combo
            if index not in counts.index:
                continue
            estimates = {}
            for m in metrics:
                if index in means.index:
                    estimates[m] = Estimate.of(
                        float(means.loc[index, m]),
                        float(stds.loc[index, m]),
                        int(ns.loc[index, m]),
                    )
                else:
                    estimates[m] = Estimate.of(math.nan, math.nan, 0)
            rows.append(
                AxisRow(
                    value=combo[0],
                    by=combo[1],
                    cases=int(counts.loc[index]),
                    failed=int(failed.loc[index]) if index in failed.index else 0,
                    estimates=estimates,
                )
            )
        numeric = study.parameter(axis).column != "str"
        tables.append(
            AxisTable(axis=axis, by=by, metrics=metrics, numeric=numeric, rows=tuple(rows))
        )
    bad = frame[frame["status"] != "ok"]
    failures = tuple(
        {
            "key": r["key"],
            **{n: _python(r[n]) for n in names},
            "error": r["error"],
        }
        for _, r in bad.iterrows()
    )
    return CampaignSummary(
        name=manifest["name"],
        study=study.name,
        folder=folder,
        cases=len(frame),
        failed=len(bad),
        versions=versions,
        tables=tuple(tables),
        failures=failures,
    )
