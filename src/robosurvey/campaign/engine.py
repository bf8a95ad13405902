"""Running a campaign: skip what is stored, run the rest in chunks, store rows as they come.

The engine is the same for every runner:

1. The cases already stored in the folder (by key) are skipped.
2. The rest are split into one contiguous block per worker, which it works through from the
   front (so each worker's caches serve its neighbouring cases) until it is empty and the
   worker takes from the back of the largest other block. Blocks are cut into chunks sized
   from the measured time per case (about :data:`CHUNK_SECONDS` of work each, never more
   than a quarter of what is left per worker, so the last chunks finish together), and at
   most two chunks per worker are in flight.
3. Finished rows are written as a new Parquet file every :data:`FLUSH_SECONDS` or
   :data:`BATCH_ROWS` rows, and on Ctrl-C before the run stops: an interrupted or crashed
   run loses only unfinished cases (and, after a hard kill, at most the last few seconds).
4. A case that raises is stored as ``failed`` with its error. Work lost with a worker is run
   again: once as it was, then on its own, then case by case; a case that takes down the
   worker running it alone is stored as ``failed``. A row whose key is already stored is
   dropped, so every case is stored once.
"""

from __future__ import annotations

import collections
import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

from robosurvey import __version__
from robosurvey.campaign.budgets import check_cases
from robosurvey.campaign.runners import Failure, Runner, RunnerError, TaskFuture
from robosurvey.campaign.spec import Campaign, Case
from robosurvey.campaign.store import ResultWriter, check_folder, open_store
from robosurvey.campaign.worker import WorkItem, run_cases, versions

__all__ = [
    "BATCH_ROWS",
    "CHUNK_SECONDS",
    "FLUSH_SECONDS",
    "CampaignRun",
    "Progress",
    "run_campaign",
]

CHUNK_SECONDS: Final = 0.25
"""Work per chunk the engine aims for [s]: long enough that sending it costs little."""
MAX_CHUNK: Final = 256
"""Cases per chunk at most."""
FLUSH_SECONDS: Final = 5.0
"""Finished rows wait at most this long [s] before they are written."""
BATCH_ROWS: Final = 2000
"""Rows per Parquet file at most."""
_POLL: Final = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class Progress:
    """Where a run stands: ``done`` and ``failed`` count this run's cases."""

    total: int
    skipped: int
    done: int
    failed: int
    elapsed: float

    @property
    def remaining(self) -> int:
        """Cases neither stored before nor finished by this run."""
        return self.total - self.skipped - self.done

    @property
    def eta(self) -> float | None:
        """Estimated seconds left at this run's pace so far (None before the first case)."""
        if self.done == 0:
            return None
        return self.elapsed / self.done * self.remaining


@dataclass(frozen=True, slots=True, kw_only=True)
class CampaignRun:
    """What a run did: its last :class:`Progress`, the files it wrote, where it ran."""

    folder: Path
    progress: Progress
    files: tuple[Path, ...]
    runner: str


@dataclass(slots=True)
class _Chunk:
    cases: list[Case]
    strikes: int = 0
    alone: bool = False


@dataclass(slots=True)
class _State:
    """The engine's bookkeeping during one run."""

    campaign: Campaign
    writer: ResultWriter
    stored: set[str]
    total: int
    skipped: int
    started: float = field(default_factory=time.perf_counter)
    buffer: list[dict[str, Any]] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    last_flush: float = field(default_factory=time.perf_counter)
    done: int = 0
    failed: int = 0
    case_seconds: float = 0.0

    def progress(self) -> Progress:
        return Progress(
            total=self.total,
            skipped=self.skipped,
            done=self.done,
            failed=self.failed,
            elapsed=time.perf_counter() - self.started,
        )

    def add(self, chunk: _Chunk, rows: Sequence[dict[str, Any]]) -> None:
        for case, row in zip(chunk.cases, rows, strict=True):
            if case.key in self.stored:
                continue
            self.stored.add(case.key)
            self.buffer.append(
                {**row, **self.campaign.column_values(case), "key": case.key, "seed": case.seed}
            )
            self.done += 1
            self.failed += row["status"] != "ok"
            self.case_seconds += row["seconds"] or 0.0

    def fail(self, case: Case, error: str) -> None:
        row = {
            "status": "failed",
            "error": error,
            **dict.fromkeys(self.campaign.study.metrics),
            "seconds": None,
            "worker": None,
            **versions(),
        }
        self.add(_Chunk([case]), [row])

    def flush(self, *, force: bool = False) -> None:
        due = time.perf_counter() - self.last_flush >= FLUSH_SECONDS
        if self.buffer and (force or due or len(self.buffer) >= BATCH_ROWS):
            path = self.writer.write(self.buffer)
            if path is not None:
                self.files.append(path)
            self.buffer = []
            self.last_flush = time.perf_counter()


def _chunk_size(state: _State, left: int, workers: int) -> int:
    if state.done < 2 * workers or state.case_seconds <= 0:
        return 1
    per_case = state.case_seconds / state.done
    by_time = max(1, int(CHUNK_SECONDS / per_case))
    by_balance = max(1, left // (4 * workers))
    return min(MAX_CHUNK, by_time, by_balance)


def _items(chunk: _Chunk) -> list[WorkItem]:
    return [(c.key, c.seed, dict(c.params)) for c in chunk.cases]


def run_campaign(
    campaign: Campaign,
    folder: str | Path,
    runner: Runner,
    *,
    progress: Callable[[Progress], None] | None = None,
) -> CampaignRun:
    """Run every case of ``campaign`` not yet stored in ``folder`` on ``runner``.

    Parameters
    ----------
    campaign
        The checked campaign (its size already accepted: :meth:`Campaign.check_size`).
    folder
        Its results folder (see :mod:`robosurvey.campaign.store`).
    runner
        Where cases run; the caller closes it.
    progress
        Called after each finished chunk (and once at the start) with the run's
        :class:`Progress`; an exception it raises (KeyboardInterrupt too) stops the run
        after the finished rows are written.

    Raises
    ------
    StoreError
        ``folder`` holds another campaign or is in use; nothing in it changed.
    RunnerError
        The runner stopped working; the rows finished until then are stored.
    ResourceError
        A case is too big for a worker like this machine
        (:func:`~robosurvey.campaign.budgets.check_cases`); nothing ran.
    """
    folder = Path(folder)
    check_cases(campaign)
    check_folder(folder, campaign)
    cases = campaign.cases()
    with open_store(folder, campaign) as writer:
        stored = set(writer.stored())
        todo = [c for c in cases if c.key not in stored]
        state = _State(
            campaign=campaign,
            writer=writer,
            stored=stored,
            total=len(cases),
            skipped=len(cases) - len(todo),
        )
        try:
            _drive(state, todo, runner, progress)
        finally:
            state.flush(force=True)
        return CampaignRun(
            folder=folder,
            progress=state.progress(),
            files=tuple(state.files),
            runner=runner.description,
        )


class _Blocks:
    """The cases left to run, in one contiguous block per worker slot.

    A slot takes its chunks from the front of its own block: neighbouring cases share most
    of their parameters (the last axis varies fastest), so what a worker computed once (the
    exact model's geometry for an object, a planner's tables) serves its next cases, instead
    of every worker computing everything. A slot whose block is empty takes from the back of
    the largest block (work stealing), so the slots still finish together.
    """

    def __init__(self, cases: list[Case], slots: int) -> None:
        bounds = [round(k * len(cases) / slots) for k in range(slots + 1)]
        self.blocks = [collections.deque(cases[a:b]) for a, b in itertools.pairwise(bounds)]

    def __len__(self) -> int:
        return sum(len(b) for b in self.blocks)

    def take(self, slot: int, size: int) -> list[Case]:
        """Up to ``size`` cases for ``slot``: its own next ones, else stolen ones."""
        own = self.blocks[slot % len(self.blocks)]
        if own:
            return [own.popleft() for _ in range(min(size, len(own)))]
        largest = max(self.blocks, key=len)
        stolen = [largest.pop() for _ in range(min(size, len(largest)))]
        return stolen[::-1]


def _drive(
    state: _State,
    todo: list[Case],
    runner: Runner,
    progress: Callable[[Progress], None] | None,
) -> None:
    study = state.campaign.study.name
    blocks = _Blocks(todo, runner.workers)
    retry: collections.deque[_Chunk] = collections.deque()
    alone: collections.deque[_Chunk] = collections.deque()
    pending: dict[TaskFuture, tuple[_Chunk, int]] = {}

    def submit(chunk: _Chunk, slot: int) -> None:
        future = runner.submit(slot, run_cases, study, _items(chunk), __version__)
        pending[future] = (chunk, slot)

    if progress is not None:
        progress(state.progress())
    try:
        while blocks or retry or alone or pending:
            workers = runner.workers
            if alone and not pending:
                submit(alone.popleft(), 0)
            busy = collections.Counter(slot for _, slot in pending.values())
            for slot in range(workers):
                while busy[slot] < 2 and not any(c.alone for c, _ in pending.values()):
                    if retry:
                        chunk = retry.popleft()
                    elif blocks:
                        size = _chunk_size(state, len(blocks), workers)
                        chunk = _Chunk(blocks.take(slot, size))
                    else:
                        break
                    submit(chunk, slot)
                    busy[slot] += 1
            for future in runner.wait(pending.keys(), _POLL):
                chunk, slot = pending.pop(future)
                try:
                    rows = future.result()
                except Exception as err:
                    _failed_chunk(
                        state, chunk, err, runner.classify(err, slot), runner, retry, alone
                    )
                    continue
                state.add(chunk, rows)
                if progress is not None:
                    progress(state.progress())
            state.flush()
    finally:
        for future in pending:
            future.cancel()


def _failed_chunk(
    state: _State,
    chunk: _Chunk,
    error: Exception,
    kind: Failure,
    runner: Runner,
    retry: collections.deque[_Chunk],
    alone: collections.deque[_Chunk],
) -> None:
    """Decide what to do with a chunk that came back without rows."""
    if kind == "fatal":
        raise RunnerError(f"the {runner.description} failed: {type(error).__name__}: {error}")
    if kind == "lost" and not chunk.alone:
        chunk.strikes += 1
        if chunk.strikes == 1:
            retry.append(chunk)
        else:
            alone.append(_Chunk(chunk.cases, chunk.strikes, alone=True))
        return
    # it took down the worker running it alone (or several workers, for Dask)
    if len(chunk.cases) > 1:
        target = alone if kind == "lost" else retry
        target.extend(_Chunk([c], chunk.strikes, alone=kind == "lost") for c in chunk.cases)
        return
    what = "Dask's KilledWorker" if kind == "poison" else "it alone"
    state.fail(
        chunk.cases[0],
        f"WorkerDied: the worker process running this case died ({what}): "
        f"{type(error).__name__}: {error}",
    )
