"""A plan that fails a validation check is not a success: exit codes, files and messages, by real subprocesses.

The failing plan is listing 1 with jrl-walkgen's ZMP smoothing (its multibody ZMP
leaves the support polygon after each lift-off, tests/test_talos_physics.py);
the passing one is listing 1 as printed.
"""

from __future__ import annotations

import json
import shutil

import h5py
import pytest
from conftest import ROOT, run_hwpg

LISTING1 = ROOT / "commands" / "talos-listing1.txt"
JRL = ("--set", "zmpsmoothing=jrl-walkgen")


def _passed(path) -> bool:
    with h5py.File(path, "r") as f:
        return bool(f["validation"].attrs["passed"])


@pytest.fixture(scope="module")
def failing(tmp_path_factory):
    """(completed process, output path) of the failing plan, default options."""
    out = tmp_path_factory.mktemp("verdict") / "walk.h5"
    return run_hwpg("plan", LISTING1, "-o", out, *JRL), out


def test_a_failed_check_exits_3_and_keeps_the_file_to_look_at(failing):
    r, out = failing
    assert r.returncode == 3
    # the summary as usual on stdout, the failed check named in one line on stderr
    assert "validation: FAIL: 1 of 8 checks failed (zmp_support)" in r.stdout
    assert "FAIL  zmp_support" in r.stdout
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("hwpg: error: ")
    assert "fails validation (zmp_support)" in r.stderr and "multibody ZMP margin -" in r.stderr
    assert str(out) in r.stderr and "--lenient" in r.stderr
    # written whole, with the report saying why
    assert out.is_file() and not _passed(out)


def test_quiet_still_prints_the_failure(tmp_path):
    out = tmp_path / "walk.h5"
    r = run_hwpg("plan", LISTING1, "-o", out, "-q", *JRL)
    assert r.returncode == 3 and r.stdout == ""
    assert "zmp_support" in r.stderr and out.is_file()


def test_lenient_keeps_todays_behaviour(tmp_path):
    out = tmp_path / "walk.h5"
    r = run_hwpg("plan", LISTING1, "-o", out, "--lenient", *JRL)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "" and "validation: FAIL" in r.stdout and not _passed(out)


def test_strict_writes_no_file_and_keeps_what_was_there(tmp_path):
    out = tmp_path / "walk.h5"
    out.write_bytes(b"the user's file")
    r = run_hwpg("plan", LISTING1, "-o", out, "--strict", *JRL)
    assert r.returncode == 3 and "zmp_support" in r.stderr and "--strict" in r.stderr
    assert out.read_bytes() == b"the user's file"


def test_strict_and_lenient_exclude_each_other(tmp_path):
    r = run_hwpg("plan", LISTING1, "-o", tmp_path / "w.h5", "--strict", "--lenient")
    assert r.returncode == 2 and "--strict and --lenient" in r.stderr
    assert not (tmp_path / "w.h5").exists()


def test_the_quick_start_passes(tmp_path):
    # README: pip install . && hwpg plan commands/talos-listing1.txt -o walk.h5
    r = run_hwpg("plan", "commands/talos-listing1.txt", "-o", tmp_path / "walk.h5")
    assert r.returncode == 0, r.stderr
    assert "validation: PASS: 8 of 8 checks passed" in r.stdout and _passed(tmp_path / "walk.h5")


def test_batch_verdict_column_and_exit_code(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text(":zmpsmoothing jrl-walkgen\n" + LISTING1.read_text())
    good = tmp_path / "good.txt"
    shutil.copyfile(LISTING1, good)
    out = tmp_path / "out"
    out.mkdir()
    r = run_hwpg("plan", good, bad, "-o", out, "-j", "2", "--summary", out / "s.json", timeout=600)
    assert r.returncode == 3
    lines = r.stdout.splitlines()
    head = next(ln for ln in lines if ln.startswith("script"))
    rows = {ln.split()[0]: ln for ln in lines if ln.startswith(("good.txt", "bad.txt"))}

    def cell(row: str, column: str) -> str:
        return row[head.index(column):].split()[0]

    assert (cell(rows["good.txt"], "exit"), cell(rows["good.txt"], "verdict")) == ("0", "ok")
    assert (cell(rows["bad.txt"], "exit"), cell(rows["bad.txt"], "verdict")) == ("3", "invalid")
    assert "FAIL (zmp_support)" in rows["bad.txt"]
    assert "fails validation (zmp_support)" in r.stderr
    summary = {s["script"].rsplit("/", 1)[-1]: s for s in json.loads((out / "s.json").read_text())}
    assert summary["bad.txt"]["verdict"] == "invalid" and summary["bad.txt"]["exit_code"] == 3
    # both files are there, the invalid one to look at
    assert _passed(out / "good.h5") and not _passed(out / "bad.h5")


def test_help_says_when_a_file_is_written():
    r = run_hwpg("plan", "--help")
    text = " ".join(r.stdout.split())
    assert "--lenient" in text and "The file is written when the plan succeeds, and when it fails a validation check" \
        in text and "--strict: no file" in text


def test_simulation_of_an_invalid_plan_says_so(failing, tmp_path):
    _, out = failing
    copy = tmp_path / "walk.h5"
    shutil.copyfile(out, copy)
    r = run_hwpg("simulate", copy, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = {ln.split()[0]: ln for ln in r.stdout.splitlines()[1:]}
    assert "stood" in lines["verdict"]
    assert "FAIL (zmp_support)" in lines["validation"] and "does not make it valid" in lines["validation"]
