"""CLI conventions (docs/cli.md): one-line usage errors, -q/-v, stdin scripts, batch errors naming their script."""

from __future__ import annotations

import subprocess
import sys

import h5py
import pytest
from conftest import ROOT, run_hwpg

LISTING1 = "commands/talos-listing1.txt"


@pytest.mark.parametrize("args, words", [
    (("plan", "--bogus", LISTING1), ("hwpg plan: error:", "--bogus", "(see 'hwpg plan --help')")),
    (("plan",), ("hwpg plan: error:", "Missing argument", "SCRIPTS")),
    (("view",), ("hwpg view: error:", "TRAJECTORY")),
    (("nosuch",), ("hwpg: error:", "nosuch", "(see 'hwpg --help')")),
    (("plot", "x.h5", "--dpi", "1"), ("hwpg plot: error:", "--dpi")),
])
def test_usage_errors_are_one_line(args, words):
    r = run_hwpg(*args)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1, r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


def _stdin_plan(text: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", "-", *map(str, args)], cwd=ROOT, input=text,
                          capture_output=True, text=True, timeout=300, check=False)


def test_plan_reads_the_script_from_stdin(tmp_path):
    out = tmp_path / "in" / "w.h5"
    r = _stdin_plan((ROOT / "commands" / "hrp2-listing1.txt").read_text(), "-o", out, "-q", "--no-validate")
    assert r.returncode == 0 and r.stdout == "", r.stderr
    with h5py.File(out) as f:
        assert f.attrs["script_name"] == "<stdin>" and f.attrs["robot"] == "hrp2-lipm"  # its :robot applies
    r = _stdin_plan(":stepheight 0.05\n:stepheight -1\n", "-o", tmp_path / "bad.h5")
    assert r.returncode == 2 and r.stderr.startswith("<stdin>:2:13: error:"), r.stderr
    r = _stdin_plan(":stepheight 0.05\n")
    assert r.returncode == 2 and "needs -o FILE" in r.stderr
    r = _stdin_plan(":stepheight 0.05\n", LISTING1, "-o", tmp_path)
    assert r.returncode == 2 and "planned alone" in r.stderr
    assert not (tmp_path / "bad.h5").exists()


def test_quiet_prints_nothing_and_verbose_every_check(planned, tmp_path):
    walk = planned(LISTING1)
    for args in (("plan", LISTING1, "-o", tmp_path / "q.h5", "-q"), ("validate", walk, "-q", "--no-collision"),
                 ("view", walk, "-o", tmp_path / "q.html", "-q", "--detail", "low"),
                 ("export", walk, "--format", "csv", "-o", tmp_path / "csv", "-q")):
        r = run_hwpg(*args)
        assert r.returncode == 0 and r.stdout == "", (args, r.stdout, r.stderr)
    for command in (("plan", LISTING1, "-o", tmp_path / "v.h5"), ("validate", walk, "--no-write")):
        quiet, verbose = run_hwpg(*command), run_hwpg(*command, "-v")
        checks = [ln for ln in verbose.stdout.splitlines() if ln.startswith(("  PASS", "  FAIL", "  SKIP"))]
        assert len(checks) == 8 and all(ln.endswith(" ms]") for ln in checks), verbose.stdout
        assert not any(ln.startswith("  PASS") for ln in quiet.stdout.splitlines()), quiet.stdout


def test_batch_errors_name_their_script(tmp_path):
    # a 1.5 m step: rejected while planning (exit 3), an error whose text does not name the script
    (tmp_path / "bad.txt").write_text(":stepseq 0.0 -0.085 0.0\n 1.5 0.17 0.0\n 0.0 -0.17 0.0\n")
    (tmp_path / "good.txt").write_text((ROOT / "commands" / "hrp2-listing1.txt").read_text())
    r = run_hwpg("plan", tmp_path / "bad.txt", tmp_path / "good.txt", "-o", tmp_path / "out", "--no-validate",
                 "-j", "1")
    assert r.returncode == 3
    errors = [ln for ln in r.stderr.splitlines() if "error" in ln and "plans failed" not in ln]
    assert errors and all(str(tmp_path / "bad.txt") in ln for ln in errors), r.stderr
