"""``hwpg robot init``: write a robot file for a URDF, and say what it could not decide."""

from __future__ import annotations

import os
from pathlib import Path

import click

ROBOT_EPILOG = (
    "\b\nExample:\n"
    "  hwpg robot init my_robot/urdf/robot.urdf -o my-robot.toml\n"
    "  hwpg plan commands/walk-forward.txt --robot my-robot.toml -o walk.h5\n"
    "  hwpg simulate walk.h5\n"
    "\b\nThe walkthrough from a URDF to a replay that stands is docs/robots.md."
)


@click.group(epilog=ROBOT_EPILOG)
def robot() -> None:
    """Robot files: write one for a new robot."""


@robot.command("init", epilog=ROBOT_EPILOG)
@click.argument("urdf", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="The robot file to write (TOML).")
@click.option("--name", default=None, help="Robot name [default: the output file's stem].")
@click.option("-q", "--quiet", is_flag=True, help="Do not print what could not be decided.")
def init(urdf: Path, output: Path, name: str | None, quiet: bool) -> None:
    """Read URDF and write a robot file: legs, sole frames and rectangles, a bent-knee reference pose.

    The legs are the revolute chains from the base to the two feet (the lowest
    collision geometry on each side), the soles come from the feet's collision
    geometry, the reference pose bends the knees with the soles flat under the
    hips, and [walk] suggests a gait for the legs' length. The file is loaded
    back and checked before it is written. What could not be decided is printed
    and written as comments at the top of the file.
    """
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.pipeline import load_robot
    from hwpg_cli.robot.generator import generate
    from hwpg_cli.robot.robot_file import parse_robot_spec

    folder = output.resolve().parent
    written = _written_path(urdf, folder)
    gen = generate(urdf, written, name or output.stem)
    # what it wrote must load: the same checks as --robot, relative to the output's folder
    text = f"base_dir = {_toml_str(str(folder))}\n" + gen.text
    load_robot(parse_robot_spec(text, str(output)))
    with atomic_output(output) as tmp:
        tmp.write_text(gen.text, encoding="utf-8")
    if not quiet:
        click.echo(f"{output}: robot file for {urdf.name} written")
        for note in gen.notes:
            click.echo(f"  not decided: {note}")


def _written_path(urdf: Path, folder: Path) -> str:
    """The URDF as the robot file names it: inside example-robot-data, else relative to the robot file."""
    from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir

    try:
        erd = example_robot_data_dir().resolve()
        if urdf.resolve().is_relative_to(erd):
            return urdf.resolve().relative_to(erd).as_posix()
    except ModelFilesNotFound:
        pass
    try:
        return Path(os.path.relpath(urdf.resolve(), folder)).as_posix()
    except ValueError:  # another drive
        return str(urdf.resolve())


def _toml_str(s: str) -> str:
    import json

    return json.dumps(s)
