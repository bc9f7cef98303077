"""Which replay settings: step size, solver iterations and still joints, measured on every robot.

    python benchmarks/simulate_settings.py [--quick]

Plans Talos' listing 1 (``commands/talos-listing1.txt``), a standing Talos
(``tests/trajectory_builder.py``, 1.5 s) and the forward and turning walks of
Romeo and G1 (``commands/walk-*.txt``), then runs the real ``hwpg simulate``
command on each with each setting. For every run it prints the wall time and
the process CPU time of the whole command (imports and writing included), the
speed as replayed time (settle included) over wall time, the verdict, the
final base error and yaw, the RMS CoP–ZMP distance, and, standing, the largest
|CoP − CoM| (zero in statics). The machine's load is printed first: on a
shared machine the wall time follows it, the CPU time much less.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(REPO / "tests")]

#: (label, extra options of hwpg simulate); the first is the default
SETTINGS = [
    ("default (dt 2 ms, still joints welded, 20 iterations)", []),
    ("dt 1 ms, motors on every joint (the old default)", ["--dt", "0.001", "--still-joints", "motor"]),
    ("dt 2 ms, motors on every joint", ["--dt", "0.002", "--still-joints", "motor"]),
    ("dt 1 ms, still joints welded", ["--dt", "0.001", "--still-joints", "weld"]),
    ("dt 2 ms, welded, 10 iterations", ["--dt", "0.002", "--solver-iterations", "10"]),
    ("dt 2.5 ms, welded", ["--dt", "0.0025"]),
]
#: for Romeo and G1 (whose robot file may set its own defaults in its [replay] table)
OTHERS = [
    ("default (the robot file's [replay] settings, else Talos')", []),
    ("dt 1 ms, motors on every joint (the old default)", ["--dt", "0.001", "--still-joints", "motor"]),
    ("dt 2 ms, motors on every joint", ["--dt", "0.002", "--still-joints", "motor"]),
    ("dt 1 ms, still joints welded", ["--dt", "0.001", "--still-joints", "weld"]),
    ("dt 2 ms, still joints welded", ["--dt", "0.002", "--still-joints", "weld"]),
]


def hwpg(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, check=False)


def plans(folder: Path, quick: bool) -> dict[str, Path]:
    """Name → trajectory file of every walk measured."""
    import trajectory_builder as tb

    out = {"talos listing 1": folder / "talos-listing1.h5",
           "talos standing": tb.build_talos(folder / "stand.h5", "stand", duration=1.5)}
    r = hwpg("plan", "commands/talos-listing1.txt", "-o", out["talos listing 1"], "-q")
    if r.returncode:
        raise SystemExit(f"hwpg plan listing 1 failed: {r.stderr.strip()}")
    for robot in ([] if quick else ["romeo", "g1"]):
        for walk in ("forward", "turn"):
            path = folder / f"{robot}-{walk}.h5"
            r = hwpg("plan", f"commands/walk-{walk}.txt", "--robot", robot, "-o", path, "-q")
            if r.returncode:
                raise SystemExit(f"hwpg plan walk-{walk} --robot {robot} failed: {r.stderr.strip()}")
            out[f"{robot} {walk}"] = path
    return out


def simulate(src: Path, options: list[str], folder: Path) -> dict[str, float | str]:
    """One ``hwpg simulate`` command: its wall and CPU time and what it measured."""
    out = folder / f"out-{os.getpid()}.h5"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = hwpg("simulate", src, "-o", out, "-q", *options)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode not in (0, 3):
        return {"verdict": f"exit {r.returncode}: {r.stderr.strip()[:60]}", "wall": wall, "cpu": cpu}
    with h5py.File(out) as f:
        g = f["simulation"]
        cop_com = np.linalg.norm(g["cop"][:] - g["com"][:, :2], axis=1)
        replayed = float(g.attrs["simulated_until"] - f["time"][0] + g.attrs["settle_time"])
        res: dict[str, float | str] = {
            "verdict": str(g.attrs["verdict"]), "error": float(g.attrs["final_base_error"]),
            "yaw": float(np.degrees(abs(g.attrs["final_yaw_error"]))),
            "rms": float(g.attrs["rms_cop_zmp_distance"]), "cop_com": float(np.nanmax(cop_com)),
            "standing": bool(np.ptp(f["joints/q"][:, 7:], axis=0).max() == 0),
            "replayed": replayed, "wall": wall, "cpu": cpu}
    out.unlink()
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="Talos only")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} {os.getloadavg()[1]:.1f} (2 cores; shared machine: wall time "
          "follows the load)")
    print("| walk | settings | wall | CPU | speed (replayed / wall) | verdict | final base error | yaw | "
          "RMS CoP-ZMP | max CoP-CoM |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, path in plans(folder, args.quick).items():
            settings = SETTINGS if name.startswith("talos") else OTHERS
            for label, options in settings:
                r = simulate(path, options, folder)
                if "error" not in r:
                    print(f"| {name} | {label} | {r['wall']:.2f} s | {r['cpu']:.2f} s | — | {r['verdict']} |")
                    continue
                cop_com = f"{1e3 * float(r['cop_com']):.1f} mm" if r["standing"] else "—"
                print(f"| {name} | {label} | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
                      f"{float(r['replayed']) / float(r['wall']):.1f}x | {r['verdict']} | "
                      f"{1e3 * float(r['error']):.1f} mm | {float(r['yaw']):.2f} deg | "
                      f"{1e3 * float(r['rms']):.0f} mm | {cop_com} |", flush=True)


if __name__ == "__main__":
    main()
