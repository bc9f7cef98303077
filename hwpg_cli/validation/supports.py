r"""Support functions of the legs' collision geometries, for the separating-axis bounds.

A convex geometry's support function in its joint's frame,
:math:`h(m) = \max_v v \cdot m + \rho |m| + \delta |m - (m \cdot a) a|` (vertices v, a sphere
of radius :math:`\rho` and a disc of radius :math:`\delta` about the axis a swept over them),
bounds every point of it along m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Support:
    """A convex geometry's support function in its joint's frame (vertices (V,3) [m]).

    Attributes:
        centred: the vertices about the bounding sphere's centre [m].
        sphere, disc: radii swept over the vertices [m].
        axis: the disc's axis (unit).
        lipschitz: |h(m) − h(m')| ≤ lipschitz·|m − m'| for the centred support [m].
    """

    vertices: np.ndarray
    sphere: float
    disc: float
    axis: np.ndarray
    centred: np.ndarray
    lipschitz: float

    def along(self, m: np.ndarray) -> np.ndarray:
        """h at the directions m (3, W) → (W,)."""
        return self._support(self.vertices, m)

    def centred_along(self, m: np.ndarray) -> np.ndarray:
        """h about the bounding sphere's centre c, h(m) − m·c, at the directions m (3, W) → (W,)."""
        return self._support(self.centred, m)

    def _support(self, vertices: np.ndarray, m: np.ndarray) -> np.ndarray:
        h = (vertices @ m).max(axis=0)
        if self.sphere:
            h = h + self.sphere * np.linalg.norm(m, axis=0)
        if self.disc:
            h = h + self.disc * np.linalg.norm(m - np.outer(self.axis, self.axis @ m), axis=0)
        return h

    def moved(self, R: np.ndarray, p: np.ndarray) -> Support:
        """The same geometry in a frame where its joint's frame is at (R, p [m])."""
        return Support(self.vertices @ R.T + p, self.sphere, self.disc, R @ self.axis, self.centred @ R.T,
                       self.lipschitz)

    def extent(self) -> float:
        """The largest distance of a point of the geometry from its joint's origin [m]."""
        return float(np.sqrt((self.vertices**2).sum(axis=1)).max()) + self.sphere + self.disc


def support_of(obj) -> Support:
    """The support function of a pinocchio GeometryObject in its parent joint's frame.

    Hull vertices for a convex mesh, corners for a box, the axis segment with a disc for a
    cylinder or a sphere for a capsule and a sphere; any other shape by its bounding sphere.
    """
    g, M = obj.geometry, obj.placement
    kind = type(g).__name__
    z, r_sphere, r_disc = np.array([0.0, 0.0, 1.0]), 0.0, 0.0
    if kind == "Convex":
        pts = np.asarray(g.points(), dtype=float)
    elif kind == "Box":
        pts = np.array([[x, y, w] for x in (-1, 1) for y in (-1, 1) for w in (-1, 1)]) * np.asarray(g.halfSide)
    elif kind in ("Cylinder", "Capsule"):
        pts = np.array([[0.0, 0.0, -g.halfLength], [0.0, 0.0, g.halfLength]])
        r_sphere, r_disc = (0.0, g.radius) if kind == "Cylinder" else (g.radius, 0.0)
    elif kind == "Sphere":
        pts, r_sphere = np.zeros((1, 3)), float(g.radius)
    else:
        g.computeLocalAABB()
        pts, r_sphere = np.asarray(g.aabb_center, dtype=float)[None, :], float(g.aabb_radius)
    R, p = np.asarray(M.rotation), np.asarray(M.translation)
    g.computeLocalAABB()
    vertices = pts @ R.T + p
    centred = vertices - M.act(np.asarray(g.aabb_center, dtype=float))  # about the bounding sphere's centre
    spread = float(np.sqrt((centred**2).sum(axis=1)).max())
    return Support(vertices, r_sphere, r_disc, R @ z, centred, spread + r_sphere + r_disc)


@dataclass(frozen=True, eq=False)
class PairGeometry:
    """The pairs of a collision model as arrays.

    Attributes:
        pairs: (P, 2) geometry indices.
        joint: (G,) parent joint of every geometry.
        centre: (G, 3) bounding-sphere centre in the parent joint's frame [m].
        radius: (G,) bounding-sphere radius [m].
        support: (G,) support functions in the parent joint's frame.
        extent: (G,) the largest distance of a point of a geometry from its joint's origin [m].
    """

    pairs: np.ndarray
    joint: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    support: tuple[Support, ...]
    extent: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "extent", np.array([s.extent() for s in self.support]))

    def welded(self, welds: dict[int, tuple[int, np.ndarray, np.ndarray]]) -> PairGeometry:
        """The geometry with every geometry of a welded joint moved to the kept ancestor's frame."""
        joint, centre, support = self.joint.copy(), self.centre.copy(), list(self.support)
        for g, j in enumerate(self.joint.tolist()):
            if j in welds:
                joint[g], R, p = welds[j]
                centre[g] = R @ centre[g] + p
                support[g] = support[g].moved(R, p)
        return PairGeometry(self.pairs, joint, centre, self.radius, tuple(support))
