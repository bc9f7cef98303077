"""The cost of the Dask engine: a 40-job sweep on a local two-worker cluster against ``-j 2``.

    python benchmarks/dask_sweep.py [--simulate] [--values 5x8]

Both runs plan the same sweep (stepheight x singlesupporttime, 40 jobs by
default) of a two-step walk with the same two processes' worth of workers: the
local run on ``-j 2`` processes, the cluster run on a ``dask scheduler`` and two
``dask worker --nthreads 1`` on 127.0.0.1. The ratio of their wall times is the
overhead of the engine (serialisation, scheduling, sending every file's bytes
back to the client). ``--simulate`` replays every plan too (``hwpg plan
--simulate``). Then the cold start of ``hwpg`` (no Dask import) is timed.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO), str(REPO / "tests")]

SCRIPT = ":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n"


def sweep_args(n_heights: int, n_times: int) -> list[str]:
    heights = ",".join(f"{0.03 + 0.005 * i:g}" for i in range(n_heights))
    times = ",".join(f"{0.7 + 0.05 * i:g}" for i in range(n_times))
    return ["--sweep", f"stepheight={heights}", "--sweep", f"singlesupporttime={times}"]


def timed(args: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "hwpg_cli", *args], cwd=cwd, capture_output=True, text=True,
                       check=False)
    elapsed = time.perf_counter() - t0
    if r.returncode not in (0, 3):  # 3: some replays fell, which is a result, not a failure of the run
        sys.exit(f"hwpg {' '.join(args)} exited {r.returncode}: {r.stderr.strip().splitlines()[-1:]}")
    return elapsed


def cold_start(repeat: int = 5) -> dict[str, float]:
    """Median wall time of commands that must not pay for Dask, pybullet or matplotlib [s]."""
    out = {}
    for args in (["--help"], ["plan", "--help"], ["simulate", "--help"]):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hwpg_cli", *args], capture_output=True, check=True)
            times.append(time.perf_counter() - t0)
        out["hwpg " + " ".join(args)] = statistics.median(times)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--simulate", action="store_true", help="replay every plan too (hwpg plan --simulate)")
    ap.add_argument("--values", default="5x8", help="stepheight values x singlesupporttime values (default 5x8)")
    a = ap.parse_args()
    n_h, n_t = (int(v) for v in a.values.split("x"))
    from dask_cluster import Cluster

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "walk.txt").write_text(SCRIPT)
        for sub in ("local", "cluster"):
            (d / sub).mkdir()
        base = ["plan", "walk.txt", *sweep_args(n_h, n_t), "-q"] + (["--simulate"] if a.simulate else [])
        local = timed([*base, "-o", "local/", "-j", "2"], d)
        cluster = Cluster(d)
        try:
            cluster.add_worker("w1")
            cluster.add_worker("w2")
            cluster.wait_workers(2)
            remote = timed([*base, "-o", "cluster/", "--scheduler", cluster.address], d)
        finally:
            cluster.stop()
        n = n_h * n_t
        kind = "plans + replays" if a.simulate else "plans"
        print(f"{n} {kind}: -j 2 {local:.1f} s ({local / n:.2f} s/job); two-worker Dask cluster {remote:.1f} s "
              f"({remote / n:.2f} s/job); cluster / local = {remote / local:.2f}")
    for what, seconds in cold_start().items():
        print(f"cold start, {what}: {seconds:.2f} s (median of 5)")


if __name__ == "__main__":
    main()
