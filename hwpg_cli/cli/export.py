"""``hwpg export``: a trajectory file → hrpsys-base sequence files or tidy CSV."""

from __future__ import annotations

from pathlib import Path

import click

EXPORT_EPILOG = (
    "\b\nExamples:\n"
    "  hwpg export walk.h5 --format hrpsys -o seq/walk   # seq/walk.pos .joints .zmp .waist .optionaldata\n"
    "  hwpg export walk.h5 --format csv -o walk_csv      # walk_csv/com.csv, zmp.csv, joints.csv ...\n"
    "\b\nFormats (docs/export.md):\n"
    "  hrpsys  SequencePlayer.loadPattern files: first column the absolute time [s];\n"
    "          .pos joint angles [rad] in model order (names in .joints), .zmp x y z in\n"
    "          the waist frame, .waist x y z roll pitch yaw of the base in the world,\n"
    "          .optionaldata contact flags then remaining times per limb (--limbs order).\n"
    "          Needs a multibody plan.\n"
    "  csv     one CSV per group, header 'name [unit]', values that read back exactly.\n"
    "\b\nFiles are written to temporary files first and renamed together: a failed\n"
    "export leaves nothing behind. Exit codes: 0 success, 2 bad file or option, 1 error."
)


@click.command(epilog=EXPORT_EPILOG)
@click.argument("file", type=click.Path(dir_okay=True, path_type=Path))
@click.option("-f", "--format", "fmt", type=click.Choice(["hrpsys", "csv"]), default="hrpsys", show_default=True,
              help="Output format.")
@click.option("-o", "--output", type=click.Path(path_type=Path), default=None,
              help="hrpsys: file PREFIX (an existing folder: FOLDER/<file stem>); csv: folder. "
                   "Default: <file stem> (hrpsys), <file stem>_csv/ (csv).")
@click.option("--optionaldata/--no-optionaldata", default=True, show_default=True,
              help="hrpsys: also write PREFIX.optionaldata.")
@click.option("--limbs", default="rleg,lleg,rarm,larm", show_default=True, metavar="NAMES",
              help="hrpsys: end effectors of .optionaldata in the robot's order; rleg/lleg follow the feet, "
                   "others are never in contact.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
@click.option("--debug", is_flag=True, hidden=True)
def export(file: Path, fmt: str, output: Path | None, optionaldata: bool, limbs: str, quiet: bool,
           debug: bool) -> None:
    """Export the trajectory FILE for robot controllers (hrpsys-base) or analysis (CSV).

    Prints the paths written, one per line.
    """
    from hwpg_cli.io.output_folders import prepare_output_dir, prepare_output_file
    from hwpg_cli.io.trajectory_file import open_trajectory

    with open_trajectory(file) as f:
        if fmt == "hrpsys":
            from hwpg_cli.io.export_hrpsys import export_hrpsys

            prefix = output if output is not None else Path(file.stem)
            if prefix.is_dir():
                prefix = prefix / file.stem
            prepare_output_file(prefix)
            names = tuple(x.strip() for x in limbs.split(","))
            paths = export_hrpsys(f, prefix, optionaldata=optionaldata, limbs=names)
        else:
            from hwpg_cli.io.export_csv import export_csv

            folder = output if output is not None else Path(f"{file.stem}_csv")
            if str(folder.parent) not in ("", "."):
                prepare_output_dir(folder.parent)  # export_csv creates the last folder itself
            paths = export_csv(f, folder)
    if not quiet:
        for p in paths:
            click.echo(str(p))
