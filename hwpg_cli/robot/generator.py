"""``hwpg robot init``: a robot file written from a URDF, and the list of what it could not decide.

From the URDF alone it finds the legs and feet (:mod:`hwpg_cli.robot.foot_geometry`),
the sole frames, offsets and rectangles from the feet's collision geometry, and
a reference pose with bent knees: each leg is solved by the numerical IK for
flat soles under the hips, the hips lowered by :data:`KNEE_BEND` of the
straight leg's hip–ankle distance. It suggests a gait for the robot's size in
``[walk]`` (CoM height of that pose; step height and times scaled by the leg
length from Talos's). What it cannot know — arm-swing joints, an SRDF's
collision list, legs of other than 6 joints — it says, and leaves to the user.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.foot_geometry import Foot, feet_of
from hwpg_cli.robot.model_paths import package_dirs

#: the hips are lowered by this fraction of the straight legs' hip–ankle distance
KNEE_BEND = 0.06
#: Talos's leg (hip–ankle, straight) [m] and the gait its scripts use, scaled to other legs
TALOS_LEG, TALOS_STEP_HEIGHT, TALOS_TSS = 0.705, 0.07, 0.78


@dataclass(frozen=True)
class GeneratedRobot:
    """The robot file's text and the notes on what it could not decide."""

    text: str
    notes: tuple[str, ...]


def _bent_pose(model: Any, feet: dict[str, Foot]) -> tuple[np.ndarray, dict[str, np.ndarray], float]:
    """A configuration with both soles flat under the hips, knees bent; also the legs' length [m]."""
    import pinocchio as pin

    from hwpg_cli.posture.newton_ik import LegChain, solve_leg_ik_numeric

    q = pin.neutral(model)
    data = model.createData()
    out, length = {}, 0.0
    for side, foot in feet.items():
        fid = model.getFrameId(foot.frame)
        chain = LegChain.from_model(model, foot.joints, fid, q)
        pin.framesForwardKinematics(model, data, q)
        sole = data.oMf[fid]
        sole_M = sole.copy()
        sole_M.translation = sole.translation + np.array([0.0, 0.0, KNEE_BEND * chain.longest])
        # start from a bent knee in the direction its limits allow
        start = np.clip(np.zeros(len(foot.joints)), chain.lower, chain.upper)
        knee = 3 if len(foot.joints) == 6 else len(foot.joints) // 2
        start[knee] = 0.5 if chain.upper[knee] > 0.5 else -0.5
        res = solve_leg_ik_numeric(chain, np.zeros(3), np.eye(3), sole_M.translation, sole_M.rotation @ np.eye(3),
                                   q0=start)
        if not res.converged.all():
            raise RobotFileError(f"cannot bend the {side} leg within its limits to stand "
                                 f"({KNEE_BEND * 100:g} % lower than straight)")
        out[side] = res.q[0]
        q[list(chain.q_indices)] = res.q[0]
        length = max(length, chain.longest)
    return q, out, length


def generate(urdf: Path, written_as: str, name: str) -> GeneratedRobot:
    """The robot file of ``urdf`` (named ``written_as`` in the file) and what could not be decided."""
    import pinocchio as pin

    if not urdf.is_file():
        raise RobotFileError(f"{urdf}: no such URDF file")
    try:
        model, feet, notes = feet_of(urdf, package_dirs(urdf))
    except (ValueError, RuntimeError, LookupError) as exc:
        raise RobotFileError(f"{urdf}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    notes = list(notes)
    if set(feet) != {"left", "right"} or any(len(f.joints) != 6 for f in feet.values()):
        raise RobotFileError(f"{urdf}: cannot write a robot file: " + "; ".join(notes or ["legs not found"]))
    q, _, length = _bent_pose(model, feet)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    soles = [data.oMf[model.getFrameId(feet[s].frame)].act(np.array(feet[s].offset)) for s in ("left", "right")]
    com_height = float(pin.centerOfMass(model, data, q)[2] - np.mean([p[2] for p in soles]))
    scale = length / TALOS_LEG
    walk = {"comheight": round(com_height, 3), "stepheight": round(TALOS_STEP_HEIGHT * scale, 3),
            "singlesupporttime": round(max(0.5, TALOS_TSS * np.sqrt(scale)) / 0.005) * 0.005,
            "doublesupporttime": 0.1}
    notes += [
        "no SRDF: joined links and pairs touching in the reference pose are left out of the self-collision check "
        "automatically; name an SRDF in model.srdf to disable more",
        "no arm swing: add an [arm_swing] table (the joints that swing the hands along x) to move the arms",
        f"[walk] is a guess for a {length:.2f} m leg: check the plans (hwpg plan -v) and the replays "
        "(hwpg simulate) and adjust",
    ]
    text = _toml(name, written_as, model, q, feet, walk, notes)
    return GeneratedRobot(text, tuple(notes))


def _toml(name: str, urdf: str, model, q: np.ndarray, feet: dict[str, Foot], walk: dict, notes: list[str]) -> str:
    lines = [f"# Written by 'hwpg robot init' from {Path(urdf).name}. Check it; see docs/robots.md.", "#"]
    lines += [f"# Not decided: {n}" for n in notes]
    lines += ["", f"name = {json.dumps(name)}", f"description = {json.dumps(f'{name}, from {Path(urdf).name}')}",
              "", "[model]", 'kind = "multibody"', f"urdf = {json.dumps(urdf)}", "",
              "# Knees bent, soles flat under the hips [rad]; joints not listed are at 0.",
              "[model.reference_pose]"]
    for side in ("left", "right"):
        for jn in feet[side].joints:
            lines.append(f"{jn} = {round(float(q[model.joints[model.getJointId(jn)].idx_q]), 4) + 0.0:.4f}")
    for side in ("left", "right"):
        f = feet[side]
        lines += ["", f"[legs.{side}]", f"joints = {json.dumps(list(f.joints))}", f"sole_frame = {json.dumps(f.frame)}"]
        if any(f.offset):
            lines.append(f"sole_offset = [{', '.join(f'{v:.4f}' for v in f.offset)}]")
    lines += ["", "# The soles: the foot's collision geometry within 4 mm of its lowest point, in the sole frame [m]."]
    for side in ("left", "right"):
        r = feet[side].rectangle
        lines += [f"[sole.{side}]", f"xmin = {r[0]:.4f}", f"xmax = {r[1]:.4f}", f"ymin = {r[2]:.4f}",
                  f"ymax = {r[3]:.4f}", ""]
    lines += ["# A gait for the robot's size (the script and --set override it).", "[walk]"]
    lines += [f"{k} = {v:.3f}" for k, v in walk.items()]
    return "\n".join(lines) + "\n"
