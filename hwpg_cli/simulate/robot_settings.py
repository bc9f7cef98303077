"""Replay settings a robot file gives (its ``[replay]`` table), where the command line gave none.

A light robot needs more of bullet's constraint-solver iterations than Talos:
Unitree G1 (33 kg, feet and ankles of a few hundred grams under a heavy
pelvis) rolls over its 5 cm feet with the default 20 and tracks its plan with
60. The robot file says so (``robots/g1.toml``); ``--solver-iterations`` and
the other options still win when given.
"""

from __future__ import annotations

from dataclasses import replace

from hwpg_cli.robot.robot_file import RobotSpec
from hwpg_cli.simulate.replay import ReplayOptions


def with_robot_settings(options: ReplayOptions, spec: RobotSpec) -> ReplayOptions:
    """``options`` with the robot file's ``[replay]`` values for the settings left at their defaults."""
    r, may = spec.replay, options.robot_may_set
    return replace(options,
                   kp=float(r["kp"]) if "kp" in r and "kp" in may else options.kp,
                   kd=float(r["kd"]) if "kd" in r and "kd" in may else options.kd,
                   solver_iterations=int(r["solver_iterations"]) if "solver_iterations" in r
                   and "solver_iterations" in may else options.solver_iterations)
