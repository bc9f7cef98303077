"""The steps of ``hwpg simulate``, in order, independent of click."""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import click

from hwpg_cli import signals
from hwpg_cli.errors import OptionError, PlanRejected
from hwpg_cli.io.atomic import check_output_path
from hwpg_cli.simulate.frames import FrameRecorder, GuiCamera, default_every
from hwpg_cli.simulate.plan_input import PlanToReplay, load_plan
from hwpg_cli.simulate.progress import ProgressBar
from hwpg_cli.simulate.replay import Recording, ReplayOptions, SampleHook, replay
from hwpg_cli.simulate.report import format_table
from hwpg_cli.simulate.result_file import simulation_attrs, simulation_datasets, write_simulation
from hwpg_cli.simulate.robot_settings import with_robot_settings
from hwpg_cli.simulate.verdict import Verdict, judge


@dataclass(frozen=True)
class Pictures:
    """Where rendered frames go (``None``: nowhere)."""

    frames_dir: Path | None = None
    gif: Path | None = None
    every: int | None = None
    size: tuple[int, int] = (320, 240)

    @property
    def wanted(self) -> bool:
        return self.frames_dir is not None or self.gif is not None


def simulate_file(path: Path, output: Path | None, options: ReplayOptions, pictures: Pictures,
                  quiet: bool = False, echo=None) -> Verdict:
    """Replay ``path``, write ``/simulation`` into ``output`` (default: ``path``), print the table.

    Raises:
        TrajectoryFileError, BadInput: (exit 2) unreadable file, point-mass plan, bad option.
        PlanRejected: (exit 3) the robot fell; raised after the group is written.
    """
    echo = echo or click.echo
    plan = load_plan(path)
    options.check(plan.control_period)
    mismatch = model_version_mismatch(plan.robot_model)
    if mismatch and not quiet:
        echo(f"hwpg simulate: warning: {mismatch}", err=True)
    out = Path(output) if output is not None else Path(path)
    _check_before_replay(Path(path), out, pictures, options)
    hooks: list[Callable[..., None]] = []
    recorder = None
    if pictures.wanted:
        every = pictures.every or default_every(plan.control_period)
        recorder = FrameRecorder(every, pictures.size, pictures.frames_dir, pictures.gif, plan.control_period)
        hooks.append(recorder)
    if options.gui:
        hooks.append(GuiCamera())

    def on_sample(k, world, rec):
        for hook in hooks:
            hook(k, world, rec)

    bar = ProgressBar.for_terminal(f"simulate {Path(path).name}", float(plan.time[-1] - plan.time[0]), quiet)

    def progress(fraction: float) -> None:
        if fraction > 0:
            signals.phase("simulate")
        bar(fraction)

    try:
        rec, verdict = replay_and_write(plan, Path(path), out, options, on_sample if hooks else None, progress,
                                        recorder.finish if recorder is not None else None)
    finally:
        bar.close()
        if recorder is not None:
            recorder.discard()
    written = f"{out}:/simulation"
    if recorder is not None:
        if pictures.frames_dir is not None:
            written += f", {recorder.count} frames in {pictures.frames_dir}/"
        if pictures.gif is not None:
            written += f", {pictures.gif}"
    if not quiet:
        from hwpg_cli.validation.verdict import simulation_note

        echo(format_table(plan, rec, verdict, options, written, simulation_note(Path(path))))
    if verdict.fell:
        raise PlanRejected(f"{Path(path).name}: the robot fell at t = {verdict.fell_at:.2f} s "
                           f"({verdict.fall_reason}); results in {written}")
    return verdict


def _check_before_replay(path: Path, out: Path, pictures: Pictures, options: ReplayOptions) -> None:
    """Refuse, before the replay, a display that does not answer and outputs that cannot be written."""
    if options.gui and sys.platform.startswith("linux"):
        from hwpg_cli.simulate.display import check_display

        check_display()
    check_output_path(out)
    if pictures.gif is not None:
        check_output_path(pictures.gif, inputs=(path,))
    if pictures.frames_dir is not None:
        if pictures.frames_dir.exists() and not pictures.frames_dir.is_dir():
            raise OptionError(f"--frames {pictures.frames_dir}: exists and is not a folder")
        pictures.frames_dir.parent.mkdir(parents=True, exist_ok=True)


def replay_and_write(plan: PlanToReplay, path: Path, out: Path, options: ReplayOptions,
                     on_sample: SampleHook | None = None, bar: Callable[[float], None] | None = None,
                     pictures_done: Callable[[], None] | None = None) -> tuple[Recording, Verdict]:
    """Replay ``plan`` (read from ``path``), judge it, write ``path`` + ``/simulation`` to ``out``.

    ``pictures_done`` moves the frames and the GIF into place, with the file: a signal
    during the writes lets them all finish, then ends the run (exit 130/143).
    """
    options = with_robot_settings(options, plan.robot)
    rec = replay(plan, options, on_sample, bar)
    verdict, series = judge(plan, rec)
    with signals.deferred():
        write_simulation(path, out, simulation_datasets(plan, rec, series),
                         simulation_attrs(plan, rec, verdict, options))
        if pictures_done is not None:
            pictures_done()
    return rec, verdict


def model_version_mismatch(robot_model: str) -> str:
    """A warning when the plan was made with another example-robot-data than the installed one."""
    import re

    from hwpg_cli.robot.model_files import example_robot_data_version

    m = re.search(r"example-robot-data ([^)\s]+)", robot_model)
    try:
        installed = example_robot_data_version()
    except Exception:  # noqa: BLE001 - reported later, when the model is loaded
        return ""
    if m and m.group(1) != installed:
        return (f"the plan was made with example-robot-data {m.group(1)}, the replay uses {installed} "
                "(the models may differ)")
    return ""
