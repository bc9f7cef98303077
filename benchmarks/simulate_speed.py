"""How fast ``hwpg simulate`` replays a walk: simulated seconds per wall second.

    python benchmarks/simulate_speed.py [TRAJECTORY.h5] [--repeat 3]

Without a file, the Talos listing-1 walk is planned with ``hwpg plan`` (or, if
the planner is not available, a walk is built by ``tests/trajectory_builder.py``).
The replay runs in-process (headless, the command's default settings); the
figure excludes Python start-up and imports, which the end-to-end CLI time
printed last includes. Target (issue 13): at least 3x real time end to end.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO), str(REPO / "tests")]


def walk_file(folder: Path) -> Path:
    out = folder / "walk.h5"
    if (REPO / "hwpg_cli" / "cli" / "plan.py").exists():
        r = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", "commands/talos-listing1.txt", "-o", str(out),
                            "-q"], cwd=REPO, capture_output=True, text=True)
        if r.returncode == 0:
            return out
        print(f"hwpg plan failed ({r.stderr.strip()}); using the test builder's walk", file=sys.stderr)
    import trajectory_builder as tb

    return tb.build_talos_walk(out, steps=5, t_start=3.2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trajectory", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from hwpg_cli.simulate.plan_input import load_plan
    from hwpg_cli.simulate.replay import ReplayOptions, replay
    from hwpg_cli.simulate.verdict import judge

    with tempfile.TemporaryDirectory() as tmp:
        path = args.trajectory or walk_file(Path(tmp))
        plan = load_plan(path)
        options = ReplayOptions()
        speeds = []
        for i in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            rec = replay(plan, options)
            total, cpu = time.perf_counter() - t0, time.process_time() - c0
            verdict, _ = judge(plan, rec)
            speeds.append(rec.simulated_time / rec.wall_time)
            print(f"run {i + 1}: {rec.simulated_time:.2f} s simulated (settle {options.settle} s) in "
                  f"{rec.wall_time:.2f} s of loop, {total:.2f} s with loading ({cpu:.2f} s CPU): "
                  f"{speeds[-1]:.2f}x real time; "
                  f"{verdict.verdict}, final base error "
                  f"{1e3 * float(sum(verdict.final_base_error ** 2)) ** 0.5:.1f} mm")
        print(f"simulated seconds per wall second: median {statistics.median(speeds):.2f}, "
              f"best {max(speeds):.2f}, worst {min(speeds):.2f}  ({path.name}, {plan.n} samples, "
              f"dt {options.dt * 1e3:g} ms, {options.solver_iterations} solver iterations)")
        copy = Path(tmp) / "cli.h5"
        copy.write_bytes(Path(path).read_bytes())
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "hwpg_cli", "simulate", str(copy), "-q"], cwd=REPO)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
        print(f"end to end 'hwpg simulate' (imports, loading, writing /simulation): {wall:.2f} s wall "
              f"({rec.simulated_time / wall:.1f}x real time), {cpu:.2f} s CPU ({rec.simulated_time / cpu:.1f}x), "
              f"exit {r.returncode}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
