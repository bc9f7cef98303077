"""Pictures of a replay: headless TinyRenderer frames (PNG files or a GIF), GUI camera."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hwpg_cli import signals
from hwpg_cli.errors import OptionError
from hwpg_cli.io.atomic import atomic_output, commit_folder, new_temporary_folder

#: camera following the robot: yaw and pitch [deg], vertical field of view [deg]
CAMERA_YAW = 45.0
CAMERA_PITCH = -15.0
CAMERA_FOV = 50.0
#: room left around the robot's bounding box, as a fraction of its height, above and below
FRAME_MARGIN = 0.06
#: frames per second the default frame interval aims at
DEFAULT_FPS = 25.0


def parse_size(text: str) -> tuple[int, int]:
    """``"320x240"`` → (320, 240)."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise OptionError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 320x240") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise OptionError(f"--size {text!r}: width and height must be 16 to 4096 pixels")
    return w, h


def default_every(control_period: float) -> int:
    """Sample interval giving about :data:`DEFAULT_FPS` frames per simulated second."""
    return max(1, int(round(1.0 / (DEFAULT_FPS * control_period))))


class FrameRecorder:
    """Renders every ``every``-th recorded sample, following the robot's base.

    Args:
        every: sample interval between frames.
        size: (width, height) [px].
        frames_dir: folder for ``frame_00000.png`` … (created), or None.
        gif: path of an animated GIF written by :meth:`finish`, or None.
        control_period: the plan's sample period [s] (sets the GIF's frame duration).
    """

    def __init__(self, every: int, size: tuple[int, int], frames_dir: Path | None, gif: Path | None,
                 control_period: float):
        self.every, self.size = every, size
        self.frames_dir, self.gif = frames_dir, gif
        self.frame_ms = max(20, int(round(every * control_period * 1000)))
        self.gif_frames: list = []
        self.count = 0
        self.camera: Camera | None = None  # fitted to the robot at the first frame
        # frames are staged in a temporary folder: an interrupted run leaves none of them
        self.staging = new_temporary_folder(frames_dir) if frames_dir is not None else None

    def __call__(self, k: int, world, rec) -> None:
        if k % self.every:
            return
        from PIL import Image

        if self.camera is None:
            self.camera = fit_camera(world, rec.base_position[k], self.size)
        rgb = render(world, rec.base_position[k], self.size, self.camera)
        img = Image.fromarray(rgb)
        if self.staging is not None:
            img.save(self.staging / f"frame_{self.count:05d}.png")
            signals.phase("frames")
        if self.gif is not None:
            self.gif_frames.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=128))
        self.count += 1

    def finish(self) -> None:
        """Write the GIF (atomically) and move the frames into their folder, if asked for."""
        if self.gif is not None and self.gif_frames:
            with atomic_output(self.gif) as tmp:
                first, rest = self.gif_frames[0], self.gif_frames[1:]
                first.save(tmp, format="GIF", save_all=True, append_images=rest, duration=self.frame_ms, loop=0)
        if self.staging is not None and self.frames_dir is not None:
            commit_folder(self.staging, self.frames_dir)
            self.staging = None

    def discard(self) -> None:
        """Remove the staged frames (a failed or interrupted run)."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None


def render(world, target: np.ndarray, size: tuple[int, int], camera: Camera) -> np.ndarray:
    """One RGB frame (H, W, 3) uint8 of the world, the camera following ``target`` (the base; headless)."""
    return _image(world, camera.look_at(target), camera.distance, size)[0]


def _image(world, target: list[float], distance: float, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray,
                                                                                      np.ndarray, np.ndarray]:
    """TinyRenderer image: RGB (H, W, 3), depth buffer (H, W), segmentation (H, W) and inverse view-projection."""
    p, c = world.p, world.client
    w, h = size
    view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=target, distance=distance, yaw=CAMERA_YAW,
                                               pitch=CAMERA_PITCH, roll=0, upAxisIndex=2, physicsClientId=c)
    proj = p.computeProjectionMatrixFOV(fov=CAMERA_FOV, aspect=w / h, nearVal=0.05, farVal=50.0, physicsClientId=c)
    _, _, rgba, depth, seg = p.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
                                              physicsClientId=c)
    # pybullet's matrices are OpenGL's, column-major
    inverse = np.linalg.inv(np.array(proj).reshape(4, 4).T @ np.array(view).reshape(4, 4).T)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
    return rgb, np.asarray(depth, float).reshape(h, w), np.asarray(seg).reshape(h, w), inverse


@dataclass(frozen=True)
class Camera:
    """A camera that follows the base with the robot's whole bounding box in view.

    Attributes:
        distance: from the target [m].
        target_offset: the target: horizontally its offset from the base, and its height [m]
            (the centre of the robot's bounding box).
    """

    distance: float
    target_offset: tuple[float, float, float]

    def look_at(self, base: np.ndarray) -> list[float]:
        if not np.all(np.isfinite(base)):
            base = np.zeros(3)
        dx, dy, z = self.target_offset
        return [float(base[0]) + dx, float(base[1]) + dy, z]


def robot_box(world, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The robot's bounding box in the world, as drawn [m]: (lower, upper) corners of its visible surface.

    Rendered from the camera's direction, far enough to see 2.8 times the base height above and
    below it, with the segmentation mask; the robot's pixels are unprojected through the depth buffer.
    """
    z = max(float(base[2]), 0.2)
    size = (320, 240)
    _, depth, seg, inverse = _image(world, [float(base[0]), float(base[1]), z], 6.0 * z, size)
    rows, cols = np.nonzero(seg == world.body)
    if rows.size == 0:
        raise RuntimeError("the robot is not in the calibration image")  # cannot happen: it is in front
    w, h = size
    # normalised device coordinates of the pixel centres (image rows go down, y up)
    ndc = np.column_stack([(2 * cols + 1) / w - 1, 1 - (2 * rows + 1) / h, 2 * depth[rows, cols] - 1,
                           np.ones(rows.size)])
    points = ndc @ inverse.T
    points = points[:, :3] / points[:, 3:]
    return points.min(axis=0), points.max(axis=0)


def fit_camera(world, base: np.ndarray, size: tuple[int, int]) -> Camera:
    """The nearest camera (at :data:`CAMERA_YAW`, :data:`CAMERA_PITCH`) that frames the whole robot.

    The bounding box of the robot as it stands at ``base`` (:func:`robot_box`), grown by
    :data:`FRAME_MARGIN` of its height, must project inside the frame: the distance is
    found by bisection on the projection of the box's corners.
    """
    lower, upper = robot_box(world, base)
    margin = FRAME_MARGIN * float(upper[2] - lower[2])
    lower, upper = lower - margin, upper + margin
    centre = (lower + upper) / 2
    offset = (float(centre[0] - base[0]), float(centre[1] - base[1]), float(centre[2]))
    corners = np.array([[x, y, z, 1.0] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])
                        for z in (lower[2], upper[2])])
    p, c = world.p, world.client
    proj = np.array(p.computeProjectionMatrixFOV(fov=CAMERA_FOV, aspect=size[0] / size[1], nearVal=0.05,
                                                 farVal=50.0, physicsClientId=c)).reshape(4, 4).T

    def fits(distance: float) -> bool:
        view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=centre.tolist(), distance=distance,
                                                   yaw=CAMERA_YAW, pitch=CAMERA_PITCH, roll=0, upAxisIndex=2,
                                                   physicsClientId=c)
        clip = corners @ (proj @ np.array(view).reshape(4, 4).T).T
        return bool(np.all(clip[:, 3] > 0) and np.all(np.abs(clip[:, :2] / clip[:, 3:]) <= 1.0))

    near, far = 0.1, 100.0
    for _ in range(40):
        mid = (near + far) / 2
        near, far = (near, mid) if fits(mid) else (mid, far)
    return Camera(far, offset)


class GuiCamera:
    """Keeps the GUI camera on the robot, framed as the GIF's (every ``every``-th sample)."""

    def __init__(self, every: int = 10):
        self.every = every
        self.camera: Camera | None = None

    def __call__(self, k: int, world, rec) -> None:
        if k % self.every or not np.all(np.isfinite(rec.base_position[k])):
            return
        if self.camera is None:
            self.camera = fit_camera(world, rec.base_position[k], (640, 480))
        world.p.resetDebugVisualizerCamera(self.camera.distance, CAMERA_YAW, CAMERA_PITCH,
                                           self.camera.look_at(rec.base_position[k]), physicsClientId=world.client)
