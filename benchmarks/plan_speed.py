"""How fast hwpg plans: samples, wall and CPU time per stage, seconds of motion per second of compute.

    python benchmarks/plan_speed.py            # the Talos listing-1 walk and a 60 s walk
    python benchmarks/plan_speed.py --repeat 5
    python benchmarks/plan_speed.py --markdown # also the README's performance table, machine included

Figures, for the Talos listing-1 walk and a 60 s straight walk:
- per stage (wall, median of the repeats), in-process, the robot model already loaded;
- process CPU in-process, least of the repeats: the plan alone (parse and PatternGenerator.run),
  the HDF5 write, the validation checks ``hwpg plan`` runs after planning (``--no-validate``
  skips them), and their sums;
- ``hwpg plan`` of a trivial script from a cold process (imports and validation included);
- ``hwpg plan`` of the 60 s walk by process CPU time minus that of a one-step plan, with and
  without validation (the real-time ratio a sweep pays): the least walk minus the least one-step
  plan of interleaved runs, and the range of the pairs.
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
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hwpg_cli.cli.main  # noqa: E402,F401  (first: one BLAS thread, as in every hwpg process, before numpy loads)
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


@dataclass(frozen=True)
class WalkFigures:
    """Process CPU of each repeat [s]: the plan alone (parse + PatternGenerator.run), the HDF5
    write, the validation checks; ``rows`` samples, ``duration`` seconds of motion."""

    rows: int
    duration: float
    plan: list[float]
    write: list[float]
    validation: list[float]


def bench(name: str, text: str, robot, spec, repeat: int) -> WalkFigures:
    """Print the stages' costs of ``text`` and the CPU of plan, write and validation, in-process."""
    from hwpg_cli.validation import inputs_from_datasets, run_checks

    plan_cpu, write_cpu, check_cpu, stages = [], [], [], []
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "walk.h5"
        for _ in range(repeat):
            c0 = time.process_time()
            result = PatternGenerator(spec, parse_text(text, name), robot).run()
            c1 = time.process_time()
            with atomic_output(out) as tmp:
                write_plan(result, tmp, text, name)
            c2 = time.process_time()
            contents = plan_contents(result, text, name)
            c3 = time.process_time()
            report = run_checks(*inputs_from_datasets(contents[1], contents[0], contents[2]), robot=robot)
            check_cpu.append(time.process_time() - c3)
            plan_cpu.append(c1 - c0)
            write_cpu.append(c2 - c1)
            stages.append(result.timings)
    fig = WalkFigures(result.time.shape[0], float(result.time[-1]), plan_cpu, write_cpu, check_cpu)
    print(f"\n## {name}: {fig.rows} samples, {fig.duration:.2f} s of motion ({repeat} repeats)")
    print(f"{'stage':<28}{'wall [ms]':>10}   (median)")
    for key in stages[0]:
        if key != "robot":
            print(f"{key:<28}{statistics.median(s[key] for s in stages) * 1e3:>10.1f}")
    print(f"{'CPU [ms]':<28}{'least':>10}{'median':>10}   real-time ratio (least CPU)")
    for label, cpu in (("plan", plan_cpu), ("HDF5 write", write_cpu), ("validation (8 checks)", check_cpu),
                       ("plan + write", _sums(plan_cpu, write_cpu)),
                       ("plan + write + validation", _sums(plan_cpu, write_cpu, check_cpu))):
        print(f"{label:<28}{min(cpu) * 1e3:>10.1f}{statistics.median(cpu) * 1e3:>10.1f}   "
              f"{fig.duration / min(cpu):.0f}x")
    print(f"(validation: {report.verdict_line()})")
    return fig


def _sums(*runs: list[float]) -> list[float]:
    return [sum(r) for r in zip(*runs)]


def cli_cpu(script: Path, out: Path, *options: str) -> float:
    """Process CPU time (user + system) of one ``hwpg plan`` subprocess [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", str(script), "-o", str(out), "-q", *options],
                   cwd=ROOT, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


@dataclass(frozen=True)
class CliFigures:
    """Process CPU [s] of each ``hwpg plan`` run, per option set: the one-step plans and the walks."""

    duration: float
    one_step: dict[str, list[float]]
    walk: dict[str, list[float]]

    def least_difference(self, label: str) -> float:
        """The least walk CPU minus the least one-step CPU [s]: noise only ever adds CPU to a
        process, so each least is the nearest to its cost, and the difference is the walk's."""
        return min(self.walk[label]) - min(self.one_step[label])

    def pair_differences(self, label: str) -> list[float]:
        """The walk's CPU minus the one-step plan's in each interleaved pair [s], sorted (a pair whose
        difference is not positive was swamped by the machine's noise)."""
        return sorted(w - b for b, w in zip(self.one_step[label], self.walk[label]))

    def pairs(self, label: str) -> str:
        """The pairs' differences [s] as text: their range and median."""
        d = self.pair_differences(label)
        return f"pairs {d[0]:.2f}–{d[-1]:.2f} s, median {statistics.median(d):.2f} s"


OPTIONS = {"default (validation)": (), "--no-validate": ("--no-validate",)}


def cli_ratios(repeat: int) -> CliFigures:
    """``hwpg plan`` of the 60 s walk and of a trivial one-step plan, by process CPU, interleaved
    (the load of a shared machine hits every figure alike)."""
    with tempfile.TemporaryDirectory() as d:
        trivial, walk = Path(d) / "trivial.txt", Path(d) / "walk60.txt"
        trivial.write_text(":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n")
        walk.write_text(long_walk(60.0))
        one_step: dict[str, list[float]] = {k: [] for k in OPTIONS}
        walks: dict[str, list[float]] = {k: [] for k in OPTIONS}
        for _ in range(repeat):
            for label, opts in OPTIONS.items():
                one_step[label].append(cli_cpu(trivial, Path(d) / "t.h5", *opts))
                walks[label].append(cli_cpu(walk, Path(d) / "w.h5", *opts))
        import h5py

        with h5py.File(Path(d) / "w.h5", "r") as f:
            duration = float(f["time"][-1])
    fig = CliFigures(duration, one_step, walks)
    print(f"\n## hwpg plan, process CPU of the 60 s walk minus a one-step plan ({repeat} interleaved runs, "
          f"load average {os.getloadavg()[0]:.1f})")
    for label in OPTIONS:
        diff = fig.least_difference(label)
        print(f"{label:<22} least walk − least one-step: {min(walks[label]):.2f} − {min(one_step[label]):.2f} s "
              f"= {diff:.2f} s => {duration / diff:.0f}x real time")
        print(f"{'':<22} one-step plans {min(one_step[label]):.2f}–{max(one_step[label]):.2f} s, walks "
              f"{min(walks[label]):.2f}–{max(walks[label]):.2f} s; {fig.pairs(label)}")
    return fig


def machine() -> str:
    """The CPU model, its core count and the load average now (the figures depend on all three)."""
    model = "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"


def table(walks: list[tuple[str, WalkFigures]], cli: CliFigures, where: str) -> str:
    """The README's performance table (markdown) from the figures of one run."""
    out = [f"Measured by `python benchmarks/plan_speed.py --markdown` on {where}; process CPU time, the least "
           "of the repeats (the machine is shared: wall times there are longer).", "",
           "| what | motion | CPU | real-time ratio |", "| --- | --- | --- | --- |"]
    for name, w in walks:
        for what, cpu in (("plan in-process", w.plan), ("plan + HDF5 write in-process", _sums(w.plan, w.write)),
                          ("validation in-process", w.validation)):
            out.append(f"| {what}, {name} ({w.rows:,} samples) | {w.duration:.1f} s | {min(cpu) * 1e3:.0f} ms | "
                       f"{w.duration / min(cpu):.0f}× |")
    for label in OPTIONS:
        what = "`hwpg plan`, 60 s walk, default (validation included)" if label.startswith("default") else \
            "`hwpg plan --no-validate`, 60 s walk"
        diff = cli.least_difference(label)
        out.append(f"| {what}, least minus least of a one-step plan ({cli.pairs(label)}) | "
                   f"{cli.duration:.1f} s | {diff:.2f} s | {cli.duration / diff:.0f}× |")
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
    walks = [("Talos listing 1", bench("talos-listing1", (ROOT / "commands/talos-listing1.txt").read_text(), robot,
                                         spec, args.repeat)),
             ("60 s walk", bench("talos-60s", long_walk(60.0), robot, spec, args.repeat))]
    print(f"\nhwpg plan of a trivial script from a cold process: {cold_process():.2f} s (best of 3)")
    cli = cli_ratios(args.repeat)
    if args.markdown:
        print("\n" + table(walks, cli, f"{where} at the start, {os.getloadavg()[0]:.1f} at the end"))


if __name__ == "__main__":
    main()
