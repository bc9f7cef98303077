"""Robot files for any humanoid: model paths, optional SRDF, soles as frame + offset, per-side rectangles.

The truth is pinocchio on the original model files (forward kinematics of the
URDF frames), the files' own numbers (the offsets and rectangles written in
the robot file), and a model copied out of example-robot-data into a temporary
folder (the copy must be the one that is read).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.errors import RobotFileError
from hwpg_cli.pipeline import load_robot
from hwpg_cli.robot.model_files import example_robot_data_dir
from hwpg_cli.robot.robot_file import load_robot_spec, parse_robot_spec

ROOT = Path(__file__).resolve().parents[1]
G1_TEXT = (ROOT / "robots" / "g1.toml").read_text(encoding="utf-8")
G1_URDF = "g1_description/urdf/g1_29dof_rev_1_0.urdf"


def copied_g1(tmp_path: Path) -> Path:
    """G1's URDF and meshes copied to ``tmp_path/my_g1``, the meshes named relative to the URDF."""
    src = example_robot_data_dir() / "g1_description"
    dst = tmp_path / "my_g1"
    shutil.copytree(src / "meshes", dst / "meshes")
    (dst / "urdf").mkdir()
    text = (src / "urdf" / "g1_29dof_rev_1_0.urdf").read_text(encoding="utf-8")
    text = text.replace("package://example-robot-data/robots/g1_description/meshes/", "../meshes/")
    (dst / "urdf" / "g1.urdf").write_text(text, encoding="utf-8")
    return dst / "urdf" / "g1.urdf"


def test_model_relative_to_the_robot_file(tmp_path):
    urdf = copied_g1(tmp_path)
    robot_file = tmp_path / "g1-copy.toml"
    robot_file.write_text(G1_TEXT.replace(G1_URDF, "my_g1/urdf/g1.urdf"), encoding="utf-8")
    spec = load_robot_spec(str(robot_file))
    robot = load_robot(spec)
    assert robot.urdf_path.resolve() == urdf.resolve()
    # the stored copy of the robot file finds the same model again, from anywhere
    again = load_robot(parse_robot_spec(spec.text, "stored copy"))
    assert again.urdf_path.resolve() == urdf.resolve()
    # the collision meshes are read from the copy (relative mesh paths), as many as in example-robot-data
    from hwpg_cli.validation.collision import collision_model

    mine, erd = collision_model(robot), collision_model(load_robot(load_robot_spec("g1")))
    assert len(mine.pair_names) == len(erd.pair_names) > 100


def test_model_by_absolute_path_through_the_cli(tmp_path):
    urdf = copied_g1(tmp_path)
    (tmp_path / "elsewhere").mkdir()
    robot_file = tmp_path / "elsewhere" / "g1.toml"
    robot_file.write_text(G1_TEXT.replace(G1_URDF, str(urdf)), encoding="utf-8")
    script = tmp_path / "walk.txt"
    script.write_text(":comheight 0.62\n:singlesupporttime 0.6\n:doublesupporttime 0.1\n:stepheight 0.04\n"
                      ":supportfoot -1\n:steps 0.1 0 0 0.1 0 0\n:lastsupport\n:finish\n", encoding="utf-8")
    out = tmp_path / "walk.h5"
    p = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", str(script), "--robot", str(robot_file),
                        "-o", str(out), "-v"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "self_collision" in p.stdout and "SKIP  self_collision" not in p.stdout
    import h5py

    with h5py.File(out) as f:
        assert str(urdf) in f.attrs["robot_model"]


def test_missing_model_file_says_where_it_looked(tmp_path):
    robot_file = tmp_path / "r.toml"
    robot_file.write_text(G1_TEXT.replace(G1_URDF, "nope/robot.urdf"), encoding="utf-8")
    with pytest.raises(RobotFileError) as e:
        load_robot(load_robot_spec(str(robot_file)))
    msg = str(e.value)
    assert "model.urdf" in msg and str(tmp_path / "nope" / "robot.urdf") in msg and "example-robot-data" in msg


def test_reference_pose_from_joint_values_without_srdf():
    spec = load_robot_spec("g1")
    assert spec.srdf == "" and spec.reference_joints["left_knee_joint"] == pytest.approx(0.70)
    robot = load_robot(spec)
    model = robot.model
    for j in range(2, model.njoints):
        iq = model.joints[j].idx_q
        assert robot.q_ref[iq] == pytest.approx(spec.reference_joints.get(model.names[j], 0.0))
    left, right = robot.sole_placements(robot.q_ref)
    assert left.translation[2] == pytest.approx(0.0, abs=1e-12) and right.translation[2] == pytest.approx(0.0,
                                                                                                         abs=1e-12)


@pytest.mark.parametrize("edit, key", [
    (lambda t: t.replace("[model.reference_pose]\n", '[model.poses]\n').replace(
        'urdf = "g1', 'reference_pose = "standing"\nurdf = "g1'), "model.srdf"),
    (lambda t: t.replace("left_knee_joint = 0.70", "left_kneee_joint = 0.70"), "left_kneee_joint"),
    (lambda t: t.replace("left_knee_joint = 0.70", 'left_knee_joint = "bent"'), "model.reference_pose.left_knee"),
])
def test_reference_pose_errors(edit, key):
    with pytest.raises(RobotFileError) as e:
        load_robot(parse_robot_spec(edit(G1_TEXT), "g1-edited.toml"))
    assert key in str(e.value) and "g1-edited.toml" in str(e.value)


def test_sole_is_the_frame_plus_its_offset():
    """The planner's sole is 3.5 cm below G1's ankle roll frame, along that frame's z (the file's offset)."""
    robot = load_robot(load_robot_spec("g1"))
    model, data = robot.model, robot.model.createData()
    q = robot.q_ref.copy()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q[7:] = robot.q_ref[7:] + rng.uniform(-0.3, 0.3, model.nq - 7)
        pin.framesForwardKinematics(model, data, q)
        for side in ("left", "right"):
            ankle = data.oMf[model.getFrameId(f"{side}_ankle_roll_link")]
            sole = data.oMf[robot.legs[side].sole_frame_id]
            np.testing.assert_allclose(sole.translation, ankle.translation - 0.035 * ankle.rotation[:, 2], atol=1e-12)
            np.testing.assert_allclose(sole.rotation, ankle.rotation, atol=1e-12)


ASYMMETRIC = G1_TEXT.replace("""[sole]
xmin = -0.05
xmax = 0.12
ymin = -0.025
ymax = 0.025""", """[sole.left]
xmin = -0.05
xmax = 0.12
ymin = -0.021
ymax = 0.029

[sole.right]
xmin = -0.05
xmax = 0.12
ymin = -0.029
ymax = 0.021""")


def test_asymmetric_soles_are_centred_sideways():
    spec = parse_robot_spec(ASYMMETRIC, "asym.toml")
    assert spec.soles["left"].ymax == pytest.approx(0.029) and spec.soles["right"].ymin == pytest.approx(-0.029)
    assert (spec.sole.ymin, spec.sole.ymax) == pytest.approx((-0.025, 0.025))
    assert spec.legs["left"].sole_offset[:3] == pytest.approx((0.0, 0.004, -0.035))
    assert spec.legs["right"].sole_offset[:3] == pytest.approx((0.0, -0.004, -0.035))
    robot, plain = load_robot(spec), load_robot(load_robot_spec("g1"))
    for side, dy in (("left", 0.004), ("right", -0.004)):
        a = robot.sole_placements(robot.q_ref)[0 if side == "left" else 1]
        b = plain.sole_placements(plain.q_ref)[0 if side == "left" else 1]
        np.testing.assert_allclose(a.translation - b.translation, [0.0, dy, 0.0], atol=1e-12)


def test_soles_of_different_shapes_are_refused():
    text = ASYMMETRIC.replace("ymin = -0.029\nymax = 0.021", "ymin = -0.045\nymax = 0.021")
    with pytest.raises(RobotFileError, match="differ by 8.0 mm"):
        parse_robot_spec(text, "asym.toml")


def _hwpg(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def test_robot_init_reads_the_urdf_and_says_what_it_could_not_decide(tmp_path):
    """``hwpg robot init`` on a G1 copied out of example-robot-data: the feet from its contact spheres."""
    import xml.etree.ElementTree as ET

    urdf = copied_g1(tmp_path)
    out = tmp_path / "robots" / "mine.toml"
    out.parent.mkdir()
    p = _hwpg("robot", "init", urdf, "-o", out, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "not decided: no arm swing" in p.stdout and "not decided: no SRDF" in p.stdout
    spec = load_robot_spec(str(out))
    assert spec.urdf == "../my_g1/urdf/g1.urdf"
    # the truth: the four contact spheres of the left foot in the URDF
    link = next(lk for lk in ET.parse(urdf).getroot().iter("link") if lk.get("name") == "left_ankle_roll_link")
    spheres = [(np.array([float(v) for v in c.find("origin").get("xyz").split()]),
                float(c.find("geometry/sphere").get("radius"))) for c in link.findall("collision")]
    bottom = min(c[2] - r for c, r in spheres)
    assert spec.legs["left"].sole_frame == "left_ankle_roll_link"
    assert spec.legs["left"].sole_offset[2] == pytest.approx(bottom, abs=1e-4)
    xs, ys = [c[0] for c, _ in spheres], [c[1] for c, _ in spheres]
    assert (spec.soles["left"].xmin, spec.soles["left"].xmax) == pytest.approx((min(xs), max(xs)), abs=1e-4)
    assert (spec.soles["left"].ymin, spec.soles["left"].ymax) == pytest.approx((min(ys), max(ys)), abs=1e-4)
    # a reference pose with bent knees, the soles flat on the ground
    robot = load_robot(spec)
    for side in ("left", "right"):
        assert robot.q_ref[robot.legs[side].q_idx[3]] > 0.3
    for sole in robot.sole_placements(robot.q_ref):
        np.testing.assert_allclose(sole.rotation, np.eye(3), atol=1e-8)
        assert sole.translation[2] == pytest.approx(0.0, abs=1e-9)
    # and it plans the walk for any robot
    walk = tmp_path / "walk.h5"
    p = _hwpg("plan", ROOT / "commands" / "walk-forward.txt", "--robot", out, "-o", walk, "--no-validate",
              cwd=tmp_path)
    assert p.returncode == 0, p.stderr


def test_robot_init_refuses_a_robot_without_legs(tmp_path):
    urdf = example_robot_data_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    if not urdf.is_file():
        pytest.skip("no UR5 in this example-robot-data")
    out = tmp_path / "ur5.toml"
    p = _hwpg("robot", "init", urdf, "-o", out, cwd=tmp_path)
    assert p.returncode == 2 and not out.exists()
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


@pytest.mark.parametrize("robot", ["g1", "romeo", "talos"])
@pytest.mark.parametrize("feet", ["box", "mesh"])
def test_replay_touches_the_ground_with_the_soles_only(robot, feet):
    """The URDF pybullet loads keeps collision shapes on the feet only: a box on each sole, or the feet's own."""
    import xml.etree.ElementTree as ET

    from hwpg_cli.simulate.urdf import loadable_urdf

    spec = load_robot_spec(robot)
    model = load_robot(spec)
    with loadable_urdf(spec, feet, merge_fixed=False) as (path, soles):
        root = ET.parse(path).getroot()
    with_shapes = {lk.get("name"): lk.findall("collision") for lk in root.iter("link") if lk.findall("collision")}
    # the truth: the links below each ankle joint, from the URDF's own joints
    parent = {j.find("child").get("link"): j.find("parent").get("link") for j in root.findall("joint")}
    ankle_child = {j.find("child").get("link") for j in root.findall("joint")
                   if j.get("name") in {spec.legs[s].joints[-1] for s in ("left", "right")}}

    def on_foot(link):
        while link in parent:
            if link in ankle_child:
                return True
            link = parent[link]
        return link in ankle_child

    assert with_shapes and all(on_foot(name) for name in with_shapes)
    if feet == "box":
        assert sum(len(c) for c in with_shapes.values()) == 2
        assert all(c[0].find("geometry/box") is not None for c in with_shapes.values())
    assert set(soles) == {"left", "right"}
    del model


def test_robot_replay_settings_apply_where_the_command_line_gave_none():
    from hwpg_cli.simulate.replay import ReplayOptions
    from hwpg_cli.simulate.robot_settings import with_robot_settings

    spec = load_robot_spec("g1")
    assert spec.replay == {"solver_iterations": 60, "dt": 0.001, "still_joints": "motor"}
    chosen = with_robot_settings(ReplayOptions(), spec)
    assert (chosen.solver_iterations, chosen.dt, chosen.weld_still) == (60, 0.001, False)
    given = ReplayOptions(solver_iterations=25, dt=0.002, robot_may_set=("kp", "kd"))
    chosen = with_robot_settings(given, spec)
    assert (chosen.solver_iterations, chosen.dt, chosen.weld_still) == (25, 0.002, True)
    assert with_robot_settings(ReplayOptions(), load_robot_spec("talos")) == ReplayOptions()
    for bad, key in (("solver_iterations = 0", "replay.solver_iterations"), ("gains = 1.0", "replay.gains"),
                     ('still_joints = "glue"', "replay.still_joints"), ("still_joints = 1", "replay.still_joints")):
        with pytest.raises(RobotFileError, match=key):
            parse_robot_spec(G1_TEXT.replace("solver_iterations = 60", bad)
                             .replace('still_joints = "motor"', "" if "still" in bad else 'still_joints = "motor"'),
                             "g1-edited.toml")
