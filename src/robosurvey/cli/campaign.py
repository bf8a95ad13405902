"""``robosurvey campaign``: run a sweep of experiments, summarise its stored results."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, Final

from robosurvey.cli.common import OneLineParser, positive_int, progress_wanted
from robosurvey.cli.outputs import JSON, OutputKind, add_input, add_output

__all__ = ["FIGURE_FOLDER", "add_parsers", "format_summary"]

FIGURE_FOLDER: Final = OutputKind(name="figure folder", shape="folder")
"""``campaign summary --figures DIR``: one PNG per axis, other files left alone."""


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``campaign run``, ``campaign summary`` and ``campaign studies``."""
    parser = subparsers.add_parser(
        "campaign",
        help="run experiment sweeps locally or on a Dask cluster, and summarise them",
        description="A campaign file (TOML) names a study and the parameter axes to sweep; "
        "every combination is a case. Results go to a Parquet dataset as cases finish; "
        "running again resumes. See docs/campaigns.md.",
    )
    sub = parser.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )
    run = sub.add_parser(
        "run",
        help="run every case of a campaign not yet stored in --out",
        description="Run every case of the campaign FILE that --out does not hold yet, on a "
        "local pool of processes (default), a Dask LocalCluster (--dask local[:N]) or a running "
        "Dask scheduler (--dask tcp://HOST:PORT). Ctrl-C stops after storing what finished.",
    )
    add_input(run, "file", type=Path, metavar="FILE.toml", help="the campaign file")
    run.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="results folder: new, empty, or holding this campaign (resumed); rows are "
        "added as cases finish",
    )
    run.add_argument(
        "--dask",
        default=None,
        metavar="local[:N]|tcp://HOST:PORT",
        help="run on Dask (needs robosurvey[dask]): a LocalCluster of N workers, or the "
        "scheduler at that address (default: no Dask, a local process pool)",
    )
    run.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="processes of the local pool or of --dask local (default: one per core)",
    )
    run.add_argument(
        "--yes", action="store_true", help="run even if the campaign has more cases than its limit"
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=run_run)

    summary = sub.add_parser(
        "summary",
        help="tables per axis with 95 %% confidence intervals, and figures",
        description="Read the results folder of a campaign and print, for every axis, the mean "
        "of the study's headline figures at each value with a 95 % confidence interval, and "
        "the failed cases.",
    )
    add_input(summary, "dir", type=Path, metavar="DIR", help="a campaign's results folder")
    summary.add_argument("--by", default=None, metavar="AXIS", help="split each table by AXIS")
    add_output(summary, "--json", kind=JSON, metavar="FILE|-", help="write the tables as JSON")
    add_output(
        summary,
        "--figures",
        kind=FIGURE_FOLDER,
        metavar="DIR",
        help="write AXIS.png for every axis into DIR (made if missing)",
    )
    summary.add_argument(
        "--all-versions",
        action="store_true",
        help="use the rows of every robosurvey version (default: this version's)",
    )
    summary.set_defaults(handler=run_summary)

    studies = sub.add_parser(
        "studies",
        help="the studies and the parameters they sweep",
        description="List the studies a campaign can run and every parameter each one takes, "
        "with its default (the command line's).",
    )
    studies.add_argument("name", nargs="?", default=None, help="one study (default: all)")
    studies.set_defaults(handler=run_studies)


def _clock(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


def run_run(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey campaign run``."""
    from tqdm import tqdm

    from robosurvey.campaign import load_campaign, make_runner, run_campaign
    from robosurvey.campaign.budgets import check_cases
    from robosurvey.campaign.engine import Progress
    from robosurvey.campaign.store import check_folder

    campaign = load_campaign(args.file)
    total = campaign.check_size(yes=args.yes)
    check_cases(campaign)
    check_folder(args.out, campaign)
    runner = make_runner(args.dask, args.workers)
    bar = tqdm(
        total=total,
        disable=not progress_wanted(args.quiet),
        leave=False,
        dynamic_ncols=True,
        bar_format="{desc} {percentage:3.0f}%|{bar}|",
    )
    last: list[Progress] = []

    def show(p: Progress) -> None:
        bar.n = p.skipped + p.done
        bar.set_description_str(
            f"{campaign.name}: done {p.skipped + p.done}, failed {p.failed}, remaining "
            f"{p.remaining}, time left {_clock(p.eta)}"
        )
        last[:] = [p]

    try:
        result = run_campaign(campaign, args.out, runner, progress=show)
    except KeyboardInterrupt:
        bar.close()
        p = last[0] if last else None
        stored = f"{p.skipped + p.done} of {p.total}" if p else "no new"
        print(
            f"robosurvey: interrupted: {stored} cases stored in {args.out}; run the same "
            "command again to resume",
            file=sys.stderr,
        )
        return 130
    finally:
        bar.close()
        runner.close()
    p = result.progress
    args.outputs.say(
        f"campaign {campaign.name} ({campaign.study.name}): {p.total} cases; {p.done} run now "
        f"({p.failed} failed), {p.skipped} already stored; {p.elapsed:.1f} s on the "
        f"{result.runner}; results in {args.out}"
    )
    if p.failed:
        args.outputs.say(
            f"robosurvey: {p.failed} cases failed; `robosurvey campaign summary {args.out}` "
            "lists them",
            to_stderr=True,
        )
    return 0


def _cell(estimate: Any) -> str:
    if not math.isfinite(estimate.mean):
        return "-"
    if not math.isfinite(estimate.low):
        return f"{estimate.mean:.4g}"
    return f"{estimate.mean:.4g} [{estimate.low:.4g}, {estimate.high:.4g}]"


def format_summary(summary: Any) -> str:
    """The text of ``robosurvey campaign summary``."""
    lines = [
        f"campaign {summary.name} ({summary.study}): {summary.cases} cases stored, "
        f"{summary.failed} failed; robosurvey {', '.join(summary.versions) or '-'}",
        "each cell: mean [95 % confidence interval], over the cases with that value",
    ]
    for table in summary.tables:
        head = [table.axis, *([table.by] if table.by else []), "cases", "failed", *table.metrics]
        body = [
            [
                str(r.value),
                *([str(r.by)] if table.by else []),
                str(r.cases),
                str(r.failed),
                *(_cell(r.estimates[m]) for m in table.metrics),
            ]
            for r in table.rows
        ]
        widths = [max(len(row[i]) for row in [head, *body]) for i in range(len(head))]
        lines.append("")
        for row in [head, *body]:
            lines.append("  ".join(text.ljust(w) for text, w in zip(row, widths, strict=True)))
    if summary.failures:
        lines += ["", f"failed cases ({len(summary.failures)}):"]
        for f in summary.failures[:20]:
            values = ", ".join(f"{k}={v}" for k, v in f.items() if k not in ("key", "error"))
            lines.append(f"  {f['key'][:12]}  {values}: {f['error']}")
        if len(summary.failures) > 20:
            lines.append(f"  ... and {len(summary.failures) - 20} more (see --json)")
    return "\n".join(lines)


def run_summary(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey campaign summary``."""
    from robosurvey.campaign import summarize
    from robosurvey.io.results import dumps

    summary = summarize(args.dir, by=args.by, all_versions=args.all_versions)
    outputs = args.outputs
    if outputs.wanted("figures"):
        from robosurvey.plot import figure_bytes
        from robosurvey.plot.campaign import axis_figure

        for table in summary.tables:
            outputs.put_in("figures", f"{table.axis}.png", figure_bytes(axis_figure(table)))
    if outputs.wanted("json"):
        outputs.put("json", dumps(summary.to_dict()))
    outputs.say(format_summary(summary))
    return 0


def run_studies(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey campaign studies``."""
    from robosurvey.campaign import STUDIES, get_study

    studies = [get_study(args.name)] if args.name else list(STUDIES.values())
    lines = []
    for study in studies:
        lines.append(f"{study.name}: {study.help}")
        for p in study.parameters:
            default = "(library default)" if p.default is None else repr(p.default)
            lines.append(f"  {p.name:<14}{default:<22}{p.help}")
        lines.append(f"  measures: {', '.join(study.metrics)}")
        lines.append("")
    args.outputs.say("\n".join(lines).rstrip())
    return 0
