"""Loading the strategies: each module registers its commands and classes when imported.

The built-in strategies are listed here in pipeline order; third-party ones
are found through the ``hwpg.plugins`` entry-point group (a module path), so a
package of its own can add a strategy without touching hwpg.
"""

from __future__ import annotations

import importlib
import importlib.metadata

BUILTIN = (
    "hwpg_cli.core",                    # :samplingperiod, :SetAlgoForZmpTrajectory, timing: the core parameters
    "hwpg_cli.robot.script_robot",      # :robot, the robot a script is written for (read by hwpg plan)
    "hwpg_cli.steps.step_stack",        # :stepseq, :arc, … → footsteps (walk modes 0, 5)
    "hwpg_cli.zmp.kajita",              # ZMP reference: Kajita heuristic
    "hwpg_cli.feet.polynomial",         # feet: quintic / quartic polynomials
    "hwpg_cli.com.kajita",              # CoM: Kajita preview control
    "hwpg_cli.posture.arm_swing",       # :armparameters
    "hwpg_cli.posture.waist_bound",     # posture: waist bound to the CoM, leg IK
    "hwpg_cli.com.pbw.strategy",        # CoM: Wieber's QP (PBW), :setpbwconstraint, :setpbwparameters
    "hwpg_cli.feet.toe",                # toe gait: feet on their toes (eqs. 12-14), :toeparameters, KajitaToe
    "hwpg_cli.zmp.toe",                 # ZMP reference: heel to toe, for the toe gait
    "hwpg_cli.planners.step_over",      # walk mode 2: stepping over an obstacle, :obstacleparameters, …
    "hwpg_cli.feet.step_over",          # feet: clamped cubic splines over the obstacle, :stepovermargin
    "hwpg_cli.posture.step_over",       # posture: waist yaw and torso counter-yaw, :stepoverwaistyaw
)

_loaded = False


def load_plugins() -> None:
    """Import every strategy module once (built-in, then entry points)."""
    global _loaded
    if _loaded:
        return
    for mod in BUILTIN:
        importlib.import_module(mod)
    for ep in importlib.metadata.entry_points(group="hwpg.plugins"):
        importlib.import_module(ep.value)
    check_strategies()
    _loaded = True


def check_strategies() -> None:
    """Fail loudly (a bug, not bad input) if an algorithm names a strategy nobody registered."""
    from hwpg_cli.com.base import COM_GENERATORS
    from hwpg_cli.core.algorithms import ALGORITHMS
    from hwpg_cli.feet.base import FOOT_TRAJECTORIES
    from hwpg_cli.posture.base import POSTURE_REALIZERS
    from hwpg_cli.zmp.base import ZMP_REFERENCES

    for alg in ALGORITHMS.values():
        for reg, name in ((ZMP_REFERENCES, alg.zmp_reference), (COM_GENERATORS, alg.com_generator),
                          (FOOT_TRAJECTORIES, alg.feet), (POSTURE_REALIZERS, alg.posture)):
            if name not in reg:
                raise RuntimeError(f"algorithm {alg.name} needs strategy {name!r}, which is not registered")
