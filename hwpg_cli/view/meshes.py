"""The robot's visual geometry (URDF ``<visual>``) as triangle meshes, and where it is at each frame.

pinocchio loads the meshes (through coal, any format assimp reads), with the
URDF's scale applied; a mirrored mesh (negative scale determinant) gets its
triangles turned back so that three.js's normals point out. Primitive shapes
(boxes, cylinders, spheres) are triangulated here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir, model_file


@dataclass(frozen=True, eq=False)
class VisualMesh:
    """One visual geometry: vertices [m] in its own frame, triangles, RGBA colour."""

    name: str
    vertices: np.ndarray  # (V, 3) float32
    faces: np.ndarray  # (F, 3) uint32
    color: tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class RobotVisual:
    """The visual meshes of a robot and their world placements over a set of frames."""

    meshes: tuple[VisualMesh, ...]
    position: np.ndarray  # (frames, meshes, 3) [m]
    quaternion: np.ndarray  # (frames, meshes, 4) x y z w

    @property
    def triangles(self) -> int:
        return int(sum(m.faces.shape[0] for m in self.meshes))


def load_robot_visual(urdf: str, q: np.ndarray, cell: float = 0.0) -> RobotVisual:
    """Visual meshes of ``urdf`` placed by the configurations ``q``.

    Args:
        urdf: model file relative to example-robot-data's ``robots/`` folder.
        q: (frames, nq) configurations in pinocchio order, free flyer first.
        cell: vertex-clustering cell [m] (0: the meshes as they are).

    Raises:
        RobotFileError: the model or one of its meshes cannot be loaded, or
            ``q`` does not fit the model.
    """
    import pinocchio as pin

    try:
        path = model_file(urdf)
        root = example_robot_data_dir()
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        geom = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL,
                                     package_dirs=[str(root.parent.parent), str(root)])
    except (ModelFilesNotFound, ValueError, RuntimeError) as exc:
        raise RobotFileError(f"{urdf}: cannot load the visual meshes ({str(exc).splitlines()[0]})") from None
    if q.shape[1] != model.nq:
        raise RobotFileError(f"{urdf}: /joints/q has {q.shape[1]} columns, the model has nq = {model.nq}")
    meshes = []
    for obj in geom.geometryObjects:
        vertices, faces = _triangles(obj)
        if cell > 0:
            vertices, faces = cluster_vertices(vertices, faces, cell)
        color = tuple(float(c) for c in np.clip(obj.meshColor, 0, 1))
        meshes.append(VisualMesh(obj.name, vertices.astype(np.float32), faces.astype(np.uint32),
                                 (color[0], color[1], color[2], color[3])))
    position, quaternion = _placements(pin, model, geom, q)
    return RobotVisual(tuple(meshes), position, quaternion)


def _placements(pin: Any, model: Any, geom: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data, gdata = model.createData(), geom.createData()
    frames, count = q.shape[0], geom.ngeoms
    position = np.empty((frames, count, 3))
    quaternion = np.empty((frames, count, 4))
    for k in range(frames):  # one pinocchio call per frame (a few hundred), not per sample
        pin.forwardKinematics(model, data, q[k])
        pin.updateGeometryPlacements(model, data, geom, gdata)
        for i, placement in enumerate(gdata.oMg):
            position[k, i] = placement.translation
            quaternion[k, i] = pin.Quaternion(placement.rotation).coeffs()
    return position, quaternion


def _triangles(obj: Any) -> tuple[np.ndarray, np.ndarray]:
    geo = obj.geometry
    if hasattr(geo, "tri_indices"):
        vertices = np.asarray(geo.vertices(), float)
        faces = np.array([[t[0], t[1], t[2]] for t in (geo.tri_indices(i) for i in range(geo.num_tris))],
                         dtype=np.int64).reshape(-1, 3)
        if np.prod(np.asarray(obj.meshScale, float)) < 0:  # mirrored: keep the triangles facing out
            faces = faces[:, ::-1]
        return vertices, faces
    kind = type(geo).__name__
    if kind == "Box":
        return box_mesh(np.asarray(geo.halfSide, float))
    if kind == "Cylinder":
        return cylinder_mesh(float(geo.radius), float(geo.halfLength))
    if kind == "Sphere":
        return sphere_mesh(float(geo.radius))
    raise RobotFileError(f"visual geometry {obj.name}: unsupported shape {kind} (expected a mesh, box, "
                         "cylinder or sphere)")


def box_mesh(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A box of half sides ``half`` [m] centred on the origin: 8 vertices, 12 outward triangles."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * half
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return corners, faces


def cylinder_mesh(radius: float, half_length: float, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder along z [m], centred on the origin."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    bottom = np.column_stack([ring, np.full(segments, -half_length)])
    top = np.column_stack([ring, np.full(segments, half_length)])
    vertices = np.vstack([bottom, top, [[0, 0, -half_length], [0, 0, half_length]]])
    i = np.arange(segments)
    j = (i + 1) % segments
    sides = np.vstack([np.column_stack([i, j, j + segments]), np.column_stack([i, j + segments, i + segments])])
    caps = np.vstack([np.column_stack([np.full(segments, 2 * segments), j, i]),
                      np.column_stack([np.full(segments, 2 * segments + 1), i + segments, j + segments])])
    return vertices, np.vstack([sides, caps])


def sphere_mesh(radius: float, rings: int = 12, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere [m] centred on the origin."""
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    vertices = radius * np.column_stack([(np.sin(t) * np.cos(p)).ravel(), (np.sin(t) * np.sin(p)).ravel(),
                                         np.cos(t).ravel()])
    r, s = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a = r * segments + s
    b = r * segments + (s + 1) % segments
    faces = np.vstack([np.column_stack([a.ravel(), (a + segments).ravel(), (b + segments).ravel()]),
                       np.column_stack([a.ravel(), (b + segments).ravel(), b.ravel()])])
    return vertices, faces


def cluster_vertices(vertices: np.ndarray, faces: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Simplify a mesh by vertex clustering: one vertex per occupied cube of side ``cell`` [m].

    Each cluster's vertex is the mean of its members; triangles whose corners
    fall into fewer than three clusters, and duplicates, are dropped. The
    surface moves by at most a cell diagonal (√3·cell).
    """
    keys = np.floor(vertices / cell).astype(np.int64)
    _, cluster, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    merged = np.zeros((counts.shape[0], 3))
    np.add.at(merged, cluster, vertices)
    merged /= counts[:, None]
    f = cluster[faces]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[keep]
    # a triangle and its duplicates (same corners, any rotation) are kept once
    rolled = np.stack([f, np.roll(f, 1, axis=1), np.roll(f, 2, axis=1)])
    canonical = rolled[np.argmin(rolled[:, :, 0], axis=0), np.arange(f.shape[0])]
    _, first = np.unique(canonical, axis=0, return_index=True)
    f = f[np.sort(first)]
    used, remap = np.unique(f, return_inverse=True)
    return merged[used], remap.reshape(-1, 3)
