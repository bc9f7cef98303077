"""``hwpg validate`` and the validation library, on real plans and on deliberately broken copies.

Independent truths: support polygons from scipy's ConvexHull (not the package's
hull), lift-off times from /footsteps, joint limits read from the file, and
files broken by hand with h5py.
"""

from __future__ import annotations

import json
import shutil

import h5py
import numpy as np
import pytest
from conftest import run_hwpg
from scipy.spatial import ConvexHull

from hwpg_cli.validation import Thresholds, inputs_from_file, run_checks, validate_file

SCRIPT = "commands/talos-listing1.txt"
ALL_CHECKS = {"zmp_support", "joint_limits", "joint_velocities", "stance_sliding", "foot_clearance",
              "feet_tracking", "leg_reach", "self_collision"}


@pytest.fixture(scope="module")
def plan20(planned):
    """Listing 1 as printed (20 ms double support) with jrl-walkgen's lagging ZMP smoothing: a failing plan."""
    return planned(SCRIPT, "--set", "zmpsmoothing=jrl-walkgen", "--lenient")


@pytest.fixture(scope="module")
def plan50(planned):
    """Listing 1 with a 50 ms double support: a plan that passes every check."""
    return planned(SCRIPT, "--set", "doublesupporttime=0.05")


@pytest.fixture(scope="module")
def report50(plan50, tmp_path_factory):
    copy = tmp_path_factory.mktemp("v50") / "plan50.h5"
    shutil.copyfile(plan50, copy)
    return validate_file(copy), copy


def _copy(src, tmp_path, name="copy.h5"):
    dst = tmp_path / name
    shutil.copyfile(src, dst)
    return dst


def _margin_scipy(f, k: int, zmp: np.ndarray) -> float:
    """Signed distance of ``zmp`` to the support polygon at sample k, with scipy's hull."""
    a = f["footsteps"].attrs
    corners = np.array([[a["sole_xmin"], a["sole_ymin"]], [a["sole_xmax"], a["sole_ymin"]],
                        [a["sole_xmax"], a["sole_ymax"]], [a["sole_xmin"], a["sole_ymax"]]])
    pts = []
    for side in ("left", "right"):
        if f[f"feet/{side}/contact"][k]:
            x, y, z, w = f[f"feet/{side}/orientation"][k]
            yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            c, s = np.cos(yaw), np.sin(yaw)
            pts.append(corners @ np.array([[c, s], [-s, c]]) + f[f"feet/{side}/position"][k][:2])
    pts = np.vstack(pts)
    hull = ConvexHull(pts)
    s = hull.equations[:, :2] @ zmp + hull.equations[:, 2]
    if s.max() <= 0:
        return float(-s.max())
    # outside: distance to the hull's edges
    V = pts[hull.vertices]
    d = []
    for p, q in zip(V, np.roll(V, -1, axis=0)):
        t = np.clip(np.dot(zmp - p, q - p) / np.dot(q - p, q - p), 0, 1)
        d.append(np.linalg.norm(zmp - (p + t * (q - p))))
    return -float(min(d))


# --------------------------------------------------------------------------- real plans


def test_listing1_reports_the_liftoff_zmp_excursion_as_a_failure(plan20, tmp_path):
    path = _copy(plan20, tmp_path)
    report = validate_file(path)
    zmp = report["zmp_support"]
    assert zmp.status == "fail" and not report.passed
    assert [c.name for c in report.failed] == ["zmp_support"], report.summary_lines()
    with h5py.File(path, "r") as f:
        t = f["time"][()]
        k = int(np.argmin(np.abs(t - zmp.time)))
        # the worst margin, recomputed with scipy's hull, and where it happens
        assert zmp.value == pytest.approx(_margin_scipy(f, k, f["zmp/multibody"][k]), abs=1e-9)
        assert -0.08 < zmp.value < 0
        lifts = f["footsteps/t_liftoff"][()]
        since = zmp.time - lifts[lifts <= zmp.time + 1e-9].max()
        assert 0 <= since <= 3 * f.attrs["control_period"] + 1e-9
        # every sample outside is one of the three after a lift-off
        m = f["validation/zmp_support"][()]
        outside = t[m < 0]
        assert outside.size > 0
        for tt in outside:
            assert tt - lifts[lifts <= tt + 1e-9].max() <= 3 * f.attrs["control_period"] + 1e-9
        g = f["validation"]
        assert not g.attrs["passed"] and g.attrs["failed"] == "zmp_support"
        assert "FAIL" in g.attrs["verdict"]
        checks = {c["name"]: c for c in json.loads(g.attrs["checks"])}
        assert set(checks) == ALL_CHECKS
        assert checks["zmp_support"]["value"] == pytest.approx(zmp.value)
    assert "within 3 samples after a lift-off" in zmp.message


def test_longer_double_support_passes_every_check(report50):
    report, path = report50
    assert report.passed, "\n".join(report.summary_lines())
    assert {c.name for c in report.checks} == ALL_CHECKS
    assert all(c.status == "pass" for c in report.checks)
    assert report["zmp_support"].value > 0.005
    assert 0.005 < report["self_collision"].value < 0.03  # thighs about 12 mm apart
    assert 0.8 < report["leg_reach"].value < 1.0
    assert report["feet_tracking"].value < 1e-6
    assert report["stance_sliding"].value == 0.0
    with h5py.File(path, "r") as f:
        n = f["time"].shape[0]
        for c in report.checks:
            d = f[f"validation/{c.name}"]
            assert d.shape[0] == n and d.dims[0].keys() == ["time"]
            assert d.attrs["status"] == "pass" and d.attrs["units"] == c.units
        assert f["validation"].attrs["passed"]
        k = int(np.argmin(f["validation/zmp_support"][()]))
        assert report["zmp_support"].value == pytest.approx(_margin_scipy(f, k, f["zmp/multibody"][k]), abs=1e-9)


def test_self_collision_series_is_a_lower_bound_with_its_flags(report50):
    """The file's series against the exhaustive check: the distance where flagged exact, a
    lower bound elsewhere, never NaN, its minimum the check's value."""
    report, path = report50
    with h5py.File(path, "r") as f:
        bound, exact = f["validation/self_collision"][()], f["validation/self_collision_exact"][()]
        assert exact.dtype == bool and exact.shape == bound.shape and f["validation/self_collision_exact"].dims[0]
        data, attrs = inputs_from_file(f)
    full = run_checks(data, attrs, thresholds=Thresholds(collision_stride=1), only=["self_collision"])
    ref = full["self_collision"].series
    assert np.isfinite(bound).all() and exact.any() and not exact.all()
    gjk = 2e-6  # GJK's tolerance (1e-6 m) on either distance: it warm-starts from a pair's last query
    np.testing.assert_allclose(bound[exact], ref[exact], rtol=0, atol=gjk)
    assert (bound <= ref + gjk).all() and bound.min() == report["self_collision"].value
    assert full["self_collision"].exact.all()  # the exhaustive check measures everything


def test_zmp_support_margin_of_every_sample_is_scipys(plan20):
    """The vectorised margins (all support phases at once) against scipy's hull sample by
    sample, every 7th sample and every sample where the ZMP is outside."""
    with h5py.File(plan20, "r") as f:
        m, zmp = f["validation/zmp_support"][()], f["zmp/multibody"][()]
        outside = np.flatnonzero(m < 0)
        assert outside.size > 0  # the plan fails the check: the outside branch is tested too
        for k in sorted(set(range(0, m.shape[0], 7)) | set(outside.tolist())):
            assert m[k] == pytest.approx(_margin_scipy(f, k, zmp[k]), abs=1e-12)


def test_joint_on_its_limit_in_the_reference_pose_is_tolerated(report50):
    report, path = report50
    c = report["joint_limits"]
    assert c.status == "pass" and c.value == 0.0  # Talos's grippers sit exactly on their upper limit
    assert "gripper_left_joint" in c.message and "gripper_right_joint" in c.message


def test_point_mass_plan_checks_the_zmp_reference(planned, tmp_path):
    path = _copy(planned("commands/hrp2-listing1.txt", "--robot", "hrp2-lipm", "--lenient"), tmp_path)
    report = validate_file(path)
    assert report.zmp_source == "zmp/reference"
    assert "ZMP reference" in report["zmp_support"].message
    for name in ("joint_limits", "joint_velocities", "feet_tracking", "leg_reach", "self_collision"):
        assert report[name].status == "skip"
    assert report["stance_sliding"].status == report["foot_clearance"].status == "pass"
    with h5py.File(path, "r") as f:
        assert "validation/zmp_support" in f and "validation/leg_reach" not in f


def test_library_on_data_in_memory_matches_the_file(report50, plan50):
    report, _ = report50
    with h5py.File(plan50, "r") as f:
        data, attrs = inputs_from_file(f)
    mem = run_checks(data, attrs, only=["zmp_support", "joint_limits", "leg_reach"])
    assert [c.name for c in mem.checks] == ["zmp_support", "joint_limits", "leg_reach"]
    for c in mem.checks:
        np.testing.assert_array_equal(c.series, report[c.name].series)
        assert c.value == report[c.name].value
    ds = report.datasets()
    assert set(ds) == {f"validation/{n}" for n in ALL_CHECKS} | {"validation/self_collision_exact"}
    assert ds["validation/leg_reach"].attrs["columns"] == "left,right"
    lines = report.summary_lines()
    assert lines[0].startswith("validation: PASS") and len(lines) == 1 + len(ALL_CHECKS)


def test_every_sample_collision_pass_agrees_with_the_two_pass_default(report50, plan50):

    with h5py.File(plan50, "r") as f:
        data, attrs = inputs_from_file(f)
    full = run_checks(data, attrs, thresholds=Thresholds(collision_stride=1), only=["self_collision"])
    c, d = full["self_collision"], report50[0]["self_collision"]
    # GJK warm-starts from the previous query of a pair, so the passes agree to rounding
    assert c.value == pytest.approx(d.value, abs=1e-12) and c.time == d.time


# --------------------------------------------------------------------------- broken copies


def _names(f) -> list[str]:
    return list(f["joints"].attrs["joint_names"])


def _contact_run(f, side: str, which: int = 1) -> tuple[int, int]:
    c = f[f"feet/{side}/contact"][()].astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, c, 0]))
    return int(edges[2 * which]), int(edges[2 * which + 1])


def _break_zmp(f):
    f["zmp/multibody"][1000:1010, 0] += 0.3
    return 1000, 1010


def _break_stance(f):
    a, b = _contact_run(f, "left")
    f["feet/left/position"][a + 20:b, 0] += 0.01  # the sole slides 1 cm while it supports
    return a + 20, b


def _break_joint_limit(f):
    i = _names(f).index("head_1_joint") - 1
    up = f["joints/limits/upper"][i]
    f["joints/q"][500:510, 7 + i] = up + 0.05
    return 500, 510


def _break_velocity(f):
    i = _names(f).index("arm_left_4_joint") - 1
    f["joints/v"][800, 6 + i] = 2 * f["joints/limits/velocity"][i]
    return 800, 801


def _break_swing_below_ground(f):
    c = f["feet/right/contact"][()]
    swing = np.flatnonzero(~c)
    k = int(swing[len(swing) // 3])
    f["feet/right/position"][k:k + 5, 2] = -0.01
    return k, k + 5


def _break_cross_feet(f):
    i = _names(f).index("leg_left_2_joint") - 1  # left hip roll: the left leg swings across the right
    f["joints/q"][700:760, 7 + i] = -0.3
    return 700, 760


def _break_reach(f):
    f["joints/q"][300:320, 2] += 0.15  # the waist 15 cm higher: the legs cannot reach the feet
    return 300, 320


def _break_tracking(f):
    i = _names(f).index("leg_right_4_joint") - 1
    f["joints/q"][1200:1210, 7 + i] += 0.05  # a knee off by 0.05 rad, within its limits
    return 1200, 1210


BREAKS = {
    "zmp_support": (_break_zmp, "lt", 0.0),
    "stance_sliding": (_break_stance, "gt", 0.009),
    "joint_limits": (_break_joint_limit, "lt", -0.049),
    "joint_velocities": (_break_velocity, "lt", 0.0),
    "foot_clearance": (_break_swing_below_ground, "lt", -0.0099),
    "self_collision": (_break_cross_feet, "lt", 0.0),
    "leg_reach": (_break_reach, "gt", 1.0),
    "feet_tracking": (_break_tracking, "gt", 1e-3),
}


@pytest.mark.parametrize("check", list(BREAKS))
def test_each_check_fails_on_a_broken_file(plan50, tmp_path, check):
    breaker, op, bound = BREAKS[check]
    path = _copy(plan50, tmp_path)
    with h5py.File(path, "r+") as f:
        a, b = breaker(f)
        t = f["time"][()]
    report = validate_file(path, write=False)
    c = report[check]
    assert c.status == "fail", c.message
    assert (c.value < bound) if op == "lt" else (c.value > bound), c.message
    assert t[a] - 1e-9 <= c.time <= t[b - 1] + 1e-9, c.message
    if check in ("zmp_support", "joint_velocities", "joint_limits"):
        # these breaks touch nothing the other checks read
        assert [x.name for x in report.failed] == [check]
    if check == "foot_clearance":  # /feet moved, not the joints: the kinematics no longer agree either
        assert [x.name for x in report.failed] == [check, "feet_tracking"]


# --------------------------------------------------------------------------- the command


def test_validate_command_exit_codes_and_output(plan20, plan50, tmp_path):
    bad = _copy(plan20, tmp_path, "bad.h5")
    good = _copy(plan50, tmp_path, "good.h5")
    r = run_hwpg("validate", bad)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("validation: FAIL") and "zmp_support" in r.stdout
    r = run_hwpg("validate", "--strict", "--no-collision", bad)
    assert r.returncode == 3
    assert r.stderr.strip().count("\n") == 0 and "zmp_support" in r.stderr
    r = run_hwpg("validate", "--strict", good)
    assert r.returncode == 0, r.stderr
    assert "validation: PASS" in r.stdout
    with h5py.File(good, "r") as f:
        assert f["validation"].attrs["passed"]


def test_no_write_leaves_the_file_untouched_and_revalidation_does_not_grow_it(plan20, tmp_path):
    path = _copy(plan20, tmp_path)
    before = path.read_bytes()
    r = run_hwpg("validate", "--no-write", "--no-collision", path)
    assert r.returncode == 0
    assert path.read_bytes() == before
    validate_file(path)
    size = path.stat().st_size
    validate_file(path)
    assert path.stat().st_size == size
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".hwpg-tmp-")]


def test_bad_files_exit_2_with_one_line(plan20, tmp_path):
    text = tmp_path / "notes.h5"
    text.write_text("not an HDF5 file\n")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(plan20.read_bytes()[: plan20.stat().st_size // 2])
    future = _copy(plan20, tmp_path, "future.h5")
    with h5py.File(future, "r+") as f:
        f.attrs["format_version"] = 99
    missing_ds = _copy(plan20, tmp_path, "missing.h5")
    with h5py.File(missing_ds, "r+") as f:
        del f["joints/q"]
    for path in (text, foreign, truncated, future, missing_ds, tmp_path / "absent.h5", tmp_path):
        before = path.read_bytes() if path.is_file() else None
        r = run_hwpg("validate", path)
        assert r.returncode == 2, (path, r.stdout, r.stderr)
        assert r.stderr.startswith("hwpg: error:") and r.stderr.count("\n") == 1, r.stderr
        assert "Traceback" not in r.stderr
        if before is not None:
            assert path.read_bytes() == before
