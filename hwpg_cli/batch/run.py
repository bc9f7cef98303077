"""The client side of a batch: prepare each job, hand it to an engine, write what comes back.

Engines (:mod:`hwpg_cli.batch.local`, :mod:`hwpg_cli.batch.dask_engine`) only
move tasks to workers and outcomes back; this loop is the same for all of
them, so the files, the rows and the exit code do not depend on the engine.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Protocol

from hwpg_cli.batch.jobs import Job, JobResult, failed_result
from hwpg_cli.batch.progress import BatchProgress
from hwpg_cli.batch.work import Outcome, Task, Work
from hwpg_cli.signals import phase


class Engine(Protocol):
    """Runs tasks somewhere; yields (job index, outcome) as they finish, in any order.

    ``stop()`` turning true (fail-fast) means: submit nothing more, cancel what
    has not started, still yield what was running.
    """

    def run(self, work: Work, tasks: Iterator[tuple[int, Task]],
            stop: Callable[[], bool]) -> Iterator[tuple[int, Outcome]]: ...

    def close(self, cancel: bool = False) -> None: ...


def write_output(job: Job, outcome: Outcome) -> JobResult:
    """Write the job's file atomically (on the client); a write failure turns the row into an error."""
    from hwpg_cli.io.atomic import atomic_output, write_bytes

    if outcome.contents is None:
        return outcome.result
    try:
        with atomic_output(Path(job.output)) as tmp:
            write_bytes(tmp, outcome.contents)
    except Exception as exc:  # noqa: BLE001 - one unwritable file is one failed row
        return failed_result(job, exc, outcome.result.duration, outcome.result.worker)
    return outcome.result


def run_batch(jobs: list[Job], work: Work, engine: Engine, fail_fast: bool,
              on_done: Callable[[JobResult], None], progress: BatchProgress | None = None) -> list[JobResult]:
    """Run ``jobs`` on ``engine``; results in job order (fewer than the jobs after a fail-fast stop)."""
    results: dict[int, JobResult] = {}
    stopped = False

    def finish(i: int, outcome: Outcome) -> None:
        nonlocal stopped
        r = write_output(jobs[i], outcome)
        results[i] = r
        if progress is not None:
            progress.clear()
        on_done(r)
        if progress is not None:
            progress.update(r)
        stopped = stopped or (fail_fast and r.exit_code != 0)
        phase("batch")

    def tasks() -> Iterator[tuple[int, Task]]:
        for i, job in enumerate(jobs):
            if stopped:
                return
            try:
                task = work.prepare(job)
            except Exception as exc:  # noqa: BLE001 - an unreadable input is that job's row
                finish(i, Outcome(failed_result(job, exc)))
                continue
            yield i, task

    if progress is not None:
        progress.draw()  # 0/N at once: the first job may take a while
    try:
        for i, outcome in engine.run(work, tasks(), lambda: stopped):
            finish(i, outcome)
    except BaseException:  # Ctrl-C, SIGTERM: cancel what is left, write nothing more
        engine.close(cancel=True)
        raise
    finally:
        if progress is not None:
            progress.close()
    engine.close()
    return [results[i] for i in sorted(results)]
