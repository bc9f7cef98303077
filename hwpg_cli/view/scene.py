"""The 3D scene of a plan as meshcat commands (``set_object``, ``set_animation``).

Every object lives under ``/hwpg``; the robot's meshes, the CoM and ZMP
markers and the simulated base are animated by meshcat's own player
(three.js keyframe tracks, one frame per ``1/fps`` s, interpolated between).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hwpg_cli.geometry.rotations import rotate, yaw_to_quat
from hwpg_cli.view.data import SIDES, ViewData
from hwpg_cli.view.meshes import RobotVisual, box_mesh, sphere_mesh

#: colours (0xRRGGBB), the same roles as in ``hwpg plot``
COLORS = {"left": 0x1F77B4, "right": 0xD62728, "com": 0xFF7F0E, "com_multibody": 0x8C564B,
          "zmp_reference": 0x2CA02C, "zmp_multibody": 0x9467BD, "simulation": 0x17BECF,
          "obstacle": 0x8B5A2B, "ground": 0xE8E8E8, "point_mass": 0x7F7F7F}


@dataclass(frozen=True)
class Frames:
    """The sample shown at each animation frame."""

    index: np.ndarray  # (F,) sample indices
    fps: float  # frames per second of plan time [1/s]


def choose_frames(time: np.ndarray, fps: float, max_frames: int) -> Frames:
    """Frames at ``fps`` over the plan, fewer (a lower rate) if there would be more than ``max_frames``."""
    duration = float(time[-1] - time[0])
    rate = min(fps, max(1.0, (max_frames - 1) / duration)) if duration > 0 else fps
    count = int(np.floor(duration * rate + 1e-9)) + 1
    t = time[0] + np.arange(count) / rate
    index = np.clip(np.searchsorted(time, t - 1e-9), 0, time.shape[0] - 1)
    return Frames(index, rate)


def _mg() -> Any:
    import meshcat.geometry as mg

    return mg


def _set_object(path: str, obj: Any) -> dict:
    return {"type": "set_object", "path": path, "object": obj.lower()}


def mesh_object(path: str, vertices: np.ndarray, faces: np.ndarray, color: int, opacity: float = 1.0) -> dict:
    """A triangle mesh with a Phong material."""
    mg = _mg()
    geometry = mg.TriangularMeshGeometry(np.asarray(vertices, np.float32), np.asarray(faces, np.uint32))
    material = mg.MeshPhongMaterial(color=color, opacity=opacity, transparent=opacity < 1, side=2)
    return _set_object(path, mg.Mesh(geometry, material))


def line_object(path: str, points: np.ndarray, color: int, segments: bool = False, max_points: int = 20000) -> dict:
    """A polyline through ``points`` (P, 3), or separate segments (pairs of rows) with ``segments``."""
    mg = _mg()
    pts = np.asarray(points, float)
    if not segments:
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if pts.shape[0] > max_points:  # a trace, thinned: the page stays small on long walks
            pts = pts[np.linspace(0, pts.shape[0] - 1, max_points).astype(int)]
    geometry = mg.PointsGeometry(pts.T.astype(np.float32))
    material = mg.LineBasicMaterial(color=color, linewidth=2)
    return _set_object(path, (mg.LineSegments if segments else mg.Line)(geometry, material))


def sole_corners(data: ViewData, position: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """The four corners (..., 4, 3) of the sole rectangle placed at ``position`` / ``quat``."""
    xmin, xmax, ymin, ymax = data.sole
    local = np.array([[xmin, ymin, 0], [xmax, ymin, 0], [xmax, ymax, 0], [xmin, ymax, 0]], float)
    return position[..., None, :] + rotate(quat[..., None, :], local)


def footprints(data: ViewData) -> list[dict]:
    """Every footstep as a translucent rectangle and its outline, one object per side."""
    out = []
    for sign, side in ((1, "left"), (-1, "right")):
        steps = data.footsteps[data.footsteps[:, 4] == sign]
        if steps.shape[0] == 0:
            continue
        corners = sole_corners(data, steps[:, :3], yaw_to_quat(steps[:, 3])) + [0, 0, 0.002]
        base = 4 * np.arange(steps.shape[0])[:, None]
        faces = np.vstack([base + [0, 1, 2], base + [0, 2, 3]])
        out.append(mesh_object(f"/hwpg/footprints/{side}", corners.reshape(-1, 3), faces, COLORS[side], 0.35))
        edges = corners[:, [0, 1, 1, 2, 2, 3, 3, 0]].reshape(-1, 3)
        out.append(line_object(f"/hwpg/footprints/{side}_outline", edges, COLORS[side], segments=True))
    return out


def ground(data: ViewData) -> dict:
    """A ground slab (top at z = -1 mm) under the whole walk, with a 1 m margin."""
    xy = np.vstack([data.com[:, :2], data.footsteps[:, :2]])
    lo, hi = xy.min(axis=0) - 1.0, xy.max(axis=0) + 1.0
    v, f = box_mesh(np.array([(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, 0.005]))
    v = v + [(hi[0] + lo[0]) / 2, (hi[1] + lo[1]) / 2, -0.006]
    return mesh_object("/hwpg/ground", v, f, COLORS["ground"])


def traces(data: ViewData) -> list[dict]:
    """CoM (planned, multibody), ZMP (reference, multibody) and the simulated base and CoM, as lines."""
    lift = np.full((data.n, 1), 0.004)  # ZMP traces just above the footprints
    out = [line_object("/hwpg/traces/com", data.com, COLORS["com"]),
           line_object("/hwpg/traces/zmp_reference", np.hstack([data.zmp_ref, lift]), COLORS["zmp_reference"])]
    if data.com_mb is not None:
        out.append(line_object("/hwpg/traces/com_multibody", data.com_mb, COLORS["com_multibody"]))
    if data.zmp_mb is not None:
        out.append(line_object("/hwpg/traces/zmp_multibody", np.hstack([data.zmp_mb, lift]),
                               COLORS["zmp_multibody"]))
    sim = data.simulation
    if sim is not None:
        out.append(line_object("/hwpg/simulation/base_trace", np.where(sim.simulated[:, None], sim.base_position,
                                                                        np.nan), COLORS["simulation"]))
        if sim.com is not None:
            out.append(line_object("/hwpg/simulation/com_trace", np.where(sim.simulated[:, None], sim.com, np.nan),
                                   COLORS["simulation"]))
    return out


def obstacles(data: ViewData) -> list[dict]:
    """The step-over obstacle boxes from their eight corners (base, then top, same order)."""
    if data.obstacles is None:
        return []
    faces = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                      [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    return [mesh_object(f"/hwpg/obstacles/{k}", c, faces, COLORS["obstacle"], 0.85)
            for k, c in enumerate(data.obstacles)]


def _track(name: str, kind: str, values: np.ndarray) -> dict:
    # three.js's AnimationClip.parse divides the times by fps: they are frame numbers
    times = np.arange(values.shape[0], dtype=np.float32)
    return {"name": name, "type": kind, "times": _f32(times), "values": _f32(values.reshape(-1))}


def _f32(a: np.ndarray) -> Any:
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype=np.float32).tobytes())


def _clip(frames: Frames, path: str, position: np.ndarray, quaternion: np.ndarray | None = None) -> dict:
    tracks = [_track(".position", "vector3", position)]
    if quaternion is not None:
        tracks.append(_track(".quaternion", "quaternion", quaternion))
    return {"path": path, "clip": {"fps": frames.fps, "name": "default", "tracks": tracks}}


def markers(data: ViewData, frames: Frames) -> tuple[list[dict], list[dict]]:
    """Moving markers: the CoM (sphere), its ground projection, the ZMPs, the simulated base."""
    k = frames.index
    sv, sf = sphere_mesh(0.03)
    dv, df = sphere_mesh(0.018)
    dv = dv * [1, 1, 0.2]  # flat discs on the ground
    items = [("com", sv, sf, data.com[k]), ("com_ground", dv, df, np.column_stack([data.com[k, :2], 0 * k])),
             ("zmp_reference", dv, df, np.column_stack([data.zmp_ref[k], 0 * k + 0.006]))]
    if data.zmp_mb is not None:
        items.append(("zmp_multibody", dv, df, np.column_stack([data.zmp_mb[k], 0 * k + 0.008])))
    color = {"com_ground": COLORS["com"]}
    objects, clips = [], []
    for name, v, f, pos in items:
        path = f"/hwpg/markers/{name}"
        objects.append(mesh_object(path, v, f, color.get(name, COLORS.get(name, 0))))
        clips.append(_clip(frames, path, pos))
    sim = data.simulation
    if sim is not None:
        base = sim.base_position[k].copy()
        last = np.flatnonzero(sim.simulated)
        if last.size:  # after the replay stopped, the marker stays where the robot was last measured
            base[k > last[-1]] = sim.base_position[last[-1]]
        objects.append(mesh_object("/hwpg/simulation/base", sv * 0.8, sf, COLORS["simulation"]))
        clips.append(_clip(frames, "/hwpg/simulation/base", base))
    return objects, clips


def robot(visual: RobotVisual, frames: Frames, prefix: str = "/hwpg/robot", opacity: float = 1.0
          ) -> tuple[list[dict], list[dict]]:
    """The robot's meshes and their keyframes (``visual`` placed at the frames already)."""
    objects, clips = [], []
    for i, mesh in enumerate(visual.meshes):
        path = f"{prefix}/{mesh.name}"
        r, g, b, _ = mesh.color
        color = (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255)
        objects.append(mesh_object(path, mesh.vertices, mesh.faces, color, opacity))
        clips.append(_clip(frames, path, visual.position[:, i], visual.quaternion[:, i]))
    return objects, clips


def point_mass_robot(data: ViewData, frames: Frames) -> tuple[list[dict], list[dict]]:
    """A robot without meshes: its feet as sole-sized slabs, its CoM as a large ball."""
    xmin, xmax, ymin, ymax = data.sole
    k = frames.index
    objects, clips = [], []
    for side in SIDES:
        v, f = box_mesh(np.array([(xmax - xmin) / 2, (ymax - ymin) / 2, 0.02]))
        v = v + [(xmax + xmin) / 2, (ymax + ymin) / 2, 0.02]
        path = f"/hwpg/robot/{side}_foot"
        objects.append(mesh_object(path, v, f, COLORS[side]))
        clips.append(_clip(frames, path, data.feet[side][k], data.feet_orientation[side][k]))
    v, f = sphere_mesh(0.08)
    objects.append(mesh_object("/hwpg/robot/body", v, f, COLORS["point_mass"]))
    clips.append(_clip(frames, "/hwpg/robot/body", data.com[k]))
    return objects, clips


def animation(clips: list[dict]) -> dict:
    """meshcat's ``set_animation``, looping; the player starts it once the page is drawn."""
    return {"type": "set_animation", "animations": clips,
            "options": {"play": False, "repetitions": 1_000_000, "clampWhenFinished": True}}
