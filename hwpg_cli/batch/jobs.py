"""The job model of a batch: one input file, its overrides, its output file; sweeps; results.

A job is the same whatever runs it (this process, local worker processes, a
Dask cluster) and whatever it does (plan, simulate, plan then simulate).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from hwpg_cli.errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_REJECTED, EXIT_RUNTIME, HwpgError, OptionError, ScriptError
from hwpg_cli.language.tokens import read_number


@dataclass(frozen=True)
class Job:
    """One plan (or replay) to make.

    Attributes:
        script: the input file: a command script (plan) or a trajectory file (simulate).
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
        simulation: the replay's verdict, ``stood`` or ``fell at … s (…)`` ("" when not simulated).
        worker: which process ran the job (``host:pid``).
        robot: the robot's name (``--robot``, else the script's ``:robot``; "" for replays and failures).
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
    simulation: str = ""
    worker: str = ""
    robot: str = ""  # the robot planned on (plans only)


#: the most jobs one batch may make (scripts × every sweep's values)
MAX_JOBS = 10000

VERDICTS = {EXIT_OK: "ok", EXIT_BAD_INPUT: "bad input", EXIT_REJECTED: "rejected", EXIT_RUNTIME: "error"}


def parse_sweep(text: str) -> tuple[str, list[str]]:
    """``name=a:b:step`` (inclusive range) or ``name=v1,v2,…`` → (name, value texts)."""
    if "=" not in text:
        raise OptionError(f"--sweep {text!r} (expected name=start:stop:step or name=v1,v2,...)")
    name, _, spec = text.partition("=")
    name = name.strip().lstrip(":")
    if ":" in spec:
        parts = spec.split(":")
        numbers = [read_number(p.strip()) for p in parts]
        if len(parts) != 3 or any(x is None for x in numbers):
            raise OptionError(f"--sweep {text!r}: {spec!r} (expected start:stop:step, three numbers)")
        start, stop, step = (float(x) for x in numbers if x is not None)
        if not all(map(math.isfinite, (start, stop, step))) or step <= 0 or stop < start:
            raise OptionError(f"--sweep {text!r} (expected start:stop:step with step > 0 and stop >= start)")
        n = int(round((stop - start) / step))
        if abs(start + n * step - stop) > 1e-9 * max(1.0, abs(stop)):
            n = int((stop - start) / step + 1e-9)
        if n + 1 > MAX_JOBS:
            raise OptionError(f"--sweep {text!r} makes {n + 1} values (expected at most {MAX_JOBS})")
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
    total = len(scripts) * math.prod(len(values) for _, values in axes)
    if total > MAX_JOBS:
        sizes = " x ".join([str(len(scripts))] + [str(len(v)) for _, v in axes])
        raise OptionError(f"{sizes} = {total} jobs (scripts x sweep values; expected at most {MAX_JOBS}): "
                          "use coarser sweeps or several batches")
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


def failed_result(job: Job, exc: BaseException, duration: float = 0.0, worker: str = "") -> JobResult:
    """The row of a job that ended with ``exc``: its exit code, verdict and one-line error."""
    if isinstance(exc, HwpgError):
        text = str(exc)
        # an error inside a batch names its script (a script error already starts with it)
        named = isinstance(exc, ScriptError) or text.startswith(job.script)
        msg = text if isinstance(exc, ScriptError) else f"hwpg: error: {text if named else f'{job.script}: {text}'}"
        code = exc.exit_code
    else:
        first = str(exc).splitlines()[0] if str(exc) else ""
        msg, code = f"hwpg: internal error: {job.script}: {type(exc).__name__}: {first}", EXIT_RUNTIME
    return JobResult(job.script, job.output, job.label, code, VERDICTS[code], duration, 0, msg, worker=worker)


def simulation_jobs(inputs: Iterable[Path], outdir: Path | None) -> list[Job]:
    """One replay job per trajectory file (a folder stands for its ``*.h5``); output in place or in ``outdir``."""
    files: list[Path] = []
    for path in inputs:
        if path.is_dir():
            found = sorted(p for p in path.glob("*.h5") if not p.name.startswith("."))
            if not found:
                raise OptionError(f"{path}: no .h5 file in this folder (expected trajectory files)")
            files += found
        else:
            files.append(path)
    jobs = [Job(str(p), str(outdir / p.name if outdir is not None else p)) for p in files]
    outs = [j.output for j in jobs]
    if len(set(outs)) != len(outs):
        raise OptionError("two jobs would write the same file (the same file twice, or the same name in two "
                          "folders with -o): simulate them into separate folders")
    return jobs
