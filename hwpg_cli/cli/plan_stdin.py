"""``hwpg plan - -o FILE``: plan the script read from standard input (``cat walk.txt | hwpg plan - -o w.h5``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from hwpg_cli.errors import OptionError, ScriptError
from hwpg_cli.planning import PlanOptions

#: the script's name in errors (``<stdin>:3:13: error: …``) and in the file's ``script_name``
STDIN_NAME = "<stdin>"


def plan_stdin(scripts: tuple[Path, ...], sweeps: tuple[str, ...], output: str | None, robot: str | None,
               overrides: tuple[str, ...], options: PlanOptions, quiet: bool) -> None:
    """Plan standard input into ``output``; its ``:robot`` applies as a file's would (relative to the working folder).

    Raises:
        OptionError: ``-`` with other scripts or a sweep, or without ``-o FILE``.
        ScriptError: the text is not a valid script (located ``<stdin>:LINE:COL``).
    """
    from hwpg_cli.io.atomic import check_output_path
    from hwpg_cli.io.output_folders import prepare_output_file
    from hwpg_cli.language.parser import MAX_SCRIPT_BYTES
    from hwpg_cli.language.tokens import decode_script
    from hwpg_cli.planning import plan_text
    from hwpg_cli.robot.script_robot import script_robot_spec

    if len(scripts) > 1 or sweeps:
        raise OptionError("-: the script read from stdin is planned alone (expected no other SCRIPT and no --sweep)")
    if output is None or output.endswith(os.sep) or Path(output).is_dir():
        raise OptionError("-: a script read from stdin needs -o FILE (expected the output file's path)")
    out = prepare_output_file(Path(output))
    check_output_path(out)
    data = sys.stdin.buffer.read(MAX_SCRIPT_BYTES + 1)
    if len(data) > MAX_SCRIPT_BYTES:
        raise ScriptError(f"more than {MAX_SCRIPT_BYTES // (1024 * 1024)} MiB (expected a command script)",
                          file=STDIN_NAME)
    text = decode_script(data, STDIN_NAME)
    spec = script_robot_spec("-", text, robot, {})
    from hwpg_cli.validation.verdict import summary_before_failure

    with summary_before_failure(quiet, click.echo):
        _, line = plan_text(STDIN_NAME, text, out, spec, overrides, options=options)
    if not quiet:
        click.echo(line)
