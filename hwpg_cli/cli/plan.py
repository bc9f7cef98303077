"""``hwpg plan``: command scripts → HDF5 trajectory files, one or many, in parallel."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from hwpg_cli.cli.batches import BatchRun, batch_options, check_batch_options, run_jobs
from hwpg_cli.errors import OptionError
from hwpg_cli.planning import PlanOptions, plan_one

if TYPE_CHECKING:
    from hwpg_cli.batch.jobs import Job

PLAN_EPILOG = (
    "\b\nExamples:\n"
    "  hwpg plan commands/talos-listing1.txt -o walk.h5\n"
    "  hwpg plan walk.txt --set stepheight=0.05 --set singlesupporttime=0.9\n"
    "  hwpg plan a.txt b.txt c.txt -o plans/ -j 2 --summary plans/summary.json\n"
    "  hwpg plan walk.txt --sweep stepheight=0.03:0.09:0.02 --sweep singlesupporttime=0.7,0.8 -o sweep/\n"
    "\b\nExit codes: 0 success (every job), 1 unexpected error, 2 bad input (script,\n"
    "robot file, option), 3 physically unacceptable plan (unreachable foot, joint\n"
    "limit, or a failed validation check). In a batch: 1 if any job hit an unexpected\n"
    "error, else 2 if any had bad input, else 3 if any was rejected or invalid.\n"
    "\b\nThe file is written when the plan succeeds, and when it fails a validation\n"
    "check (exit 3, so that 'hwpg plot' and 'hwpg validate' show where; --lenient:\n"
    "exit 0; --strict: no file). It is not written on bad input, on a rejected plan\n"
    "or on an error. 'hwpg commands' lists the command language."
)


@click.command(epilog=PLAN_EPILOG)
@click.argument("scripts", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@click.option("-o", "--output", default=None,
              help="Output file, or an existing folder (a path ending in / is always a folder). "
                   "Default: ./<script stem>.h5")
@click.option("-r", "--robot", default=None,
              help="Robot: a built-in name (talos, hrp2-lipm) or a path to a robot .toml file "
                   "[default: the script's :robot, else talos].")
@click.option("-s", "--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="Set a parameter after the script, e.g. --set stepheight=0.05 (repeatable).")
@click.option("--sweep", "sweeps", multiple=True, metavar="NAME=A:B:STEP|NAME=V1,V2",
              help="Plan every value (inclusive range or list); several sweeps make every combination. "
                   "The values go into the file names and the files' parameters.")
@batch_options
@click.option("--simulate", is_flag=True,
              help="Replay each plan in pybullet too (hwpg simulate's defaults); the summary says which stood.")
@click.option("--strict", is_flag=True,
              help="Reject a plan that fails any validation check without writing its file (exit 3).")
@click.option("--lenient", is_flag=True,
              help="Exit 0 even if a validation check fails (the file is written and the summary says FAIL).")
@click.option("--no-validate", is_flag=True, help="Skip the validation checks (no /validation group).")
@click.option("-q", "--quiet", is_flag=True,
              help="Print nothing on success; errors (a failed check too) still go to stderr.")
@click.option("-v", "--verbose", is_flag=True,
              help="Print every validation check, not only the failed ones, and what each cost.")
@click.option("--debug", is_flag=True, hidden=True)
def plan(scripts: tuple[Path, ...], output: str | None, robot: str | None, overrides: tuple[str, ...],
         sweeps: tuple[str, ...], jobs: int | None, fail_fast: bool, keep_going: bool, summary_path: Path | None,
         scheduler: str | None, simulate: bool, strict: bool, lenient: bool, no_validate: bool, quiet: bool,
         verbose: bool, debug: bool) -> None:
    """Plan the walk of each command SCRIPT and write its trajectory file (HDF5).

    The pipeline is jrl-walkgen's: footsteps, ZMP reference, feet, CoM by
    preview control, whole-body posture (waist bound to the CoM, leg IK, arm
    swing), multibody ZMP, second preview stage, corrected posture.
    """
    from hwpg_cli.batch.jobs import make_jobs
    from hwpg_cli.io.output_folders import prepare_output_dir, prepare_output_file

    many = len(scripts) > 1 or bool(sweeps)
    folder = output is not None and (output.endswith(os.sep) or Path(output).is_dir() or many)
    if output is not None and folder:
        prepare_output_dir(Path(output))  # several plans, or a path ending in /: a folder, created if missing
    if summary_path is not None:
        prepare_output_file(summary_path, "--summary")
    check_batch_options(fail_fast, keep_going, summary_path)
    single = Path(output) if output is not None and not folder else None
    outdir = Path(output) if output is not None and folder else None
    if strict and no_validate:
        raise OptionError("--strict needs the validation: drop --no-validate")
    if strict and lenient:
        raise OptionError("--strict and --lenient exclude each other")
    options = PlanOptions(validate=not no_validate, strict=strict, verbose=verbose, lenient=lenient,
                          progress=not quiet)
    if Path("-") in scripts:
        from hwpg_cli.cli.plan_stdin import plan_stdin

        plan_stdin(scripts, sweeps, output, robot, overrides, options, quiet)
        return
    job_list = make_jobs(scripts, outdir, single, overrides, sweeps)
    from hwpg_cli.io.atomic import check_output_path

    for job in job_list:
        check_output_path(prepare_output_file(Path(job.output)), scripts)
    from hwpg_cli.robot.script_robot import robots_of_scripts

    spec, specs = robots_of_scripts([job.script for job in job_list], robot)  # --robot, else each :robot
    if len(job_list) == 1 and summary_path is None and scheduler is None and not simulate:
        first = job_list[0]
        _plan_single(first, specs.get(first.script, spec), options, quiet)
        return
    from hwpg_cli.batch.work import PlanWork, SweepWork, Work

    plan_work = PlanWork(spec, options, specs=specs)
    work: Work = plan_work
    if simulate:
        from hwpg_cli.simulate.replay import ReplayOptions

        work = SweepWork(plan_work, ReplayOptions())
    run_jobs(job_list, work, BatchRun(jobs, scheduler, fail_fast, summary_path, quiet))


def _plan_single(job: Job, spec: Any, options: PlanOptions, quiet: bool) -> None:
    """Plan one job in this process and print its summary (on a failed check too, before the error)."""
    guard: contextlib.AbstractContextManager[None] = contextlib.nullcontext()  # --no-validate: nothing fails
    if options.validate:  # (hwpg_cli.validation costs a --no-validate plan 40 ms of imports)
        from hwpg_cli.validation.verdict import summary_before_failure

        guard = summary_before_failure(quiet, click.echo)
    with guard:
        _, line = plan_one(Path(job.script), Path(job.output), spec, job.overrides, options=options)
    if not quiet:
        click.echo(line)
