"""Closed-form (Kajita-style) inverse kinematics of a 6-dof leg, vectorised over samples.

The leg must be a serial chain hip yaw, hip roll, hip pitch / knee pitch / ankle pitch,
ankle roll, with the three hip axes meeting at one point (the hip centre), the two ankle
axes meeting at another (the ankle centre), and, at q = 0, the thigh and shank straight
along the yaw axis below the hip centre (Talos, HRP-2 ...).  Axis signs, a rotated leg
mount and any constant ankle→sole placement are allowed: they are folded into a
"canonical" leg frame (x forward, y = pitch axis, z = yaw axis, up) and per-joint signs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hwpg_cli.dynamics.batched import chunks, rotate_back, rotate_fixed, times_fixed

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


#: samples solved at once: the temporaries stay in cache and come back from the allocator without page
#: faults (a 60 s walk in one piece costs 1.5x as much; 2048 samples at once 1.1x: numpy's cost per call)
CHUNK = 4096


class LegStructureError(ValueError):
    """The chain does not have the structure the closed form needs (use the Newton IK)."""


@dataclass(frozen=True, eq=False)  # eq=False: numpy fields
class LegGeometry:
    """Constant geometry of a leg chain, in the frame of the joint the leg hangs from.

    ``hip_center`` [m] and ``leg_rot`` (columns: canonical forward, pitch axis, up) are
    given in the parent (base / free-flyer) frame; ``sole_rot`` and ``sole_offset`` [m]
    are the sole frame's placement in the canonical ankle frame (which is ``leg_rot`` at
    q = 0); ``signs`` maps canonical angles to joint values (q = signs * theta).
    """

    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_indices: tuple[int, ...]
    v_indices: tuple[int, ...]
    parent_joint: int
    sole_frame: str
    hip_center: np.ndarray  # (3,) [m]
    leg_rot: np.ndarray  # (3, 3)
    thigh: float  # hip centre -> knee axis [m]
    shank: float  # knee axis -> ankle centre [m]
    sole_rot: np.ndarray  # (3, 3)
    sole_offset: np.ndarray  # (3,) ankle centre -> sole frame [m]
    signs: np.ndarray  # (6,) of +-1
    lower: np.ndarray  # (6,) [rad]
    upper: np.ndarray  # (6,) [rad]

    @classmethod
    def from_model(
        cls, model: pin.Model, joint_names: Sequence[str], sole_frame: str, tol: float = 1e-9
    ) -> LegGeometry:
        """Inspect ``model`` and return the leg geometry, or raise LegStructureError.

        ``joint_names`` in chain order: hip yaw, hip roll, hip pitch, knee, ankle pitch,
        ankle roll.  ``tol`` [m or unit-vector components] bounds every structural check.
        """
        names = tuple(joint_names)
        ids, frame = _chain(model, names, sole_frame)
        origins, axes, oM_sole = _axes_at_zero(model, ids, frame)
        hip = _lines_meet(origins[:3], axes[:3], tol, "hip yaw, roll and pitch axes")
        ankle = _lines_meet(origins[4:], axes[4:], tol, "ankle pitch and roll axes")
        # Knee: the point of its axis closest to the hip centre.
        knee = origins[3] + axes[3] * np.dot(hip - origins[3], axes[3])
        thigh = float(np.linalg.norm(hip - knee))
        leg_rot, signs = _leg_frame(axes, hip, knee, tol)
        shank_vec = leg_rot.T @ (ankle - knee)
        if np.hypot(shank_vec[0], shank_vec[1]) > tol or shank_vec[2] > -tol:
            raise LegStructureError(f"the ankle centre is not straight below the knee at q = 0 ({shank_vec})")
        q_idx = tuple(int(model.joints[j].idx_q) for j in ids)
        return cls(
            joint_names=names,
            joint_ids=tuple(ids),
            q_indices=q_idx,
            v_indices=tuple(int(model.joints[j].idx_v) for j in ids),
            parent_joint=int(model.parents[ids[0]]),
            sole_frame=sole_frame,
            hip_center=hip,
            leg_rot=leg_rot,
            thigh=thigh,
            shank=float(-shank_vec[2]),
            sole_rot=leg_rot.T @ oM_sole.rotation,
            sole_offset=leg_rot.T @ (oM_sole.translation - ankle),
            signs=np.sign(signs),
            lower=model.lowerPositionLimit[list(q_idx)].copy(),
            upper=model.upperPositionLimit[list(q_idx)].copy(),
        )

    def within_limits(self, q: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """(N,) bool: every joint of ``q`` (N, 6) [rad] inside its limits widened by ``tol``."""
        return np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)


_GEOMETRY: dict[tuple[int, tuple[str, ...], str], tuple[pin.Model, LegGeometry | None]] = {}


def leg_geometry(model: pin.Model, joint_names: Sequence[str], sole_frame: str) -> LegGeometry | None:
    """The leg's :class:`LegGeometry`, None if the leg has not the closed form's structure; inspected
    once per model (it costs ~1-2 ms a leg; the posture and the reach check both need it)."""
    key = (id(model), tuple(joint_names), sole_frame)
    hit = _GEOMETRY.get(key)
    if hit is None or hit[0] is not model:
        try:
            g: LegGeometry | None = LegGeometry.from_model(model, joint_names, sole_frame)
        except LegStructureError:
            g = None
        hit = _GEOMETRY[key] = (model, g)
    return hit[1]


def _chain(model: pin.Model, names: tuple[str, ...], sole_frame: str) -> tuple[list[int], pin.Frame]:
    """The joint ids of the 6 named joints, each the child of the one before, and the sole frame on the last."""
    if len(names) != 6:
        raise LegStructureError(f"a leg needs 6 joints, got {len(names)}: {names}")
    ids = []
    for name in names:
        if not model.existJointName(name):
            raise LegStructureError(f"no joint named {name!r} in the model")
        ids.append(model.getJointId(name))
    for prev, jid in zip(ids, ids[1:]):
        if model.parents[jid] != prev:
            raise LegStructureError(f"{model.names[jid]} is not a child of {model.names[prev]}")
    if not model.existFrame(sole_frame):
        raise LegStructureError(f"no frame named {sole_frame!r} in the model")
    frame = model.frames[model.getFrameId(sole_frame)]
    if frame.parentJoint != ids[-1]:
        raise LegStructureError(f"frame {sole_frame!r} is not attached to {names[-1]}")
    return ids, frame


def _axes_at_zero(model: pin.Model, ids: list[int], frame: pin.Frame
                  ) -> tuple[list[np.ndarray], list[np.ndarray], pin.SE3]:
    """Joint origins [m] and unit axes at q = 0 in the parent frame (revolute: identity motion at 0),
    and the sole frame's placement there."""
    oM, origins, axes = pin.SE3.Identity(), [], []
    for jid in ids:
        joint = model.joints[jid]
        kind = joint.shortname().removeprefix("JointModel")
        if kind in ("RX", "RY", "RZ"):
            axis = _AXES[kind[1]]
        elif kind == "RevoluteUnaligned":
            axis = np.asarray(joint.extract().axis, dtype=float)
        else:
            raise LegStructureError(f"{model.names[jid]} is a {kind} joint, not a bounded revolute one")
        oM = oM * model.jointPlacements[jid]
        origins.append(oM.translation.copy())
        axes.append(oM.rotation @ axis / np.linalg.norm(axis))
    return origins, axes, oM * frame.placement


def _leg_frame(axes: list[np.ndarray], hip: np.ndarray, knee: np.ndarray, tol: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """The canonical leg frame (columns: forward, pitch axis, up) and each joint axis along its canonical
    axis (±1), or LegStructureError where the leg is not hip yaw-roll-pitch / knee / ankle pitch-roll."""
    up = hip - knee
    thigh = float(np.linalg.norm(up))
    if thigh < tol:
        raise LegStructureError("the knee axis passes through the hip centre")
    ez = up / thigh
    if np.linalg.norm(np.cross(axes[0], ez)) > tol:
        raise LegStructureError(
            "at q = 0 the thigh (hip centre -> knee axis) is not along the hip yaw axis"
        )
    ex = np.cross(axes[2], ez)
    if abs(np.linalg.norm(ex) - 1.0) > tol:
        raise LegStructureError("the hip pitch axis is not perpendicular to the thigh")
    # Orient the canonical x with the base's forward so that theta_knee >= 0 is knee-forward.
    if ex[0] < 0.0:
        ex = -ex
    leg_rot = np.column_stack([ex, np.cross(ez, ex), ez])
    expected = (2, 0, 1, 1, 1, 0)  # canonical axis of each joint: z x y y y x
    signs = np.array([np.dot(a, leg_rot[:, k]) for a, k in zip(axes, expected)])
    if np.any(np.abs(np.abs(signs) - 1.0) > tol):
        raise LegStructureError(
            f"joint axes in the leg frame are {np.round(signs, 6)} along z x y y y x: "
            "not yaw-roll-pitch / pitch / pitch-roll"
        )
    return leg_rot, signs


@dataclass(frozen=True, eq=False)
class LegIKResult:
    """Closed-form leg IK for N samples."""

    q: np.ndarray  # (N, 6) joint angles in chain order [rad]
    reach: np.ndarray  # (N,) hip-ankle distance / (thigh + shank) [-]
    reachable: np.ndarray  # (N,) bool: the ankle target is at a reachable distance


def solve_leg_ik(
    geom: LegGeometry,
    base_pos: np.ndarray,
    base_rot: np.ndarray,
    sole_pos: np.ndarray,
    sole_rot: np.ndarray,
) -> LegIKResult:
    """Joint angles putting the sole frame at (sole_pos [m], sole_rot) for N samples at once.

    All poses are in the world frame; ``base_*`` is the placement of the leg's parent joint
    (the free-flyer).  Shapes (N, 3) and (N, 3, 3); a single pose (3,) / (3, 3) broadcasts
    against N of the other.  Branch: knee forward (theta_knee >= 0), hip yaw in
    [-pi/2, pi/2].  Out of reach, the knee is straight (fully folded if the target is too
    close), the leg points at the target, the sole orientation stays exact and
    ``reachable`` is False.
    """
    def vectors(x: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.atleast_2d(x).T)

    def rotations(x: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.moveaxis(np.reshape(x, (-1, 3, 3)), 0, -1))

    return solve_leg_ik_last(geom, vectors(base_pos), rotations(base_rot), vectors(sole_pos), rotations(sole_rot))


def solve_leg_ik_last(geom: LegGeometry, base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray,
                      sole_rot: np.ndarray) -> LegIKResult:
    """:func:`solve_leg_ik` with the poses samples last: (3, N) [m] and (3, 3, N) (N may be 1 for one
    pose), the layout of :mod:`hwpg_cli.dynamics.batched`: every product written out on rows of N
    samples, several times cheaper than numpy's batched 3 x 3 products."""
    n = max(base_pos.shape[-1], sole_pos.shape[-1])
    theta, dist = np.empty((6, n)), np.empty(n)
    for sl in chunks(n, CHUNK):
        poses = (x if x.shape[-1] == 1 else x[..., sl] for x in (base_pos, base_rot, sole_pos, sole_rot))
        theta[:, sl], dist[sl] = _solve_chunk(geom, *poses)
    l1, l2 = geom.thigh, geom.shank
    eps = 1e-12
    reachable = (dist <= (l1 + l2) * (1 + eps)) & (dist >= abs(l1 - l2) * (1 - eps))
    theta *= geom.signs[:, None]
    return LegIKResult(q=theta.T, reach=dist / (l1 + l2), reachable=reachable)


def _solve_chunk(geom: LegGeometry, base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray,
                 sole_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The canonical angles (6, n) [rad] and the hip-ankle distances (n,) [m] of one chunk."""
    l1, l2 = geom.thigh, geom.shank
    hip_rot = times_fixed(base_rot, geom.leg_rot)
    hip_pos = base_pos + rotate_fixed(base_rot, geom.hip_center)
    ankle_rot = times_fixed(sole_rot, geom.sole_rot.T)
    ankle_pos = sole_pos - rotate_fixed(ankle_rot, geom.sole_offset)
    # Hip centre seen from the ankle frame: gives ankle roll, knee and ankle pitch directly.
    r = rotate_back(ankle_rot, hip_pos - ankle_pos)
    c2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    # sin/cos of the knee from the triangle; the product form stays accurate near straight.
    # s_knee = 2 l1 l2 sin(knee), c2 - l1² - l2² = 2 l1 l2 cos(knee).
    s_knee = np.sqrt(np.clip(((l1 + l2) ** 2 - c2) * (c2 - (l1 - l2) ** 2), 0.0, None))
    knee = np.arctan2(s_knee, c2 - l1 * l1 - l2 * l2)
    ankle_roll = np.arctan2(r[1], r[2])
    h = np.hypot(r[1], r[2])
    # atan2(l1 sin(knee), l1 cos(knee) + l2), both scaled by 2 l2 > 0, taken from the hip direction
    ankle_pitch = _angle_difference(-r[0], h, s_knee, c2 - l1 * l1 + l2 * l2)
    roll_cs = _unit(r[2], r[1], h)  # cos, sin of ankle_roll without the trigonometry
    yaw, roll, pitch = _hip_angles(hip_rot, ankle_rot, roll_cs, knee + ankle_pitch)
    return np.stack([yaw, roll, pitch, knee, ankle_pitch, ankle_roll]), np.sqrt(c2)


def _hip_angles(hip_rot: np.ndarray, ankle_rot: np.ndarray, roll_cs: tuple[np.ndarray, np.ndarray],
                ankle_pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hip yaw, roll, pitch [rad] of the remaining hip rotation m = Rz(yaw)·Rx(roll)·Ry(pitch) =
    hip_rotᵀ·ankle_rot·Rx(-ankle_roll)·Ry(-ankle_pitch) (samples last; ``roll_cs`` the cosine and sine of
    the ankle roll, ``ankle_pitch`` [rad] the sum of the knee and the ankle pitch); m written out, only
    the seven entries the angles need."""
    p = [[_dot(hip_rot[:, i], ankle_rot[:, j]) for j in range(3)] for i in range(2)]
    p2 = [_dot(hip_rot[:, 2], ankle_rot[:, j]) for j in (1, 2)]
    ca, sa = roll_cs
    cb, sb = np.cos(ankle_pitch), np.sin(ankle_pitch)
    # m = p·Rx(-a): column 1 = ca p1 - sa p2, column 2 = sa p1 + ca p2; then ·Ry(-b) turns columns 0 and 2
    m1 = [ca * p[i][1] - sa * p[i][2] for i in range(2)]
    m21 = ca * p2[0] - sa * p2[1]
    q2 = [sa * p[i][1] + ca * p[i][2] for i in range(2)]
    m0 = [cb * p[i][0] + sb * q2[i] for i in range(2)]
    m2 = [cb * q2[i] - sb * p[i][0] for i in range(2)]
    s = np.where(m1[1] >= 0.0, 1.0, -1.0)  # yaw closest to 0
    x, y = s * m1[1], -s * m1[0]
    yaw = np.arctan2(y, x)
    cy, sy = _unit(x, y, np.hypot(x, y))
    roll = np.arctan2(m21, cy * m1[1] - sy * m1[0])
    pitch = np.arctan2(cy * m2[0] + sy * m2[1], cy * m0[0] + sy * m0[1])
    return yaw, roll, pitch


def _angle_difference(y1: np.ndarray, x1: np.ndarray, y2: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """atan2(y1, x1) - atan2(y2, x2) [rad] for x1 >= 0 and y2 >= 0 (the first in [-π/2, π/2], the second in
    [0, π]), in one atan2 of the quotient of the two directions (one atan2 costs 20 ns a sample)."""
    d = np.arctan2(y1 * x2 - x1 * y2, x1 * x2 + y1 * y2)
    return np.where(d > 0.5 * np.pi, d - 2.0 * np.pi, d)  # the difference is in [-3π/2, π/2]


def _unit(x: np.ndarray, y: np.ndarray, norm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos, sin of atan2(y, x) given ``norm`` = hypot(x, y): (1, 0) where both are 0, as atan2 gives 0."""
    zero = norm == 0.0
    if zero.any():
        x, y, norm = np.where(zero, 1.0, x), np.where(zero, 0.0, y), np.where(zero, 1.0, norm)
    return x / norm, y / norm


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of two (3, N) arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def leg_chain_q_indices(model: pin.Model, joint_names: Sequence[str]) -> np.ndarray:
    """Indices in the configuration vector of the (1-dof) joints ``joint_names``."""
    return np.array([model.joints[model.getJointId(n)].idx_q for n in joint_names], dtype=int)


def _lines_meet(points: list[np.ndarray], dirs: list[np.ndarray], tol: float, what: str) -> np.ndarray:
    """Least-squares meeting point of lines (point, unit direction); raise if they miss it."""
    projs = [np.eye(3) - np.outer(d, d) for d in dirs]
    try:
        x = np.linalg.solve(sum(projs), sum(p @ o for p, o in zip(projs, points)))
    except np.linalg.LinAlgError:
        raise LegStructureError(f"the {what} are parallel") from None
    miss = max(np.linalg.norm(p @ (x - o)) for p, o in zip(projs, points))
    if miss > tol:
        raise LegStructureError(f"the {what} do not intersect (miss by {miss:.3g} m)")
    return x
