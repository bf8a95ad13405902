"""Campaigns on a real Dask LocalCluster (two worker processes): the local pool's numbers,
a worker killed mid-campaign, a scheduler reached by address, and one that cannot be."""

import os
import signal
import socket
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from robosurvey.campaign import DaskRunner, LocalPool, read_results, run_campaign
from robosurvey.campaign.engine import Progress
from robosurvey.campaign.runners import RunnerError, make_runner
from robosurvey.campaign.spec import parse_campaign

distributed = pytest.importorskip("distributed")  # a test extra: installed by `make test`

TEXT = """
[campaign]
study = "survey"
[fixed]
trials = 100
[axes]
rows = { from = 3, to = 6 }
cols = { from = 3, to = 6 }
planner = ["lawnmower", "floodfill"]
"""
"""32 cases with a seeded Monte Carlo each."""


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=["seconds", "worker"]).sort_values("key", ignore_index=True)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return parse_campaign(TEXT, folder=tmp_path_factory.mktemp("c"), default_name="dask-test")


@pytest.fixture(scope="module")
def local_result(campaign, tmp_path_factory):
    folder = tmp_path_factory.mktemp("local") / "out"
    pool = LocalPool(2)
    try:
        run_campaign(campaign, folder, pool)
    finally:
        pool.close()
    return read_results(folder)


@pytest.fixture(scope="module")
def cluster():
    runner = DaskRunner.local(2)
    yield runner
    runner.close()


def test_a_local_cluster_gives_the_local_pools_numbers(campaign, local_result, cluster, tmp_path):
    run = run_campaign(campaign, tmp_path / "out", cluster)
    assert run.progress.done == 32 and run.progress.failed == 0
    frame = read_results(tmp_path / "out")
    assert frame["worker"].nunique() == 2  # both workers ran cases
    pd.testing.assert_frame_equal(comparable(frame), comparable(local_result))


def test_a_worker_killed_mid_campaign_loses_nothing(campaign, local_result, cluster, tmp_path):
    pids = cluster.client.run(os.getpid)
    killed: list[int] = []

    def kill_one(p: Progress) -> None:
        if p.done >= 6 and not killed:
            victim = next(iter(pids.values()))
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    run = run_campaign(campaign, tmp_path / "out", cluster, progress=kill_one)
    assert killed and run.progress.done == 32 and run.progress.failed == 0
    frame = read_results(tmp_path / "out")
    assert frame["key"].is_unique  # every case stored exactly once
    pd.testing.assert_frame_equal(comparable(frame), comparable(local_result))
    cluster.client.wait_for_workers(2, timeout=30)  # the nanny restarts the worker


def test_a_running_scheduler_is_reached_by_its_address(campaign, local_result, cluster, tmp_path):
    address = cluster.client.scheduler.address
    assert address.startswith("tcp://")
    runner = make_runner(address)
    try:
        assert runner.workers == 2
        run_campaign(campaign, tmp_path / "out", runner)
    finally:
        runner.close()
    pd.testing.assert_frame_equal(
        comparable(read_results(tmp_path / "out")), comparable(local_result)
    )


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_an_unreachable_scheduler_is_refused_within_seconds():
    address = f"tcp://127.0.0.1:{free_port()}"
    started = time.monotonic()
    with pytest.raises(RunnerError, match=f"cannot reach the Dask scheduler at {address}"):
        DaskRunner.connect(address, timeout=2)
    assert time.monotonic() - started < 10


def test_a_scheduler_without_workers_is_refused():
    empty = distributed.LocalCluster(
        n_workers=0, processes=True, host="127.0.0.1", dashboard_address=":0"
    )
    try:
        with pytest.raises(RunnerError, match="has no worker"):
            DaskRunner.connect(empty.scheduler_address, timeout=1)
    finally:
        empty.close()


@pytest.mark.parametrize("text", ["locale", "local:0", "tcp://host", "http://h:1", "8786"])
def test_other_dask_forms_are_refused(text):
    with pytest.raises(ValueError, match="--dask"):
        make_runner(text)


def test_nothing_runs_after_a_refused_scheduler(tmp_path: Path):
    # the CLI checks the scheduler before it creates the results folder
    from robosurvey.cli import main

    (tmp_path / "c.toml").write_text(TEXT)
    address = f"tcp://127.0.0.1:{free_port()}"
    status = main(
        [
            "campaign",
            "run",
            str(tmp_path / "c.toml"),
            "--out",
            str(tmp_path / "out"),
            "--dask",
            address,
        ]
    )
    assert status == 2 and not (tmp_path / "out").exists()


def test_without_dask_installed_the_message_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(RunnerError, match=r"pip install 'robosurvey\[dask\]'"):
        make_runner("local:2")
