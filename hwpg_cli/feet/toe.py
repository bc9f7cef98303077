"""The passive toe-joint gait (Stasse et al., section 6.1): toe parameters, toe feet, the KajitaToe algorithm.

``:SetAlgoForZmpTrajectory KajitaToe`` plans with the heel-to-toe ZMP reference
of :mod:`hwpg_cli.zmp.toe`, Kajita's preview control, these feet and the usual
realization (waist bound to the CoM, leg IK on the heel-lifted sole) and
second stage. The documentation is ``docs/toe-gait.md``.

**Toe angle.** The support foot of a forward step ends its single support on its
toes: from the first sample where the ZMP reference stays in the toe area
(between the toe joint and the toe tip) until the swing foot touches down (the
toe-only phase, where the body turns about the toe joint), the heel is lifted
and the foot turns about the toe joint line by the angle θ of the paper's
spring model (eqs. 12–14), integrated sample by sample:

    f = M·ẍ          the push of the CoM acceleration along the foot's x axis (12)
    τ = d·f          d: the ZMP ahead of the toe joint along the foot [m]      (13)
    τ = (Kp + Kd·s)·θ  the passive joint's spring and damper                   (14)

(eq. 14 as Kd·θ̇ + Kp·θ = τ, discretised exactly with τ constant over a control
period; the heel cannot go below the ground, θ ≥ 0). Eq. 13 is the paper's
planar moment: the lever is the ZMP's distance from the toe joint along the
sole and the force is M·ẍ. A literal 3-D cross product of those two vectors,
both along the foot, would vanish; taking the moment of the vertical reaction
M·g instead (physically the larger term) would make θ independent of ẍ, which
is not the paper's model. The CoM acceleration is stage 1's, so the feet are
finished by :meth:`ToeFeet.with_com`, which the pipeline calls after stage 1.

**Double support and swing.** The rear foot stays on its toes through the
double support, and θ goes on by eq. 14 with the torque held at its touch-down
value (the toe is still loaded until it leaves the ground), so that the foot
turns smoothly: a θ frozen at the touch-down stops the foot within one sample,
and the leg's deceleration puts a spike of several centimetres into the
multibody ZMP. Its swing keeps the polynomial feet's timing (x, y and yaw frozen
for 5 % of the single support, then quintic; the quartic height) applied to its
toe joint line. About that line the foot starts with the pitch and pitch rate it
left the ground with and is flat again by 60 % of the swing (a quintic). The toe
segment, flat on the ground while the foot is on its toes, stays level in the air
until the foot is flat (``toe_angle`` = pitch), so its tip is never below the toe
joint line; the toe line rises by the toe's length·sin(pitch) above the
polynomial path, so that the welded toe of the flat-footed model (the multibody
ZMP, ``hwpg simulate``) clears the ground too. The foot lands flat.

**Geometry.** Talos has rigid soles. ``robots/talos.toml`` describes the
modified Talos that this gait assumes, as the paper modified HRP-2: a passive
toe joint 6 cm behind the sole's front edge (the toe segment is the front
6 cm of the sole). The multibody model has no toe joint: as in the paper, the
multibody ZMP (and the second stage) are evaluated on the flat-footed model,
with the toe segment welded to the heel-lifted foot. Without a ``[toe]`` table the
toe joint is the sole's front edge with a toe of zero length (the only line
about which a rigid sole can turn); then eq. 13 has no lever and θ stays 0.

Parameters (robot file table ``[toe]``: ``position``, ``length``, ``kp``, ``kd``;
``:toeparameters`` overrides all four):

- position [m]: the toe joint's x in the sole frame; length [m]: toe joint to
  toe tip (the tip must be on the sole); kp [N·m/rad], kd [N·m·s/rad]: spring and
  damper (default 10 and 5, the paper's HRP-2 values);
- ``:toeslope`` (0.4): share of the single support in which the ZMP moves from
  the heel to the toe; ``:toehold`` (0.9): where it then stays, from the toe joint
  (0) to the toe tip (1).
"""

from __future__ import annotations

import math

import numpy as np

import hwpg_cli.core  # noqa: F401  (registers :singlesupporttime, read here and by the polynomial feet)
from hwpg_cli.com.base import ComTrajectory
from hwpg_cli.core.algorithms import Algorithm, register_algorithm
from hwpg_cli.core.context import StageContext
from hwpg_cli.feet.base import FeetTrajectories, FootTrajectory, ToeJoint, landed_until, register_foot_trajectory
from hwpg_cli.feet.polynomial import MODULATION, quintic_blend
from hwpg_cli.feet.toe_parameters import (  # noqa: F401  (re-exported: the toe gait's parameters)
    DEFAULT_HOLD,
    DEFAULT_KD,
    DEFAULT_KP,
    DEFAULT_SLOPE,
    HEEL_MARGIN,
    NAME,
    TOE_KEYS,
    ToeParameters,
    robot_toe_table,
    toe_parameters,
)
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import LEFT, Footstep, Pose2D, StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.kajita import cubic_blend

ALGORITHM = "KajitaToe"
#: a swing is a toe step when the swing foot lands at least this far ahead of the support foot [m]
MIN_TOE_STEP = 0.05
#: shares of the swing of a foot leaving its toes: its toe clears the ground by the first, it is flat by the second
SWING_SHARES = (0.15, 0.6)
#: the heel lifts once the ZMP reference is this far ahead of the toe joint (or on its hold point) [m]
LIFT_MARGIN = 0.01

# -- which swings are toe steps, where the feet's points are --------------------------------------


def forward_of(support: Pose2D, target: Pose2D) -> float:
    """How far ``target`` is ahead of ``support`` along the support foot's x axis [m]."""
    return math.cos(support.yaw) * (target.x - support.x) + math.sin(support.yaw) * (target.y - support.y)


def is_toe_step(step: Footstep) -> bool:
    """The swing foot lands at least :data:`MIN_TOE_STEP` ahead of the support foot."""
    return forward_of(step.support, step.target) >= MIN_TOE_STEP


def toe_steps(plan: StepPlan) -> list[bool]:
    """Which swings end with their support foot on its toes: forward steps, except the last swing.

    After the last swing no foot lifts off any more, so its support foot stays flat.
    """
    n = len(plan.steps)
    return [is_toe_step(st) and i < n - 1 for i, st in enumerate(plan.steps)]


def sole_point(pose: Pose2D, x: float, y: float = 0.0) -> np.ndarray:
    """World (x, y) of the point (x, y) of the sole frame of a flat foot at ``pose``."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.array([pose.x + c * x - s * y, pose.y + s * x + c * y])


def sole_centre_y(sole: SoleSpec) -> float:
    return 0.5 * (sole.ymin + sole.ymax)


def along(pose: Pose2D, xy: np.ndarray) -> np.ndarray:
    """(n,) x in the sole frame of a flat foot at ``pose`` of the world points ``xy`` (n, 2)."""
    return math.cos(pose.yaw) * (xy[:, 0] - pose.x) + math.sin(pose.yaw) * (xy[:, 1] - pose.y)


def toe_phases(plan: StepPlan, timeline: Timeline, zmp: np.ndarray, toe: ToeParameters) -> list[int | None]:
    """First sample of each swing's toe-only phase (support heel lifted), or None.

    The heel lifts at the first sample of the single support from which the ZMP
    reference (smoothed) stays in the toe area until touch-down.
    """
    out: list[int | None] = []
    for st, ph, toe_step in zip(plan.steps, timeline.swings, toe_steps(plan)):
        if not toe_step or ph.end > zmp.shape[0]:
            out.append(None)
            continue
        inside = along(st.support, zmp[ph.ss:ph.end]) >= toe.position + min(LIFT_MARGIN, toe.hold * toe.length) - 1e-12
        bad = np.flatnonzero(~inside)
        first = ph.ss + (int(bad[-1]) + 1 if bad.size else 0)
        out.append(first if first < ph.end else None)
    return out


def toe_angle(acc_fwd: np.ndarray, lever: np.ndarray, mass: float, toe: ToeParameters, period: float,
              hold: int = 0) -> np.ndarray:
    """Eqs. 12–14 integrated per sample from θ = 0: θ after each sample [rad].

    Args:
        acc_fwd: (n,) CoM acceleration along the foot's x during the toe-only phase [m/s²].
        lever: (n,) the ZMP ahead of the toe joint along the foot's x [m].
        mass: M [kg]; period: T [s].
        hold: samples of double support that follow (the foot still on its toes): the torque
            stays at its touch-down value, so that θ goes on smoothly until lift-off.

    Returns:
        (n + hold,) θ [rad].
    """
    a = math.exp(-period * toe.kp / toe.kd)
    tau = lever * mass * acc_fwd  # eqs. 12 and 13
    if hold:
        tau = np.concatenate((tau, np.full(hold, tau[-1] if tau.size else 0.0)))
    theta = np.empty(tau.shape[0])
    th = 0.0
    for k in range(tau.shape[0]):
        # eq. 14: Kd·θ̇ + Kp·θ = τ with τ constant over the period; the heel cannot enter the ground
        th = max(0.0, a * th + (1.0 - a) * tau[k] / toe.kp)
        theta[k] = th
    return theta


# -- the foot trajectories ----------------------------------------------------------------------


@register_foot_trajectory
class ToeFeet:
    """Polynomial swings about the toe line; the support foot of a forward step turns on its toes by θ."""

    name = NAME

    def __init__(self, step_height: float, toe: ToeParameters, mass: float):
        """
        Args:
            step_height: swing apex [m].
            toe: the toe parameters.
            mass: the robot's mass M of eq. 12 [kg].
        """
        self.step_height = step_height
        self.toe = toe
        self.mass = mass

    @classmethod
    def from_context(cls, ctx: StageContext) -> ToeFeet:
        spec = ctx.robot.spec
        return cls(ctx.params.step_height, toe_parameters(spec, ctx.state.values, ctx.state), float(ctx.robot.mass))

    def generate(self, plan: StepPlan, timeline: Timeline, sole: SoleSpec) -> FeetTrajectories:
        """The feet with flat supports (θ = 0): :meth:`with_com` turns them on their toes."""
        n = len(plan.steps)
        return self._build(plan, timeline, [None] * n, [None] * n)

    def with_com(self, feet: FeetTrajectories, com: ComTrajectory, plan: StepPlan,
                 timeline: Timeline) -> FeetTrajectories:
        """The feet of the toe gait for the stage-1 CoM ``com`` (a ComTrajectory of ``rows`` samples)."""
        rows = com.position.shape[0]
        zmp = com.zmp_reference
        phases = toe_phases(plan, timeline, zmp, self.toe)
        swings = timeline.swings
        angles: list[np.ndarray | None] = []
        for i, (st, k0) in enumerate(zip(plan.steps, phases)):
            if k0 is None:
                angles.append(None)
                continue
            ph = swings[i]
            lift = swings[i + 1].ss  # a toe step is never the last swing
            c, s = math.cos(st.support.yaw), math.sin(st.support.yaw)
            acc = c * com.acceleration[k0:ph.end, 0] + s * com.acceleration[k0:ph.end, 1]
            # the toe's own centre of pressure is on the toe: the lever is at most the toe's length
            lever = np.clip(along(st.support, zmp[k0:ph.end]) - self.toe.position, 0.0, self.toe.length)
            angles.append(toe_angle(acc, lever, self.mass, self.toe, timeline.period, hold=lift - ph.end))
        return self._build(plan, timeline, phases, angles).rows(rows)

    # -- geometry ---------------------------------------------------------------------------
    def _build(self, plan: StepPlan, timeline: Timeline, phases, angles) -> FeetTrajectories:
        N = timeline.total
        feet = {}
        for side in (LEFT, -LEFT):
            p0 = plan.initial(side)
            pos = np.zeros((N, 3))
            pos[:, 0], pos[:, 1] = p0.x, p0.y
            feet[side] = {"pos": pos, "yaw": np.full(N, p0.yaw), "pitch": np.zeros(N),
                          "contact": np.ones(N, dtype=bool)}
        # the pitch [rad] and its rate [rad/s] each foot has when it next lifts off
        lift_state = {LEFT: (0.0, 0.0), -LEFT: (0.0, 0.0)}
        T = timeline.period
        for i, (st, ph, until) in enumerate(zip(plan.steps, timeline.swings, landed_until(plan, timeline))):
            k0, th = phases[i], angles[i]
            if k0 is not None and th is not None:
                # on its toes from the toe phase until its own lift-off (the next swing's start)
                self._on_toes(feet[-st.side], slice(k0, k0 + th.shape[0]), st.support, th)
                rate = (th[-1] - th[-2]) / T if th.shape[0] > 1 else th[-1] / T
                lift_state[-st.side] = (float(th[-1]), float(rate))
            self._swing(feet[st.side], ph, st, T, *lift_state[st.side], until)
            lift_state[st.side] = (0.0, 0.0)
        trajs = {}
        for side, d in feet.items():
            # on its toes the toe segment is flat on the ground (θ = pitch); in the air it stays level
            # while the foot turns back to flat, so that its tip never goes below the toe joint line
            theta = np.maximum(d["pitch"], 0.0)
            joint = ToeJoint(self.toe.position, self.toe.length, self.toe.kp, self.toe.kd)
            trajs[side] = FootTrajectory(d["pos"], d["yaw"], d["pitch"], d["contact"], toe=joint, toe_angle=theta)
        return FeetTrajectories(left=trajs[LEFT], right=trajs[-LEFT])

    def _place(self, d: dict, sl: slice, line: np.ndarray, z: np.ndarray, yaw: np.ndarray, pitch: np.ndarray) -> None:
        """Sole frame origin = toe line point − R_z(yaw)·R_y(pitch)·(x_toe, 0, 0)."""
        xj = self.toe.position
        d["pos"][sl, 0] = line[:, 0] - np.cos(yaw) * xj * np.cos(pitch)
        d["pos"][sl, 1] = line[:, 1] - np.sin(yaw) * xj * np.cos(pitch)
        d["pos"][sl, 2] = z + xj * np.sin(pitch)
        d["yaw"][sl] = yaw
        d["pitch"][sl] = pitch

    def _on_toes(self, d: dict, sl: slice, pose: Pose2D, pitch: np.ndarray) -> None:
        n = pitch.shape[0]
        line = np.repeat(sole_point(pose, self.toe.position)[None, :], n, axis=0)
        self._place(d, sl, line, np.zeros(n), np.full(n, pose.yaw), pitch)

    def _swing(self, d: dict, ph, st: Footstep, period: float, theta0: float, rate0: float, until: int) -> None:
        """One swing of the toe joint line on the polynomial feet's path; the foot turns about it.

        A foot that leaves its toes at pitch ``theta0`` [rad] turning at ``rate0`` [rad/s] turns
        back to flat by 60 % of the swing (a quintic that starts at that pitch and rate and ends at
        rest); its toe line rises by the toe's length·sin(pitch) above the polynomial feet's path
        (fully from 15 % of the swing on), so that the toe clears the ground.
        """
        n, tss = ph.n_ss, st.tss
        t = np.arange(1, n + 1) * period
        M = MODULATION * tss
        E = 0.5 * (tss - M)
        bxy = quintic_blend((t - E) / M)
        u = np.clip(t / tss, 0.0, 1.0)
        z = 16.0 * self.step_height * u * u * (1.0 - u) ** 2
        yaw = st.start.yaw + (st.target.yaw - st.start.yaw) * cubic_blend((t - E) / M)
        if theta0 > 0.0:
            u0, u1 = SWING_SHARES
            r = np.clip(u / u1, 0.0, 1.0)
            pitch = theta0 * (1.0 - quintic_blend(r)) + rate0 * u1 * tss * _hermite_velocity(r)
            # The toe segment, which the flat-footed model welds to the pitched sole, is below the
            # ground by length·sin(pitch) while the foot rests on its toes; in the air the toe line
            # rises by that much above the polynomial path (fully from 15 % of the swing on), so
            # that the rigid foot of the multibody model and of the replay clears the ground.
            z = z + self.toe.length * np.sin(np.maximum(pitch, 0.0)) * quintic_blend(u / u0)
        else:
            pitch = np.zeros(n)
        a, b = sole_point(st.start, self.toe.position), sole_point(st.target, self.toe.position)
        line = a[None, :] + bxy[:, None] * (b - a)[None, :]
        sl = slice(ph.ss, ph.end)
        self._place(d, sl, line, z, yaw, pitch)
        d["contact"][sl] = False
        # after landing the foot stays flat on its target until it next moves (sample ``until``)
        rest = slice(ph.end, until)
        d["pos"][rest, 0], d["pos"][rest, 1], d["pos"][rest, 2] = st.target.x, st.target.y, 0.0
        d["yaw"][rest] = st.target.yaw
        d["pitch"][rest] = 0.0


def _hermite_velocity(s: np.ndarray) -> np.ndarray:
    """s − 6s³ + 8s⁴ − 3s⁵: unit slope at 0, zero value at 0 and 1, zero slope and curvature at 1."""
    return s * (1.0 + s * s * (-6.0 + s * (8.0 - 3.0 * s)))


register_algorithm(Algorithm(
    ALGORITHM, "passive toe-joint gait: heel-to-toe ZMP, support heel lifted by the toe angle of eqs. 12-14, "
               "preview control, second (multibody) stage",
    zmp_reference="Kajita toe heuristic", feet=NAME, posture="waist bound to the CoM"))
