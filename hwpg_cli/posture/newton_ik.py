"""Numerical inverse kinematics of any revolute leg chain, vectorised over samples.

For legs whose axes do not allow the closed form of :mod:`hwpg_cli.posture.leg_ik`
(Unitree G1: hip pitch-roll-yaw whose axes miss each other by 1.8 cm). Every
sample is solved at once by damped Gauss-Newton (Levenberg-Marquardt) on the
sole pose: the chain's forward kinematics, Jacobian and normal equations are
numpy expressions on rows of samples (samples last, as dynamics/batched.py; no
Python loop per sample, no batched 3 x 3 or 6 x 6 products), each step is projected onto the
joint limits, and the samples that have converged drop out of the next
iteration. Starting from the reference pose's leg angles (a bent knee) keeps
the knee-forward branch.

A target out of reach is reported with true numbers: the hip–ankle distance
(hip: the first leg joint's origin; ankle: the last one's) against the longest
distance the chain reaches within its limits, or the joints that stopped at a
limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.batched import rotate_back, rotate_fixed, times_fixed

#: sole error [m, rad] below which a sample stops iterating
TOLERANCE = 1e-10
#: sole error [m, rad] a solved sample is within
CONVERGED = 1e-7
MAX_ITERATIONS = 60
#: largest joint motion of one iteration [rad] (a far start does not jump to another branch)
MAX_STEP = 0.5
#: Levenberg-Marquardt damping, relative to the squared error [1/m^2]; keeps the straight knee finite
DAMPING = 1e-3
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


class ChainStructureError(ValueError):
    """The leg is not a serial chain of revolute joints ending at the sole frame."""


@dataclass(frozen=True, eq=False)  # eq=False: numpy fields
class LegChain:
    """Constant kinematics of a leg: joint placements, axes, the sole placement, limits.

    Attributes:
        joint_names: hip to ankle.
        q_indices: in the configuration vector.
        parent_joint: pinocchio joint the leg hangs from (the free flyer).
        rot, pos: (n, 3, 3), (n, 3) placement of each joint in its parent at q = 0 [m].
        skew, skew2: (n, 3, 3) cross-product matrix of each joint axis and its square.
        axis: (n, 3) joint axes in the joint frames.
        sole_rot, sole_pos: the sole frame in the last joint's frame [m].
        lower, upper: (n,) joint limits [rad].
        q_start: (n,) angles the iteration starts from (the reference pose's) [rad].
        longest, shortest: hip–ankle distance of the straightest and most folded leg within
            the limits [m].
    """

    joint_names: tuple[str, ...]
    q_indices: tuple[int, ...]
    parent_joint: int
    rot: np.ndarray
    pos: np.ndarray
    axis: np.ndarray
    skew: np.ndarray
    skew2: np.ndarray
    sole_rot: np.ndarray
    sole_pos: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    q_start: np.ndarray
    longest: float
    shortest: float

    @classmethod
    def from_model(cls, model, joint_names: Sequence[str], sole_frame_id: int, q_start: np.ndarray) -> LegChain:
        """Read the chain from a pinocchio model (``q_start``: a full configuration)."""
        ids = [model.getJointId(n) for n in joint_names]
        for prev, jid in zip(ids, ids[1:]):
            if model.parents[jid] != prev:
                raise ChainStructureError(f"{model.names[jid]} is not a child of {model.names[prev]}")
        axes = []
        for jid in ids:
            joint = model.joints[jid]
            kind = joint.shortname().removeprefix("JointModel")
            if kind in ("RX", "RY", "RZ"):
                axes.append(np.array(_AXES[kind[1]]))
            elif kind == "RevoluteUnaligned":
                a = np.asarray(joint.extract().axis, dtype=float)
                axes.append(a / np.linalg.norm(a))
            else:
                raise ChainStructureError(f"{model.names[jid]} is a {kind} joint, not a revolute one")
        frame = model.frames[sole_frame_id]
        if frame.parentJoint != ids[-1]:
            raise ChainStructureError(f"the sole frame {frame.name!r} is not carried by {joint_names[-1]}")
        axis = np.array(axes)
        skew = np.array([_skew(a) for a in axis])
        q_idx = tuple(int(model.joints[j].idx_q) for j in ids)
        chain = cls(tuple(joint_names), q_idx, int(model.parents[ids[0]]),
                    np.array([model.jointPlacements[j].rotation for j in ids]),
                    np.array([model.jointPlacements[j].translation for j in ids]), axis, skew, skew @ skew,
                    frame.placement.rotation.copy(), frame.placement.translation.copy(),
                    model.lowerPositionLimit[list(q_idx)].copy(), model.upperPositionLimit[list(q_idx)].copy(),
                    np.asarray(q_start)[list(q_idx)].copy(), 0.0, 0.0)
        longest, shortest = chain._extreme_lengths()
        return _with_lengths(chain, longest, shortest)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint origins and axes, sole rotation and position, in the parent frame, for (N, n) angles.

        Returns:
            (N, n, 3) joint origins [m], (N, n, 3) world axes, (N, 3, 3) sole rotations, (N, 3) sole positions [m].
        """
        origins, axes, R, p = self.forward_last(np.ascontiguousarray(np.asarray(q, dtype=float).T))
        return np.moveaxis(origins, -1, 0), np.moveaxis(axes, -1, 0), np.moveaxis(R, -1, 0), p.T

    def forward_last(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`forward` samples last, for (n, N) angles: (n, 3, N) origins [m] and axes, (3, 3, N) sole
        rotations, (3, N) sole positions [m] (rows of samples: no batched 3 x 3 products)."""
        m, n = q.shape
        origins, axes = np.empty((m, 3, n)), np.empty((m, 3, n))
        sin, cos = np.sin(q), np.cos(q)
        R = p = None  # the parent frame at the hip: the identity
        for i in range(m):
            if R is None or p is None:
                A = np.broadcast_to(self.rot[i][:, :, None], (3, 3, n))
                p = np.broadcast_to(self.pos[i][:, None], (3, n))
            else:
                A, p = times_fixed(R, self.rot[i]), p + rotate_fixed(R, self.pos[i])
            origins[i], axes[i] = p, rotate_fixed(A, self.axis[i])
            R = _turn(A, self.axis[i], self.skew[i], self.skew2[i], sin[i], cos[i])
        assert R is not None and p is not None
        return origins, axes, times_fixed(R, self.sole_rot), p + rotate_fixed(R, self.sole_pos)

    def _extreme_lengths(self) -> tuple[float, float]:
        """Longest and shortest first→last joint distance within the limits [m].

        A grid of the middle joints finds the neighbourhood, a bounded quasi-Newton search the extremum.
        """
        from scipy.optimize import minimize

        lo, hi = np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi)
        grid = np.linspace(0.0, 1.0, 9)
        mid = np.array(np.meshgrid(*[lo[i] + grid * (hi[i] - lo[i]) for i in range(1, len(lo) - 1)],
                                   indexing="ij")).reshape(len(lo) - 2, -1).T

        def dist(x: np.ndarray) -> np.ndarray:
            x = np.atleast_2d(x)
            q = np.column_stack([np.zeros(len(x)), x, np.zeros(len(x))])
            origins = self.forward(q)[0]
            return np.linalg.norm(origins[:, -1] - origins[:, 0], axis=1)

        d = dist(mid)
        out = []
        for sign, start in ((-1.0, mid[int(np.argmax(d))]), (1.0, mid[int(np.argmin(d))])):
            res = minimize(lambda x, s=sign: s * float(dist(x)[0]), start, method="L-BFGS-B",
                           bounds=list(zip(lo[1:-1], hi[1:-1])))
            out.append(max(float(d.max()), -res.fun) if sign < 0 else min(float(d.min()), res.fun))
        return out[0], out[1]


def _with_lengths(chain: LegChain, longest: float, shortest: float) -> LegChain:
    from dataclasses import replace

    return replace(chain, longest=longest, shortest=shortest)


@dataclass(frozen=True, eq=False)
class NewtonIKResult:
    """Numerical leg IK for N samples.

    Attributes:
        q: (N, n) joint angles, hip to ankle [rad], within the limits.
        reach: (N,) hip–ankle distance of the target over the longest reachable one [-].
        distance: (N,) hip–ankle distance of the target [m].
        residual: (N,) remaining sole error (position [m] + orientation [rad] norm).
        converged: (N,) bool.
        at_limit: (N, n) bool, joints that ended on a limit.
        iterations: Gauss-Newton iterations taken.
    """

    q: np.ndarray
    reach: np.ndarray
    distance: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    at_limit: np.ndarray
    iterations: int


def solve_leg_ik_numeric(chain: LegChain, base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray,
                         sole_rot: np.ndarray, q0: np.ndarray | None = None) -> NewtonIKResult:
    """Joint angles putting the sole at (sole_pos [m], sole_rot) for N samples at once (world frame).

    ``base_*``: the placement of the leg's parent joint, (N, 3) and (N, 3, 3) or one pose.
    ``q0``: (N, n) or (n,) starting angles (default: the reference pose's).
    """
    t_pos, t_rot = _targets(base_pos, base_rot, sole_pos, sole_rot)
    n = t_pos.shape[1]
    q = np.array(np.broadcast_to(chain.q_start if q0 is None else q0, (n, len(chain.joint_names))).T, dtype=float)
    residual = np.full(n, np.inf)
    # the samples still iterating, kept compact (no fancy indexing of the targets at every step)
    active, qa, pa, ra, last = np.arange(n), q.copy(), t_pos, t_rot, residual.copy()
    lower, upper = chain.lower[:, None], chain.upper[:, None]
    it = 0
    for it in range(1, MAX_ITERATIONS + 1):
        err, jt = _error_and_jacobian(chain, qa, pa, ra)
        r = np.sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2] + err[3] * err[3] + err[4] * err[4]
                    + err[5] * err[5])
        # done: solved, or stalled against a limit or the straight knee (no longer improving)
        done = (r <= TOLERANCE) | ((r > 0.999 * last) & (it > 3))
        if done.any():
            q[:, active[done]], residual[active[done]] = qa[:, done], r[done]
            keep = ~done
            active, qa, pa, ra, r, err, jt = (active[keep], qa[:, keep], pa[:, keep], ra[..., keep], r[keep],
                                              err[:, keep], jt[..., keep])
        if active.size == 0:
            break
        last = r
        dq = _damped_step(jt, err, DAMPING * r * r + 1e-12)
        dq *= np.minimum(1.0, MAX_STEP / np.maximum(np.abs(dq).max(axis=0), 1e-300))
        qa = np.clip(qa + dq, lower, upper)
    if active.size:  # the last step's residual
        err, _ = _error_and_jacobian(chain, qa, pa, ra)
        q[:, active], residual[active] = qa, np.linalg.norm(err, axis=0)
    distance = _target_distance(chain, t_pos, t_rot)
    q = np.ascontiguousarray(q.T)
    at_limit = (q <= chain.lower + 1e-9) | (q >= chain.upper - 1e-9)
    return NewtonIKResult(q, distance / chain.longest, distance, residual, residual <= CONVERGED, at_limit, it)


def _targets(base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray, sole_rot: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """The sole targets in the parent joint's frame, samples last: (3, N) [m] and (3, 3, N), from world
    poses (N, 3), (N, 3, 3) or one pose each."""
    sole_pos, sole_rot = np.atleast_2d(sole_pos), np.reshape(sole_rot, (-1, 3, 3))
    base_pos, base_rot = np.atleast_2d(base_pos), np.reshape(base_rot, (-1, 3, 3))
    n = max(sole_pos.shape[0], base_pos.shape[0])

    def last(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.moveaxis(np.broadcast_to(a, (n,) + a.shape[1:]), 0, -1))

    Rb, S = last(base_rot), last(sole_rot)
    t_rot = np.empty((3, 3, n))
    for k in range(3):
        t_rot[:, k] = rotate_back(Rb, S[:, k])
    return rotate_back(Rb, last(sole_pos) - last(base_pos)), t_rot


def solve_leg_ik_along(chain: LegChain, base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray,
                       sole_rot: np.ndarray, stride: int = 8) -> NewtonIKResult:
    """:func:`solve_leg_ik_numeric` for a trajectory (N consecutive samples), warm-started.

    Every ``stride``-th sample is solved from the reference pose first; the others start from
    the joint angles interpolated between those, a few micro-radians from their solution, and
    need two or three iterations instead of six. The result is the same solution (the same
    branch, within the tolerance); samples the coarse pass could not solve start from the
    reference pose like the others.
    """
    n = np.atleast_2d(sole_pos).shape[0]
    if n < 4 * stride:
        return solve_leg_ik_numeric(chain, base_pos, base_rot, sole_pos, sole_rot)
    idx = np.unique(np.r_[np.arange(0, n, stride), n - 1])

    def pick(a: np.ndarray, k: int) -> np.ndarray:
        a = np.asarray(a)
        return a[idx] if a.ndim == k + 1 and a.shape[0] == n else a

    coarse = solve_leg_ik_numeric(chain, pick(base_pos, 1), pick(base_rot, 2), pick(sole_pos, 1), pick(sole_rot, 2))
    qc = np.where(coarse.converged[:, None], coarse.q, chain.q_start)
    t = np.arange(n)
    q0 = np.column_stack([np.interp(t, idx, qc[:, j]) for j in range(qc.shape[1])])
    return solve_leg_ik_numeric(chain, base_pos, base_rot, sole_pos, sole_rot, q0=q0)


def why_unreachable(chain: LegChain, res: NewtonIKResult, k: int) -> str:
    """Why sample ``k`` was not solved, with true numbers: the hip–ankle distance or the joints at a limit."""
    d = float(res.distance[k])
    if d > chain.longest:
        return (f"hip–ankle distance {d:.4f} m, longer than the straight leg ({chain.longest:.4f} m, "
                f"{d / chain.longest * 100:.1f} % of it)")
    if d < chain.shortest:
        return f"hip–ankle distance {d:.4f} m, shorter than the folded leg ({chain.shortest:.4f} m)"
    stuck = [f"{name} at its {'lower' if abs(q - lo) <= abs(q - hi) else 'upper'} limit "
             f"{lo if abs(q - lo) <= abs(q - hi) else hi:.4f} rad"
             for name, q, lo, hi, on in zip(chain.joint_names, res.q[k], chain.lower, chain.upper, res.at_limit[k])
             if on]
    where = ", ".join(stuck) if stuck else "no joint at a limit"
    return (f"{where}; the sole stays {res.residual[k] * 1e3:.1f} mm·mrad from its target (hip–ankle distance "
            f"{d:.4f} m of {chain.longest:.4f} m)")


def _target_distance(chain: LegChain, t_pos: np.ndarray, t_rot: np.ndarray) -> np.ndarray:
    """Hip–ankle distance of the targets [m]: first joint origin to the last one placed by the sole."""
    # the last joint's origin in the sole frame is -sole_rot^T sole_pos
    ankle = t_pos - rotate_fixed(t_rot, chain.sole_rot.T @ chain.sole_pos)
    return np.linalg.norm(ankle - chain.pos[0][:, None], axis=0)


def _error_and_jacobian(chain: LegChain, q: np.ndarray, t_pos: np.ndarray,
                        t_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(6, N) sole error (position [m], rotation vector [rad]) and the (n, 6, N) transposed Jacobian of
    (n, N) angles, samples last.

    Both in the parent joint's frame; column i of the Jacobian is (a_i x (p - o_i), a_i) for joint i
    of axis a_i through o_i.
    """
    origins, axes, R, p = chain.forward_last(q)
    err = np.empty((6, p.shape[1]))
    err[:3] = t_pos - p
    err[3:] = _log3(t_rot, R)
    d = p[None] - origins
    a0, a1, a2 = axes[:, 0], axes[:, 1], axes[:, 2]
    d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
    jt = np.empty((q.shape[0], 6, q.shape[1]))
    jt[:, 0], jt[:, 1], jt[:, 2] = a1 * d2 - a2 * d1, a2 * d0 - a0 * d2, a0 * d1 - a1 * d0
    jt[:, 3:] = axes
    return err, jt


def _damped_step(jt: np.ndarray, err: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """(n, N) Levenberg-Marquardt steps (J^T J + damping I)^-1 J^T err for the (n, 6, N) transposed
    Jacobians, (6, N) errors and (N,) dampings > 0, samples last."""
    return _cholesky_solve(np.einsum("ack,bck->abk", jt, jt), np.einsum("ack,ck->ak", jt, err), damping)


def _cholesky_solve(H: np.ndarray, g: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """(n, N) solutions x of (H + damping I) x = g for (n, n, N) symmetric positive semi-definite H,
    (n, N) g and (N,) damping > 0: Cholesky on rows of samples (numpy's batched LU of 6 x 6 systems
    costs 1 µs a sample, this a fifth). The pivots of H + damping I are at least ``damping``: the floor
    only keeps rounding from taking a square root of less."""
    n = H.shape[0]
    L: list[list[np.ndarray]] = [[] for _ in range(n)]  # L[i][k], k <= i
    for i in range(n):
        for k in range(i):
            L[i].append((H[i, k] - sum((L[i][t] * L[k][t] for t in range(k)), np.zeros_like(damping))) / L[k][k])
        d = H[i, i] + damping - sum((L[i][t] * L[i][t] for t in range(i)), np.zeros_like(damping))
        L[i].append(np.sqrt(np.maximum(d, damping)))
    y: list[np.ndarray] = []
    for i in range(n):
        y.append((g[i] - sum((L[i][t] * y[t] for t in range(i)), np.zeros_like(damping))) / L[i][i])
    x: list[np.ndarray] = [damping] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[t][i] * x[t] for t in range(i + 1, n)), np.zeros_like(damping))) / L[i][i]
    return np.stack(x)


def _log3(T: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(3, N) rotation vectors of T·Rᵀ for (3, 3, N) rotations (angles below pi), samples last."""
    def m(i: int, j: int) -> np.ndarray:  # (T·Rᵀ)[i, j]
        return T[i, 0] * R[j, 0] + T[i, 1] * R[j, 1] + T[i, 2] * R[j, 2]

    w = 0.5 * np.stack([m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)])
    s = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    c = 0.5 * (m(0, 0) + m(1, 1) + m(2, 2) - 1.0)
    angle = np.arctan2(s, c)
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0)
    return w * scale


def _turn(A: np.ndarray, axis: np.ndarray, K: np.ndarray, K2: np.ndarray, sin: np.ndarray, cos: np.ndarray
          ) -> np.ndarray:
    """(3, 3, N) ``A @ Rot(axis, angle)`` for per-sample sin and cos of the angle (``K``, ``K2``: the axis's
    cross-product matrix and its square), samples last."""
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1.0) < 1e-12:  # a frame axis: two columns turn, the third stays
        j, m = (k + 1) % 3, (k + 2) % 3
        s = sin * np.sign(axis[k])
        out = np.empty((3, 3) + sin.shape)
        out[:, k] = A[:, k]
        out[:, j] = cos * A[:, j] + s * A[:, m]
        out[:, m] = cos * A[:, m] - s * A[:, j]
        return out
    return A + sin * times_fixed(A, K) + (1.0 - cos) * times_fixed(A, K2)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
