"""The pybullet world of a replay: ground, robot, joint map and measurements.

Frames: pybullet places a base by its **inertial** frame; everything here
speaks the URDF base frame (the waist of ``/joints/q``) and converts with the
base's local inertial pose (``getDynamicsInfo(body, -1)[3:5]``).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hwpg_cli.core.physics import GRAVITY
from hwpg_cli.errors import RobotFileError
from hwpg_cli.simulate.quiet import import_pybullet, native_output_silenced

#: gap left between the lowest sole point and the ground when placing the robot [m]
PLACEMENT_CLEARANCE = 1e-4


@dataclass(frozen=True, eq=False)
class Sample:
    """What one measurement returns (world frame, SI units)."""

    base_position: np.ndarray  # (3,) URDF base frame origin [m]
    base_orientation: np.ndarray  # (4,) x y z w
    com: np.ndarray  # (3,) [m]
    force: dict[str, np.ndarray]  # side → (3,) contact force on the foot [N]
    cop: dict[str, np.ndarray]  # side → (2,) centre of pressure [m], NaN without contact
    cop_total: np.ndarray  # (2,) [m]
    normal_total: float  # sum of the feet's normal forces [N]
    other_contact_force: float  # normal force on links that are not feet [N]
    sole_position: dict[str, np.ndarray]  # side → (3,) sole frame origin [m]
    joint_positions: np.ndarray  # (n_joints,) [rad]
    base_z_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)  # the base's z axis in the world


class World:
    """A pybullet client holding the ground and one robot.

    Args:
        urdf: loadable URDF (absolute mesh paths, see :mod:`hwpg_cli.simulate.urdf`).
        joint_names: actuated joints, in the plan's order.
        sole_frames: side → (moving link carrying the sole frame, fixed offsets
            ``[(xyz, quat), ...]`` from it to the sole frame), see
            :func:`hwpg_cli.simulate.urdf.fixed_link_offsets`.
        leg_joints: side → leg joint names (the last one carries the foot).
        friction: Coulomb friction coefficient of the sole-ground contact.
        dt: simulation step [s].
        gui: open the pybullet window instead of running headless.
        solver_iterations: iterations of bullet's constraint solver per step.
    """

    def __init__(self, urdf: Path, joint_names, sole_frames: dict[str, tuple[str, list]],
                 leg_joints: dict[str, tuple[str, ...]], friction: float = 1.0, dt: float = 1e-3,
                 gui: bool = False, solver_iterations: int = 20):
        p = import_pybullet()
        import pybullet_data

        self.p = p
        self.dt = dt
        with native_output_silenced():
            self.client = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise RobotFileError("pybullet could not open a window (no display?); run without --gui")
        c = self.client
        try:
            p.resetSimulation(physicsClientId=c)
            p.setGravity(0, 0, -GRAVITY, physicsClientId=c)
            p.setPhysicsEngineParameter(fixedTimeStep=dt, numSolverIterations=solver_iterations,
                                        numSubSteps=0, physicsClientId=c)
            if gui:
                p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
            with native_output_silenced():
                self.plane = p.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"), physicsClientId=c)
                try:
                    self.body = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
                except p.error as exc:
                    raise RobotFileError(f"pybullet cannot load the robot model {urdf.name} ({exc})") from exc
            p.changeDynamics(self.plane, -1, lateralFriction=friction, physicsClientId=c)
            self._map_joints(joint_names, sole_frames, leg_joints)
            for link in range(-1, p.getNumJoints(self.body, physicsClientId=c)):
                # bullet multiplies the two bodies' coefficients: the plane carries mu
                p.changeDynamics(self.body, link, lateralFriction=1.0, physicsClientId=c)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ set-up

    def _map_joints(self, joint_names, sole_frames, leg_joints) -> None:
        p, c, b = self.p, self.client, self.body
        by_name: dict[str, int] = {}
        link_by_name: dict[str, int] = {}
        self.parent: dict[int, int] = {}
        info = {}
        for i in range(p.getNumJoints(b, physicsClientId=c)):
            ji = p.getJointInfo(b, i, physicsClientId=c)
            by_name[ji[1].decode()] = i
            link_by_name[ji[12].decode()] = i
            self.parent[i] = ji[16]
            info[i] = ji
        missing = [n for n in joint_names if n not in by_name]
        if missing:
            raise RobotFileError(f"the URDF has no joint(s) {', '.join(missing[:5])} named in /joints")
        self.joint_indices = [by_name[n] for n in joint_names]
        bad = [n for n, i in zip(joint_names, self.joint_indices)
               if info[i][2] not in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC)]
        if bad:
            raise RobotFileError(f"joint(s) {', '.join(bad)} are not revolute or prismatic in pybullet")
        #: effort limits from the URDF [N·m]
        self.effort = np.array([info[i][10] for i in self.joint_indices], float)
        self._effort_list = self.effort.tolist()
        self.set_gains(0.1, 1.0)
        self.lower = np.array([info[i][8] for i in self.joint_indices], float)
        self.upper = np.array([info[i][9] for i in self.joint_indices], float)
        self.sole_links: dict[str, int] = {}
        self.sole_offsets: dict[str, tuple] = {}
        for side, (name, chain) in sole_frames.items():
            if name not in link_by_name:
                raise RobotFileError(f"the URDF has no link {name!r} (carrying the {side} sole frame)")
            self.sole_links[side] = link_by_name[name]
            pos, orn = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)
            for xyz, quat in chain:
                pos, orn = p.multiplyTransforms(pos, orn, xyz, quat)
            self.sole_offsets[side] = (pos, orn)
        # a contact belongs to a foot if its link is below the foot's last leg joint
        self.foot_of_link: dict[int, str] = {}
        for side, joints in leg_joints.items():
            ankle = by_name.get(joints[-1]) if joints else None
            if ankle is None:
                raise RobotFileError(f"the URDF has no joint {joints[-1] if joints else '?'} ({side} leg)")
            for link in info:
                j = link
                while j != -1:
                    if j == ankle:
                        self.foot_of_link[link] = side
                        break
                    j = self.parent[j]
        self.links = list(range(p.getNumJoints(b, physicsClientId=c)))
        self.masses = np.array([p.getDynamicsInfo(b, i, physicsClientId=c)[0] for i in [-1] + self.links])
        self.mass = float(self.masses.sum())
        dyn = p.getDynamicsInfo(b, -1, physicsClientId=c)
        self.base_inertial = (tuple(dyn[3]), tuple(dyn[4]))
        self._base_inertial_inv = p.invertTransform(*self.base_inertial)
        self.reset_contacts()

    def set_state(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Teleport the robot to configuration ``q`` (pinocchio order), at rest unless ``v`` is given."""
        p, c, b = self.p, self.client, self.body
        pos, orn = p.multiplyTransforms(q[:3].tolist(), q[3:7].tolist(), *self.base_inertial)
        p.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=c)
        vj = np.zeros(len(self.joint_indices)) if v is None else v[6:]
        for i, qi, vi in zip(self.joint_indices, q[7:], vj):
            p.resetJointState(b, i, float(qi), float(vi), physicsClientId=c)
        if v is not None:
            R = np.array(p.getMatrixFromQuaternion(q[3:7].tolist())).reshape(3, 3)
            lin, ang = R @ v[:3], R @ v[3:6]
            r = np.array(pos) - q[:3]
            p.resetBaseVelocity(b, (lin + np.cross(ang, r)).tolist(), ang.tolist(), physicsClientId=c)
        else:
            p.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def lowest_sole_gap(self) -> float:
        """Signed distance from the feet's collision shapes to the ground [m] (negative: penetration)."""
        p, c = self.p, self.client
        gap = np.inf
        for link in self.foot_of_link:
            for pt in p.getClosestPoints(self.body, self.plane, 0.5, linkIndexA=link, physicsClientId=c):
                gap = min(gap, pt[8])
        return float(gap)

    def place_on_ground(self, q: np.ndarray) -> np.ndarray:
        """Shift ``q`` vertically so that the feet touch the ground; return the shifted ``q``."""
        q = q.copy()
        self.set_state(q)
        gap = self.lowest_sole_gap()
        if np.isfinite(gap):
            q[2] += PLACEMENT_CLEARANCE - gap
            self.set_state(q)
        return q

    # ------------------------------------------------------------------ control

    def set_gains(self, kp: float, kd: float) -> None:
        """The motor gains of :meth:`hold_position` (pybullet's ``positionGain``, ``velocityGain``)."""
        n = len(self.joint_indices)
        self._gains = ([kp] * n, [kd] * n)

    def hold_position(self, q_target, v_target) -> None:
        """Joint position control (pybullet's velocity-level motor), bounded by the URDF efforts.

        Targets are sequences of floats (lists are read fastest by pybullet), one per joint.
        """
        p = self.p
        p.setJointMotorControlArray(self.body, self.joint_indices, p.POSITION_CONTROL,
                                    targetPositions=q_target, targetVelocities=v_target,
                                    forces=self._effort_list, positionGains=self._gains[0],
                                    velocityGains=self._gains[1], physicsClientId=self.client)

    def disable_motors(self) -> None:
        """Switch off pybullet's default velocity motors (needed before torque control)."""
        p = self.p
        p.setJointMotorControlArray(self.body, self.joint_indices, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self.joint_indices), physicsClientId=self.client)

    def apply_torques(self, tau: np.ndarray) -> None:
        p = self.p
        p.setJointMotorControlArray(self.body, self.joint_indices, p.TORQUE_CONTROL, forces=tau,
                                    physicsClientId=self.client)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = self.p.getJointStates(self.body, self.joint_indices, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def step(self) -> None:
        self.p.stepSimulation(physicsClientId=self.client)

    # ------------------------------------------------------------------ measuring

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.p
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        pos, orn = p.multiplyTransforms(pos, orn, *self._base_inertial_inv)
        return np.array(pos), np.array(orn)

    def reset_contacts(self) -> None:
        """Start a new averaging interval of the contact forces."""
        self._acc = {side: [0.0] * 6 for side in self.sole_links}
        self._acc_other = 0.0
        self._acc_steps = 0

    def accumulate_contacts(self) -> None:
        """Add the current contact forces to the averaging interval (call after each step)."""
        acc, feet = self._acc, self.foot_of_link
        for pt in self.p.getContactPoints(self.body, self.plane, physicsClientId=self.client):
            fn = pt[9]
            side = feet.get(pt[3])
            if side is None:
                self._acc_other += fn
                continue
            a = acc[side]
            x, y = pt[6][0], pt[6][1]
            n, d1, d2 = pt[7], pt[11], pt[13]
            f1, f2 = pt[10], pt[12]
            a[0] += fn
            a[1] += fn * x
            a[2] += fn * y
            a[3] += fn * n[0] + f1 * d1[0] + f2 * d2[0]
            a[4] += fn * n[1] + f1 * d1[1] + f2 * d2[1]
            a[5] += fn * n[2] + f1 * d1[2] + f2 * d2[2]
        self._acc_steps += 1

    def measure(self) -> Sample:
        """The robot's state now, and the contact forces averaged since the last measurement.

        Contact forces and centres of pressure are averaged over the simulation steps
        accumulated by :meth:`accumulate_contacts` (impulse-weighted: the mean
        force, and the CoP of the total impulse), which is what a force sensor
        sampled at the plan's rate would see; instantaneous solver forces chatter.
        """
        p, c, b = self.p, self.client, self.body
        inertial = p.getBasePositionAndOrientation(b, physicsClientId=c)
        pos, orn = p.multiplyTransforms(*inertial, *self._base_inertial_inv)
        base_pos, base_orn = np.array(pos), np.array(orn)
        inertial_pos = inertial[0]
        states = p.getLinkStates(b, self.links, physicsClientId=c)
        link_com = np.array([inertial_pos] + [s[0] for s in states])
        com = self.masses @ link_com / self.mass
        sole_pos = {}
        for side, link in self.sole_links.items():
            s = states[link]
            sole_pos[side] = np.array(p.multiplyTransforms(s[4], s[5], *self.sole_offsets[side])[0])
        if self._acc_steps == 0:
            self.accumulate_contacts()
        force, cop, normal = {}, {}, 0.0
        steps = self._acc_steps
        mx_total = my_total = 0.0
        for side in self.sole_links:
            fn, mx, my, fx, fy, fz = self._acc[side]
            force[side] = np.array([fx, fy, fz]) / steps
            cop[side] = np.array([mx / fn, my / fn]) if fn > 1e-9 else np.full(2, np.nan)
            normal += fn
            mx_total += mx
            my_total += my
        cop_total = np.array([mx_total / normal, my_total / normal]) if normal > 1e-9 else np.full(2, np.nan)
        n_total = normal / steps
        other = self._acc_other / steps
        self.reset_contacts()
        qj = np.array([s[0] for s in p.getJointStates(b, self.joint_indices, physicsClientId=c)])
        m = p.getMatrixFromQuaternion(orn)  # row-major 3 x 3
        return Sample(base_pos, base_orn, com, force, cop, cop_total, float(n_total), float(other), sole_pos, qj,
                      (m[2], m[5], m[8]))

    def close(self) -> None:
        with contextlib.suppress(Exception):  # already disconnected
            self.p.disconnect(physicsClientId=self.client)
