"""Campaigns: the planner sweep as a campaign, on 1 and 2 local workers and on Dask.

Rows (each run interleaves the figure with its reference; pools and the cluster are started
once and warmed by one untimed run, so every timed run finds the workers' caches warm, as in
a long campaign, and writes a fresh results folder):

- speed-up: the campaign on a local pool of 2 workers against 1 worker (target: at least
  1.7x, so the ratio of times at most 1 / 1.7);
- overhead per case: the campaign on 1 worker less the same cases called one after another
  in this process (the study's function, no pool, no keys, no Parquet), per case (target:
  under 5 ms); and the CPU time the driver spends per case (load-proof: what the engine takes
  from the workers' cores);
- Dask: the campaign on a Dask LocalCluster of 2 workers against the local pool of 2.

``make bench`` sweeps grids from 9 x 9 to 20 x 20 (rows <= cols, 78 grids x 3 planners, one
object, about a minute; grids from 9 x 9 have more than 64 free cells, where the
probabilistic planner has no improvement step, so every case takes milliseconds);
``--full`` times the issue's 1830 grids (5 x 5 to 64 x 64, 5490 cases) on 2 workers against
1 (about a minute a run on 2 workers); ``--largest`` runs a UMBmark study of
10,000 cases once on 2 workers and reports its time against the ideal (the cases' compute
time over 2 workers).

Run: ``.venv/bin/python benchmarks/campaign.py [--full | --largest]``
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _bench import RUNS, Row, Target, main
from robosurvey.campaign import DaskRunner, LocalPool, read_results, run_campaign
from robosurvey.campaign.runners import Runner
from robosurvey.campaign.spec import Campaign, parse_campaign


def sweep(last_side: int, objects: tuple[str, ...], first_side: int = 5) -> Campaign:
    """The planner sweep: every grid from ``first_side`` to ``last_side`` (rows <= cols),
    each object, the three planners, the exact model only."""
    listed = ", ".join(f'"{o}"' for o in objects)
    text = f"""
[campaign]
study = "survey"
name = "planner-sweep"
limit = 100000
where = ["rows <= cols"]
[fixed]
trials = 0
[axes]
object = [{listed}]
rows = {{ from = {first_side}, to = {last_side} }}
cols = {{ from = {first_side}, to = {last_side} }}
planner = ["lawnmower", "floodfill", "probabilistic"]
"""
    return parse_campaign(text, folder=Path("."), default_name="planner-sweep")


def campaign_seconds(campaign: Campaign, runner: Runner) -> tuple[float, float, float]:
    """Wall time of the whole campaign into a new results folder, the CPU time this process
    (the driver: keys, sending, receiving, Parquet) spent on it, and the cases' own compute
    time summed over the workers [s]."""
    with tempfile.TemporaryDirectory() as folder:
        start, cpu = time.perf_counter(), time.process_time()
        run = run_campaign(campaign, Path(folder) / "out", runner)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        busy = float(read_results(Path(folder) / "out")["seconds"].sum())
    assert run.progress.done == run.progress.total and run.progress.failed == 0
    return seconds, cpu, busy


def loop_seconds(campaign: Campaign) -> float:
    """The same cases, one after another in this process, through the study's function."""
    cases = campaign.cases()
    start = time.perf_counter()
    for case in cases:
        campaign.study.run(case.params, case.seed)
    return time.perf_counter() - start


def _timed_runs(campaign: Campaign, runners: dict[str, Runner], loop: bool) -> dict[str, list]:
    """``RUNS`` rounds, each timing the in-process loop (if asked) and then every runner."""
    if loop:
        loop_seconds(campaign)  # warm this process's caches
    for runner in runners.values():
        campaign_seconds(campaign, runner)  # warm the workers'
    out: dict[str, list] = {"load": [], "loop": [], "cpu": [], "busy2": []}
    out.update({k: [] for k in runners})
    for _ in range(RUNS):
        out["load"].append(os.getloadavg()[0])
        if loop:
            out["loop"].append(loop_seconds(campaign))
        for name, runner in runners.items():
            wall, cpu, busy = campaign_seconds(campaign, runner)
            out[name].append(wall)
            if name == "1":
                out["cpu"].append(cpu)
            if name == "2":
                out["busy2"].append(busy)
    return out


def _occupancy_row(size: str, t: dict[str, list]) -> Row:
    return Row(
        name=f"planner sweep campaign, {size}, 2 local workers: time the workers compute",
        unit="s",
        figures=tuple(b / 2 for b in t["busy2"]),
        reference="the campaign's wall time",
        references=tuple(t["2"]),
        higher_is_better=True,
        note="the cases' own compute time over 2 workers against the wall time: the share of "
        "the run both workers spend computing (1 = never idle, never waiting for the engine); "
        "unlike the speed-up it does not depend on what else the machine runs",
    )


def _speedup_row(size: str, t: dict[str, list]) -> Row:
    speedups = [a / b for a, b in zip(t["1"], t["2"], strict=True)]
    return Row(
        name=f"planner sweep campaign, {size}, 2 local workers",
        unit="s",
        figures=tuple(t["2"]),
        reference="the same on 1 local worker",
        references=tuple(t["1"]),
        targets=(Target(on="ratio", at_most=1 / 1.7),),
        note=f"speed-up (1 / ratio) best {max(speedups):.2f}x, median "
        f"{statistics.median(speedups):.2f}x; 1-min load during the runs "
        f"{min(t['load']):.2f}-{max(t['load']):.2f}",
    )


def rows(first_side: int = 9, last_side: int = 20) -> list[Row]:
    campaign = sweep(last_side, ("0.5x0.5",), first_side)
    n = campaign.count()
    size = (
        f"{n} cases ({n // 3} grids {first_side}x{first_side}..{last_side}x{last_side} "
        "x 3 planners)"
    )
    runners: dict[str, Runner] = {
        "1": LocalPool(1).start(),
        "2": LocalPool(2).start(),
        "dask": DaskRunner.local(2),
    }
    try:
        t = _timed_runs(campaign, runners, loop=True)
    finally:
        for runner in runners.values():
            runner.close()
    return [
        _speedup_row(size, t),
        _occupancy_row(size, t),
        Row(
            name=f"campaign overhead per case, {size}, 1 local worker",
            unit="ms",
            figures=tuple((a - b) / n * 1e3 for a, b in zip(t["1"], t["loop"], strict=True)),
            reference="compute per case (the cases called in one process)",
            references=tuple(b / n * 1e3 for b in t["loop"]),
            targets=(Target(on="figure", at_most=5.0),),
            note="campaign wall time on 1 worker less the in-process loop, over the cases: "
            "keys, chunks sent and received, Parquet batches, bookkeeping",
        ),
        Row(
            name=f"campaign driver CPU per case, {size}, 1 local worker",
            unit="ms",
            figures=tuple(c / n * 1e3 for c in t["cpu"]),
            reference="compute per case (the cases called in one process)",
            references=tuple(b / n * 1e3 for b in t["loop"]),
            targets=(Target(on="figure", at_most=5.0),),
            note="CPU time of the process that runs the campaign, over the cases: what the "
            "engine takes from the cores the workers run on",
        ),
        Row(
            name=f"planner sweep campaign, {size}, Dask LocalCluster of 2",
            unit="s",
            figures=tuple(t["dask"]),
            reference="the same on the local pool of 2",
            references=tuple(t["2"]),
        ),
    ]


def full() -> list[Row]:
    """The issue's sweep, 1830 grids (one object): 2 local workers against 1."""
    campaign = sweep(64, ("0.5x0.5",))
    n = campaign.count()
    runners: dict[str, Runner] = {"1": LocalPool(1).start(), "2": LocalPool(2).start()}
    try:
        t = _timed_runs(campaign, runners, loop=False)
    finally:
        for runner in runners.values():
            runner.close()
    size = f"{n} cases (1830 grids 5x5..64x64 x 3 planners)"
    return [_speedup_row(size, t), _occupancy_row(size, t)]


def largest(models: int = 10_000) -> list[Row]:
    """A UMBmark study over ``models`` error models and noise seeds, once, on 2 workers."""
    per_axis = round(math.sqrt(models / 25))
    text = f"""
[campaign]
study = "umbmark"
name = "umbmark-study"
limit = {models * 2}
[fixed]
slip = 0.002
turns = "pivot"
[axes]
ed = {{ from = 0.999, to = 1.001, count = {per_axis} }}
eb = {{ from = 0.99, to = 1.01, count = {per_axis} }}
replicate = {{ from = 0, to = 24 }}
"""
    campaign = parse_campaign(text, folder=Path("."), default_name="umbmark-study")
    n = campaign.count()
    pool = LocalPool(2).start()
    try:
        with tempfile.TemporaryDirectory() as folder:
            load = os.getloadavg()[0]
            start = time.perf_counter()
            run = run_campaign(campaign, Path(folder) / "out", pool)
            seconds = time.perf_counter() - start
            compute = float(read_results(Path(folder) / "out")["seconds"].sum())
    finally:
        pool.close()
    return [
        Row(
            name=f"largest campaign run here: UMBmark over {n} cases ({per_axis} x "
            f"{per_axis} error models x 25 noise seeds), 2 local workers",
            unit="s",
            figures=(seconds,),
            reference="ideal: the cases' compute time over 2 workers",
            references=(compute / 2,),
            note=f"{n / seconds:.0f} cases/s, {run.progress.failed} failed; 1-min load at the "
            f"start {load:.2f}",
        )
    ]


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--largest" in args:
        main(largest)
    elif "--full" in args:
        main(full)
    else:
        main(rows)
