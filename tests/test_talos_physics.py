"""Physical consistency of a Talos plan, checked independently of the pipeline's own code paths.

- forward kinematics of /joints/q puts the sole frames where /feet says;
- the multibody ZMP of a static pose is the CoM's ground projection;
- /joints/v and /joints/a are the derivatives of /joints/q;
- the final multibody ZMP stays inside the support polygon (listing 1 as printed: at least
  5 mm inside, tracked no worse than with jrl-walkgen's own smoothing);
- the second stage at least halves the worst multibody ZMP error of stage 1.
"""

from __future__ import annotations

import h5py
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

from hwpg_cli.dynamics.multibody_zmp import multibody_zmp
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import load_robot_spec


@pytest.fixture(scope="module")
def talos() -> MultibodyRobot:
    return MultibodyRobot(load_robot_spec("talos"))


@pytest.fixture(scope="module")
def walk(planned):
    with h5py.File(planned("commands/talos-listing1.txt"), "r") as f:
        data = {k: f[k][()] for k in ("time", "joints/q", "joints/v", "joints/a", "zmp/reference", "zmp/multibody",
                                      "zmp/multibody_stage1", "com/position", "com/multibody",
                                      "feet/left/position", "feet/right/position", "feet/left/orientation",
                                      "feet/right/orientation", "feet/left/contact", "feet/right/contact")}
        data["attrs"] = dict(f.attrs)
        data["sole"] = dict(f["footsteps"].attrs)
        data["joint_names"] = list(f["joints"].attrs["joint_names"])
    return data


def test_joint_names_follow_the_model(walk, talos):
    assert walk["joint_names"] == list(talos.model.names[1:])
    assert walk["joints/q"].shape == (walk["time"].shape[0], talos.model.nq)


def test_forward_kinematics_puts_the_soles_on_the_feet(walk, talos):
    model, data = talos.model, talos.model.createData()
    fl, fr = (model.getFrameId(n) for n in ("left_sole_link", "right_sole_link"))
    worst_p, worst_r = 0.0, 0.0
    for k in range(0, walk["time"].shape[0], 3):
        pin.framesForwardKinematics(model, data, walk["joints/q"][k])
        for fid, side in ((fl, "left"), (fr, "right")):
            M = data.oMf[fid]
            worst_p = max(worst_p, np.abs(M.translation - walk[f"feet/{side}/position"][k]).max())
            x, y, z, w = walk[f"feet/{side}/orientation"][k]
            R = pin.Quaternion(w, x, y, z).toRotationMatrix()
            worst_r = max(worst_r, np.linalg.norm(pin.log3(R.T @ M.rotation)))
    assert worst_p <= 1e-6
    assert worst_r <= 1e-6


def test_static_pose_zmp_is_the_com_projection(talos):
    q = np.repeat(talos.q_ref[None, :], 5, axis=0)
    q[:, 0] += np.linspace(-0.03, 0.03, 5)  # anywhere on the ground
    zero = np.zeros((5, talos.model.nv))
    zmp, com = multibody_zmp(talos.model, talos.model.createData(), q, zero, zero)
    np.testing.assert_allclose(zmp, com[:, :2], atol=1e-12)
    # and the CoM is pinocchio's own
    np.testing.assert_allclose(com[0], pin.centerOfMass(talos.model, talos.model.createData(), q[0]), atol=1e-12)


def test_velocities_and_accelerations_are_the_derivatives_of_q(walk, talos):
    q, v, a, T = walk["joints/q"], walk["joints/v"], walk["joints/a"], walk["attrs"]["control_period"]
    model = talos.model
    for k in (400, 900, 1300):
        # integrating v over one period from q[k-1] and q[k] brackets q[k+1]: central difference
        qk1 = pin.integrate(model, q[k - 1], 2 * T * v[k])
        assert np.abs(pin.difference(model, qk1, q[k + 1])).max() <= 1e-9
    # joint accelerations are the second differences of the joint angles
    np.testing.assert_allclose(a[1:-1, 6:], (q[2:, 7:] - 2 * q[1:-1, 7:] + q[:-2, 7:]) / T**2, atol=1e-6)


def test_whole_body_com_is_bound_to_the_planned_com(walk):
    # the waist is bound to the CoM, not the CoM itself: the limbs move it by millimetres
    d = np.abs(walk["com/multibody"] - walk["com/position"])
    assert d.max() <= 0.015
    np.testing.assert_allclose(walk["com/multibody"][0], walk["com/position"][0], atol=1e-4)


def _support_polygon(walk, k, sole) -> np.ndarray:
    corners = np.array([[sole["sole_xmin"], sole["sole_ymin"]], [sole["sole_xmax"], sole["sole_ymin"]],
                        [sole["sole_xmax"], sole["sole_ymax"]], [sole["sole_xmin"], sole["sole_ymax"]]])
    pts = []
    for side in ("left", "right"):
        if walk[f"feet/{side}/contact"][k]:
            x, y, z, w = walk[f"feet/{side}/orientation"][k]
            R = pin.Quaternion(w, x, y, z).toRotationMatrix()
            pts.append(corners @ R[:2, :2].T + walk[f"feet/{side}/position"][k][:2])
    return np.vstack(pts)


def _margins(walk, key: str) -> np.ndarray:
    """Signed distance [m] of a ZMP to the edge of the support polygon (positive inside)."""
    out = np.empty(walk["time"].shape[0])
    for k in range(out.shape[0]):
        hull = ConvexHull(_support_polygon(walk, k, walk["sole"]))
        out[k] = -np.max(hull.equations[:, :2] @ walk[key][k] + hull.equations[:, 2])
    return out


def _load(path):
    with h5py.File(path, "r") as f:
        data = {k: f[k][()] for k in ("time", "zmp/reference", "zmp/multibody", "feet/left/position",
                                      "feet/right/position", "feet/left/orientation", "feet/right/orientation",
                                      "feet/left/contact", "feet/right/contact", "footsteps/t_liftoff")}
        data["sole"] = dict(f["footsteps"].attrs)
    return data


@pytest.mark.parametrize("script, options", [
    ("commands/talos-listing1.txt", ()),
    ("commands/talos-listing1.txt", ("--set", "doublesupporttime=0.05")),
    ("commands/talos-arc.txt", ()),
])
def test_final_multibody_zmp_stays_inside_the_support_polygon(planned, script, options):
    walk = _load(planned(script, *options))
    m = _margins(walk, "zmp/multibody")
    assert m.min() > 0.005, f"the multibody ZMP comes within {m.min() * 1e3:.1f} mm of the support polygon's edge"


def test_listing1_as_printed_tracks_as_well_as_jrl_walkgens_smoothing(planned):
    # Listing 1's 20 ms double support with the default ZMP transfer: the multibody ZMP stays
    # 5 mm inside the polygon (the goal), and the second stage tracks the reference at
    # least as closely as it tracks jrl-walkgen's own smoothed reference on the same walk (the
    # reference the pipeline was built and checked for: 7.1 mm at worst).
    errors = []
    for options in ((), ("--set", "zmpsmoothing=jrl-walkgen", "--lenient")):
        walk = _load(planned("commands/talos-listing1.txt", *options))
        errors.append(np.linalg.norm(walk["zmp/multibody"] - walk["zmp/reference"], axis=1).max())
        if not options:
            assert _margins(walk, "zmp/multibody").min() >= 0.005
            assert _margins(walk, "zmp/reference").min() >= 0.005
    print(f"stage-2 error max {errors[0] * 1e3:.1f} mm (jrl-walkgen's smoothing: {errors[1] * 1e3:.1f} mm)")
    assert errors[0] <= min(errors[1], 0.0071)


def test_jrl_walkgen_smoothing_leaves_the_polygon_only_just_after_liftoff(planned):
    # jrl-walkgen's smoothed heuristic trails a 20 ms ZMP transfer by about 15 ms:
    # the reference, and so the multibody ZMP, reaches the new support foot up to
    # three samples after the other foot has lifted (docs/differences.md).
    walk = _load(planned("commands/talos-listing1.txt", "--set", "zmpsmoothing=jrl-walkgen", "--lenient"))
    T = walk["time"][0]
    for key in ("zmp/reference", "zmp/multibody"):
        outside = walk["time"][_margins(walk, key) <= 0.0]
        lifts = walk["footsteps/t_liftoff"]
        since_lift = np.min(np.where(outside[:, None] >= lifts[None, :] - 1e-9, outside[:, None] - lifts[None, :],
                                     np.inf), axis=1)
        assert np.all(since_lift <= 3 * T + 1e-9), f"{key} outside the polygon at {outside}"


def test_second_stage_halves_the_multibody_zmp_error(walk):
    e1 = np.linalg.norm(walk["zmp/multibody_stage1"] - walk["zmp/reference"], axis=1)
    e2 = np.linalg.norm(walk["zmp/multibody"] - walk["zmp/reference"], axis=1)
    print(f"multibody ZMP error: stage 1 max {e1.max() * 1e3:.1f} mm RMS {np.sqrt(np.mean(e1**2)) * 1e3:.1f} mm; "
          f"stage 2 max {e2.max() * 1e3:.1f} mm RMS {np.sqrt(np.mean(e2**2)) * 1e3:.1f} mm")
    assert e2.max() <= 0.5 * e1.max()
    assert np.sqrt(np.mean(e2**2)) <= 0.5 * np.sqrt(np.mean(e1**2))


def test_one_stage_plan_has_no_correction(planned):
    with h5py.File(planned("commands/talos-listing1.txt", "--set", "SetAlgoForZmpTrajectory=KajitaOneStage"),
                   "r") as f:
        assert f.attrs["stages"] == 1 and f.attrs["zmp_algorithm"] == "KajitaOneStage"
        np.testing.assert_array_equal(f["com/position"][()], f["com/position_stage1"][()])
        assert "zmp/multibody_stage1" not in f


def test_second_stage_starts_without_a_jerk_at_a_lower_com(planned):
    # knees bent by a lower :comheight move the standing whole-body CoM off the planned
    # one: the correction must start at rest on that offset, not jerk toward it
    with h5py.File(planned("commands/talos-listing1.txt", "--set", "comheight=0.837", "--no-validate"), "r") as f:
        e1 = np.linalg.norm(f["zmp/multibody_stage1"][()] - f["zmp/reference"][()], axis=1)
        e2 = np.linalg.norm(f["zmp/multibody"][()] - f["zmp/reference"][()], axis=1)
    assert e2[:50].max() < 1e-3
    assert e2.max() <= 0.5 * e1.max()
