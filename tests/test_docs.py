"""The docs say what the program does: the command table, the README's commands, the CI script."""

from __future__ import annotations

import re

from conftest import ROOT, run_hwpg

from hwpg_cli.language.registry import REGISTRY
from hwpg_cli.plugins import load_plugins


def test_commands_md_shows_the_registry():
    load_plugins()
    text = (ROOT / "docs" / "commands.md").read_text()
    m = re.search(r"<!-- registry:begin -->\n(.*)<!-- registry:end -->", text, re.S)
    assert m, "docs/commands.md lost its registry markers"
    assert m.group(1) == REGISTRY.markdown(), "docs/commands.md is stale: regenerate with 'hwpg commands --markdown'"


def test_every_registered_command_is_in_the_docs():
    load_plugins()
    text = (ROOT / "docs" / "commands.md").read_text()
    for name in REGISTRY.names():
        assert f"`:{name}`" in text


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.*?)\n```", quick, re.S)


def test_readme_quick_start_is_two_commands_that_ci_runs_literally():
    cmds = _readme_commands()
    assert len(cmds) == 2
    assert "hwpg plan commands/" in cmds[0] and cmds[0].startswith("pip install .")
    assert "pytest" in cmds[1]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    for c in cmds:
        assert c in ci, f".ci/run does not run the README's command {c!r}"


def test_readme_quick_start_script_exists():
    script = re.search(r"hwpg plan (commands/\S+)", _readme_commands()[0]).group(1)
    assert (ROOT / script).is_file()


def test_cli_help_lists_commands_and_exit_codes():
    r = run_hwpg("--help")
    assert r.returncode == 0
    for word in ("plan", "commands", "plot", "simulate", "Exit codes"):
        assert word in r.stdout


def test_plan_help_lists_the_options():
    r = run_hwpg("plan", "--help")
    assert r.returncode == 0
    for opt in ("--output", "--robot", "--set", "--quiet", "Exit codes"):
        assert opt in r.stdout


def test_version():
    from hwpg_cli import __version__

    r = run_hwpg("--version")
    assert r.returncode == 0 and __version__ in r.stdout


def test_commands_lists_one_command():
    r = run_hwpg("commands", "stepheight")
    assert r.returncode == 0
    assert ":stepheight h [m]" in r.stdout and "polynomial feet" in r.stdout
    r = run_hwpg("commands", "stepheigth")
    assert r.returncode == 2 and ":stepheight" in r.stderr and len(r.stderr.strip().splitlines()) == 1
