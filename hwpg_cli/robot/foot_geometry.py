"""What a URDF says about a humanoid's legs and feet, for ``hwpg robot init``.

The feet are the two bodies whose collision geometry reaches lowest with every
joint at zero (one on each side of the base); a leg is the chain of revolute
joints from the base to the foot. The sole plane is the lowest point of the
foot's collision geometry, the sole rectangle the bounding box (in the foot
frame's x and y) of the geometry points within :data:`SOLE_BAND` of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: collision points at most this far above the lowest one belong to the sole [m]
SOLE_BAND = 0.004


@dataclass(frozen=True)
class Foot:
    """One foot found in the model.

    Attributes:
        side: ``"left"`` or ``"right"``.
        joints: the leg's revolute joints, base to foot.
        frame: the model frame the sole is attached to.
        offset: the sole plane below ``frame``, along its z [m] (x, y, z).
        rectangle: (xmin, xmax, ymin, ymax) of the sole in the frame [m].
    """

    side: str
    joints: tuple[str, ...]
    frame: str
    offset: tuple[float, float, float]
    rectangle: tuple[float, float, float, float]


def geometry_points(geom_object) -> np.ndarray:
    """(P, 3) points of one collision geometry in its parent joint's frame [m]."""
    g = geom_object.geometry
    name = type(g).__name__
    local: np.ndarray
    if hasattr(g, "buildConvexRepresentation") or name.startswith("BVH"):
        local = np.asarray(g.vertices(), dtype=float).reshape(-1, 3)
    elif name == "Sphere":
        r = float(g.radius)
        local = np.array([[0, 0, -r], [r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r]], dtype=float)
    elif name == "Box":
        h = np.asarray(g.halfSide, dtype=float)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    elif name == "Cylinder":
        r, half = float(g.radius), float(g.halfLength)
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        ring = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])
        local = np.vstack([ring + [0, 0, -half], ring + [0, 0, half]])
    else:
        local = np.zeros((0, 3))
    M = geom_object.placement
    return local @ M.rotation.T + M.translation


def find_feet(model, gm) -> dict[str, int]:
    """side → pinocchio joint carrying the foot: the lowest collision geometry left and right of the base."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    lowest: dict[int, tuple[float, float]] = {}
    for g in gm.geometryObjects:
        pts = geometry_points(g)
        if pts.size == 0 or g.parentJoint <= 1:
            continue
        M = data.oMi[g.parentJoint]
        w = pts @ M.rotation.T + M.translation
        z, y = float(w[:, 2].min()), float(w[:, 1].mean())
        if g.parentJoint not in lowest or z < lowest[g.parentJoint][0]:
            lowest[g.parentJoint] = (z, y)
    out = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        cands = [(z, j) for j, (z, y) in lowest.items() if y * sign > 0]
        if cands:
            out[side] = min(cands)[1]
    return out


def leg_chain(model, foot_joint: int) -> tuple[str, ...]:
    """Revolute joints from the base (free flyer excluded) to ``foot_joint``."""
    names = []
    j = foot_joint
    while j > 1:
        if model.joints[j].nq == 1:
            names.append(model.names[j])
        j = model.parents[j]
    return tuple(reversed(names))


def sole_of(model, gm, foot_joint: int, side: str) -> tuple[str, tuple[float, float, float], tuple]:
    """(frame, offset, rectangle) of the sole of the foot carried by ``foot_joint``.

    The frame is a frame named ``*sole*`` on the foot when there is one, else the foot's
    first body frame; the sole plane is the lowest collision point below it.
    """
    import pinocchio as pin

    frames = [f for f in model.frames if f.parentJoint == foot_joint and f.type in (
        pin.FrameType.BODY, pin.FrameType.FIXED_JOINT, pin.FrameType.OP_FRAME)]
    soles = [f for f in frames if "sole" in f.name.lower() and f.type == pin.FrameType.BODY]
    bodies = [f for f in frames if f.type == pin.FrameType.BODY]
    frame = (soles or bodies or frames)[0]
    found = [geometry_points(g) for g in gm.geometryObjects if g.parentJoint == foot_joint]
    found = [p for p in found if p.size]
    if not found:
        raise LookupError(f"the {side} foot ({model.names[foot_joint]}) has no collision geometry")
    M = frame.placement
    local = (np.vstack(found) - M.translation) @ M.rotation  # points in the frame
    zmin = float(local[:, 2].min())
    low = local[local[:, 2] <= zmin + SOLE_BAND]
    rect = (float(low[:, 0].min()), float(low[:, 0].max()), float(low[:, 1].min()), float(low[:, 1].max()))
    offset = (0.0, 0.0, zmin) if abs(zmin) > 1e-4 else (0.0, 0.0, 0.0)
    return frame.name, offset, rect


def feet_of(urdf: Path, package_dirs: list[str]) -> tuple[Any, dict[str, Foot], list[str]]:
    """(pinocchio model, side → Foot, what could not be decided)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    gm = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION, package_dirs=package_dirs)
    notes: list[str] = []
    found = find_feet(model, gm)
    feet: dict[str, Foot] = {}
    for side in ("left", "right"):
        if side not in found:
            notes.append(f"no {side} foot: no collision geometry on that side of the base")
            continue
        joints = leg_chain(model, found[side])
        if len(joints) != 6:
            notes.append(f"the {side} leg has {len(joints)} revolute joints from the base to the foot "
                         f"({', '.join(joints)}); hwpg's leg IK needs 6: edit legs.{side}.joints")
        frame, offset, rect = sole_of(model, gm, found[side], side)
        feet[side] = Foot(side, joints[-6:], frame, offset, rect)
    return model, feet, notes
