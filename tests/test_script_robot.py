"""``:robot``: a script says which robot it is written for; ``hwpg plan`` follows it unless ``--robot``."""

from __future__ import annotations

import json
import shutil

import h5py
from conftest import ROOT, run_hwpg

from hwpg_cli.robot.script_robot import declared_robot

WALK = (ROOT / "commands" / "hrp2-listing1.txt").read_text()


def test_the_hrp2_scripts_declare_their_robot():
    for path in sorted((ROOT / "commands").glob("*.txt")):
        declared = declared_robot(path.read_text(), str(path))
        expected = "hrp2-lipm" if path.name.startswith("hrp2-") else None
        assert (declared.name if declared else None) == expected, path.name


def test_declared_robot_is_used_and_overridden(tmp_path):
    out = tmp_path / "a.h5"
    r = run_hwpg("plan", "commands/hrp2-listing1.txt", "-o", out, "-q", "--lenient")
    assert r.returncode == 0, r.stderr
    with h5py.File(out) as f:
        assert f.attrs["robot"] == "hrp2-lipm" and not f.attrs["multibody"]
    r = run_hwpg("plan", "commands/hrp2-listing1.txt", "--robot", "talos", "-o", out, "-q", "--lenient")
    assert r.returncode == 0, r.stderr
    with h5py.File(out) as f:
        assert f.attrs["robot"] == "talos"


def test_batch_table_and_summary_name_each_plans_robot(tmp_path):
    summary = tmp_path / "out" / "summary.json"
    r = run_hwpg("plan", "commands/hrp2-listing1.txt", "commands/talos-listing1.txt", "-o", tmp_path / "out",
                 "-j", "1", "--no-validate", "--summary", summary)
    assert r.returncode == 0, r.stderr
    header, *rows = [line.split() for line in r.stdout.splitlines() if line.startswith(("script", "hrp2", "talos"))]
    col = header.index("robot")
    assert {row[0]: row[col] for row in rows} == {"hrp2-listing1.txt": "hrp2-lipm", "talos-listing1.txt": "talos"}
    records = json.loads(summary.read_text())
    assert {rec["script"].split("/")[-1]: rec["robot"] for rec in records} == {
        "hrp2-listing1.txt": "hrp2-lipm", "talos-listing1.txt": "talos"}


def test_unknown_declared_robot_is_located(tmp_path):
    script = tmp_path / "w.txt"
    script.write_text(":stepheight 0.05\n:robot nosuch\n" + WALK.replace(":robot hrp2-lipm", "#"))
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 2 and not (tmp_path / "w.h5").exists()
    assert r.stderr.startswith(f"{script}:2:8: error: :robot nosuch: unknown robot"), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_robot_file_relative_to_the_script(tmp_path):
    folder = tmp_path / "scripts"
    folder.mkdir()
    shutil.copy(ROOT / "robots" / "hrp2-lipm.toml", folder / "mine.toml")
    (folder / "w.txt").write_text(WALK.replace(":robot hrp2-lipm", ":robot mine.toml"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = run_hwpg("plan", folder / "w.txt", "-o", elsewhere / "w.h5", "-q", "--lenient", cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    with h5py.File(elsewhere / "w.h5") as f:
        assert f.attrs["robot"] == "hrp2-lipm"
