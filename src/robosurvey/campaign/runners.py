"""Where a campaign's cases run: an embedded pool of local processes, or a Dask cluster.

A runner only submits chunks of cases and reports which have finished; the campaign engine
(:mod:`robosurvey.campaign.engine`) decides what to run, retries work lost with a worker and
writes the results, the same way for every runner.

- :class:`LocalPool` (the default): ``concurrent.futures.ProcessPoolExecutor`` with one
  process per core, started by a fork server that has robosurvey imported. No server to
  start; a killed worker breaks the pool, which is rebuilt, and the work it held is retried.
- :class:`DaskRunner`: a ``dask.distributed`` client of a ``LocalCluster`` it starts
  (``local[:N]``) or of a running scheduler (``tcp://HOST:PORT``). The scheduler reruns the
  work of a lost worker itself; work that took down several workers in a row comes back as
  ``KilledWorker``. Dask is the optional extra ``robosurvey[dask]``.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Collection, Iterable
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Final, Literal, Protocol

from robosurvey import __version__
from robosurvey.errors import InputError, RobosurveyError

__all__ = [
    "CONNECT_TIMEOUT",
    "DaskRunner",
    "Failure",
    "LocalPool",
    "Runner",
    "RunnerError",
    "TaskFuture",
    "make_runner",
]

CONNECT_TIMEOUT: Final = 3.0
"""Seconds to reach a Dask scheduler (and to see a worker there) before giving up."""

Failure = Literal["lost", "poison", "fatal"]
"""Why a chunk came back without results: ``lost`` with a worker that died while holding it
(run it again), ``poison`` (it killed the workers that ran it: Dask's ``KilledWorker``), or
``fatal`` (the runner cannot go on)."""

_ADDRESS: Final = re.compile(r"^(tcp|tls)://\[?[\w.\-:]+\]?:\d+$")


class RunnerError(RobosurveyError):
    """The runner cannot be started or reached, or stopped working."""


class TaskFuture(Protocol):
    """What the engine needs of a submitted chunk (``concurrent.futures`` and Dask alike)."""

    def result(self, timeout: float | None = None) -> Any: ...

    def cancel(self) -> Any: ...


class Runner(Protocol):
    """Submits work and says when it finishes."""

    description: str

    @property
    def workers(self) -> int:
        """Worker slots: chunks that run at the same time (processes, or Dask workers)."""

    def submit(self, slot: int, fn: Callable[..., Any], *args: Any) -> TaskFuture:
        """Start ``fn(*args)`` on the worker of ``slot`` (``0 <= slot < workers``), or, if
        it is gone, on any."""

    def wait(self, futures: Collection[TaskFuture], timeout: float) -> set[TaskFuture]:
        """The futures among ``futures`` that have finished, waiting up to ``timeout`` [s]
        for the first one."""

    def classify(self, error: BaseException, slot: int) -> Failure:
        """Why a future submitted to ``slot`` raised ``error`` (the chunk's own cases never
        raise)."""

    def close(self) -> None:
        """Stop: cancel what is left, release processes and connections."""


def _fork_context() -> multiprocessing.context.BaseContext:
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["robosurvey.campaign.worker"])
    return context


def _ignore_interrupts() -> None:
    """Pool workers leave Ctrl-C to the process that started them, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalPool:
    """An embedded pool of ``workers`` processes (default: one per core), one slot each.

    Each slot is a one-process ``ProcessPoolExecutor``, so a chunk goes to the process the
    engine chose (the one whose caches hold its neighbours) and a killed process breaks only
    its own slot, which starts a new process for the next chunk. The processes start
    together (:meth:`start`, or at the first chunk) with Ctrl-C held back meanwhile (an
    interrupt while a process starts would leave it half made); they ignore Ctrl-C
    themselves: the campaign stops them.
    """

    def __init__(self, workers: int | None = None) -> None:
        count = workers if workers is not None else (os.cpu_count() or 1)
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise InputError(f"workers must be a positive whole number, got {workers!r}")
        self._executors: list[concurrent.futures.ProcessPoolExecutor | None] = [None] * count
        self.description = f"local pool of {count} process{'es' if count > 1 else ''}"

    @property
    def workers(self) -> int:
        return len(self._executors)

    @property
    def pids(self) -> list[int]:
        """Process ids of the running workers (none before they start)."""
        return [p.pid for p in self._processes() if p.pid is not None]

    def _processes(self, slot: int | None = None) -> list[multiprocessing.process.BaseProcess]:
        # the executors' processes: documented only from Python 3.14 on (terminate_workers),
        # the mapping exists in every version this project supports
        chosen = self._executors if slot is None else [self._executors[slot]]
        return [
            process
            for executor in chosen
            for process in (getattr(executor, "_processes", None) or {}).values()
        ]

    def start(self) -> LocalPool:
        """Start every slot's process now."""
        self._start(range(self.workers))
        return self

    def _start(self, slots: Iterable[int]) -> None:
        missing = [k for k in slots if self._executors[k] is None]
        if not missing:
            return
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            context = _fork_context()
            started = {
                k: concurrent.futures.ProcessPoolExecutor(
                    max_workers=1, mp_context=context, initializer=_ignore_interrupts
                )
                for k in missing
            }
            ready = [e.submit(os.getpid) for e in started.values()]
            concurrent.futures.wait(ready)
            broken = [e for f in ready if (e := f.exception()) is not None]
            if broken:
                for executor in started.values():
                    executor.shutdown(wait=False, cancel_futures=True)
                raise RunnerError(
                    f"the local pool's worker process died as it started ({broken[0]}); a "
                    "script that runs a campaign must start it under "
                    "'if __name__ == \"__main__\":' (its processes import the script again)"
                )
            for k, executor in started.items():
                self._executors[k] = executor
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)

    def submit(self, slot: int, fn: Callable[..., Any], *args: Any) -> TaskFuture:
        slot %= self.workers
        self._start([slot])
        executor = self._executors[slot]
        assert executor is not None
        try:
            return executor.submit(fn, *args)
        except BrokenProcessPool:  # its process died: start a new one
            self._discard(slot)
            return self.submit(slot, fn, *args)

    def wait(self, futures: Collection[TaskFuture], timeout: float) -> set[TaskFuture]:
        done, _ = concurrent.futures.wait(
            futures,  # type: ignore[arg-type]
            timeout=timeout,
            return_when=concurrent.futures.FIRST_COMPLETED,
        )
        return set(done)

    def classify(self, error: BaseException, slot: int) -> Failure:
        return "lost" if isinstance(error, BrokenProcessPool) else "fatal"

    def _discard(self, slot: int) -> None:
        """Stop one slot now: cancel what waits, end its process (a running case too)."""
        processes = self._processes(slot)
        executor, self._executors[slot] = self._executors[slot], None
        if executor is None:
            return
        executor.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join()

    def close(self) -> None:
        for slot in range(self.workers):
            self._discard(slot)


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise RunnerError(
            "--dask needs Dask distributed: pip install 'robosurvey[dask]'"
        ) from None
    return distributed


def _worker_versions() -> str:
    import robosurvey

    return robosurvey.__version__


class DaskRunner:
    """A Dask client: of a ``LocalCluster`` it starts, or of a running scheduler.

    Use :meth:`local` or :meth:`connect`.
    """

    def __init__(self, client: Any, cluster: Any, description: str) -> None:
        self.client = client
        self._cluster = cluster
        self.description = description
        self._distributed = _distributed()
        self._slots: list[str] = []
        self._counted = -math.inf

    @classmethod
    def local(cls, workers: int | None = None) -> DaskRunner:
        """Start a ``LocalCluster`` of ``workers`` single-threaded worker processes."""
        distributed = _distributed()
        from robosurvey.campaign.dask_workers import IgnoreInterrupts

        count = workers if workers is not None else (os.cpu_count() or 1)
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:  # the worker processes start with Ctrl-C ignored (see dask_workers)
            cluster = distributed.LocalCluster(
                n_workers=count,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",  # this machine only
                dashboard_address=":0",  # any free port: never collide with another cluster's
                silence_logs=50,
            )
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        try:
            client = distributed.Client(cluster, set_as_default=False)
            client.register_plugin(IgnoreInterrupts())
        except BaseException:
            cluster.close()
            raise
        return cls(client, cluster, f"Dask LocalCluster of {count} worker processes")

    @classmethod
    def connect(cls, address: str, timeout: float = CONNECT_TIMEOUT) -> DaskRunner:
        """Connect to the scheduler at ``address`` (``tcp://HOST:PORT``).

        Raises
        ------
        RunnerError
            Within ``timeout`` seconds: no scheduler answers, it has no worker, or a worker
            runs another robosurvey version.
        """
        distributed = _distributed()
        try:
            client = distributed.Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as err:
            raise RunnerError(
                f"cannot reach the Dask scheduler at {address} within {timeout:g} s "
                f"({type(err).__name__}); is it running, and is the address right?"
            ) from None
        runner = cls(client, None, f"Dask scheduler at {address}")
        try:
            runner._check_workers(timeout)
        except BaseException:
            runner.close()
            raise
        return runner

    def _check_workers(self, timeout: float) -> None:
        try:
            self.client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise RunnerError(
                f"the {self.description} has no worker (waited {timeout:g} s): start one with "
                f"dask worker {self.client.scheduler.address}"
            ) from None
        try:
            found = self.client.run(_worker_versions)
        except ImportError:
            raise RunnerError(
                f"the workers of the {self.description} cannot import robosurvey: install "
                f"robosurvey {__version__} on every worker"
            ) from None
        other = {w: v for w, v in found.items() if v != __version__}
        if other:
            worker, version = next(iter(other.items()))
            raise RunnerError(
                f"worker {worker} runs robosurvey {version}, this is {__version__}: install "
                "the same version on every worker"
            )

    @property
    def workers(self) -> int:
        """One slot per worker thread (workers listed by address, each as many times as it
        has threads); the scheduler is asked at most every 2 s."""
        now = time.monotonic()
        if now - self._counted >= 2.0:
            info = self.client.scheduler_info().get("workers", {})
            slots = [a for a, w in sorted(info.items()) for _ in range(w.get("nthreads", 1))]
            self._slots, self._counted = slots, now
        return max(1, len(self._slots))

    def submit(self, slot: int, fn: Callable[..., Any], *args: Any) -> TaskFuture:
        # the slot's worker if the scheduler still has it, else any
        where = [self._slots[slot % len(self._slots)]] if self._slots else None
        future: TaskFuture = self.client.submit(
            fn, *args, pure=False, workers=where, allow_other_workers=True
        )
        return future

    def wait(self, futures: Collection[TaskFuture], timeout: float) -> set[TaskFuture]:
        if self.client.status not in ("running", "connecting"):
            raise RunnerError(f"lost the connection to the {self.description}")
        try:
            with self.client.as_current():
                result = self._distributed.wait(
                    list(futures), timeout=timeout, return_when="FIRST_COMPLETED"
                )
        except TimeoutError:
            return set()
        return set(result.done)

    def classify(self, error: BaseException, slot: int) -> Failure:
        if isinstance(error, self._distributed.KilledWorker):
            return "poison"
        return "fatal"

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_runner(dask: str | None, workers: int | None = None) -> Runner:
    """The runner the command line asks for: ``None`` (local pool of ``workers``),
    ``local`` or ``local:N`` (a Dask LocalCluster), or ``tcp://HOST:PORT``.

    Raises
    ------
    InputError
        Any other form.
    RunnerError
        Dask is not installed, or the scheduler cannot be reached.
    """
    if dask is None:
        return LocalPool(workers).start()
    match = re.fullmatch(r"local(?::(\d+))?", dask)
    if match:
        count = int(match.group(1)) if match.group(1) else workers
        if count is not None and count < 1:
            raise InputError(f"--dask local:N needs N >= 1, got {dask!r}")
        return DaskRunner.local(count)
    if _ADDRESS.match(dask):
        return DaskRunner.connect(dask)
    raise InputError(f"--dask must be local, local:N or tcp://HOST:PORT, got {dask!r}")
