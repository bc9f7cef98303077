"""Every script in commands/ plans on its robot, and says what it shows."""

from __future__ import annotations

import gzip
import json

import h5py
import numpy as np
import pytest
from conftest import DATA, ROOT

SCRIPTS = sorted((ROOT / "commands").glob("*.txt"))


#: scripts that reproduce jrl-walkgen exactly (:zmpsmoothing jrl-walkgen, said in their header): with the
#: 20 ms double support its smoothed reference is outside the new sole just after each lift-off
JRL_WALKGEN = {"hrp2-listing1.txt", "hrp2-straightwalking.txt"}


def robot_of(script) -> str:
    # The file name says the robot: hrp2-* scripts are for the point-mass HRP-2.
    return "hrp2-lipm" if script.name.startswith("hrp2-") else "talos"


def test_there_are_scripts():
    names = {s.name for s in SCRIPTS}
    assert {"hrp2-listing1.txt", "hrp2-straightwalking.txt", "talos-listing1.txt", "talos-straightwalking.txt",
            "talos-arc.txt", "talos-walkmode5.txt"} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_has_a_header_saying_what_it_shows(script):
    lines = script.read_text().splitlines()
    header = [ln for ln in lines[:15] if ln.startswith("#")]
    assert len(header) >= 3
    assert any("hwpg plan" in ln for ln in header)


def options_of(script) -> tuple[str, ...]:
    # the scripts that reproduce jrl-walkgen fail zmp_support (exit 3): planned with --lenient to look at them
    return ("--robot", robot_of(script), *(("--lenient",) if script.name in JRL_WALKGEN else ()))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_plans_on_its_robot(planned, script):
    robot = robot_of(script)
    path = planned(f"commands/{script.name}", *options_of(script))
    with h5py.File(path, "r") as f:
        assert f.attrs["robot"] == robot
        assert f.attrs["script"] == script.read_text()
        n = f["time"].shape[0]
        assert n > 600
        # the walk ends standing: feet back on the ground, flat, CoM at rest
        for side in ("left", "right"):
            assert f[f"feet/{side}/contact"][-1]
            assert abs(f[f"feet/{side}/position"][-1, 2]) < 1e-12
        assert np.abs(f["com/velocity"][-1]).max() < 1e-3
        assert f.attrs["multibody"] == (robot == "talos")


def _checks(path) -> dict[str, dict]:
    with h5py.File(path, "r") as f:
        return {c["name"]: c for c in json.loads(f["validation"].attrs["checks"])}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_passes_every_check_on_its_robot(planned, script):
    checks = _checks(planned(f"commands/{script.name}", *options_of(script)))
    # the point-mass HRP-2 has no joints: the joint and collision checks do not apply to it
    applicable = {n: c for n, c in checks.items() if c["status"] != "skip"}
    assert len(applicable) == (3 if robot_of(script) == "hrp2-lipm" else 8)
    failed = {n: c["message"] for n, c in applicable.items() if c["status"] != "pass"}
    if script.name in JRL_WALKGEN:
        assert ":zmpsmoothing jrl-walkgen" in script.read_text()
        assert "jrl-walkgen" in "".join(ln for ln in script.read_text().splitlines()[:20] if ln.startswith("#"))
        assert set(failed) == {"zmp_support"}, failed
        # the number: the reference's worst margin, recomputed from the file's own feet
        value = checks["zmp_support"]["value"]
        path = planned(f"commands/{script.name}", *options_of(script))
        assert value == pytest.approx(_file_reference_margin(path), abs=1e-9)
        assert value < -0.05
    else:
        assert not failed, failed


def _dump_reference_margin() -> float:
    """The worst margin [m] of jrl-walkgen's own ZMP reference to its feet's support polygon.

    From its StraightWalking dump (cols 35-36 the reference; 11-13, 23-25 the feet, 20 and 32
    their yaw [deg]): a foot is down where it has not moved since the previous row; HRP-2's sole is 0.2172 m x 0.138 m,
    centred on the ankle projection (shared/conformance/jrl-walkgen/README.md).
    """
    from scipy.spatial import ConvexHull

    with gzip.open(DATA / "TestKajita2003StraightWalking.datref.gz", "rt") as f:
        rows = np.loadtxt(f)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [0.2172 / 2, 0.138 / 2]
    still = [np.insert(np.all(rows[1:, c:c + 3] == rows[:-1, c:c + 3], axis=1), 0, True) for c in (10, 22)]
    worst = np.inf
    for k, row in enumerate(rows):
        pts = []
        for col, down in zip((10, 22), still):
            if down[k]:
                c, s = np.cos(np.radians(row[col + 9])), np.sin(np.radians(row[col + 9]))
                pts.append(corners @ np.array([[c, s], [-s, c]]) + row[col:col + 2])
        worst = min(worst, _signed_distance(ConvexHull(np.vstack(pts)), row[34:36]))
    return float(worst)


def _file_reference_margin(path) -> float:
    """The worst margin [m] of a plan's /zmp/reference to the polygon of its feet in contact."""
    from scipy.spatial import ConvexHull

    with h5py.File(path, "r") as f:
        a = f["footsteps"].attrs
        corners = np.array([[a["sole_xmin"], a["sole_ymin"]], [a["sole_xmax"], a["sole_ymin"]],
                            [a["sole_xmax"], a["sole_ymax"]], [a["sole_xmin"], a["sole_ymax"]]])
        ref = f["zmp/reference"][()]
        feet = [(f[f"feet/{s}/position"][()], f[f"feet/{s}/yaw"][()], f[f"feet/{s}/contact"][()])
                for s in ("left", "right")]
    worst = np.inf
    for k in range(ref.shape[0]):
        pts = [corners @ np.array([[np.cos(y[k]), np.sin(y[k])], [-np.sin(y[k]), np.cos(y[k])]]) + p[k, :2]
               for p, y, c in feet if c[k]]
        worst = min(worst, _signed_distance(ConvexHull(np.vstack(pts)), ref[k, :2]))
    return float(worst)


def _signed_distance(hull, p: np.ndarray) -> float:
    """Distance [m] of ``p`` inside the hull's edge; outside, minus its Euclidean distance to the hull."""
    inside = -np.max(hull.equations[:, :2] @ p + hull.equations[:, 2])
    if inside >= 0:
        return float(inside)
    v = hull.points[hull.vertices]
    a, b = v, np.roll(v, -1, axis=0)
    s = np.clip(np.einsum("ij,ij->i", p - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return -float(np.min(np.linalg.norm(a + s[:, None] * (b - a) - p, axis=1)))


def test_jrl_walkgen_scripts_fail_zmp_support_by_jrl_walkgens_own_number(planned):
    # hrp2-straightwalking reproduces jrl-walkgen's dump: its failure is the dump's own excursion,
    # recomputed here from the dump's ZMP reference and feet (HRP-2's sole, 0.2172 m x 0.138 m)
    value = _checks(planned("commands/hrp2-straightwalking.txt", "--robot", "hrp2-lipm", "--lenient"))[
        "zmp_support"]["value"]
    # the references agree to 2 mm at worst (test_conformance.py)
    assert value == pytest.approx(_dump_reference_margin(), abs=2e-3)
    assert value < -0.05


def test_arc_walk_turns_thirty_degrees(planned):
    with h5py.File(planned("commands/talos-arc.txt"), "r") as f:
        np.testing.assert_allclose(np.degrees(f["feet/left/yaw"][-1]), 30.0, atol=1e-9)
        np.testing.assert_allclose(np.degrees(f["feet/right/yaw"][-1]), 30.0, atol=1e-9)
        # the feet end side by side, 2 x 0.085 apart across the final heading
        d = f["feet/left/position"][-1, :2] - f["feet/right/position"][-1, :2]
        yaw = np.radians(30.0)
        np.testing.assert_allclose(d @ [np.cos(yaw), np.sin(yaw)], 0.0, atol=1e-9)
        np.testing.assert_allclose(d @ [-np.sin(yaw), np.cos(yaw)], 0.17, atol=2e-3)


def _swings(contact: np.ndarray, T: float) -> list[tuple[float, float]]:
    """(start time, duration) of each run of samples where a foot is off the ground."""
    c = np.concatenate(([True], contact, [True]))
    starts = np.where(c[:-1] & ~c[1:])[0]
    ends = np.where(~c[:-1] & c[1:])[0]
    return [(s * T, (e - s) * T) for s, e in zip(starts, ends)]


def test_walkmode5_uses_each_steps_timing(planned):
    with h5py.File(planned("commands/talos-walkmode5.txt"), "r") as f:
        T = f.attrs["control_period"]
        swings = sorted(_swings(f["feet/left/contact"][()], T) + _swings(f["feet/right/contact"][()], T))
        starts = [s for s, _ in swings]
    # the script's tss of steps 1..6 (the first step only moves the ZMP onto the right foot)
    np.testing.assert_allclose([d for _, d in swings], [1.0, 0.9, 0.78, 0.78, 0.8, 0.8], atol=1e-9)
    # and the double support before each swing is the step's tds: gaps between swings
    gaps = np.diff(starts) - np.array([d for _, d in swings])[:-1]
    np.testing.assert_allclose(gaps, [0.1, 0.02, 0.02, 0.1, 0.1], atol=1e-9)
