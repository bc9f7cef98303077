"""``hwpg plot``: draw the figures of a trajectory file."""

from __future__ import annotations

from pathlib import Path

import click

from hwpg_cli.errors import BadInput, OptionError

EPILOG = (
    "\b\nFigures (file names): com_zmp_xy, top_view, feet, zmp_error, leg_joints,\n"
    "validation (ZMP margin and joint velocities, failing samples marked),\n"
    "simulation (when the file has a /simulation group). A point-mass plan gets\n"
    "the first three and validation; the command says what it skipped. See docs/plot.md.\n"
    "\b\nExit codes: 0 written, 2 bad input (not an hwpg trajectory, unknown\n"
    "format_version, truncated or corrupt file, bad option): nothing is written."
)


@click.command("plot", epilog=EPILOG, context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("trajectory", type=click.Path(path_type=Path))
@click.option("-o", "--output", "out_dir", type=click.Path(path_type=Path, dir_okay=True, file_okay=False),
              help="Folder for the figures [default: <stem>_plots/ beside TRAJECTORY].")
@click.option("--format", "fmt", type=click.Choice(("png", "pdf", "svg")), default="png", show_default=True,
              help="File format (PDFs embed TrueType fonts).")
@click.option("--dpi", type=click.IntRange(30, 600), default=100, show_default=True,
              help="Resolution; a PNG is 12 x 7.5 in, i.e. 1200 x 750 px at 100 dpi.")
@click.option("--only", default=None, metavar="NAME[,NAME...]", help="Draw only these figures.")
@click.option("--from", "t_from", type=float, default=None, metavar="T0",
              help="Draw every figure from this time of the plan [s] (default: its start).")
@click.option("--to", "t_to", type=float, default=None, metavar="T1",
              help="... up to this time [s] (default: its end): a window of a long walk.")
@click.option("--show", is_flag=True, help="Also open the figures in windows (needs a display).")
@click.option("-q", "--quiet", is_flag=True, help="Do not print the paths written or what was skipped.")
def plot(trajectory: Path, out_dir: Path | None, fmt: str, dpi: int, only: str | None, t_from: float | None,
         t_to: float | None, show: bool, quiet: bool) -> None:
    """Draw the figures of TRAJECTORY (an HDF5 file written by 'hwpg plan').

    Headless by default (matplotlib's Agg backend). Prints the paths it wrote.
    """
    import os
    import sys

    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.plot.data import load_plot_data
    from hwpg_cli.plot.figures import FIGURE_NAMES, FIGURES, render

    specs = FIGURES
    if only:
        wanted = [w.strip() for w in only.split(",") if w.strip()]
        unknown = [w for w in wanted if w not in FIGURE_NAMES]
        if unknown:
            raise OptionError(f"--only: unknown figure(s) {', '.join(unknown)} (figures: {', '.join(FIGURE_NAMES)})")
        specs = tuple(f for f in FIGURES if f.name in wanted)

    from hwpg_cli.plot.window import time_window

    data = time_window(load_plot_data(trajectory), t_from, t_to)
    target = out_dir if out_dir is not None else trajectory.parent / f"{trajectory.stem}_plots"
    if target.exists() and not target.is_dir():
        raise BadInput(f"{target}: exists and is not a folder")

    interactive = False
    if show:
        import matplotlib

        if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or sys.platform in ("darwin", "win32"):
            interactive = True
        else:
            matplotlib.use("Agg")
            if not quiet:
                click.echo("hwpg plot: no display; --show ignored (the files are written)", err=True)
    rendered, skipped, figs = render(data, specs, fmt=fmt, dpi=dpi, interactive=interactive)

    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"{target}: cannot create the folder ({exc.strerror or exc})") from exc
    for r in rendered:
        path = target / f"{r.name}.{fmt}"
        with atomic_output(path) as tmp:
            tmp.write_bytes(r.content)
        if not quiet:
            click.echo(str(path))
    if not quiet:
        for name, reason in skipped:
            click.echo(f"hwpg plot: skipped {name}: {reason}", err=True)
        for r in rendered:
            for note in r.notes:
                click.echo(f"hwpg plot: {r.name}: {note}", err=True)
    if interactive and figs:
        import matplotlib.pyplot as plt

        plt.show()
