"""``hwpg simulate`` on several files (a batch): the table, the summary, exit codes, where files go."""

from __future__ import annotations

import csv
import hashlib
import io
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
import trajectory_builder as tb
from conftest import run_hwpg

from hwpg_cli.batch.jobs import JobResult
from hwpg_cli.batch.progress import BatchProgress

#: attributes that say when or how fast, not what (they differ between any two runs)
CLOCK_ATTRS = {"created", "wall_time"}


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("simbatch")
    src = d / "in"
    src.mkdir()
    tb.build_talos(src / "stand.h5", "stand", duration=1.5)
    tb.build_talos(src / "push.h5", "push", duration=1.6)
    tb.build_point_mass(src / "pm.h5", steps=2)
    return d, src


def same(a, b) -> bool:
    """Bit for bit, NaN equal to NaN (a fall leaves NaN rows; a stand has fell_at NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.array_equal(a, b, equal_nan=a.dtype.kind == "f" and b.dtype.kind == "f")


def simulation_group(path: Path) -> tuple[dict, dict]:
    with h5py.File(path) as f:
        g = f["simulation"]
        data = {k: g[k][()] for k in g}
        attrs = {k: v for k, v in g.attrs.items() if k not in CLOCK_ATTRS}
    return data, attrs


def test_a_folder_is_a_batch_with_a_row_per_file_and_the_worst_exit_code(inputs):
    d, src = inputs
    out = d / "out"
    out.mkdir()
    before = {p.name: digest(p) for p in src.iterdir()}
    r = run_hwpg("simulate", src, "-o", out, "-j", "2", "--summary", out / "s.csv")
    # pm.h5 is a point-mass plan (bad input, 2) and outranks push.h5's fall (3)
    assert r.returncode == 2, r.stderr
    rows = list(csv.DictReader((out / "s.csv").open()))
    assert [(Path(row["script"]).name, row["exit_code"], row["verdict"]) for row in rows] == [
        ("pm.h5", "2", "bad input"), ("push.h5", "3", "fell"), ("stand.h5", "0", "ok")]
    assert rows[1]["simulation"].startswith("fell at ") and rows[2]["simulation"] == "stood"
    assert sorted(p.name for p in out.iterdir()) == ["push.h5", "s.csv", "stand.h5"]  # a fall is written too
    assert {p.name: digest(p) for p in src.iterdir()} == before, "-o leaves the inputs alone"
    assert "simulation" in r.stdout.splitlines()[-4] and "stood" in r.stdout  # the table's header, a row
    errs = r.stderr.strip().splitlines()
    assert errs[-1] == "hwpg: error: 2 of 3 simulations failed"
    assert any("pm.h5" in e and "point-mass" in e for e in errs)
    assert "\r" not in r.stderr, "no progress line when stderr is piped"


def test_a_batch_replay_is_the_single_replay(inputs, tmp_path):
    d, src = inputs
    single = tmp_path / "single.h5"
    assert run_hwpg("simulate", src / "stand.h5", "-o", single, "-q").returncode == 0
    batch = d / "out" / "stand.h5"
    if not batch.exists():  # the folder test did not run first
        (d / "out").mkdir(exist_ok=True)
        assert run_hwpg("simulate", src / "stand.h5", src / "push.h5", "-o", d / "out", "-q").returncode == 3
    a, a_attrs = simulation_group(single)
    b, b_attrs = simulation_group(batch)
    assert a.keys() == b.keys() and a_attrs.keys() == b_attrs.keys()
    for k in a:
        assert same(a[k], b[k]), k  # bit for bit
    assert [k for k in a_attrs if not same(a_attrs[k], b_attrs[k])] == []


def test_without_o_each_file_gets_its_group_in_place(inputs, tmp_path):
    _, src = inputs
    for name in ("stand.h5", "push.h5"):
        shutil.copy(src / name, tmp_path / name)
    r = run_hwpg("simulate", tmp_path / "stand.h5", tmp_path / "push.h5", "-q")
    assert r.returncode == 3, r.stderr
    assert r.stdout == ""
    for name, verdict in (("stand.h5", "stood"), ("push.h5", "fell")):
        with h5py.File(tmp_path / name) as f:
            assert f["simulation"].attrs["verdict"] == verdict
            assert "joints/q" in f  # the plan is still there
    assert sorted(p.name for p in tmp_path.iterdir()) == ["push.h5", "stand.h5"]  # no temporary file left


@pytest.mark.parametrize("args, message", [
    (("--gui",), "--gui, --frames and --gif replay one file"),
    (("--gif", "x.gif"), "--gui, --frames and --gif replay one file"),
    (("-o", "README.md"), "exists and is not a folder"),  # several files: -o is a folder
    (("--summary", "s.txt"), "expected a .json or .csv"),
    (("--fail-fast", "--keep-going"), "exclude each other"),
])
def test_bad_batch_options_exit_2_before_any_replay(inputs, args, message):
    _, src = inputs
    r = run_hwpg("simulate", src / "stand.h5", src / "push.h5", *args)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_o_names_a_folder_that_is_created_for_several_files(inputs, tmp_path):
    _, src = inputs
    out = tmp_path / "new" / "sims"
    r = run_hwpg("simulate", src / "stand.h5", src / "pm.h5", "-o", out, "-q")
    assert r.returncode == 2, r.stderr  # pm.h5: a point-mass plan
    assert sorted(p.name for p in out.iterdir()) == ["stand.h5"]


def test_an_empty_folder_and_twice_the_same_file_are_bad_input(inputs, tmp_path):
    _, src = inputs
    r = run_hwpg("simulate", tmp_path)
    assert r.returncode == 2 and "no .h5 file" in r.stderr
    r = run_hwpg("simulate", src / "stand.h5", src / "stand.h5")
    assert r.returncode == 2 and "the same file" in r.stderr


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def row(code: int) -> JobResult:
    return JobResult("a.txt", "a.h5", "", code, "ok" if code == 0 else "rejected", 1.0, 10, "")


def test_progress_line_counts_done_failed_rate_and_time_left():
    stream = Terminal()
    bar = BatchProgress(4, "plans", enabled=True, stream=stream)
    bar.t0 -= 2.0  # two seconds ago
    bar.update(row(0))
    bar.terminal.last -= 1.0  # redraw now (the line is redrawn at most every 0.2 s)
    bar.update(row(3))
    last = stream.getvalue().split("\r\033[K")[-1]
    assert "2/4" in last and "1 failed" in last
    rate = float(last.split("failed")[1].split("/s")[0])
    assert rate == pytest.approx(1.0, rel=0.05)  # 2 jobs in ~2 s
    assert "0:02 left" in last or "0:01 left" in last  # 2 jobs left at 1 job/s
    bar.clear()
    assert stream.getvalue().endswith("\r\033[K")


def test_progress_line_is_silent_when_disabled():
    stream = Terminal()
    bar = BatchProgress(2, "plans", enabled=False, stream=stream)
    bar.update(row(0))
    bar.close()
    assert stream.getvalue() == ""
