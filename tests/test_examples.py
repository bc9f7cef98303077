"""The examples run as a user would run them."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

from conftest import ROOT


def _env() -> dict:
    # the examples call `hwpg`: the one installed beside this interpreter
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def test_sweep_script_plans_simulates_and_collects(tmp_path):
    out = tmp_path / "sweep"
    r = subprocess.run(["bash", str(ROOT / "examples" / "sweep.sh"), str(out), "0.05,0.07", "0.78"],
                       cwd=tmp_path, capture_output=True, text=True, env=_env(), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [row["file"] for row in rows] == ["talos-listing1_stepheight=0.05_singlesupporttime=0.78.h5",
                                            "talos-listing1_stepheight=0.07_singlesupporttime=0.78.h5"]
    assert all(row["plan_exit"] == "0" and row["simulate_exit"] == "0" and row["verdict"] == "stood" for row in rows)
    plans = list(csv.DictReader((out / "plans.csv").open()))
    assert len(plans) == 2 and all(p["verdict"] == "ok" for p in plans)


def test_python_example(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "plan_from_python.py")], cwd=tmp_path,
                       capture_output=True, text=True, env=_env(), timeout=300)
    assert r.returncode == 0, r.stderr
    assert "multibody ZMP error: stage 1 max" in r.stdout
