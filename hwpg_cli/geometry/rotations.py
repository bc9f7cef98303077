"""Rotations: quaternions (x, y, z, w), matrices, roll-pitch-yaw, with scipy's ``Rotation`` as the reference.

Roll-pitch-yaw is URDF's (and hrpsys's) convention: R = Rz(yaw)·Ry(pitch)·Rx(roll). Every
function takes a stack of any leading shape (…, 4), (…, 3, 3) or (…, 3) and returns the same
leading shape.

Quaternion ↔ matrix and angles → quaternion or matrix are written out here with scipy's own
formulas (its quaternion product, ``as_matrix``, Shepperd's ``from_matrix``, its canonical sign;
tests compare them with scipy's): on stacks of samples they cost a tenth of a trip through
``Rotation``, and a plan that needs no Euler angles never imports scipy.spatial, which costs
0.12-0.37 s of CPU a process (its ``__init__`` also imports scipy.sparse and the k-d tree;
measured at load 1-2). Angles out of a rotation (:func:`matrix_to_rpy`, :func:`quat_to_rpy`:
gimbal lock and all) stay scipy's, imported on their first call.

The ``*_last`` functions are batched fast paths for hot loops over samples: rotations written
out in closed form, samples last ((3, 3, N), the layout of :mod:`hwpg_cli.dynamics.batched`),
equal to scipy's to rounding (a test).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

#: the extrinsic axes of roll-pitch-yaw for scipy: x first, then y, then z (fixed axes)
RPY = "xyz"


def _rotations(kind: str, values: npt.ArrayLike, width: tuple[int, ...]) -> tuple[Rotation, tuple[int, ...]]:
    """scipy rotations of a stack of ``kind`` ("quat", "matrix") and the stack's leading shape."""
    from scipy.spatial.transform import Rotation

    a = np.asarray(values, dtype=float)
    lead = a.shape[: a.ndim - len(width)]
    flat = a.reshape((-1,) + width)
    if kind == "quat":
        return Rotation.from_quat(flat), lead
    # hwpg's matrices are rotations (products of rotations): no re-orthogonalisation (2 µs a matrix)
    return Rotation.from_matrix(flat, assume_valid=True), lead


def _stack(a: npt.ArrayLike, width: int) -> np.ndarray:
    """``a`` as floats, its last axis of ``width`` components (a ValueError otherwise, as scipy's)."""
    out = np.asarray(a, dtype=float)
    if out.ndim == 0 or out.shape[-1] != width:
        raise ValueError(f"expected a stack of {width}-vectors, got shape {out.shape}")
    return out


def _compose(p: tuple[np.ndarray, ...], q: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """The quaternion product p·q of (x, y, z, w) components, scipy's formula term for term."""
    cross = (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])
    return (p[3] * q[0] + q[3] * p[0] + cross[0], p[3] * q[1] + q[3] * p[1] + cross[1],
            p[3] * q[2] + q[3] * p[2] + cross[2], p[3] * q[3] - (p[0] * q[0] + p[1] * q[1] + p[2] * q[2]))


def _as_matrix(x: np.ndarray, y: np.ndarray, z: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(…, 3, 3) matrices of unit quaternions given by their components, scipy's ``as_matrix``."""
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    out = np.empty(np.shape(x) + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = 2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)
    out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = 2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2
    return out


def quat_to_matrix(quat: npt.ArrayLike) -> np.ndarray:
    """(…, 3, 3) rotation matrices of (…, 4) quaternions x, y, z, w (normalised first; a zero one is a
    ValueError)."""
    q = _stack(quat, 4)
    norm = np.sqrt(np.einsum("...i,...i->...", q, q))
    if np.any(norm == 0.0):
        raise ValueError("found zero norm quaternions")
    q = q / norm[..., None]
    return _as_matrix(q[..., 0], q[..., 1], q[..., 2], q[..., 3])


def matrix_to_quat(matrix: npt.ArrayLike) -> np.ndarray:
    """(…, 4) quaternions x, y, z, w with w >= 0 of (…, 3, 3) rotation matrices (orthonormal, det 1:
    they are taken as they are, not re-orthogonalised): Shepperd's method, from the largest of the
    trace and the diagonal, then scipy's canonical sign (w > 0, or the first non-zero of x, y, z)."""
    m = np.asarray(matrix, dtype=float)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"expected a stack of 3 x 3 matrices, got shape {m.shape}")
    return np.stack(_shepperd(lambda i, j: m[..., i, j]), axis=-1)


def _shepperd(m: Callable[[int, int], np.ndarray]) -> list[np.ndarray]:
    """The canonical unit quaternion's (x, y, z, w) of the rotations whose entry (i, j) is ``m(i, j)``."""
    d0, d1, d2 = m(0, 0), m(1, 1), m(2, 2)
    tr = d0 + d1 + d2
    best = np.maximum(np.maximum(d0, d1), np.maximum(d2, tr))
    first = [d0 == best]  # the first largest of d0, d1, d2, tr chooses the case
    first.append((d1 == best) & ~first[0])
    first.append((d2 == best) & ~(first[0] | first[1]))
    s10, s20, s21 = m(1, 0) + m(0, 1), m(2, 0) + m(0, 2), m(2, 1) + m(1, 2)
    a21, a02, a10 = m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)
    cases = [(1 - tr + 2 * d0, s10, s20, a21), (s10, 1 - tr + 2 * d1, s21, a02),
             (s20, s21, 1 - tr + 2 * d2, a10)]
    x, y, z, w = a21, a02, a10, 1 + tr  # the trace's case
    for mask, (cx, cy, cz, cw) in zip(first, cases):
        if mask.any():
            x, y, z, w = np.where(mask, cx, x), np.where(mask, cy, y), np.where(mask, cz, z), np.where(mask, cw, w)
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    flip = (w < 0) | ((w == 0) & ((x < 0) | ((x == 0) & ((y < 0) | ((y == 0) & (z < 0))))))
    scale = np.where(flip, -1.0, 1.0) / norm
    return [x * scale, y * scale, z * scale, w * scale]


def _rpy_quat(rpy: npt.ArrayLike) -> tuple[np.ndarray, ...]:
    """The (x, y, z, w) components of q_z(yaw)·q_y(pitch)·q_x(roll), composed as scipy composes them."""
    a = _stack(rpy, 3)
    half = 0.5 * a
    c, s = np.cos(half), np.sin(half)
    zero = np.zeros(a.shape[:-1])
    qx = (s[..., 0], zero, zero, c[..., 0])
    qy = (zero, s[..., 1], zero, c[..., 1])
    qz = (zero, zero, s[..., 2], c[..., 2])
    return _compose(qz, _compose(qy, qx))


def rpy_to_matrix(rpy: npt.ArrayLike) -> np.ndarray:
    """(…, 3, 3) rotation matrices of (…, 3) roll, pitch, yaw [rad]."""
    return _as_matrix(*_rpy_quat(rpy))


def rpy_to_quat(rpy: npt.ArrayLike) -> np.ndarray:
    """(…, 4) quaternions x, y, z, w of (…, 3) roll, pitch, yaw [rad]: q_z(yaw)·q_y(pitch)·q_x(roll).

    The sign is the product's (w < 0 for |yaw| > π), as a continuous yaw gives continuous quaternions.
    """
    return np.stack(_rpy_quat(rpy), axis=-1)


def matrix_to_rpy(matrix: npt.ArrayLike) -> np.ndarray:
    """(…, 3) roll, pitch, yaw [rad] of (…, 3, 3) rotation matrices (as :func:`matrix_to_quat`), pitch in
    [-π/2, π/2].

    At pitch ±π/2 (gimbal lock) only roll ∓ yaw is defined: the yaw is 0 and the roll holds it.
    """
    r, lead = _rotations("matrix", matrix, (3, 3))
    return _euler(r).reshape(lead + (3,))


def quat_to_rpy(quat: npt.ArrayLike) -> np.ndarray:
    """(…, 3) roll, pitch, yaw [rad] of (…, 4) quaternions x, y, z, w (as :func:`matrix_to_rpy`)."""
    r, lead = _rotations("quat", quat, (4,))
    return _euler(r).reshape(lead + (3,))


def _euler(r: Rotation) -> np.ndarray:
    with warnings.catch_warnings():  # gimbal lock: scipy says so and still returns a valid triple
        warnings.simplefilter("ignore", UserWarning)
        return r.as_euler(RPY)


def yaw_pitch_to_quat(yaw: npt.ArrayLike, pitch: npt.ArrayLike) -> np.ndarray:
    """(N, 4) quaternions x, y, z, w of R = Rz(yaw)·Ry(pitch) for (N,) angles [rad]: q_z(yaw)·q_y(pitch)
    written out (scipy's product of the two half-angle quaternions, the same numbers; 0.35 µs a sample
    less than through ``Rotation``, which every plan file pays for both feet)."""
    yaw, pitch = np.broadcast_arrays(np.asarray(yaw, dtype=float), np.asarray(pitch, dtype=float))
    cz, sz, cp, sp = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    return np.stack([-(sz * sp), cz * sp, cp * sz, cz * cp], axis=-1)


def yaw_pitch_to_matrix(yaw: npt.ArrayLike, pitch: npt.ArrayLike) -> np.ndarray:
    """(N, 3, 3) rotation matrices R = Rz(yaw)·Ry(pitch) of (N,) angles [rad]."""
    q = yaw_pitch_to_quat(yaw, pitch)
    return _as_matrix(q[..., 0], q[..., 1], q[..., 2], q[..., 3])


def yaw_to_matrix(yaw: npt.ArrayLike) -> np.ndarray:
    """(N, 3, 3) rotation matrices of turns by (N,) yaw angles [rad] about z."""
    return yaw_pitch_to_matrix(yaw, np.zeros_like(np.asarray(yaw, dtype=float)))


def yaw_to_quat(yaw: npt.ArrayLike) -> np.ndarray:
    """(N, 4) quaternions x, y, z, w of turns by (N,) yaw angles [rad] about z."""
    return yaw_pitch_to_quat(yaw, np.zeros_like(np.asarray(yaw, dtype=float)))


def rotate(quat: npt.ArrayLike, vectors: npt.ArrayLike) -> np.ndarray:
    """(…, 3) ``vectors`` rotated by the quaternions x, y, z, w ``quat`` (…, 4), broadcast together."""
    return np.einsum("...ij,...j->...i", quat_to_matrix(quat), np.asarray(vectors, dtype=float))


def yaw_pitch_to_matrix_last(yaw: npt.ArrayLike, pitch: npt.ArrayLike | None = None) -> np.ndarray:
    """(3, 3, N) rotations Rz(yaw)·Ry(pitch) of (N,) angles [rad] (pitch None: 0), samples last."""
    yaw = np.asarray(yaw, dtype=float)
    cy, sy = np.cos(yaw), np.sin(yaw)
    out = np.zeros((3, 3) + yaw.shape)
    if pitch is None:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1], out[2, 2] = cy, -sy, sy, cy, 1.0
        return out
    pitch = np.asarray(pitch, dtype=float)
    cp, sp = np.cos(pitch), np.sin(pitch)
    out[0, 0], out[0, 1], out[0, 2] = cy * cp, -sy, cy * sp
    out[1, 0], out[1, 1], out[1, 2] = sy * cp, cy, sy * sp
    out[2, 0], out[2, 2] = -sp, cp
    return out


def matrix_last_to_quat(matrix: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions of (3, 3, N) rotations, samples last (as :func:`matrix_to_quat`)."""
    return np.stack(_shepperd(lambda i, j: matrix[i, j]), axis=-1)
