"""The engine beyond one machine: the jobs go to the workers of a Dask scheduler (``--scheduler``).

Imported only when a scheduler is named, so that Dask costs nothing otherwise.
The workers need the same hwpg installed; they get every input from the client
and send back the bytes of every output, which the client writes (no shared
file system needed). Dask reruns elsewhere the tasks of a worker that dies; a
task that kills several workers in a row (``distributed.scheduler.allowed-failures``)
ends as that job's error row.
"""

from __future__ import annotations

import logging
import uuid
from collections.abc import Callable, Iterator
from typing import Any

from hwpg_cli.batch.jobs import Job, failed_result
from hwpg_cli.batch.work import Outcome, Task, Work
from hwpg_cli.errors import HwpgError, OptionError

CONNECT_TIMEOUT = 5.0  # [s] to reach the scheduler
WORKER_TIMEOUT = 60.0  # [s] to wait for a first worker
IN_FLIGHT_PER_THREAD = 2  # tasks submitted ahead per worker thread (bounds the inputs held by the cluster)


class SchedulerUnreachable(OptionError):
    """``--scheduler`` names no reachable Dask scheduler (or one without workers): exit 2."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


class DaskEngine:
    """Submits tasks to a Dask cluster through ``client``, a bounded number ahead."""

    def __init__(self, client: Any, address: str):
        self.client, self.address = client, address
        self.pending: dict[Any, tuple[int, Job]] = {}

    @classmethod
    def connect(cls, address: str) -> DaskEngine:
        """Connect to the scheduler at ``address`` and wait for a worker.

        Raises:
            OptionError: (exit 2) Dask is not installed.
            SchedulerUnreachable: (exit 2) no scheduler there, or no worker joined it.
        """
        try:
            from distributed import Client
        except ImportError:
            raise OptionError(f"--scheduler {address}: Dask is not installed (pip install 'hwpg[dask]')") from None
        # The client's own warnings (a worker lost, a connection retried) would interleave with the rows.
        logging.getLogger("distributed").setLevel(logging.ERROR)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise SchedulerUnreachable(f"--scheduler {address}: cannot reach the Dask scheduler "
                                       f"({_first_line(exc)})") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            client.close()
            raise SchedulerUnreachable(f"--scheduler {address}: no worker joined the scheduler within "
                                       f"{WORKER_TIMEOUT:.0f} s ({_first_line(exc)})") from None
        return cls(client, address)

    def _window(self) -> int:
        try:
            threads = sum(self.client.nthreads().values())
        except (OSError, TimeoutError) as exc:
            raise HwpgError(f"--scheduler {self.address}: lost the scheduler ({_first_line(exc)})") from None
        return IN_FLIGHT_PER_THREAD * max(threads, 1)

    def _collect(self, fut: Any, job: Job) -> Outcome:
        try:
            outcome: Outcome = fut.result()
        except Exception as exc:  # noqa: BLE001 - KilledWorker, a worker without hwpg: this job's row
            return Outcome(failed_result(job, exc))
        finally:
            fut.release()
        return outcome

    def run(self, work: Work, tasks: Iterator[tuple[int, Task]],
            stop: Callable[[], bool]) -> Iterator[tuple[int, Outcome]]:
        from distributed import as_completed

        done = as_completed(loop=self.client.loop)
        exhausted = False
        tag = uuid.uuid4().hex[:8]

        def refill() -> None:
            nonlocal exhausted
            window = self._window()
            while not exhausted and not stop() and len(self.pending) < window:
                nxt = next(tasks, None)
                if nxt is None:
                    exhausted = True
                    return
                i, task = nxt
                fut = self.client.submit(work, task, key=f"hwpg-{work.noun}-{tag}-{i}", pure=False, retries=0)
                self.pending[fut] = (i, task.job)
                done.add(fut)

        refill()
        if not self.pending:
            return
        for fut in done:
            i, job = self.pending.pop(fut)
            yield i, self._collect(fut, job)
            if stop():  # fail-fast: what is queued or running is not needed any more
                self._cancel()
                return
            refill()

    def _cancel(self) -> None:
        futures, self.pending = list(self.pending), {}
        if futures:
            self.client.cancel(futures, force=True)

    def close(self, cancel: bool = False) -> None:
        """Cancel what is left (an interrupted or stopped batch) and disconnect."""
        if cancel:
            self._cancel()
        self.client.close(timeout=CONNECT_TIMEOUT)
