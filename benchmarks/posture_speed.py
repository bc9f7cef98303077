"""CPU cost of the posture stage (whole-body realization) of the Talos listing 1 and a 60 s walk.

    python benchmarks/posture_speed.py              # least of 9 runs
    python benchmarks/posture_speed.py --repeat 15

Prints, per walk, the least process CPU (time.process_time) of ``core/stages.realization`` on the
stage-1 CoM, the closed-form leg IK of both legs alone, and the load average: noise only adds CPU on
a shared machine, so the least of many runs is the cost. To compare two versions, run this script
of each tree alternately (A, B, A, B ...) and compare their least figures.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from plan_speed import long_walk  # noqa: E402

from hwpg_cli.core import stages  # noqa: E402
from hwpg_cli.geometry.rotations import yaw_pitch_to_matrix_last  # noqa: E402
from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.posture.leg_ik import solve_leg_ik_last  # noqa: E402
from hwpg_cli.posture.waist_bound import WaistBoundRealization  # noqa: E402
from hwpg_cli.robot.robot_file import SIDES, load_robot_spec  # noqa: E402


def least_cpu(f: Callable[[], object], repeat: int) -> float:
    """The least process CPU time of ``repeat`` calls of ``f`` [s]."""
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        f()
        best = min(best, time.process_time() - t)
    return best


def bench(name: str, text: str, spec, robot, repeat: int) -> None:
    gen = PatternGenerator(spec, parse_text(text, name), robot)
    steps = stages.footsteps(gen.ctx, gen.algorithm)
    s1 = stages.stage1(steps, gen.algorithm)
    n = steps.time.shape[0]
    realizer = WaistBoundRealization.from_context(steps.ctx)
    Rz = yaw_pitch_to_matrix_last(s1.com.yaw)
    base_pos, base_rot = realizer._base_last(s1.com.position, Rz)
    feet = {s: s1.feet.side(s) for s in SIDES}
    soles = {s: (f.position.T.copy(), yaw_pitch_to_matrix_last(f.yaw, f.pitch)) for s, f in feet.items()}

    def legs() -> None:
        for side in SIDES:
            if side in realizer.legs:
                solve_leg_ik_last(realizer.legs[side], base_pos, base_rot, *soles[side])

    whole = least_cpu(lambda: stages.realization(steps, s1.com, s1.feet), repeat)
    ik = least_cpu(legs, repeat)
    print(f"{name:<18}{n:>8}{whole * 1e3:>18.2f}{ik * 1e3:>16.2f}{whole / n * 1e9:>12.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    load_plugins()
    spec = load_robot_spec("talos")
    robot = load_robot(spec)
    print(f"least process CPU of {args.repeat} runs, load average {os.getloadavg()[0]:.2f} at the start")
    print(f"{'walk':<18}{'samples':>8}{'realization [ms]':>18}{'both legs [ms]':>16}{'ns/sample':>12}")
    bench("Talos listing 1", (ROOT / "commands/talos-listing1.txt").read_text(), spec, robot, args.repeat)
    bench("60 s walk", long_walk(60.0), spec, robot, args.repeat)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
