"""Numerical inverse kinematics of any revolute leg chain, vectorised over samples.

For legs whose axes do not allow the closed form of :mod:`hwpg_cli.posture.leg_ik`
(Unitree G1: hip pitch-roll-yaw whose axes miss each other by 1.8 cm). Every
sample is solved at once by damped Gauss-Newton (Levenberg-Marquardt) on the
sole pose: the chain's forward kinematics and Jacobian are numpy expressions
over all samples (no Python loop per sample), each step is projected onto the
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
        n, m = q.shape
        R = np.broadcast_to(np.eye(3), (n, 3, 3)).reshape(n * 3, 3)
        p = np.zeros((n, 3))
        origins, axes = np.empty((n, m, 3)), np.empty((n, m, 3))
        sin, cos = np.sin(q), np.cos(q)
        # (3N, 3) @ (3, k) products: one GEMM each, not N small products
        for i in range(m):
            p = p + (R @ self.pos[i]).reshape(n, 3)
            A = (R @ self.rot[i]).reshape(n, 3, 3)
            origins[:, i], axes[:, i] = p, (A.reshape(n * 3, 3) @ self.axis[i]).reshape(n, 3)
            R = _turn(A, self.axis[i], sin[:, i], cos[:, i]).reshape(n * 3, 3)
        return origins, axes, (R @ self.sole_rot).reshape(n, 3, 3), p + (R @ self.sole_pos).reshape(n, 3)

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
    sole_pos, sole_rot = np.atleast_2d(sole_pos), np.reshape(sole_rot, (-1, 3, 3))
    n = max(sole_pos.shape[0], np.atleast_2d(base_pos).shape[0])
    base_pos = np.broadcast_to(np.atleast_2d(base_pos), (n, 3))
    base_rot = np.broadcast_to(np.reshape(base_rot, (-1, 3, 3)), (n, 3, 3))
    # the target in the parent joint's frame
    t_pos = np.einsum("nji,nj->ni", base_rot, np.broadcast_to(sole_pos, (n, 3)) - base_pos)
    t_rot = np.einsum("nji,njk->nik", base_rot, np.broadcast_to(sole_rot, (n, 3, 3)))
    q = np.array(np.broadcast_to(chain.q_start if q0 is None else q0, (n, len(chain.joint_names))), dtype=float)
    residual = np.full(n, np.inf)
    # the samples still iterating, kept compact (no fancy indexing of the targets at every step)
    active, qa, pa, ra, last = np.arange(n), q.copy(), t_pos, t_rot, residual.copy()
    it = 0
    for it in range(1, MAX_ITERATIONS + 1):
        err, jt = _error_and_jacobian(chain, qa, pa, ra)
        r = np.sqrt(np.einsum("ni,ni->n", err, err))
        # done: solved, or stalled against a limit or the straight knee (no longer improving)
        done = (r <= TOLERANCE) | ((r > 0.999 * last) & (it > 3))
        if done.any():
            q[active[done]], residual[active[done]] = qa[done], r[done]
            keep = ~done
            active, qa, pa, ra, r, err, jt = active[keep], qa[keep], pa[keep], ra[keep], r[keep], err[keep], jt[keep]
        if active.size == 0:
            break
        last = r
        lam = (DAMPING * r * r + 1e-12)[:, None, None] * np.eye(jt.shape[1])
        dq = np.linalg.solve(np.einsum("nik,njk->nij", jt, jt) + lam, np.einsum("nik,nk->ni", jt, err)[..., None])
        dq = dq[..., 0]
        dq *= np.minimum(1.0, MAX_STEP / np.maximum(np.abs(dq).max(axis=1), 1e-300))[:, None]
        qa = np.clip(qa + dq, chain.lower, chain.upper)
    if active.size:  # the last step's residual
        err, _ = _error_and_jacobian(chain, qa, pa, ra)
        q[active], residual[active] = qa, np.linalg.norm(err, axis=1)
    distance = _target_distance(chain, t_pos, t_rot)
    at_limit = (q <= chain.lower + 1e-9) | (q >= chain.upper - 1e-9)
    return NewtonIKResult(q, distance / chain.longest, distance, residual, residual <= CONVERGED, at_limit, it)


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
    hip = chain.pos[0]
    # the last joint's origin in the sole frame is -sole_rot^T sole_pos
    ankle = t_pos - np.einsum("nij,j->ni", t_rot, chain.sole_rot.T @ chain.sole_pos)
    return np.linalg.norm(ankle - hip, axis=1)


def _error_and_jacobian(chain: LegChain, q: np.ndarray, t_pos: np.ndarray,
                        t_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 6) sole error (position [m], rotation vector [rad]) and the (N, n, 6) transposed Jacobian.

    Both in the parent joint's frame; column i of the Jacobian is (a_i x (p - o_i), a_i) for joint i
    of axis a_i through o_i.
    """
    origins, axes, R, p = chain.forward(q)
    e_rot = _log3(np.einsum("nij,nkj->nik", t_rot, R))
    err = np.concatenate([t_pos - p, e_rot], axis=1)
    d = p[:, None, :] - origins
    a0, a1, a2 = axes[..., 0], axes[..., 1], axes[..., 2]
    d0, d1, d2 = d[..., 0], d[..., 1], d[..., 2]
    jt = np.stack([a1 * d2 - a2 * d1, a2 * d0 - a0 * d2, a0 * d1 - a1 * d0, a0, a1, a2], axis=2)
    return err, jt


def _log3(R: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors of (N, 3, 3) rotations (angles below pi)."""
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.linalg.norm(w, axis=1)
    c = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(s, c)
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0)
    return w * scale[:, None]


def _turn(A: np.ndarray, axis: np.ndarray, sin: np.ndarray, cos: np.ndarray) -> np.ndarray:
    """(N, 3, 3) ``A @ Rot(axis, angle)`` for per-sample sin and cos of the angle."""
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1.0) < 1e-12:  # a frame axis: two columns turn, the third stays
        j, m = (k + 1) % 3, (k + 2) % 3
        s = sin[:, None] * np.sign(axis[k])
        c = cos[:, None]
        out = np.empty_like(A)
        out[:, :, k] = A[:, :, k]
        out[:, :, j] = c * A[:, :, j] + s * A[:, :, m]
        out[:, :, m] = c * A[:, :, m] - s * A[:, :, j]
        return out
    K = _skew(axis)
    return A + sin[:, None, None] * (A @ K) + (1.0 - cos)[:, None, None] * (A @ (K @ K))


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
