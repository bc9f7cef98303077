"""Joints the plan never moves, welded at their planned value before pybullet loads the model.

A joint motor costs bullet's multibody solver a constraint row and a link of
the articulated-body recursion at every step, whether the joint moves or not.
Listing 1 moves 14 of Talos' 32 joints (legs, shoulder pitch); the torso, head,
grippers and most arm joints stay put. A joint outside the legs whose planned
position does not change (by more than :data:`STILL_RANGE`) becomes a fixed
joint at that position, and :func:`~hwpg_cli.simulate.urdf.merge_fixed_links`
folds its child into its parent, inertia included. Leg joints are never welded:
the feet, their contacts and the sole frames hang below them.

A welded joint is perfectly rigid where its motor, bounded by the URDF effort,
would give a little under load: on listing 1 (1 ms steps) the final base error
goes from 1.3 to 2.1 mm and the replay takes half the CPU (docs/simulate.md).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping

import numpy as np

from hwpg_cli.simulate.origins import frame_of, set_frame
from hwpg_cli.simulate.sole_contacts import kinematic_joints

#: a joint whose planned position spans at most this is still [rad or m]
STILL_RANGE = 1e-9


def still_joints(q_joints: np.ndarray, names: Iterable[str], never: Iterable[str]) -> dict[str, float]:
    """The joints to weld: name → planned position, for every still joint not in ``never``.

    Args:
        q_joints: (N, n) planned joint positions [rad or m], columns in the order of ``names``.
        names: joint names.
        never: joints that must keep their motor (the legs).
    """
    keep = set(never)
    span = np.ptp(q_joints, axis=0) if q_joints.shape[0] else np.zeros(q_joints.shape[1])
    return {n: float(q_joints[0, i]) for i, n in enumerate(names) if n not in keep and span[i] <= STILL_RANGE}


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def weld_joints(text: str, positions: Mapping[str, float]) -> str:
    """The URDF with the named revolute or prismatic joints made fixed at ``positions``.

    The joint's motion at its position is composed into its ``<origin>``, so the
    child link sits where the moving joint would have put it.
    """
    root = ET.fromstring(text)
    for joint in kinematic_joints(root):
        name = joint.get("name", "")
        if name not in positions or joint.get("type") not in ("revolute", "continuous", "prismatic"):
            continue
        a = joint.find("axis")
        axis = np.array([float(v) for v in (a.get("xyz", "1 0 0") if a is not None else "1 0 0").split()])
        axis = axis / np.linalg.norm(axis)
        R, p = frame_of(joint)
        value = positions[name]
        if joint.get("type") == "prismatic":
            p = p + R @ (axis * value)
        else:
            R = R @ _rotation(axis, value)
        set_frame(joint, R, p)
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller", "calibration"):
            for el in joint.findall(tag):
                joint.remove(el)
    return ET.tostring(root, encoding="unicode")
