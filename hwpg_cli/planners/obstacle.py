"""The obstacle to step over, and the commands that describe it (paper listing 2).

``:obstacleparameters x y z theta h w d`` places a box as jrl-walkgen's
``CollisionDetector`` does: (x, y, z) [m] is the middle of its front face at its
base, theta [deg] its yaw (the direction in which the robot crosses it), h, w,
d [m] its height, width (across the walk) and depth (along the walk). In the
obstacle frame the box spans [0, d] × [−w/2, w/2] × [0, h].

``:TimeDistributeParameters f1 f2 f3 f4`` (jrl-walkgen's
``TimeDistributeFactor``; ``:TimeDistributionParameters`` is accepted too)
times the control points of the two swings over the obstacle, in fifths of
their single support: the leading foot's toe reaches the front edge at
f1·Tss/5 and its heel leaves the back edge at f2·Tss/5; the trailing foot's at
f3·Tss/5 and f4·Tss/5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hwpg_cli.language.parser import ScriptState
from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec, parameter
from hwpg_cli.language.tokens import Location

HANDLER = "step-over planner"

OBSTACLE_ARGS = (
    Arg("x", float, "m"), Arg("y", float, "m"), Arg("z", float, "m", minimum=0.0, maximum=5.0),
    Arg("theta", float, "deg", minimum=-180.0, maximum=180.0),
    Arg("h", float, "m", positive=True, maximum=5.0), Arg("w", float, "m", positive=True, maximum=50.0),
    Arg("d", float, "m", positive=True, maximum=5.0),
)


def _apply_obstacle(state: ScriptState, values: tuple, loc: Location) -> None:
    # errors about the obstacle as a whole (its yaw, its absence) point at the command
    state.set("obstacleparameters", tuple(values), state.cmd_loc or loc)


REGISTRY.register(CommandSpec(
    name="obstacleparameters", args=OBSTACLE_ARGS, apply=_apply_obstacle,
    help="the box to step over (walk mode 2): middle of its front face at its base (x, y, z), yaw theta, "
         "height h, width w, depth d"), HANDLER)

TIME_DISTRIBUTION_DEFAULT = (2.0, 3.7, 1.0, 3.0)  # jrl-walkgen's StepOverPlanner constructor
parameter("TimeDistributeParameters",
          *(Arg(n, float, "Tss/5", positive=True, maximum=4.9) for n in ("f1", "f2", "f3", "f4")),
          default=TIME_DISTRIBUTION_DEFAULT, handler=HANDLER, aliases=("TimeDistributionParameters",),
          help="when the swings over the obstacle pass its edges, in fifths of their single support: the "
               "leading foot's toe reaches the front edge at f1, its heel leaves the back edge at f2; the "
               "trailing foot's at f3 and f4")


@dataclass(frozen=True)
class Obstacle:
    """A box on (or above) the ground.

    Attributes:
        x, y, z: middle of the front face at the box's base, world [m].
        theta: yaw [rad]: the box's x axis (depth) is the crossing direction.
        h, w, d: height, width and depth [m].
    """

    x: float
    y: float
    z: float
    theta: float
    h: float
    w: float
    d: float

    @classmethod
    def from_values(cls, values) -> Obstacle:
        """From the seven values of ``:obstacleparameters`` (theta in degrees)."""
        x, y, z, theta, h, w, d = (float(v) for v in values)
        return cls(x, y, z, math.radians(theta), h, w, d)

    @property
    def rotation(self) -> np.ndarray:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def center(self) -> np.ndarray:
        """Centre of the box, world [m]."""
        return np.array([self.x, self.y, self.z]) + self.rotation @ np.array([self.d / 2, 0.0, self.h / 2])

    @property
    def size(self) -> np.ndarray:
        """Full extents along the box's own axes (depth, width, height) [m]."""
        return np.array([self.d, self.w, self.h])

    @property
    def top(self) -> float:
        """Height of the top face above the ground [m]."""
        return self.z + self.h

    def to_local(self, points: ArrayLike) -> np.ndarray:
        """World points (…, 3) → obstacle frame (x along the crossing, from the front face)."""
        p = np.asarray(points, dtype=float) - np.array([self.x, self.y, self.z])
        return p @ self.rotation

    def corners(self) -> np.ndarray:
        """(8, 3) corners, world [m]: the base (front-right, front-left, back-left, back-right), then the top."""
        d, hw, h = self.d, self.w / 2, self.h
        local = np.array([[0, -hw, 0], [0, hw, 0], [d, hw, 0], [d, -hw, 0],
                          [0, -hw, h], [0, hw, h], [d, hw, h], [d, -hw, h]], dtype=float)
        return np.array([self.x, self.y, self.z]) + local @ self.rotation.T

    def row(self) -> np.ndarray:
        """(7,) x, y, z [m], theta [rad], h, w, d [m]: a row of ``/obstacles/box``."""
        return np.array([self.x, self.y, self.z, self.theta, self.h, self.w, self.d])

    def describe(self) -> str:
        return (f"{self.h:.3f} m high, {self.d:.3f} m deep, {self.w:.2f} m wide obstacle at x = {self.x:.3f} m")


def obstacle_from_state(state: ScriptState) -> Obstacle:
    """The script's obstacle, or a located error if walk mode 2 has none."""
    values = state.values.get("obstacleparameters")
    if values is None:
        raise state.error("walkmode", ":walkmode 2 (stepping over an obstacle) needs :obstacleparameters x y z "
                                      "theta h w d (expected the obstacle before the :stepseq)")
    return Obstacle.from_values(values)


def time_distribution(state: ScriptState) -> tuple[float, float, float, float]:
    """The four factors of ``:TimeDistributeParameters``, checked (f1 < f2 and f3 < f4)."""
    f = tuple(float(v) for v in state.values.get("TimeDistributeParameters", TIME_DISTRIBUTION_DEFAULT))
    for a, b, who in ((0, 1, "leading"), (2, 3, "trailing")):
        if not f[a] < f[b]:
            raise state.error("TimeDistributeParameters",
                              f":TimeDistributeParameters: the {who} foot reaches the front edge at "
                              f"{f[a]:g} and leaves the back edge at {f[b]:g} (expected f{a + 1} < f{b + 1}, "
                              "in fifths of the swing)")
    return f  # type: ignore[return-value]


def obstacle_datasets(obstacle: Obstacle) -> dict:
    """The ``/obstacles`` datasets of the trajectory file (docs/hdf5.md)."""
    return {
        "obstacles/box": (obstacle.row()[None, :], "m, m, m, rad, m, m, m", "world"),
        "obstacles/corners": (obstacle.corners()[None, :, :], "m", "world"),
    }
