"""The default ZMP reference (``:zmpsmoothing support``) stays in the support polygon; jrl-walkgen's stays available.

Independent truth: the support polygon is rebuilt here with scipy's ConvexHull
from /feet and the sole rectangle of /footsteps (not the package's geometry),
and the double supports are the samples where both feet are in contact.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from conftest import run_hwpg
from scipy.spatial import ConvexHull

from hwpg_cli.robot.robot_file import RobotFileError, load_robot_spec


def _load(path) -> dict:
    with h5py.File(path, "r") as f:
        d = {k: f[k][()] for k in ("time", "zmp/reference", "feet/left/position", "feet/right/position",
                                   "feet/left/yaw", "feet/right/yaw", "feet/left/contact", "feet/right/contact")}
        d["sole"] = dict(f["footsteps"].attrs)
        d["T"] = float(f.attrs["control_period"])
    return d


def margins(d: dict, key: str = "zmp/reference") -> np.ndarray:
    """(N,) signed distance [m] of the ZMP to the edge of the support polygon (> 0 inside)."""
    s = d["sole"]
    corners = np.array([[s["sole_xmin"], s["sole_ymin"]], [s["sole_xmax"], s["sole_ymin"]],
                        [s["sole_xmax"], s["sole_ymax"]], [s["sole_xmin"], s["sole_ymax"]]])
    out = np.empty(d["time"].shape[0])
    for k in range(out.shape[0]):
        pts = []
        for side in ("left", "right"):
            if d[f"feet/{side}/contact"][k]:
                c, sn = np.cos(d[f"feet/{side}/yaw"][k]), np.sin(d[f"feet/{side}/yaw"][k])
                pts.append(corners @ np.array([[c, sn], [-sn, c]]) + d[f"feet/{side}/position"][k][:2])
        hull = ConvexHull(np.vstack(pts))
        out[k] = -np.max(hull.equations[:, :2] @ d[key][k][:2] + hull.equations[:, 2])
    return out


def double_supports(d: dict) -> list[tuple[int, int]]:
    """[start, end) of each run of both feet down between two single supports (not the start, not the end)."""
    both = d["feet/left/contact"] & d["feet/right/contact"]
    b = np.concatenate(([False], both, [False])).astype(int)
    starts, ends = np.flatnonzero(np.diff(b) > 0), np.flatnonzero(np.diff(b) < 0)
    return [(a, e) for a, e in zip(starts, ends) if a > 0 and e < both.shape[0]]


@pytest.mark.parametrize("tds", [0.01, 0.015, 0.02, 0.035, 0.05, 0.1])
def test_default_reference_is_inside_the_support_polygon_for_any_double_support(planned, tds):
    # from two samples (10 ms at T = 5 ms) on; on HRP-2's sole, whose default smoothing is jrl-walkgen's
    d = _load(planned("commands/hrp2-listing1.txt", "--robot", "hrp2-lipm", "--set", "zmpsmoothing=support",
                      "--set", f"doublesupporttime={tds}"))
    m = margins(d)
    assert m.min() > 0.005, f"the reference comes {m.min() * 1e3:.1f} mm from the polygon's edge"
    ds = double_supports(d)
    assert len(ds) == 5 and all(e - a == round(tds / d["T"]) for a, e in ds)
    # the transfer happens inside the double support: before it the reference is on the old
    # stance foot's side of the middle, after it on the new one's
    y = d["zmp/reference"][:, 1]
    def stance_y(k: int) -> float:
        return d["feet/left/position"][k, 1] if d["feet/left/contact"][k] else d["feet/right/position"][k, 1]

    for a, e in ds:
        old_y, new_y = stance_y(a - 1), stance_y(e)
        mid = 0.5 * (old_y + new_y)
        assert (y[a - 1] - mid) * (old_y - mid) > 0 and (y[e] - mid) * (new_y - mid) > 0


@pytest.mark.parametrize("script", ["commands/talos-arc.txt", "commands/talos-walkmode5.txt"])
def test_default_reference_turning_and_with_each_steps_timing(planned, script):
    # the same scripts on the point-mass HRP-2 (fast): turning soles, a 20 ms and 0.1-0.2 s double supports
    d = _load(planned(script, "--robot", "hrp2-lipm", "--set", "zmpsmoothing=support"))
    assert margins(d).min() > 0.005


def test_jrl_walkgen_smoothing_trails_a_short_double_support(planned):
    # the named choice reproduces the documented lag: outside the new sole just after lift-off
    d = _load(planned("commands/talos-listing1.txt", "--robot", "hrp2-lipm", "--set", "zmpsmoothing=jrl-walkgen",
                      "--lenient"))
    m = margins(d)
    assert m.min() < -0.03
    outside = np.flatnonzero(m <= 0)
    ends = np.array([e for _, e in double_supports(d)])
    since = np.min(np.where(outside[:, None] >= ends[None, :], outside[:, None] - ends[None, :], 10**9), axis=1)
    assert np.all(since < 3)


def test_robot_default_and_script_choice(planned):
    # hrp2-lipm (the conformance robot) defaults to jrl-walkgen's smoothing, talos to support;
    # the script's choice wins over the robot's
    assert load_robot_spec("hrp2-lipm").zmp_smoothing == "jrl-walkgen"
    assert load_robot_spec("talos").zmp_smoothing == "support"
    plain = _load(planned("commands/talos-listing1.txt", "--robot", "hrp2-lipm", "--lenient"))["zmp/reference"]
    jrl = _load(planned("commands/talos-listing1.txt", "--robot", "hrp2-lipm", "--set", "zmpsmoothing=jrl-walkgen",
                      "--lenient"))
    sup = _load(planned("commands/talos-listing1.txt", "--robot", "hrp2-lipm", "--set", "zmpsmoothing=support"))
    np.testing.assert_array_equal(plain, jrl["zmp/reference"])
    assert np.abs(plain - sup["zmp/reference"]).max() > 0.01


def test_a_bad_smoothing_is_a_located_error(tmp_path):
    script = tmp_path / "w.txt"
    script.write_text(":zmpsmoothing jrl\n:stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n")
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 2
    assert "w.txt:1:15" in r.stderr and "support, jrl-walkgen" in r.stderr
    assert not (tmp_path / "w.h5").exists()


def test_a_bad_robot_default_is_a_robot_file_error(tmp_path):
    text = load_robot_spec("hrp2-lipm").text.replace('zmp_smoothing = "jrl-walkgen"', 'zmp_smoothing = "sin2"')
    path = tmp_path / "r.toml"
    path.write_text(text)
    with pytest.raises(RobotFileError, match="zmp_smoothing = 'sin2'"):
        load_robot_spec(str(path))
