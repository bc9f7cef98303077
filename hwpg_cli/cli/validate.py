"""``hwpg validate``: re-run the plan checks on trajectory files and store the report in them."""

from __future__ import annotations

from pathlib import Path

import click

from hwpg_cli.errors import PlanRejected

VALIDATE_EPILOG = (
    "\b\nChecks (docs/validate.md):\n"
    "  zmp_support       multibody ZMP (point mass: ZMP reference) inside the support polygon\n"
    "  joint_limits      joint positions within /joints/limits (a joint on its limit passes)\n"
    "  joint_velocities  joint velocities within the velocity limits\n"
    "  stance_sliding    a sole in contact stays still\n"
    "  foot_clearance    no sole corner below the ground\n"
    "  feet_tracking     forward kinematics of /joints/q puts the soles on /feet\n"
    "  leg_reach         hip-ankle distance within the leg length\n"
    "  self_collision    leg collision pairs of the model (SRDF-disabled pairs removed)\n"
    "\b\nExit codes: 0 checked (even if a check failed, unless --strict), 2 bad file or\n"
    "option, 3 a check failed with --strict, 1 unexpected error."
)


@click.command(epilog=VALIDATE_EPILOG)
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@click.option("--strict", is_flag=True, help="Exit 3 if any check fails.")
@click.option("--no-write", is_flag=True, help="Do not store the report in the file's /validation group.")
@click.option("--collision-stride", type=click.IntRange(min=1), default=5, show_default=True,
              help="1: check every leg collision pair at every sample; otherwise conservative advancement "
                   "(the same collisions and minimum, far fewer distances).")
@click.option("--no-collision", is_flag=True, help="Skip the self-collision check (the slowest).")
@click.option("-v", "--verbose", is_flag=True, help="Print every check, not only the failed ones, and what each cost.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success (with --strict the exit code says it all).")
@click.option("--debug", is_flag=True, hidden=True)
def validate(files: tuple[Path, ...], strict: bool, no_write: bool, collision_stride: int, no_collision: bool,
             verbose: bool, quiet: bool, debug: bool) -> None:
    """Check trajectory FILES: ZMP support, joint limits, feet, reach, self-collision.

    Prints a summary per file and (unless --no-write) replaces the file's
    /validation group with the report, atomically (a copy is written, then
    renamed onto the file).
    """
    from hwpg_cli.io.atomic import check_output_path
    from hwpg_cli.validation import Thresholds, store_report, validate_file

    thresholds = Thresholds(collision_stride=0 if no_collision else collision_stride)
    for path in files if not no_write else ():
        if path.is_file():  # (a missing or special file is reported by the reader)
            check_output_path(path, instead="check it with --no-write, or validate a copy")
    failed = []
    for path in files:
        report = validate_file(path, write=False, thresholds=thresholds)
        lines = report.summary_lines(timings=verbose)
        if not verbose:  # as hwpg plan: the verdict and the failed checks
            lines = [lines[0]] + [ln for ln in lines[1:] if "FAIL" in ln[:8]]
        prefix = f"{path}: " if len(files) > 1 else ""
        if not quiet:
            click.echo(prefix + lines[0])
            for line in lines[1:]:
                click.echo(line)
        if not no_write:
            store_report(path, report)  # after the summary: a read-only file still gets checked
            if not quiet:
                click.echo(f"  report written to {path}:/validation")
        if not report.passed:
            failed.append((path, report))
    if strict and failed:
        names = "; ".join(f"{p}: {', '.join(c.name for c in r.failed)}" for p, r in failed)
        raise PlanRejected(f"validation failed (--strict): {names}")
