r"""Forward kinematics batched over samples, component-major.

The recursion runs over the joints of the tree (parents first) with every quantity an
array over the samples: a vector is (3, N), a rotation (3, 3, N), so that every numpy
operation runs on contiguous rows of N samples (column slices of (N, 3) arrays are
strided and an order of magnitude slower). For joint :math:`i` of parent
:math:`\lambda`: :math:`R_i = R_\lambda R_{0,i} R_u(\theta)`,
:math:`p_i = p_\lambda + R_\lambda p_{0,i}` (plus :math:`R_\lambda R_{0,i} u\,x` for a
prismatic joint). Samples are processed in chunks (bounded memory for walks of any length).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.tree import FREE_FLYER, PRISMATIC, KinematicTree, TreeJoint
from hwpg_cli.geometry.rotations import quat_to_matrix

#: samples per chunk: numpy's per-call cost stays small, the working set bounded
CHUNK = 2048


def quat_to_rotation(quat: np.ndarray) -> np.ndarray:
    """(4, …) unit quaternions (x, y, z, w) → (3, 3, …) rotations (samples last, as here)."""
    return np.moveaxis(quat_to_matrix(np.moveaxis(quat, 0, -1)), (-2, -1), (0, 1))


def times_fixed(R: np.ndarray, M: np.ndarray) -> np.ndarray:
    """R (3,3,N) · M (3,3) → (3,3,N) (row i of the product is Mᵀ applied to row i of R)."""
    return M.T @ R


def rotate_fixed(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R (3,3,N) · x (3,) → (3, N)."""
    return x @ R


def rotate(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R (3,3,N) · x (3,N) → (3, N) (summed in place, in the same order)."""
    out = R[:, 0] * x[0]
    out += R[:, 1] * x[1]
    out += R[:, 2] * x[2]
    return out


def rotate_back(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rᵀ (3,3,N) · x (3,N) → (3, N) (summed in place, in the same order)."""
    out = R[0] * x[0]
    out += R[1] * x[1]
    out += R[2] * x[2]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two (3, N) arrays (rows written in place: a third cheaper than stacking them)."""
    out = np.empty(a.shape)
    np.subtract(a[1] * b[2], a[2] * b[1], out=out[0])
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def angle(j: TreeJoint, q: np.ndarray) -> np.ndarray:
    """The joint angle or position over the samples of ``q`` (nq, N)."""
    return np.arctan2(q[j.idx_q + 1], q[j.idx_q]) if j.unbounded else q[j.idx_q]


#: the two other columns (a, b) of a rotation about x, y, z: col_a' = c·col_a + s·col_b, col_b' = c·col_b − s·col_a
_PLANE = {0: (1, 2), 1: (2, 0), 2: (0, 1)}


def joint_rotation(RP: np.ndarray, j: TreeJoint, theta: np.ndarray) -> np.ndarray:
    """RP · R_u(θ): two columns turn for u = x, y or z; otherwise Rodrigues, c·RP + s·RP[u]× + (1 − c)·(RP u) uᵀ."""
    u = j.axis
    c, s = np.cos(theta), np.sin(theta)
    k = int(np.argmax(np.abs(u)))
    if u[k] == 1.0:
        a, b = _PLANE[k]
        out = RP.copy()
        out[:, a] = c * RP[:, a] + s * RP[:, b]
        out[:, b] = c * RP[:, b] - s * RP[:, a]
        return out
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return c * RP + s * times_fixed(RP, K) + (1.0 - c) * (rotate_fixed(RP, u)[:, None, :] * u[None, :, None])


@dataclass(frozen=True, eq=False)
class Frames:
    """World placements of every joint over a chunk: ``rotation[j]`` (3,3,N), ``translation[j]`` (3,N) [m]."""

    rotation: dict[int, np.ndarray]
    translation: dict[int, np.ndarray]


def placements(tree: KinematicTree, qT: np.ndarray) -> Frames:
    """World placements of every joint at every sample of ``qT`` (nq, N) (one chunk: N is not split)."""
    R: dict[int, np.ndarray] = {}
    p: dict[int, np.ndarray] = {}
    for j in tree.joints:
        if j.kind == FREE_FLYER:  # the root (tree.py)
            R[j.id], p[j.id] = quat_to_rotation(qT[3:7]), qT[:3]
            continue
        Rl = R[j.parent]
        RP = times_fixed(Rl, j.rotation)
        p[j.id] = p[j.parent] + rotate_fixed(Rl, j.translation)
        if j.kind == PRISMATIC:
            R[j.id] = RP
            p[j.id] = p[j.id] + rotate_fixed(RP, j.axis) * qT[j.idx_q]
        else:
            R[j.id] = joint_rotation(RP, j, angle(j, qT))
    return Frames(R, p)


def chunks(n: int, size: int = CHUNK) -> Iterator[slice]:
    """Consecutive slices of ``range(n)`` of at most ``size`` samples."""
    for start in range(0, n, size):
        yield slice(start, min(n, start + size))


def joint_placement(frames: Frames, tree: KinematicTree, joint: int) -> tuple[np.ndarray, np.ndarray]:
    """World placement of ``joint`` over a chunk, (3,3,N) and (3,N), also when ``tree`` (a
    :func:`~hwpg_cli.dynamics.tree.frozen` tree) welded it to an ancestor."""
    if joint in frames.rotation:
        return frames.rotation[joint], frames.translation[joint]
    anc, R, p = tree.welds[joint]
    Ra = frames.rotation[anc]
    return times_fixed(Ra, R), frames.translation[anc] + rotate_fixed(Ra, p)
