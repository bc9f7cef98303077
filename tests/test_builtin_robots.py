"""Romeo and Unitree G1 walk: a forward and a turning walk plan, pass every check, and stand in the replay.

Each case runs the real CLI (``hwpg plan -v``, then ``hwpg simulate``) on the
robot-independent scripts ``commands/walk-forward.txt`` and
``commands/walk-turn.txt``; the replay must stand and end within 5 cm of the
planned path (the issue's bound). The four cases run two at a time.
"""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import h5py
import pytest

ROOT = Path(__file__).resolve().parents[1]
CASES = [(r, w) for r in ("romeo", "g1") for w in ("forward", "turn")]
_RUNS: dict[tuple[str, str], tuple[str, str, str]] = {}


def _run(case: tuple[str, str], folder: Path) -> tuple[str, str, str]:
    robot, walk = case
    out = folder / f"{robot}-{walk}.h5"
    cmd = [sys.executable, "-m", "hwpg_cli"]
    p = subprocess.run([*cmd, "plan", str(ROOT / "commands" / f"walk-{walk}.txt"), "--robot", robot, "-o", str(out),
                        "-v"], capture_output=True, text=True, timeout=600)
    if p.returncode:
        return p.stdout + p.stderr, "", str(out)
    s = subprocess.run([*cmd, "simulate", str(out)], capture_output=True, text=True, timeout=900)
    return p.stdout, s.stdout + s.stderr, str(out)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not _RUNS:
        folder = tmp_path_factory.mktemp("builtin")
        with ThreadPoolExecutor(2) as pool:
            for case, res in zip(CASES, pool.map(lambda c: _run(c, folder), CASES)):
                _RUNS[case] = res
    return _RUNS


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_walk_passes_every_check_and_stands(runs, case):
    plan_out, sim_out, path = runs[case]
    assert "validation: PASS" in plan_out, plan_out
    assert "stood" in sim_out, sim_out
    with h5py.File(path) as f:
        g = f["simulation"]
        assert g.attrs["verdict"] == "stood"
        assert float(g.attrs["final_base_error"]) < 0.05
