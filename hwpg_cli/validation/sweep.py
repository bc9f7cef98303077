r"""The bounds of a chunk of samples that need no pair distance: bounding spheres, and how
fast a pair can approach.

Bounding spheres: :math:`d_j \ge |c_A - c_B| - r_A - r_B`. It is evaluated every ``COARSE``
samples (and at the chunk's last); between two of them, ``L`` samples apart, a centre moves
from the root at most :math:`\sigma_g = \omega_j |c_g| + v_j` a sample (its joint's largest
rotation step :math:`\omega_j` and step :math:`v_j` from the root of the chunk, :class:`Motion`), so the bound
is at least :math:`(s_k + s_{k+1} - L (\sigma_A + \sigma_B)) / 2` over the stretch. A pair
whose every stretch stays above the level is apart over the whole chunk; the others are
near on the stretches that do not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.dynamics.batched import Frames
from hwpg_cli.validation.supports import PairGeometry

#: samples between two evaluations of the bounding spheres
COARSE = 16


@dataclass(frozen=True, eq=False)
class PairChunk:
    """A close pair over a chunk: a lower bound of its distance (N,) by the spheres [m], the
    samples it cannot rule out, the world placements of joints a and b ((3,3,N), (3,N);
    views, not copies), and how far a separating-axis bound of the pair can fall (None when
    no sample is near)."""

    sphere: np.ndarray
    near: np.ndarray
    Ra: np.ndarray
    pa: np.ndarray
    Rb: np.ndarray
    pb: np.ndarray
    fall: Fall | None


@dataclass(frozen=True, eq=False)
class Fall:
    """How far a separating-axis bound of joints a and b can fall: at most ``lever_a`` ω_a +
    ``lever_b`` ω_b + v_a + v_b from one sample to the next (:class:`Motion`) [m]."""

    motion: Motion
    a: int
    b: int
    lever_a: float
    lever_b: float

    def since(self, j0: int, end: int) -> np.ndarray:
        """(end − j0,) how far the bound can fall from sample j0 to each of j0 … end − 1 [m]."""
        m = self.motion
        out = self.lever_a * m.cumulated(m.turns, self.a, j0, end)
        out += self.lever_b * m.cumulated(m.turns, self.b, j0, end)
        out += m.cumulated(m.moves, self.a, j0, end)
        out += m.cumulated(m.moves, self.b, j0, end)
        return out

    def rate(self) -> float:
        """The largest fall a sample over the chunk [m] (at most)."""
        m = self.motion
        return self.lever_a * m.omega(self.a) + self.lever_b * m.omega(self.b) + m.shift(self.a) + m.shift(self.b)


class Motion:
    r"""How fast the joints move over a chunk, sample by sample: ω the step
    :math:`\|R_{j+1} - R_j\|_2` of a joint's rotation, v the step of its origin from the root's [m]
    (the motion the two bodies of a pair share does not bring them closer).

    A point x of B (:math:`x = R_b u + p_b`, :math:`|u| \le \rho_B`, :math:`|x - p_a| \le D`)
    moves in a's frame, :math:`R_a^T (x - p_a)`, by at most :math:`\omega_a D + \omega_b \rho_B +
    v_a + v_b` from one sample to the next, and so does a separating-axis bound along an axis
    still in a's frame.

    Args:
        frames: the chunk's placements; at: the samples the spheres are evaluated at (D is
            measured there, and bounded in between by the steps).
    """

    def __init__(self, frames: Frames, at: np.ndarray):
        self.frames, self.at = frames, at
        self.root = min(frames.translation)
        self.gap = 0.5 * float(np.diff(at).max()) if at.shape[0] > 1 else 0.0
        self._turns: dict[int, np.ndarray] = {}
        self._moves: dict[int, np.ndarray] = {}
        self._sums: dict[tuple[str, int], np.ndarray] = {}

    def turns(self, j: int) -> np.ndarray:
        """(N − 1,) the joint's rotation steps."""
        if j not in self._turns:
            d = np.diff(self.frames.rotation[j], axis=2)
            d *= d
            # ‖R' − R‖₂ = 2 sin(θ/2) = ‖R' − R‖_F / √2 for two rotations θ apart (rounding aside)
            self._turns[j] = np.sqrt(d.sum(axis=(0, 1)) * (0.5 * (1.0 + 1e-9)))
        return self._turns[j]

    def moves(self, j: int) -> np.ndarray:
        """(N − 1,) the steps of the joint's origin from the root's [m]."""
        if j not in self._moves:
            p = self.frames.translation
            d = np.diff(p[j] - p[self.root], axis=1)
            d *= d
            self._moves[j] = np.sqrt(d[0] + d[1] + d[2])
        return self._moves[j]

    def omega(self, j: int) -> float:
        t = self.turns(j)
        return float(t.max()) if t.size else 0.0

    def shift(self, j: int) -> float:
        v = self.moves(j)
        return float(v.max()) if v.size else 0.0

    def cumulated(self, steps, j: int, j0: int, end: int) -> np.ndarray:
        """(end − j0,) the joint's ``steps`` (:meth:`turns` or :meth:`moves`) summed from j0 on."""
        key = (steps.__name__, j)
        if key not in self._sums:
            self._sums[key] = np.concatenate([[0.0], np.cumsum(steps(j))])
        c = self._sums[key]
        return c[j0:end] - c[j0]

    def fall(self, a: int, b: int, centre: np.ndarray, step: float, radius: float, rho: float) -> Fall:
        """The fall of a separating-axis bound of joints a and b and a geometry B on b: B's
        bounding sphere's world centre (3, K) at the samples ``at`` and its step from the root
        ``step`` [m] give D, with the sphere's radius; ``rho``: the largest distance of a point
        of B from b's origin [m]."""
        d = centre - self.frames.translation[a][:, self.at]
        reach = float(np.sqrt((d * d).sum(axis=0).max())) + self.gap * (step + self.shift(a)) + radius
        return Fall(self, a, b, reach, rho)


def centres(geo: PairGeometry, frames: Frames, at: np.ndarray) -> np.ndarray:
    """(3, G, K) world centres of the geometries' bounding spheres at the samples ``at`` [m]."""
    out = np.empty((3, geo.joint.shape[0], at.shape[0]))
    for j in np.unique(geo.joint).tolist():
        g = np.flatnonzero(geo.joint == j)
        R, p = frames.rotation[j][:, :, at], frames.translation[j][:, at]
        c = geo.centre[g]  # (k, 3)
        block = R[:, 0, None, :] * c[None, :, 0, None]
        block += R[:, 1, None, :] * c[None, :, 1, None]
        block += R[:, 2, None, :] * c[None, :, 2, None]
        block += p[:, None, :]
        out[:, g, :] = block
    return out


def chunk_bounds(geo: PairGeometry, frames: Frames, level: float) -> tuple[dict[int, PairChunk], float]:
    """The pairs whose bounding spheres may come within ``level`` in a chunk, with their bound
    at every sample, and a lower bound of the other pairs' distances over the chunk [m]
    (above ``level``)."""
    n = next(iter(frames.translation.values())).shape[1]
    at = np.unique(np.r_[np.arange(0, n, COARSE), n - 1])
    motion = Motion(frames, at)
    sigma = np.array([motion.omega(j) * float(np.linalg.norm(c)) + motion.shift(j)
                      for j, c in zip(geo.joint.tolist(), geo.centre)])
    a, b = geo.pairs[:, 0], geo.pairs[:, 1]
    cw = centres(geo, frames, at)
    s = _sphere(cw, a, b, geo.radius[a] + geo.radius[b])  # (P, K)
    length = np.diff(at)  # samples between two evaluations
    stretch = 0.5 * (s[:, :-1] + s[:, 1:] - length * (sigma[a] + sigma[b])[:, None]) if n > 1 else s
    low = stretch.min(axis=1)
    cand = np.flatnonzero(low <= level)
    others = np.delete(low, cand)
    counts = np.r_[length, 1] if n > 1 else np.ones(1, dtype=int)  # each stretch's samples, the last one alone
    per_sample = np.repeat(np.c_[stretch[cand], stretch[cand, -1:]] if n > 1 else stretch[cand], counts, axis=1)
    R, p = frames.rotation, frames.translation
    out: dict[int, PairChunk] = {}
    for i, bound in zip(cand.tolist(), per_sample):
        ja, jb = int(geo.joint[a[i]]), int(geo.joint[b[i]])
        near = np.flatnonzero(bound <= level)
        g = int(b[i])
        fall = motion.fall(ja, jb, cw[:, g], sigma[g], geo.radius[g], geo.extent[g]) if near.size else None
        out[i] = PairChunk(bound, near, R[ja], p[ja], R[jb], p[jb], fall)
    return out, float(others.min()) if others.size else np.inf


def _sphere(c: np.ndarray, a: np.ndarray, b: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """|c_a − c_b| − r_a − r_b of the pairs (a, b) at every sample of c (3, G, K) → (P, K)."""
    dx, dy, dz = (x[a] - x[b] for x in c)
    return np.sqrt(dx * dx + dy * dy + dz * dz) - reach[:, None]
