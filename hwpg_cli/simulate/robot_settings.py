"""Replay settings a robot file gives (its ``[replay]`` table), where the command line gave none.

A light robot needs more of bullet's constraint-solver iterations than Talos:
Unitree G1 (33 kg, feet and ankles of a few hundred grams under a heavy
pelvis) rolls over its 5 cm feet with the default 20 and tracks its plan with
60, and it stands only with 1 ms steps and a motor on every joint (measured
by ``benchmarks/simulate_settings.py``: with 2 ms steps, or with its still joints
welded, the turning walk falls). The robot file says so (``robots/g1.toml``);
``--solver-iterations`` and the other options still win when given.
"""

from __future__ import annotations

from dataclasses import replace

from hwpg_cli.robot.robot_file import RobotSpec
from hwpg_cli.simulate.replay import ReplayOptions


def with_robot_settings(options: ReplayOptions, spec: RobotSpec) -> ReplayOptions:
    """``options`` with the robot file's ``[replay]`` values for the settings left at their defaults."""
    r, may = spec.replay, options.robot_may_set

    def given(key: str) -> bool:
        return key in r and key in may

    return replace(options,
                   kp=float(r["kp"]) if given("kp") else options.kp,
                   kd=float(r["kd"]) if given("kd") else options.kd,
                   solver_iterations=int(r["solver_iterations"]) if given("solver_iterations")
                   else options.solver_iterations,
                   dt=float(r["dt"]) if given("dt") else options.dt,
                   weld_still=r["still_joints"] == "weld" if given("still_joints") else options.weld_still)
