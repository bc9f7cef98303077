"""``hwpg export``: the files read back agree with the HDF5 to the printed precision.

The waist-frame ZMP and the waist angles are checked with this file's own
quaternion algebra (Hamilton products), not the package's rotation matrices.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import run_hwpg

SCRIPT = "commands/talos-listing1.txt"
POS_TOL = 0.5e-10 + 1e-15  # %.10f
TIME_TOL = 0.5e-6 + 1e-15  # %.6f


@pytest.fixture(scope="module")
def plan(planned):
    return planned(SCRIPT)


@pytest.fixture(scope="module")
def walk(plan):
    with h5py.File(plan, "r") as f:
        return {"time": f["time"][()], "q": f["joints/q"][()], "names": list(f["joints"].attrs["joint_names"]),
                "zmp": f["zmp/reference"][()], "target_waist": f["zmp/target_waist"][()],
                "left": f["feet/left/contact"][()], "right": f["feet/right/contact"][()]}


@pytest.fixture(scope="module")
def hrpsys(plan, tmp_path_factory):
    prefix = tmp_path_factory.mktemp("hrpsys") / "walk"
    r = run_hwpg("export", plan, "--format", "hrpsys", "-o", prefix)
    assert r.returncode == 0, r.stderr
    return prefix, r.stdout.split()


# -- an independent quaternion algebra (x, y, z, w) ------------------------------------------------

def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by the unit quaternion: q v q*."""
    conj = quat * np.array([-1, -1, -1, 1])
    pure = np.concatenate([v, np.zeros(v.shape[:-1] + (1,))], axis=-1)
    return _qmul(_qmul(quat, pure), conj)[..., :3]


def _quat_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll) as a quaternion product."""
    def axis(angle, i):
        q = np.zeros(angle.shape + (4,))
        q[..., i], q[..., 3] = np.sin(angle / 2), np.cos(angle / 2)
        return q
    r, p, y = rpy[:, 0], rpy[:, 1], rpy[:, 2]
    return _qmul(axis(y, 2), _qmul(axis(p, 1), axis(r, 0)))


# -- hrpsys --------------------------------------------------------------------------------------------

def test_hrpsys_files_and_printed_paths(hrpsys):
    prefix, printed = hrpsys
    expected = [str(prefix) + s for s in (".pos", ".joints", ".zmp", ".waist", ".optionaldata")]
    assert printed == expected
    assert not [p for p in prefix.parent.iterdir() if p.name.startswith(".hwpg-tmp-")]


def test_pos_reads_back_with_time_first_and_joint_order(hrpsys, walk):
    prefix, _ = hrpsys
    pos = np.loadtxt(f"{prefix}.pos")
    names = Path(f"{prefix}.joints").read_text().split()
    assert names == walk["names"][1:] and len(names) == walk["q"].shape[1] - 7
    assert pos.shape == (walk["time"].shape[0], 1 + len(names))
    assert np.all(np.diff(pos[:, 0]) > 0)
    np.testing.assert_allclose(pos[:, 0], walk["time"], rtol=0, atol=TIME_TOL)
    np.testing.assert_allclose(pos[:, 1:], walk["q"][:, 7:], rtol=0, atol=POS_TOL)


def test_zmp_in_the_waist_frame_against_an_independent_transformation(hrpsys, walk):
    prefix, _ = hrpsys
    zmp = np.loadtxt(f"{prefix}.zmp")
    q = walk["q"]
    quat = q[:, 3:7] / np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    world = np.column_stack([walk["zmp"], np.zeros(len(q))])  # the reference ZMP, on the ground
    conj = quat * np.array([-1, -1, -1, 1])
    expected = _rotate(conj, world - q[:, :3])  # R_waist^T (p_zmp - p_waist)
    assert np.all(np.diff(zmp[:, 0]) > 0)
    np.testing.assert_allclose(zmp[:, 0], walk["time"], rtol=0, atol=TIME_TOL)
    np.testing.assert_allclose(zmp[:, 1:], expected, rtol=0, atol=POS_TOL + 1e-12)
    # and the file's own /zmp/target_waist is that too
    np.testing.assert_allclose(walk["target_waist"], expected, rtol=0, atol=1e-12)
    assert np.all(np.abs(zmp[:, 3] + q[:, 2]) < 0.02)  # the ground is about the waist height below


def test_waist_position_and_roll_pitch_yaw(hrpsys, walk):
    prefix, _ = hrpsys
    waist = np.loadtxt(f"{prefix}.waist")
    q = walk["q"]
    np.testing.assert_allclose(waist[:, 0], walk["time"], rtol=0, atol=TIME_TOL)
    np.testing.assert_allclose(waist[:, 1:4], q[:, :3], rtol=0, atol=POS_TOL)
    # the angles rebuild the free flyer's orientation (compare rotated axes: sign-free)
    back = _quat_from_rpy(waist[:, 4:7])
    quat = q[:, 3:7] / np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    for e in np.eye(3):
        v = np.broadcast_to(e, (len(q), 3))
        np.testing.assert_allclose(_rotate(back, v), _rotate(quat, v), rtol=0, atol=1e-9)


def test_optionaldata_contacts_and_remaining_times(hrpsys, walk):
    prefix, _ = hrpsys
    od = np.loadtxt(f"{prefix}.optionaldata")
    t = walk["time"]
    assert od.shape == (t.shape[0], 1 + 8)  # rleg lleg rarm larm, then their remaining times
    np.testing.assert_allclose(od[:, 0], t, rtol=0, atol=TIME_TOL)
    np.testing.assert_array_equal(od[:, 1], walk["right"].astype(float))
    np.testing.assert_array_equal(od[:, 2], walk["left"].astype(float))
    np.testing.assert_array_equal(od[:, 3:5], 0.0)
    for col, flags in ((5, walk["right"]), (6, walk["left"])):
        for k in range(0, t.shape[0], 97):
            later = np.flatnonzero(flags[k:] != flags[k])
            change = t[k + later[0]] if later.size else t[-1]
            assert od[k, col] == pytest.approx(change - t[k], abs=TIME_TOL)
    np.testing.assert_allclose(od[:, 7], t[-1] - t, atol=TIME_TOL)


def test_hrpsys_of_a_point_mass_plan_is_refused_and_csv_works(planned, tmp_path):
    pm = planned("commands/hrp2-listing1.txt", "--robot", "hrp2-lipm", "--lenient")
    r = run_hwpg("export", pm, "--format", "hrpsys", "-o", tmp_path / "pm")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "needs joint" in r.stderr and "csv" in r.stderr
    assert list(tmp_path.iterdir()) == []
    r = run_hwpg("export", pm, "--format", "csv", "-o", tmp_path / "csv")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "csv" / "zmp.csv").is_file() and not (tmp_path / "csv" / "joints.csv").exists()


def test_hrpsys_export_is_all_or_nothing(plan, tmp_path):
    from hwpg_cli.errors import HwpgError
    from hwpg_cli.io.export_hrpsys import export_hrpsys
    from hwpg_cli.io.trajectory_file import open_trajectory

    prefix = tmp_path / "walk"
    (tmp_path / "walk.pos").write_text("old\n")
    (tmp_path / "walk.zmp").mkdir()  # one target cannot be written
    with open_trajectory(plan) as f, pytest.raises(HwpgError):
        export_hrpsys(f, prefix)
    assert (tmp_path / "walk.pos").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.pos", "walk.zmp"]


def test_export_of_a_bad_file_exits_2(tmp_path):
    bad = tmp_path / "x.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    for fmt in ("hrpsys", "csv"):
        r = run_hwpg("export", bad, "--format", fmt, "-o", tmp_path / "out")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.h5"]


# -- csv ---------------------------------------------------------------------------------------------

HEADER = re.compile(r"^(?P<name>.+) \[(?P<unit>.*)\]$")


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    cells = [HEADER.match(h) for h in rows[0]]
    assert all(cells), rows[0]
    return [(m["name"], m["unit"]) for m in cells], rows[1:]


def test_csv_reads_back_exactly(plan, tmp_path):
    from hwpg_cli.io.export_csv import export_csv
    from hwpg_cli.io.trajectory_file import open_trajectory

    with open_trajectory(plan) as f:
        paths = export_csv(f, tmp_path / "csv")
        names = {p.name for p in paths}
        assert {"com.csv", "zmp.csv", "feet_left.csv", "feet_right.csv", "joints.csv", "footsteps.csv",
                "joints_limits.csv", "attributes.csv"} <= names
        t = f["time"][()]
        joint_names = list(f["joints"].attrs["joint_names"])
        for group, members in (("com", ("position", "velocity", "acceleration", "yaw")),
                               ("zmp", ("reference", "multibody", "target_waist")),
                               ("feet_left", ("position", "orientation", "contact"))):
            header, rows = _read_csv(tmp_path / "csv" / f"{group}.csv")
            assert header[0] == ("time", "s")
            table = np.array(rows, dtype=float)
            np.testing.assert_array_equal(table[:, 0], t)
            assert np.all(np.diff(table[:, 0]) > 0)
            cols = [h[0] for h in header]
            for m in members:
                d = f[f"{group.replace('_', '/')}/{m}"]
                v = d[()].reshape(len(t), -1).astype(float)
                suffixes = {1: [""], 2: ["_x", "_y"], 3: ["_x", "_y", "_z"], 4: ["_qx", "_qy", "_qz", "_qw"]}
                idx = [cols.index(m + sfx) for sfx in suffixes[v.shape[1]]]
                np.testing.assert_array_equal(table[:, idx], v)  # repr round-trips exactly
                units = {header[i][1] for i in idx}
                assert units == {d.attrs["units"] or "-"}
        header, rows = _read_csv(tmp_path / "csv" / "joints.csv")
        cols = [h[0] for h in header]
        q = np.array(rows, dtype=float)[:, [cols.index(f"q_{n}") for n in joint_names[1:]]]
        np.testing.assert_array_equal(q, f["joints/q"][()][:, 7:])
        assert header[cols.index("q_leg_left_4_joint")][1] == "rad"
        assert header[cols.index("q_root_joint_x")][1] == "m"
        header, rows = _read_csv(tmp_path / "csv" / "footsteps.csv")
        assert len(rows) == f["footsteps/position"].shape[0]
        cols = [h[0] for h in header]
        np.testing.assert_array_equal(np.array(rows, dtype=float)[:, cols.index("t_land")], f["footsteps/t_land"][()])
        header, rows = _read_csv(tmp_path / "csv" / "joints_limits.csv")
        assert [r[0] for r in rows] == joint_names[1:]
    with open(tmp_path / "csv" / "attributes.csv", newline="") as fh:
        attrs = {(r[0], r[1]): r[2] for r in csv.reader(fh)}
    assert attrs[("/", "robot")] == "talos"
    assert float(attrs[("/footsteps", "sole_xmin")]) == -0.111
    assert attrs[("/", "script")].startswith("# The paper's listing 1")
