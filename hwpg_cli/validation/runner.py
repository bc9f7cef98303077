"""Run every registered check on one plan and collect the :class:`ValidationReport`."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

# Importing the check modules registers them, in this order.
from hwpg_cli.validation import collision, feet, joints, reach, zmp  # noqa: F401
from hwpg_cli.validation.base import CHECKS
from hwpg_cli.validation.context import CheckContext, Thresholds
from hwpg_cli.validation.report import FAIL, CheckResult, ValidationReport
from hwpg_cli.validation.zmp import zmp_source

ORDER = ("zmp_support", "joint_limits", "joint_velocities", "stance_sliding", "foot_clearance", "feet_tracking",
         "leg_reach", "self_collision")
#: checks run before the others (the report keeps ORDER): the self-collision check's forward
#: kinematics serve the feet and reach checks, which run next, and are then let go (48 doubles
#: a sample: long walks do not hold them while the other checks run)
RUN_FIRST = ("self_collision", "feet_tracking", "leg_reach")


def run_checks(data: Mapping[str, Any], attrs: Mapping[str, Any], robot=None, *,
               thresholds: Thresholds | None = None, only: Iterable[str] | None = None) -> ValidationReport:
    """Check a plan: ZMP support, joint limits, feet, reach, self-collision.

    Args:
        data: the plan's datasets by path (``"time"``, ``"zmp/multibody"``, ``"joints/q"``,
            ``"feet/left/position"`` …, as in ``docs/hdf5.md``): numpy arrays, or objects
            with a ``values`` array (:class:`~hwpg_cli.io.trajectory_file.Dataset`).
        attrs: root attributes, and group attributes as ``"group/attribute"``
            (``"footsteps/sole_xmin"``, ``"joints/joint_names"``, ``"joints/legs"``); see
            :func:`~hwpg_cli.validation.context.flatten_attrs`.
        robot: the plan's :class:`~hwpg_cli.robot.multibody.MultibodyRobot` (saves loading
            it again); None builds it from the ``robot_file`` attribute when needed.
        thresholds: limits of the checks (defaults: :class:`Thresholds`).
        only: run only these checks (names), in the standard order.

    Returns:
        The report; a check that cannot run on this plan is skipped, not failed. A check
        that raises becomes a failure naming the error (the plan is not declared valid
        on a check that did not run).
    """
    t0 = time.perf_counter()
    ctx = CheckContext(data, attrs, robot, thresholds)
    names = [n for n in ORDER if n in CHECKS] + [n for n in CHECKS if n not in ORDER]
    if only is not None:
        wanted = set(only)
        unknown = wanted - set(names)
        if unknown:
            raise KeyError(f"unknown checks: {', '.join(sorted(unknown))} (checks: {', '.join(names)})")
        names = [n for n in names if n in wanted]
    results = {}
    first = [n for n in RUN_FIRST if n in names]
    for name in first + [n for n in names if n not in first]:
        check = CHECKS[name]
        t = time.perf_counter()
        shared = sum(ctx.shared_costs.values())
        try:
            r = check.function(ctx)
        except (ValueError, KeyError, IndexError, np.linalg.LinAlgError) as exc:
            r = CheckResult(name=name, title=check.title, status=FAIL,
                            message=f"could not run: {type(exc).__name__}: {exc}")
        # a check's own cost, without the model loading and kinematics it triggered for all
        own = time.perf_counter() - t - (sum(ctx.shared_costs.values()) - shared)
        results[name] = dataclasses.replace(r, seconds=max(own, 0.0))
        if first and name == first[-1]:
            ctx.forget_kinematics()
    return ValidationReport(tuple(results[n] for n in names), zmp_source=zmp_source(ctx),
                            seconds=time.perf_counter() - t0, shared_costs=dict(ctx.shared_costs))
