r"""The constants of the momentum recursion in joint frames (momentum.py), by groups of joints.

Each joint's frame is turned once so that its motion axis is z (:math:`F'_j = F_j Q_j`,
:math:`Q_j e_z = u_j`; a signed permutation for an axis ±x, ±y, ±z, so no rounding): a
revolute joint then turns its frame by :math:`R_z(\theta)`, whose per-sample cost is two
rows of each vector. Every fixed linear map of a joint (parent frame → joint frame, the
body's spatial inertia, joint frame → parent frame) is one constant matrix acting on a
stack of 3-vectors, rows ``3·k + c`` (vector k, component c).

Joints of one kind whose parents are all in one group form a group (the two legs' joints
of equal depth, the arms' first joints …): the recursion runs over groups, each numpy
operation on all the joints of a group at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.tree import FREE_FLYER, PRISMATIC, KinematicTree, TreeJoint


@dataclass(frozen=True, eq=False)
class JointGroup:
    """G joints of one kind, moved together (stacks (G, rows, N)).

    Attributes:
        parent: the parent group's position in :attr:`LocalTree.groups` (−1: this is the root).
        slot: the joints' parents' positions in the parent group (a slice when consecutive, or
            slice(0, 1) when the parent group is one joint, whose stack broadcasts).
        kind: ``"free_flyer"``, ``"revolute"`` or ``"prismatic"``.
        idx_q, idx_v: each joint's first row in the gathered q and v (LocalTree): a slice (the
            group's rows are consecutive), idx_q an array when a joint is unbounded.
        unbounded: (G,) bool: (cos θ, sin θ) in q.
        forward: (G, 12, 9): parent [ω, α, a] → [ω⁻, α⁻, a⁻ lin, y] in the joint frame before the
            joint's own motion (a⁻ = a⁻ lin + ω⁻ × y); (G, 9, 9) when every joint origin of the group
            is its parent's (y = 0).
        body: (G, 12, 9): [ω, α, a] → [f lin, n lin, g, h]: the body's inertial force
            f = f lin + ω × g and moment about the joint origin n = n lin + ω × h.
        moment: (G, 3, 1) [kg·m]: the body's first moment m·c in the joint frame.
        backward: (G, 9, 9): [s, f, n] in the frame before the joint's motion → the parent's frame.
        offset: (G, 3, 1) [kg·m]: the first moment gained by the move to the parent (subtree mass ×
            joint origin); mass: (G, 1) subtree masses [kg].
    """

    parent: int
    slot: slice | np.ndarray
    kind: str
    idx_q: slice | np.ndarray
    idx_v: slice
    unbounded: np.ndarray
    forward: np.ndarray
    body: np.ndarray
    moment: np.ndarray
    backward: np.ndarray
    offset: np.ndarray
    mass: np.ndarray


@dataclass(frozen=True, eq=False)
class LocalTree:
    """The root's group first, every group after its parent's; ``mass`` [kg].

    The groups' ``idx_q`` and ``idx_v`` index the rows ``q_rows`` of q and ``v_rows`` of v (the
    free flyer's first): the rows the recursion reads, gathered once a chunk.
    """

    groups: tuple[JointGroup, ...]
    mass: float
    q_rows: np.ndarray
    v_rows: np.ndarray


def skew(x: np.ndarray) -> np.ndarray:
    """[x]×: skew(x) @ y = x × y."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def blocks(rows: list[list[np.ndarray | float]]) -> np.ndarray:
    """The matrix of 3×3 blocks ``rows[i][k]`` (a scalar b stands for b·E) taking vector k to vector i."""
    return np.block([[b if isinstance(b, np.ndarray) else np.eye(3) * b for b in row] for row in rows])


def axis_frame(u: np.ndarray) -> np.ndarray:
    """A rotation Q with Q e_z = u: a signed permutation for ±x, ±y, ±z, else orthonormalised."""
    k = int(np.argmax(np.abs(u)))
    if abs(u[k]) == 1.0:
        Q = np.eye(3)[:, {0: (1, 2, 0), 1: (2, 0, 1), 2: (0, 1, 2)}[k]]  # cyclic: det +1
        return Q if u[k] > 0 else Q * np.array([1.0, -1.0, -1.0])
    x = np.cross(np.eye(3)[(k + 1) % 3], u)
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(u, x), u))


_CACHE: dict[int, tuple[KinematicTree, LocalTree]] = {}


def local_tree(tree: KinematicTree) -> LocalTree:
    """The recursion's constants of ``tree`` (a free-flyer root first, then 1-dof joints), cached
    per tree object (frozen trees are cached too: tree.py)."""
    hit = _CACHE.get(id(tree))
    if hit is None or hit[0] is not tree:
        if len(_CACHE) >= 16:
            _CACHE.clear()
        hit = _CACHE[id(tree)] = (tree, _build(tree))
    return hit[1]


def _build(tree: KinematicTree) -> LocalTree:
    joints = tree.joints
    frames = {j.id: np.eye(3) if j.kind == FREE_FLYER else axis_frame(j.axis) for j in joints}
    mass = {j.id: j.mass for j in joints}
    for j in reversed(joints[1:]):
        mass[j.parent] += mass[j.id]
    where: dict[int, tuple[int, int]] = {joints[0].id: (0, 0)}  # joint id → (group, position)
    members: list[list[TreeJoint]] = [[joints[0]]]
    parents = [-1]
    for j in joints[1:]:
        key = (where[j.parent][0], j.kind)
        g = next((i for i in range(1, len(members)) if (parents[i], members[i][0].kind) == key), None)
        if g is None:
            g = len(members)
            members.append([])
            parents.append(key[0])
        where[j.id] = (g, len(members[g]))
        members[g].append(j)
    q_rows, v_rows = list(range(7)), list(range(6))  # each group's rows consecutive: views, not copies
    groups = []
    for g, js in enumerate(members):
        rows_q = [len(q_rows)] if g else [0]
        for j in js[:-1] if g else ():
            rows_q.append(rows_q[-1] + (2 if j.unbounded else 1))
        idx_v = slice(len(v_rows), len(v_rows) + len(js)) if g else slice(0, 1)
        if g:
            q_rows += [i for j in js for i in ((j.idx_q, j.idx_q + 1) if j.unbounded else (j.idx_q,))]
            v_rows += [j.idx_v for j in js]
        unbounded = np.array([j.unbounded for j in js])
        idx_q = np.array(rows_q) if unbounded.any() else slice(rows_q[0], rows_q[0] + len(js))
        slots = np.array([where[j.parent][1] if g else 0 for j in js])
        # one parent (the root, or a chain): its stack broadcasts; consecutive parents: a slice
        consecutive = len(members[parents[g]]) == 1 or bool(np.all(np.diff(slots) == 1))
        parts = [_constants(j, frames[j.id], frames.get(j.parent, np.eye(3)), mass[j.id]) for j in js]
        stack = [np.array(x) for x in zip(*parts, strict=True)]
        if not stack[0][:, 9:].any():  # every origin on its parent's (t = 0): no helper vector
            stack[0] = np.ascontiguousarray(stack[0][:, :9])
        forward, body, moment, backward, offset, subtree = stack
        groups.append(JointGroup(
            parents[g], slice(int(slots[0]), int(slots[-1]) + 1) if consecutive else slots, js[0].kind, idx_q,
            idx_v, unbounded, forward, body, moment, backward, offset, subtree))
    return LocalTree(tuple(groups), tree.mass, np.array(q_rows), np.array(v_rows))


def _constants(j: TreeJoint, Q: np.ndarray, Qp: np.ndarray, subtree: float) -> tuple[np.ndarray, ...]:
    """forward, body, moment, backward, offset, mass of one joint (its frame turned by Q, its
    parent's by Qp): the joint frame before its motion is the parent's turned by A, at t."""
    if j.kind == FREE_FLYER:
        A, t = np.eye(3), np.zeros(3)
    else:
        A, t = Qp.T @ j.rotation @ Q, Qp.T @ j.translation
    # the joint origin's classical acceleration is a + α × t + ω × (ω × t); Aᵀ(ω × (ω × t)) = (Aᵀω) × y
    At, T = A.T, skew(t)
    forward = blocks([[At, 0.0, 0.0], [0.0, At, 0.0], [0.0, -At @ T, At], [-At @ T, 0.0, 0.0]])
    # a rigid body about its frame origin O: f = m(a + α × l + ω × (ω × l)), n = I_O α + ω × I_O ω + m l × a
    lever, inertia = Q.T @ j.lever, Q.T @ j.inertia @ Q
    I_O = inertia + j.mass * (lever @ lever * np.eye(3) - np.outer(lever, lever))
    ML = skew(j.mass * lever)
    body = blocks([[0.0, -ML, j.mass], [0.0, I_O, ML], [-ML, 0.0, 0.0], [I_O, 0.0, 0.0]])
    # [s, f, n] → [A s, A f, A n + t × A f] (+ the subtree's mass × t)
    backward = blocks([[A, 0.0, 0.0], [0.0, A, 0.0], [0.0, T @ A, A]])
    return (forward, body, (j.mass * lever)[:, None], backward, (subtree * t)[:, None],
            np.array([subtree]))


def is_prismatic(g: JointGroup) -> bool:
    """Whether the group's joints slide (along z of their frames)."""
    return g.kind == PRISMATIC
