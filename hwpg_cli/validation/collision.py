"""Self-collision of the legs: pinocchio + coal (hpp-fcl) on the model's collision geometry.

The pairs are every pair of collision geometries with at least one on a leg
(a body below a leg joint), minus the pairs the SRDF disables, the pairs of
links joined by a joint and the pairs touching in the reference pose
(:mod:`hwpg_cli.validation.collision_pairs`). Each collision
mesh is replaced by its convex hull: GJK on hulls costs about 0.7 µs a pair
against 230 µs for the meshes, and a hull contains its mesh, so a hull distance
is a lower bound of the mesh distance (equal for the convex parts that come
close on Talos: thighs, knees, ankles).

Which pair distances are measured is decided by conservative advancement
(advancement.py): bounds that cannot miss a collision rule out the others, and
the result is the exhaustive check's (the same collisions and the same minimum).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hwpg_cli.robot.robot_file import SIDES
from hwpg_cli.validation.base import register_check
from hwpg_cli.validation.collision_pairs import below, excluded_text, select_pairs
from hwpg_cli.validation.context import CheckContext, KinematicsAccumulator, ModelUnavailable
from hwpg_cli.validation.report import CheckResult

NAME, TITLE = "self_collision", "no self-collision of the legs"


class CollisionModel:
    """The legs' collision pairs of a model, with convex-hull geometry.

    Attributes:
        geom_model: pinocchio GeometryModel holding only the leg pairs.
        pair_names: ``(first, second)`` geometry names per pair.
        load_seconds: cost of loading the meshes and building the hulls [s].
    """

    def __init__(self, model, urdf: Path, srdf: Path | None, package_dirs: list[str], leg_joint_ids: set[int],
                 q_ref: np.ndarray | None = None, touch: float = 0.0):
        import pinocchio as pin

        t0 = _time.perf_counter()
        gm = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION, package_dirs=package_dirs)
        for g in gm.geometryObjects:
            geom = g.geometry
            if hasattr(geom, "buildConvexRepresentation"):  # a BVH mesh → its convex hull
                geom.buildConvexRepresentation(False)
                g.geometry = geom.convex
        gm.addAllCollisionPairs()
        if srdf is not None:
            pin.removeCollisionPairs(model, gm, str(srdf))
        on_leg = [below(model, g.parentJoint, leg_joint_ids) for g in gm.geometryObjects]
        self.selection = select_pairs(model, gm, leg_joint_ids, q_ref, touch)
        self.excluded = excluded_text(self.selection, [g.name for g in gm.geometryObjects])
        keep = list(self.selection.keep)
        gm.removeAllCollisionPairs()
        for a, b in keep:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self.geom_model = gm
        self.n_geometries = len(gm.geometryObjects)
        self.n_leg_geometries = sum(on_leg)
        self.pair_names = [(gm.geometryObjects[a].name, gm.geometryObjects[b].name) for a, b in keep]
        self.pairs = np.array(keep, dtype=int).reshape(-1, 2)
        # Bounding spheres of the hulls, in their parent joint's frame.
        self.sphere_joint = np.array([g.parentJoint for g in gm.geometryObjects], dtype=int)
        centres, radii = [], []
        for g in gm.geometryObjects:
            geom = g.geometry
            geom.computeLocalAABB()
            centres.append(g.placement.act(np.asarray(geom.aabb_center, dtype=float)))
            radii.append(float(geom.aabb_radius))
        self.sphere_centre = np.array(centres).reshape(-1, 3)
        #: the bounding-sphere centres in the geometries' own frames
        self.sphere_local = [np.asarray(g.geometry.aabb_center, dtype=float) for g in gm.geometryObjects]
        self.sphere_radius = np.array(radii)
        assert all((int(cp.first), int(cp.second)) == ab for cp, ab in zip(gm.collisionPairs, keep))
        self.load_seconds = _time.perf_counter() - t0

    def distances(self, model, q: np.ndarray, exhaustive: bool, threshold: float
                  ) -> tuple[np.ndarray, np.ndarray, dict]:
        """Per-sample smallest pair distance [m] where it is known exactly (NaN elsewhere), the pair
        index achieving it, and cost figures (:meth:`bounds` without the lower bounds)."""
        b = self.bounds(model, q, exhaustive, threshold)
        return np.where(b.exact, b.bound, np.nan), b.which, b.cost

    def bounds(self, model, q: np.ndarray, exhaustive: bool, threshold: float, on_chunk=None) -> DistanceBounds:
        """A lower bound of the smallest pair distance at every sample, exact where flagged.

        ``exhaustive``: every pair at every sample (exact everywhere). Otherwise conservative
        advancement (advancement.py): the same collisions and the same minimum, exact at every
        sample where a pair comes within the level of the minimum (or of ``threshold``).
        """
        import pinocchio as pin

        from hwpg_cli.dynamics.tree import kinematic_tree
        from hwpg_cli.validation.advancement import advance
        from hwpg_cli.validation.supports import PairGeometry, support_of

        gm = self.geom_model
        n, npairs = q.shape[0], len(self.pair_names)
        data, gd = model.createData(), pin.GeometryData(gm)
        results = gd.distanceResults
        t0 = _time.perf_counter()
        _activate(gd, npairs, set(range(npairs)))
        if exhaustive or n == 0:
            best, which = np.empty(n), np.zeros(n, dtype=int)
            for k in range(n):
                i = pin.computeDistances(model, data, gm, gd, q[k])
                best[k], which[k] = results[i].min_distance, i
            return DistanceBounds(best, np.ones(n, dtype=bool), which, {
                "seconds": _time.perf_counter() - t0, "measured": n * npairs, "samples": n})
        distance = pin.computeDistance

        def measure(k: int, ids: list[int]) -> tuple[np.ndarray, np.ndarray]:
            pin.updateGeometryPlacements(model, data, gm, gd, q[k])
            d, gap = np.empty(len(ids)), np.empty((len(ids), 3))
            for row, i in enumerate(ids):
                r = distance(gm, gd, i)
                d[row], gap[row] = r.min_distance, r.getNearestPoint2() - r.getNearestPoint1()
            norm = np.sqrt((gap * gap).sum(axis=1, keepdims=True))
            return d, gap / np.where(norm > 0.0, norm, 1.0)

        geo = getattr(self, "_pair_geometry", None)
        if geo is None:  # built once per model: the support functions transform every hull vertex
            geo = self._pair_geometry = PairGeometry(self.pairs, self.sphere_joint, self.sphere_centre,
                                                     self.sphere_radius,
                                                     tuple(support_of(g) for g in gm.geometryObjects))
        m = advance(kinematic_tree(model), geo, q, measure, self._level(model, data, gd, q), threshold, on_chunk)
        exact = m.bound >= m.best  # the smallest measured distance is below every other pair's bound
        return DistanceBounds(np.where(exact, m.best, m.bound), exact, m.which, {
            "seconds": _time.perf_counter() - t0, "measured": m.count, "samples": m.samples, "level": m.level})

    def _level(self, model, data, gd, q: np.ndarray) -> float:
        """An upper bound of the smallest distance over the walk [m]: at nine samples, the
        distances of the four pairs whose bounding spheres come closest."""
        import pinocchio as pin

        level = np.inf
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        for k in np.unique(np.linspace(0, q.shape[0] - 1, 9).astype(int)):
            pin.updateGeometryPlacements(model, data, self.geom_model, gd, q[k])
            c = np.array([M.act(x) for M, x in zip(gd.oMg, self.sphere_local)])
            sphere = np.linalg.norm(c[a] - c[b], axis=1) - self.sphere_radius[a] - self.sphere_radius[b]
            for i in np.argsort(sphere)[:4].tolist():
                level = min(level, pin.computeDistance(self.geom_model, gd, i).min_distance)
        return float(level)


@dataclass(frozen=True, eq=False)
class DistanceBounds:
    """The smallest distance between the collision hulls of a leg pair over a walk.

    Attributes:
        bound: (N,) a lower bound [m] (< 0: penetration), the distance itself where ``exact``.
        exact: (N,) bool: the smallest pair distance was measured at that sample.
        which: (N,) the pair of the smallest measured distance (meaningful where ``exact``).
        cost: seconds, distances measured, samples measured (and the advancement's level).
    """

    bound: np.ndarray
    exact: np.ndarray
    which: np.ndarray
    cost: dict


def _activate(gd, npairs: int, active: set[int]) -> None:
    """Make exactly the pairs ``active`` take part in ``computeDistances``."""
    for i in range(npairs):
        if i in active:
            gd.activateCollisionPair(i)
        else:
            gd.deactivateCollisionPair(i)


def collision_model(robot, touch: float = 0.0) -> CollisionModel:
    """The (cached) collision model of ``robot``'s legs, or raise :class:`ModelUnavailable`.

    Args:
        touch: pairs at most this far apart in the reference pose are left out [m].
    """
    from hwpg_cli.robot.model_paths import package_dirs

    srdf = getattr(robot, "srdf_path", None)
    dirs = package_dirs(robot.urdf_path)
    legs = {jid for s in SIDES for jid in robot.legs[s].joint_ids}
    q_ref = np.asarray(robot.q_ref, dtype=float)
    key = (str(robot.urdf_path), str(srdf), tuple(sorted(legs)), q_ref.tobytes(), touch)
    return _build(key, robot.model, Path(robot.urdf_path), srdf, dirs, legs, q_ref, touch)


_CACHE: dict[tuple, CollisionModel] = {}


def _build(key, model, urdf, srdf, dirs, legs, q_ref, touch) -> CollisionModel:
    if key not in _CACHE:
        try:
            _CACHE[key] = CollisionModel(model, urdf, srdf, dirs, legs, q_ref, touch)
        except (ValueError, RuntimeError, OSError, AttributeError, ImportError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ModelUnavailable(f"cannot load the collision geometry ({first})") from None
    return _CACHE[key]


@register_check(NAME, TITLE, needs_model=True)
def check_self_collision(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(NAME, TITLE, "point-mass plan: no collision geometry")
    if ctx.thresholds.collision_stride <= 0:
        return CheckResult.skipped(NAME, TITLE, "disabled (--no-collision)")
    try:
        robot = ctx.robot()
        loaded = len(_CACHE)
        cm = collision_model(robot, ctx.thresholds.collision_distance)
        if len(_CACHE) > loaded:  # loaded now, not by an earlier validation in this process
            ctx.shared_costs["collision meshes → convex hulls"] = cm.load_seconds
    except ModelUnavailable as exc:
        return CheckResult.skipped(NAME, TITLE, str(exc))
    if not cm.pair_names:
        return CheckResult.skipped(NAME, TITLE, "the model ships no collision geometry on the legs")
    q = np.asarray(ctx["joints/q"], dtype=float)
    thr = ctx.thresholds.collision_distance
    kin = None if ctx.has_kinematics() else KinematicsAccumulator(robot, q.shape[0])  # the same placements
    b = cm.bounds(robot.model, q, ctx.thresholds.collision_stride == 1, thr, kin.add if kin else None)
    if kin is not None and kin.filled == q.shape[0]:
        ctx.keep_kinematics(kin.result())
    exact = np.where(b.exact, b.bound, np.inf)  # the minimum and every collision are measured exactly
    k = int(np.argmin(exact))
    worst = float(exact[k])
    a, c = cm.pair_names[int(b.which[k])]
    hit = exact <= thr
    closest = f"closest {a} – {c} {worst * 1e3:.1f} mm" if worst > 0 else \
        f"deepest {a} – {c}, {-worst * 1e3:.1f} mm into each other,"
    msg = (f"{closest} at t = {ctx.at(k):.3f} s (> {thr * 1e3:g} mm; "
           f"{len(cm.pair_names)} pairs, convex hulls")
    msg += (", every pair at every sample)" if ctx.thresholds.collision_stride == 1 else
            f", {b.cost['measured']} distances measured of {len(cm.pair_names) * q.shape[0]} by conservative "
            "advancement)")
    if cm.excluded:
        msg += f"; {cm.excluded}"
    if hit.any():
        pairs = sorted({cm.pair_names[int(i)] for i in b.which[hit]})
        msg = (f"{', '.join(f'{x} – {y}' for x, y in pairs[:3])}{' …' if len(pairs) > 3 else ''} in collision "
               f"at {int(hit.sum())} samples from t = {ctx.at(int(np.argmax(hit))):.3f} s; " + msg)
    return CheckResult.measured(NAME, TITLE, value=worst, units="m", comparison=">", threshold=thr,
                                time=ctx.at(k), message=msg, series=b.bound, exact=b.exact,
                                quantity="smallest distance between two collision hulls of a leg pair (< 0: "
                                         "penetration; a lower bound of it where /validation/self_collision_exact "
                                         "is False)")
