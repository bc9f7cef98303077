"""The passive toe-joint gait (section 6.1, KajitaToe): longer steps, calmer knees, the ZMP in the polygon.

The numbers behind the assertions are measured by ``benchmarks/toe_step_length.py``
(docs/toe-gait.md): on Talos, listing 1's walk, the flat gait plans steps up to
0.419 m and the toe gait up to 0.517 m (1.23×) at the same timing.
"""

from __future__ import annotations

import importlib.util
import math

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_hwpg
from scipy.integrate import solve_ivp

from hwpg_cli.feet.toe import ToeParameters, along, toe_angle, toe_parameters
from hwpg_cli.validation.context import CheckContext, inputs_from_file
from hwpg_cli.zmp.toe import min_double_support, window_reach

SCRIPT = "commands/talos-toe-gait.txt"


def _bench():
    spec = importlib.util.spec_from_file_location("toe_step_length", ROOT / "benchmarks" / "toe_step_length.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BENCH = _bench()


@pytest.fixture(scope="module")
def planner():
    return BENCH.Planner()


@pytest.fixture(scope="module")
def toe_walk(planner):
    """A toe-gait walk of 0.45 m steps (longer than the flat gait can plan)."""
    r = planner.plan(0.45, "KajitaToe")
    assert not isinstance(r, str), r
    return r


# -- (1) longer steps ---------------------------------------------------------------------------


def test_toe_gait_plans_steps_at_least_1_2_times_the_flat_gaits_longest(planner):
    # a coarse bisection of the flat gait's longest step: ``hi`` is a length it cannot plan
    # (both with the sin² ZMP smoothing the toe gait's reference is built for: the toe joint is compared)
    lo, hi = 0.30, 0.60
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        if isinstance(planner.plan(mid, "Kajita", extra=BENCH.SAME_SMOOTHING), str):
            hi = mid
        else:
            lo = mid
    reason = planner.plan(hi, "Kajita", extra=BENCH.SAME_SMOOTHING)
    assert isinstance(reason, str) and "out of reach" in reason
    assert 0.40 < hi < 0.44
    # the toe gait plans 1.2 times a step that the flat gait cannot
    r = planner.plan(1.2 * hi, "KajitaToe")
    assert not isinstance(r, str), r
    # and is itself limited by the legs' reach, not much further
    assert isinstance(planner.plan(1.35 * hi, "KajitaToe"), str)


# -- (2) knees ----------------------------------------------------------------------------------


def test_knee_angles_vary_less_with_the_toe_gait(planner):
    for L in (0.3, 0.4):
        flat = BENCH.knee_ranges(planner.plan(L, "Kajita", extra=BENCH.SAME_SMOOTHING))
        toe = BENCH.knee_ranges(planner.plan(L, "KajitaToe"))
        for side in ("left", "right"):
            assert toe[side] < flat[side] - 0.05, (L, side, flat, toe)


# -- (3) the ZMP reference in the support polygon ------------------------------------------------


def test_zmp_reference_is_in_the_support_polygon_at_every_sample(planner, toe_walk):
    m = BENCH.support_margins(toe_walk, toe_walk.zmp_reference)
    assert not np.isnan(m).any()  # a foot supports at every sample
    assert m.min() > 0.005  # 6 mm: the hold point is 6 mm behind the toe tip


def test_while_on_its_toes_the_support_polygon_is_the_toe_area(planner, toe_walk):
    toe = toe_parameters(planner.spec, {})
    sole = planner.spec.sole
    feet, zmp = toe_walk.feet, toe_walk.zmp_reference
    theta = {s: feet.side(s).toe_angle for s in ("left", "right")}
    only = 0
    for st, ph in zip(toe_walk.plan.steps, toe_walk.timeline.swings):
        sup = "left" if st.side < 0 else "right"
        on = np.flatnonzero(theta[sup][ph.ss:ph.end] > 0) + ph.ss  # toe-only: the other foot swings
        if on.size == 0:
            continue
        only += on.size
        x = along(st.support, zmp[on])
        y = -math.sin(st.support.yaw) * (zmp[on, 0] - st.support.x) + math.cos(st.support.yaw) * (
            zmp[on, 1] - st.support.y)
        assert (x >= toe.position).all() and (x <= toe.tip).all()
        assert (y >= sole.ymin).all() and (y <= sole.ymax).all()
    assert only > 200  # four toe-only phases of ~0.3 s


def test_smoothing_and_double_support_limits():
    back, ahead = window_reach(0.005)
    assert (back, ahead) == (7, 1)
    assert min_double_support(0.005) == 9


# -- eqs. 12-14 ---------------------------------------------------------------------------------


def test_toe_angle_is_the_spring_damper_response():
    toe = ToeParameters(position=0.04, length=0.06, kp=10.0, kd=5.0)
    T, n = 0.005, 200
    lever, acc, mass = np.full(n, 0.02), np.full(n, 1.5), 90.0
    th = toe_angle(acc, lever, mass, toe, T)
    tau = 0.02 * 90.0 * 1.5
    k = np.arange(1, n + 1)
    np.testing.assert_allclose(th, tau / 10.0 * (1.0 - np.exp(-k * T * 10.0 / 5.0)), rtol=1e-12)
    # a backward push cannot put the heel into the ground
    assert (toe_angle(-acc, lever, mass, toe, T) == 0.0).all()
    # the torque held through the double support goes on turning the foot smoothly
    held = toe_angle(acc[:100], lever[:100], mass, toe, T, hold=100)
    np.testing.assert_allclose(held, th, rtol=1e-12)


def test_stored_toe_angle_follows_eqs_12_to_14_from_the_plan(planner, toe_walk):
    r, toe = toe_walk, toe_parameters(planner.spec, {})
    feet = r.feet
    i = 2  # the third swing: a cruising step
    st, ph, nxt = r.plan.steps[i], r.timeline.swings[i], r.timeline.swings[i + 1]
    sup = feet.side("left" if st.side < 0 else "right")
    theta = sup.toe_angle
    # the toe phase starts where the stored angle leaves 0 (the feet's own account of it)
    k0 = ph.ss + int(np.argmax(theta[ph.ss:ph.end] > 0.0)) - 1
    assert ph.ss < k0 < ph.end and theta[k0 - 1] == 0.0
    # eqs. 12-13 from the plan's data, independently of the toe module: straight walk, so the foot's
    # x is the world's; the toe joint line is the stored sole pose's, flat until the heel lifts
    toe_x = sup.position[k0 - 1, 0] + toe.position
    acc = r.com_stage1.acceleration[k0:ph.end, 0]
    lever = np.clip(r.zmp_reference[k0:ph.end, 0] - toe_x, 0.0, toe.length)  # the CoP stays on the toe
    tau = np.concatenate((lever * r.robot.mass * acc, np.full(nxt.ss - ph.end, lever[-1] * r.robot.mass * acc[-1])))
    # eq. 14, Kd θ' + Kp θ = τ with τ held over each period, integrated numerically (the heel stays above
    # the ground: θ >= 0)
    T, expect, th = r.params.period, np.empty(tau.size), 0.0
    for k, t_k in enumerate(tau):
        sol = solve_ivp(lambda _t, y, t_k=t_k: (t_k - toe.kp * y) / toe.kd, (0.0, T), [th], rtol=1e-12, atol=1e-14)
        th = max(0.0, float(sol.y[0, -1]))
        expect[k] = th
    np.testing.assert_allclose(theta[k0:nxt.ss], expect, atol=1e-9)
    assert expect[-1] > math.radians(10)
    # on its toes the foot turns about its toe joint line, which stays on the ground
    R = sup.rotation()[k0:nxt.ss]
    line = sup.position[k0:nxt.ss] + R @ np.array([toe.position, 0.0, 0.0])
    np.testing.assert_allclose(line - line[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(line[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(sup.pitch[k0:nxt.ss], theta[k0:nxt.ss], atol=0)


def test_the_legs_follow_the_heel_lifted_soles(planner, toe_walk):
    import pinocchio as pin

    robot, r = planner.robot, toe_walk
    q = r.motion.posture.q
    worst = 0.0
    for k in range(0, q.shape[0], 7):
        pin.framesForwardKinematics(robot.model, robot.data, q[k])
        for side in ("left", "right"):
            f = r.feet.side(side)
            M = robot.data.oMf[robot.legs[side].sole_frame_id]
            worst = max(worst, np.abs(M.translation - f.position[k]).max(), np.abs(M.rotation - f.rotation()[k]).max())
    assert worst < 1e-8


# -- the file and the command language -----------------------------------------------------------


def test_the_script_plans_and_stores_the_toe_angle(planned):
    with h5py.File(planned(SCRIPT), "r") as f:
        assert f.attrs["zmp_algorithm"] == "KajitaToe" and f.attrs["stages"] == 2
        for side in ("left", "right"):
            d = f[f"feet/{side}/toe_angle"]
            assert d.attrs["units"] == "rad" and d.attrs["frame"] == "sole"
            theta, contact, pitch = d[()], f[f"feet/{side}/contact"][()], f[f"feet/{side}/pitch"][()]
            assert theta.shape == contact.shape
            assert 0.25 < theta.max() < 0.5 and theta.min() == 0.0
            # on its toes the foot's pitch is the toe angle; in the air the toe stays level until the foot is flat
            np.testing.assert_allclose(theta, np.maximum(pitch, 0.0), atol=0)
            assert (theta[contact] > 0).any() and (theta[~contact] > 0).any()
            np.testing.assert_allclose(f[f"feet/{side}/toe_joint"][()], [0.04, 0.06, 10.0, 5.0])
        assert "flat-footed" in f["zmp/multibody"].attrs["model"]  # the file says which model gave the ZMP
        e = np.linalg.norm(f["zmp/multibody"][()] - f["zmp/reference"][()], axis=1)
        assert e.max() < 0.02  # the flat-footed model's ZMP after the second stage


def test_the_toe_walk_passes_every_validation_check(planned):
    """The checks know the toe joint: on its toes only the toe area supports and must stay still."""
    r = run_hwpg("validate", planned(SCRIPT))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "validation: PASS" in r.stdout, r.stdout
    with h5py.File(planned(SCRIPT), "r") as f:
        data, attrs = inputs_from_file(f)
    ctx = CheckContext(data, attrs)
    for side in ("left", "right"):
        pts, bears = ctx.foot_points(side)
        contact = ctx.foot(side).contact
        theta = data[f"feet/{side}/toe_angle"]
        on_toes = contact & (theta > 0)
        assert on_toes.sum() > 100
        # the toe joint line and the toe tip lie on the ground, the heel is lifted and bears nothing
        np.testing.assert_allclose(pts[on_toes][:, 2:, 2], 0.0, atol=1e-12)
        assert (pts[on_toes][:, :2, 2] > 0.01).any() and not bears[on_toes][:, :2].any()
        # in the air the toe tip is never below the toe joint line
        air = ~contact
        assert (pts[air][:, 4:, 2] >= pts[air][:, 2:4, 2] - 1e-12).all()


def test_commands_set_the_toe_parameters(tmp_path):
    script = tmp_path / "toe.txt"
    script.write_text(":SetAlgoForZmpTrajectory KajitaToe\n:doublesupporttime 0.05\n:toeparameters 0.02 0.08 20 5\n"
                      ":toeslope 0.5\n:toehold 0.5\n:stepseq 0.0 -0.085 0.0 0.3 0.17 0.0 0.3 -0.17 0.0 0.0 0.17 0.0\n")
    out = tmp_path / "toe.h5"
    r = run_hwpg("plan", script, "-o", out, "-q", "--no-validate")
    assert r.returncode == 0, r.stderr
    with h5py.File(out, "r") as f:
        np.testing.assert_allclose(f["feet/left/toe_joint"][()], [0.02, 0.08, 20.0, 5.0])
        assert f["feet/right/toe_angle"][()].max() > 0.0


@pytest.mark.parametrize("lines, expected", [
    (":doublesupporttime 0.02\n", "double support of 0.02 s is too short for the toe gait (expected at least 0.045 s"),
    (":doublesupporttime 0.05\n:toeparameters 0.08 0.05 10 5\n", "is not on the sole"),
    (":doublesupporttime 0.05\n:omega 10\n", "expected :omega 0 with KajitaToe"),
    (":doublesupporttime 0.05\n:toeslope 0.95\n", ":toeslope 0.95 leaves"),
])
def test_bad_toe_settings_are_input_errors(tmp_path, lines, expected):
    script = tmp_path / "bad.txt"
    script.write_text(":SetAlgoForZmpTrajectory KajitaToe\n" + lines
                      + ":stepseq 0.0 -0.085 0.0 0.3 0.17 0.0 0.0 -0.17 0.0\n")
    r = run_hwpg("plan", script, "-o", tmp_path / "bad.h5")
    assert r.returncode == 2, r.stdout + r.stderr
    assert expected in r.stderr
    assert not (tmp_path / "bad.h5").exists()


def test_without_a_toe_table_the_toe_line_is_the_front_edge(tmp_path):
    text = (ROOT / "robots" / "talos.toml").read_text()
    robot = tmp_path / "talos-rigid.toml"
    robot.write_text(text.split("\n[toe]")[0] + "\n")
    script = tmp_path / "toe.txt"
    script.write_text(":SetAlgoForZmpTrajectory KajitaToe\n:doublesupporttime 0.05\n"
                      ":stepseq 0.0 -0.085 0.0 0.3 0.17 0.0 0.3 -0.17 0.0 0.0 0.17 0.0\n")
    out = tmp_path / "toe.h5"
    r = run_hwpg("plan", script, "-o", out, "--robot", robot, "-q", "--no-validate")
    assert r.returncode == 0, r.stderr
    with h5py.File(out, "r") as f:
        np.testing.assert_allclose(f["feet/left/toe_joint"][()], [0.100, 0.0, 10.0, 5.0])
        # eq. 13 has no lever on a toe of zero length: the heel stays down
        assert f["feet/left/toe_angle"][()].max() == 0.0


def test_a_bad_toe_table_is_a_robot_file_error(tmp_path):
    text = (ROOT / "robots" / "talos.toml").read_text().replace("kd = 5.0", "kd = 5.0\nstiffness = 3.0")
    robot = tmp_path / "talos-bad.toml"
    robot.write_text(text)
    script = tmp_path / "toe.txt"
    script.write_text(":SetAlgoForZmpTrajectory KajitaToe\n:doublesupporttime 0.05\n"
                      ":stepseq 0.0 -0.085 0.0 0.3 0.17 0.0 0.0 -0.17 0.0\n")
    r = run_hwpg("plan", script, "-o", tmp_path / "x.h5", "--robot", robot)
    assert r.returncode == 2 and "toe.stiffness is not a toe parameter" in r.stderr
