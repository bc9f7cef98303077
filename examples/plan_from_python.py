"""Drive the pattern generator from Python instead of the command line.

    python examples/plan_from_python.py

The facade takes a robot file and a parsed script; its result holds every
trajectory as numpy arrays (the same that ``hwpg plan`` writes to HDF5).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.language.parser import parse_override, parse_text
from hwpg_cli.pipeline import PatternGenerator
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.robot_file import load_robot_spec

SCRIPT = """
:stepheight 0.05
:singlesupporttime 0.8
:doublesupporttime 0.1
:stepseq 0.0 -0.085 0.0  0.15 0.17 0.0  0.15 -0.17 0.0  0.0 0.17 0.0
"""


def main() -> None:
    load_plugins()  # strategies register their commands
    state = parse_text(SCRIPT, "<example>")
    parse_override("armparameters=0.3", 1, state)  # as --set would
    result = PatternGenerator(load_robot_spec("talos"), state).run()

    e1 = np.linalg.norm(result.zmp_stage1 - result.zmp_reference, axis=1)
    e2 = np.linalg.norm(result.motion.zmp - result.zmp_reference, axis=1)
    print(f"{result.time.shape[0]} samples, {result.time[-1]:.2f} s of motion, {len(result.plan.steps)} swings")
    print(f"multibody ZMP error: stage 1 max {e1.max() * 1e3:.1f} mm -> stage 2 max {e2.max() * 1e3:.1f} mm")
    print(f"final CoM {np.round(result.com.position[-1], 4)} m; q has {result.motion.posture.q.shape[1]} entries")
    for stage, seconds in result.timings.items():
        print(f"  {stage:<26} {seconds * 1e3:6.1f} ms")


if __name__ == "__main__":
    main()
