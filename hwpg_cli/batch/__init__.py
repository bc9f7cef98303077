"""Batches: many plans or replays, run here or on a cluster, with one summary.

- :mod:`~hwpg_cli.batch.jobs`: the job model (a job, its result row, sweeps);
- :mod:`~hwpg_cli.batch.work`: what a worker does with a job (plan, simulate, both);
- :mod:`~hwpg_cli.batch.run`: the client loop, the same for every engine;
- engines: :mod:`~hwpg_cli.batch.local` (this process, local processes) and
  :mod:`~hwpg_cli.batch.dask_engine` (a Dask cluster; imported only when asked for);
- :mod:`~hwpg_cli.batch.summary`: exit code, table, ``--summary`` file.
"""

from __future__ import annotations

from hwpg_cli.batch.jobs import VERDICTS, Job, JobResult, failed_result, make_jobs, parse_sweep
from hwpg_cli.batch.run import Engine, run_batch
from hwpg_cli.batch.summary import SUMMARY_FIELDS, batch_exit_code, summary_table, summary_text

__all__ = ["VERDICTS", "Job", "JobResult", "failed_result", "make_jobs", "parse_sweep", "Engine", "run_batch",
           "SUMMARY_FIELDS", "batch_exit_code", "summary_table", "summary_text", "make_engine"]


def make_engine(scheduler: str | None, workers: int, n_jobs: int) -> Engine:
    """A Dask cluster when ``scheduler`` is given, else ``workers`` local processes (this one for one job)."""
    if scheduler:
        from hwpg_cli.batch.dask_engine import DaskEngine

        return DaskEngine.connect(scheduler)
    from hwpg_cli.batch.local import ProcessEngine, SerialEngine

    if workers <= 1 or n_jobs <= 1:
        return SerialEngine()
    return ProcessEngine(min(workers, n_jobs))
