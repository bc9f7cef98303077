"""``hwpg simulate``: replay a trajectory file in pybullet and judge balance."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import click

from hwpg_cli.cli.batches import BatchRun, batch_options, check_batch_options, run_jobs
from hwpg_cli.cli.options import FINITE
from hwpg_cli.errors import OptionError
from hwpg_cli.simulate.frames import parse_size
from hwpg_cli.simulate.replay import FEET_MODELS, ReplayOptions

if TYPE_CHECKING:
    from hwpg_cli.simulate.run import Pictures

EPILOG = (
    "\b\nExit codes: 0 the robot stood, 3 it fell (the /simulation group is written\n"
    "either way), 2 bad input (not a trajectory, a point-mass plan, a bad option).\n"
    "\b\nFall: the base more than 20 % of its initial height below the plan, or the\n"
    "trunk tilted more than 30 deg from the planned base orientation.\n"
    "See docs/simulate.md for the /simulation group."
)


@click.command("simulate", epilog=EPILOG, context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("trajectories", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path),
              help="Write a copy of TRAJECTORY with the /simulation group here (default: add the group to "
                   "TRAJECTORY itself, atomically); with several files, an existing folder for the copies.")
@click.option("--gui", is_flag=True, help="Open the pybullet window (paced to real time).")
@click.option("--frames", "frames_dir", type=click.Path(path_type=Path, file_okay=False),
              help="Render frames headless (TinyRenderer) into this folder as frame_00000.png ...")
@click.option("--gif", type=click.Path(path_type=Path, dir_okay=False), help="Render an animated GIF headless.")
@click.option("--every", type=click.IntRange(min=1), default=None,
              help="Render every k-th plan sample [default: 25 frames per simulated second].")
@click.option("--size", default="320x240", show_default=True, help="Frame size WIDTHxHEIGHT [px].")
@click.option("--settle", type=FINITE, default=0.5, show_default=True,
              help="Time standing at the first configuration before the plan starts [s].")
@click.option("--friction", type=FINITE, default=1.0, show_default=True, help="Sole-ground friction coefficient.")
@click.option("--dt", type=FINITE, default=0.002, show_default=True, help="Simulation step [s].")
@click.option("--kp", type=FINITE, default=0.1, show_default=True,
              help="Joint motor position gain (pybullet positionGain: fraction of the error removed per step).")
@click.option("--kd", type=FINITE, default=1.0, show_default=True, help="Joint motor velocity gain (pybullet).")
@click.option("--solver-iterations", type=click.IntRange(min=1), default=20, show_default=True,
              help="Iterations of bullet's constraint solver per step (a robot file's [replay] table may set "
                   "it, and --kp, --kd, --dt, --still-joints, when they are not given).")
@click.option("--feet", type=click.Choice(FEET_MODELS), default="box", show_default=True,
              help="Foot collision model: the robot file's sole rectangle (box) or the URDF's meshes.")
@click.option("--still-joints", type=click.Choice(("weld", "motor")), default="weld", show_default=True,
              help="Joints outside the legs that the plan does not move: welded at their position, or each "
                   "held by its motor (slower).")
@batch_options
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors (the exit code carries the verdict).")
def simulate(trajectories: tuple[Path, ...], output: Path | None, gui: bool, frames_dir: Path | None,
             gif: Path | None, every: int | None, size: str, settle: float, friction: float, dt: float, kp: float,
             kd: float, solver_iterations: int, feet: str, still_joints: str, jobs: int | None, fail_fast: bool,
             keep_going: bool, summary_path: Path | None, scheduler: str | None, quiet: bool) -> None:
    """Replay each TRAJECTORY (written by 'hwpg plan'; a folder: its .h5 files) in pybullet: does the robot stand?

    The robot (URDF from example-robot-data, named by the robot file stored in
    the trajectory) is placed at the first configuration with its soles on the
    ground, settles, then tracks /joints/q with joint position control at a
    2 ms step, bounded by the URDF's effort limits. The result table goes to
    stdout; the measurements go to the /simulation group.
    """
    from hwpg_cli.io.output_folders import prepare_output_dir, prepare_output_file
    from hwpg_cli.simulate.run import Pictures, simulate_file

    several = len(trajectories) > 1 or any(t.is_dir() for t in trajectories)
    if output is not None:  # several files: -o is their folder (created), as in hwpg plan
        (prepare_output_dir if several or str(output).endswith(os.sep) else prepare_output_file)(output)
    if gif is not None:
        prepare_output_file(gif, "--gif")
    if frames_dir is not None:
        prepare_output_dir(frames_dir, "--frames")

    ctx = click.get_current_context()
    defaults = tuple(k for k in ("kp", "kd", "solver_iterations", "dt", "still_joints")
                     if ctx.get_parameter_source(k) is click.core.ParameterSource.DEFAULT)
    options = ReplayOptions(dt=dt, friction=friction, settle=settle, kp=kp, kd=kd,
                            solver_iterations=solver_iterations, feet=feet, gui=gui, robot_may_set=defaults,
                            weld_still=still_joints == "weld")
    pictures = Pictures(frames_dir=frames_dir, gif=gif, every=every, size=parse_size(size))
    check_batch_options(fail_fast, keep_going, summary_path)
    single = not several
    if single and summary_path is None and scheduler is None:
        simulate_file(trajectories[0], output, options, pictures, quiet=quiet, echo=click.echo)
        return
    simulate_batch(trajectories, output, options, pictures, single,
                   BatchRun(jobs, scheduler, fail_fast, summary_path, quiet))


def simulate_batch(trajectories: tuple[Path, ...], output: Path | None, options: ReplayOptions, pictures: Pictures,
                   single: bool, run: BatchRun) -> None:
    """Several files (or a summary, or a cluster): one replay job each, headless, into -o's folder or in place."""
    from hwpg_cli.batch.jobs import Job, simulation_jobs
    from hwpg_cli.batch.work import SimulateWork
    from hwpg_cli.io.atomic import check_output_path

    if options.gui or pictures.wanted:
        raise OptionError("--gui, --frames and --gif replay one file: drop them for a batch (or --summary, "
                          "--scheduler)")
    if single and output is not None and not output.is_dir():
        job_list = [Job(str(trajectories[0]), str(output))]
    else:
        if output is not None and not output.is_dir():
            raise OptionError(f"-o {output}: no such folder (expected an existing folder for several files)")
        job_list = simulation_jobs(trajectories, output)
    for job in job_list:
        check_output_path(Path(job.output))
    run_jobs(job_list, SimulateWork(options), run)
