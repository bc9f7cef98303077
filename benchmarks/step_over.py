"""Stepping over obstacles on Talos: the highest (and deepest) obstacle cleared, and the planning time.

    python benchmarks/step_over.py              # listing 2's obstacle 1.0 m ahead, 1.0 m wide
    python benchmarks/step_over.py --depth 0.1 --resolution 0.002

The paper reports 15 cm on HRP-2. For each obstacle the whole plan runs
in-process (the robot model loaded once): the step-over search, stage 1 and 2,
the posture; "clearance" is the smallest distance between the robot's
collision hulls and the box over the final motion (/joints/q), measured with
the planner's own distance model. Heights are searched by bisection between
the highest obstacle that plans and the lowest that is rejected (exit 3).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hwpg_cli.errors import PlanRejected  # noqa: E402
from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.planners.collision import ObstacleDistance  # noqa: E402
from hwpg_cli.planners.obstacle import Obstacle  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402

SCRIPT = """:walkmode 2
:TimeDistributeParameters 2.0 3.7 1.5 3.0
:obstacleparameters {x} 0.0 0.0 0.0 {h} {w} {d}
:stepseq 0.0 -0.095 0.0 0.2 0.19 0.0 0.2 -0.19 0.0 0.0 0.19 0.0
"""


def attempt(spec, robot, h: float, d: float, x: float = 1.0, w: float = 1.0) -> dict:
    """Plan one obstacle; the outcome with its figures."""
    text = SCRIPT.format(x=x, h=h, w=w, d=d)
    t0 = time.perf_counter()
    try:
        gen = PatternGenerator(spec, parse_text(text, f"h={h:.3f}"), robot)
        result = gen.run()
    except PlanRejected as exc:
        return {"ok": False, "seconds": time.perf_counter() - t0, "reason": str(exc)}
    seconds = time.perf_counter() - t0
    extra = result.plan.extra
    q = result.motion.posture.q
    final = ObstacleDistance(robot, Obstacle(x, 0.0, 0.0, 0.0, h, w, d)).distances(q, stride=1)
    k, dist, geom = final.worst()
    zmp_err = float(abs(result.motion.zmp - result.zmp_reference).max())
    return {"ok": True, "seconds": seconds, "search": result.timings["footsteps"],
            "candidates": int(extra["step_over/search"][0].shape[0]),
            "L": float(extra["step_over/step_length"][0][0]), "zc": float(extra["step_over/com_height"][0][0]),
            "clearance": dist, "closest": geom, "t": float(result.time[k]), "zmp": zmp_err}


def show(label: str, r: dict) -> None:
    if r["ok"]:
        print(f"{label:<22} plans   step {r['L']:.3f} m, CoM {r['zc']:.3f} m, clearance {r['clearance'] * 1e3:5.1f} mm "
              f"({r['closest']}, t = {r['t']:.2f} s), multibody ZMP error max {r['zmp'] * 1e3:.1f} mm; "
              f"search {r['search']:.2f} s over {r['candidates']} candidates, whole plan {r['seconds']:.2f} s")
    else:
        reason = r["reason"].split("; closest: ")[-1].split("; ")[0]
        print(f"{label:<22} REJECTED in {r['seconds']:.2f} s (closest: {reason})")


def bisect(spec, robot, lo: float, hi: float, resolution: float, key: str, fixed: dict) -> float:
    """The largest value of ``key`` in [lo, hi] that plans (lo plans, hi does not)."""
    while hi - lo > resolution:
        mid = round(0.5 * (lo + hi), 4)
        r = attempt(spec, robot, **{**fixed, key: mid})
        show(f"  {key} = {mid:.3f} m", r)
        lo, hi = (mid, hi) if r["ok"] else (lo, mid)
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--depth", type=float, default=0.05, help="obstacle depth for the height search [m]")
    ap.add_argument("--resolution", type=float, default=0.005, help="bisection resolution [m]")
    args = ap.parse_args()
    load_plugins()
    spec = load_robot_spec("talos")
    robot = load_robot(spec)
    print("## Listing 2's obstacle and the paper's 15 cm (Talos, 1.0 m ahead, 1.0 m wide)")
    for h in (0.12, 0.15):
        show(f"h = {h:.2f} m, d = 0.05 m", attempt(spec, robot, h, 0.05))
    print(f"\n## Highest obstacle, depth {args.depth:.3f} m")
    heights = [0.10, 0.15, 0.20, 0.25, 0.30]
    results = {h: attempt(spec, robot, h, args.depth) for h in heights}
    for h in heights:
        show(f"  h = {h:.3f} m", results[h])
    ok = [h for h in heights if results[h]["ok"]]
    bad = [h for h in heights if not results[h]["ok"] and (not ok or h > max(ok))]
    if ok and bad:
        best = bisect(spec, robot, max(ok), min(bad), args.resolution, "h", {"d": args.depth})
        print(f"=> highest obstacle cleared: {best:.3f} m (to {args.resolution * 1e3:g} mm; the paper's HRP-2: 0.15 m)")
    print("\n## Deepest obstacle, height 0.12 m")
    depths = [0.05, 0.15, 0.25, 0.35]
    dres = {d: attempt(spec, robot, 0.12, d) for d in depths}
    for d in depths:
        show(f"  d = {d:.3f} m", dres[d])
    ok = [d for d in depths if dres[d]["ok"]]
    bad = [d for d in depths if not dres[d]["ok"] and (not ok or d > max(ok))]
    if ok and bad:
        best = bisect(spec, robot, max(ok), min(bad), args.resolution, "d", {"h": 0.12})
        print(f"=> deepest obstacle cleared: {best:.3f} m")


if __name__ == "__main__":
    main()
