"""What a worker does with a job: plan it, replay it, or both, into the bytes of its output file.

The client reads every input (so that a worker needs no access to the user's
files) and writes every output (atomically, in the layout of a local run);
a worker only computes, in a scratch folder of its own. A job never raises: a
failure is a result with its exit code and one-line error.

The robot model is built once per worker thread and reused by its later jobs
(:func:`robot_loads` counts the builds, for tests and benchmarks).
"""

from __future__ import annotations

import os
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from hwpg_cli.batch.jobs import Job, JobResult, failed_result
from hwpg_cli.errors import EXIT_OK, EXIT_REJECTED, TrajectoryFileError, ValidationFailed
from hwpg_cli.planning import PlanOptions


@dataclass(frozen=True)
class Task:
    """A job with its input file's contents, as the client read them (UTF-8 script text or HDF5 bytes)."""

    job: Job
    source: bytes


@dataclass(frozen=True)
class Outcome:
    """A finished job: its result row and the bytes of its output file (None when it failed)."""

    result: JobResult
    contents: bytes | None = None


class Work(Protocol):
    """A kind of job: ``prepare`` runs on the client, the call on a worker."""

    @property
    def noun(self) -> str: ...  # "plans", "simulations": for "3 of 40 plans failed"

    def prepare(self, job: Job) -> Task: ...

    def __call__(self, task: Task) -> Outcome: ...


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


_cache = threading.local()
_loads_lock = threading.Lock()
_loads: dict[str, int] = {}


def robot_loads() -> dict[str, int]:
    """How many times this process built each robot model (robot name → count)."""
    with _loads_lock:
        return dict(_loads)


def _cached_robot(spec: Any) -> Any:
    models = getattr(_cache, "models", {})
    return models.get((spec.name, spec.source, spec.text))


def _remember_robot(spec: Any, model: Any) -> None:
    models = _cache.__dict__.setdefault("models", {})
    key = (spec.name, spec.source, spec.text)
    if model is not None and models.get(key) is not model:
        models[key] = model
        with _loads_lock:
            _loads[spec.name] = _loads.get(spec.name, 0) + 1


@contextmanager
def scratch() -> Iterator[Path]:
    """A private folder for a job's files on the worker, removed afterwards."""
    from hwpg_cli import signals

    with tempfile.TemporaryDirectory(prefix="hwpg-job-") as d:
        signals.live_temporaries.add(Path(d))  # removed by a worker's SIGTERM handler too
        try:
            yield Path(d)
        finally:
            signals.live_temporaries.discard(Path(d))


def _guarded(job: Job, body: Callable[[], Outcome]) -> Outcome:
    t0 = time.perf_counter()
    try:
        return body()
    except Exception as exc:  # noqa: BLE001 - a bad job (or a bug in one) must not stop the batch
        return Outcome(failed_result(job, exc, time.perf_counter() - t0, worker_name()))


@dataclass(frozen=True)
class PlanWork:
    """Plan a command script (with the job's overrides) into a trajectory file."""

    spec: Any  # RobotSpec, read once by the client
    options: PlanOptions = PlanOptions()
    noun: str = "plans"
    specs: dict[str, Any] = field(default_factory=dict)  # script -> its RobotSpec (its :robot), if not spec

    def prepare(self, job: Job) -> Task:
        from hwpg_cli.language.parser import read_script

        _, text = read_script(Path(job.script))
        return Task(job, text.encode())

    def __call__(self, task: Task) -> Outcome:
        outcome = _guarded(task.job, lambda: self._plan(task))
        if not outcome.result.robot:  # a failed plan's row names its robot too
            spec = self.specs.get(task.job.script, self.spec)
            outcome = replace(outcome, result=replace(outcome.result, robot=spec.name))
        return outcome

    def _plan(self, task: Task) -> Outcome:
        from hwpg_cli.planning import plan_text

        job, t0 = task.job, time.perf_counter()
        spec = self.specs.get(job.script, self.spec)
        failure: ValidationFailed | None = None
        with scratch() as d:
            out = d / "plan.h5"
            # no per-plan progress line: the batch draws its own, and workers share the terminal
            options = replace(self.options, progress=False)
            try:
                result, line = plan_text(job.script, task.source.decode(), out, spec, job.overrides,
                                         _cached_robot(spec), options, shown=Path(job.output))
                _remember_robot(spec, getattr(result, "robot", None))
                samples = int(result.time.shape[0])
            except ValidationFailed as exc:  # written, but invalid: exit 3, the file is kept
                failure, line, samples = exc, exc.summary, exc.samples
            contents = out.read_bytes()
        first, *rest = line.split("\n")
        verdict_line = rest[0].removeprefix("validation: ") if rest else ""
        code, verdict = (EXIT_OK, "ok") if failure is None else (EXIT_REJECTED, "invalid")
        message = first if failure is None else f"hwpg: error: {failure}"
        row = JobResult(job.script, job.output, job.label, code, verdict, time.perf_counter() - t0,
                        samples, message, verdict_line, tuple(rest), worker=worker_name(), robot=spec.name)
        return Outcome(row, contents)


def simulation_text(verdict: Any) -> str:
    """``stood`` or ``fell at 2.31 s (tilt …)``: the simulation column of the summary."""
    return f"fell at {verdict.fell_at:.2f} s ({verdict.fall_reason})" if verdict.fell else "stood"


def replay_bytes(contents: bytes, options: Any) -> tuple[Any, Any, bytes]:
    """Replay a trajectory file given as bytes: (plan, verdict, bytes of the file with ``/simulation``)."""
    from hwpg_cli.simulate.plan_input import load_plan
    from hwpg_cli.simulate.run import replay_and_write

    with scratch() as d:
        src, out = d / "in.h5", d / "out.h5"
        src.write_bytes(contents)
        plan = load_plan(src)
        _, verdict = replay_and_write(plan, src, out, options)
        return plan, verdict, out.read_bytes()


@dataclass(frozen=True)
class SimulateWork:
    """Replay a trajectory file in pybullet and add its ``/simulation`` group."""

    options: Any  # ReplayOptions
    noun: str = "simulations"

    def prepare(self, job: Job) -> Task:
        from hwpg_cli.simulate.plan_input import load_plan

        plan = load_plan(Path(job.script))  # a bad file is a bad-input row, named as the user named it
        self.options.check(plan.control_period)
        try:
            return Task(job, Path(job.script).read_bytes())
        except OSError as exc:
            raise TrajectoryFileError(f"{job.script}: cannot read ({exc.strerror or exc})") from None

    def __call__(self, task: Task) -> Outcome:
        return _guarded(task.job, lambda: self._simulate(task))

    def _simulate(self, task: Task) -> Outcome:
        job, t0 = task.job, time.perf_counter()
        plan, verdict, contents = replay_bytes(task.source, self.options)
        code = EXIT_REJECTED if verdict.fell else EXIT_OK
        text = simulation_text(verdict)
        row = JobResult(job.script, job.output, job.label, code, "fell" if verdict.fell else "ok",
                        time.perf_counter() - t0, int(plan.time.shape[0]), f"{job.output}: {text}",
                        simulation=text, worker=worker_name())
        return Outcome(row, contents)


@dataclass(frozen=True)
class SweepWork:
    """Plan a script, then replay the plan: one file with ``/validation`` and ``/simulation``."""

    plan: PlanWork
    options: Any  # ReplayOptions
    noun: str = "plans"

    def prepare(self, job: Job) -> Task:
        return self.plan.prepare(job)

    def __call__(self, task: Task) -> Outcome:
        planned = self.plan(task)
        if planned.contents is None:
            return planned
        return _guarded(task.job, lambda: self._simulate(planned))

    def _simulate(self, planned: Outcome) -> Outcome:
        t0 = time.perf_counter()
        _, verdict, contents = replay_bytes(planned.contents or b"", self.options)
        text = simulation_text(verdict)
        r = planned.result
        message = f"{r.output}: the robot {text} in simulation" if verdict.fell else r.message
        # standing does not make an invalid plan valid: it keeps its exit code and verdict
        row = replace(r, exit_code=EXIT_REJECTED if verdict.fell else r.exit_code,
                      verdict="fell" if verdict.fell else r.verdict, duration=r.duration + time.perf_counter() - t0,
                      message=message, simulation=text, details=(*r.details, f"simulation: {text}"))
        return Outcome(row, contents)
