"""The rate of the whole-body momentum about the world origin, batched over samples (see batched.py).

World coordinates throughout: per joint its rotation, origin, angular velocity ω and
acceleration α, and the classical velocity and acceleration of its origin, from the
parent's rigid motion plus the joint's own. A body of mass m, CoM c and inertia I at
its CoM adds m·c̈ to the rate of linear momentum and c × m·c̈ + Iα + ω × Iω to the
rate of angular momentum about the origin. pinocchio's conventions for the free-flyer
root: ``v[:6]`` and ``a[:6]`` are the spatial velocity and acceleration in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.batched import (
    angle,
    chunks,
    cross,
    joint_rotation,
    quat_to_rotation,
    rotate,
    rotate_back,
    rotate_fixed,
    times_fixed,
)
from hwpg_cli.dynamics.tree import FREE_FLYER, PRISMATIC, KinematicTree, TreeJoint


@dataclass(frozen=True, eq=False)
class MomentumRate:
    """Per sample: ``force`` (N,3) rate of linear momentum [N], ``torque`` (N,3) rate of angular
    momentum about the world origin [N·m], ``com`` (N,3) [m]."""

    force: np.ndarray
    torque: np.ndarray
    com: np.ndarray


@dataclass(frozen=True, eq=False)
class _Motion:
    """A joint frame's world motion over a chunk, (3,3,N) or (3,N): rotation, origin, ω, ṗ, α, p̈."""

    R: np.ndarray
    p: np.ndarray
    w: np.ndarray
    dp: np.ndarray
    dw: np.ndarray
    ddp: np.ndarray


def _root(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> _Motion:
    R = quat_to_rotation(q[3:7])
    return _Motion(R, q[:3], rotate(R, v[3:6]), rotate(R, v[:3]), rotate(R, a[3:6]),
                   rotate(R, a[:3] + cross(v[3:6], v[:3])))


def _child(par: _Motion, j: TreeJoint, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> _Motion:
    RP = times_fixed(par.R, j.rotation)
    u = rotate_fixed(RP, j.axis)                 # the axis in the world
    r = rotate_fixed(par.R, j.translation)       # parent origin → joint origin
    qd, qdd = v[j.idx_v], a[j.idx_v]
    wxr = cross(par.w, r)
    dp, ddp = par.dp + wxr, par.ddp + cross(par.dw, r) + cross(par.w, wxr)
    if j.kind == PRISMATIC:
        x = q[j.idx_q]
        wxu = cross(par.w, u)
        return _Motion(RP, par.p + r + u * x, par.w, dp + u * qd + wxu * x, par.dw,
                       ddp + wxu * (2.0 * qd) + u * qdd + (cross(par.dw, u) + cross(par.w, wxu)) * x)
    uqd = u * qd
    return _Motion(joint_rotation(RP, j, angle(j, q)), par.p + r, par.w + uqd, dp,
                   par.dw + u * qdd + cross(par.w, uqd), ddp)


def _body(m: _Motion, j: TreeJoint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m·c̈, c × m·c̈ + Iα + ω × Iω, m·c) of the body carried by ``j``."""
    rho = rotate_fixed(m.R, j.lever)
    c = m.p + rho
    f = j.mass * (m.ddp + cross(m.dw, rho) + cross(m.w, cross(m.w, rho)))
    Iw = rotate(m.R, j.inertia @ rotate_back(m.R, m.w))
    Ia = rotate(m.R, j.inertia @ rotate_back(m.R, m.dw))
    return f, cross(c, f) + Ia + cross(m.w, Iw), j.mass * c


def momentum_rate(tree: KinematicTree, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> MomentumRate:
    """The rate of the momentum of the motion (q, v, a) ((N, nq), (N, nv), (N, nv)), gravity excluded."""
    n = q.shape[0]
    force, torque, mc = np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, n))
    for s in chunks(n):
        qs, vs, as_ = (np.ascontiguousarray(x[s].T) for x in (q, v, a))
        motion: dict[int, _Motion] = {}
        for j in tree.joints:
            m = motion[j.id] = _root(qs, vs, as_) if j.kind == FREE_FLYER else _child(motion[j.parent], j, qs, vs, as_)
            if j.mass > 0.0:
                f, t, c = _body(m, j)
                force[:, s] += f
                torque[:, s] += t
                mc[:, s] += c
    return MomentumRate(force.T, torque.T, mc.T / tree.mass)
