"""Which collision pairs the leg self-collision check measures: the robot as it is built.

Every pair of collision geometries with at least one on a leg (a body below a
leg joint), less:

- the pairs the SRDF disables (when the robot file names one);
- the pairs of links joined by a joint (the two bodies of a joint, or two links
  of one rigid body): their meshes overlap by construction (Unitree G1's hip
  pitch and roll links are 36 mm "into each other" by their convex hulls), and
  the joint's own limits keep them apart;
- the pairs already touching in the reference pose (distance at most the
  check's threshold): the model's meshes meet there, before any walking.

A pair that is apart in the reference pose and comes into contact during the
walk is measured, and fails the check. The excluded pairs are listed in the
check's message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

JOINED, TOUCHING = "joined by a joint", "touching in the reference pose"


@dataclass(frozen=True)
class PairSelection:
    """The pairs kept and the pairs left out, as geometry indices, with why.

    Attributes:
        keep: ``(first, second)`` geometry indices measured by the check.
        excluded: reason → pairs left out for it (SRDF-disabled pairs are not listed: the
            robot's author left them out).
    """

    keep: tuple[tuple[int, int], ...]
    excluded: dict[str, tuple[tuple[int, int], ...]]


def below(model, joint: int, joints: set[int]) -> bool:
    while joint > 0:
        if joint in joints:
            return True
        joint = model.parents[joint]
    return False


def _joined(model, a: int, b: int) -> bool:
    """Two bodies (pinocchio joints) are the same rigid body or the two sides of one joint."""
    return a == b or model.parents[a] == b or model.parents[b] == a


def select_pairs(model, gm, leg_joint_ids: set[int], q_ref: np.ndarray | None, touch: float) -> PairSelection:
    """Split ``gm``'s current collision pairs (after the SRDF) into kept and excluded ones.

    Args:
        model: the pinocchio model; gm: its collision GeometryModel (convex hulls).
        leg_joint_ids: the legs' joints.
        q_ref: the reference configuration (None: no pair is excluded as touching).
        touch: pairs at most this far apart in ``q_ref`` are touching [m].
    """
    import pinocchio as pin

    parent = [g.parentJoint for g in gm.geometryObjects]
    on_leg = [below(model, j, leg_joint_ids) for j in parent]
    pairs = [(int(cp.first), int(cp.second)) for cp in gm.collisionPairs]
    legs = [(a, b) for a, b in pairs if on_leg[a] or on_leg[b]]
    joined = tuple((a, b) for a, b in legs if _joined(model, parent[a], parent[b]))
    rest = [p for p in legs if p not in set(joined)]
    touching: tuple[tuple[int, int], ...] = ()
    if q_ref is not None and rest:
        gm.removeAllCollisionPairs()
        for a, b in rest:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        data, gd = model.createData(), pin.GeometryData(gm)
        pin.computeDistances(model, data, gm, gd, q_ref)
        d = np.array([r.min_distance for r in gd.distanceResults])
        touching = tuple(p for p, di in zip(rest, d) if di <= touch)
        rest = [p for p, di in zip(rest, d) if di > touch]
    return PairSelection(tuple(rest), {JOINED: joined, TOUCHING: touching})


def excluded_text(selection: PairSelection, geometry_names: list[str]) -> str:
    """``"excluded as built: 2 pairs joined by a joint (a – b, c – d), …"`` ('' when none)."""
    parts = []
    for reason, pairs in selection.excluded.items():
        if pairs:
            listed = ", ".join(f"{geometry_names[a]} – {geometry_names[b]}" for a, b in pairs)
            parts.append(f"{len(pairs)} pair{'s' if len(pairs) != 1 else ''} {reason} ({listed})")
    return "excluded as built: " + "; ".join(parts) if parts else ""
