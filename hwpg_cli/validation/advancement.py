r"""Conservative advancement: the pair distances a self-collision check must measure, and no others.

Two lower bounds of the distance :math:`d_j` of a pair of collision geometries A (on
joint a) and B (on joint b) at a sample :math:`j`, both exact from the sampled
configurations (no velocity estimate, no step-size assumption):

- **bounding spheres**: :math:`d_j \ge |c_A - c_B| - r_A - r_B`, at every sample, one numpy
  expression for all pairs; it rules out the pairs that stay apart;
- **a separating axis kept from the last measurement**: for any unit vector :math:`n` (in
  joint a's frame, where A is still), :math:`d_j \ge \min_{x \in B_j} n \cdot x - \max_{y \in A}
  n \cdot y`, computed with the geometries' support functions (hull vertices, box corners,
  cylinder discs). With :math:`n` the direction between the nearest points GJK found at
  sample :math:`k`, the bound equals :math:`d_k` there and stays close while the pair moves
  little along :math:`n`: legs swinging past each other keep their lateral gap.

With the level :math:`\tau` the larger of the collision threshold and the closest distance
measured so far (never below 0), a pair is measured at a sample only where both bounds
are :math:`\le \tau`. Every sample where a pair is at :math:`\tau` or closer is therefore
measured: the same collisions, the same minimum and the same time of the minimum as
measuring every pair at every sample (``--collision-stride 1``; tests/test_collision_advancement.py).

The bounds are numpy expressions over chunks of samples; only the measurements (one GJK
call each) run in Python, in time order, one forward kinematics per measured sample.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from hwpg_cli.dynamics.batched import Frames, chunks, placements, rotate_back, rotate_fixed
from hwpg_cli.dynamics.tree import KinematicTree, frozen

#: what a separating-axis bound must exceed the level by to skip a sample [m]: rounding and
#: GJK's tolerance (1e-6 m) on the measured distance the level comes from
SLACK = 1e-5
#: samples per chunk of the vectorised bounds
CHUNK = 8192
#: a separating-axis bound evaluates the support function exactly every ANCHOR samples
ANCHOR = 8
#: samples of the first window of a separating-axis bound (then 4 times longer each)
WINDOW = 256


@dataclass(frozen=True, eq=False)
class Support:
    """A convex geometry's support function in its joint's frame:
    ``h(m) = max_v v·m + sphere·|m| + disc·|m − (m·axis) axis|`` (vertices (V,3) [m])."""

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
    """

    pairs: np.ndarray
    joint: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    support: tuple[Support, ...]

    def welded(self, welds: dict[int, tuple[int, np.ndarray, np.ndarray]]) -> PairGeometry:
        """The geometry with every geometry of a welded joint moved to the kept ancestor's frame."""
        joint, centre, support = self.joint.copy(), self.centre.copy(), list(self.support)
        for g, j in enumerate(self.joint.tolist()):
            if j in welds:
                joint[g], R, p = welds[j]
                centre[g] = R @ centre[g] + p
                s = support[g]
                support[g] = Support(s.vertices @ R.T + p, s.sphere, s.disc, R @ s.axis, s.centred @ R.T, s.lipschitz)
        return PairGeometry(self.pairs, joint, centre, self.radius, tuple(support))


@dataclass
class Measurements:
    """What the advancement measured: per sample the smallest measured distance and its pair,
    and a lower bound of the smallest distance of all pairs (equal to ``best`` where that is
    the exact smallest distance) [m]."""

    best: np.ndarray
    which: np.ndarray
    bound: np.ndarray
    count: int = 0
    samples: int = 0
    level: float = np.inf
    per_pair: dict[int, int] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class _PairChunk:
    """A close pair over a chunk: its sphere bound (N,), the samples that bound cannot rule
    out, and the world placements of joints a and b ((3,3,N), (3,N); views, not copies)."""

    sphere: np.ndarray
    near: np.ndarray
    Ra: np.ndarray
    pa: np.ndarray
    Rb: np.ndarray
    pb: np.ndarray


def chunk_bounds(geo: PairGeometry, frames: Frames, level: float) -> tuple[dict[int, _PairChunk], float]:
    """The pairs whose bounding spheres come within ``level`` in a chunk, with what their
    separating-axis bounds need, and a lower bound of the other pairs' distances over the
    chunk [m] (above ``level``).

    The pairs are first screened every ``ANCHOR`` samples, the bound lowered by how far the
    two centres can move in between (their largest step in the chunk), then the candidates
    get the bound at every sample.
    """
    centres = np.stack([rotate_fixed(frames.rotation[int(j)], c) + frames.translation[int(j)]
                        for j, c in zip(geo.joint, geo.centre)], axis=1)  # (3, G, N)
    step = np.sqrt((np.diff(centres, axis=2) ** 2).sum(axis=0)).max(axis=1) if centres.shape[2] > 1 else \
        np.zeros(centres.shape[1])
    a, b = geo.pairs[:, 0], geo.pairs[:, 1]
    reach = geo.radius[a] + geo.radius[b]
    coarse = _sphere(centres[:, :, ::ANCHOR], a, b, reach).min(axis=1) - (ANCHOR - 1) * (step[a] + step[b])
    cand = np.flatnonzero(coarse <= level)
    others = np.delete(coarse, cand)
    spheres = _sphere(centres, a[cand], b[cand], reach[cand])
    R, p = frames.rotation, frames.translation
    out: dict[int, _PairChunk] = {}
    for i, sphere in zip(cand.tolist(), spheres):
        ja, jb = int(geo.joint[a[i]]), int(geo.joint[b[i]])
        out[i] = _PairChunk(sphere, np.flatnonzero(sphere <= level), R[ja], p[ja], R[jb], p[jb])
    return out, float(others.min()) if others.size else np.inf


def _sphere(centres: np.ndarray, a: np.ndarray, b: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """|c_a − c_b| − r_a − r_b of the pairs (a, b) at every sample of centres (3, G, N) → (P, N)."""
    dx, dy, dz = (x[a] - x[b] for x in centres)
    return np.sqrt(dx * dx + dy * dy + dz * dz) - reach[:, None]


def separation(geo: PairGeometry, pair: int, pc: _PairChunk, n: np.ndarray, j0: int, tau: float
               ) -> tuple[int, np.ndarray]:
    """The first sample from j0 on where the separating-axis bound along ``n`` (joint a's frame,
    unit) may be within τ (the chunk's length if none), and lower bounds of the pair's
    distance at the samples before it [m] (each above τ).

    The bound at sample j is ``−h_B(m_j) + n·t_j − h_A(n)`` with ``m_j = −R_jᵀ n`` (B's support
    along −n in joint b's frame). It is evaluated in windows of growing length from j0 (a
    pair is measured again a step later, not a chunk later): B's support is evaluated exactly
    at a window's first sample and bounded in the window by its Lipschitz constant
    (|h(m) − h(m')| ≤ L |m − m'| about the bounding sphere's centre); the samples that bound
    flags are evaluated more closely (:func:`_first_within`).
    """
    size = pc.sphere.shape[0]
    gb = int(geo.pairs[pair, 1])
    sb, c = geo.support[gb], geo.centre[gb]
    h_a = float(geo.support[int(geo.pairs[pair, 0])].along(n[:, None])[0])
    parts: list[np.ndarray] = []
    i0, width = j0, WINDOW
    while i0 < size:
        i1 = min(size, i0 + width)
        nw = rotate_fixed(pc.Ra[:, :, i0:i1], n)  # the axis in the world
        m = -rotate_back(pc.Rb[:, :, i0:i1], nw)  # −n in joint b's frame
        rest = (nw * (pc.pb[:, i0:i1] - pc.pa[:, i0:i1])).sum(axis=0) - h_a - c @ m  # the bound without −h_u(m)
        h0 = float(sb.centred_along(m[:, :1])[0])
        lower = rest - h0 - sb.lipschitz * np.sqrt(((m - m[:, :1]) ** 2).sum(axis=0))
        first = np.flatnonzero(lower <= tau + SLACK)
        i, w = (int(first[0]), 64) if first.size else (rest.shape[0], 0)
        hit: int | None = None
        while i < rest.shape[0] and hit is None:
            hit = _first_within(sb, m[:, i:i + w], rest[i:i + w], tau)
            hit, i, w = (None if hit is None else i + hit), i + w, min(4 * w, 256)
        # the samples cleared after a flag were cleared by a closer bound above τ + SLACK
        parts.append(np.maximum(lower[:hit], tau + SLACK) if first.size else lower)
        if hit is not None:
            return i0 + hit, np.concatenate(parts)
        i0, width = i1, 4 * width
    return size, np.concatenate(parts) if parts else np.zeros(0)


def _first_within(sb: Support, m: np.ndarray, rest: np.ndarray, tau: float) -> int | None:
    """The first sample of a window where ``rest − h_u(m)`` may be within τ (None if none).

    Only the vertices that can be extreme for the window's directions enter: a centred vertex
    u is extreme for m only if u·m₀ ≥ max u'·m₀ − 2 r |m − m₀| (r: the largest |u|).
    """
    m0 = m[:, 0]
    um0 = sb.centred @ m0
    eps = float(np.sqrt(((m - m0[:, None]) ** 2).sum(axis=0)).max())
    keep = um0 >= um0.max() - 2.0 * (sb.lipschitz - sb.sphere - sb.disc) * eps - 1e-12
    sb = Support(sb.vertices[keep], sb.sphere, sb.disc, sb.axis, sb.centred[keep], sb.lipschitz)
    anchor = np.arange(0, m.shape[1], ANCHOR)
    h_anchor = sb.centred_along(m[:, anchor])
    near_anchor = np.minimum(np.arange(m.shape[1]) // ANCHOR, anchor.shape[0] - 1)
    gap = np.sqrt(((m - m[:, anchor[near_anchor]]) ** 2).sum(axis=0))
    flagged = np.flatnonzero(rest - h_anchor[near_anchor] - sb.lipschitz * gap <= tau + SLACK)
    for start in range(0, flagged.shape[0], 64):
        idx = flagged[start:start + 64]
        hit = np.flatnonzero(rest[idx] - sb.centred_along(m[:, idx]) <= tau + SLACK)
        if hit.size:
            return int(idx[hit[0]])
    return None


def advance(tree: KinematicTree, geo: PairGeometry, q: np.ndarray, measure, level: float, threshold: float
            ) -> Measurements:
    """Measure the pair distances conservative advancement cannot rule out.

    Args:
        tree: the model's kinematic tree; q: (N, nq) configurations.
        measure: ``measure(k, pair_ids) → (distances (P,) [m], unit directions (P, 3) from the
            first geometry's nearest point to the second's, world frame)`` at sample k.
        level: an upper bound of the smallest distance over the walk (measured beforehand) [m].
        threshold: the collision threshold [m].
    """
    n = q.shape[0]
    out = Measurements(np.full(n, np.inf), np.zeros(n, dtype=int), np.full(n, np.inf))
    tau = max(threshold, level, 0.0)
    tree = frozen(tree, q)  # forward kinematics of the joints that move only
    geo = geo.welded(tree.welds)
    measured_at: set[int] = set()
    axes: dict[int, np.ndarray] = {}  # pair → separating axis (joint a's frame) of its last measurement
    for s in chunks(n, CHUNK):
        frames = placements(tree, np.ascontiguousarray(q[s].T))
        bounds, floor = chunk_bounds(geo, frames, tau)
        lower = {p: pc.sphere.copy() for p, pc in bounds.items()}  # each pair's lower bound [m]
        tau = _advance_chunk(geo, bounds, lower, s.start, measure, out, (tau, threshold), measured_at, axes)
        out.bound[s] = np.minimum.reduce([np.full(s.stop - s.start, floor), *lower.values()])
    out.level, out.samples = tau, len(measured_at)
    return out


def _next(pc: _PairChunk, reach: int) -> int | None:
    """The first sample from ``reach`` on that the sphere bound does not rule out."""
    i = int(np.searchsorted(pc.near, reach, side="left"))
    return int(pc.near[i]) if i < pc.near.size else None


def _separated(geo: PairGeometry, p: int, pc: _PairChunk, axis: np.ndarray, j0: int, tau: float,
               lower: np.ndarray) -> int:
    """:func:`separation` from j0, its bounds raising the pair's ``lower`` (a chunk's buffer)."""
    reach, bound = separation(geo, p, pc, axis, j0, tau)
    np.maximum(lower[j0:reach], bound, out=lower[j0:reach])
    return reach


def _advance_chunk(geo: PairGeometry, bounds: dict[int, _PairChunk], lower: dict[int, np.ndarray], start: int,
                   measure, out: Measurements, levels: tuple[float, float], measured_at: set[int],
                   axes: dict[int, np.ndarray]) -> float:
    # pc.near: the samples a pair's sphere bound cannot rule out at the chunk's level; τ only
    # decreases, so they include every sample it cannot rule out later in the chunk
    tau, threshold = levels
    heap = []
    for p, pc in bounds.items():
        j = _next(pc, _separated(geo, p, pc, axes[p], 0, tau, lower[p]) if p in axes else 0)
        if j is not None:
            heap.append((j, p))
    heapq.heapify(heap)
    while heap:
        k = heap[0][0]
        due = []
        while heap and heap[0][0] == k:
            due.append(heapq.heappop(heap)[1])
        d, direction = measure(start + k, due)
        measured_at.add(start + k)
        out.count += len(due)
        i = int(np.argmin(d))
        if d[i] < out.best[start + k]:
            out.best[start + k], out.which[start + k] = d[i], due[i]
        tau = max(threshold, min(tau, float(d[i])), 0.0)
        for p, dist, nw in zip(due, d.tolist(), direction):
            out.per_pair[p] = out.per_pair.get(p, 0) + 1
            pc = bounds[p]
            lower[p][k] = dist  # measured: exact
            # separated (beyond the level): skip while the axis keeps the pair apart
            if dist <= tau + SLACK:
                axes.pop(p, None)
                reach = k + 1
            else:
                axes[p] = pc.Ra[:, :, k].T @ nw
                reach = _separated(geo, p, pc, axes[p], k + 1, tau, lower[p])
            j = _next(pc, reach)
            if j is not None:
                heapq.heappush(heap, (j, p))
    return tau
