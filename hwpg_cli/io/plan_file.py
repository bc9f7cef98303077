"""A :class:`PlanResult` → the trajectory file of ``docs/hdf5.md``."""

from __future__ import annotations

import datetime
import json
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli import __version__
from hwpg_cli.core.physics import GRAVITY
from hwpg_cli.geometry.rotations import quat_to_matrix, yaw_to_matrix
from hwpg_cli.io.columns import configuration_columns, velocity_columns
from hwpg_cli.io.trajectory_file import Dataset, write_trajectory
from hwpg_cli.pipeline import PlanResult
from hwpg_cli.robot.robot_file import SIDES
from hwpg_cli.steps.footsteps import LEFT, RIGHT


def waist_poses(result: PlanResult) -> tuple[np.ndarray, np.ndarray]:
    """(rows, 3) waist positions and (rows, 3, 3) orientations (the CoM point for a point mass)."""
    if result.motion is not None:
        q = result.motion.posture.q
        return q[:, :3].copy(), quat_to_matrix(q[:, 3:7])
    return result.com.position.copy(), yaw_to_matrix(result.com.yaw)


def zmp_in_waist(result: PlanResult) -> np.ndarray:
    """The ZMP reference (on the ground) in the waist frame: R_waistᵀ·(p_zmp − p_waist)."""
    p, R = waist_poses(result)
    z = np.zeros((p.shape[0], 3))
    z[:, :2] = result.zmp_reference
    return np.einsum("nji,nj->ni", R, z - p)


def footstep_table(result: PlanResult) -> dict[str, np.ndarray]:
    plan, tl, T = result.plan, result.timeline, result.params.period
    end_time = result.time[-1]
    pos, yaw, side, t_land, t_lift = [], [], [], [], []
    lift_of: dict[int, list[float]] = {}
    for st, ph in zip(plan.steps, tl.swings):
        lift_of.setdefault(st.side, []).append(ph.ss * T)
    next_lift = {s: iter(v) for s, v in lift_of.items()}
    for s, pose in ((LEFT, plan.left0), (RIGHT, plan.right0)):
        pos.append((pose.x, pose.y, 0.0))
        yaw.append(pose.yaw)
        side.append(s)
        t_land.append(0.0)
        t_lift.append(next(next_lift[s], end_time) if s in next_lift else end_time)
    for st, ph in zip(plan.steps, tl.swings):
        pos.append((st.target.x, st.target.y, 0.0))
        yaw.append(st.target.yaw)
        side.append(st.side)
        t_land.append(ph.end * T)
        t_lift.append(next(next_lift[st.side], end_time))
    return {"position": np.array(pos), "yaw": np.array(yaw), "side": np.array(side, dtype=np.int8),
            "t_land": np.array(t_land), "t_liftoff": np.array(t_lift)}


def plan_datasets(result: PlanResult) -> dict[str, Dataset]:
    com, c1 = result.com, result.com_stage1
    ds: dict[str, Dataset] = {
        "time": Dataset(result.time, "s"),
        "com/position": Dataset(com.position, "m", "world"),
        "com/velocity": Dataset(com.velocity, "m/s", "world"),
        "com/acceleration": Dataset(com.acceleration, "m/s^2", "world"),
        "com/position_stage1": Dataset(c1.position, "m", "world"),
        "com/yaw": Dataset(com.yaw, "rad", "world"),
        "zmp/reference": Dataset(result.zmp_reference, "m", "world"),
        "zmp/target_waist": Dataset(zmp_in_waist(result), "m", "waist"),
    }
    for side in SIDES:
        f = result.feet.side(side)
        ds[f"feet/{side}/position"] = Dataset(f.position, "m", "world")
        ds[f"feet/{side}/orientation"] = Dataset(f.quaternion(), "", "world", quat_order="xyzw")
        ds[f"feet/{side}/yaw"] = Dataset(f.yaw, "rad", "world")
        ds[f"feet/{side}/pitch"] = Dataset(f.pitch, "rad", "world")
        ds[f"feet/{side}/contact"] = Dataset(f.contact, "", "")
        for name, (values, units, frame) in f.extra.items():
            ds[f"feet/{side}/{name}"] = Dataset(values, units, frame)
        if f.toe is not None and f.toe_angle is not None:
            ds[f"feet/{side}/toe_angle"] = Dataset(f.toe_angle, "rad", "sole")
            ds[f"feet/{side}/toe_joint"] = Dataset(np.array([f.toe.position, f.toe.length, f.toe.kp, f.toe.kd]),
                                                   "m, m, N.m/rad, N.m.s/rad", "sole")
    for name, (values, units, frame) in {**result.plan.extra, **com.extra}.items():
        ds[name] = Dataset(values, units, frame)
    table = footstep_table(result)
    units = {"position": ("m", "world"), "yaw": ("rad", "world"), "side": ("", ""), "t_land": ("s", ""),
             "t_liftoff": ("s", "")}
    for k, v in table.items():
        ds[f"footsteps/{k}"] = Dataset(v, *units[k])
    m = result.motion
    if m is not None:
        names = result.robot.joint_names()
        q_columns, v_columns = configuration_columns(result.robot.model), velocity_columns(result.robot.model)
        ds["joints/q"] = Dataset(m.posture.q, "m, rad", "world", joint_names=names, quat_order="xyzw",
                                 columns=",".join(q_columns))
        ds["joints/v"] = Dataset(m.v, "m/s, rad/s", "local", columns=",".join(v_columns))
        ds["joints/a"] = Dataset(m.a, "m/s^2, rad/s^2", "local", columns=",".join(v_columns))
        # the multibody model of a toe-gait plan has no toe joint (the paper evaluates it so too)
        flat_footed = result.feet.left.toe is not None
        ds["zmp/multibody"] = Dataset(m.zmp, "m", "world", model=(
            f"{result.robot.model_label}, flat-footed: the toe segment is welded to the sole (the model has no toe "
            "joint)" if flat_footed else result.robot.model_label))
        ds["com/multibody"] = Dataset(m.com, "m", "world")
        model = result.robot.model
        ds["joints/limits/lower"] = Dataset(model.lowerPositionLimit[7:], "rad", "")
        ds["joints/limits/upper"] = Dataset(model.upperPositionLimit[7:], "rad", "")
        ds["joints/limits/velocity"] = Dataset(model.velocityLimit[6:], "rad/s", "")
        ds["joints/limits/effort"] = Dataset(model.effortLimit[6:], "N.m", "")
        if result.zmp_stage1 is not None:
            ds["zmp/multibody_stage1"] = Dataset(result.zmp_stage1, "m", "world")
    return ds


def plan_contents(result: PlanResult, script_text: str, script_name: str):
    """(root attributes, datasets, group attributes) of the trajectory file of ``result``."""
    spec = result.spec
    attrs = {
        "hwpg_version": __version__,
        "robot": spec.name,
        "robot_file": spec.text,
        "robot_model": result.robot.model_label,
        "multibody": result.motion is not None,
        "script": script_text,
        "script_name": script_name,
        "parameters": result.parameters_json,
        "control_period": result.params.period,
        "com_height": float(result.com.position[0, 2]),
        "gravity": GRAVITY,
        "zmp_algorithm": result.algorithm.name,
        "stages": result.stages,
        "zmp_frame": result.params.zmp_frame,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    sole = spec.sole
    groups: dict[str, dict[str, Any]] = {
        "footsteps": {"sole_xmin": sole.xmin, "sole_xmax": sole.xmax, "sole_ymin": sole.ymin, "sole_ymax": sole.ymax}}
    if result.motion is not None:
        groups["joints"] = {
            "joint_names": result.robot.joint_names(), "quat_order": "xyzw",
            "legs": json.dumps({s: list(result.robot.legs[s].joint_names) for s in SIDES}),
            "reference_pose": spec.reference_pose}
    return attrs, plan_datasets(result), groups


def write_plan(result: PlanResult, path: Path, script_text: str, script_name: str) -> None:
    """Write the complete trajectory file of ``result`` at ``path`` (inside ``atomic_output``)."""
    write_trajectory(path, *plan_contents(result, script_text, script_name))
