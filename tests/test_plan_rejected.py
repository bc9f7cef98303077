"""Physically unacceptable plans exit with code 3, say when and why, and write nothing."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import ROOT, run_hwpg


@pytest.mark.parametrize("script, pattern", [
    # a 0.6 m step is beyond Talos's legs at the half-sitting CoM height
    (":stepseq 0.0 -0.085 0.0 0.6 0.17 0.0 0.0 -0.17 0.0",
     r"the left foot is out of reach at t = \d+\.\d+ s: hip–ankle distance 0\.\d{5} m, 1\d\d\.\d\d % of the leg "
     r"length 0\.70500 m"),
    # a CoM higher than the straight legs allow
    (":comheight 0.95\n:stepseq 0.0 -0.085 0.0 0.1 0.17 0.0 0.0 -0.17 0.0",
     r"out of reach at t = 0\.005 s"),
    # turning 40° to the right on the left foot: the waist follows, and the right hip
    # would need 0.698 rad of yaw where Talos has 0.349 rad
    (":stepseq 0.0 -0.085 0.0 0.1 0.17 -40.0 0.0 -0.17 0.0",
     r"joint leg_right_1_joint exceeds its upper limit at t = \d+\.\d+ s: 0\.69\d\d rad against 0\.3491 rad"),
])
def test_unacceptable_plan_exits_3(tmp_path, script, pattern):
    (tmp_path / "walk.txt").write_text(script + "\n")
    existing = tmp_path / "walk.h5"
    existing.write_bytes(b"an older plan")
    r = run_hwpg("plan", tmp_path / "walk.txt", "-o", existing)
    assert r.returncode == 3, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert existing.read_bytes() == b"an older plan"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".hwpg-tmp-")]


def test_plan_never_imports_matplotlib_or_pybullet(tmp_path):
    code = (
        "import sys\n"
        "from hwpg_cli.cli.main import main\n"
        "try:\n"
        f"    main(['plan', 'commands/talos-listing1.txt', '-o', r'{tmp_path / 'w.h5'}', '-q'])\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        "bad = [m for m in ('matplotlib', 'pybullet') if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
