"""How fast and how far a swing foot may pitch (``:omega``), from the model's ankle joints.

The ankle pitch joint of a leg is found in the model, not named in the robot
file: the revolute joint nearest the sole whose axis, in the reference pose, is
the sole frame's y axis (within :data:`AXIS_TOLERANCE`). Its position limits
bound ``|ω|`` (the foot turns by +ω then −ω relative to its flat pose, and the
ankle turns with it); its velocity limit sets how long the turn takes.

The pitch profile (:func:`pitch_profile`) is three smooth steps: 0 → ω over
``D = Tss/4``, ω → −ω over ``Tss/2``, −ω → 0 over ``D``, each ``10u³ − 15u⁴ +
6u⁵`` (zero velocity and acceleration at its ends): the slowest the single
support allows (jrl-walkgen turns in ``0.05·Tss`` with cubics: on Talos, a 10°
turn in 39 ms took an ankle to 10.3 rad/s and the multibody ZMP 155 mm off).
Its fastest rate is ``1.875·ω/D = 7.5·ω/Tss``; it must stay within
:data:`PITCH_SHARE` of the ankle's velocity limit (the rest is left to the
leg's own motion, which turns the shank), so the limit gives the shortest
single support for an ``ω`` (:func:`shortest_single_support`), and a shorter
one is refused before planning, located at ``:omega`` (exit 3).

The range from the reference pose is only necessary: in a walk the ankle pitch
also follows the leg's own motion (on Talos's listing 1 it swings −0.38…+0.31
rad about the reference with flat feet), and the foot's pitch adds to it. So
the realized posture's ankles are checked too (:func:`omega_refusal`): an ankle
pitch past its limit while ``:omega`` turns the foot is refused located at
``:omega`` (exit 3), with the largest ``|ω|`` these steps allow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hwpg_cli.errors import EXIT_REJECTED, ScriptError
from hwpg_cli.language.tokens import Location

#: largest angle between a joint's axis and the sole's y axis for it to be the ankle pitch [rad]
AXIS_TOLERANCE = math.radians(10.0)
#: share of the ankle's velocity limit the foot's pitch may use
PITCH_SHARE = 0.5
#: the fastest rate of 10u³ − 15u⁴ + 6u⁵ per unit of its span and duration
PEAK = 1.875


class PitchLimitError(ScriptError):
    """``:omega`` beyond what the ankles allow: located at the command, exit 3 (physically unacceptable)."""

    exit_code = EXIT_REJECTED


@dataclass(frozen=True)
class AnklePitch:
    """The ankle pitch joint of one leg.

    Attributes:
        joint: its name; lower, upper: position limits [rad]; reference: its value in the
        reference pose [rad]; velocity: velocity limit [rad/s] (inf: none); sign: +1 if the
        joint turns the foot the way a positive foot pitch does (its axis along the sole's +y), else −1.
    """

    joint: str
    lower: float
    upper: float
    reference: float
    velocity: float
    sign: float = 1.0

    @property
    def range(self) -> float:
        """The largest pitch [rad] the joint can add both ways from the reference pose."""
        return min(self.upper - self.reference, self.reference - self.lower)


_AXES = {"JointModelRX": np.array([1.0, 0.0, 0.0]), "JointModelRY": np.array([0.0, 1.0, 0.0]),
         "JointModelRZ": np.array([0.0, 0.0, 1.0])}


def ankle_pitches(robot) -> list[AnklePitch]:
    """The ankle pitch joint of each leg of a multibody ``robot`` (legs without one are left out)."""
    import pinocchio as pin

    model, data, q = robot.model, robot.model.createData(), robot.q_ref
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    out = []
    for leg in robot.legs.values():
        sole_y = data.oMf[leg.sole_frame_id].rotation[:, 1]
        for name, jid in reversed(list(zip(leg.joint_names, leg.joint_ids))):
            joint = model.joints[jid]
            axis = _AXES.get(joint.shortname())
            if axis is None:
                continue
            w = data.oMi[jid].rotation @ axis
            if abs(float(w @ sole_y)) >= math.cos(AXIS_TOLERANCE):
                v = float(model.velocityLimit[joint.idx_v])
                out.append(AnklePitch(name, float(model.lowerPositionLimit[joint.idx_q]),
                                      float(model.upperPositionLimit[joint.idx_q]), float(q[joint.idx_q]),
                                      v if v > 0 else math.inf, 1.0 if float(w @ sole_y) > 0 else -1.0))
                break
    return out


def turn_time(tss: float) -> float:
    """``D`` [s]: each toe/heel turn of a single support of ``tss`` [s] takes a quarter of it (the middle half)."""
    return 0.25 * tss


def shortest_single_support(omega: float, ankles: list[AnklePitch]) -> tuple[float, AnklePitch | None]:
    """The shortest single support [s] in which turns of ``omega`` [rad] keep within the ankles' velocity
    share (:data:`PITCH_SHARE`), and the joint that sets it (None: no limit)."""
    slow = min(ankles, key=lambda a: a.velocity, default=None)
    if slow is None or not math.isfinite(slow.velocity):
        return 0.0, None
    return 4 * PEAK * abs(omega) / (PITCH_SHARE * slow.velocity), slow


def check_omega(omega_deg: float, tss_values: list[float], ankles: list[AnklePitch], where) -> None:
    """Refuse ``:omega`` beyond the ankles' range, or too fast for them in the shortest single support.

    Args:
        where: the :class:`~hwpg_cli.language.tokens.Location` of ``:omega``.
    """
    w = math.radians(abs(omega_deg))
    if w == 0.0 or not ankles:
        return
    tight = min(ankles, key=lambda a: a.range)
    if w > tight.range:
        raise PitchLimitError(f":omega {omega_deg:g} is beyond the ankle's range: {tight.joint} can turn "
                              f"{math.degrees(tight.range):.1f} deg each way from the reference pose (limits "
                              f"{tight.lower:.3f} … {tight.upper:.3f} rad, at {tight.reference:.3f}); expected "
                              f"|:omega| <= {math.degrees(tight.range):.1f}", file=where.file, line=where.line,
                              col=where.col)
    tss = min(tss_values)
    need, slow = shortest_single_support(w, ankles)
    if slow is not None and tss < need - 1e-12:
        w_max = PITCH_SHARE * slow.velocity * tss / (4 * PEAK)
        raise PitchLimitError(f":omega {omega_deg:g} turns the foot too fast for {slow.joint}'s velocity limit "
                              f"{slow.velocity:g} rad/s in a single support of {tss:g} s: the pitch would reach "
                              f"{4 * PEAK * w / tss:.2f} rad/s, more than {PITCH_SHARE:.0%} of the limit (expected "
                              f"|:omega| <= {math.degrees(w_max):.1f} at this single support, or a single support "
                              f"of at least {need:.3f} s)", file=where.file, line=where.line, col=where.col)


@dataclass(frozen=True)
class OmegaSetting:
    """``:omega`` as the script sets it [deg], where, and the ankle pitch joints it turns."""

    degrees: float
    where: Location
    ankles: tuple[AnklePitch, ...]


def largest_omega(ankle: np.ndarray, pitch: np.ndarray, omega: float, a: AnklePitch) -> float:
    """The largest ``|ω|`` [rad] that keeps the joint ``a`` within its limits, from a realized walk.

    ``ankle`` (n,) is the joint's angle [rad] in a walk whose foot pitch is ``pitch`` (n,) [rad]
    for ``omega`` [rad] (≠ 0); the joint is taken as its flat-foot motion plus the foot's pitch
    (``ankle − sign·pitch`` does not depend on ω), which the leg IK follows to first order.
    """
    unit = a.sign * pitch / omega  # the joint's turn per radian of ω
    flat = ankle - a.sign * pitch
    up, down = unit > 1e-9, unit < -1e-9
    bounds = np.concatenate(((a.upper - flat[up]) / unit[up], (flat[down] - a.lower) / -unit[down]))
    return max(0.0, float(bounds.min(initial=math.inf)))


def omega_refusal(setting: OmegaSetting, joint: str, ankle: np.ndarray, pitch: np.ndarray,
                  time: np.ndarray) -> PitchLimitError | None:
    """The located refusal of ``:omega`` when ``joint``, past a limit in the realized walk, is an ankle
    pitch it turns (None otherwise: the limit is not ``:omega``'s doing).

    Args:
        ankle, pitch: (n,) the joint's angle and its foot's pitch [rad]; time: (n,) [s].
    """
    a = next((x for x in setting.ankles if x.joint == joint), None)
    w = math.radians(setting.degrees)
    if a is None or w == 0.0 or not np.any(pitch):
        return None
    k = int(np.argmax(np.maximum(a.lower - ankle, ankle - a.upper)))
    which, limit = ("lower", a.lower) if ankle[k] < a.lower else ("upper", a.upper)
    w_max = math.degrees(largest_omega(ankle, pitch, w, a))
    where = setting.where
    return PitchLimitError(f":omega {setting.degrees:g} turns {joint} past its {which} limit at t = {time[k]:.3f} s "
                           f"({ankle[k]:.4f} rad against {limit:.4f}): the foot's pitch adds to the ankle's own "
                           f"motion in these swings (expected |:omega| <= {w_max:.1f} with these steps)",
                           file=where.file, line=where.line, col=where.col)


def pitch_profile(t: np.ndarray, tss: float, omega: float, d: float) -> np.ndarray:
    """(n,) pitch [rad] at the swing times ``t`` [s]: 0 → ω over d, ω → −ω, −ω → 0 over the last d."""

    def step(u: np.ndarray) -> np.ndarray:
        u = np.clip(u, 0.0, 1.0)
        return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))

    mid = tss - 2 * d
    return np.where(t < d, omega * step(t / d),
                    np.where(t < d + mid, omega - 2 * omega * step((t - d) / mid),
                             omega * step((t - d - mid) / d) - omega))


def pivot_profile(t: np.ndarray, tss: float, omega: float, d: float, front: float, back: float) -> np.ndarray:
    """(n,) x [m] in the sole frame of the line the sole turns about at the swing times ``t`` [s].

    The toe edge (``front``) while the first turn lifts the heel (ω > 0), the heel edge (``back``)
    while the last one puts it down (and the other way round for ω < 0); in the air it moves
    between them by a smooth step over the middle turn, so that the sole's motion stays smooth
    when the pitch changes sign (jumping from edge to edge at mid-swing jerks the foot).
    """
    first, last = (front, back) if omega > 0 else (back, front)
    u = np.clip((t - d) / (tss - 2 * d), 0.0, 1.0)
    return first + (last - first) * u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
