"""Every subcommand creates the missing folders of its output path, and refuses one blocked by a file."""

from __future__ import annotations

import pytest
from conftest import run_hwpg

LISTING1 = "commands/talos-listing1.txt"


def _commands(walk, base):
    """(subcommand arguments, a path the command must create) for each subcommand."""
    return [
        (("plan", LISTING1, "-o", base / "plan" / "x" / "walk.h5", "-q"), base / "plan" / "x" / "walk.h5"),
        (("plan", LISTING1, "commands/talos-arc.txt", "-o", base / "batch" / "x", "-q", "--no-validate", "-j", "1"),
         base / "batch" / "x" / "talos-arc.h5"),
        (("plot", walk, "-o", base / "plot" / "x", "--only", "feet", "-q"), base / "plot" / "x" / "feet.png"),
        (("export", walk, "--format", "hrpsys", "-o", base / "hrpsys" / "x" / "walk", "-q"),
         base / "hrpsys" / "x" / "walk.pos"),
        (("export", walk, "--format", "csv", "-o", base / "csv" / "x" / "y", "-q"),
         base / "csv" / "x" / "y" / "com.csv"),
        (("view", walk, "-o", base / "view" / "x" / "walk.html", "-q", "--detail", "low"),
         base / "view" / "x" / "walk.html"),
    ]


def test_missing_folders_are_created(planned, tmp_path):
    walk = planned(LISTING1)
    for args, made in _commands(walk, tmp_path):
        r = run_hwpg(*args)
        assert r.returncode == 0, (args, r.stderr)
        assert made.is_file(), args


@pytest.mark.slow
def test_simulate_creates_its_output_folders(planned, tmp_path):
    walk = planned(LISTING1)
    out, gif = tmp_path / "a" / "b" / "sim.h5", tmp_path / "c" / "d" / "walk.gif"
    r = run_hwpg("simulate", walk, "-o", out, "--gif", gif, "--every", "50", "--size", "160x120", "-q")
    assert r.returncode in (0, 3), r.stderr  # stood or fell: both write the files
    assert out.is_file() and gif.is_file()


def test_a_file_in_the_way_is_one_line_bad_input(planned, tmp_path):
    walk = planned(LISTING1)
    blocker = tmp_path / "blocker"
    blocker.write_text("not a folder")
    for args, _ in _commands(walk, blocker):
        r = run_hwpg(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "folder" in r.stderr, (args, r.stderr)
    assert blocker.read_text() == "not a folder"
