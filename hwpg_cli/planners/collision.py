"""Distance between the robot's collision geometry and an obstacle box (pinocchio + coal).

The model's collision meshes (the URDF's ``<collision>`` elements) are loaded
once per URDF with ``pin.buildGeomFromUrdf`` and replaced by their convex hulls:
a hull contains its mesh, so a hull distance is a lower bound of the mesh
distance (on Talos the two agree to 0.1 mm against a box, at 2 µs a pair
instead of 15–50 µs). The obstacle is a ``coal.Box`` attached to the world,
paired with every geometry of the robot: one ``computeDistances`` per sample
(about 30 µs on Talos's 52 geometries) gives the clearance of the whole body.

Self-collision of the legs (a lifted thigh against the pelvis) is measured
with the validation's model (:mod:`hwpg_cli.validation.collision`: the leg
pairs minus the SRDF's disabled ones).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.planners.obstacle import Obstacle


@dataclass(frozen=True, eq=False)
class Clearance:
    """Distances over samples.

    Attributes:
        distance: (n,) smallest distance between the robot and the obstacle [m] (< 0: penetration;
            NaN: not computed, farther than the closest approach).
        geometry: (n,) index of the closest robot geometry.
        names: geometry names, by index.
    """

    distance: np.ndarray
    geometry: np.ndarray
    names: tuple[str, ...]

    def worst(self) -> tuple[int, float, str]:
        """(sample, distance [m], geometry name) of the closest approach."""
        k = int(np.nanargmin(self.distance))
        return k, float(self.distance[k]), self.names[int(self.geometry[k])]


_HULLS: dict[str, Any] = {}  # URDF path → pinocchio GeometryModel


def _package_dirs(robot) -> list[str]:
    from hwpg_cli.robot.model_files import example_robot_data_dir

    robots_dir = example_robot_data_dir()
    # URDFs say package://example-robot-data/robots/... (or package://talos_data/...)
    return [str(robots_dir.parent.parent), str(robots_dir.parent), str(robots_dir), str(Path(robot.urdf_path).parent)]


def hull_geometry(robot):
    """The robot's collision geometry with convex hulls (cached per URDF); a fresh copy each call."""
    import pinocchio as pin

    key = str(robot.urdf_path)
    if key not in _HULLS:
        gm = pin.buildGeomFromUrdf(robot.model, key, pin.GeometryType.COLLISION, package_dirs=_package_dirs(robot))
        for g in gm.geometryObjects:
            geom = g.geometry
            if hasattr(geom, "buildConvexRepresentation"):  # a BVH mesh → its convex hull
                geom.buildConvexRepresentation(False)
                g.geometry = geom.convex
        _HULLS[key] = gm
    return _HULLS[key].copy()


class ObstacleDistance:
    """Distances between every collision geometry of a robot and one obstacle box.

    Args:
        robot: a :class:`~hwpg_cli.robot.multibody.MultibodyRobot`.
        obstacle: the box.
    """

    def __init__(self, robot, obstacle: Obstacle):
        import coal
        import pinocchio as pin

        self.robot = robot
        gm = hull_geometry(robot)
        n = gm.ngeoms
        if n == 0:
            raise ValueError("the model has no collision geometry")
        self.names = tuple(g.name for g in gm.geometryObjects)
        self.parent_joints = tuple(int(g.parentJoint) for g in gm.geometryObjects)
        box = pin.GeometryObject("obstacle", 0, pin.SE3(obstacle.rotation, obstacle.center),
                                 coal.Box(*obstacle.size))
        k = gm.addGeometryObject(box)
        for i in range(n):
            gm.addCollisionPair(pin.CollisionPair(i, k))
        self.geom_model = gm
        self.data = robot.model.createData()
        self.geom_data = pin.GeometryData(gm)

    def distances(self, q: np.ndarray, stride: int = 4, band: float = 0.03) -> Clearance:
        """Clearance of the rows of ``q`` (n, nq): every ``stride``-th row, then every row near the closest ones.

        Then every row within ``stride`` of a strided local minimum less than ``band``
        [m] above the smallest strided distance; the other rows are not computed
        (NaN). At Talos's swing speeds a distance changes by less than 7 mm a
        sample, so with stride 4 and band 3 cm the minimum is found.
        """
        import pinocchio as pin

        model, gm, gd, data = self.robot.model, self.geom_model, self.geom_data, self.data
        results = gd.distanceResults
        n = q.shape[0]
        best = np.full(n, np.nan)
        which = np.zeros(n, dtype=int)

        def at(k: int) -> None:
            i = pin.computeDistances(model, data, gm, gd, q[k])
            best[k], which[k] = results[i].min_distance, i

        strided = np.unique(np.r_[np.arange(0, n, max(1, stride)), n - 1]) if n else np.zeros(0, int)
        for k in strided:
            at(int(k))
        if strided.size > 2 and stride > 1:
            d = best[strided]
            # local minima of the strided distances, within the band of the smallest
            pad = np.r_[np.inf, d, np.inf]
            left, right = pad[:-2], pad[2:]
            flat = (d == left) & (d == right)  # a standing foot: nothing to refine
            low = (d <= left) & (d <= right) & ~flat & (d < d.min() + band)
            near = strided[low]
            todo = np.unique(np.clip((near[:, None] + np.arange(-stride + 1, stride)).ravel(), 0, n - 1))
            for k in todo:
                if np.isnan(best[k]):
                    at(int(k))
        return Clearance(best, which, self.names)


def foot_points(robot, side: str) -> np.ndarray:
    """(n, 3) hull vertices of the foot's collision geometry in its sole frame [m].

    The foot is every geometry attached to the last two joints of the leg (ankle
    pitch and roll), placed as in the reference pose.
    """
    import pinocchio as pin

    gm = hull_geometry(robot)
    leg = robot.legs[side]
    joints = set(leg.joint_ids[-2:])
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, robot.q_ref)
    gd = pin.GeometryData(gm)
    pin.updateGeometryPlacements(model, data, gm, gd, robot.q_ref)
    sole_inv = data.oMf[leg.sole_frame_id].inverse()
    out = []
    for i, g in enumerate(gm.geometryObjects):
        if g.parentJoint in joints and hasattr(g.geometry, "points"):
            M = sole_inv * gd.oMg[i]
            out.append(np.asarray(g.geometry.points()) @ M.rotation.T + M.translation)
    return np.vstack(out) if out else np.zeros((0, 3))


def self_collision(robot, q: np.ndarray) -> tuple[float, int, str]:
    """Smallest distance between two leg collision hulls that the SRDF does not exempt.

    Returns:
        (distance [m], sample, "geometry – geometry"); (inf, 0, "") if the model has no such pairs.

    Raises:
        BadInput: the collision model cannot be loaded (the check cannot pass unchecked).
    """
    from hwpg_cli.errors import BadInput
    from hwpg_cli.validation.collision import collision_model
    from hwpg_cli.validation.context import ModelUnavailable

    try:
        cm = collision_model(robot)
    except ModelUnavailable as exc:
        raise BadInput(f"stepping over an obstacle checks the legs for self-collision, but the collision model "
                       f"of {robot.spec.urdf} cannot be loaded ({exc})") from None
    if not cm.pair_names:
        return float("inf"), 0, ""
    best, which, _ = cm.distances(robot.model, q, exhaustive=False, threshold=0.0)
    finite = np.where(np.isnan(best), np.inf, best)
    k = int(np.argmin(finite))
    a, b = cm.pair_names[int(which[k])]
    return float(finite[k]), k, f"{a} – {b}"
