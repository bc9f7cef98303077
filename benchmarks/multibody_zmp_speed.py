"""CPU of the multibody ZMP stage (finite differences, still joints welded, momentum recursion).

    python benchmarks/multibody_zmp_speed.py                       # the 60 s walk and listing 1
    python benchmarks/multibody_zmp_speed.py --against /path/to/checkout --repeat 15

Plans each walk once, then times ``core.stages.multibody_zmp`` on its final posture: the least
and median process CPU of the repeats, the least CPU of its parts, and the fresh pages it
touched (each costs microseconds on the 2-core machines). ``--against`` loads another
checkout's ``hwpg_cli/dynamics`` as a separate package and times it interleaved with this one
(A, B, A, B, …: the load of a shared machine hits both alike), then prints the ratio of the
least CPUs and the largest differences of the ZMP and CoM.
"""

from __future__ import annotations

import argparse
import importlib
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from plan_speed import long_walk  # noqa: E402

from hwpg_cli.core import stages as core_stages  # noqa: E402
from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402


def other_dynamics(checkout: Path, into: Path):
    """``checkout``'s hwpg_cli/dynamics as the package ``other_dynamics`` (its own imports renamed)."""
    pkg = into / "other_dynamics"
    pkg.mkdir()
    for f in (checkout / "hwpg_cli" / "dynamics").glob("*.py"):
        (pkg / f.name).write_text(f.read_text().replace("hwpg_cli.dynamics.", "other_dynamics."))
    sys.path.insert(0, str(into))
    return importlib.import_module("other_dynamics.finite_differences"), importlib.import_module(
        "other_dynamics.multibody_zmp")


def stage_of(fd, mz):
    """The stage as ``fd`` and ``mz`` (finite_differences and multibody_zmp modules) compute it."""
    def stage(robot, posture, period):
        v, a = fd.differentiate(robot.model, posture.q, period)
        return mz.multibody_zmp(robot.model, None, posture.q, v, a)
    return stage


def this_stage(robot, posture, period):
    """core.stages.multibody_zmp: (ZMP, CoM)."""
    motion = core_stages.multibody_zmp(robot, posture, period)
    return motion.zmp, motion.com


def measure(name: str, robot, posture, period: float, stages: dict, repeat: int) -> None:
    cpu: dict[str, list[float]] = {k: [] for k in stages}
    faults: dict[str, list[int]] = {k: [] for k in stages}
    out = {}
    for _ in range(repeat):
        for key, stage in stages.items():
            f0, c = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.process_time()
            out[key] = stage(robot, posture, period)
            cpu[key].append(time.process_time() - c)
            faults[key].append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    print(f"\n## {name}: {posture.q.shape[0]} samples, {repeat} repeats, load average {os.getloadavg()[0]:.1f}")
    for key in stages:
        print(f"{key:<10} least {min(cpu[key]) * 1e3:6.1f} ms, median {statistics.median(cpu[key]) * 1e3:6.1f} ms"
              f" CPU; fresh pages {int(statistics.median(faults[key]))} (median)")
    if len(stages) == 2:
        a, b = stages
        print(f"{a} is {min(cpu[b]) / min(cpu[a]):.2f}x cheaper than {b} (least CPU); "
              f"ZMP differs by {np.abs(out[a][0] - out[b][0]).max():.2g} m, CoM by "
              f"{np.abs(out[a][1] - out[b][1]).max():.2g} m")


def parts(q: np.ndarray, model, period: float, repeat: int) -> None:
    from hwpg_cli.dynamics.finite_differences import differentiate
    from hwpg_cli.dynamics.momentum import momentum_rate
    from hwpg_cli.dynamics.tree import frozen, kinematic_tree

    best = {"differentiate": 1e9, "frozen": 1e9, "momentum_rate": 1e9}
    for _ in range(repeat):
        c = time.process_time()
        v, a = differentiate(model, q, period)
        best["differentiate"] = min(best["differentiate"], time.process_time() - c)
        c = time.process_time()
        tree = frozen(kinematic_tree(model), q)
        best["frozen"] = min(best["frozen"], time.process_time() - c)
        c = time.process_time()
        momentum_rate(tree, q, v, a)
        best["momentum_rate"] = min(best["momentum_rate"], time.process_time() - c)
    print("parts, least CPU: " + ", ".join(f"{k} {t * 1e3:.1f} ms" for k, t in best.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--against", type=Path, help="another checkout, timed interleaved with this one")
    args = ap.parse_args()
    load_plugins()
    spec = load_robot_spec("talos")
    robot = load_robot(spec)
    walks = {"60 s walk": long_walk(60.0), "listing 1": (ROOT / "commands/talos-listing1.txt").read_text()}
    with tempfile.TemporaryDirectory() as d:
        stages = {"this": this_stage}
        if args.against:
            stages["against"] = stage_of(*other_dynamics(args.against.resolve(), Path(d)))
        for name, text in walks.items():
            result = PatternGenerator(spec, parse_text(text, name), robot).run()
            posture, period = result.motion.posture, float(result.time[1] - result.time[0])
            measure(name, robot, posture, period, stages, args.repeat)
            parts(posture.q, robot.model, period, args.repeat)
        shutil.rmtree(Path(d) / "other_dynamics", ignore_errors=True)


if __name__ == "__main__":
    main()
