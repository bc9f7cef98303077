"""Entry point of the ``hwpg`` command: the group, lazy subcommands, error reporting.

Subcommands are imported only when invoked, so ``hwpg plan`` never pays for
matplotlib or pybullet, and ``hwpg --help`` stays instant.
"""

from __future__ import annotations

import importlib
import os
import sys
import traceback

from hwpg_cli import signals

if os.path.basename(sys.argv[0]) in ("hwpg", "__main__.py"):
    signals.install()  # run as the program: a signal during the slow imports is reported, not a traceback

import click  # noqa: E402

# One BLAS thread per process: hwpg's matrices are small, and OpenBLAS's worker
# threads spin between products (measured: PBW's QP stage 570 ms instead of
# 160 ms on 2 cores under load). Batches run in parallel processes instead.
# Must be set before numpy is first imported; a value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hwpg_cli import __version__  # noqa: E402
from hwpg_cli.errors import EXIT_RUNTIME, HwpgError, ScriptError  # noqa: E402
from hwpg_cli.signals import EXIT_SIGINT, EXIT_SIGTERM, Terminated  # noqa: E402

#: subcommand name → "module:attribute" of its click command
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "plan": ("hwpg_cli.cli.plan:plan", "Plan a walk from command scripts and write HDF5 trajectories."),
    "commands": ("hwpg_cli.cli.commands:commands", "List the command language: every :command and its strategy."),
    "plot": ("hwpg_cli.cli.plot:plot", "Draw the figures of a trajectory file."),
    "simulate": ("hwpg_cli.cli.simulate:simulate", "Replay a trajectory file in pybullet and judge balance."),
    "validate": ("hwpg_cli.cli.validate:validate", "Check a trajectory file: ZMP, limits, feet, reach, collisions."),
    "export": ("hwpg_cli.cli.export:export", "Export a trajectory file for robot controllers (hrpsys, CSV)."),
    "view": ("hwpg_cli.cli.view:view", "Write an HTML page that plays a trajectory file in 3D (offline)."),
    "robot": ("hwpg_cli.cli.robot:robot", "Write a robot file for a URDF (hwpg robot init URDF -o robot.toml)."),
}

EXIT_CODES_EPILOG = (
    "\b\nExit codes:\n"
    "  0  success\n"
    "  1  unexpected runtime error (run with --debug for the traceback)\n"
    "  2  bad input: command script, robot file, HDF5 file or option\n"
    "  3  physically unacceptable plan: unreachable, limits, infeasible, the robot fell\n"
    "  130/143  interrupted by SIGINT/SIGTERM (no partial output is left)"
)


class LazyGroup(click.Group):
    """A group whose subcommands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(SUBCOMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in SUBCOMMANDS:
            return None
        target, _ = SUBCOMMANDS[cmd_name]
        module, attr = target.split(":")
        return getattr(importlib.import_module(module), attr)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # Short help without importing every subcommand module.
        with formatter.section("Commands"):
            formatter.write_dl([(name, text) for name, (_, text) in SUBCOMMANDS.items()])


@click.group(cls=LazyGroup, epilog=EXIT_CODES_EPILOG, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="hwpg")
@click.option("--debug", is_flag=True, help="Show the Python traceback of errors (for bug reports).")
def cli(debug: bool) -> None:
    """hwpg: a humanoid walking pattern generator (jrl-walkgen's, in Python).

    \b
    Typical use:
      hwpg plan commands/talos-listing1.txt -o walk.h5
      hwpg plot walk.h5
      hwpg simulate walk.h5
    """
    if debug:
        os.environ["HWPG_DEBUG"] = "1"


def debug_enabled() -> bool:
    return os.environ.get("HWPG_DEBUG", "") not in ("", "0") or "--debug" in sys.argv[1:]


def main(argv: list[str] | None = None) -> None:
    """Run the CLI and turn every outcome into one line on stderr and an exit code."""
    signals.install()  # (again, if main() is called after the import deferral ended)
    args = list(sys.argv[1:] if argv is None else argv)
    if "--debug" in args[1:] and args and args[0] != "--debug":
        # Accept --debug after the subcommand too: hwpg plan x.txt --debug
        args.remove("--debug")
        args.insert(0, "--debug")
    code = 0
    try:
        signals.started()
        cli.main(args=args, prog_name="hwpg", standalone_mode=False)
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.UsageError as exc:  # one line, like every other error (click's own takes four)
        command = exc.ctx.command_path if exc.ctx is not None else "hwpg"
        click.echo(f"{command}: error: {exc.format_message()} (see '{command} --help')", err=True)
        code = exc.exit_code
    except click.ClickException as exc:
        exc.show()
        code = exc.exit_code
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("hwpg: interrupted (SIGINT); no partial output was left", err=True)
        code = EXIT_SIGINT
    except Terminated:
        click.echo("hwpg: terminated (SIGTERM); no partial output was left", err=True)
        code = EXIT_SIGTERM
    except HwpgError as exc:
        if debug_enabled():
            traceback.print_exc()
        # A script error already reads "file:line:col: error: ...", like a compiler.
        click.echo(str(exc) if isinstance(exc, ScriptError) else f"hwpg: error: {exc}", err=True)
        code = exc.exit_code
    except BrokenPipeError:
        code = EXIT_RUNTIME
    except Exception as exc:  # noqa: BLE001 - the last resort: one line, exit 1
        if debug_enabled():
            traceback.print_exc()
        first = str(exc).splitlines()[0] if str(exc) else ""
        click.echo(
            f"hwpg: internal error: {type(exc).__name__}: {first} (run with --debug for the traceback)", err=True
        )
        code = EXIT_RUNTIME
    sys.stdout.flush()
    if code in (EXIT_SIGINT, EXIT_SIGTERM):
        sys.stderr.flush()
        os._exit(code)  # no atexit joins: a process pool's manager thread may wait on the workers just stopped
    sys.exit(code)
