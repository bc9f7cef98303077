"""A pinocchio model's kinematic tree as plain arrays, for kinematics batched over samples.

One :class:`TreeJoint` per pinocchio joint (the universe excluded): its parent, its
fixed placement in the parent joint's frame, its motion axis and the inertia of the
body it carries. Only the joints hwpg's robots have are supported: one free-flyer root
and 1-dof revolute (bounded or not) and prismatic joints of any axis; any other joint
raises :class:`UnsupportedJoint` (no silent approximation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class UnsupportedJoint(ValueError):
    """The model has a joint the batched kinematics do not know."""


#: joint kinds
FREE_FLYER, REVOLUTE, PRISMATIC = "free_flyer", "revolute", "prismatic"


@dataclass(frozen=True, eq=False)
class TreeJoint:
    """One joint of the tree and the body it carries.

    Attributes:
        id: pinocchio joint id (1 = the root).
        parent: parent joint id (0 = the universe).
        kind: ``"free_flyer"``, ``"revolute"`` or ``"prismatic"``.
        axis: unit motion axis in the joint frame (zeros for the free flyer).
        idx_q, idx_v: first index in q and v.
        unbounded: a revolute joint stored as (cos θ, sin θ) in q.
        rotation, translation: placement of the joint frame in the parent's frame (3×3, [m]).
        mass: [kg]; lever: the body's CoM in the joint frame [m]; inertia: 3×3 at the CoM [kg·m²].
    """

    id: int
    parent: int
    kind: str
    axis: np.ndarray
    idx_q: int
    idx_v: int
    unbounded: bool
    rotation: np.ndarray
    translation: np.ndarray
    mass: float
    lever: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class KinematicTree:
    """The joints in pinocchio's order (every parent before its children); ``mass`` [kg] in all.

    ``welds``: in a :func:`frozen` tree, every welded joint → (the kept ancestor it moves with,
    its rotation and translation [m] in that ancestor's frame).
    """

    joints: tuple[TreeJoint, ...]
    mass: float
    welds: dict[int, tuple[int, np.ndarray, np.ndarray]] = field(default_factory=dict)


def kinematic_tree(model) -> KinematicTree:
    """The tree of a pinocchio ``model`` (cached per model object)."""
    key = id(model)
    hit = _CACHE.get(key)
    if hit is None or hit[0] is not model:
        hit = _CACHE[key] = (model, _build(model))
    return hit[1]


_CACHE: dict[int, tuple[object, KinematicTree]] = {}


def _build(model) -> KinematicTree:
    joints = []
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        kind, axis, unbounded = _kind(jm, jid, model)
        M, inertia = model.jointPlacements[jid], model.inertias[jid]
        if kind == FREE_FLYER and not M.isIdentity():  # the recursions start from q's base placement
            raise UnsupportedJoint(f"joint {model.names[jid]!r}: expected a free-flyer root at the world origin "
                                   "(its placement is not the identity)")
        joints.append(TreeJoint(
            id=jid, parent=int(model.parents[jid]), kind=kind, axis=axis, idx_q=int(jm.idx_q),
            idx_v=int(jm.idx_v), unbounded=unbounded, rotation=np.array(M.rotation),
            translation=np.array(M.translation), mass=float(inertia.mass), lever=np.array(inertia.lever),
            inertia=np.array(inertia.inertia)))
    mass = float(sum(model.inertias[j].mass for j in range(model.njoints)))
    return KinematicTree(tuple(joints), mass)


def _kind(jm, jid: int, model) -> tuple[str, np.ndarray, bool]:
    name = jm.shortname()
    if (name == "JointModelFreeFlyer") != (model.parents[jid] == 0):
        raise UnsupportedJoint(f"joint {model.names[jid]!r} ({name}): expected a free-flyer root and 1-dof joints")
    if name == "JointModelFreeFlyer":
        return FREE_FLYER, np.zeros(3), False
    if jm.nv != 1 or jm.nq not in (1, 2):
        raise UnsupportedJoint(f"joint {model.names[jid]!r} ({name}): expected a 1-dof revolute or prismatic joint")
    jd = jm.createData()
    jm.calc(jd, np.array([1.0, 0.0]) if jm.nq == 2 else np.zeros(1))
    S = np.asarray(jd.S, dtype=float).reshape(6)
    linear, angular = S[:3], S[3:]
    if np.linalg.norm(linear) < 1e-12 and abs(np.linalg.norm(angular) - 1.0) < 1e-12:
        return REVOLUTE, angular.copy(), jm.nq == 2
    if np.linalg.norm(angular) < 1e-12 and abs(np.linalg.norm(linear) - 1.0) < 1e-12 and jm.nq == 1:
        return PRISMATIC, linear.copy(), False
    raise UnsupportedJoint(f"joint {model.names[jid]!r} ({name}): expected a 1-dof revolute or prismatic joint")


def frozen(tree: KinematicTree, q: np.ndarray, v: np.ndarray | None = None, a: np.ndarray | None = None
           ) -> KinematicTree:
    """The tree with every joint that does not move over (q, v, a) welded to its parent
    (over q alone when v and a are not given: placements only).

    A joint whose configuration is the same at every sample, with zero velocity and
    acceleration, holds its body rigidly to the parent's: the two bodies are one
    (composite inertia), and the children hang from the parent through the fixed
    joint placement. Exact, and it spares the work for arms and head held still. The
    result is cached per tree, still joints and their configuration (a plan's two stages
    hold the same joints still).
    """
    still_q = np.all(q == q[:1], axis=0) if q.shape[0] else np.ones(q.shape[1], bool)
    nv = max(j.idx_v + (6 if j.kind == FREE_FLYER else 1) for j in tree.joints)
    still_v = np.ones(nv, bool)
    for x in (v, a):
        if x is not None:
            still_v &= ~np.any(x, axis=0)
    q0 = q[0] if q.shape[0] else np.zeros(q.shape[1])
    key = (id(tree), still_q.tobytes(), still_v.tobytes(), q0[still_q].tobytes())
    hit = _FROZEN.get(key)
    if hit is None or hit[0] is not tree:
        if len(_FROZEN) >= 16:
            _FROZEN.clear()
        hit = _FROZEN[key] = (tree, _welded(tree, still_q, still_v, q0))
    return hit[1]


_FROZEN: dict[tuple[int, bytes, bytes, bytes], tuple[KinematicTree, KinematicTree]] = {}


def _welded(tree: KinematicTree, still_q: np.ndarray, still_v: np.ndarray, q0: np.ndarray) -> KinematicTree:
    """``tree`` with the joints still in q (at ``q0``) and v welded to their parents."""
    out: dict[int, TreeJoint] = {}
    weld: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}  # welded id → (kept ancestor, R, p in it)
    for j in tree.joints:
        rotation, translation, parent = j.rotation, j.translation, j.parent
        if parent in weld:  # hang from the kept ancestor
            parent, Ra, pa = weld[parent]
            rotation, translation = Ra @ rotation, pa + Ra @ translation
        nq = 2 if j.unbounded else 1
        if j.kind != FREE_FLYER and still_q[j.idx_q:j.idx_q + nq].all() and still_v[j.idx_v]:
            Rj, pj = _fixed_motion(j, q0[j.idx_q:j.idx_q + nq])
            R, p = rotation @ Rj, translation + rotation @ pj
            weld[j.id] = (parent, R, p)
            out[parent] = _merged(out[parent], j, R, p)
        else:
            out[j.id] = TreeJoint(j.id, parent, j.kind, j.axis, j.idx_q, j.idx_v, j.unbounded, rotation,
                                  translation, j.mass, j.lever, j.inertia)
    return KinematicTree(tuple(out.values()), tree.mass, weld)


def _fixed_motion(j: TreeJoint, qj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint's own motion (rotation, translation [m]) at the still configuration ``qj``."""
    if j.kind == PRISMATIC:
        return np.eye(3), j.axis * qj[0]
    theta = float(np.arctan2(qj[1], qj[0]) if j.unbounded else qj[0])
    u = j.axis
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K), np.zeros(3)


def _merged(body: TreeJoint, j: TreeJoint, R: np.ndarray, p: np.ndarray) -> TreeJoint:
    """``body`` with the body of ``j`` added, that sits at (R, p) in its frame (parallel axes)."""
    m1, m2 = body.mass, j.mass
    m = m1 + m2
    if m2 == 0.0:
        return body
    c2 = p + R @ j.lever
    c = (m1 * body.lever + m2 * c2) / m
    d1, d2 = body.lever - c, c2 - c
    inertia = (body.inertia + m1 * (d1 @ d1 * np.eye(3) - np.outer(d1, d1))
               + R @ j.inertia @ R.T + m2 * (d2 @ d2 * np.eye(3) - np.outer(d2, d2)))
    return TreeJoint(body.id, body.parent, body.kind, body.axis, body.idx_q, body.idx_v, body.unbounded,
                     body.rotation, body.translation, m, c, inertia)
