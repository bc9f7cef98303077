"""How much cheaper the self-collision check by conservative advancement is than the exhaustive one.

    python benchmarks/collision_speed.py              # the 60 s Talos walk and listing 1
    python benchmarks/collision_speed.py --repeat 3

Both give the same collisions and the same minimum (tests/test_collision_advancement.py);
the exhaustive check measures every leg pair at every sample (``--collision-stride 1``).
Printed: process CPU of each (best of the repeats, the collision meshes already loaded),
their ratio, and how many pair distances each measured. On a shared machine the CPU
ratio is the figure to trust (the load is printed beside it).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from plan_speed import long_walk  # noqa: E402

from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402
from hwpg_cli.validation.collision import collision_model  # noqa: E402


def cpu_of(call, repeat: int) -> tuple[float, object]:
    """Best process CPU time of ``call()`` over ``repeat`` runs [s], and its last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()
        out = call()
        best = min(best, time.process_time() - t)
    return best, out


def bench(name: str, text: str, robot, repeat: int, exhaustive: bool) -> None:
    q = PatternGenerator(robot.spec, parse_text(text, name), robot).run().motion.posture.q
    cm = collision_model(robot)
    total = q.shape[0] * len(cm.pair_names)
    fast, (best, _, cost) = cpu_of(lambda: cm.distances(robot.model, q, False, 0.0), repeat)
    print(f"\n## {name}: {q.shape[0]} samples, {len(cm.pair_names)} pairs (load average {os.getloadavg()[0]:.1f})")
    print(f"conservative advancement  CPU {fast * 1e3:7.1f} ms   {cost['measured']:>9} distances "
          f"at {cost['samples']} samples")
    if exhaustive:
        full, (ref, _, fcost) = cpu_of(lambda: cm.distances(robot.model, q, True, 0.0), 1)
        same = float(ref.min()) == float(best[~(best != best)].min())
        print(f"exhaustive                CPU {full * 1e3:7.1f} ms   {fcost['measured']:>9} distances "
              f"({'same' if same else 'DIFFERENT'} minimum {ref.min() * 1e3:.2f} mm)")
        print(f"=> {full / fast:.1f}x cheaper in CPU, {total / max(1, cost['measured']):.0f}x fewer distances")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-exhaustive", action="store_true", help="only the advancement (the exhaustive takes seconds)")
    args = ap.parse_args()
    load_plugins()
    robot = load_robot(load_robot_spec("talos"))
    collision_model(robot)  # meshes → hulls once, outside the figures
    bench("talos-listing1", (ROOT / "commands/talos-listing1.txt").read_text(), robot, args.repeat,
          not args.no_exhaustive)
    bench("talos-60s", long_walk(60.0), robot, args.repeat, not args.no_exhaustive)


if __name__ == "__main__":
    main()
