"""``hwpg view``: the planned motion in 3D, one self-contained HTML page."""

from __future__ import annotations

from pathlib import Path

import click

EPILOG = (
    "\b\nThe page (meshcat's viewer, inlined: it opens offline) plays the plan at once:\n"
    "the robot's meshes, ground, footprints, the support polygon, CoM and ZMP traces\n"
    "(reference and multibody), a step-over obstacle, a simulation's measured base.\n"
    "Play/pause, time slider, speed and a following camera at the bottom. docs/view.md.\n"
    "\b\nExit codes: 0 written, 1 meshcat missing, 2 bad input (not an hwpg trajectory,\n"
    "robot model not loadable, bad option): nothing is written."
)


@click.command("view", epilog=EPILOG, context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("trajectory", type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path, dir_okay=False),
              help="The HTML file [default: <stem>.html beside TRAJECTORY]; missing folders are created.")
@click.option("--fps", type=click.FloatRange(1, 200), default=30, show_default=True,
              help="Animation frames per second of plan time (the player interpolates between).")
@click.option("--max-frames", type=click.IntRange(2, 10**6), default=6000, show_default=True,
              help="At most this many frames: a long walk gets a lower frame rate, the page stays small.")
@click.option("--detail", type=click.Choice(("full", "medium", "low")), default="full", show_default=True,
              help="Mesh detail: the URDF's meshes, or simplified by vertex clustering (4 mm, 10 mm cells).")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
@click.option("-v", "--verbose", is_flag=True, help="Also print frames, triangles and notes.")
def view(trajectory: Path, output: Path | None, fps: float, max_frames: int, detail: str, quiet: bool,
         verbose: bool) -> None:
    """Write an HTML page that plays TRAJECTORY (an HDF5 file of 'hwpg plan') in 3D."""
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.io.output_folders import prepare_output_file
    from hwpg_cli.view.build import ViewOptions, build_view
    from hwpg_cli.view.data import load_view_data

    target = output if output is not None else trajectory.with_suffix(".html")
    data = load_view_data(trajectory)
    prepare_output_file(target)
    page = build_view(data, ViewOptions(fps=fps, max_frames=max_frames, detail=detail))
    with atomic_output(target) as tmp:
        tmp.write_text(page.html, encoding="utf-8")
    if not quiet:
        size = target.stat().st_size / 1e6
        click.echo(f"{target}: {size:.1f} MB, {data.script_name} on {data.robot}, "
                   f"{data.time[-1]:.2f} s at {page.fps:.3g} fps")
        if verbose:
            click.echo(f"  {page.frames} frames, {page.triangles} triangles (--detail {detail})")
            for note in page.notes:
                click.echo(f"  note: {note}")
