"""``:omega`` within the ankles' limits, and single supports too short for the legs: real subprocesses.

Independent truth: Talos's ankle pitch joint and its limits are read here from
the URDF through pinocchio (the joint whose axis is the sole's y axis, nearest
the sole); joint velocities of the planned walks are compared with the model's
limits directly.
"""

from __future__ import annotations

import math
import re

import h5py
import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT, run_hwpg

from hwpg_cli.feet.pitch_limits import PEAK, PITCH_SHARE, ankle_pitches, pitch_profile
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import load_robot_spec

LISTING1 = ROOT / "commands" / "talos-listing1.txt"
TSS = 0.78


@pytest.fixture(scope="module")
def talos() -> MultibodyRobot:
    return MultibodyRobot(load_robot_spec("talos"))


def _ankle(talos) -> tuple[str, float, float, float, float]:
    """(name, lower, upper, reference, velocity limit) of the left ankle pitch, from the model."""
    model = talos.model
    j = model.getJointId("leg_left_5_joint")
    data = model.createData()
    pin.forwardKinematics(model, data, talos.q_ref)
    pin.updateFramePlacements(model, data)
    sole = data.oMf[model.getFrameId(talos.legs["left"].sole_frame_name)].rotation
    assert abs(data.oMi[j].rotation[:, 1] @ sole[:, 1]) > 0.99  # it turns about the sole's y axis
    jq, jv = model.joints[j].idx_q, model.joints[j].idx_v
    return ("leg_left_5_joint", model.lowerPositionLimit[jq], model.upperPositionLimit[jq], talos.q_ref[jq],
            model.velocityLimit[jv])


def _script(tmp_path, omega: float, tss: float = TSS) -> tuple:
    text = LISTING1.read_text().replace(":omega 0.0", f":omega {omega:g}").replace(
        ":singlesupporttime 0.78", f":singlesupporttime {tss:g}")
    path = tmp_path / "w.txt"
    path.write_text(text)
    line = next(i for i, ln in enumerate(text.splitlines(), start=1) if ln.startswith(":omega"))
    return path, line


def test_the_ankle_pitch_joints_come_from_the_model(talos):
    name, lower, upper, ref, v = _ankle(talos)
    found = {a.joint: a for a in ankle_pitches(talos)}
    assert set(found) == {"leg_left_5_joint", "leg_right_5_joint"}
    a = found[name]
    assert (a.lower, a.upper, a.reference, a.velocity) == (lower, upper, ref, v)


def test_omega_beyond_the_ankle_range_is_refused_at_the_command(talos, tmp_path):
    _, lower, upper, ref, _ = _ankle(talos)
    reach = math.degrees(min(upper - ref, ref - lower))
    script, line = _script(tmp_path, round(reach) + 2)
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 3
    assert re.match(rf"^\S*w\.txt:{line}:\d+: error: :omega ", r.stderr)
    assert "leg_left_5_joint" in r.stderr and f"{reach:.1f} deg" in r.stderr
    assert not (tmp_path / "w.h5").exists()


def test_omega_too_fast_for_the_velocity_limit_is_refused_with_the_largest_that_fits(talos, tmp_path):
    _, _, _, _, v = _ankle(talos)
    # the pitch's fastest rate is 1.875 ω / (Tss / 4); it may use PITCH_SHARE of the ankle's limit
    w_max = math.degrees(PITCH_SHARE * v * TSS / (4 * PEAK))
    script, line = _script(tmp_path, math.ceil(w_max) + 1)
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 3
    assert re.match(rf"^\S*w\.txt:{line}:\d+: error: :omega ", r.stderr)
    assert f"velocity limit {v:g} rad/s" in r.stderr and f"|:omega| <= {w_max:.1f}" in r.stderr
    assert not (tmp_path / "w.h5").exists()


@pytest.mark.parametrize("omega", [10.0, -10.0, 17.0])
def test_omega_within_the_limits_plans_a_valid_smooth_walk(talos, tmp_path, omega):
    _, _, _, _, v = _ankle(talos)
    script, _ = _script(tmp_path, omega)
    out = tmp_path / "w.h5"
    r = run_hwpg("plan", script, "-o", out)
    assert r.returncode == 0, r.stderr  # every check passes, joint velocities included
    with h5py.File(out, "r") as f:
        T = f.attrs["control_period"]
        pitch = f["feet/left/pitch"][()]
        z = f["feet/left/position"][()][:, 2]
        names = [n.decode() if isinstance(n, bytes) else n for n in f["joints"].attrs["joint_names"]][1:]
        qv = f["joints/v"][()][:, 6:]
        e = np.linalg.norm(f["zmp/multibody"][()] - f["zmp/reference"][()], axis=1)
    # the pitch reaches ±ω and its rate is the profile's, 7.5 ω / Tss, within PITCH_SHARE of the limit
    w = math.radians(omega)
    assert np.abs(pitch).max() == pytest.approx(abs(w), rel=1e-3)
    rate = np.abs(np.diff(pitch)).max() / T
    assert rate == pytest.approx(4 * PEAK * abs(w) / TSS, rel=0.02) and rate <= PITCH_SHARE * v
    assert np.abs(qv[:, names.index("leg_left_5_joint")]).max() < v
    # smooth: the sole height has no acceleration spike (the turning line moves smoothly in the air)
    acc = np.abs(np.diff(z, 2)) / T**2
    assert acc.max() < 10.0
    # and the second stage tracks it as it tracks the flat walk (tests/test_talos_physics.py: 7.1 mm)
    assert e.max() < 0.0071


def test_pitch_profile_is_the_three_smooth_turns():
    t = np.linspace(0, TSS, 781)
    p = pitch_profile(t, TSS, 0.2, TSS / 4)
    assert p[0] == 0.0 and abs(p[-1]) < 1e-12
    np.testing.assert_allclose(p[np.searchsorted(t, TSS / 4)], 0.2, atol=1e-6)
    np.testing.assert_allclose(p[np.searchsorted(t, 3 * TSS / 4)], -0.2, atol=1e-6)
    # zero rate at each phase boundary
    dp = np.gradient(p, t)
    for tb in (0.0, TSS / 4, 3 * TSS / 4, TSS):
        assert abs(dp[np.argmin(np.abs(t - tb))]) < 1e-2


def test_single_support_too_short_for_the_legs_exits_3_naming_the_joint(tmp_path):
    script, _ = _script(tmp_path, 0.0, tss=0.2)
    out = tmp_path / "w.h5"
    r = run_hwpg("plan", script, "-o", out)
    assert r.returncode == 3
    m = re.search(r"joint_velocities: (\S+) ([\d.]+) rad/s over its limit ([\d.]+) rad/s \(by ([\d.]+) rad/s\)",
                  r.stderr)
    assert m, r.stderr
    joint, value, limit, by = m.group(1), *map(float, m.groups()[1:])
    assert by == pytest.approx(value - limit, abs=2e-3)
    with h5py.File(out, "r") as f:  # written for inspection: the numbers are the file's own
        names = [n.decode() if isinstance(n, bytes) else n for n in f["joints"].attrs["joint_names"]][1:]
        j = names.index(joint)
        assert np.abs(f["joints/v"][()][:, 6 + j]).max() == pytest.approx(value, abs=1e-3)
        assert f["joints/limits/velocity"][j] == pytest.approx(limit)


def test_omega_within_the_reference_range_but_past_the_swinging_ankle_is_refused_at_the_command(talos, tmp_path):
    # :omega 45 is inside the ankle's 49.3 deg from the reference pose and slow enough at Tss 2.4 s, but in
    # the swings the ankle also follows the leg (about ±0.35 rad on Talos with flat feet): past its limit
    _, lower, upper, ref, v = _ankle(talos)
    assert math.radians(45) < min(upper - ref, ref - lower)  # the reference-pose range lets it through
    assert math.radians(45) < PITCH_SHARE * v * 2.4 / (4 * PEAK)  # and so does the velocity share
    script, line = _script(tmp_path, 45, tss=2.4)
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 3, r.stderr
    m = re.match(rf"^\S*w\.txt:{line}:\d+: error: :omega 45 turns (leg_(left|right)_5_joint) past its (lower|upper) "
                 r"limit .*\(expected \|:omega\| <= ([\d.]+) with these steps\)$", r.stderr.strip())
    assert m, r.stderr
    assert not (tmp_path / "w.h5").exists()
    # the largest |:omega| it offers plans, every check passing (joint limits included)
    offered = float(m.group(4))
    assert 10.0 < offered < 45.0
    script, _ = _script(tmp_path, offered, tss=2.4)
    r = run_hwpg("plan", script, "-o", tmp_path / "w.h5")
    assert r.returncode == 0, r.stderr
