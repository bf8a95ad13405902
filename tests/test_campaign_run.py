"""Running campaigns on the local pool: figures equal to the library's, resuming, failures,
interrupted runs and killed workers, and the engine's handling of lost work."""

import concurrent.futures
import json
import os
import shutil
import signal
import subprocess
import sys
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from robosurvey.campaign import LocalPool, load_campaign, read_results, run_campaign, summarize
from robosurvey.campaign.engine import Progress
from robosurvey.campaign.spec import parse_campaign
from robosurvey.campaign.store import result_files
from robosurvey.campaign.summary import Z95, Estimate
from robosurvey.campaign.worker import run_cases
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.survey import compare_planners
from robosurvey.data import optiodom_runs
from robosurvey.io.optiodom import read_optiodom
from robosurvey.mission import run_mission
from robosurvey.odometry.simulator import RobotErrors
from robosurvey.odometry.umbmark import calibrate_recorded, calibrate_simulated
from robosurvey.robot import PAPER_ROBOT

SURVEY = """
[campaign]
study = "survey"
name = "small-sweep"
where = ["rows <= cols"]
[fixed]
trials = 200
[axes]
rows = { from = 3, to = 6 }
cols = { from = 3, to = 7 }
object = ["0.5x0.25", "0.25x0.25"]
planner = ["lawnmower", "floodfill"]
"""
"""56 cases of a few milliseconds each, with a seeded Monte Carlo (the probabilistic planner's
improvement step takes seconds on maps this small: it runs in the smaller tests below)."""

RUNTIME_COLUMNS = ["seconds", "worker"]


def write(tmp_path: Path, text: str, name: str = "campaign.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows without how long or where each case ran, in key order."""
    return frame.drop(columns=RUNTIME_COLUMNS).sort_values("key", ignore_index=True)


@pytest.fixture(scope="module")
def pool():
    runner = LocalPool(2)
    yield runner
    runner.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory, pool):
    """The survey campaign run once, uninterrupted, on the local pool."""
    folder = tmp_path_factory.mktemp("reference") / "out"
    campaign = load_campaign(write(folder.parent, SURVEY))
    run = run_campaign(campaign, folder, pool)
    return campaign, folder, run, read_results(folder)


def test_every_case_is_stored_once_with_the_library_figures(reference):
    _, _, run, frame = reference
    assert run.progress.done == len(frame) == 56 and run.progress.failed == 0
    assert frame["key"].is_unique and set(frame["status"]) == {"ok"}
    assert (frame["rows"] <= frame["cols"]).all()
    # each row is what `robosurvey survey` computes for its parameters and seed
    for _, row in frame.sample(6, random_state=1).iterrows():
        grid = Grid(rows=int(row["rows"]), cols=int(row["cols"]), cell_size=0.3)
        target = Target.from_text(row["object"], cell_size=0.3)
        e = compare_planners(
            grid, target, planners=[row["planner"]], trials=200, rng=int(row["seed"])
        ).evaluations[0]
        assert row["expected_steps"] == e.expected_steps
        assert row["efficiency"] == e.efficiency
        assert row["mc_expected_steps"] == e.montecarlo.expected_steps
        assert row["steps"] == e.shape.steps and row["turns_made"] == e.shape.turns
    # point: flood fill is never worse than lawn mower on these grids
    wide = frame.pivot_table(
        index=["rows", "cols", "object"], columns="planner", values="expected_steps"
    )
    assert (wide["floodfill"] <= wide["lawnmower"] + 1e-9).all()


def test_the_parquet_files_are_one_table_any_reader_can_open(reference):
    _, folder, run, frame = reference
    files = result_files(folder)
    assert files == sorted(run.files) and files
    table = pq.read_table(folder / "results")
    assert table.num_rows == len(frame)
    assert table.schema.field("rows").type == "int64"
    assert table.schema.field("expected_steps").type == "double"
    assert not list((folder / "results").glob(".*"))  # no temporary file left


def test_running_again_skips_every_stored_case(reference, pool):
    campaign, folder, _, _ = reference
    before = {p: p.stat().st_mtime_ns for p in result_files(folder)}
    again = run_campaign(campaign, folder, pool)
    assert again.progress.skipped == 56 and again.progress.done == 0 and not again.files
    assert {p: p.stat().st_mtime_ns for p in result_files(folder)} == before


def test_a_grown_axis_runs_only_the_new_cases(reference, pool, tmp_path):
    _, folder, _, frame = reference
    copy = tmp_path / "out"
    shutil.copytree(folder, copy)
    grown = load_campaign(write(tmp_path, SURVEY.replace("to = 6 }", "to = 7 }")))
    run = run_campaign(grown, copy, pool)
    # rows = 7 adds the 7 x 7 grid only (rows <= cols <= 7): 2 objects x 2 planners
    assert run.progress.skipped == 56 and run.progress.done == 4
    again = read_results(copy)
    assert again["key"].is_unique and len(again) == 56 + 4
    old = again[again["key"].isin(frame["key"])]
    pd.testing.assert_frame_equal(comparable(old), comparable(frame))


def test_the_same_campaign_gives_the_same_numbers_in_any_order(reference, pool, tmp_path):
    """Keys and seeds do not depend on the order of the axes, on chunking or on workers."""
    _, _, _, frame = reference
    reordered = SURVEY.replace(
        'object = ["0.5x0.25", "0.25x0.25"]\nplanner = ["lawnmower", "floodfill"]',
        'planner = ["floodfill", "lawnmower"]\nobject = ["0.25x0.25", "0.5x0.25"]',
    )
    assert reordered != SURVEY
    campaign = load_campaign(write(tmp_path, reordered))
    one = LocalPool(1)
    try:
        run_campaign(campaign, tmp_path / "out", one)
    finally:
        one.close()
    pd.testing.assert_frame_equal(comparable(read_results(tmp_path / "out")), comparable(frame))


def test_an_interrupted_run_resumes_with_nothing_lost_or_duplicated(reference, pool, tmp_path):
    _, _, _, frame = reference
    campaign = load_campaign(write(tmp_path, SURVEY))
    seen: list[Progress] = []

    def stop_after_some(p: Progress) -> None:
        seen.append(p)
        if p.done >= 20:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(campaign, tmp_path / "out", pool, progress=stop_after_some)
    partial = read_results(tmp_path / "out")
    assert 20 <= len(partial) < 56 and partial["key"].is_unique
    assert len(partial) == seen[-1].done  # every finished case was written on the way out
    resumed = run_campaign(campaign, tmp_path / "out", pool)
    assert resumed.progress.skipped == len(partial)
    assert resumed.progress.done == 56 - len(partial)
    pd.testing.assert_frame_equal(comparable(read_results(tmp_path / "out")), comparable(frame))


def test_a_killed_pool_worker_costs_only_its_unfinished_cases(reference, tmp_path):
    _, _, _, frame = reference
    campaign = load_campaign(write(tmp_path, SURVEY))
    killed: list[int] = []

    def kill_one(p: Progress) -> None:
        if p.done >= 10 and not killed:
            killed.append(runner.pids[0])
            os.kill(killed[0], signal.SIGKILL)

    runner = LocalPool(2)
    try:
        run = run_campaign(campaign, tmp_path / "out", runner, progress=kill_one)
    finally:
        runner.close()
    assert killed
    assert run.progress.done == 56 and run.progress.failed == 0
    stored = read_results(tmp_path / "out")
    assert stored["key"].is_unique
    pd.testing.assert_frame_equal(comparable(stored), comparable(frame))
    # the pool was rebuilt: rows come from more processes than the two first started
    assert stored["worker"].nunique() > 2


def test_a_case_that_raises_is_stored_as_failed_and_the_others_run(pool, tmp_path):
    text = """
[campaign]
study = "survey"
[axes]
rows = [1, 2]
object = ["0.5x0.25", "3x3"]
"""
    campaign = load_campaign(write(tmp_path, text))
    run = run_campaign(campaign, tmp_path / "out", pool)
    assert run.progress.done == 4 and run.progress.failed == 2
    frame = read_results(tmp_path / "out")
    bad = frame[frame["status"] == "failed"]
    assert list(bad["object"]) == ["3x3", "3x3"]
    assert all(
        e.startswith("InputError: object 0.9 m x 0.9 m is larger than") for e in bad["error"]
    )
    assert bad["expected_steps"].isna().all()
    good = frame[frame["status"] == "ok"]
    assert good["error"].isna().all() and good["expected_steps"].notna().all()
    summary = summarize(tmp_path / "out")
    assert summary.failed == 2 and len(summary.failures) == 2
    assert {f["object"] for f in summary.failures} == {"3x3"}
    # stored failures are not run again
    assert run_campaign(campaign, tmp_path / "out", pool).progress.skipped == 4


def test_mission_umbmark_and_calibrate_cases_equal_the_library(pool, tmp_path):
    cases = {
        "mission": """
[campaign]
study = "mission"
[fixed]
rows = 3
cols = 4
objects = 4
slip = 0.002
[axes]
replicate = [0, 1]
planner = ["lawnmower", "probabilistic"]
""",
        "umbmark": """
[campaign]
study = "umbmark"
[fixed]
side = "1m"
runs = 3
slip = 0.002
[axes]
ed = [1.0, 1.002]
replicate = [0, 1]
""",
        "calibrate": """
[campaign]
study = "calibrate"
[axes]
method = ["umbmark", "lsq"]
""",
    }
    frames = {}
    for study, text in cases.items():
        campaign = load_campaign(write(tmp_path, text, f"{study}.toml"))
        run_campaign(campaign, tmp_path / study, pool)
        frames[study] = read_results(tmp_path / study)
        assert set(frames[study]["status"]) == {"ok"}, frames[study]["error"].tolist()
    grid = Grid(rows=3, cols=4, cell_size=0.3)
    for _, row in frames["mission"].iterrows():
        doc = run_mission(
            grid,
            PAPER_ROBOT,
            planner=row["planner"],
            target=Target.from_text("0.5x0.25", cell_size=0.3),
            errors=RobotErrors(slip=0.002),
            objects=4,
            rng=int(row["seed"]),
        ).to_dict()
        assert row["drift_final_m"] == doc["drift"]["final_m"]
        assert row["found"] == sum(o["detected"] for o in doc["objects"])
    # replicates draw different numbers
    assert frames["mission"]["drift_final_m"].nunique() == 4
    for _, row in frames["umbmark"].iterrows():
        result = calibrate_simulated(
            PAPER_ROBOT,
            errors=RobotErrors(ed=row["ed"], slip=0.002),
            side=1.0,
            runs=3,
            rng=int(row["seed"]),
        )
        assert row["emax_syst_before_m"] == result.before.emax_syst
        assert row["emax_syst_after_m"] == result.after.emax_syst
    spec, side, runs = read_optiodom(optiodom_runs("square-230620202317"))
    real = calibrate_recorded(runs, spec, side=side)
    row = frames["calibrate"].set_index("method").loc["umbmark"]
    assert row["emax_syst_before_m"] == real.before.emax_syst
    assert row["emax_syst_after_m"] == real.after.emax_syst
    assert row["runs_used"] == 10


def test_summary_intervals_are_mean_plus_minus_1_96_standard_errors(reference):
    _, folder, _, frame = reference
    summary = summarize(folder, by="planner")
    table = next(t for t in summary.tables if t.axis == "object")
    row = next(r for r in table.rows if r.value == "0.25x0.25" and r.by == "floodfill")
    values = frame[(frame["object"] == "0.25x0.25") & (frame["planner"] == "floodfill")][
        "expected_steps"
    ].to_numpy()
    half = Z95 * values.std(ddof=1) / np.sqrt(len(values))
    e = row.estimates["expected_steps"]
    assert e.n == len(values) == row.cases == 14
    assert e.mean == pytest.approx(values.mean(), rel=1e-12)
    assert (e.low, e.high) == pytest.approx((values.mean() - half, values.mean() + half))
    assert [t.axis for t in summary.tables] == ["rows", "cols", "object"]


def test_an_estimate_of_three_values_by_hand():
    e = Estimate.of(2.0, 1.0, 3)  # values 1, 2, 3: s = 1
    assert (e.low, e.high) == pytest.approx((2 - 1.959964 / 3**0.5, 2 + 1.959964 / 3**0.5))
    one = Estimate.of(5.0, float("nan"), 1)
    assert one.mean == 5.0 and np.isnan(one.low) and one.to_dict()["ci95"] == [None, None]


# --- the engine's handling of lost work, on a runner that fails on purpose ---------------


class FlakyRunner:
    """Runs chunks in this process; a chunk holding a *killer* key comes back with
    ``failure`` (a broken pool: a worker killed by the case; or, standing for Dask's
    KilledWorker, a KeyError), after ``survive`` successful runs of it."""

    description = "flaky test runner"

    def __init__(self, killers: set[str], failure=BrokenProcessPool, survive: int = 0):
        self.killers = killers
        self.failure = failure
        self.survive = survive  # killer chunks that run fine before they start killing
        self.submitted: list[list[str]] = []

    @property
    def workers(self) -> int:
        return 2

    def submit(self, slot, fn, *args):
        future: concurrent.futures.Future = concurrent.futures.Future()
        keys = [item[0] for item in args[1]]
        self.submitted.append(keys)
        if self.killers & set(keys) and self.survive <= 0:
            future.set_exception(self.failure("a worker died"))
        else:
            if self.killers & set(keys):
                self.survive -= 1
            future.set_result(fn(*args))
        return future

    def wait(self, futures, timeout):
        return {f for f in futures if f.done()}

    def classify(self, error, slot):
        if isinstance(error, BrokenProcessPool):
            return "lost"
        if isinstance(error, KeyError):
            return "poison"
        return "fatal"

    def close(self):
        pass


def small(tmp_path: Path):
    text = '[campaign]\nstudy = "survey"\n[axes]\nrows = [2, 3, 4]\ncols = [2, 3, 4]\n'
    return parse_campaign(text, folder=tmp_path, default_name="flaky")


def test_a_case_that_kills_every_worker_running_it_is_stored_as_failed(tmp_path):
    campaign = small(tmp_path)
    killer = campaign.cases()[4].key
    runner = FlakyRunner({killer})
    run = run_campaign(campaign, tmp_path / "out", runner)
    frame = read_results(tmp_path / "out")
    assert run.progress.done == 9 and run.progress.failed == 1 and frame["key"].is_unique
    failed = frame[frame["status"] == "failed"]
    assert list(failed["key"]) == [killer]
    assert failed["error"].iloc[0].startswith("WorkerDied: the worker process running this case")
    # it was tried as part of its chunk, then its chunk alone, then by itself alone
    tries = [keys for keys in runner.submitted if killer in keys]
    assert len(tries) >= 3 and tries[-1] == [killer]


def test_work_lost_once_is_run_again_and_not_marked_failed(tmp_path):
    campaign = small(tmp_path)

    class Once(FlakyRunner):
        def submit(self, slot, fn, *args):
            future = super().submit(slot, fn, *args)
            self.killers = set()  # the worker died once; the retry succeeds
            return future

    once = Once({campaign.cases()[2].key})
    run = run_campaign(campaign, tmp_path / "out", once)
    assert run.progress.done == 9 and run.progress.failed == 0
    assert read_results(tmp_path / "out")["key"].is_unique


def test_dask_killed_worker_splits_the_chunk_and_fails_only_the_killer(tmp_path):
    campaign = small(tmp_path)
    killer = campaign.cases()[7].key
    runner = FlakyRunner({killer}, failure=KeyError)
    run = run_campaign(campaign, tmp_path / "out", runner)
    frame = read_results(tmp_path / "out")
    assert run.progress.failed == 1
    assert frame.set_index("key").loc[killer, "error"].startswith("WorkerDied")
    assert "KilledWorker" in frame.set_index("key").loc[killer, "error"]


def test_a_worker_of_another_version_refuses_the_chunk():
    from robosurvey.campaign.worker import VersionMismatchError

    with pytest.raises(VersionMismatchError, match=r"runs robosurvey .*, the campaign 0\.0\.1"):
        run_cases("survey", [], "0.0.1")


def test_a_start_axis_reaches_the_planner_and_a_blocked_start_fails_alone(pool, tmp_path):
    text = (
        '[campaign]\nstudy = "survey"\n[fixed]\nrows = 4\ncols = 5\n'
        '[axes]\nstart = ["0,0", "2,3", "9,9"]\n'
    )
    campaign = load_campaign(write(tmp_path, text))
    run_campaign(campaign, tmp_path / "out", pool)
    frame = read_results(tmp_path / "out").set_index("start")
    grid = Grid(rows=4, cols=5, cell_size=0.3)
    target = Target.from_text("0.5x0.25", cell_size=0.3)
    for start in ((0, 0), (2, 3)):
        e = compare_planners(grid, target, planners=["probabilistic"], start=start).evaluations[0]
        assert frame.loc[f"{start[0]},{start[1]}", "expected_steps"] == e.expected_steps
    assert frame.loc["0,0", "expected_steps"] != frame.loc["2,3", "expected_steps"]
    assert frame.loc["9,9", "status"] == "failed" and "outside" in frame.loc["9,9", "error"]


def test_a_sweep_campaign_gives_the_margins_of_sweep_grids(pool, tmp_path):
    """The report's full sweep is a campaign: it must give sweep_grids' margins exactly."""
    from robosurvey.coverage.survey import SweepResult, sweep_grids

    text = """
[campaign]
study = "survey"
where = ["rows <= cols"]
[fixed]
object = "0.5x0.25"
cell = 0.3
[axes]
rows = { from = 9, to = 11 }
cols = { from = 9, to = 11 }
planner = ["lawnmower", "floodfill", "probabilistic"]
"""
    run_campaign(load_campaign(write(tmp_path, text)), tmp_path / "out", pool)
    expected: dict = {}
    for row in read_results(tmp_path / "out").itertuples():
        expected.setdefault((row.rows, row.cols), {})[row.planner] = row.expected_steps
    target = Target.from_text("0.5x0.25", cell_size=0.3)
    from_campaign = SweepResult.from_expected_steps(target, expected)
    direct = sweep_grids(target, range(9, 12), cell_size=0.3)
    assert from_campaign.margins == direct.margins and len(direct.margins) == 6
    assert from_campaign.to_dict() == direct.to_dict()


def test_field_files_as_axes_give_the_survey_commands_numbers(pool, tmp_path, cli):
    (tmp_path / "l.csv").write_text("1,1,1,1,1\n1,1,1,1,1\n1,1,0,0,0\n1,1,0,0,0\n")
    (tmp_path / "r.csv").write_text("1,1,1,1\n1,1,1,1\n1,1,1,1\n")
    (tmp_path / "prior.csv").write_text("1,1,1,1,1\n1,1,1,1,1\n1,1,1,1,1\n4,4,1,1,1\n")
    text = """
[campaign]
study = "survey"
[fixed]
planner = "probabilistic"
[axes]
area = ["l.csv", "r.csv"]
"""
    campaign = load_campaign(write(tmp_path, text))
    with_prior = load_campaign(
        write(
            tmp_path,
            text.replace('["l.csv", "r.csv"]', '["l.csv"]\nprior = ["prior.csv"]'),
            "p.toml",
        )
    )
    run_campaign(campaign, tmp_path / "out", pool)
    run_campaign(with_prior, tmp_path / "prior-out", pool)
    frame = read_results(tmp_path / "out").set_index("area")
    assert set(frame["status"]) == {"ok"} and frame["rows"].isna().all()
    assert frame.loc["l.csv", "free_cells"] == 14 and frame.loc["r.csv", "free_cells"] == 12
    primed = read_results(tmp_path / "prior-out").iloc[0]
    for area, prior, got in (
        ("l.csv", None, frame.loc["l.csv", "expected_steps"]),
        ("r.csv", None, frame.loc["r.csv", "expected_steps"]),
        ("l.csv", "prior.csv", primed["expected_steps"]),
    ):
        argv = ["survey", "--area", str(tmp_path / area), "--planners", "probabilistic"]
        argv += ["--trials", "0", "--json", str(tmp_path / "s.json")]
        argv += ["--prior", str(tmp_path / prior)] if prior else []
        assert cli(*argv)[0] == 0
        doc = json.loads((tmp_path / "s.json").read_text())
        assert got == doc["planners"][0]["expected_detection_steps"]
    assert primed["expected_steps"] < frame.loc["l.csv", "expected_steps"]  # mass near the start
    # a changed file is a new case
    before = {c.key for c in campaign.cases()}
    (tmp_path / "r.csv").write_text("1,1,1\n1,1,1\n")
    after = {c.key for c in load_campaign(tmp_path / "campaign.toml").cases()}
    assert len(before & after) == 1


def test_a_pool_whose_workers_die_as_they_start_is_refused_in_one_error(tmp_path):
    # a script without the __main__ guard: each worker imports it again and dies starting a
    # pool of its own; the pool must say so, not restart workers until the stack overflows
    script = tmp_path / "unguarded.py"
    script.write_text(
        "from robosurvey.campaign import LocalPool\n"
        "from robosurvey.campaign.runners import RunnerError\n"
        "try:\n"
        "    LocalPool(1).start()\n"
        "except RunnerError as error:\n"
        "    print('refused:', error)\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0
    assert done.stdout.startswith("refused: the local pool's worker process died")
    assert "__main__" in done.stdout
