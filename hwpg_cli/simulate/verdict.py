"""Did it fall, and how well did it follow the plan: thresholds and metrics.

Fall (checked on every recorded sample, against the plan at the same time):

- the base (waist) origin is more than :data:`FALL_HEIGHT_FRACTION` of the
  planned initial base height below the planned base height (Talos: 0.20 m), or
- the trunk is tilted more than :data:`FALL_TILT_DEG` from the planned base
  orientation (the angle between the measured and planned base z axes), or
- the simulated base pose is NaN or infinite (the simulation diverged).

Metrics (over the samples simulated before the fall, if any: the sample where the
fall is detected and the tail simulated after it are left out):

- final base error: measured − planned base position at the last sample before the fall
  (the plan's last sample when it stood);
- max trunk tilt;
- CoP–ZMP distance: |CoP of both feet − /zmp/reference|, over the samples where
  the feet carry at least :data:`MIN_SUPPORT_FRACTION` of the weight;
- stance-foot slip: while a foot supports (planned contact, and at least
  :data:`SLIP_CONTACT_FRACTION` of the weight on it), the horizontal distance of
  its sole frame from where that support began.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hwpg_cli.geometry.rotations import quat_to_matrix, quat_to_rpy

FALL_HEIGHT_FRACTION = 0.20
FALL_TILT_DEG = 30.0
MIN_SUPPORT_FRACTION = 0.10
SLIP_CONTACT_FRACTION = 0.05


def _z_axis(quat: np.ndarray) -> np.ndarray:
    """Third column of the rotation matrix of quaternions x, y, z, w (…, 4)."""
    return quat_to_matrix(quat)[..., :, 2]


def _yaw(quat: np.ndarray) -> np.ndarray:
    return quat_to_rpy(quat)[..., 2]


def tilt(measured_quat: np.ndarray, planned_quat: np.ndarray) -> np.ndarray:
    """Angle between the measured and planned base z axes [rad]."""
    c = np.sum(_z_axis(measured_quat) * _z_axis(planned_quat), axis=-1)
    return np.arccos(np.clip(c, -1.0, 1.0))


class FallDetector:
    """Applies the fall thresholds sample by sample (plain floats: it runs at every recorded sample)."""

    def __init__(self, plan):
        self.z_plan = plan.q[:, 2].tolist()
        self.z_axis_plan = _z_axis(plan.q[:, 3:7]).tolist()
        self.height_margin = FALL_HEIGHT_FRACTION * float(plan.q[0, 2])
        self.min_cos_tilt = math.cos(math.radians(FALL_TILT_DEG))

    def check(self, k: int, base_position: np.ndarray, base_orientation: np.ndarray,
              base_z_axis: tuple[float, float, float] | None = None) -> str:
        """Empty string, or why the robot is considered fallen at sample ``k``.

        ``base_z_axis``: the measured base z axis when the caller has it (pybullet's
        rotation matrix, cheaper than converting the quaternion sample by sample).
        """
        if not (np.all(np.isfinite(base_position)) and np.all(np.isfinite(base_orientation))):
            return "the simulation state became NaN or infinite (a diverging simulation is a failure)"
        drop = self.z_plan[k] - float(base_position[2])
        if drop > self.height_margin:
            return f"base {drop:.2f} m below the plan (threshold {self.height_margin:.2f} m)"
        zx, zy, zz = base_z_axis if base_z_axis is not None else _z_axis(base_orientation).tolist()
        px, py, pz = self.z_axis_plan[k]
        c = px * zx + py * zy + pz * zz
        if c < self.min_cos_tilt:
            a = math.degrees(math.acos(max(-1.0, min(1.0, c))))
            return f"trunk tilted {a:.0f} deg from the plan (threshold {FALL_TILT_DEG:.0f} deg)"
        return ""


@dataclass(frozen=True)
class Verdict:
    """The outcome of a replay (lengths in m, angles in rad, times in s)."""

    fell: bool
    fell_at: float
    fall_reason: str
    final_time: float
    final_base_error: np.ndarray  # (3,)
    final_yaw_error: float
    max_tilt: float
    max_cop_zmp: float
    rms_cop_zmp: float
    max_cop_zmp_time: float
    max_slip: float
    max_slip_side: str
    max_slip_time: float

    @property
    def verdict(self) -> str:
        return "fell" if self.fell else "stood"

    def as_attrs(self) -> dict[str, object]:
        """The metrics as ``/simulation`` attributes."""
        e = self.final_base_error
        return {
            "fell": self.fell,
            "verdict": self.verdict,
            "fell_at": self.fell_at,
            "fall_reason": self.fall_reason,
            "final_time": self.final_time,
            "final_base_error": float(np.linalg.norm(e)),
            "final_base_error_xy": float(np.linalg.norm(e[:2])),
            "final_base_error_vector": e,
            "final_yaw_error": self.final_yaw_error,
            "max_tilt": self.max_tilt,
            "max_cop_zmp_distance": self.max_cop_zmp,
            "rms_cop_zmp_distance": self.rms_cop_zmp,
            "max_slip": self.max_slip,
            "max_slip_side": self.max_slip_side,
        }


def slip(sole_xy: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Horizontal distance of a sole from where its current support began [m] (NaN off support)."""
    out = np.full(stance.shape[0], np.nan)
    ref = None
    for k in range(stance.shape[0]):
        if stance[k] and np.all(np.isfinite(sole_xy[k])):
            if ref is None:
                ref = sole_xy[k]
            out[k] = float(np.hypot(*(sole_xy[k] - ref)))
        else:
            ref = None
    return out


def judge(plan, rec) -> tuple[Verdict, dict[str, np.ndarray]]:
    """Compute the verdict and the per-sample series it rests on (tilt, slips)."""
    sim = rec.simulated.copy()
    fell = bool(np.isfinite(rec.fell_at))
    # the metrics leave out the fall: the samples from the one where it was detected on
    before = sim & (rec.time < rec.fell_at) if fell else sim
    if not before.any():  # fallen at the first sample: nothing before it
        before = sim & (np.arange(plan.n) == int(np.flatnonzero(sim)[0]))
    last = int(np.flatnonzero(before)[-1])
    tilt_series = np.full(plan.n, np.nan)
    tilt_series[sim] = tilt(rec.base_orientation[sim], plan.q[sim, 3:7])
    err = rec.base_position[last] - plan.q[last, :3]
    yaw_err = float(np.angle(np.exp(1j * (_yaw(rec.base_orientation[last]) - _yaw(plan.q[last, 3:7])))))

    normal = np.nan_to_num(rec.force_left[:, 2]) + np.nan_to_num(rec.force_right[:, 2])
    supported = before & (normal >= MIN_SUPPORT_FRACTION * rec.weight) & np.all(np.isfinite(rec.cop), axis=1)
    d = np.full(plan.n, np.nan)
    d[supported] = np.linalg.norm(rec.cop[supported] - plan.zmp_reference[supported], axis=1)
    if supported.any():
        kmax = int(np.nanargmax(d))
        max_d, rms_d, t_d = float(d[kmax]), float(np.sqrt(np.nanmean(d ** 2))), float(plan.time[kmax])
    else:
        max_d = rms_d = t_d = float("nan")

    slips = {}
    for side, sole, force in (("left", rec.sole_left, rec.force_left), ("right", rec.sole_right, rec.force_right)):
        stance = before & plan.contact[side] & (np.nan_to_num(force[:, 2]) >= SLIP_CONTACT_FRACTION * rec.weight)
        slips[side] = slip(sole[:, :2], stance)
    max_slip, slip_side, slip_t = 0.0, "", float("nan")
    for side, s in slips.items():
        if np.isfinite(s).any() and np.nanmax(s) > max_slip:
            k = int(np.nanargmax(s))
            max_slip, slip_side, slip_t = float(s[k]), side, float(plan.time[k])

    verdict = Verdict(
        fell=fell, fell_at=float(rec.fell_at), fall_reason=rec.fall_reason, final_time=float(plan.time[last]),
        final_base_error=err, final_yaw_error=yaw_err,
        max_tilt=float(np.nanmax(tilt_series[before])),
        max_cop_zmp=max_d, rms_cop_zmp=rms_d, max_cop_zmp_time=t_d,
        max_slip=max_slip, max_slip_side=slip_side, max_slip_time=slip_t,
    )
    return verdict, {"tilt": tilt_series, "slip_left": slips["left"], "slip_right": slips["right"],
                     "cop_zmp_distance": d}
