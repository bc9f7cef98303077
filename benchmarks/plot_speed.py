"""How long ``hwpg plot`` takes per trajectory file (all figures).

    python benchmarks/plot_speed.py [TRAJECTORY.h5] [--repeat 3]

Without a file, the Talos listing-1 walk is planned with ``hwpg plan`` (or built
by ``tests/trajectory_builder.py``) and replayed once, so that all six figures
are drawn. Prints the in-process rendering time per file for PNG, PDF and SVG,
and the end-to-end time of the command (Python start-up and matplotlib import
included).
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
sys.path[:0] = [str(REPO), str(REPO / "tests"), str(REPO / "benchmarks")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trajectory", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from simulate_speed import walk_file

    from hwpg_cli.plot.data import load_plot_data
    from hwpg_cli.plot.figures import FIGURES, render

    with tempfile.TemporaryDirectory() as tmp:
        path = args.trajectory
        if path is None:
            path = walk_file(Path(tmp))
            subprocess.run([sys.executable, "-m", "hwpg_cli", "simulate", str(path), "-q"], cwd=REPO)
        t0 = time.perf_counter()
        data = load_plot_data(path)
        t_load = time.perf_counter() - t0
        print(f"{path.name}: {data.n} samples, read in {t_load * 1e3:.0f} ms")
        for fmt in ("png", "pdf", "svg"):
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                rendered, skipped, _ = render(data, FIGURES, fmt=fmt)
                times.append(time.perf_counter() - t0)
            print(f"  {fmt}: {len(rendered)} figures in {statistics.median(times):.2f} s per file "
                  f"({statistics.median(times) / max(len(rendered), 1):.2f} s per figure)"
                  + (f", skipped {', '.join(n for n, _ in skipped)}" if skipped else ""))
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "hwpg_cli", "plot", str(path), "-o", str(Path(tmp) / "figs"), "-q"],
                           cwd=REPO)
        print(f"end to end 'hwpg plot' (PNG): {time.perf_counter() - t0:.2f} s per file, exit {r.returncode}")


if __name__ == "__main__":
    main()
