"""Batches: many plans or replays, run here or on a cluster, with one summary.

- :mod:`~hwpg_cli.batch.jobs`: the job model (a job, its result row, sweeps);
- :mod:`~hwpg_cli.batch.work`: what a worker does with a job (plan, simulate, both);
- :mod:`~hwpg_cli.batch.run`: the client loop, the same for every engine;
- engines: :mod:`~hwpg_cli.batch.local` (this process, local processes) and
  :mod:`~hwpg_cli.batch.dask_engine` (a Dask cluster; imported only when asked for);
- :mod:`~hwpg_cli.batch.summary`: exit code, table, ``--summary`` file.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hwpg_cli.batch.jobs import VERDICTS, Job, JobResult, failed_result, make_jobs, parse_sweep

if TYPE_CHECKING:
    from hwpg_cli.batch.run import Engine

# The client loop and the summary are imported from their modules, not here: one ``hwpg plan``
# needs the job model only (the others cost it 10 ms of imports).
__all__ = ["VERDICTS", "Job", "JobResult", "failed_result", "make_jobs", "parse_sweep", "make_engine"]


def make_engine(scheduler: str | None, workers: int, n_jobs: int) -> Engine:
    """A Dask cluster when ``scheduler`` is given, else ``workers`` local processes (this one for one job)."""
    if scheduler:
        from hwpg_cli.batch.dask_engine import DaskEngine

        return DaskEngine.connect(scheduler)
    from hwpg_cli.batch.local import ProcessEngine, SerialEngine

    if workers <= 1 or n_jobs <= 1:
        return SerialEngine()
    return ProcessEngine(min(workers, n_jobs))
