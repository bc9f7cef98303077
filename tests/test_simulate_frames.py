"""The pictures of a replay frame the whole robot: the camera is fitted to the model, not to Talos.

Truth: pybullet's own segmentation mask of the rendered frame (which pixels show
the robot), for each built-in robot standing in its reference pose, in a
landscape and a portrait frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from hwpg_cli.pipeline import load_robot
from hwpg_cli.robot.robot_file import load_robot_spec
from hwpg_cli.simulate.frames import _image, fit_camera, robot_box
from hwpg_cli.simulate.urdf import loadable_urdf
from hwpg_cli.simulate.world import World


@pytest.fixture(params=["talos", "romeo", "g1"])
def standing(request):
    """(world, base position, robot height [m]) of a robot placed on the ground in its reference pose."""
    spec = load_robot_spec(request.param)
    robot = load_robot(spec)
    model = robot.model
    names = [str(model.names[i]) for i in range(2, model.njoints)]
    legs = {side: spec.legs[side].joints for side in ("left", "right")}
    with loadable_urdf(spec) as (urdf, soles):
        world = World(urdf, names, soles, legs)
    try:
        world.place_on_ground(robot.q_ref)
        yield world, world.base_pose()[0]
    finally:
        world.close()


def test_the_box_holds_the_robot_from_the_ground_up(standing):
    world, base = standing
    lower, upper = robot_box(world, base)
    assert abs(lower[2]) < 0.03  # the soles are on the ground (2 cm: a pixel of the calibration image)
    assert upper[2] > base[2] + 0.2  # the head (or the shoulders) well above the waist
    assert lower[0] < base[0] < upper[0] and lower[1] < base[1] < upper[1]


@pytest.mark.parametrize("size", [(320, 240), (120, 240)])
def test_the_frame_holds_the_whole_robot(standing, size):
    world, base = standing
    camera = fit_camera(world, base, size)
    rgb, _, seg, _ = _image(world, camera.look_at(base), camera.distance, size)
    robot = seg == world.body
    rows, cols = np.flatnonzero(robot.any(axis=1)), np.flatnonzero(robot.any(axis=0))
    w, h = size
    # neither the head nor the soles touch the top or bottom edge, nor the arms the sides
    assert rows.min() > 0 and rows.max() < h - 1, (rows.min(), rows.max())
    assert cols.min() > 0 and cols.max() < w - 1, (cols.min(), cols.max())
    # and the robot fills the frame rather than standing small in it
    assert np.ptp(rows) > 0.5 * h or np.ptp(cols) > 0.5 * w
    # the image shows it: robot pixels differ from the background's colours around them
    assert rgb[robot].mean(axis=0).tolist() != rgb[~robot].mean(axis=0).tolist()
