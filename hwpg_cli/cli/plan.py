"""``hwpg plan``: command scripts → HDF5 trajectory files, one or many, in parallel."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import click

from hwpg_cli.errors import BatchFailed, OptionError, PlanRejected

PLAN_EPILOG = (
    "\b\nExamples:\n"
    "  hwpg plan commands/talos-listing1.txt -o walk.h5\n"
    "  hwpg plan walk.txt --set stepheight=0.05 --set singlesupporttime=0.9\n"
    "  hwpg plan a.txt b.txt c.txt -o plans/ -j 2 --summary plans/summary.json\n"
    "  hwpg plan walk.txt --sweep stepheight=0.03:0.09:0.02 --sweep singlesupporttime=0.7,0.8 -o sweep/\n"
    "\b\nExit codes: 0 success (every job), 1 unexpected error, 2 bad input (script,\n"
    "robot file, option), 3 physically unacceptable plan (unreachable foot, joint\n"
    "limit). In a batch: 1 if any job hit an unexpected error, else 2 if any had bad\n"
    "input, else 3 if any was rejected. 'hwpg commands' lists the command language."
)


@click.command(epilog=PLAN_EPILOG)
@click.argument("scripts", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@click.option("-o", "--output", default=None,
              help="Output file, or an existing folder (a path ending in / is always a folder). "
                   "Default: ./<script stem>.h5")
@click.option("-r", "--robot", default="talos", show_default=True,
              help="Robot: a built-in name (talos, hrp2-lipm) or a path to a robot .toml file.")
@click.option("-s", "--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="Set a parameter after the script, e.g. --set stepheight=0.05 (repeatable).")
@click.option("--sweep", "sweeps", multiple=True, metavar="NAME=A:B:STEP|NAME=V1,V2",
              help="Plan every value (inclusive range or list); several sweeps make every combination. "
                   "The values go into the file names and the files' parameters.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
              help="Parallel processes for several plans. Default: the number of cores.")
@click.option("--fail-fast", is_flag=True, help="Stop at the first failing plan (default: keep going).")
@click.option("--keep-going", is_flag=True, help="Plan every job even after failures (the default).")
@click.option("--summary", "summary_path", type=click.Path(path_type=Path), default=None,
              help="Write a machine-readable summary of the jobs (.json or .csv).")
@click.option("--strict", is_flag=True,
              help="Reject (exit 3, no file) a plan that fails any validation check.")
@click.option("--no-validate", is_flag=True, help="Skip the validation checks (no /validation group).")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
@click.option("-v", "--verbose", is_flag=True, help="Print every validation check, not only the failed ones.")
@click.option("--debug", is_flag=True, hidden=True)
def plan(scripts: tuple[Path, ...], output: str | None, robot: str, overrides: tuple[str, ...],
         sweeps: tuple[str, ...], jobs: int | None, fail_fast: bool, keep_going: bool, summary_path: Path | None,
         strict: bool, no_validate: bool, quiet: bool, verbose: bool, debug: bool) -> None:
    """Plan the walk of each command SCRIPT and write its trajectory file (HDF5).

    The pipeline is jrl-walkgen's: footsteps, ZMP reference, feet, CoM by
    preview control, whole-body posture (waist bound to the CoM, leg IK, arm
    swing), multibody ZMP, second preview stage, corrected posture.
    """
    from hwpg_cli.batch import make_jobs

    if fail_fast and keep_going:
        raise OptionError("--fail-fast and --keep-going exclude each other")
    if summary_path is not None and summary_path.suffix not in (".json", ".csv"):
        raise OptionError(f"--summary {summary_path}: expected a .json or .csv file name")
    many = len(scripts) > 1 or bool(sweeps)
    folder = output is not None and (output.endswith(os.sep) or Path(output).is_dir())
    if output is not None and (many or output.endswith(os.sep)) and not Path(output).is_dir():
        what = "for several plans" if many else "since a path ending in / names a folder"
        raise OptionError(f"-o {output}: no such folder (expected an existing folder {what})")
    single = Path(output) if output is not None and not folder else None
    outdir = Path(output) if folder else None
    if strict and no_validate:
        raise OptionError("--strict needs the validation: drop --no-validate")
    options = PlanOptions(validate=not no_validate, strict=strict, verbose=verbose)
    job_list = make_jobs(scripts, outdir, single, overrides, sweeps)
    from hwpg_cli.io.atomic import check_output_path

    for job in job_list:
        check_output_path(Path(job.output))
    if summary_path is not None:
        check_output_path(summary_path)
    if len(job_list) == 1 and summary_path is None:
        from hwpg_cli.robot.robot_file import load_robot_spec

        _, line = plan_one(Path(job_list[0].script), Path(job_list[0].output), load_robot_spec(robot),
                           job_list[0].overrides, options=options)
        if not quiet:
            click.echo(line)
        return
    run_many(job_list, robot, jobs or os.cpu_count() or 1, fail_fast, summary_path, quiet, options)


@dataclass(frozen=True)
class PlanOptions:
    """What happens after planning: validation, strictness, verbosity."""

    validate: bool = True
    strict: bool = False
    verbose: bool = False


def run_many(job_list, robot: str, workers: int, fail_fast: bool, summary_path: Path | None, quiet: bool,
             options: PlanOptions) -> None:
    from hwpg_cli.batch import batch_exit_code, run_batch, summary_table, summary_text
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.robot.robot_file import load_robot_spec

    load_robot_spec(robot)  # a bad --robot is one error, not one per job

    def done(r) -> None:
        if r.exit_code:
            click.echo(r.message, err=True)
        elif not quiet:
            click.echo("\n".join((r.message, *r.details)))

    results = run_batch(job_list, robot, min(workers, len(job_list)), fail_fast, done, options)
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
        raise BatchFailed(f"{failed} of {len(job_list)} plans failed{extra}", code)


def plan_one(script: Path, out: Path, spec, overrides: tuple[str, ...], robot=None,
             options: PlanOptions = PlanOptions()):
    """Parse, plan, validate and write one script; return (PlanResult, summary text)."""
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.io.plan_file import plan_contents
    from hwpg_cli.io.trajectory_file import write_trajectory
    from hwpg_cli.language.parser import parse_override, parse_text, read_script
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.plugins import load_plugins

    load_plugins()
    t0 = time.perf_counter()
    name, text = read_script(script)
    state = parse_text(text, name)
    for i, ov in enumerate(overrides, start=1):
        parse_override(ov, i, state)
    gen = PatternGenerator(spec, state, robot)
    result = gen.run()
    attrs, datasets, groups = plan_contents(result, text, Path(name).name)
    report_lines: list[str] = []
    t_check = time.perf_counter()
    if options.validate:
        from hwpg_cli.validation import inputs_from_datasets, run_checks

        report = run_checks(*inputs_from_datasets(datasets, attrs, groups), robot=getattr(result, "robot", None))
        lines = report.summary_lines()
        report_lines = lines if options.verbose else [lines[0]] + [ln for ln in lines[1:] if "FAIL" in ln[:8]]
        if options.strict and not report.passed:
            failed = "; ".join(f"{c.name}: {c.message}" for c in report.failed)
            raise PlanRejected(f"{script}: the plan fails validation (--strict): {failed}")
        datasets.update(report.datasets())
        groups.update(report.group_attrs())
    t_check = time.perf_counter() - t_check
    with atomic_output(out) as tmp:
        write_trajectory(tmp, attrs, datasets, groups)
    elapsed = time.perf_counter() - t0
    line = summary(out, result, elapsed - t_check) + (f", validated in {t_check:.2f} s" if options.validate else "")
    return result, "\n".join([line] + report_lines)


def summary(out: Path, r, elapsed: float) -> str:
    import numpy as np

    duration = r.time[-1]
    parts = [f"{out}: {r.time.shape[0]} samples ({duration:.2f} s), {len(r.plan.steps)} steps, {r.spec.name}, "
             f"{r.algorithm.name}"]
    if r.motion is not None:
        e = np.linalg.norm(r.motion.zmp - r.zmp_reference, axis=1)
        msg = f"multibody ZMP error max {e.max() * 1e3:.1f} mm, RMS {np.sqrt(np.mean(e * e)) * 1e3:.1f} mm"
        if r.motion_stage1 is not None:
            e1 = np.linalg.norm(r.motion_stage1.zmp - r.zmp_reference, axis=1)
            msg += f" (stage 1: max {e1.max() * 1e3:.1f} mm)"
        parts.append(msg)
    parts.append(f"planned and written in {elapsed:.2f} s ({duration / elapsed:.0f}x real time)")
    return "; ".join(parts)
