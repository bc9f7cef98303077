r"""Conservative advancement: the pair distances a self-collision check must measure, and no others.

Two lower bounds of the distance :math:`d_j` of a pair of collision geometries A (on
joint a) and B (on joint b) at a sample :math:`j`, both exact from the sampled
configurations (no velocity estimate, no step-size assumption):

- **bounding spheres** (sweep.py): :math:`d_j \ge |c_A - c_B| - r_A - r_B`, at every sample,
  one numpy expression for all pairs; it rules out the pairs that stay apart;
- **a separating axis kept from the last measurement**: for any unit vector :math:`n` (in
  joint a's frame, where A is still), :math:`d_j \ge \min_{x \in B_j} n \cdot x - \max_{y \in A}
  n \cdot y`, computed with the geometries' support functions (supports.py). With :math:`n`
  the direction between the nearest points GJK found at sample :math:`k`, the bound equals
  :math:`d_k` there and stays close while the pair moves little along :math:`n`: legs swinging
  past each other keep their lateral gap.

With the level :math:`\tau` the larger of the collision threshold and the closest distance
measured so far (never below 0), a pair is measured at a sample only where both bounds
are :math:`\le \tau`. Every sample where a pair is at :math:`\tau` or closer is therefore
measured: the same collisions, the same minimum and the same time of the minimum as
measuring every pair at every sample (``--collision-stride 1``; tests/test_collision_advancement.py).

The bounds are numpy expressions over windows of samples; only the measurements (one GJK
call each) run in Python, in time order, one forward kinematics per measured sample.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from hwpg_cli.dynamics.batched import chunks, placements, rotate_back, rotate_fixed
from hwpg_cli.dynamics.tree import KinematicTree, frozen
from hwpg_cli.validation.supports import PairGeometry, Support
from hwpg_cli.validation.sweep import PairChunk, chunk_bounds

#: what a separating-axis bound must exceed the level by to skip a sample [m]: rounding and
#: GJK's tolerance (1e-6 m) on the measured distance the level comes from
SLACK = 1e-5
#: samples per chunk of the vectorised bounds
CHUNK = 16384
#: a flagged stretch of a window gets the exact support every ANCHOR samples
ANCHOR = 8
#: samples per batch of exact supports
EXACT = 64
#: windows of at most this many samples get the exact support at every sample
SHORT = 256
#: supports of more vertices than this are pruned to the vertices a window's directions can reach
PRUNE = 128
#: samples of a pair's first window (then 4 times longer each), and the least
WINDOW, LEAST = 256, 16
#: the most samples between two evaluations of a separating-axis bound far above the level,
#: and the most stretches between them evaluated sample by sample before windows take over
SPARSE, STRETCHES = 64, 8
#: the least spacing worth a sparse pass
SPARSEST = 6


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


def separation(geo: PairGeometry, pair: int, pc: PairChunk, n: np.ndarray, j0: int, tau: float,
               width: int = WINDOW, margin: float | None = None) -> tuple[int, np.ndarray]:
    """The first sample from j0 on where the separating-axis bound along ``n`` (joint a's frame,
    unit) may be within τ (past the last sample the spheres cannot rule out if none), and lower
    bounds of the pair's distance at the samples before it [m] (each above τ).

    The bound at sample j is ``−h_B(m_j) + n·t_j − h_A(n)`` with ``m_j = −R_jᵀ n`` (B's support
    along −n in joint b's frame, t_j b's origin in a's frame). While it is far above τ it is
    evaluated every few samples only (:func:`_sparse`), then in windows of growing length,
    ``width`` samples first (a pair is measured again a step later, not a chunk later), by
    :func:`_window`. ``margin``: how far the bound is above τ at j0, if known [m].
    """
    size = int(pc.near[-1]) + 1
    ga, gb = geo.pairs[pair].tolist()
    sb, c = geo.support[gb], geo.centre[gb]
    h_a = float(geo.support[ga].along(n[:, None])[0])
    i0, first, done = _sparse(sb, pc, n, c, h_a, j0, size, tau, margin)
    if done:
        return i0, first
    parts = [first]
    while i0 < size:
        i1 = min(size, i0 + width)
        m, rest = _rest(pc, n, c, h_a, slice(i0, i1))
        hit, lower = _window(sb, m, rest, tau)
        parts.append(lower)
        if hit is not None:
            return i0 + hit, np.concatenate(parts)
        i0, width = i1, 4 * width
    return size, np.concatenate(parts)


def _rest(pc: PairChunk, n: np.ndarray, c: np.ndarray, h_a: float, at) -> tuple[np.ndarray, np.ndarray]:
    """−n in joint b's frame (3, W) and the bound without −h_B(m) (W,) at the samples ``at``."""
    nw = rotate_fixed(pc.Ra[:, :, at], n)  # the axis in the world
    m = -rotate_back(pc.Rb[:, :, at], nw)
    return m, (nw * (pc.pb[:, at] - pc.pa[:, at])).sum(axis=0) - h_a - c @ m


def _sparse(sb: Support, pc: PairChunk, n: np.ndarray, c: np.ndarray, h_a: float, j0: int, end: int,
            tau: float, margin: float | None) -> tuple[int, np.ndarray, bool]:
    """The bound every few samples and, between them, less how far it can fall from the nearer
    of them (``pc.fall``); the stretches where that is not enough get it at every sample.

    Returns the first sample from j0 where the bound may be within τ (``end`` if none), the
    bounds before it [m], and whether that sample is one (False: only evaluated so far). The
    spacing is what the margin at j0 allows at the pair's largest speed over the span (at most
    ``SPARSE``); none when that is below ``SPARSEST`` samples.
    """
    assert pc.fall is not None
    w = end - j0
    rate = pc.fall.rate()  # the largest fall a sample [m]
    if w <= SHORT or (margin is not None and margin < 2.0 * rate):
        return j0, np.zeros(0), False  # a short span, or a bound that two samples' motion can take to τ
    if margin is None:
        m, rest = _rest(pc, n, c, h_a, slice(j0, j0 + 1))
        margin = float(rest[0] - sb.centred_along(m)[0]) - tau
    # a sample is at most step / 2 from an evaluated one: room for the margin to shrink by a fifth
    step = int(min(1.6 * (margin - SLACK) / rate, SPARSE)) if rate > 0.0 else SPARSE
    if step < SPARSEST:  # hardly sparser than windows, whose Lipschitz bound needs no vertex a sample
        return j0, np.zeros(0), False
    m, rest = _rest(pc, n, c, h_a, slice(j0, end, step))
    at = rest - sb.centred_along(m)  # at j0, j0 + step, …
    fall = pc.fall.since(j0, end)
    up, down = at + fall[::step], np.append((at - fall[::step])[1:], -np.inf)
    lower = np.maximum(np.repeat(up, step)[:w] - fall, np.repeat(down, step)[:w] + fall)
    bad = np.flatnonzero(lower <= tau + SLACK)
    for _ in range(STRETCHES):  # the flagged stretches, sample by sample
        if not bad.size:
            return end, lower, True
        r = int(bad[0])
        r1 = min(w, (r // step + 1) * step)
        m, rest = _rest(pc, n, c, h_a, slice(j0 + r, j0 + r1))
        hit, exact = _window(sb, m, rest, tau)
        if hit is not None:
            return j0 + r + hit, np.concatenate([lower[:r], exact]), True
        np.maximum(lower[r:r1], exact, out=lower[r:r1])
        bad = bad[bad >= r1]
    r = int(bad[0]) if bad.size else w
    return j0 + r, lower[:r], not bad.size


def _window(sb: Support, m: np.ndarray, rest: np.ndarray, tau: float) -> tuple[int | None, np.ndarray]:
    """The first sample of a window where ``rest − h(m)`` may be within τ (None if none), and
    lower bounds of it before that sample (each above τ).

    A short window gets the exact support at every sample. A longer one gets it at its first
    sample and a bound by the Lipschitz constant elsewhere (|h(m) − h(m')| ≤ L |m − m'|); the
    samples that bound flags are evaluated more closely (:func:`_first_within`).
    """
    w = m.shape[1]
    if w <= SHORT:
        lower = rest - _exact(sb, m)
        within = np.flatnonzero(lower <= tau + SLACK)
        return (int(within[0]), lower[:within[0]]) if within.size else (None, lower)
    gap = m - m[:, :1]
    gap *= gap
    lower = rest - float(sb.centred_along(m[:, :1])[0]) - sb.lipschitz * np.sqrt(gap[0] + gap[1] + gap[2])
    first = np.flatnonzero(lower <= tau + SLACK)
    if not first.size:
        return None, lower
    i, size = int(first[0]), EXACT
    while i < w:
        found = _first_within(sb, m[:, i:i + size], rest[i:i + size], tau)
        if found is not None:
            # the samples cleared after a flag were cleared by a closer bound above τ + SLACK
            return i + found, np.maximum(lower[:i + found], tau + SLACK)
        i, size = i + size, min(4 * size, WINDOW)
    return None, np.maximum(lower, tau + SLACK)


def _first_within(sb: Support, m: np.ndarray, rest: np.ndarray, tau: float) -> int | None:
    """The first sample of a window where ``rest − h(m)`` may be within τ (None if none): the
    exact support every ``ANCHOR`` samples, the Lipschitz bound between, the exact support
    where that bound flags."""
    sb = _pruned(sb, m)
    anchor = m[:, ::ANCHOR]
    w = m.shape[1]
    gap = m - np.repeat(anchor, ANCHOR, axis=1)[:, :w]
    gap *= gap
    bound = rest - np.repeat(sb.centred_along(anchor), ANCHOR)[:w] - sb.lipschitz * np.sqrt(gap[0] + gap[1] + gap[2])
    flagged = np.flatnonzero(bound <= tau + SLACK)
    for start in range(0, flagged.shape[0], EXACT):
        idx = flagged[start:start + EXACT]
        hit = np.flatnonzero(rest[idx] - sb.centred_along(m[:, idx]) <= tau + SLACK)
        if hit.size:
            return int(idx[hit[0]])
    return None


def _exact(sb: Support, m: np.ndarray) -> np.ndarray:
    """The support h about B's centre at the directions m (3, W)."""
    return _pruned(sb, m).centred_along(m)


def _pruned(sb: Support, m: np.ndarray) -> Support:
    """The support on the vertices that can be extreme for the directions m (3, W): a centred
    vertex u is extreme for m only if u·m₀ ≥ max u'·m₀ − 2 r |m − m₀| (r: the largest |u|)."""
    if sb.centred.shape[0] <= PRUNE:
        return sb
    m0 = m[:, 0]
    um0 = sb.centred @ m0
    d = m - m0[:, None]
    d *= d
    eps = float(np.sqrt((d[0] + d[1] + d[2]).max()))
    keep = um0 >= um0.max() - 2.0 * (sb.lipschitz - sb.sphere - sb.disc) * eps - 1e-12
    return Support(sb.vertices[keep], sb.sphere, sb.disc, sb.axis, sb.centred[keep], sb.lipschitz)


def advance(tree: KinematicTree, geo: PairGeometry, q: np.ndarray, measure, level: float, threshold: float,
            on_chunk=None) -> Measurements:
    """Measure the pair distances conservative advancement cannot rule out.

    Args:
        tree: the model's kinematic tree; q: (N, nq) configurations.
        measure: ``measure(k, pair_ids) → (distances (P,) [m], unit directions (P, 3) from the
            first geometry's nearest point to the second's, world frame)`` at sample k.
        level: an upper bound of the smallest distance over the walk (measured beforehand) [m].
        threshold: the collision threshold [m].
        on_chunk: ``on_chunk(samples, frames, tree)`` gets each chunk's placements (the frozen tree's).
    """
    n = q.shape[0]
    out = Measurements(np.full(n, np.inf), np.zeros(n, dtype=int), np.full(n, np.inf))
    tau = max(threshold, level, 0.0)
    tree = frozen(tree, q)  # forward kinematics of the joints that move only
    geo = geo.welded(tree.welds)
    state = _State(set(), {}, {})
    for s in chunks(n, CHUNK):
        frames = placements(tree, np.ascontiguousarray(q[s].T))
        if on_chunk is not None:
            on_chunk(s, frames, tree)
        bounds, floor = chunk_bounds(geo, frames, tau)
        lower = {p: pc.sphere.copy() for p, pc in bounds.items()}  # each pair's lower bound [m]
        close = {p: pc for p, pc in bounds.items() if pc.near.size}
        tau = _advance_chunk(geo, close, lower, s.start, measure, out, (tau, threshold), state)
        out.bound[s] = np.minimum.reduce([np.full(s.stop - s.start, floor), *lower.values()])
    out.level, out.samples = tau, len(state.measured_at)
    return out


@dataclass
class _State:
    """What the advancement carries from chunk to chunk: the samples measured, each pair's
    separating axis of its last measurement (joint a's frame), and the length of its last
    skip [samples] (its next first window)."""

    measured_at: set[int]
    axes: dict[int, np.ndarray]
    span: dict[int, int]


def _next(pc: PairChunk, reach: int) -> int | None:
    """The first sample from ``reach`` on that the sphere bound does not rule out."""
    i = int(np.searchsorted(pc.near, reach, side="left"))
    return int(pc.near[i]) if i < pc.near.size else None


def _separated(geo: PairGeometry, p: int, pc: PairChunk, j0: int, tau: float, lower: np.ndarray,
               state: _State, margin: float | None = None) -> int:
    """:func:`separation` from j0, its bounds raising the pair's ``lower`` (a chunk's buffer)."""
    width = min(WINDOW, max(LEAST, 2 * state.span.get(p, WINDOW)))
    reach, bound = separation(geo, p, pc, state.axes[p], j0, tau, width, margin)
    np.maximum(lower[j0:reach], bound, out=lower[j0:reach])
    if reach < pc.sphere.shape[0]:
        state.span[p] = reach - j0
    return reach


def _advance_chunk(geo: PairGeometry, bounds: dict[int, PairChunk], lower: dict[int, np.ndarray], start: int,
                   measure, out: Measurements, levels: tuple[float, float], state: _State) -> float:
    # pc.near: the samples a pair's sphere bound cannot rule out at the chunk's level; τ only
    # decreases, so they include every sample it cannot rule out later in the chunk
    tau, threshold = levels
    heap = []
    for p, pc in bounds.items():
        j = _next(pc, _separated(geo, p, pc, 0, tau, lower[p], state) if p in state.axes else 0)
        if j is not None:
            heap.append((j, p))
    heapq.heapify(heap)
    while heap:
        k = heap[0][0]
        due = []
        while heap and heap[0][0] == k:
            due.append(heapq.heappop(heap)[1])
        d, direction = measure(start + k, due)
        state.measured_at.add(start + k)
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
                state.axes.pop(p, None)
                reach = k + 1
            else:
                state.axes[p] = pc.Ra[:, :, k].T @ nw
                # the bound along the measured axis is the distance at k, one sample's motion less at k + 1
                fall = pc.fall.rate() if pc.fall is not None else 0.0
                reach = _separated(geo, p, pc, k + 1, tau, lower[p], state, dist - tau - fall)
            j = _next(pc, reach)
            if j is not None:
                heapq.heappush(heap, (j, p))
    return tau
