"""The passive toe-joint gait against the flat gait on Talos: the longest step length, knee motion, ZMP.

    python benchmarks/toe_step_length.py              # bisection to 1 mm, the report below
    python benchmarks/toe_step_length.py --tol 0.005 --json out.json

The walk is listing 1's (``commands/talos-listing1.txt``): a first shift onto
the right foot, five forward steps of length L with Talos's ±0.17 m lateral
offsets, a last step that brings the feet side by side; listing 1's CoM height
(Talos's half-sitting CoM, the ``:comheight`` default), single-support time
(0.78 s), step height and arm swing. The double support is 0.05 s for both gaits:
the toe gait refuses one under 0.045 s (docs/toe-gait.md); the flat gait is also
measured at listing 1's 0.02 s.

A step length "plans" when ``hwpg plan`` would accept it: every leg stays within
reach and every joint within its limits, in both realizations of the two-stage
plan (the same test as exit code 3). The longest one is found by bisection
(a plan that fails at L fails at every longer L here; checked on a coarse scan
with ``--scan``). Then, at common step lengths, both gaits' knee-angle range
(max − min over the walk, per knee), the toe angles, the multibody ZMP error and
the margins of the ZMP reference and of the multibody ZMP in the toe gait's
support polygon (the toe area while a foot is on its toes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hwpg_cli.errors import PlanRejected  # noqa: E402
from hwpg_cli.io.plan_file import plan_contents  # noqa: E402
from hwpg_cli.language.parser import parse_text  # noqa: E402
from hwpg_cli.pipeline import PatternGenerator, load_robot  # noqa: E402
from hwpg_cli.plugins import load_plugins  # noqa: E402
from hwpg_cli.robot.robot_file import load_robot_spec  # noqa: E402
from hwpg_cli.validation.context import CheckContext, inputs_from_datasets  # noqa: E402
from hwpg_cli.validation.zmp import support_margins as validation_support_margins  # noqa: E402

TSS, TDS, TDS_LISTING1 = 0.78, 0.05, 0.02
#: the flat gait is compared with the toe gait's ZMP smoothing (jrl-walkgen's sin² window, which the toe
#: gait's reference is designed for), so that the comparison measures the toe joint, not the smoothing
SAME_SMOOTHING = ":zmpsmoothing jrl-walkgen"


def walk_script(length: float, algorithm: str, tds: float = TDS, tss: float = TSS, steps: int = 5,
                extra: str = "") -> str:
    """Listing 1's walk with ``steps`` forward steps of ``length`` [m], planned by ``algorithm``."""
    rel = ["0.0 -0.085 0.0"] + [f"{length:.6f} {0.17 if i % 2 == 0 else -0.17} 0.0" for i in range(steps)]
    rel.append(f"0.0 {-0.17 if steps % 2 else 0.17} 0.0")
    return (f":SetAlgoForZmpTrajectory {algorithm}\n:omega 0.0\n:stepheight 0.07\n:singlesupporttime {tss}\n"
            f":doublesupporttime {tds}\n:armparameters 0.5\n{extra}\n:stepseq " + "\n  ".join(rel) + "\n")


class Planner:
    """Plans walks in-process with one loaded robot."""

    def __init__(self, robot_name: str = "talos"):
        load_plugins()
        self.spec = load_robot_spec(robot_name)
        self.robot = load_robot(self.spec)

    def plan(self, length: float, algorithm: str, **kw):
        """The PlanResult, or the PlanRejected message."""
        text = walk_script(length, algorithm, **kw)
        try:
            return PatternGenerator(self.spec, parse_text(text, f"{algorithm}-{length:.4f}"), self.robot).run()
        except PlanRejected as exc:
            return str(exc)

    def longest(self, algorithm: str, lo: float = 0.2, hi: float = 0.8, tol: float = 0.001, **kw):
        """(longest planned length, shortest rejected length, the rejection's reason) by bisection [m]."""
        if isinstance(self.plan(lo, algorithm, **kw), str):
            raise RuntimeError(f"{algorithm} does not even plan {lo} m steps")
        reason = self.plan(hi, algorithm, **kw)
        if not isinstance(reason, str):
            raise RuntimeError(f"{algorithm} plans {hi} m steps: widen the bracket")
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            r = self.plan(mid, algorithm, **kw)
            if isinstance(r, str):
                hi, reason = mid, r
            else:
                lo = mid
        return lo, hi, reason


def knee_indices(result) -> dict[str, int]:
    """Configuration index of each knee (the fourth leg joint, hip to ankle)."""
    return {s: int(result.robot.legs[s].q_idx[3]) for s in ("left", "right")}


def walk_rows(result) -> slice:
    """The samples of the walk: from the first double support to the last landing."""
    sw = result.timeline.swings
    return slice(sw[0].ds, sw[-1].end)


def knee_ranges(result) -> dict[str, float]:
    """max − min of each knee angle over the walk [rad]."""
    q = result.motion.posture.q[walk_rows(result)]
    return {s: float(np.ptp(q[:, i])) for s, i in knee_indices(result).items()}


def support_margins(result, zmp: np.ndarray) -> np.ndarray:
    """(N,) signed distance [m] of ``zmp`` (N, 2) to the plan's support polygon, as ``hwpg validate`` has it.

    A foot on its toes supports with its toe area only (``CheckContext.foot_points``).
    """
    attrs, datasets, groups = plan_contents(result, "", "benchmark")
    ctx = CheckContext(*inputs_from_datasets(datasets, attrs, groups))
    return validation_support_margins(ctx, [np.asarray(zmp, dtype=float)[:, :2]])[0]


def toe_report(planner: Planner, result) -> dict[str, float]:
    ref = support_margins(result, result.zmp_reference)
    mb = support_margins(result, result.motion.zmp)
    # the toe angle while the foot rests on its toes (in the air the toe only stays level)
    theta = np.maximum(*(np.where(f.contact, f.toe_angle, 0.0)
                         for f in (result.feet.left, result.feet.right)))
    err = np.linalg.norm(result.motion.zmp - result.zmp_reference, axis=1)
    return {"toe_angle_max": float(theta.max()), "zmp_reference_margin_min": float(np.nanmin(ref)),
            "zmp_reference_margin_min_on_toes": float(np.nanmin(ref[theta > 0])),
            "multibody_zmp_margin_min": float(np.nanmin(mb)), "multibody_zmp_error_max": float(err.max()),
            "multibody_zmp_error_rms": float(np.sqrt(np.mean(err * err)))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tol", type=float, default=0.001, help="bisection tolerance [m] (default 0.001)")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers as JSON")
    ap.add_argument("--scan", action="store_true", help="also scan 0.30-0.60 m by 1 cm (monotonicity check)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    p = Planner()
    out: dict = {"tss": TSS, "tds": TDS, "com_height": float(p.robot.com(p.robot.q_ref)[2])}
    print(f"Talos, listing-1 walk (5 steps), CoM height {out['com_height']:.3f} m, Tss {TSS} s")
    rows = []
    for name, alg, tds, extra in (("flat", "Kajita", TDS, SAME_SMOOTHING),
                                  ("flat (Tds 0.02 s, listing 1)", "Kajita", TDS_LISTING1, SAME_SMOOTHING),
                                  ("flat (default ZMP transfer)", "Kajita", TDS, ""), ("toe", "KajitaToe", TDS, "")):
        lo, hi, reason = p.longest(alg, tol=args.tol, tds=tds, extra=extra)
        rows.append((name, lo, hi, reason))
        out[name] = {"longest": lo, "rejected": hi, "reason": reason, "tds": tds}
        print(f"  {name:<30} longest step {lo:.3f} m (Tds {tds} s); at {hi:.3f} m: {reason}")
    flat, toe = out["flat"]["longest"], out["toe"]["longest"]
    out["ratio"] = toe / flat
    out["ratio_vs_listing1_timing"] = toe / out["flat (Tds 0.02 s, listing 1)"]["longest"]
    out["ratio_vs_default_transfer"] = toe / out["flat (default ZMP transfer)"]["longest"]
    print(f"=> toe / flat = {out['ratio']:.3f} at the same timing and ZMP smoothing "
          f"({out['ratio_vs_listing1_timing']:.3f} against the flat gait at listing 1's Tds, "
          f"{out['ratio_vs_default_transfer']:.3f} against the flat gait's default ZMP transfer)")
    if args.scan:
        for alg in ("Kajita", "KajitaToe"):
            ok = [not isinstance(p.plan(L, alg), str) for L in np.arange(0.30, 0.605, 0.01)]
            monotone = all(a >= b for a, b in zip(ok, ok[1:]))
            print(f"  scan {alg}: plans up to {0.30 + 0.01 * (sum(ok) - 1):.2f} m, monotone: {monotone}")
    print("\nknee-angle range over the walk (max - min) [rad], flat vs toe, same step length:")
    out["knees"] = {}
    for L in (0.2, 0.3, 0.4, round(np.floor(flat * 100) / 100, 2)):
        rf, rt = p.plan(L, "Kajita", extra=SAME_SMOOTHING), p.plan(L, "KajitaToe")
        kf, kt = knee_ranges(rf), knee_ranges(rt)
        out["knees"][f"{L:.2f}"] = {"flat": kf, "toe": kt}
        print(f"  L = {L:.2f} m: flat left {kf['left']:.3f} right {kf['right']:.3f}; "
              f"toe left {kt['left']:.3f} right {kt['right']:.3f}")
    print("\ntoe gait: toe angle, ZMP margins in the toe gait's support polygon, multibody ZMP error:")
    out["toe_gait"] = {}
    for L in (0.3, 0.45, round(np.floor(toe * 100) / 100, 2)):
        rep = toe_report(p, p.plan(L, "KajitaToe"))
        out["toe_gait"][f"{L:.2f}"] = rep
        print(f"  L = {L:.2f} m: toe angle max {np.degrees(rep['toe_angle_max']):.1f} deg; ZMP reference margin "
              f"min {rep['zmp_reference_margin_min'] * 1e3:.1f} mm (on the toes "
              f"{rep['zmp_reference_margin_min_on_toes'] * 1e3:.1f} mm); multibody ZMP margin min "
              f"{rep['multibody_zmp_margin_min'] * 1e3:.1f} mm, error max "
              f"{rep['multibody_zmp_error_max'] * 1e3:.1f} mm, RMS {rep['multibody_zmp_error_rms'] * 1e3:.1f} mm")
    out["seconds"] = time.perf_counter() - t0
    print(f"\n{out['seconds']:.1f} s")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
