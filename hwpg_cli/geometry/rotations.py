"""Rotations, all through scipy's ``Rotation``: quaternions (x, y, z, w), matrices, roll-pitch-yaw.

Roll-pitch-yaw is URDF's (and hrpsys's) convention: R = Rz(yaw)·Ry(pitch)·Rx(roll). Every
function takes a stack of any leading shape (…, 4), (…, 3, 3) or (…, 3) and returns the same
leading shape. scipy.spatial is imported on the first call only: ``--help`` and most readers never
rotate anything, but every plan and replay does, and pays 0.12-0.37 s of CPU once per process for
it (scipy.spatial's ``__init__`` also imports scipy.sparse and the k-d tree; measured at load 1-2).

The ``*_last`` functions are batched fast paths for hot loops over samples: rotations written
out in closed form, samples last ((3, 3, N), the layout of :mod:`hwpg_cli.dynamics.batched`),
equal to scipy's to rounding (a test); through scipy a yaw costs 0.5 µs a sample.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

#: the extrinsic axes of roll-pitch-yaw for scipy: x first, then y, then z (fixed axes)
RPY = "xyz"
#: above this many angle triples, scipy's vectorised from_euler is the cheaper one
_VECTORISED = 64


def _rotations(kind: str, values: npt.ArrayLike, width: tuple[int, ...]) -> tuple[Rotation, tuple[int, ...]]:
    """scipy rotations of a stack of ``kind`` ("quat", "matrix", "rpy") and the stack's leading shape."""
    from scipy.spatial.transform import Rotation

    a = np.asarray(values, dtype=float)
    lead = a.shape[: a.ndim - len(width)]
    flat = a.reshape((-1,) + width)
    if kind == "quat":
        return Rotation.from_quat(flat), lead
    if kind == "matrix":  # hwpg's matrices are rotations (products of rotations): no re-orthogonalisation,
        return Rotation.from_matrix(flat, assume_valid=True), lead  # which costs 2 µs a matrix and changes no bit
    # scipy's compiled from_euler loops over the samples (1.3 µs each: 16 ms for a 60 s walk, ten
    # times a plan); a stack of three axes takes its vectorised numpy path, the same bit for bit
    return Rotation.from_euler(RPY, flat[None] if flat.shape[0] > _VECTORISED else flat), lead


def quat_to_matrix(quat: npt.ArrayLike) -> np.ndarray:
    """(…, 3, 3) rotation matrices of (…, 4) quaternions x, y, z, w (normalised first)."""
    r, lead = _rotations("quat", quat, (4,))
    return r.as_matrix().reshape(lead + (3, 3))


def matrix_to_quat(matrix: npt.ArrayLike) -> np.ndarray:
    """(…, 4) quaternions x, y, z, w with w >= 0 of (…, 3, 3) rotation matrices (orthonormal, det 1:
    they are taken as they are, not re-orthogonalised)."""
    r, lead = _rotations("matrix", matrix, (3, 3))
    return r.as_quat(canonical=True).reshape(lead + (4,))


def rpy_to_matrix(rpy: npt.ArrayLike) -> np.ndarray:
    """(…, 3, 3) rotation matrices of (…, 3) roll, pitch, yaw [rad]."""
    r, lead = _rotations("rpy", rpy, (3,))
    return r.as_matrix().reshape(lead + (3, 3))


def rpy_to_quat(rpy: npt.ArrayLike) -> np.ndarray:
    """(…, 4) quaternions x, y, z, w of (…, 3) roll, pitch, yaw [rad]: q_z(yaw)·q_y(pitch)·q_x(roll).

    The sign is the product's (w < 0 for |yaw| > π), as a continuous yaw gives continuous quaternions.
    """
    r, lead = _rotations("rpy", rpy, (3,))
    return r.as_quat().reshape(lead + (4,))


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
    """(N, 4) quaternions x, y, z, w of R = Rz(yaw)·Ry(pitch) for (N,) angles [rad]."""
    zeros = np.zeros_like(np.asarray(yaw, dtype=float))
    return rpy_to_quat(np.stack(np.broadcast_arrays(zeros, pitch, yaw), axis=-1))


def yaw_pitch_to_matrix(yaw: npt.ArrayLike, pitch: npt.ArrayLike) -> np.ndarray:
    """(N, 3, 3) rotation matrices R = Rz(yaw)·Ry(pitch) of (N,) angles [rad]."""
    zeros = np.zeros_like(np.asarray(yaw, dtype=float))
    return rpy_to_matrix(np.stack(np.broadcast_arrays(zeros, pitch, yaw), axis=-1))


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
    return matrix_to_quat(np.moveaxis(matrix, -1, 0))
