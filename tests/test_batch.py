"""Batch runs as shell scripts use them: many scripts, sweeps, parallel jobs, summaries, exit codes."""

from __future__ import annotations

import csv
import json
import os
import pty
import select
import subprocess
import sys

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_hwpg

GOOD = ":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n"
FAR = ":stepseq 0.0 -0.085 0.0 0.6 0.17 0.0 0.0 -0.17 0.0\n"   # unreachable: exit 3
TYPO = ":stepheigth 0.05\n" + GOOD                              # bad input: exit 2


@pytest.fixture
def scripts(tmp_path):
    d = tmp_path / "in"
    d.mkdir()
    for name, text in (("a", GOOD), ("b", GOOD.replace("0.2 0.17", "0.15 0.17")), ("far", FAR), ("typo", TYPO)):
        (d / f"{name}.txt").write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    return d, out


def test_batch_writes_one_file_per_script_and_a_summary(scripts):
    d, out = scripts
    r = run_hwpg("plan", d / "a.txt", d / "b.txt", "-o", out, "-j", "2", "--summary", out / "s.json")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["a.h5", "b.h5", "s.json"]
    rows = json.loads((out / "s.json").read_text())
    assert [(row["script"].endswith(n), row["exit_code"], row["verdict"]) for row, n in zip(rows, ("a.txt", "b.txt"))] \
        == [(True, 0, "ok"), (True, 0, "ok")]
    assert all(row["samples"] > 0 and row["duration"] > 0 for row in rows)
    assert "verdict" in r.stdout and "a.txt" in r.stdout  # the table


def test_batch_keeps_going_and_reports_the_worst_failure(scripts):
    d, out = scripts
    r = run_hwpg("plan", d / "a.txt", d / "far.txt", d / "typo.txt", d / "b.txt", "-o", out,
                 "--summary", out / "s.csv")
    # bad input outranks a rejected plan in the batch's exit code
    assert r.returncode == 2
    assert sorted(p.name for p in out.iterdir()) == ["a.h5", "b.h5", "s.csv"]
    rows = list(csv.DictReader((out / "s.csv").open()))
    assert [row["exit_code"] for row in rows] == ["0", "3", "2", "0"]
    assert [row["verdict"] for row in rows] == ["ok", "rejected", "bad input", "ok"]
    errs = r.stderr.strip().splitlines()
    assert any("typo.txt:1:1: error: unknown command ':stepheigth'" in e for e in errs)
    assert any("out of reach" in e for e in errs)
    assert errs[-1] == "hwpg: error: 2 of 4 plans failed"


def test_only_rejections_give_exit_3(scripts):
    d, out = scripts
    r = run_hwpg("plan", d / "a.txt", d / "far.txt", "-o", out)
    assert r.returncode == 3


def test_fail_fast_stops_at_the_first_failure(scripts):
    d, out = scripts
    r = run_hwpg("plan", d / "typo.txt", d / "a.txt", d / "b.txt", "-o", out, "-j", "1", "--fail-fast")
    assert r.returncode == 2
    assert list(out.iterdir()) == []
    assert "2 not run (--fail-fast)" in r.stderr


def test_sweep_makes_one_file_per_combination_with_its_values(scripts):
    d, out = scripts
    r = run_hwpg("plan", d / "a.txt", "--sweep", "stepheight=0.03:0.07:0.02", "--sweep", "singlesupporttime=0.7,0.8",
                 "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 6
    f = out / "a_stepheight=0.05_singlesupporttime=0.8.h5"
    assert f.name in names
    with h5py.File(f) as h:
        params = json.loads(h.attrs["parameters"])
        assert params["stepheight"] == 0.05 and params["singlesupporttime"] == 0.8
        assert h["feet/left/position"][:, 2].max() == pytest.approx(0.05, abs=1e-4)


@pytest.mark.parametrize("args, message", [
    (("--sweep", "stepheight=0.09:0.03:0.02"), "stop >= start"),
    (("--sweep", "stepheight"), "expected name=start:stop:step"),
    (("--sweep", "stepheight=a:b:c"), "three numbers"),
    (("--summary", "s.txt"), "expected a .json or .csv"),
    (("--fail-fast", "--keep-going"), "exclude each other"),
    (("-j", "0"), "0"),
])
def test_bad_batch_options_exit_2(scripts, args, message):
    d, out = scripts
    r = run_hwpg("plan", d / "a.txt", "-o", out, *args)
    assert r.returncode == 2 and message in r.stderr
    assert list(out.iterdir()) == []


def test_several_scripts_create_their_folder(scripts, tmp_path):
    d, _ = scripts
    r = run_hwpg("plan", d / "a.txt", d / "b.txt", "-o", tmp_path / "new" / "plans", "--no-validate")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "new" / "plans").iterdir()) == ["a.h5", "b.h5"]


def _datasets(path):
    out = {}
    with h5py.File(path) as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
        attrs = {k: v for k, v in f.attrs.items() if k != "created"}
    return out, attrs


def test_plans_are_deterministic_across_runs_and_job_counts(scripts, tmp_path):
    d, _ = scripts
    dirs = []
    for i, jobs in enumerate(("1", "2", "2")):
        o = tmp_path / f"run{i}"
        o.mkdir()
        r = run_hwpg("plan", d / "a.txt", d / "b.txt", "-o", o, "-j", jobs, "-q")
        assert r.returncode == 0, r.stderr
        dirs.append(o)
    for name in ("a.h5", "b.h5"):
        ref, ref_attrs = _datasets(dirs[0] / name)
        for o in dirs[1:]:
            other, attrs = _datasets(o / name)
            assert attrs.keys() == ref_attrs.keys()
            assert all(np.array_equal(attrs[k], ref_attrs[k]) for k in attrs)
            assert other.keys() == ref.keys()
            for k in ref:  # bit for bit; NaN where a series is undefined (self_collision far from contact)
                assert np.array_equal(ref[k], other[k], equal_nan=ref[k].dtype.kind == "f"), k


def test_a_terminal_shows_one_batch_progress_line_and_no_per_plan_line(scripts):
    d, out = scripts
    master, slave = pty.openpty()
    env = dict(os.environ, HWPG_PROGRESS_DELAY="0")  # a single plan would draw its own line at once
    r = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", d / "a.txt", d / "far.txt", "-o", out, "-j", "2"],
                       cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL,
                       timeout=300, check=False)
    os.close(slave)
    err = b""
    while select.select([master], [], [], 0)[0]:
        try:
            chunk = os.read(master, 1 << 16)
        except OSError:  # the child's end is closed and drained
            break
        if not chunk:
            break
        err += chunk
    os.close(master)
    assert r.returncode == 3
    assert b"plans [" in err and b"0/2  0 failed" in err and b"2/2  1 failed" in err and b" left" in err
    assert b"planning " not in err, "the workers draw no line of their own"
    assert err.split(b" left")[-1].startswith(b"\r\x1b[K")  # erased before the table
