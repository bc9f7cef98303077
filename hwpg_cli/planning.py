"""Planning one script into one trajectory file: parse, plan, validate, write, summarise.

Shared by ``hwpg plan`` (one script) and the batch workers (many), so neither
imports the other.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hwpg_cli.errors import PlanRejected, ValidationFailed


@dataclass(frozen=True)
class PlanOptions:
    """What happens after planning: validation, strictness, verbosity.

    A plan that fails a check is written and raises :class:`ValidationFailed` (exit 3);
    ``strict``: it is not written (:class:`PlanRejected`); ``lenient``: it is a success.
    """

    validate: bool = True
    strict: bool = False
    verbose: bool = False
    progress: bool = False  # a progress line on stderr when it is a terminal (one plan, not -q)
    lenient: bool = False


def plan_one(script: Path, out: Path, spec: Any, overrides: tuple[str, ...], robot: Any = None,
             options: PlanOptions = PlanOptions()) -> tuple[Any, str]:
    """Parse, plan, validate and write one script; return (PlanResult, summary text)."""
    from hwpg_cli.language.parser import read_script

    name, text = read_script(script)
    return plan_text(name, text, out, spec, overrides, robot, options)


def plan_text(name: str, text: str, out: Path, spec: Any, overrides: tuple[str, ...], robot: Any = None,
              options: PlanOptions = PlanOptions(), shown: Path | None = None) -> tuple[Any, str]:
    """Plan the script ``text`` (read from ``name``) into ``out``; return (PlanResult, summary text).

    Args:
        robot: a robot model built earlier from ``spec`` (None: build it).
        shown: the path the summary names (default ``out``), when ``out`` is a scratch file.
    """
    from hwpg_cli.plugins import load_plugins
    from hwpg_cli.progress import PlanProgress

    load_plugins()
    progress = PlanProgress.for_terminal(f"planning {Path(name).name}", quiet=not options.progress)
    try:
        return _plan_text(name, text, out, spec, overrides, robot, options, shown, progress)
    finally:
        progress.close()


def _plan_text(name: str, text: str, out: Path, spec: Any, overrides: tuple[str, ...], robot: Any,
               options: PlanOptions, shown: Path | None, progress: Any) -> tuple[Any, str]:
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.io.plan_file import plan_contents
    from hwpg_cli.io.trajectory_file import write_trajectory
    from hwpg_cli.language.parser import parse_override, parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.robot.walk_defaults import walk_defaults_state
    from hwpg_cli.signals import phase

    t0 = time.perf_counter()
    state = parse_text(text, name, state=walk_defaults_state(spec, name))
    for i, ov in enumerate(overrides, start=1):
        parse_override(ov, i, state)
    phase("plan")  # fault injection (tests): a signal while planning
    gen = PatternGenerator(spec, state, robot)
    gen.on_stage = progress.stage
    result = gen.run()
    attrs, datasets, groups = plan_contents(result, text, Path(name).name)
    report_lines: list[str] = []
    report = None
    t_check = time.perf_counter()
    if options.validate:
        from hwpg_cli.validation import inputs_from_datasets, run_checks

        phase("validate")
        progress.stage("validation")
        report = run_checks(*inputs_from_datasets(datasets, attrs, groups), robot=getattr(result, "robot", None))
        lines = report.summary_lines(timings=options.verbose)
        report_lines = lines if options.verbose else [lines[0]] + [ln for ln in lines[1:] if "FAIL" in ln[:8]]
        if options.strict and not report.passed:
            failed = "; ".join(f"{c.name}: {c.message}" for c in report.failed)
            raise PlanRejected(f"{name}: the plan fails validation (--strict): {failed}")
        datasets.update(report.datasets())
        groups.update(report.group_attrs())
    t_check = time.perf_counter() - t_check
    progress.stage("writing")
    with atomic_output(out) as tmp:
        write_trajectory(tmp, attrs, datasets, groups)
    elapsed = time.perf_counter() - t0
    line = summary(shown or out, result, elapsed - t_check)
    line += f", validated in {t_check:.2f} s" if options.validate else ""
    text = "\n".join([line] + report_lines)
    if report is not None and not report.passed and not options.lenient:
        from hwpg_cli.validation.verdict import failure_message

        raise ValidationFailed(failure_message(shown or out, report), text, int(result.time.shape[0]))
    return result, text


def summary(out: Path, r: Any, elapsed: float) -> str:
    """The one-line summary of a plan written to ``out`` in ``elapsed`` [s]."""
    import numpy as np

    duration = r.time[-1]
    parts = [f"{out}: {r.time.shape[0]} samples ({duration:.2f} s), {len(r.plan.steps)} steps, {r.spec.name}, "
             f"{r.algorithm.name}"]
    if r.motion is not None:
        e = np.linalg.norm(r.motion.zmp - r.zmp_reference, axis=1)
        msg = f"multibody ZMP error max {e.max() * 1e3:.1f} mm, RMS {np.sqrt(np.mean(e * e)) * 1e3:.1f} mm"
        if r.zmp_stage1 is not None:
            e1 = np.linalg.norm(r.zmp_stage1 - r.zmp_reference, axis=1)
            msg += f" (stage 1: max {e1.max() * 1e3:.1f} mm)"
        parts.append(msg)
    parts.append(f"planned and written in {elapsed:.2f} s ({duration / elapsed:.0f}x real time)")
    return "; ".join(parts)
