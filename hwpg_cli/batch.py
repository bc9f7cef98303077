"""Planning many scripts and parameter sets: jobs, sweeps, parallel runs, the summary.

A job is one script with its overrides and its output file. A batch runs
jobs in worker processes (each builds its robot once), in submission order
for the summary, and never lets one job's failure leave a file behind.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import os
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path

from hwpg_cli.errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_REJECTED, EXIT_RUNTIME, HwpgError, OptionError


@dataclass(frozen=True)
class Job:
    """One plan to make.

    Attributes:
        script: the command script.
        output: the HDF5 file to write.
        overrides: ``--set`` texts, applied in order after the script.
        label: the swept values, e.g. ``stepheight=0.05`` (empty without a sweep).
    """

    script: str
    output: str
    overrides: tuple[str, ...] = ()
    label: str = ""


@dataclass(frozen=True)
class JobResult:
    """How a job ended.

    Attributes:
        exit_code: 0, 1, 2 or 3 as for a single ``hwpg plan``.
        message: the summary line on success, the one-line error otherwise.
        duration: wall time [s]; samples: rows planned (0 on failure).
        verdict: ``ok``, ``bad input``, ``rejected`` or ``error``.
        validation: the validation's verdict line ("" when not validated).
        details: lines printed after the message (the failed checks).
    """

    script: str
    output: str
    label: str
    exit_code: int
    verdict: str
    duration: float
    samples: int
    message: str
    validation: str = ""
    details: tuple[str, ...] = ()


VERDICTS = {EXIT_OK: "ok", EXIT_BAD_INPUT: "bad input", EXIT_REJECTED: "rejected", EXIT_RUNTIME: "error"}


def parse_sweep(text: str) -> tuple[str, list[str]]:
    """``name=a:b:step`` (inclusive range) or ``name=v1,v2,…`` → (name, value texts)."""
    if "=" not in text:
        raise OptionError(f"--sweep {text!r} (expected name=start:stop:step or name=v1,v2,...)")
    name, _, spec = text.partition("=")
    name = name.strip().lstrip(":")
    if ":" in spec:
        parts = spec.split(":")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise OptionError(f"--sweep {text!r}: {spec!r} (expected start:stop:step, three numbers)") from None
        if len(parts) != 3 or step <= 0 or stop < start:
            raise OptionError(f"--sweep {text!r} (expected start:stop:step with step > 0 and stop >= start)")
        n = int(round((stop - start) / step))
        if abs(start + n * step - stop) > 1e-9 * max(1.0, abs(stop)):
            n = int((stop - start) / step + 1e-9)
        if n + 1 > 10000:
            raise OptionError(f"--sweep {text!r} makes {n + 1} values (expected at most 10000)")
        values = [_fmt(start + i * step) for i in range(n + 1)]
    else:
        values = [v for v in spec.split(",") if v.strip()]
        if not values:
            raise OptionError(f"--sweep {text!r} has no value (expected name=v1,v2,...)")
    return name, values


def _fmt(x: float) -> str:
    return f"{round(x, 10):g}"


def make_jobs(scripts: Iterable[Path], outdir: Path | None, single_output: Path | None,
              overrides: tuple[str, ...], sweeps: tuple[str, ...]) -> list[Job]:
    """All (script × sweep combination) jobs with their output files."""
    scripts = list(scripts)
    axes = [parse_sweep(s) for s in sweeps]
    combos = list(itertools.product(*[[(n, v) for v in vals] for n, vals in axes])) if axes else [()]
    jobs = []
    for script in scripts:
        for combo in combos:
            label = "_".join(f"{n}={v}" for n, v in combo)
            sets = overrides + tuple(f"{n}={v}" for n, v in combo)
            if single_output is not None:
                out = single_output
            else:
                name = script.stem + (f"_{label}" if label else "") + ".h5"
                out = (outdir or Path(".")) / name
            jobs.append(Job(str(script), str(out), sets, label))
    outs = [j.output for j in jobs]
    if len(set(outs)) != len(outs):
        raise OptionError("two jobs would write the same file (scripts with the same name stem?): "
                          "plan them into separate folders")
    return jobs


# -- running --------------------------------------------------------------------------------------

_robots: dict[str, object] = {}


def run_job(job: Job, robot: str, options=None) -> JobResult:
    """Plan one job in this process; never raises for a bad job (the result says how it ended)."""
    from hwpg_cli.cli.plan import PlanOptions, plan_one
    from hwpg_cli.robot.robot_file import load_robot_spec

    t0 = time.perf_counter()
    try:
        spec = load_robot_spec(robot)
        result, line = plan_one(Path(job.script), Path(job.output), spec, job.overrides, _robots.get(robot),
                                options or PlanOptions())
        _robots[robot] = result.robot
        first, *rest = line.split("\n")
        verdict_line = rest[0].removeprefix("validation: ") if rest else ""
        return JobResult(job.script, job.output, job.label, EXIT_OK, "ok", time.perf_counter() - t0,
                         int(result.time.shape[0]), first, verdict_line, tuple(rest))
    except HwpgError as exc:
        from hwpg_cli.errors import ScriptError

        msg = str(exc) if isinstance(exc, ScriptError) else f"hwpg: error: {exc}"
        return JobResult(job.script, job.output, job.label, exc.exit_code, VERDICTS[exc.exit_code],
                         time.perf_counter() - t0, 0, msg)
    except Exception as exc:  # noqa: BLE001 - a bug in one job must not stop the batch
        first = str(exc).splitlines()[0] if str(exc) else ""
        return JobResult(job.script, job.output, job.label, EXIT_RUNTIME, "error", time.perf_counter() - t0, 0,
                         f"hwpg: internal error: {type(exc).__name__}: {first}")


def _worker_init() -> None:
    # Workers leave SIGINT to the parent, which cancels the batch; SIGTERM still ends them.
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from hwpg_cli.plugins import load_plugins

    load_plugins()


def run_batch(jobs: list[Job], robot: str, workers: int, fail_fast: bool,
              on_done: Callable[[JobResult], None], options=None) -> list[JobResult]:
    """Run jobs on ``workers`` processes; results in job order."""
    if workers <= 1 or len(jobs) == 1:
        results = []
        for job in jobs:
            r = run_job(job, robot, options)
            results.append(r)
            on_done(r)
            if fail_fast and r.exit_code:
                break
        return results
    results: dict[int, JobResult] = {}
    pending: dict[Future, int] = {}
    queue = list(enumerate(jobs))
    with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init) as pool:
        try:
            stop = False
            while (queue and not stop) or pending:
                while queue and not stop and len(pending) < 2 * workers:
                    i, job = queue.pop(0)
                    pending[pool.submit(run_job, job, robot, options)] = i
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    results[i] = fut.result()
                    on_done(results[i])
                    if fail_fast and results[i].exit_code:
                        stop = True
                if stop:
                    for fut in pending:
                        fut.cancel()
                    for fut, i in list(pending.items()):
                        if not fut.cancelled():
                            results[i] = fut.result()
                            on_done(results[i])
                    pending.clear()
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            raise
    return [results[i] for i in sorted(results)]


def batch_exit_code(results: list[JobResult], planned: int) -> int:
    """0 only if every job ran and succeeded; else 1 for any unexpected error, 2 for bad input, 3 rejected."""
    codes = {r.exit_code for r in results}
    if codes <= {EXIT_OK} and len(results) == planned:
        return EXIT_OK
    for code in (EXIT_RUNTIME, EXIT_BAD_INPUT, EXIT_REJECTED):
        if code in codes:
            return code
    return EXIT_RUNTIME  # stopped early (fail-fast) without a failure code: should not happen


def summary_table(results: list[JobResult]) -> str:
    rows = [("script", "values", "exit", "verdict", "time [s]", "samples")]
    rows += [(os.path.basename(r.script), r.label or "-", str(r.exit_code), r.verdict, f"{r.duration:.2f}",
              str(r.samples)) for r in results]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows)


SUMMARY_FIELDS = ("script", "output", "label", "exit_code", "verdict", "duration", "samples", "validation", "message")


def summary_text(results: list[JobResult], fmt: str) -> str:
    """The machine-readable summary (``json`` or ``csv``): one record per job, one line per record."""
    records = [{k: asdict(r)[k] for k in SUMMARY_FIELDS} for r in results]
    if fmt == "json":
        return json.dumps(records, indent=2) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    w.writeheader()
    w.writerows(records)
    return buf.getvalue()
