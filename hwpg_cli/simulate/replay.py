"""The replay loop: place, settle, track ``/joints/q`` at the simulation step, record.

The plan is sampled every ``T`` (5 ms); pybullet steps every ``dt`` (2 ms). The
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
from hwpg_cli.simulate.weld import still_joints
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
        weld_still: weld the joints outside the legs that the plan does not move
            (:mod:`hwpg_cli.simulate.weld`); False keeps a motor on every joint.
    """

    dt: float = 2e-3
    friction: float = 1.0
    settle: float = 0.5
    kp: float = 0.1
    kd: float = 1.0
    solver_iterations: int = 20
    feet: str = "box"
    gui: bool = False
    fall_tail: float = 0.5
    robot_may_set: tuple[str, ...] = ("kp", "kd", "solver_iterations", "dt", "still_joints")
    weld_still: bool = True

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
    welded: tuple[str, ...] = ()  # joints the plan does not move, welded (no motor) [see weld.py]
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

    def store(self, k: int, s, joint_positions: np.ndarray) -> None:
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
        self.joint_positions[k] = joint_positions
        self.simulated[k] = True


#: called after each recorded sample: (sample index, world, recording)
SampleHook = Callable[[int, World, Recording], None]

#: simulation steps whose joint targets are interpolated at once (bounds the memory of long walks)
TARGET_CHUNK = 500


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
    welded = (still_joints(plan.q[:, 7:], plan.joint_names, never=[j for js in legs.values() for j in js])
              if options.weld_still else {})
    moving = np.array([i for i, n in enumerate(plan.joint_names) if n not in welded], int)
    with loadable_urdf(plan.robot, options.feet, weld=welded) as (urdf, soles):
        world = World(urdf, [plan.joint_names[i] for i in moving], soles, legs, friction=options.friction,
                      dt=options.dt, gui=options.gui, solver_iterations=options.solver_iterations)
    try:
        world.set_gains(options.kp, options.kd)
        rec = Recording.empty(plan.time, len(plan.joint_names))
        rec.welded = tuple(welded)
        return _run(world, _Track(plan, moving, options.dt), rec, options, on_sample, progress)
    finally:
        world.close()


@dataclass(frozen=True, eq=False)
class _Track:
    """The plan as the loop tracks it: the moving joints' columns, and which step records which sample.

    Attributes:
        plan: the plan.
        moving: columns of ``q[:, 7:]`` with a motor (the others are welded).
        dt: simulation step [s].
    """

    plan: PlanToReplay
    moving: np.ndarray
    dt: float

    @property
    def n_steps(self) -> int:
        t = self.plan.time
        return int(np.floor((t[-1] - t[0]) / self.dt + 0.5))

    @property
    def record_step(self) -> np.ndarray:
        """(N,) the simulation step at which each plan sample is measured."""
        t = self.plan.time
        return np.rint((t - t[0]) / self.dt).astype(int)

    def q_moving(self, k: int) -> np.ndarray:
        """``/joints/q[k]``: the base pose and the moving joints only (the configuration pybullet knows)."""
        q = self.plan.q[k]
        return np.concatenate([q[:7], q[7:][self.moving]])

    def targets(self, first: int, last: int) -> tuple[list, list]:
        """Joint position and velocity targets of steps ``first`` … ``last - 1``, as lists of rows.

        Linear interpolation between the two plan samples around each step time,
        vectorised over the steps (one list conversion, not one numpy call a step).
        """
        t = self.plan.time
        ts = t[0] + np.arange(first, last) * self.dt
        i = np.minimum(np.searchsorted(t, ts, side="right"), self.plan.n - 1)
        i0 = np.maximum(i - 1, 0)
        span = t[i] - t[i0]
        a = np.where(span > 0, np.clip((ts - t[i0]) / np.where(span > 0, span, 1.0), 0.0, 1.0), 0.0)[:, None]
        qj, vj = self.plan.q[:, 7:][:, self.moving], self.plan.v[:, 6:][:, self.moving]
        return (qj[i0] + a * (qj[i] - qj[i0])).tolist(), (vj[i0] + a * (vj[i] - vj[i0])).tolist()


def _settle(world: World, track: _Track, options: ReplayOptions, pacer: _Pacer | None) -> None:
    """Hold ``/joints/q[0]`` for ``options.settle`` seconds."""
    q0 = track.plan.q[0, 7:][track.moving].tolist()
    zeros = [0.0] * len(q0)
    for _ in range(int(round(options.settle / options.dt))):
        world.hold_position(q0, zeros)
        world.step()
        if pacer is not None:
            pacer.tick()


def _run(world: World, track: _Track, rec: Recording, options: ReplayOptions, on_sample, progress) -> Recording:
    plan, dt = track.plan, options.dt
    rec.mass, rec.weight = world.mass, world.mass * GRAVITY
    q0 = world.place_on_ground(track.q_moving(0))
    rec.placement_offset = float(q0[2] - plan.q[0, 2])
    recorder = _Recorder(plan, track, rec, world, on_sample)
    wall0 = _time.perf_counter()
    pacer = _Pacer(dt) if options.gui else None
    _settle(world, track, options, pacer)
    world.reset_contacts()
    if progress is not None:
        progress(0.0)
    n_steps, j = track.n_steps, 0
    tail = int(round(options.fall_tail / dt))
    stop_at = min(n_steps, tail) if recorder.record(0) else n_steps
    for first in range(1, n_steps + 1, TARGET_CHUNK):
        q_targets, v_targets = track.targets(first, min(first + TARGET_CHUNK, n_steps + 1))
        for j, qt, vt in zip(range(first, n_steps + 1), q_targets, v_targets):
            world.hold_position(qt, vt)
            world.step()
            world.accumulate_contacts()
            if pacer is not None:
                pacer.tick()
            if recorder.record(j):
                stop_at = min(n_steps, j + tail)
            if j >= stop_at:
                break
        if progress is not None:
            progress(j / max(n_steps, 1))
        if j >= stop_at:
            break
    rec.wall_time = _time.perf_counter() - wall0
    rec.simulated_time = options.settle + min(j, n_steps) * dt
    if progress is not None:
        progress(1.0)
    return rec


class _Recorder:
    """Measures the samples due at a simulation step, stores them, and watches for a fall."""

    def __init__(self, plan: PlanToReplay, track: _Track, rec: Recording, world: World, on_sample):
        self.plan, self.rec, self.world, self.on_sample = plan, rec, world, on_sample
        self.moving = track.moving
        self.record_step = track.record_step
        self.detector = FallDetector(plan)
        self.still = plan.q[0, 7:].copy()  # the welded joints' positions (the moving ones are overwritten)
        self.k_next = 0

    def record(self, j: int) -> bool:
        """Measure every sample due at step ``j``; True when a fall is detected now."""
        fell, rec = False, self.rec
        while self.k_next < self.plan.n and self.record_step[self.k_next] <= j:
            k, s = self.k_next, self.world.measure()
            joints = self.still.copy()
            joints[self.moving] = s.joint_positions
            rec.store(k, s, joints)
            if not np.isfinite(rec.fell_at):
                reason = self.detector.check(k, s.base_position, s.base_orientation, s.base_z_axis)
                if reason:
                    rec.fell_at, rec.fall_reason = float(self.plan.time[k]), reason
                    fell = True
            if self.on_sample is not None:
                self.on_sample(k, self.world, rec)
            self.k_next += 1
        return fell


class _Pacer:
    """Keeps a GUI replay at real-time pace (sleeps only when ahead of the wall clock)."""

    def __init__(self, dt: float):
        self.dt, self.steps, self.t0 = dt, 0, _time.perf_counter()

    def tick(self) -> None:
        self.steps += 1
        ahead = self.steps * self.dt - (_time.perf_counter() - self.t0)
        if ahead > 0.002:
            _time.sleep(ahead)
