"""Cost of the leg inverse kinematics per sample, closed form and numerical.

    python benchmarks/leg_ik_speed.py              # 2000 samples, median of 5 runs
    python benchmarks/leg_ik_speed.py --samples 20000 --repeat 3

The targets are walking-like: the base and both soles moved from the reference
pose by a few centimetres, yaw up to 10°, roll and pitch up to 5°. Printed per
robot and leg solver: µs per sample (one leg), Gauss-Newton iterations, and the
largest sole error of the solution checked with pinocchio's forward kinematics. The last
line per robot solves the left leg along its planned ``commands/walk-forward.txt`` walk,
warm-started as the planner does (:func:`~hwpg_cli.posture.newton_ik.solve_leg_ik_along`).
The figures depend on the machine's load: run it on a quiet machine, and compare the
numerical IK with the closed form of the same run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pinocchio as pin  # noqa: E402

from hwpg_cli.pipeline import load_robot  # noqa: E402
from hwpg_cli.posture.leg_ik import LegGeometry, LegStructureError, solve_leg_ik  # noqa: E402
from hwpg_cli.posture.newton_ik import LegChain, solve_leg_ik_along, solve_leg_ik_numeric  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402


def targets(robot, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Base pose and left sole pose of ``n`` perturbed samples [m]."""
    rng = np.random.default_rng(seed)
    base0 = pin.XYZQUATToSE3(robot.q_ref[:7])
    sole0 = robot.sole_placements(robot.q_ref)[0]

    def rot(amp):
        a = rng.uniform(-1, 1, (n, 3)) * amp
        return np.array([pin.rpy.rpyToMatrix(*x) for x in a])

    base_pos = base0.translation + rng.uniform(-1, 1, (n, 3)) * [0.03, 0.03, 0.02]
    base_rot = base0.rotation @ rot([0.05, 0.05, np.radians(10)])
    sole_pos = sole0.translation + rng.uniform(-1, 1, (n, 3)) * [0.05, 0.03, 0.0] + [0, 0, 0.03] * rng.uniform(
        0, 1, (n, 1))
    sole_rot = sole0.rotation @ rot([0.05, 0.05, np.radians(10)])
    return base_pos, base_rot, sole_pos, sole_rot


def walk_targets(robot, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Base and left sole poses of the planned ``commands/walk-forward.txt`` walk (consecutive samples)."""
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.plugins import load_plugins
    from hwpg_cli.robot.walk_defaults import walk_defaults_state

    load_plugins()
    spec = robot.spec
    text = (ROOT / "commands" / "walk-forward.txt").read_text()
    result = PatternGenerator(spec, parse_text(text, "walk", state=walk_defaults_state(spec, "walk")), robot).run()
    q = result.motion.posture.q
    base_pos = q[:, :3]
    base_rot = np.array([pin.Quaternion(qq[6], qq[3], qq[4], qq[5]).toRotationMatrix() for qq in q])
    feet = result.feet.side("left")
    return base_pos, base_rot, feet.position[: q.shape[0]], feet.rotation()[: q.shape[0]]


def fk_error(robot, leg, q_leg: np.ndarray, base_pos, base_rot, sole_pos, sole_rot) -> float:
    """Largest sole position error [m] of the solution, by pinocchio's forward kinematics (100 samples)."""
    data = robot.model.createData()
    worst = 0.0
    for k in range(0, q_leg.shape[0], max(1, q_leg.shape[0] // 100)):
        q = robot.q_ref.copy()
        q[:3], q[3:7] = base_pos[k], pin.Quaternion(base_rot[k]).coeffs()
        q[leg.q_idx] = q_leg[k]
        pin.framesForwardKinematics(robot.model, data, q)
        worst = max(worst, float(np.linalg.norm(data.oMf[leg.sole_frame_id].translation - sole_pos[k])))
    return worst


def run(name: str, n: int, repeat: int) -> None:
    robot = load_robot(load_robot_spec(name))
    leg = robot.legs["left"]
    tg = targets(robot, n)
    solvers = {}
    try:
        geom = LegGeometry.from_model(robot.model, leg.joint_names, leg.sole_frame_name)
        solvers["closed form"] = lambda: (solve_leg_ik(geom, *tg).q, 0)
    except LegStructureError:
        pass
    chain = LegChain.from_model(robot.model, leg.joint_names, leg.sole_frame_id, robot.q_ref)

    def numeric():
        res = solve_leg_ik_numeric(chain, *tg)
        if not res.converged.all():
            print(f"  {int((~res.converged).sum())} targets not reached (a joint limit)")
        return res.q, res.iterations

    solvers["numerical"] = numeric
    for label, solve in solvers.items():
        _report(name, label, solve, robot, leg, tg, n, repeat)
    walk = walk_targets(robot, name)

    def along():
        res = solve_leg_ik_along(chain, *walk)
        assert res.converged.all(), "the planned walk was not solved"
        return res.q, res.iterations

    _report(name, "numerical, along the walk-forward plan, warm-started", along, robot, leg, walk, walk[0].shape[0],
            repeat)


def _report(name, label, solve, robot, leg, tg, n, repeat) -> None:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        q, iters = solve()
        times.append(time.perf_counter() - t0)
    err = fk_error(robot, leg, q, *tg)
    print(f"{name:6s} {label:12s} {statistics.median(times) / n * 1e6:7.2f} µs/sample  "
          f"({n} samples, {iters} iterations, sole error {err:.1e} m)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--robots", default="g1,talos,romeo")
    a = ap.parse_args()
    for name in a.robots.split(","):
        run(name, a.samples, a.repeat)


if __name__ == "__main__":
    main()
