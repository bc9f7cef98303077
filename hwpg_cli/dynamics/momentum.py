r"""The rate of the whole-body momentum about the world origin, batched over samples.

A recursion in joint frames, as pinocchio's RNEA (constants in local_tree.py): forward,
each joint's angular velocity ω, angular acceleration α and the classical acceleration a
of its origin, from its parent's through one constant matrix product and the joint's own
rotation about z; each body's inertial wrench about its joint origin, f = m(a + α × l +
ω × (ω × l)), n = I_O α + ω × I_O ω + m l × a; backward, the wrenches and first moments of
mass summed from the leaves to the root, each moved to its parent's frame by one constant
matrix product; at the root, the sum is turned into the world.

Arrays are stacks over a group of joints and the samples of a chunk: (G, rows, N), a
3-vector's component on the second-to-last axis (rows of N samples: contiguous). Every chunk
has the same length (the last one overlaps the one before) and works in the same arrays
(:class:`Work`, kept for the next call with the same tree and chunk length, one per thread):
a fresh page of memory costs about 3.5 µs on the 2-core machines (its first touch), and the
arrays of a 3072-sample chunk (10 MB for Talos) cost as much to touch as the arithmetic of two
chunks. pinocchio's conventions for the free-flyer root: ``v[:6]`` and ``a[:6]`` are the
spatial velocity and acceleration in the base frame.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.batched import quat_to_rotation, rotate
from hwpg_cli.dynamics.local_tree import JointGroup, LocalTree, is_prismatic, local_tree
from hwpg_cli.dynamics.tree import KinematicTree

#: samples per chunk: numpy's per-call cost stays small and every matrix product below 2¹⁹
#: multiply-adds (at most 12·9·3072), under which OpenBLAS runs one thread (above it, two
#: threads took 12 ms of CPU for a 50 µs product on the busy 2-core machine)
CHUNK = 3072


@dataclass(frozen=True, eq=False)
class MomentumRate:
    """Per sample: ``force`` (N,3) rate of linear momentum [N], ``torque`` (N,3) rate of angular
    momentum about the world origin [N·m], ``com`` (N,3) [m]."""

    force: np.ndarray
    torque: np.ndarray
    com: np.ndarray


def cross(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """a × b of stacks of 3-vectors, the component on the second-to-last axis (they broadcast)."""
    if out is None:
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(a[..., j, :], b[..., k, :], out=out[..., i, :])
        out[..., i, :] -= a[..., k, :] * b[..., j, :]
    return out


@dataclass(frozen=True, eq=False)
class Work:
    """The arrays of the recursion for chunks of N samples (every chunk overwrites them).

    ``motion[g]`` (G, 12, N): the group's [ω, α, a] then a helper vector; ``total[g]`` (G, 15, N):
    [s, f, n] then the body's g and h; ``angle[g]`` (2, G, 1, N): cos θ, sin θ; scratch for the largest group: ``pair``
    (2, G, 3, N) and ``moved`` (G, 9, N); the chunk's rows of q, v and a, and ``gather`` (N, rows).
    """

    motion: list[np.ndarray]
    total: list[np.ndarray]
    angle: list[np.ndarray]
    pair: np.ndarray
    moved: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    gather: np.ndarray

    @classmethod
    def of(cls, tree: LocalTree, n: int) -> Work:
        sizes = [len(g.unbounded) for g in tree.groups]
        big = max(sizes)
        rows_q, rows_v = len(tree.q_rows), len(tree.v_rows)
        return cls([np.empty((G, 12, n)) for G in sizes], [np.empty((G, 15, n)) for G in sizes],
                   [np.empty((2, G, 1, n)) for G in sizes], np.empty((2, big, 3, n)), np.empty((big, 9, n)),
                   np.empty((rows_q, n)), np.empty((rows_v, n)), np.empty((rows_v, n)),
                   np.empty((n, max(rows_q, rows_v))))


_KEPT = threading.local()


def _work(tree: LocalTree, n: int) -> Work:
    """The arrays of ``tree`` for chunks of ``n`` samples: the last call's again when it had the same
    tree and length (a plan's two stages: their pages are touched once), per thread."""
    kept = getattr(_KEPT, "work", None)
    if kept is None or kept[0] is not tree or kept[1] != n:
        kept = _KEPT.work = (tree, n, Work.of(tree, n))
    return kept[2]


def _turn(x: np.ndarray, c: np.ndarray, s: np.ndarray, sign: float, scratch: np.ndarray) -> None:
    """Turn the vectors of x (G, k, 3, N) about z in place: sign −1 by Rz(θ)ᵀ, +1 by Rz(θ)
    (``scratch`` (2, ≥ G, ≥ k, N) holds s·x and s·y)."""
    G, k = x.shape[0], x.shape[1]
    ex, ey = x[:, :, 0], x[:, :, 1]
    sx, sy = scratch[0, :G, :k], scratch[1, :G, :k]
    np.multiply(ex, s, out=sx)
    np.multiply(ey, s, out=sy)
    ex *= c
    ey *= c
    if sign > 0:
        ex -= sy
        ey += sx
    else:
        ex += sy
        ey -= sx


def _root(work: Work) -> None:
    """The base's [ω, α, a] in its frame: a = linear a + ω × linear v."""
    x = work.motion[0][0, :9].reshape(3, 3, -1)
    v, a = work.v, work.a
    x[0], x[1] = v[3:6], a[3:6]
    cross(v[3:6], v[:3], out=x[2])
    x[2] += a[:3]


def _child(i: int, g: JointGroup, xp: np.ndarray, work: Work) -> None:
    """The group's [ω, α, a] in the joints' frames from their parents' ``xp`` (G', 9, N)."""
    y = work.motion[i]
    G = y.shape[0]
    yv = y.reshape(G, 4, 3, -1)
    if g.forward.shape[1] == 9:  # the joint origins are the parents': no centripetal term
        np.matmul(g.forward, xp, out=y[:, :9])
    else:
        np.matmul(g.forward, xp, out=y)  # ω⁻, α⁻, a⁻ lin, helper
        yv[:, 2] += cross(yv[:, 0], yv[:, 3], out=work.pair[0, :G])
    x, w = yv[:, :3], yv[:, 0]
    qd, qdd = work.v[g.idx_v], work.a[g.idx_v]
    if is_prismatic(g):  # along z by d: a += α × d + ω × (ω × d) + 2 ω × ḋ + d̈
        d = work.q[g.idx_q]
        x[:, 2, 0] += (x[:, 1, 1] + w[:, 2] * w[:, 0]) * d + 2.0 * w[:, 1] * qd
        x[:, 2, 1] += (w[:, 2] * w[:, 1] - x[:, 1, 0]) * d - 2.0 * w[:, 0] * qd
        x[:, 2, 2] += qdd - (w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1]) * d
        return
    c, s = work.angle[i]
    _turn(x, c, s, -1.0, work.pair)
    x[:, 1, 0] += w[:, 1] * qd  # α += ω × e_z q̇ + e_z q̈ (ω before the joint's own rate)
    x[:, 1, 1] -= w[:, 0] * qd
    x[:, 1, 2] += qdd
    w[:, 2] += qd


def _wrench(i: int, g: JointGroup, work: Work) -> None:
    """The bodies' [s, f, n] about the joint origins, in the joints' frames, into ``total[i]``."""
    x, out = work.motion[i][:, :9], work.total[i]
    G = out.shape[0]
    np.matmul(g.body, x, out=out[:, 3:])  # f lin, n lin, g, h: f = f lin + ω × g, n = n lin + ω × h
    ov = out.reshape(G, 5, 3, -1)
    ov[:, 1:3] += cross(x.reshape(G, 1, 3, 3, -1)[:, :, 0], ov[:, 3:], out=work.pair[:, :G].swapaxes(0, 1))
    ov[:, 0] = g.moment


def _to_parent(i: int, g: JointGroup, work: Work) -> np.ndarray:
    """[s, f, n] (G, 9, N) of the subtrees in their parents' frames, about the parents' origins
    (``total[i]`` is turned in place)."""
    w = work.total[i][:, :9]
    G = w.shape[0]
    wv = w.reshape(G, 3, 3, -1)
    if is_prismatic(g):  # first about the origin before the slide (n += d e_z × f, s += M d e_z)
        d = work.q[g.idx_q]
        wv[:, 2, 0] -= d * wv[:, 1, 1]
        wv[:, 2, 1] += d * wv[:, 1, 0]
        wv[:, 0, 2] += g.mass * d
    else:
        c, s = work.angle[i]
        _turn(wv, c, s, 1.0, work.pair)
    out = work.moved[:G]
    np.matmul(g.backward, w, out=out)
    out[:, :3] += g.offset
    return out


def _angles(i: int, g: JointGroup, work: Work) -> None:
    """cos θ and sin θ of a revolute group into ``angle[i]``."""
    th = work.q[g.idx_q]
    if isinstance(g.idx_q, np.ndarray):  # some joints unbounded: th is a copy
        u = g.idx_q[g.unbounded]
        th[g.unbounded] = np.arctan2(work.q[u + 1], work.q[u])
    np.cos(th, out=work.angle[i][0, :, 0])
    np.sin(th, out=work.angle[i][1, :, 0])


def _chunk(tree: LocalTree, work: Work) -> np.ndarray:
    """[s, f, n] (9, N) of the whole body about the base origin, in the base frame."""
    _root(work)
    _wrench(0, tree.groups[0], work)
    for i, g in enumerate(tree.groups[1:], 1):  # each body's wrench while its motion is in the cache
        if not is_prismatic(g):
            _angles(i, g, work)
        _child(i, g, work.motion[g.parent][:, :9][g.slot], work)
        _wrench(i, g, work)
    for i in range(len(tree.groups) - 1, 0, -1):
        g = tree.groups[i]
        moved, total = _to_parent(i, g, work), work.total[g.parent][:, :9]
        if total.shape[0] == 1:
            total += moved.sum(axis=0)
        elif isinstance(g.slot, slice):
            total[g.slot] += moved
        else:
            np.add.at(total, g.slot, moved)
    return work.total[0][0, :9]


def momentum_rate(tree: KinematicTree, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> MomentumRate:
    """The rate of the momentum of the motion (q, v, a) ((N, nq), (N, nv), (N, nv)), gravity excluded."""
    local = local_tree(tree)
    n = q.shape[0]
    force, torque, mc = np.empty((3, 3, n))
    size = max(1, min(n, CHUNK))
    work = _work(local, size)
    for start in range(0, n, size):
        s = slice(min(start, n - size), min(start, n - size) + size)  # the last chunk ends at n
        for x, rows, out in ((q, local.q_rows, work.q), (v, local.v_rows, work.v), (a, local.v_rows, work.a)):
            # sample by sample (each sample's row read once), then turned: a third cheaper than row by row
            np.take(x[s], rows, axis=1, out=work.gather[:, :len(rows)], mode="clip")  # clip: no buffer
            np.copyto(out, work.gather[:, :len(rows)].T)
        w = _chunk(local, work).reshape(3, 3, -1)  # s, f, n
        R, p = quat_to_rotation(work.q[3:7]), work.q[:3]
        force[:, s] = rotate(R, w[1])
        torque[:, s] = rotate(R, w[2]) + cross(p, force[:, s])
        mc[:, s] = rotate(R, w[0]) + tree.mass * p
    return MomentumRate(force.T, torque.T, mc.T / tree.mass)
