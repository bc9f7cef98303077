"""Engines on this machine: in this process (one job or ``-j 1``), or a pool of worker processes."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from hwpg_cli.batch.jobs import Job, failed_result
from hwpg_cli.batch.work import Outcome, Task, Work


class SerialEngine:
    """Every job in this process, one after the other."""

    def run(self, work: Work, tasks: Iterator[tuple[int, Task]],
            stop: Callable[[], bool]) -> Iterator[tuple[int, Outcome]]:
        for i, task in tasks:
            yield i, work(task)
            if stop():
                return

    def close(self, cancel: bool = False) -> None:
        pass


def _worker_init(parent_pid: int) -> None:
    # SIGINT is the parent's (it cancels the batch); SIGTERM or the parent's death ends a worker cleanly.
    from hwpg_cli.signals import init_worker

    init_worker(parent_pid)
    from hwpg_cli.plugins import load_plugins

    load_plugins()


def _collect(fut: Future, job: Job) -> Outcome:
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - a dead worker process is this job's error row
        return Outcome(failed_result(job, exc))


class ProcessEngine:
    """``workers`` local processes; at most two tasks per worker in flight (inputs stay bounded)."""

    def __init__(self, workers: int):
        self.workers = workers
        self.pool: ProcessPoolExecutor | None = None

    def run(self, work: Work, tasks: Iterator[tuple[int, Task]],
            stop: Callable[[], bool]) -> Iterator[tuple[int, Outcome]]:
        self.pool = pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_worker_init,
                                                  initargs=(os.getpid(),))
        pending: dict[Future, tuple[int, Job]] = {}
        exhausted = False
        while True:
            while not exhausted and not stop() and len(pending) < 2 * self.workers:
                nxt = next(tasks, None)
                if nxt is None:
                    exhausted = True
                    break
                pending[pool.submit(work, nxt[1])] = (nxt[0], nxt[1].job)
            if not pending:
                return
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i, job = pending.pop(fut)
                yield i, _collect(fut, job)
            if stop():
                for fut in pending:
                    fut.cancel()
                for fut, (i, job) in list(pending.items()):
                    if not fut.cancelled():
                        yield i, _collect(fut, job)
                return

    def close(self, cancel: bool = False) -> None:
        """Stop the pool; with ``cancel`` (an interrupted batch) its running processes are terminated."""
        pool, self.pool = self.pool, None
        if pool is None:
            return
        if not cancel:
            pool.shutdown(wait=True)
            return
        from hwpg_cli.signals import stop_workers

        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        stop_workers(procs)
