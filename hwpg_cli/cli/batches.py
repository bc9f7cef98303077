"""What ``hwpg plan`` and ``hwpg simulate`` share for batches: options, and running one to its exit code."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import click

from hwpg_cli.errors import BatchFailed, OptionError

SCHEDULER_ENV = "HWPG_SCHEDULER"


def batch_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """``-j``, ``--fail-fast``/``--keep-going``, ``--summary``, ``--scheduler``."""
    options = [
        click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
                     help="Parallel processes for several jobs. Default: the number of cores."),
        click.option("--fail-fast", is_flag=True, help="Stop at the first failing job (default: keep going)."),
        click.option("--keep-going", is_flag=True, help="Run every job even after failures (the default)."),
        click.option("--summary", "summary_path", type=click.Path(path_type=Path), default=None,
                     help="Write a machine-readable summary of the jobs (.json or .csv)."),
        click.option("--scheduler", envvar=SCHEDULER_ENV, default=None, metavar="tcp://HOST:PORT",
                     help=f"Run the jobs on this Dask scheduler's workers (or set {SCHEDULER_ENV}); "
                          "default: local processes."),
    ]
    for option in reversed(options):
        f = option(f)
    return f


def check_batch_options(fail_fast: bool, keep_going: bool, summary_path: Path | None) -> None:
    """Exit 2 before any work for contradictory flags or a summary name that is neither .json nor .csv."""
    from hwpg_cli.io.atomic import check_output_path

    if fail_fast and keep_going:
        raise OptionError("--fail-fast and --keep-going exclude each other")
    if summary_path is not None:
        if summary_path.suffix not in (".json", ".csv"):
            raise OptionError(f"--summary {summary_path}: expected a .json or .csv file name")
        check_output_path(summary_path)


@dataclass(frozen=True)
class BatchRun:
    """How to run a batch: where (``jobs`` local processes or a ``scheduler``), when to stop, what to print."""

    jobs: int | None = None
    scheduler: str | None = None
    fail_fast: bool = False
    summary_path: Path | None = None
    quiet: bool = False


def run_jobs(job_list: list[Any], work: Any, run: BatchRun) -> None:
    """Run a batch: a line per job as it ends, a progress line on a terminal, the table, the summary file.

    Raises:
        BatchFailed: some jobs failed (the exit code says the worst kind).
    """
    from hwpg_cli.batch import make_engine
    from hwpg_cli.batch.progress import BatchProgress
    from hwpg_cli.batch.run import run_batch
    from hwpg_cli.batch.summary import batch_exit_code, summary_table, summary_text
    from hwpg_cli.io.atomic import atomic_output

    quiet, summary_path = run.quiet, run.summary_path
    engine = make_engine(run.scheduler, run.jobs or os.cpu_count() or 1, len(job_list))

    def done(r: Any) -> None:
        if r.exit_code:
            click.echo(r.message, err=True)
        elif not quiet:
            click.echo("\n".join((r.message, *r.details)))

    progress = BatchProgress.for_terminal(len(job_list), work.noun, quiet)
    results = run_batch(job_list, work, engine, run.fail_fast, done, progress)
    if not quiet:
        click.echo(summary_table(results))
    if summary_path is not None:
        with atomic_output(summary_path) as tmp:
            tmp.write_text(summary_text(results, summary_path.suffix[1:]))
    code = batch_exit_code(results, len(job_list))
    if code:
        failed = sum(1 for r in results if r.exit_code)
        skipped = len(job_list) - len(results)
        extra = f", {skipped} not run (--fail-fast)" if skipped else ""
        raise BatchFailed(f"{failed} of {len(job_list)} {work.noun} failed{extra}", code)
