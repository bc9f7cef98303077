"""Stepping over an obstacle (paper section 6.2, walk mode 2) on Talos.

The clearance is measured here independently of the planner: the URDF's
collision meshes (not the planner's convex hulls) against a ``coal.Box`` built
from the script's numbers (not from the file's /obstacles), at every sample of
/joints/q.
"""

from __future__ import annotations

import math
import re

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_hwpg

LISTING2 = "commands/talos-listing2.txt"
STEP15 = "commands/talos-step-over-15cm.txt"
# x y z theta h w d as the scripts write them
OBSTACLES = {LISTING2: (1.0, 0.0, 0.0, 0.0, 0.12, 1.0, 0.05), STEP15: (1.0, 0.0, 0.0, 0.0, 0.15, 1.0, 0.05)}
MARGIN = 0.03  # :stepovermargin of both scripts (the default)


def robot_clearance(q: np.ndarray, obstacle) -> tuple[np.ndarray, list[str]]:
    """Per sample, the smallest distance between Talos's collision meshes and the box, and the closest mesh."""
    import coal
    import pinocchio as pin

    from hwpg_cli.robot.model_files import example_robot_data_dir, model_file

    x, y, z, theta, h, w, d = obstacle
    urdf = model_file("talos_data/robots/talos_reduced.urdf")
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    erd = example_robot_data_dir()
    gm = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION,
                               package_dirs=[str(erd.parent.parent), str(erd.parent)])
    c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([x, y, z]) + R @ np.array([d / 2, 0.0, h / 2])
    box, box_tf = coal.Box(d, w, h), coal.Transform3s(R, centre)
    half = np.array([d / 2, w / 2, h / 2])
    # a bounding sphere per geometry: meshes farther than 10 cm are skipped
    spheres = []
    for g in gm.geometryObjects:
        v = np.asarray(g.geometry.vertices()) if hasattr(g.geometry, "vertices") else np.zeros((1, 3))
        mid = 0.5 * (v.max(axis=0) + v.min(axis=0))
        radius = float(np.linalg.norm(v - mid, axis=1).max())
        if not hasattr(g.geometry, "vertices"):
            g.geometry.computeLocalAABB()
            radius = float(g.geometry.aabb_radius + np.linalg.norm(g.geometry.aabb_center))
        spheres.append((mid, radius))
    data, gd = model.createData(), pin.GeometryData(gm)
    req = coal.DistanceRequest()
    best = np.full(q.shape[0], np.inf)
    names = [""] * q.shape[0]
    for k in range(q.shape[0]):
        pin.updateGeometryPlacements(model, data, gm, gd, q[k])
        for i, (mid, radius) in enumerate(spheres):
            M = gd.oMg[i]
            p = R.T @ (M.rotation @ mid + M.translation - centre)
            bound = np.linalg.norm(np.maximum(np.abs(p) - half, 0.0)) - radius
            if bound > 0.1 or bound > best[k]:
                continue
            dist = coal.distance(gm.geometryObjects[i].geometry, coal.Transform3s(M.rotation, M.translation),
                                 box, box_tf, req, coal.DistanceResult())
            if dist < best[k]:
                best[k], names[k] = dist, gm.geometryObjects[i].name
    return best, names


def swings(contact: np.ndarray) -> list[tuple[int, int]]:
    """(first sample off the ground, first sample back on it) of each swing."""
    c = np.concatenate(([True], contact, [True]))
    return list(zip(np.flatnonzero(c[:-1] & ~c[1:]), np.flatnonzero(~c[:-1] & c[1:])))


@pytest.fixture(scope="module", params=[LISTING2, STEP15], ids=["listing2-12cm", "15cm"])
def stepped(request, planned):
    return request.param, planned(request.param)


def test_the_robot_keeps_away_from_the_obstacle_over_the_whole_motion(stepped):
    script, path = stepped
    with h5py.File(path, "r") as f:
        q = f["joints/q"][()]
        T = f.attrs["control_period"]
    dist, names = robot_clearance(q, OBSTACLES[script])
    k = int(np.argmin(dist))
    assert dist[k] >= 0.01, f"{names[k]} {dist[k] * 1e3:.1f} mm from the obstacle at t = {(k + 1) * T:.3f} s"
    # the planner kept its margin (the second stage moves the legs by millimetres only)
    assert dist[k] >= MARGIN - 0.003


def test_both_feet_end_past_the_obstacle_and_the_walk_goes_on(stepped):
    script, path = stepped
    x, _, _, _, _, _, d = OBSTACLES[script]
    with h5py.File(path, "r") as f:
        heel = f["footsteps"].attrs["sole_xmin"]
        T = f.attrs["control_period"]
        ends = {s: f[f"feet/{s}/position"][-1] for s in ("left", "right")}
        feet = {s: (f[f"feet/{s}/position"][()], f[f"feet/{s}/contact"][()]) for s in ("left", "right")}
        assert f["step_over/swings"].shape == (1, 2)
    for s, p in ends.items():
        assert p[0] + heel > x + d, f"the {s} heel ends at x = {p[0] + heel:.3f} m"
        assert abs(p[2]) < 1e-12
    # every swing, in time order, with its start and end x, apex and duration
    all_swings = sorted((a, b, s) for s, (pos, c) in feet.items() for a, b in swings(c))
    over = [(a, b, s) for a, b, s in all_swings if feet[s][0][a - 1, 0] < x and feet[s][0][b, 0] > x + d]
    assert len(over) == 2 and over[0][2] != over[1][2]  # one swing of each foot crosses it
    after = [(a, b, s) for a, b, s in all_swings if a > over[1][1]]
    assert len(after) >= 2
    for a, b, s in after:  # normal swings: the polynomial apex (:stepheight 0.07) past the obstacle
        pos = feet[s][0]
        assert pos[a - 1, 0] > x + d
        assert pos[a:b, 2].max() == pytest.approx(0.07, abs=1e-3)
    assert (after[-1][1] - after[-1][0]) * T == pytest.approx(0.78, abs=1e-9)  # the script's timing


def test_swings_over_the_obstacle_are_splines_that_land_softly(stepped):
    script, path = stepped
    x, _, _, _, h, _, d = OBSTACLES[script]
    with h5py.File(path, "r") as f:
        T = f.attrs["control_period"]
        feet = {s: (f[f"feet/{s}/position"][()], f[f"feet/{s}/pitch"][()], f[f"feet/{s}/contact"][()])
                for s in ("left", "right")}
    crossing = []
    for s, (pos, _pitch, c) in feet.items():
        for a, b in swings(c):
            if pos[a - 1, 0] < x and pos[b, 0] > x + d:
                crossing.append((a, b, s))
    (a0, b0, lead), (a1, b1, trail) = sorted(crossing)
    for a, b, s in ((a0, b0, lead), (a1, b1, trail)):
        pos, pitch, _ = feet[s]
        assert (b - a) * T == pytest.approx(1.5, abs=1e-9)  # :stepovertiming default
        assert pos[a:b, 2].max() > h + MARGIN  # above the obstacle and its margin
        assert pos[a:b, 2].min() >= -1e-12
        assert np.all(np.diff(pos[a - 1:b + 1, 0]) >= -1e-9)  # never back toward the obstacle
        speed = np.linalg.norm(np.diff(pos[a - 1:b], axis=0), axis=1) / T
        assert speed[-1] < 0.03 * speed.max()  # zero velocity at touch-down (clamped splines)
    assert np.abs(feet[lead][1][a0:b0]).max() < 1e-12  # the leading foot stays flat
    assert feet[trail][1][a1:b1].max() > math.radians(10)  # the trailing foot crosses toe down


def test_waist_yaws_over_the_obstacle_and_the_chest_keeps_facing_forward(planned):
    import pinocchio as pin

    with h5py.File(planned(LISTING2), "r") as f:
        q = f["joints/q"][()]
        names = list(f["joints"].attrs["joint_names"])
        contact = np.stack([f[f"feet/{s}/contact"][()] for s in ("left", "right")], axis=1)
        x = {s: f[f"feet/{s}/position"][:, 0] for s in ("left", "right")}
    i_torso = 7 + names.index("torso_1_joint") - 1  # names[0] is root_joint (7 values)
    yaw = np.array([pin.rpy.matrixToRpy(pin.Quaternion(w, qx, qy, qz).toRotationMatrix())[2]
                    for qx, qy, qz, w in q[:, 3:7]])
    straddle = contact.all(axis=1) & (np.minimum(x["left"], x["right"]) < 1.0) & \
        (np.maximum(x["left"], x["right"]) > 1.05)
    assert straddle.sum() >= 4
    np.testing.assert_allclose(np.abs(yaw[straddle]), math.radians(15.0), atol=1e-6)
    np.testing.assert_allclose(yaw + q[:, i_torso], 0.0, atol=1e-9)  # the chest faces the walking direction
    assert np.abs(yaw).max() <= math.radians(15.0) + 1e-9


def test_the_obstacle_and_the_planners_choice_are_stored(planned):
    with h5py.File(planned(LISTING2), "r") as f:
        box = f["obstacles/box"]
        assert box.attrs["units"] == "m, m, m, rad, m, m, m" and box.attrs["frame"] == "world"
        np.testing.assert_allclose(box[()], [[1.0, 0.0, 0.0, 0.0, 0.12, 1.0, 0.05]])
        corners = f["obstacles/corners"][0]
        np.testing.assert_allclose(corners.min(axis=0), [1.0, -0.5, 0.0])
        np.testing.assert_allclose(corners.max(axis=0), [1.05, 0.5, 0.12])
        L = float(f["step_over/step_length"][0])
        assert 0.34 <= L <= 0.6
        assert f["step_over/com_height"][0] == pytest.approx(f.attrs["com_height"])
        assert f["step_over/clearance"][0] >= MARGIN
        search = f["step_over/search"][()]
        assert search.shape[1] == 3 and search[-1, 2] == 0  # the last candidate tried is the one kept
        # the first swing over the obstacle lands L ahead of the other foot
        i, _ = f["step_over/swings"][0]
        pos = f["footsteps/position"][()]
        assert pos[2 + i, 0] - pos[2 + i - 1, 0] == pytest.approx(L, abs=1e-9)


@pytest.mark.parametrize("obstacle, height, depth", [
    ("1.0 0.0 0.0 0.0 0.40 1.0 0.05", 0.40, 0.05),  # too high
    ("1.0 0.0 0.0 0.0 0.12 1.0 0.35", 0.12, 0.35),  # too deep
])
def test_an_obstacle_that_cannot_be_cleared_exits_3_with_the_reason(tmp_path, obstacle, height, depth):
    text = (ROOT / LISTING2).read_text().replace("1.0 0.0 0.0 0.0 0.12 1.0 0.05", obstacle)
    (tmp_path / "walk.txt").write_text(text)
    r = run_hwpg("plan", tmp_path / "walk.txt", "-o", tmp_path / "walk.h5")
    assert r.returncode == 3, r.stderr
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    assert f"cannot step over the {height:.3f} m high, {depth:.3f} m deep" in line
    assert "closest: CoM height" in line and "step length" in line
    # every straddle tried is longer than the obstacle is deep (the feet land before and past it)
    shortest, longest = (float(x) for x in re.search(r"step length ([\d.]+)…([\d.]+) m", line).groups())
    assert depth < shortest < longest
    assert any(c in line for c in ("leg IK:", "knee:", "obstacle:", "self-collision:"))
    assert not (tmp_path / "walk.h5").exists()


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace(":obstacleparameters 1.0 0.0 0.0 0.0 0.12 1.0 0.05\n", ""), "needs :obstacleparameters"),
    (lambda t: t.replace("1.0 0.0 0.0 0.0 0.12", "1.0 0.0 0.0 10.0 0.12"), "must cross the obstacle at right angles"),
    (lambda t: t.replace(":TimeDistributeParameters 2.0 3.7", ":TimeDistributeParameters 3.7 2.0"),
     "expected f1 < f2"),
])
def test_bad_step_over_scripts_exit_2_located(tmp_path, edit, expected):
    (tmp_path / "walk.txt").write_text(edit((ROOT / LISTING2).read_text()))
    r = run_hwpg("plan", tmp_path / "walk.txt", "-o", tmp_path / "walk.h5")
    assert r.returncode == 2, r.stderr
    assert f"{tmp_path / 'walk.txt'}:" in r.stderr and ": error: " in r.stderr and expected in r.stderr


def test_point_mass_robot_cannot_step_over(tmp_path):
    r = run_hwpg("plan", LISTING2, "--robot", "hrp2-lipm", "-o", tmp_path / "walk.h5")
    assert r.returncode == 2 and "needs a multibody robot" in r.stderr


def test_time_distribution_parameters_is_an_alias():
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.plugins import load_plugins

    load_plugins()
    a = parse_text(":TimeDistributeParameters 2.0 3.7 1.5 3.0\n", "a")
    b = parse_text(":TimeDistributionParameters 2.0 3.7 1.5 3.0\n", "b")
    assert a.values["TimeDistributeParameters"] == b.values["TimeDistributeParameters"] == (2.0, 3.7, 1.5, 3.0)


def test_clamped_spline_swing_keeps_the_foot_box_off_the_obstacle():
    from hwpg_cli.feet.step_over import FootProfile, clamped_spline, swing_over
    from hwpg_cli.planners.obstacle import Obstacle
    from hwpg_cli.robot.robot_file import SoleSpec

    sp = clamped_spline([0.0, 0.4, 1.0], [0.0, 0.3, 0.0])
    assert sp(0.0, 1) == 0.0 and sp(1.0, 1) == 0.0 and sp(0.4) == pytest.approx(0.3)
    ob = Obstacle(0.0, 0.0, 0.0, 0.0, 0.15, 1.0, 0.05)
    prof = FootProfile.from_sole(SoleSpec(-0.11, 0.10, -0.06, 0.06))
    for pitch in (0.0, math.radians(25.0)):
        sh = swing_over(ob, (-0.3, 0.0), (0.2, 0.0), 1.5, 300, 0.005, (0.6, 1.11), (pitch, pitch), 0.03, prof, 0.04)
        assert sh.clearance >= 0.03 - 1e-9
        assert sh.u[-1] == pytest.approx(0.2) and sh.z[-1] == pytest.approx(0.0, abs=1e-9)
        assert np.all(np.diff(sh.u) >= -1e-12) and sh.low.min() >= 0.0


def test_the_replay_does_not_fall(stepped, tmp_path):
    _, path = stepped
    r = run_hwpg("simulate", path, "-o", tmp_path / "sim.h5", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    with h5py.File(tmp_path / "sim.h5", "r") as f:
        assert not f["simulation"].attrs["fell"]


def test_step_over_posture_is_a_function_of_its_arguments():
    # the waist yaw travels as data (no per-call state on the realizer): realizing one walk, then
    # another, then the first again gives the first posture bit for bit, and leaves the realizer as it was
    from hwpg_cli.core import stages
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.posture.base import POSTURE_REALIZERS
    from hwpg_cli.posture.step_over import NAME, StepOverUpperBody
    from hwpg_cli.robot.robot_file import load_robot_spec

    pg = PatternGenerator(load_robot_spec("talos"), parse_text((ROOT / STEP15).read_text(), "s.txt"))
    steps = stages.footsteps(pg.ctx, pg.algorithm)
    s1 = stages.stage1(steps, pg.algorithm)
    realizer = POSTURE_REALIZERS.create(NAME, steps.ctx)
    assert isinstance(realizer, StepOverUpperBody)
    before = dict(vars(realizer))
    arrays = {k: v.copy() for k, v in before.items() if isinstance(v, np.ndarray)}
    first = stages.realization(steps, s1.com, s1.feet, realizer).q
    lowered = s1.com.position - [0.0, 0.0, 0.01]
    other = realizer.realize(lowered, s1.com.yaw, s1.feet, steps.time).q
    again = stages.realization(steps, s1.com, s1.feet, realizer).q
    assert np.array_equal(first, again) and not np.array_equal(first, other)
    assert vars(realizer) == {k: before[k] for k in vars(realizer)} and vars(realizer).keys() == before.keys()
    assert all(np.array_equal(getattr(realizer, k), v) for k, v in arrays.items())
    # the waist really turned: the base yaw differs from the CoM yaw over the obstacle
    base_yaw = 2 * np.arctan2(first[:, 5], first[:, 6])
    assert np.max(np.abs(base_yaw - s1.com.yaw)) > np.radians(10)
