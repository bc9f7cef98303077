"""Peak memory and time of long walks: ``hwpg plan`` (validation included) of straight Talos walks.

    python benchmarks/long_walk.py                    # 150, 300 and 600 s of walking
    python benchmarks/long_walk.py --steps 10000      # one walk of 10 000 steps

Each walk runs as its own ``hwpg plan`` process; printed per walk: steps, seconds of motion,
process CPU and wall time, the peak resident memory of the process (``ru_maxrss``), and
the memory per step beyond a one-step plan's peak, and the slope from the previous walk
(what each further step adds: the check of the collisions holds a fixed ~60 MB, which
the first figure spreads over few steps). Time should grow linearly with the length
(CPU per step printed).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def walk(steps: int) -> str:
    """A straight Talos walk of ``steps`` steps of 0.2 m (0.8 s each) between two half steps."""
    body = ["0.0 -0.085 0.0"] + [f"0.2 {0.17 if i % 2 == 0 else -0.17} 0.0" for i in range(steps)]
    body.append(f"0.0 {0.17 if steps % 2 == 0 else -0.17} 0.0")
    return ":stepseq " + "\n  ".join(body) + "\n"


def run(script: Path, out: Path) -> tuple[float, float, float]:
    """(CPU [s], wall [s], peak RSS [MB]) of one ``hwpg plan`` process."""
    t = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "plan", str(script), "-o", str(out), "-q"], cwd=ROOT)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"hwpg plan {script} failed (exit {os.waitstatus_to_exitcode(status)})")
    return ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, nargs="*", help="walk lengths in steps (default: 150, 300 and 600 s)")
    args = ap.parse_args()
    lengths = args.steps or [int((s - 4.8) / 0.8) for s in (150.0, 300.0, 600.0)]
    with tempfile.TemporaryDirectory() as d:
        base = Path(d) / "one.txt"
        base.write_text(walk(1))
        cpu0, _, rss0 = run(base, Path(d) / "one.h5")
        print(f"load average {os.getloadavg()[0]:.1f}; one-step plan: CPU {cpu0:.2f} s, peak RSS {rss0:.0f} MB")
        print(f"{'steps':>7}{'motion [s]':>12}{'CPU [s]':>10}{'wall [s]':>10}{'CPU/step [ms]':>15}"
              f"{'peak RSS [MB]':>15}{'MB/step':>9}{'slope':>7}{'file [MB]':>11}")
        last = (1, rss0)
        for n in lengths:
            script, out = Path(d) / f"walk{n}.txt", Path(d) / f"walk{n}.h5"
            script.write_text(walk(n))
            cpu, wall, rss = run(script, out)
            print(f"{n:>7}{0.8 * n + 4.8:>12.0f}{cpu:>10.1f}{wall:>10.1f}{(cpu - cpu0) / n * 1e3:>15.1f}"
                  f"{rss:>15.0f}{(rss - rss0) / n:>9.3f}{(rss - last[1]) / (n - last[0]):>7.3f}"
                  f"{out.stat().st_size / 1e6:>11.1f}", flush=True)
            out.unlink()
            last = (n, rss)


if __name__ == "__main__":
    main()
