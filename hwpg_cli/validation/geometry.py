"""Small vectorised geometry for the checks: quaternions, sole corners, convex polygons."""

from __future__ import annotations

import numpy as np


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) quaternions x, y, z, w (normalised first)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return R


def rectangle_corners(xmin: float, xmax: float, ymin: float, ymax: float) -> np.ndarray:
    """(4, 3) corners of the sole rectangle in the sole frame, counter-clockwise, z = 0 [m]."""
    return np.array([[xmin, ymin, 0.0], [xmax, ymin, 0.0], [xmax, ymax, 0.0], [xmin, ymax, 0.0]])


def world_corners(position: np.ndarray, rotation: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(N, 4, 3) corners placed by (N, 3) positions [m] and (N, 3, 3) rotations."""
    return position[:, None, :] + np.einsum("nij,cj->nci", rotation, corners)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """(m, 2) counter-clockwise convex hull of (k, 2) points (Andrew's monotone chain)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if pts.shape[0] <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def signed_distance(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n,) signed distance [m] of (n, 2) points to a convex polygon: > 0 inside, < 0 outside.

    Inside, the distance to the nearest edge line; outside, the Euclidean distance to
    the polygon (to an edge or a corner), negated. ``polygon`` is counter-clockwise
    (:func:`convex_hull`); a degenerate one (segment, point) has no inside.
    """
    V = np.asarray(polygon, dtype=float)
    P = np.asarray(points, dtype=float)
    if V.shape[0] == 1:
        return -np.linalg.norm(P - V[0], axis=1)
    W = np.roll(V, -1, axis=0)
    E = W - V  # (m, 2) edges
    L = np.linalg.norm(E, axis=1)
    D = P[:, None, :] - V[None, :, :]  # (n, m, 2)
    # point-segment distances
    t = np.clip(np.einsum("nmk,mk->nm", D, E) / (L * L), 0.0, 1.0)
    seg = np.linalg.norm(D - t[..., None] * E[None], axis=2).min(axis=1)
    if V.shape[0] == 2:
        return -seg
    normal = np.column_stack([E[:, 1], -E[:, 0]]) / L[:, None]  # outward for counter-clockwise
    s = np.einsum("nmk,mk->nm", D, normal).max(axis=1)  # <= 0 inside
    return np.where(s <= 0.0, -s, -seg)
