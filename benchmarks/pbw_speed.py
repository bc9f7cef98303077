"""How fast the PBW QP stage is, per solver: listing 3 of the paper (6 steps, T = 0.01 s, N = 150).

    python benchmarks/pbw_speed.py                 # every solver installed
    python benchmarks/pbw_speed.py --quick         # daqp and piqp only
    python benchmarks/pbw_speed.py --all           # also proxsuite's sparse solver (about 4 minutes)

Each solver runs in a **fresh process** (python -m … --child): the footsteps and the Kajita
reference are built first (not timed), then the QP stage (stage 1 of :SetAlgoForZmpTrajectory PBW:
polygons, matrices, every QP, the exact integration of the jerk) is timed once cold — the solver
module imported and every matrix built for the first time, the figure the paper's 5 minutes
compare with — and then ``--repeat`` times warm in the same process (best time). Columns:

- QP stage cold / warm [ms], wall time and the process's CPU time (the figure a shared machine's load
  disturbs least); per QP [µs] (warm wall time / number of QP solves, both axes counted);
- iterations per QP (— where qpsolvers does not report them; banded: rows added or dropped after the
  warm start); QPs that needed the coupled (x and y together) form;
- the worst distance of the planned ZMP outside its polygon over every control sample [m];
- the largest CoM difference to the first plan of the same form (daqp receding, banded whole) [mm].

The generic receding backends solve the very QP of the structured daqp backend written plainly
(x and y together, every polygon edge a row, rebuilt for every QP): they show what the structure
buys. ``daqp cold`` is daqp on that generic QP without any warm start.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "commands" / "talos-listing3.txt"

#: (horizon, solver, label); "daqp-cold" is the generic form on daqp.solve
CASES = [
    ("receding", "daqp", "daqp (structured, receding default)"),
    ("whole", "banded", "banded active set (the default)"),
    ("whole", "piqp", "piqp"),
    ("whole", "clarabel", "clarabel"),
    ("whole", "osqp", "osqp"),
    ("whole", "proxsuite", "proxsuite (sparse)"),
    ("receding", "daqp-cold", "daqp, generic QP, cold"),
    ("receding", "quadprog", "quadprog, generic QP"),
    ("receding", "proxsuite", "proxsuite dense, generic QP, warm"),
]
MODULE = {"daqp-cold": "daqp", "banded": "scipy"}  # the Python module a solver needs
QUICK = {"daqp", "banded", "piqp"}
SLOW = {("whole", "proxsuite")}  # 250 s for one solve: only with --all


def child(horizon: str, solver: str, repeat: int, robot: str) -> dict:
    sys.path.insert(0, str(ROOT))

    from hwpg_cli.core import stages
    from hwpg_cli.language.parser import parse_override, parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.plugins import load_plugins
    from hwpg_cli.robot.robot_file import load_robot_spec

    load_plugins()
    state = parse_text(SCRIPT.read_text(), SCRIPT.name)
    if solver == "daqp-cold":  # daqp on the generic horizon QP, through qpsolvers like the other generic ones
        from hwpg_cli.com.pbw.backends import Backend, register_backend
        from hwpg_cli.com.pbw.horizon_qp import generic_receding
        from hwpg_cli.com.pbw.walk import PRIMAL_TOL

        register_backend(Backend("daqp-cold", "receding", ("daqp", "qpsolvers"), "",
                                 generic_receding("daqp-cold", "daqp", warm=False, primal_tol=PRIMAL_TOL)))
    parse_override(f"setpbwparameters=HORIZON,{horizon},SOLVER,{solver}", 1, state)
    spec = load_robot_spec(robot)
    pg = PatternGenerator(spec, state)
    ctx = pg.ctx
    steps = stages.footsteps(ctx, pg.algorithm)
    refs = stages.references(steps, pg.algorithm)
    times, cpus, out = [], [], None
    t0, c0 = time.perf_counter(), time.process_time()
    __import__(MODULE.get(solver, solver))
    t_import, c_import = time.perf_counter() - t0, time.process_time() - c0
    for _ in range(1 + repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            s1 = stages.stage1(steps, pg.algorithm, refs)
        except Exception as exc:  # a solver that fails is a result too
            return {"error": str(exc).splitlines()[0][:160]}
        com = s1.com
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        out = com
        if times[0] > 2.0:  # a slow solver: its cold time says enough
            break
    st = out.stats
    margin = out.extra["pbw/margin"][0]
    return {"cold": times[0] + t_import, "import": t_import, "warm": min(times[1:]) if len(times) > 1 else times[0],
            "cold_cpu": cpus[0] + c_import, "warm_cpu": min(cpus[1:]) if len(cpus) > 1 else cpus[0],
            "qps": st.qps, "coupled": st.coupled, "iterations": st.iterations, "fallback": st.fallback_from,
            "outside": float(max(0.0, -margin.min())), "com": out.position[:, :2].tolist()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="daqp and piqp only")
    ap.add_argument("--all", action="store_true", help="also the slow ones (proxsuite sparse: minutes)")
    ap.add_argument("--repeat", type=int, default=3, help="warm repetitions per solver (best is shown)")
    ap.add_argument("--threads", type=int, default=None, help="OPENBLAS_NUM_THREADS of the measured processes")
    ap.add_argument("--robot", default="talos")
    ap.add_argument("--child", nargs=2, metavar=("HORIZON", "SOLVER"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.child[0], a.child[1], a.repeat, a.robot)))
        return
    import importlib.util

    import numpy as np

    env = dict(os.environ)
    if a.threads:
        env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = str(a.threads)
    print(f"PBW QP stage, {SCRIPT.relative_to(ROOT)} on {a.robot} (6 steps, T = 0.01 s, N = 150), "
          f"one fresh process per solver{', OPENBLAS_NUM_THREADS=' + str(a.threads) if a.threads else ''}\n")
    head = (f"| {'solver':<34} | {'form':<8} | {'cold [ms]':>9} | {'CPU [ms]':>8} | {'warm [ms]':>9} | "
            f"{'CPU [ms]':>8} | {'QPs':>5} | "
            f"{'per QP [µs]':>11} | {'it/QP':>5} | {'coupled':>7} | {'outside [m]':>11} | {'ΔCoM [mm]':>9} |")
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    ref: dict = {}
    for horizon, solver, label in CASES:
        mod = MODULE.get(solver, solver)
        if (a.quick and solver not in QUICK) or ((horizon, solver) in SLOW and not a.all):
            continue
        if importlib.util.find_spec(mod) is None:
            print(f"| {label:<34} | {horizon:<8} | not installed (pip install {mod}) |")
            continue
        r = subprocess.run([sys.executable, __file__, "--child", horizon, solver, "--repeat", str(a.repeat),
                            "--robot", a.robot], capture_output=True, text=True, env=env, cwd=ROOT, timeout=3600)
        if r.returncode != 0:
            print(f"| {label:<34} | {horizon:<8} | crashed: {r.stderr.strip().splitlines()[-1][:100]} |")
            continue
        d = json.loads(r.stdout.strip().splitlines()[-1])
        if "error" in d:
            print(f"| {label:<34} | {horizon:<8} | failed: {d['error']} |")
            continue
        com = np.array(d["com"])
        ref.setdefault(horizon, com)
        dcom = float(np.abs(com - ref[horizon]).max()) * 1e3
        its = "—" if d["iterations"] is None else f"{d['iterations'] / d['qps']:.2f}"  # qpsolvers: not reported
        print(f"| {label:<34} | {horizon:<8} | {d['cold'] * 1e3:9.1f} | {d['cold_cpu'] * 1e3:8.1f} | "
              f"{d['warm'] * 1e3:9.1f} | {d['warm_cpu'] * 1e3:8.1f} | {d['qps']:5d} | "
              f"{d['warm'] / d['qps'] * 1e6:11.1f} | {its:>5} | {d['coupled']:7d} | "
              f"{d['outside']:11.1e} | {dcom:9.3f} |", flush=True)


if __name__ == "__main__":
    main()
