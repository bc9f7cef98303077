"""The waist-bound posture's fast paths against their plain definitions: the joint-limit verdict against
an exhaustive per-value check, the column extremes against numpy's, and the samples-last realization
against the one from (n, 3, 3) waist rotations (the step-over planner's entry) and the one in one chunk."""

from __future__ import annotations

import numpy as np
import pytest

from hwpg_cli.errors import JointLimitExceeded
from hwpg_cli.language.parser import parse_text
from hwpg_cli.pipeline import PatternGenerator, load_robot
from hwpg_cli.plugins import load_plugins
from hwpg_cli.posture.waist_bound import LIMIT_TOLERANCE, WaistBoundRealization, column_extremes
from hwpg_cli.robot.robot_file import load_robot_spec

RNG = np.random.default_rng(20261218)


@pytest.fixture(scope="module")
def talos():
    load_plugins()
    spec = load_robot_spec("talos")
    return spec, load_robot(spec)


def _stage1(spec, robot, text):
    from hwpg_cli.core import stages

    gen = PatternGenerator(spec, parse_text(text, "walk"), robot)
    steps = stages.footsteps(gen.ctx, gen.algorithm)
    return steps, stages.stage1(steps, gen.algorithm)


@pytest.mark.parametrize("n", [0, 1, 63, 64, 65, 1000])
def test_column_extremes_are_the_least_and_largest_values_nan_ignored(n):
    a = RNG.normal(size=(n, 9))
    a[RNG.uniform(size=a.shape) < 0.05] = np.nan
    a[: n // 2, 4] = np.nan  # a column half NaN, and one of a single value
    lo, hi = column_extremes(a)
    for c in range(a.shape[1]):
        values = [float(v) for v in a[:, c] if not np.isnan(v)]
        assert lo[c] == min(values, default=np.inf) and hi[c] == max(values, default=-np.inf)


def test_joint_limit_verdict_is_the_exhaustive_one(talos):
    """Moving joints put just inside, at and just past their limits (by ulps around the tolerance): the
    realization rejects exactly the configurations a per-value check rejects, naming the worst joint."""
    spec, robot = talos
    realizer = WaistBoundRealization(robot, 1.0, robot.com(robot.q_ref))
    idx = realizer.moving_joints()
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    time = np.arange(50) * 0.005
    for trial in range(300):
        q = np.repeat(robot.q_ref[None], 50, axis=0)
        k, j = int(RNG.integers(50)), idx[int(RNG.integers(len(idx)))]
        edge = lo[j] - LIMIT_TOLERANCE if trial % 2 else hi[j] + LIMIT_TOLERANCE
        q[k, j] = edge + int(RNG.integers(-3, 4)) * np.spacing(edge)
        bad = [(a, b) for a in range(50) for b in idx
               if lo[b] - LIMIT_TOLERANCE - q[a, b] > 0 or q[a, b] - hi[b] - LIMIT_TOLERANCE > 0]
        if bad:
            with pytest.raises(JointLimitExceeded, match=f"at t = {time[k]:.3f} s") as err:
                realizer.check_limits(q, time)
            assert robot.model.joints[robot.model.getJointId(err.value.joint)].idx_q == j
        else:
            realizer.check_limits(q, time)


def test_samples_last_realization_is_the_one_from_waist_matrices(talos):
    spec, robot = talos
    steps, s1 = _stage1(spec, robot, ":stepseq 0.0 -0.095 0.0 0.2 0.19 10.0 0.2 -0.19 -10.0 0.0 0.19 0.0\n")
    realizer = WaistBoundRealization.from_context(steps.ctx)
    com, yaw = s1.com.position, s1.com.yaw
    assert np.ptp(yaw) > 0.1  # the walk turns: the waist and the arm swing's frame yaw
    fast = realizer.realize(com, yaw, s1.feet, steps.time)
    pos, rot = realizer.base_poses(com, yaw)
    assert np.allclose(np.einsum("nij,nkj->nik", rot, rot), np.eye(3), atol=1e-15)
    plain = realizer.realize_at(np.array(pos), np.array(rot), yaw, s1.feet, steps.time)
    assert np.array_equal(fast.q, plain.q) and np.array_equal(fast.leg_reach, plain.leg_reach)


@pytest.mark.parametrize("text", [
    ":stepseq 0.0 -0.095 0.0 0.2 0.19 10.0 0.2 -0.19 -10.0 0.0 0.19 0.0\n",
    ":stepseq 0.0 -0.085 0.0 0.6 0.17 0.0 0.0 -0.17 0.0\n",  # the left foot out of reach in its swing
])
def test_realization_in_chunks_is_the_one_in_one_piece(talos, monkeypatch, text):
    """Chunks of 97 samples (a walk of ~1500 samples) give the very same posture, or the same rejection
    naming the same first sample, as one chunk of the whole walk."""
    from hwpg_cli.errors import OutOfReach
    from hwpg_cli.posture import leg_ik, waist_bound

    spec, robot = talos
    steps, s1 = _stage1(spec, robot, text)
    realizer = WaistBoundRealization.from_context(steps.ctx)
    outcomes = []
    for chunk in (10**6, 97):
        monkeypatch.setattr(waist_bound, "CHUNK", chunk)
        monkeypatch.setattr(leg_ik, "CHUNK", chunk)
        try:
            outcomes.append(realizer.realize(s1.com.position, s1.com.yaw, s1.feet, steps.time))
        except OutOfReach as exc:
            outcomes.append(str(exc))
    if isinstance(outcomes[0], str):
        assert outcomes[0] == outcomes[1] and "left foot is out of reach" in outcomes[0]
    else:
        assert np.array_equal(outcomes[0].q, outcomes[1].q)
        assert np.array_equal(outcomes[0].leg_reach, outcomes[1].leg_reach)
