"""Every shell line of README.md and docs/*.md runs as written.

The lines of the ```sh blocks run in order, one temporary folder per document,
through bash, with the files they name: ``commands/``, ``walk.txt``
(``examples/walk.txt``) and ``walk.h5`` (listing 1, planned before the first
line). Installing lines (``pip``, ``pytest``, ``python3 -m venv``) are left to
``.ci/run``, which runs the README's quick start literally. A line documented
as needing a display must say so in its comment; without a display it must
fail with hwpg's one-line error that says so, or do its work anyway.

"Runs" means exit 0, or 3: a plan or replay that ran to its end with a
physical verdict (a failed validation check, a fall: docs/cli.md's exit codes;
the file is written). Bad input (2) and errors (1) fail the test.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
INSTALLING = ("pip ", "pytest", "python3 -m venv", "python -m venv")


def shell_lines(doc: Path) -> list[str]:
    """The non-empty lines of the document's sh/bash/shell code blocks."""
    blocks = re.findall(r"```(?:sh|bash|shell)\n(.*?)```", doc.read_text(encoding="utf-8"), re.S)
    return [line.strip() for block in blocks for line in block.splitlines() if line.strip()]


def runnable_lines(doc: Path) -> list[str]:
    """The shell lines this test runs: all but the installing ones, left to ``.ci/run``."""
    return [ln for ln in shell_lines(doc) if not ln.startswith(INSTALLING)]


def test_docs_have_shell_lines_and_walk_txt_exists():
    assert sum(len(shell_lines(d)) for d in DOCS) > 30
    assert (ROOT / "examples" / "walk.txt").is_file()


@pytest.fixture(scope="module")
def walk_h5(planned):
    return planned("commands/talos-listing1.txt")


# only the documents with a line to run: a document without one is not a test that passes
RUNNABLE = [d for d in DOCS if runnable_lines(d)]


@pytest.mark.slow
@pytest.mark.parametrize("doc", RUNNABLE, ids=[d.name for d in RUNNABLE])
def test_every_shell_line_runs_as_written(doc, walk_h5, tmp_path):
    lines = runnable_lines(doc)
    shutil.copytree(ROOT / "commands", tmp_path / "commands")
    shutil.copy(ROOT / "examples" / "walk.txt", tmp_path / "walk.txt")
    shutil.copy(walk_h5, tmp_path / "walk.h5")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "HWPG_DEBUG")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"  # the hwpg entry point
    for line in lines:
        r = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=600, check=False)
        if r.returncode != 0 and re.search(r"#.*(display|window)", line):
            assert r.returncode == 2 and "needs a display" in r.stderr, (line, r.stderr)
            continue
        assert r.returncode in (0, 3), f"{doc.name}: `{line}` exited {r.returncode}: {r.stderr.strip()[-400:]}"
