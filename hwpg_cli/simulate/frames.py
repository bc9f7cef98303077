"""Pictures of a replay: headless TinyRenderer frames (PNG files or a GIF), GUI camera."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from hwpg_cli import signals
from hwpg_cli.errors import OptionError
from hwpg_cli.io.atomic import atomic_output, commit_folder, new_temporary_folder

#: camera following the robot: distance [m], yaw and pitch [deg], target height [m]
CAMERA_DISTANCE = 2.6
CAMERA_YAW = 45.0
CAMERA_PITCH = -15.0
CAMERA_TARGET_Z = 0.7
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
        # frames are staged in a temporary folder: an interrupted run leaves none of them
        self.staging = new_temporary_folder(frames_dir) if frames_dir is not None else None

    def __call__(self, k: int, world, rec) -> None:
        if k % self.every:
            return
        from PIL import Image

        rgb = render(world, rec.base_position[k], self.size)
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


def render(world, target: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """One RGB frame (H, W, 3) uint8 of the world, looking at ``target`` (TinyRenderer, headless)."""
    p, c = world.p, world.client
    w, h = size
    tgt = [float(target[0]), float(target[1]), CAMERA_TARGET_Z] if np.all(np.isfinite(target)) else [0, 0, 0.7]
    view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=tgt, distance=CAMERA_DISTANCE, yaw=CAMERA_YAW,
                                               pitch=CAMERA_PITCH, roll=0, upAxisIndex=2, physicsClientId=c)
    proj = p.computeProjectionMatrixFOV(fov=50, aspect=w / h, nearVal=0.05, farVal=20.0, physicsClientId=c)
    _, _, rgba, _, _ = p.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
                                        physicsClientId=c)
    return np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()


def follow_in_gui(k: int, world, rec, every: int = 10) -> None:
    """Keep the GUI camera on the robot."""
    if k % every or not np.all(np.isfinite(rec.base_position[k])):
        return
    b = rec.base_position[k]
    world.p.resetDebugVisualizerCamera(CAMERA_DISTANCE, CAMERA_YAW, CAMERA_PITCH,
                                       [float(b[0]), float(b[1]), CAMERA_TARGET_Z], physicsClientId=world.client)
