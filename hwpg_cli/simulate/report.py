"""The short result table ``hwpg simulate`` prints on stdout."""

from __future__ import annotations

import numpy as np


def _mm(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{x * 1e3:.1f} mm"


def format_table(plan, rec, verdict, options, written: str, validation: str = "") -> str:
    """A few aligned lines: the verdict and the numbers behind it (``validation``: the plan's stored verdict)."""
    e = verdict.final_base_error
    speed = rec.simulated_time / rec.wall_time if rec.wall_time > 0 else float("inf")
    rows = [
        ("verdict", verdict.verdict if not verdict.fell
         else f"fell at t = {verdict.fell_at:.2f} s: {verdict.fall_reason}"),
        ("replayed", f"{rec.simulated_time:.2f} s" + (
            f" of {plan.time[-1] - plan.time[0] + options.settle:.2f} s "
            f"(stopped {options.fall_tail:g} s after the fall)"
            if verdict.fell and not rec.simulated.all() else "")
         + f" (settle {options.settle:g} s), step {options.dt * 1e3:g} ms, position control, "
           f"{rec.wall_time:.1f} s wall ({speed:.1f}x real time)"),
        ("final base error", f"{_mm(float(np.linalg.norm(e)))} (x {e[0] * 1e3:+.1f}, y {e[1] * 1e3:+.1f}, "
                             f"z {e[2] * 1e3:+.1f} mm), yaw {np.degrees(verdict.final_yaw_error):+.2f} deg"
                             f" at t = {verdict.final_time:.2f} s"),
        ("max trunk tilt", f"{np.degrees(verdict.max_tilt):.2f} deg"),
        ("max CoP-ZMP distance", f"{_mm(verdict.max_cop_zmp)} at t = {verdict.max_cop_zmp_time:.2f} s "
                                 f"(RMS {_mm(verdict.rms_cop_zmp)})" if np.isfinite(verdict.max_cop_zmp)
         else "n/a (no support)"),
        ("max stance-foot slip", f"{_mm(verdict.max_slip)}" + (
            f" ({verdict.max_slip_side} foot, t = {verdict.max_slip_time:.2f} s)"
            if verdict.max_slip_side and verdict.max_slip >= 5e-5 else "")),
        ("written", written),
    ]
    if validation:
        rows.insert(1, ("validation", validation))
    width = max(len(k) for k, _ in rows)
    head = f"hwpg simulate: {plan.path.name} ({plan.script_name}, robot {plan.robot.name})"
    return "\n".join([head] + [f"  {k:<{width}}  {v}" for k, v in rows])
