"""``hwpg plan``: command scripts → HDF5 trajectory files."""

from __future__ import annotations

import time
from pathlib import Path

import click

from hwpg_cli.errors import OptionError

PLAN_EPILOG = (
    "\b\nExamples:\n"
    "  hwpg plan commands/talos-listing1.txt -o walk.h5\n"
    "  hwpg plan walk.txt --set stepheight=0.05 --set singlesupporttime=0.9\n"
    "  hwpg plan a.txt b.txt -o plans/\n"
    "\b\nExit codes: 0 success, 1 unexpected error, 2 bad input (script, robot file,\n"
    "option), 3 physically unacceptable plan (unreachable foot, joint limit).\n"
    "'hwpg commands' lists the command language."
)


@click.command(epilog=PLAN_EPILOG)
@click.argument("scripts", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path), default=None,
              help="Output file (one script) or folder (several). Default: ./<script stem>.h5")
@click.option("-r", "--robot", default="talos", show_default=True,
              help="Robot: a built-in name (talos, hrp2-lipm) or a path to a robot .toml file.")
@click.option("-s", "--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="Set a parameter after the script, e.g. --set stepheight=0.05 (repeatable).")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
@click.option("--debug", is_flag=True, hidden=True)
def plan(scripts: tuple[Path, ...], output: Path | None, robot: str, overrides: tuple[str, ...], quiet: bool,
         debug: bool) -> None:
    """Plan the walk of each command SCRIPT and write its trajectory file (HDF5).

    The pipeline is jrl-walkgen's: footsteps, ZMP reference, feet, CoM by
    preview control, whole-body posture (waist bound to the CoM, leg IK, arm
    swing), multibody ZMP, second preview stage, corrected posture.
    """
    from hwpg_cli.robot.robot_file import load_robot_spec

    outputs = output_paths(scripts, output)
    spec = load_robot_spec(robot)
    built = None
    for script, out in zip(scripts, outputs):
        built = plan_one(script, out, spec, overrides, quiet, built)


def output_paths(scripts: tuple[Path, ...], output: Path | None) -> list[Path]:
    """Where each script's file goes; checked before any work is done."""
    from hwpg_cli.io.atomic import check_output_path

    if output is None:
        outs = [Path(s.stem + ".h5") for s in scripts]
    elif len(scripts) > 1 or output.is_dir() or str(output).endswith("/"):
        if not output.is_dir():
            raise OptionError(f"-o {output}: no such folder (expected an existing folder for several scripts)")
        outs = [output / (s.stem + ".h5") for s in scripts]
    else:
        outs = [output]
    if len(set(outs)) != len(outs):
        raise OptionError("two scripts have the same name stem and would write the same file (use separate runs)")
    for o in outs:
        check_output_path(o)
    return outs


def plan_one(script: Path, out: Path, spec, overrides: tuple[str, ...], quiet: bool, robot=None):
    """Parse, plan and write one script; return the robot for reuse."""
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.io.plan_file import write_plan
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
    with atomic_output(out) as tmp:
        write_plan(result, tmp, text, Path(name).name)
    elapsed = time.perf_counter() - t0
    if not quiet:
        click.echo(summary(out, result, elapsed))
    return gen.robot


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
    parts.append(f"planned in {elapsed:.2f} s ({duration / elapsed:.0f}x real time)")
    return "; ".join(parts)
