"""The replay loop: place, settle, track ``/joints/q`` at the simulation step, record.

The plan is sampled every ``T`` (5 ms); pybullet steps every ``dt`` (1 ms). The
joint targets at a simulation step are the plan's joint positions and velocities
interpolated linearly between the two samples around it. The robot is measured
once per plan sample, on the simulation step closest to the sample time, so
every recorded dataset has the plan's N rows.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hwpg_cli.core.physics import GRAVITY
from hwpg_cli.errors import OptionError
from hwpg_cli.simulate.plan_input import PlanToReplay
from hwpg_cli.simulate.urdf import loadable_urdf
from hwpg_cli.simulate.verdict import FallDetector
from hwpg_cli.simulate.world import World

FEET_MODELS = ("box", "mesh")


#: the longest settling time before the plan [s] (longer only burns the CPU)
MAX_SETTLE = 60.0


@dataclass(frozen=True)
class ReplayOptions:
    """How to replay.

    Attributes:
        dt: simulation step [s].
        friction: Coulomb friction coefficient between the soles and the ground.
        settle: time the robot stands at ``/joints/q[0]`` before the plan starts [s].
        kp: pybullet position gain of the joint motors (fraction of the position
            error corrected per step).
        kd: pybullet velocity gain of the joint motors.
        solver_iterations: iterations of bullet's constraint solver per step.
        feet: ``"box"`` replaces the feet's collision meshes by boxes of the robot
            file's sole rectangle; ``"mesh"`` keeps the URDF's meshes.
        gui: open the pybullet window (paced to real time).
        fall_tail: simulated time kept after a fall is detected [s]; the rest of
            the plan is not simulated (its rows are NaN).
        robot_may_set: the settings a robot file's ``[replay]`` table may replace (those the
            user left at their defaults).
    """

    dt: float = 1e-3
    friction: float = 1.0
    settle: float = 0.5
    kp: float = 0.1
    kd: float = 1.0
    solver_iterations: int = 20
    feet: str = "box"
    gui: bool = False
    fall_tail: float = 0.5
    robot_may_set: tuple[str, ...] = ("kp", "kd", "solver_iterations")

    def check(self, control_period: float) -> None:
        if not 0 < self.dt <= control_period + 1e-12:
            raise OptionError(f"--dt {self.dt} s: expected 0 < dt <= the plan's control period {control_period} s")
        if self.friction <= 0:
            raise OptionError(f"--friction {self.friction}: expected > 0")
        if not 0 <= self.settle <= MAX_SETTLE:
            raise OptionError(f"--settle {self.settle} s: expected 0 to {MAX_SETTLE:g} s")
        if self.kp <= 0 or self.kd < 0:
            raise OptionError(f"--kp {self.kp} / --kd {self.kd}: expected kp > 0, kd >= 0")
        if self.feet not in FEET_MODELS:
            raise OptionError(f"--feet {self.feet!r}: expected one of {', '.join(FEET_MODELS)}")


@dataclass(eq=False)
class Recording:
    """What the replay measured, one row per plan sample (NaN where not simulated)."""

    time: np.ndarray
    base_position: np.ndarray  # (N, 3) [m]
    base_orientation: np.ndarray  # (N, 4) x y z w
    com: np.ndarray  # (N, 3) [m]
    cop: np.ndarray  # (N, 2) [m], both feet
    cop_left: np.ndarray
    cop_right: np.ndarray
    force_left: np.ndarray  # (N, 3) [N], ground on foot, world
    force_right: np.ndarray
    sole_left: np.ndarray  # (N, 3) [m]
    sole_right: np.ndarray
    other_contact_force: np.ndarray  # (N,) [N] normal force on links that are not feet
    joint_positions: np.ndarray  # (N, n_joints) [rad]
    simulated: np.ndarray  # (N,) bool
    weight: float = 0.0  # m g [N]
    mass: float = 0.0  # [kg]
    placement_offset: float = 0.0  # vertical shift applied to /joints/q[0] to touch the ground [m]
    fell_at: float = float("nan")  # [s]
    fall_reason: str = ""
    wall_time: float = 0.0  # [s] spent in the replay loop (settle included)
    simulated_time: float = 0.0  # [s] settle included
    extras: dict = field(default_factory=dict)

    @classmethod
    def empty(cls, time: np.ndarray, n_joints: int) -> Recording:
        n = time.shape[0]

        def nan(*shape):
            return np.full((n, *shape), np.nan)

        return cls(time=time.copy(), base_position=nan(3), base_orientation=nan(4), com=nan(3), cop=nan(2),
                   cop_left=nan(2), cop_right=nan(2), force_left=nan(3), force_right=nan(3), sole_left=nan(3),
                   sole_right=nan(3), other_contact_force=nan(), joint_positions=nan(n_joints),
                   simulated=np.zeros(n, bool))

    def store(self, k: int, s) -> None:
        self.base_position[k] = s.base_position
        self.base_orientation[k] = s.base_orientation
        self.com[k] = s.com
        self.cop[k] = s.cop_total
        self.cop_left[k] = s.cop["left"]
        self.cop_right[k] = s.cop["right"]
        self.force_left[k] = s.force["left"]
        self.force_right[k] = s.force["right"]
        self.sole_left[k] = s.sole_position["left"]
        self.sole_right[k] = s.sole_position["right"]
        self.other_contact_force[k] = s.other_contact_force
        self.joint_positions[k] = s.joint_positions
        self.simulated[k] = True


#: called after each recorded sample: (sample index, world, recording)
SampleHook = Callable[[int, World, Recording], None]


def replay(plan: PlanToReplay, options: ReplayOptions, on_sample: SampleHook | None = None,
           progress: Callable[[float], None] | None = None) -> Recording:
    """Replay ``plan`` in pybullet and return what was measured.

    Args:
        plan: the whole-body plan.
        options: simulation settings.
        on_sample: hook after each recorded sample (frames, GUI camera).
        progress: called with the fraction done, now and then.
    """
    options.check(plan.control_period)
    legs = {side: plan.robot.legs[side].joints for side in ("left", "right")}
    with loadable_urdf(plan.robot, options.feet) as (urdf, soles):
        world = World(urdf, plan.joint_names, soles, legs, friction=options.friction,
                      dt=options.dt, gui=options.gui, solver_iterations=options.solver_iterations)
    try:
        return _run(world, plan, options, on_sample, progress)
    finally:
        world.close()


def _run(world: World, plan: PlanToReplay, options: ReplayOptions, on_sample, progress) -> Recording:
    dt = options.dt
    n_joints = len(plan.joint_names)
    rec = Recording.empty(plan.time, n_joints)
    rec.mass = world.mass
    rec.weight = world.mass * GRAVITY
    q0 = world.place_on_ground(plan.q[0])
    rec.placement_offset = float(q0[2] - plan.q[0, 2])
    qj, vj = plan.q[:, 7:], plan.v[:, 6:]
    zeros = np.zeros(n_joints)
    detector = FallDetector(plan)
    wall0 = _time.perf_counter()
    pace = options.gui

    pacer = _Pacer(dt) if pace else None
    for _ in range(int(round(options.settle / dt))):
        world.hold_position(qj[0], zeros, options.kp, options.kd)
        world.step()
        if pacer is not None:
            pacer.tick()

    world.reset_contacts()
    if progress is not None:
        progress(0.0)
    t = plan.time
    t0, t_end = float(t[0]), float(t[-1])
    n_steps = int(np.floor((t_end - t0) / dt + 0.5))
    # the simulation step at which each plan sample is recorded
    record_step = np.rint((t - t0) / dt).astype(int)
    k_next = 0
    stop_at = n_steps
    last_report = 0.0
    for j in range(n_steps + 1):
        if j > 0:
            ts = t0 + j * dt
            i = min(int(np.searchsorted(t, ts, side="right")), plan.n - 1)
            i0 = max(i - 1, 0)
            span = t[i] - t[i0]
            a = 0.0 if span <= 0 else min(max((ts - t[i0]) / span, 0.0), 1.0)
            world.hold_position(qj[i0] + a * (qj[i] - qj[i0]), vj[i0] + a * (vj[i] - vj[i0]), options.kp, options.kd)
            world.step()
            world.accumulate_contacts()
            if pacer is not None:
                pacer.tick()
        while k_next < plan.n and record_step[k_next] <= j:
            s = world.measure()
            rec.store(k_next, s)
            if not np.isfinite(rec.fell_at):
                reason = detector.check(k_next, s.base_position, s.base_orientation)
                if reason:
                    rec.fell_at, rec.fall_reason = float(t[k_next]), reason
                    stop_at = min(n_steps, j + int(round(options.fall_tail / dt)))
            if on_sample is not None:
                on_sample(k_next, world, rec)
            k_next += 1
        if progress is not None and j - last_report >= 200:
            last_report = j
            progress(j / max(n_steps, 1))
        if j >= stop_at:
            break
    rec.wall_time = _time.perf_counter() - wall0
    rec.simulated_time = options.settle + (min(j, n_steps)) * dt
    if progress is not None:
        progress(1.0)
    return rec


class _Pacer:
    """Keeps a GUI replay at real-time pace (sleeps only when ahead of the wall clock)."""

    def __init__(self, dt: float):
        self.dt, self.steps, self.t0 = dt, 0, _time.perf_counter()

    def tick(self) -> None:
        self.steps += 1
        ahead = self.steps * self.dt - (_time.perf_counter() - self.t0)
        if ahead > 0.002:
            _time.sleep(ahead)
