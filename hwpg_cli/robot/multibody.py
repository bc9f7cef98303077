"""A multibody robot: the pinocchio model, its reference pose on the ground, its legs.

Built once per plan from a :class:`RobotSpec`; every name the robot file gives
is checked against the model, with the valid names in the error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir, example_robot_data_version
from hwpg_cli.robot.model_paths import resolve_model_path
from hwpg_cli.robot.robot_file import SIDES, RobotSpec


@dataclass(frozen=True)
class Leg:
    """A leg in the model.

    Attributes:
        side: ``"left"`` or ``"right"``.
        joint_names: hip to ankle.
        joint_ids: pinocchio joint ids.
        q_idx: indices of the leg joints in the configuration vector.
        v_idx: indices in the velocity vector.
        sole_frame_id: pinocchio frame id of the sole.
        sole_frame_name: its name (``hwpg_<side>_sole`` when the robot file gives an offset).
    """

    side: str
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_idx: np.ndarray
    v_idx: np.ndarray
    sole_frame_id: int
    sole_frame_name: str


@dataclass(frozen=True)
class ArmSwing:
    """Arm-swing joints with their hand-x sensitivity at the reference pose [m/rad]."""

    q_idx: dict[str, int]
    dx_dq: dict[str, float]


class MultibodyRobot:
    """The pinocchio model of a robot and what hwpg derives from it.

    Attributes:
        spec: the robot file.
        model: pinocchio model with a free-flyer root.
        q_ref: reference configuration with the soles on the ground (world z = 0).
        legs: ``{"left": Leg, "right": Leg}``.
        mass: total mass [kg].
        urdf_path: the URDF file.
    """

    #: a multibody model (:func:`hwpg_cli.core.context.is_multibody`); a PointMassRobot says False
    multibody = True

    def __init__(self, spec: RobotSpec):
        import pinocchio as pin

        self.spec = spec
        self.urdf_path = resolve_model_path(spec.urdf, spec.base_dir, spec.source, "model.urdf")
        self.srdf_path = resolve_model_path(spec.srdf, spec.base_dir, spec.source, "model.srdf") if spec.srdf else None
        try:
            self.model = pin.buildModelFromUrdf(str(self.urdf_path), pin.JointModelFreeFlyer())
            if self.srdf_path is not None:
                pin.loadReferenceConfigurations(self.model, str(self.srdf_path))
        except Exception as exc:  # noqa: BLE001 - pinocchio raises plain exceptions
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise RobotFileError(f"{spec.source}: cannot load {spec.urdf}: {first}") from None
        q_pose = self._reference_configuration()
        self.legs = {side: self._leg(side) for side in SIDES}
        self.data = self.model.createData()  # after the sole frames are added
        self.q_pose = q_pose
        self.arm_swing = self._arm_swing()
        self.mass = float(sum(i.mass for i in self.model.inertias))
        self.q_ref = self._on_ground(q_pose)
        erd = f"example-robot-data {example_robot_data_version()}" if _in_erd(self.urdf_path) else str(self.urdf_path)
        self.model_label = f"{spec.urdf} ({erd})"

    def _reference_configuration(self) -> np.ndarray:
        import pinocchio as pin

        spec = self.spec
        if not spec.reference_joints:
            poses = [entry.key() for entry in self.model.referenceConfigurations]
            if spec.reference_pose not in poses:
                raise RobotFileError(f"{spec.source}: model.reference_pose {spec.reference_pose!r} is not in "
                                     f"{spec.srdf} (expected one of: {', '.join(poses) or 'none'})")
            return np.array(self.model.referenceConfigurations[spec.reference_pose])
        q = pin.neutral(self.model)
        for name, value in spec.reference_joints.items():
            jid = self._joint_id(name, "model.reference_pose")
            if self.model.joints[jid].nq != 1 or jid == 1:
                raise RobotFileError(f"{spec.source}: model.reference_pose.{name}: not a 1-dof joint (expected the "
                                     "value of a revolute or prismatic joint)")
            q[self.model.joints[jid].idx_q] = value
        return q

    # -- checks of the robot file against the model -------------------------------------------
    def _joint_id(self, name: str, key: str) -> int:
        if not self.model.existJointName(name):
            valid = ", ".join(self.model.names[2:])  # not universe, not the free flyer
            raise RobotFileError(f"{self.spec.source}: {key}: no joint {name!r} in {self.spec.urdf} "
                                 f"(expected one of: {valid})")
        return self.model.getJointId(name)

    def _frame_id(self, name: str, key: str) -> int:
        if not self.model.existFrame(name):
            valid = ", ".join(f.name for f in self.model.frames
                              if f.type.name in ("BODY", "FIXED_JOINT", "OP_FRAME") and f.name != "universe")
            raise RobotFileError(f"{self.spec.source}: {key}: no frame {name!r} in {self.spec.urdf} "
                                 f"(expected one of: {valid})")
        return self.model.getFrameId(name)

    def _leg(self, side: str) -> Leg:
        ls = self.spec.legs[side]
        ids = tuple(self._joint_id(n, f"legs.{side}.joints") for n in ls.joints)
        q_idx = np.array([self.model.joints[j].idx_q for j in ids])
        v_idx = np.array([self.model.joints[j].idx_v for j in ids])
        bad = [n for n, j in zip(ls.joints, ids) if self.model.joints[j].nq != 1 or j == 1]
        if bad:
            raise RobotFileError(f"{self.spec.source}: legs.{side}.joints: {bad[0]!r} is not a 1-dof joint "
                                 "(expected the leg's revolute joints, hip to ankle)")
        fid = self._frame_id(ls.sole_frame, f"legs.{side}.sole_frame")
        name = ls.sole_frame
        if ls.has_offset:
            fid, name = self._add_sole_frame(side, fid, ls.sole_offset), f"hwpg_{side}_sole"
        return Leg(side, ls.joints, ids, q_idx, v_idx, fid, name)

    def _add_sole_frame(self, side: str, parent: int, offset: tuple[float, ...]) -> int:
        """A frame at ``offset`` (x, y, z [m], roll, pitch, yaw [rad]) of frame ``parent``."""
        import pinocchio as pin

        f = self.model.frames[parent]
        local = pin.SE3(pin.rpy.rpyToMatrix(*offset[3:]), np.array(offset[:3]))
        return self.model.addFrame(pin.Frame(f"hwpg_{side}_sole", f.parentJoint, parent, f.placement * local,
                                             pin.FrameType.OP_FRAME))

    def _arm_swing(self) -> ArmSwing | None:
        import pinocchio as pin

        a = self.spec.arm_swing
        if a is None:
            return None
        q = self.q_pose
        q_idx, dx = {}, {}
        arms = (("left", a.left_joint, a.left_hand_frame), ("right", a.right_joint, a.right_hand_frame))
        for side, joint, hand in arms:
            jid = self._joint_id(joint, f"arm_swing.{side}_joint")
            fid = self._frame_id(hand, f"arm_swing.{side}_hand_frame")
            iq = self.model.joints[jid].idx_q
            # hand x per radian of the swing joint, in the waist frame, by central difference
            xs = []
            for dq in (-1e-5, 1e-5):
                qq = q.copy()
                qq[iq] += dq
                pin.framesForwardKinematics(self.model, self.data, qq)
                xs.append(self.data.oMf[fid].translation[0])
            d = (xs[1] - xs[0]) / 2e-5
            if abs(d) < 1e-3:
                raise RobotFileError(f"{self.spec.source}: arm_swing.{side}_joint {joint!r} does not move "
                                     f"{hand!r} along x at the reference pose (expected a swing joint)")
            q_idx[side], dx[side] = iq, d
        return ArmSwing(q_idx, dx)

    def _on_ground(self, q: np.ndarray) -> np.ndarray:
        """Shift the free flyer so that the soles' mean height is 0 (the world ground)."""
        import pinocchio as pin

        q = q.copy()
        q[:2] = 0.0
        pin.framesForwardKinematics(self.model, self.data, q)
        z = np.mean([self.data.oMf[leg.sole_frame_id].translation[2] for leg in self.legs.values()])
        q[2] -= z
        return q

    # -- quantities of the reference pose -------------------------------------------------------
    def sole_placements(self, q: np.ndarray):
        """(left, right) sole SE3 placements of configuration ``q``."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, q)
        return tuple(self.data.oMf[self.legs[s].sole_frame_id].copy() for s in SIDES)

    def com(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        return pin.centerOfMass(self.model, self.data, q).copy()

    def actuated_names(self) -> list[str]:
        return list(self.model.names[2:])

    def joint_names(self) -> list[str]:
        return list(self.model.names[1:])

    @property
    def path(self) -> Path:
        return self.urdf_path


def _in_erd(path: Path) -> bool:
    try:
        return Path(path).resolve().is_relative_to(example_robot_data_dir().resolve())
    except ModelFilesNotFound:
        return False
