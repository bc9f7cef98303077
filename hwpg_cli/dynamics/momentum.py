r"""The rate of the whole-body momentum about the world origin, batched over samples.

A recursion in joint frames, as pinocchio's RNEA (constants in local_tree.py): forward,
each joint's angular velocity ω, angular acceleration α and the classical acceleration a
of its origin, from its parent's through one constant matrix product and the joint's own
rotation about z; each body's inertial wrench about its joint origin, f = m(a + α × l +
ω × (ω × l)), n = I_O α + ω × I_O ω + m l × a; backward, the wrenches and first moments of
mass summed from the leaves to the root, each moved to its parent's frame by one constant
matrix product; at the root, the sum is turned into the world.

Arrays are stacks over a group of joints and the samples of a chunk: (G, rows, N), a
3-vector's component on the second-to-last axis (rows of N samples: contiguous). pinocchio's
conventions for the free-flyer root: ``v[:6]`` and ``a[:6]`` are the spatial velocity and
acceleration in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.batched import chunks, quat_to_rotation, rotate
from hwpg_cli.dynamics.local_tree import JointGroup, LocalTree, is_prismatic, local_tree
from hwpg_cli.dynamics.tree import KinematicTree


@dataclass(frozen=True, eq=False)
class MomentumRate:
    """Per sample: ``force`` (N,3) rate of linear momentum [N], ``torque`` (N,3) rate of angular
    momentum about the world origin [N·m], ``com`` (N,3) [m]."""

    force: np.ndarray
    torque: np.ndarray
    com: np.ndarray


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of stacks of 3-vectors, the component on the second-to-last axis (they broadcast)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[..., 1, :] * b[..., 2, :], a[..., 2, :] * b[..., 1, :], out=out[..., 0, :])
    np.subtract(a[..., 2, :] * b[..., 0, :], a[..., 0, :] * b[..., 2, :], out=out[..., 1, :])
    np.subtract(a[..., 0, :] * b[..., 1, :], a[..., 1, :] * b[..., 0, :], out=out[..., 2, :])
    return out


def _turn(x: np.ndarray, c: np.ndarray, s: np.ndarray, sign: float) -> None:
    """Turn the vectors of x (…, 3, N) about z in place: sign −1 by Rz(θ)ᵀ, +1 by Rz(θ)."""
    ex, ey = x[..., 0, :], x[..., 1, :]
    sx, sy = s * ex, s * ey
    ex *= c
    ey *= c
    if sign > 0:
        ex -= sy
        ey += sx
    else:
        ex += sy
        ey -= sx


def _root(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The base's [ω, α, a] (1, 9, N) in its frame: a = linear a + ω × linear v."""
    x = np.empty((1, 3, 3, q.shape[1]))
    x[0, 0], x[0, 1] = v[3:6], a[3:6]
    np.add(a[:3], cross(v[3:6], v[:3]), out=x[0, 2])
    return x.reshape(1, 9, -1)


def _child(g: JointGroup, xp: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray,
           angle: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """The group's [ω, α, a] (G, 9, N) in the joints' frames from their parents' ``xp``."""
    y = g.forward @ xp  # (G, 12, N): ω⁻, α⁻, a⁻ lin, y
    yv = y.reshape(y.shape[0], 4, 3, -1)
    yv[:, 2] += cross(yv[:, 0], yv[:, 3])
    x = yv[:, :3]
    w = x[:, 0]
    qd, qdd = v[g.idx_v], a[g.idx_v]
    if angle is None:  # prismatic, along z by d: a += α × d + ω × (ω × d) + 2 ω × ḋ + d̈
        d = q[g.idx_q]
        x[:, 2, 0] += (x[:, 1, 1] + w[:, 2] * w[:, 0]) * d + 2.0 * w[:, 1] * qd
        x[:, 2, 1] += (w[:, 2] * w[:, 1] - x[:, 1, 0]) * d - 2.0 * w[:, 0] * qd
        x[:, 2, 2] += qdd - (w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1]) * d
    else:
        _turn(x, *angle, sign=-1.0)
        x[:, 1, 0] += w[:, 1] * qd  # α += ω × e_z q̇ + e_z q̈ (ω before the joint's own rate)
        x[:, 1, 1] -= w[:, 0] * qd
        x[:, 1, 2] += qdd
        w[:, 2] += qd
    return y[:, :9]


def _wrench(g: JointGroup, x: np.ndarray) -> np.ndarray:
    """The bodies' [f, n, s] (G, 9, N) about the joint origins, in the joints' frames."""
    y = g.body @ x  # (G, 15, N): f lin, n lin, 0, g, h
    yv = y.reshape(y.shape[0], 5, 3, -1)
    yv[:, :2] += cross(x.reshape(x.shape[0], 1, 3, 3, -1)[:, :, 0], yv[:, 3:])
    yv[:, 2] = g.moment
    return y[:, :9]


def _to_parent(g: JointGroup, w: np.ndarray, q: np.ndarray,
               angle: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """[f, n, s] (G, 9, N) of the subtrees in their parents' frames, about the parents' origins
    (``w`` is turned in place)."""
    wv = w.reshape(w.shape[0], 3, 3, -1)
    if angle is None:  # prismatic: first about the origin before the slide (n += d e_z × f, s += M d e_z)
        d = q[g.idx_q]
        wv[:, 1, 0] -= d * wv[:, 0, 1]
        wv[:, 1, 1] += d * wv[:, 0, 0]
        wv[:, 2, 2] += g.mass * d
    else:
        _turn(wv, *angle, sign=1.0)
    out = g.backward @ w
    out.reshape(w.shape[0], 3, 3, -1)[:, 2] += g.offset
    return out


def _angles(g: JointGroup, q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """cos θ and sin θ (G, 1, N) of a revolute group; None for a prismatic one."""
    if is_prismatic(g):
        return None
    th = q[g.idx_q]
    if g.unbounded.any():
        u = g.idx_q[g.unbounded]
        th[g.unbounded] = np.arctan2(q[u + 1], q[u])
    return np.cos(th)[:, None], np.sin(th)[:, None]


def _chunk(tree: LocalTree, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """[f, n, s] (9, N) of the whole body about the base origin, in the base frame."""
    angles: list[tuple[np.ndarray, np.ndarray] | None] = [None]
    motion = [_root(q, v, a)]
    total = [_wrench(tree.groups[0], motion[0])]
    for g in tree.groups[1:]:  # each body's wrench while its motion is in the cache
        angles.append(_angles(g, q))
        motion.append(_child(g, motion[g.parent][g.slot], q, v, a, angles[-1]))
        total.append(_wrench(g, motion[-1]))
    for i in range(len(tree.groups) - 1, 0, -1):
        g = tree.groups[i]
        moved = _to_parent(g, total[i], q, angles[i])
        if total[g.parent].shape[0] == 1:
            total[g.parent] += moved.sum(axis=0)
        elif isinstance(g.slot, slice):
            total[g.parent][g.slot] += moved
        else:
            np.add.at(total[g.parent], g.slot, moved)
    return total[0][0]


def momentum_rate(tree: KinematicTree, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> MomentumRate:
    """The rate of the momentum of the motion (q, v, a) ((N, nq), (N, nv), (N, nv)), gravity excluded."""
    local = local_tree(tree)
    n = q.shape[0]
    force, torque, mc = np.empty((3, n)), np.empty((3, n)), np.empty((3, n))
    for s in chunks(n):
        qs, vs, as_ = (np.ascontiguousarray(x[s].T) for x in (q, v, a))
        w = _chunk(local, qs, vs, as_).reshape(3, 3, -1)
        R, p = quat_to_rotation(qs[3:7]), qs[:3]
        force[:, s] = rotate(R, w[0])
        torque[:, s] = rotate(R, w[1]) + cross(p, force[:, s])
        mc[:, s] = rotate(R, w[2]) + tree.mass * p
    return MomentumRate(force.T, torque.T, mc.T / tree.mass)
