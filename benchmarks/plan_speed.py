"""How fast hwpg plans: samples, wall and CPU time per stage, seconds of motion per second of compute.

    python benchmarks/plan_speed.py            # the Talos listing-1 walk and a 60 s walk
    python benchmarks/plan_speed.py --repeat 5
    python benchmarks/plan_speed.py --markdown # also the README's performance table, machine included

Three figures per walk:
- per stage (median of the repeats), in-process, the robot model already loaded;
- the whole plan in-process (parse, plan, write the HDF5 file);
- the validation checks that ``hwpg plan`` runs after planning (``--no-validate`` skips them);
- ``hwpg plan`` of a trivial script from a cold process (imports and validation included);
- ``hwpg plan`` of the 60 s walk by process CPU time minus that of a one-step plan, with and
  without validation (the real-time ratio a sweep pays), best and median of the runs.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hwpg_cli.io.atomic import atomic_output  # noqa: E402
from hwpg_cli.io.plan_file import plan_contents, write_plan  # noqa: E402
from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402


def long_walk(seconds: float = 60.0) -> str:
    """A straight Talos walk of about ``seconds`` of motion (0.8 s per step)."""
    n = max(2, int((seconds - 4.8) / 0.8))
    steps = ["0.0 -0.085 0.0"] + [f"0.2 {0.17 if i % 2 == 0 else -0.17} 0.0" for i in range(n)]
    steps.append(f"0.0 {0.17 if n % 2 == 0 else -0.17} 0.0")
    return ":stepseq " + "\n  ".join(steps) + "\n"


def bench(name: str, text: str, robot, spec, repeat: int) -> tuple[int, float, list[float]]:
    """Print the stages' costs of ``text``; return (samples, seconds of motion, CPU of each run [s])."""
    walls, cpus, stages = [], [], []
    rows = 0
    duration = 0.0
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "walk.h5"
        for _ in range(repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            state = parse_text(text, name)
            gen = PatternGenerator(spec, state, robot)
            result = gen.run()
            with atomic_output(out) as tmp:
                write_plan(result, tmp, text, name)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
            stages.append(result.timings)
            rows, duration = result.time.shape[0], float(result.time[-1])
    print(f"\n## {name}: {rows} samples, {duration:.2f} s of motion")
    print(f"{'stage':<28}{'wall [ms]':>10}")
    for key in stages[0]:
        if key == "robot":
            continue
        print(f"{key:<28}{statistics.median(s[key] for s in stages) * 1e3:>10.1f}")
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    print(f"{'whole plan + HDF5 write':<28}{wall * 1e3:>10.1f}   (CPU {cpu * 1e3:.1f} ms)")
    print(f"=> {duration / wall:.0f} s of motion planned per s of compute (wall), {duration / cpu:.0f} (CPU); "
          f"best run {duration / min(walls):.0f}x (wall), {duration / min(cpus):.0f}x (CPU)")
    from hwpg_cli.validation import inputs_from_datasets, run_checks

    contents = plan_contents(result, text, name)
    run_checks(*inputs_from_datasets(contents[1], contents[0], contents[2]), robot=robot)  # meshes loaded once
    t = time.perf_counter()
    report = run_checks(*inputs_from_datasets(contents[1], contents[0], contents[2]), robot=robot)
    print(f"{'validation (8 checks)':<28}{(time.perf_counter() - t) * 1e3:>10.1f}   ({report.verdict_line()})")
    return rows, duration, cpus


def cli_cpu(script: Path, out: Path, *options: str) -> float:
    """Process CPU time (user + system) of one ``hwpg plan`` subprocess [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", str(script), "-o", str(out), "-q", *options],
                   cwd=ROOT, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def cli_ratios(repeat: int) -> tuple[float, dict[str, list[float]]]:
    """Real-time ratio of ``hwpg plan`` by process CPU: the 60 s walk minus a trivial one-step plan.

    Returns the walk's seconds of motion and, per option set, the CPU differences [s]."""
    with tempfile.TemporaryDirectory() as d:
        trivial, walk = Path(d) / "trivial.txt", Path(d) / "walk60.txt"
        trivial.write_text(":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n")
        walk.write_text(long_walk(60.0))
        duration = None
        rows: dict[str, list[float]] = {"default (validation)": [], "--no-validate": []}
        runs: dict[str, tuple[list[float], list[float]]] = {k: ([], []) for k in rows}
        for _ in range(repeat):  # interleaved: the load of a shared machine hits every figure alike
            for label, opts in (("default (validation)", ()), ("--no-validate", ("--no-validate",))):
                base = cli_cpu(trivial, Path(d) / "t.h5", *opts)
                long = cli_cpu(walk, Path(d) / "w.h5", *opts)
                rows[label].append(long - base)
                runs[label][0].append(base)
                runs[label][1].append(long)
            if duration is None:
                import h5py

                with h5py.File(Path(d) / "w.h5", "r") as f:
                    duration = float(f["time"][-1])
    print(f"\n## hwpg plan, process CPU of the 60 s walk minus a one-step plan ({repeat} runs, "
          f"load average {os.getloadavg()[0]:.1f})")
    for label, cpu in rows.items():
        ratios = sorted(duration / c for c in cpu)
        print(f"{label:<22} CPU {min(cpu):.2f}–{max(cpu):.2f} s  => {ratios[-1]:.0f}x real time best, "
              f"{statistics.median(ratios):.0f}x median")
        # noise only adds CPU: each process's least CPU is its cost, their difference the walk's
        base, long = runs[label]
        print(f"{'':<22} least walk − least one-step: {min(long):.2f} − {min(base):.2f} s => "
              f"{duration / (min(long) - min(base)):.0f}x (one-step plans {min(base):.2f}–{max(base):.2f} s)")
    assert duration is not None
    return duration, rows


def machine() -> str:
    """The CPU model, its core count and the load average now (the figures depend on all three)."""
    model = "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"


def table(walks: list[tuple[str, int, float, list[float]]], cli: tuple[float, dict[str, list[float]]],
          where: str) -> str:
    """The README's performance table (markdown) from the figures of one run."""
    out = [f"Measured by `python benchmarks/plan_speed.py --markdown` on {where}; process CPU time "
           "(the machine is shared: wall times there are longer).", "",
           "| what | motion | CPU | real-time ratio (best / median) |", "| --- | --- | --- | --- |"]
    for name, rows, duration, cpus in walks:
        ratios = sorted(duration / c for c in cpus)
        out.append(f"| plan + HDF5 write in-process, {name} ({rows:,} samples) | {duration:.1f} s | "
                   f"{statistics.median(cpus) * 1e3:.0f} ms | {ratios[-1]:.0f}× / {statistics.median(ratios):.0f}× |")
    duration, per_option = cli
    for label, cpu in per_option.items():
        ratios = sorted(duration / c for c in cpu)
        what = "`hwpg plan`, 60 s walk, default (validation included)" if label.startswith("default") else \
            "`hwpg plan --no-validate`, 60 s walk"
        out.append(f"| {what}, minus a one-step plan | {duration:.1f} s | {min(cpu):.2f}–{max(cpu):.2f} s | "
                   f"{ratios[-1]:.0f}× / {statistics.median(ratios):.0f}× |")
    return "\n".join(out)


def cold_process() -> float:
    with tempfile.TemporaryDirectory() as d:
        script = Path(d) / "trivial.txt"
        script.write_text(":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n")
        times = []
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", str(script), "-o", str(Path(d) / "t.h5"), "-q"],
                           cwd=ROOT, check=True)
            times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--markdown", action="store_true", help="print the README's performance table at the end")
    args = ap.parse_args()
    where = machine()
    load_plugins()
    spec = load_robot_spec("talos")
    t = time.perf_counter()
    robot = load_robot(spec)
    print(f"Talos model load: {(time.perf_counter() - t) * 1e3:.0f} ms (once per process)")
    walks = [("Talos listing 1", *bench("talos-listing1", (ROOT / "commands/talos-listing1.txt").read_text(), robot,
                                         spec, args.repeat)),
             ("60 s walk", *bench("talos-60s", long_walk(60.0), robot, spec, max(1, args.repeat // 2)))]
    print(f"\nhwpg plan of a trivial script from a cold process: {cold_process():.2f} s (best of 3)")
    cli = cli_ratios(max(2, args.repeat // 2))
    if args.markdown:
        print("\n" + table(walks, cli, f"{where} at the start, {os.getloadavg()[0]:.1f} at the end"))


if __name__ == "__main__":
    main()
