"""Shared fixtures: the repo root, running the real CLI, planned walks cached per session."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def run_hwpg(*args: str, cwd: Path = ROOT, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``python -m hwpg_cli ARGS`` as a shell script would (text output captured)."""
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="session")
def planned(tmp_path_factory):
    """Plan a script once per test session: ``planned("commands/x.txt", "--robot", "...")`` → path."""
    cache: dict[tuple, Path] = {}
    folder = tmp_path_factory.mktemp("plans")

    def plan(script: str, *options: str) -> Path:
        key = (script, *options)
        if key not in cache:
            out = folder / f"plan{len(cache)}.h5"
            r = run_hwpg("plan", script, "-o", out, *options)
            assert r.returncode == 0, r.stderr
            cache[key] = out
        return cache[key]
    return plan
