"""Convex polygons in the ground plane: the one convex hull, signed distances, sole rectangles.

Every support polygon of hwpg (the QP's constraints, the validation's ZMP check, the top-view
figure, the 3-D page) is the hull of this module, with its one tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: decimals a hull's input points are rounded to: points closer than 1e-15 m are one vertex
HULL_DECIMALS = 15
#: [m²] a turn whose cross product is at most this is no turn (the middle point is dropped)
HULL_TOLERANCE = 1e-15
#: points per chunk of :meth:`PolygonSet.distances`
CHUNK = 16384


def convex_hull(points: np.ndarray) -> np.ndarray:
    """(m, 2) counter-clockwise convex hull [m] of (k, 2) points [m], collinear points dropped.

    Andrew's monotone chain on the points rounded to :data:`HULL_DECIMALS` (duplicates merged);
    a turn within :data:`HULL_TOLERANCE` counts as straight. All points on one line give the
    segment's two ends, one point gives itself, none gives an empty (0, 2) array.
    """
    # a handful of points: plain float tuples are several times faster than numpy rows here
    pts = list(dict.fromkeys(sorted(map(tuple, np.round(np.asarray(points, dtype=float).reshape(-1, 2),
                                                         HULL_DECIMALS)))))
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)
    lower = _chain(pts)
    upper = _chain(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _chain(pts: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
    """One half of the monotone chain: the points of ``pts`` that make only left turns."""
    out: list[tuple[float, ...]] = []
    for p in pts:
        while len(out) >= 2 and _cross(out[-2], out[-1], p) <= HULL_TOLERANCE:
            out.pop()
        out.append(p)
    return out


def _cross(o: tuple[float, ...], a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """z of (a - o) × (b - o) [m²]: > 0 for a left turn."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def signed_distance(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n,) signed distance [m] of (n, 2) points [m] to a convex polygon: > 0 inside, < 0 outside.

    Inside, the distance to the nearest edge line; outside, the Euclidean distance to
    the polygon (to an edge or a corner), negated. ``polygon`` is counter-clockwise
    (:func:`convex_hull`); a degenerate one (segment, point) has no inside.
    """
    V = np.asarray(polygon, dtype=float)
    P = np.asarray(points, dtype=float)
    if V.shape[0] >= 3:
        return PolygonSet.of([V]).distances(np.zeros(P.shape[0], dtype=np.intp), P)
    if V.shape[0] == 1:
        return -np.linalg.norm(P - V[0], axis=1)
    E = V[1] - V[0]  # a segment: the distance to it
    t = np.clip(((P - V[0]) @ E) / (E @ E), 0.0, 1.0)
    return -np.linalg.norm(P - V[0] - t[:, None] * E[None], axis=1)


@dataclass(frozen=True, eq=False)
class PolygonSet:
    """Counter-clockwise convex polygons (of three vertices or more) padded to the largest by
    repeating a polygon's first edge (a repeated edge leaves every min and max unchanged):
    (H, M, 2) edge starts ``start`` and vectors ``edge`` [m], (H, M) lengths [m], (H, M, 2)
    outward unit normals. :meth:`distances` is :func:`signed_distance` for many points, each
    to its own polygon."""

    start: np.ndarray
    edge: np.ndarray
    length: np.ndarray
    normal: np.ndarray

    @classmethod
    def of(cls, hulls: list[np.ndarray]) -> PolygonSet:
        m = max(h.shape[0] for h in hulls)
        V, W = np.empty((len(hulls), m, 2)), np.empty((len(hulls), m, 2))
        for i, h in enumerate(hulls):
            k = h.shape[0]
            V[i, :k], W[i, :k] = h, h[(np.arange(k) + 1) % k]  # the next vertex (np.roll's order, cheaper)
            V[i, k:], W[i, k:] = V[i, 0], W[i, 0]
        E = W - V
        L = np.sqrt(E[..., 0] * E[..., 0] + E[..., 1] * E[..., 1])
        return cls(V, E, L, np.stack([E[..., 1] / L, -E[..., 0] / L], axis=-1))

    def distances(self, which: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(n,) signed distance [m] of each point (n, 2) [m] to its polygon ``which`` (n,): > 0 inside;
        vectorised over the points, in chunks of :data:`CHUNK` (bounded temporaries on long walks)."""
        out = np.empty(points.shape[0])
        for a in range(0, points.shape[0], CHUNK):
            c = slice(a, min(a + CHUNK, points.shape[0]))
            w = which[c]
            D = points[c, None, :] - self.start[w]  # (n, M, 2)
            nrm = self.normal[w]
            s = (D[..., 0] * nrm[..., 0] + D[..., 1] * nrm[..., 1]).max(axis=1)  # <= 0 inside
            out[c] = -s
            far = np.flatnonzero(s > 0.0)  # outside: the distance to the nearest edge or corner
            if far.size:
                D, E, L = D[far], self.edge[w[far]], self.length[w[far]]
                t = np.clip((D[..., 0] * E[..., 0] + D[..., 1] * E[..., 1]) / (L * L), 0.0, 1.0)
                gx, gy = D[..., 0] - t * E[..., 0], D[..., 1] - t * E[..., 1]
                out[c][far] = -np.sqrt(gx * gx + gy * gy).min(axis=1)
        return out


def rectangle_corners(xmin: float, xmax: float, ymin: float, ymax: float) -> np.ndarray:
    """(4, 3) corners of the sole rectangle in the sole frame, counter-clockwise, z = 0 [m]."""
    return np.array([[xmin, ymin, 0.0], [xmax, ymin, 0.0], [xmax, ymax, 0.0], [xmin, ymax, 0.0]])


def world_corners(position: np.ndarray, rotation: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(N, C, 3) corners (C, 3) [m] placed by (N, 3) positions [m] and (N, 3, 3) rotations.

    Corner by corner, column by column: five times faster than ``einsum`` on long walks, and
    the same sums in the same order (bit-identical to it for corners with z = 0, as soles')."""
    out = np.empty((position.shape[0], corners.shape[0], 3))
    for c, (x, y, z) in enumerate(np.asarray(corners, dtype=float).tolist()):
        s = rotation[:, :, 0] * x
        s += rotation[:, :, 1] * y
        s += rotation[:, :, 2] * z
        s += position
        out[:, c, :] = s
    return out


def placed_rectangle(x: float, y: float, yaw: float, rect: tuple[float, float, float, float]) -> np.ndarray:
    """(4, 2) corners [m] of ``rect`` (xmin, xmax, ymin, ymax in its own frame) turned by ``yaw``
    [rad] and moved to (x, y) [m], counter-clockwise."""
    x0, x1, y0, y1 = rect
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, -s], [s, c]]).T + np.array([x, y])
