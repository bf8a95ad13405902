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

``make bench`` sweeps grids from 5 x 5 to 32 x 32 (rows <= cols, 378 grids x 3 planners, one
object); ``--full`` sweeps the issue's 1830 grids (5 x 5 to 64 x 64, 5490 cases, a few
minutes); ``--largest`` runs the 1830 grids for all five objects (27,450 cases) once on 2
workers and reports its time against the ideal (the cases' compute time over 2 workers).

Run: ``.venv/bin/python benchmarks/campaign.py [--full] [--largest]``
"""

from __future__ import annotations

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

OBJECTS = ("0x0", "0.25x0.25", "0.5x0.25", "0.5x0.5", "1x1")


def sweep(last_side: int, objects: tuple[str, ...]) -> Campaign:
    """The planner sweep: every grid from 5 x 5 to ``last_side`` (rows <= cols), each object,
    the three planners, the exact model only."""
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
rows = {{ from = 5, to = {last_side} }}
cols = {{ from = 5, to = {last_side} }}
planner = ["lawnmower", "floodfill", "probabilistic"]
"""
    return parse_campaign(text, folder=Path("."), default_name="planner-sweep")


def campaign_seconds(campaign: Campaign, runner: Runner) -> tuple[float, float]:
    """Wall time of the whole campaign into a new results folder, and the CPU time this
    process (the driver: keys, sending, receiving, Parquet) spent on it [s]."""
    with tempfile.TemporaryDirectory() as folder:
        start, cpu = time.perf_counter(), time.process_time()
        run = run_campaign(campaign, Path(folder) / "out", runner)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    assert run.progress.done == run.progress.total and run.progress.failed == 0
    return seconds, cpu


def loop_seconds(campaign: Campaign) -> float:
    """The same cases, one after another in this process, through the study's function."""
    cases = campaign.cases()
    start = time.perf_counter()
    for case in cases:
        campaign.study.run(case.params, case.seed)
    return time.perf_counter() - start


def rows(last_side: int = 32) -> list[Row]:
    campaign = sweep(last_side, ("0.5x0.5",))
    n = campaign.count()
    size = f"{n} cases ({n // 3} grids 5x5..{last_side}x{last_side} x 3 planners)"
    one, two = LocalPool(1).start(), LocalPool(2).start()
    dask = DaskRunner.local(2)
    try:
        loop_seconds(campaign)  # warm this process's caches
        for runner in (one, two, dask):
            campaign_seconds(campaign, runner)  # warm the workers'
        loop, t1, cpu1, t2, td, loads = [], [], [], [], [], []
        for _ in range(RUNS):
            loads.append(os.getloadavg()[0])
            loop.append(loop_seconds(campaign))
            wall, cpu = campaign_seconds(campaign, one)
            t1.append(wall)
            cpu1.append(cpu)
            t2.append(campaign_seconds(campaign, two)[0])
            td.append(campaign_seconds(campaign, dask)[0])
    finally:
        for runner in (one, two, dask):
            runner.close()
    speedups = [a / b for a, b in zip(t1, t2, strict=True)]
    load_note = f"1-min load during the runs {min(loads):.2f}-{max(loads):.2f}"
    return [
        Row(
            name=f"planner sweep campaign, {size}, 2 local workers",
            unit="s",
            figures=tuple(t2),
            reference="the same on 1 local worker",
            references=tuple(t1),
            targets=(Target(on="ratio", at_most=1 / 1.7),),
            note=f"speed-up (1 / ratio) best {max(speedups):.2f}x, median "
            f"{statistics.median(speedups):.2f}x; {load_note}",
        ),
        Row(
            name=f"campaign overhead per case, {size}, 1 local worker",
            unit="ms",
            figures=tuple((a - b) / n * 1e3 for a, b in zip(t1, loop, strict=True)),
            reference="compute per case (the cases called in one process)",
            references=tuple(b / n * 1e3 for b in loop),
            targets=(Target(on="figure", at_most=5.0),),
            note="campaign wall time on 1 worker less the in-process loop, over the cases: "
            "keys, chunks sent and received, Parquet batches, bookkeeping",
        ),
        Row(
            name=f"campaign driver CPU per case, {size}, 1 local worker",
            unit="ms",
            figures=tuple(c / n * 1e3 for c in cpu1),
            reference="compute per case (the cases called in one process)",
            references=tuple(b / n * 1e3 for b in loop),
            targets=(Target(on="figure", at_most=5.0),),
            note="CPU time of the process that runs the campaign, over the cases: what the "
            "engine takes from the cores the workers run on",
        ),
        Row(
            name=f"planner sweep campaign, {size}, Dask LocalCluster of 2",
            unit="s",
            figures=tuple(td),
            reference="the same on the local pool of 2",
            references=tuple(t2),
        ),
    ]


def largest() -> list[Row]:
    """The 1830 grids for every object, once, on 2 local workers."""
    campaign = sweep(64, OBJECTS)
    n = campaign.count()
    pool = LocalPool(2).start()
    try:
        with tempfile.TemporaryDirectory() as folder:
            load = os.getloadavg()[0]
            start = time.perf_counter()
            run_campaign(campaign, Path(folder) / "out", pool)
            seconds = time.perf_counter() - start
            compute = float(read_results(Path(folder) / "out")["seconds"].sum())
    finally:
        pool.close()
    return [
        Row(
            name=f"largest campaign run here: {n} cases (1830 grids x 5 objects x 3 planners), "
            "2 local workers, cold start",
            unit="s",
            figures=(seconds,),
            reference="ideal: the cases' compute time over 2 workers",
            references=(compute / 2,),
            note=f"{n / seconds:.0f} cases/s; 1-min load at the start {load:.2f}",
        )
    ]


if __name__ == "__main__":
    if "--largest" in sys.argv[1:]:
        main(largest)
    else:
        main(lambda: rows(64 if "--full" in sys.argv[1:] else 32))
