"""Leg joints named by what they do: hip yaw/roll/pitch, knee, ankle pitch/roll.

The name comes from the model, not from the joint's name: a joint's rotation
axis in the world at the model's neutral configuration (z: yaw, x: roll, y:
pitch), and its place along a six-joint leg (three hip joints, the knee, two
ankle joints). Talos's ``leg_left_4_joint`` is the knee, G1's
``left_hip_pitch_joint`` a hip pitch.
"""

from __future__ import annotations

from typing import Any

import numpy as np

AXES = ("roll", "pitch", "yaw")  # the world axis x, y, z a joint turns about
PARTS_6 = ("hip", "hip", "hip", "knee", "ankle", "ankle")


def _axis(pin: Any, model: Any, data: Any, joint_id: int) -> np.ndarray:
    joint = model.joints[joint_id]
    short = joint.shortname()
    if short.startswith("JointModelR") and short[-1] in "XYZ" and "Unaligned" not in short:
        local = np.eye(3)["XYZ".index(short[-1])]
    elif hasattr(joint, "extract"):
        local = np.asarray(getattr(joint.extract(), "axis", np.zeros(3)), float)
    else:
        local = np.zeros(3)
    return data.oMi[joint_id].rotation @ local


def leg_joint_labels(urdf: str, legs: dict[str, list[str]]) -> dict[str, str]:
    """``joint name → "hip yaw"`` for the leg joints of the model ``urdf`` (relative to example-robot-data)."""
    import pinocchio as pin

    from hwpg_cli.robot.model_files import model_file

    model = pin.buildModelFromUrdf(str(model_file(urdf)), pin.JointModelFreeFlyer())
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    labels = {}
    for names in legs.values():
        for k, name in enumerate(names):
            axis = np.abs(_axis(pin, model, data, model.getJointId(name)))
            turn = AXES[int(np.argmax(axis))] if axis.max() > 0.9 else ""
            part = PARTS_6[k] if len(names) == 6 else ""
            labels[name] = "knee" if part == "knee" else f"{part} {turn}".strip() or name
    return labels
