r"""The support polygons of a walk, sample by sample, as linear inequalities on the ZMP.

In single support the polygon is the support sole's rectangle (robot file
``[sole]``, in the sole frame) shrunk by the margins and turned with the
foot's yaw; in double support it is the convex hull of both shrunk soles.
``:setpbwconstraint XY mx my`` gives the *total* margins: 0.07 keeps the ZMP
3.5 cm inside the front and the back edges of the sole.

Each polygon is kept three ways:

- its vertices, counter-clockwise (drawn by ``hwpg plot``, stored in ``/pbw/polygons``);
- its half-planes :math:`n_i \cdot p \le b_i` with unit outward normals;
- its bounding box, with a flag saying whether the box *is* the polygon (a
  rectangle of a foot that is not turned, or two such soles side by side).

The hull of two soles with the same yaw is the Minkowski sum of one sole with
the segment joining them: the sole's own edges plus two edges parallel to
that segment. In the sole's frame it is the bounding box intersected with one
slab; with both feet unturned (a straight walk) the QP is separable in x and y
except for that slab, which is what :mod:`hwpg_cli.com.pbw.receding_daqp` exploits.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hwpg_cli.errors import PlanRejected
from hwpg_cli.geometry.polygons import convex_hull, placed_rectangle
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import Pose2D, StepPlan, side_name
from hwpg_cli.steps.timeline import Timeline

#: normals closer than this (rad) to an axis, or to each other, are the same direction
ANGLE_TOL = 1e-9


@dataclass(frozen=True)
class Phase:
    """Where in the walk a polygon applies (for messages and the file).

    Attributes:
        kind: ``"double"`` or ``"single"``.
        step: the script's step number of the swing (1 = the first swing; 0 for the
            initial standing, ``len(steps) + 1`` for the final standing).
        text: a human description, e.g. ``"single support on the right foot (step 3: the left foot swings)"``.
    """

    kind: str
    step: int
    text: str


@dataclass(frozen=True, eq=False)
class Polygon:
    """One support polygon.

    Attributes:
        vertices: (m, 2) counter-clockwise [m], world.
        normals: (m, 2) unit outward normals of the edges (edge i from vertex i to i+1).
        offsets: (m,) so that the polygon is ``normals @ p <= offsets``.
        box: (xmin, xmax, ymin, ymax) bounding box [m].
        is_box: True when the polygon equals its bounding box.
        phase: where in the walk it applies.
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    box: tuple[float, float, float, float]
    is_box: bool
    phase: Phase

    def violation(self, p: np.ndarray) -> np.ndarray:
        """Largest ``n·p − b`` over the edges for points (k, 2): > 0 outside [m]."""
        return (np.atleast_2d(p) @ self.normals.T - self.offsets).max(axis=1)


@dataclass(frozen=True, eq=False)
class SupportPolygons:
    """The polygons of a walk and which one holds at each timeline sample.

    Attributes:
        polygons: the distinct polygons in the order of the walk.
        index: (samples,) polygon index of each timeline sample (sample k is at
            time (k+1)·T, like output row k).
        period: the control period T [s].
    """

    polygons: tuple[Polygon, ...]
    index: np.ndarray
    period: float

    def shifted(self, start: int) -> SupportPolygons:
        """The same polygons for the samples from ``start`` on (sample ``start`` becomes sample 0)."""
        return SupportPolygons(self.polygons, self.index[start:], self.period) if start else self

    def extended(self, samples: int) -> np.ndarray:
        """Polygon index for ``samples`` samples: past the timeline the last polygon holds."""
        idx = self.index
        if samples <= idx.shape[0]:
            return idx[:samples]
        return np.concatenate((idx, np.full(samples - idx.shape[0], idx[-1])))

    def boxes(self, samples: int) -> np.ndarray:
        """(samples, 4) bounding boxes xmin, xmax, ymin, ymax per sample."""
        table = np.array([p.box for p in self.polygons])
        return table[self.extended(samples)]

    @property
    def all_boxes(self) -> bool:
        return all(p.is_box for p in self.polygons)

    def violation(self, zmp: np.ndarray, start: int = 0) -> np.ndarray:
        """Per sample, how far (m) the ZMP (k, 2) of samples start, start+1, … is outside its polygon."""
        idx = self.extended(start + zmp.shape[0])[start:]
        normals, offsets = self._edges
        n, b = normals[idx], offsets[idx]  # (k, E, 2), (k, E); padding edges: offset +inf
        return (n[:, :, 0] * zmp[:, :1] + n[:, :, 1] * zmp[:, 1:] - b).max(axis=1)

    @functools.cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray]:
        """(P, E, 2) every polygon's edge normals and (P, E) offsets, padded with zero normals and +inf offsets."""
        E = max(p.normals.shape[0] for p in self.polygons)
        normals = np.zeros((len(self.polygons), E, 2))
        offsets = np.full((len(self.polygons), E), np.inf)
        for i, p in enumerate(self.polygons):
            normals[i, : p.normals.shape[0]], offsets[i, : p.offsets.shape[0]] = p.normals, p.offsets
        return normals, offsets

    def directions(self) -> np.ndarray:
        """The distinct edge directions that are not axes, as unit normals (d, 2), angle in (0, π)."""
        found: list[float] = []
        for poly in self.polygons:
            if poly.is_box:
                continue
            for n in poly.normals:
                a = _canonical_angle(n)
                if _is_axis(a):
                    continue
                if not any(abs(a - b) < ANGLE_TOL for b in found):
                    found.append(a)
        found.sort()
        return np.array([[math.cos(a), math.sin(a)] for a in found]).reshape(-1, 2)

    def direction_bounds(self, dirs: np.ndarray) -> np.ndarray:
        """(polygons, d, 2) lower/upper bounds of ``dir·p`` per polygon (±inf where the polygon has no such edge)."""
        out = np.empty((len(self.polygons), dirs.shape[0], 2))
        out[:, :, 0], out[:, :, 1] = -np.inf, np.inf
        angles = [_canonical_angle(d) for d in dirs]
        for i, poly in enumerate(self.polygons):
            for n, b in zip(poly.normals, poly.offsets):
                a = _canonical_angle(n)
                if _is_axis(a):
                    continue
                j = next(j for j, c in enumerate(angles) if abs(a - c) < ANGLE_TOL)
                if float(n @ dirs[j]) > 0:  # n = +dir: dir·p <= b
                    out[i, j, 1] = min(out[i, j, 1], b)
                else:  # n = -dir: dir·p >= -b
                    out[i, j, 0] = max(out[i, j, 0], -b)
        return out

    def vertex_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(P, 8, 2) vertices padded with NaN, and (P,) vertex counts."""
        m = max(8, max(p.vertices.shape[0] for p in self.polygons))
        out = np.full((len(self.polygons), m, 2), np.nan)
        counts = np.zeros(len(self.polygons), dtype=np.int32)
        for i, p in enumerate(self.polygons):
            out[i, : p.vertices.shape[0]] = p.vertices
            counts[i] = p.vertices.shape[0]
        return out, counts


def _canonical_angle(n: np.ndarray) -> float:
    """Angle of the line with normal n, in [0, π)."""
    a = math.atan2(float(n[1]), float(n[0])) % math.pi
    return 0.0 if math.pi - a < ANGLE_TOL else a


def _is_axis(a: float) -> bool:
    return a < ANGLE_TOL or abs(a - math.pi / 2) < ANGLE_TOL


def shrunk_sole(sole: SoleSpec, mx: float, my: float) -> tuple[float, float, float, float]:
    """The sole rectangle less the total margins (mx/2 at the front and at the back, my/2 at each side)."""
    return sole.xmin + mx / 2, sole.xmax - mx / 2, sole.ymin + my / 2, sole.ymax - my / 2


def sole_corners(pose: Pose2D, rect: tuple[float, float, float, float]) -> np.ndarray:
    """(4, 2) corners [m] of a sole rectangle placed at ``pose``, counter-clockwise."""
    return placed_rectangle(pose.x, pose.y, pose.yaw, rect)


def make_polygon(vertices: np.ndarray, phase: Phase) -> Polygon:
    # A handful of vertices: plain floats are several times faster than numpy here.
    v = [(float(x), float(y)) for x, y in np.asarray(vertices, dtype=float)]
    normals, offsets = [], []
    for (x0, y0), (x1, y1) in zip(v, v[1:] + v[:1]):
        ex, ey = x1 - x0, y1 - y0
        length = math.hypot(ex, ey)
        nx, ny = ey / length, -ex / length
        # Snap normals within 1e-13 of an axis to the exact axis (rounding noise of a zero yaw).
        if abs(nx) < 1e-13 or abs(ny) < 1e-13:
            nx, ny = float(round(nx)), float(round(ny))
        normals.append((nx, ny))
        offsets.append(nx * x0 + ny * y0)
    xs, ys = [p[0] for p in v], [p[1] for p in v]
    box = (min(xs), max(xs), min(ys), max(ys))
    is_box = all(nx == 0.0 or ny == 0.0 for nx, ny in normals)
    if is_box:  # offsets exactly the box (no rounding between the two descriptions)
        side = {(1.0, 0.0): box[1], (-1.0, 0.0): -box[0], (0.0, 1.0): box[3], (0.0, -1.0): -box[2]}
        offsets = [side[n] for n in normals]
    return Polygon(np.array(v), np.array(normals), np.array(offsets), box, is_box, phase)


def support_polygons(plan: StepPlan, timeline: Timeline, sole: SoleSpec, margins: tuple[float, float]
                     ) -> SupportPolygons:
    """The polygon of every timeline sample of ``plan``.

    Raises:
        PlanRejected: the margins leave no room on the sole (exit 3), with the time
            and the step of the first sample concerned.
    """
    mx, my = margins
    rect = shrunk_sole(sole, mx, my)
    T = timeline.period
    if rect[1] - rect[0] <= 0.0 or rect[3] - rect[2] <= 0.0:
        what = []
        if rect[1] - rect[0] <= 0.0:
            what.append(f"the x margins {mx:g} m take the whole sole length {sole.xmax - sole.xmin:g} m")
        if rect[3] - rect[2] <= 0.0:
            what.append(f"the y margins {my:g} m take the whole sole width {sole.ymax - sole.ymin:g} m")
        raise PlanRejected(f"PBW: no support polygon at t = {T:.3f} s (step 0, initial double support): "
                           f"{' and '.join(what)} (lower :setpbwconstraint XY)")

    def double(a: Pose2D, b: Pose2D, phase: Phase) -> Polygon:
        return make_polygon(convex_hull(np.vstack((sole_corners(a, rect), sole_corners(b, rect)))), phase)

    def single(a: Pose2D, phase: Phase) -> Polygon:
        return make_polygon(sole_corners(a, rect), phase)

    polys: list[Polygon] = []
    index = np.empty(timeline.total, dtype=np.int32)
    steps, swings = plan.steps, timeline.swings
    first = swings[0].ds if swings else timeline.end_move
    polys.append(double(plan.left0, plan.right0, Phase("double", 0, "initial double support (step 0)")))
    index[:first] = 0
    for st, ph in zip(steps, swings):
        n = st.index + 1
        swing, support = side_name(st.side), side_name(-st.side)
        if ph.n_ds:
            polys.append(double(st.support, st.start, Phase(
                "double", n, f"double support before step {n} (the {swing} foot's swing)")))
            index[ph.ds:ph.ss] = len(polys) - 1
        polys.append(single(st.support, Phase(
            "single", n, f"single support on the {support} foot (step {n}: the {swing} foot swings)")))
        index[ph.ss:ph.end] = len(polys) - 1
    last = steps[-1]
    end = swings[-1].end
    polys.append(double(last.support, last.target, Phase(
        "double", len(steps) + 1, f"final double support (after step {len(steps)})")))
    index[end:] = len(polys) - 1
    return SupportPolygons(tuple(polys), index, T)
