"""What one ``hwpg plan`` process imports: nothing the plan does not use (benchmarks/startup_cost.py
measures what each import costs)."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import ROOT

PLAN_AND_LIST = """
import json, sys
from hwpg_cli.cli.main import main
try:
    main(["plan", sys.argv[1], "-o", sys.argv[2], "-q", *sys.argv[3:]])
except SystemExit as exc:
    assert not exc.code, exc.code
print(json.dumps(sorted(sys.modules)))
"""


def _modules(tmp_path, *options: str) -> set[str]:
    script = tmp_path / "one.txt"
    script.write_text(":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n")
    r = subprocess.run([sys.executable, "-c", PLAN_AND_LIST, str(script), str(tmp_path / "one.h5"), *options],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "one.h5").stat().st_size > 0
    return set(json.loads(r.stdout.splitlines()[-1]))


def test_a_plan_without_validation_imports_no_check_and_no_batch_loop(tmp_path):
    mods = _modules(tmp_path, "--no-validate")
    assert {"hwpg_cli.pipeline", "hwpg_cli.io.trajectory_file", "hwpg_cli.batch.jobs"} <= mods  # it did plan
    unused = {m for m in mods if m.startswith("hwpg_cli.validation")}
    unused |= mods & {"hwpg_cli.batch.run", "hwpg_cli.batch.work", "hwpg_cli.batch.summary", "hwpg_cli.batch.progress",
                      "hwpg_cli.batch.local"}
    unused |= {m for m in mods if m.split(".")[0] in ("matplotlib", "pybullet", "dask", "distributed", "qpsolvers")}
    assert not unused
    # the preview's Riccati equation is solved in numpy (com/preview.solve_dare): scipy costs ~0.2 s to import
    assert not {m for m in mods if m.split(".")[0] == "scipy"}


def test_a_validated_plan_imports_the_checks(tmp_path):
    mods = _modules(tmp_path)
    assert {"hwpg_cli.validation.runner", "hwpg_cli.validation.verdict"} <= mods
    assert "hwpg_cli.batch.run" not in mods and "matplotlib" not in mods
    assert not {m for m in mods if m.split(".")[0] == "scipy"}
