"""PBW, Wieber's QP (``:SetAlgoForZmpTrajectory PBW``): the ZMP kept inside the support polygons.

Listing 3 of the paper (XY 0.07 0.05, T 0.01, N 150) on a 6-step walk, on Talos and on the
point-mass HRP-2, through the CLI; the formulations, weights and solvers in-process on the
point-mass HRP-2 (no multibody model: fast).
"""

from __future__ import annotations

import math
import re

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_hwpg

from hwpg_cli.com.base import COM_GENERATORS
from hwpg_cli.com.cart_table import discrete, integrate_jerk
from hwpg_cli.com.pbw.commands import read_settings
from hwpg_cli.com.pbw.constraints import Phase, convex_hull, make_polygon, shrunk_sole, sole_corners, support_polygons
from hwpg_cli.com.pbw.formulation import prediction, z_form
from hwpg_cli.core import stages
from hwpg_cli.errors import PlanRejected, ScriptError
from hwpg_cli.language.parser import parse_override, parse_text
from hwpg_cli.pipeline import PatternGenerator
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.robot_file import SoleSpec, load_robot_spec
from hwpg_cli.steps.footsteps import Pose2D

TOL = 1e-6  # [m]: the ZMP inside its polygon
LISTING3 = {"talos": "commands/talos-listing3.txt", "hrp2-lipm": "commands/hrp2-listing3.txt"}

load_plugins()


# -- helpers --------------------------------------------------------------------------------------


def stage1(script: str, robot: str = "hrp2-lipm", *sets: str):
    """Stage 1 of a script in-process: (ComTrajectory, generator, ComProblem, polygons)."""
    text = (ROOT / script).read_text() if script.endswith(".txt") else script
    state = parse_text(text, "walk.txt")
    for i, s in enumerate(sets):
        parse_override(s, i + 1, state)
    spec = load_robot_spec(robot)
    pg = PatternGenerator(spec, state)
    steps = stages.footsteps(pg.ctx, pg.algorithm)
    s1 = stages.stage1(steps, pg.algorithm)
    margins = read_settings(state, pg.params.period).margins
    return s1.com, s1.com_generator, s1.problem, support_polygons(steps.plan, steps.timeline, spec.sole, margins)


def margins_from_file(f) -> np.ndarray:
    """Signed distance (m, > 0 inside) of /zmp/reference to its polygon, from /pbw/polygons."""
    verts, counts, idx = f["pbw/polygons"][()], f["pbw/vertex_count"][()], f["pbw/polygon_index"][()]
    zmp = f["zmp/reference"][()]
    out = np.empty(zmp.shape[0])
    for i in np.unique(idx):
        v = verts[i, : counts[i]]
        e = np.roll(v, -1, axis=0) - v
        n = np.column_stack((e[:, 1], -e[:, 0])) / np.hypot(e[:, 0], e[:, 1])[:, None]
        b = np.einsum("ij,ij->i", n, v)
        sel = idx == i
        out[sel] = (b - zmp[sel] @ n.T).min(axis=1)
    return out


# -- listing 3 through the CLI --------------------------------------------------------------------


def test_listing3_on_talos(planned):
    path = planned(LISTING3["talos"], "--robot", "talos")
    with h5py.File(path, "r") as f:
        assert f.attrs["zmp_algorithm"] == "PBW" and f.attrs["stages"] == 2
        n = f["time"].shape[0]
        # every planned ZMP sample inside its polygon (the polygons as the file stores them)
        assert margins_from_file(f).min() > -TOL
        assert f["pbw/polygons"].shape[1:] == (8, 2) and f["pbw/polygons"].attrs["units"] == "m"
        assert f["pbw/polygon_index"].shape == (n,) and f["zmp/heuristic"].shape == (n, 2)
        # /zmp/reference is the QP's ZMP, not the heuristic, which stays in /zmp/heuristic
        assert np.abs(f["zmp/reference"][()] - f["zmp/heuristic"][()]).max() > 0.01
        # the second stage tracks the planned ZMP
        assert np.abs(f["zmp/multibody"][()] - f["zmp/reference"][()]).max() < 0.01
        heuristic = f["zmp/heuristic"][()]
    # the heuristic is Kajita's reference of the same walk (listing 1 has listing 3's steps)
    with h5py.File(planned("commands/talos-listing1.txt", "--robot", "talos"), "r") as f:
        np.testing.assert_array_equal(f["zmp/reference"][()], heuristic)


def test_listing3_on_hrp2_cart_table_and_rest(planned):
    with h5py.File(planned(LISTING3["hrp2-lipm"], "--robot", "hrp2-lipm"), "r") as f:
        assert f.attrs["zmp_algorithm"] == "PBW" and f.attrs["stages"] == 1
        c, a, z = f["com/position"][()], f["com/acceleration"][()], f["zmp/reference"][()]
        zc, g = f.attrs["com_height"], f.attrs["gravity"]
        np.testing.assert_allclose(z, c[:, :2] - zc / g * a[:, :2], rtol=0, atol=1e-9)
        assert margins_from_file(f).min() > -TOL
        # at rest at the end, above the final support (the last polygon)
        assert np.abs(f["com/velocity"][-1]).max() < 1e-9 and np.abs(a[-1]).max() < 1e-9
        last = f["pbw/polygon_index"][-1]
        verts = f["pbw/polygons"][last, : f["pbw/vertex_count"][last]]
        assert verts[:, 0].min() < c[-1, 0] < verts[:, 0].max() and verts[:, 1].min() < c[-1, 1] < verts[:, 1].max()


@pytest.mark.parametrize("horizon", ["whole", "receding"])
def test_listing3_on_talos_stage1_in_process(horizon):
    sets = () if horizon == "whole" else ("setpbwparameters=HORIZON,receding",)  # whole: the default
    com, gen, problem, polys = stage1(LISTING3["talos"], "talos", *sets)
    h = problem.model.com_height / problem.model.gravity
    zmp = com.zmp_reference
    np.testing.assert_allclose(zmp, com.position[:, :2] - h * com.acceleration[:, :2], rtol=0, atol=1e-9)
    assert polys.violation(zmp).max() < TOL
    assert np.abs(com.velocity[-1]).max() < 1e-9 and np.abs(com.acceleration[-1]).max() < 1e-9
    assert polys.polygons[polys.index[com.position.shape[0] - 1]].violation(com.position[-1, :2])[0] < 0
    if horizon == "whole":
        assert com.stats.mode == "whole" and com.stats.backend == "banded"
        return
    assert com.stats.mode == "receding" and com.stats.backend == "daqp" and com.stats.qps > 1000
    # far fewer iterations than constraints: the shifted active set
    assert com.stats.iterations / com.stats.qps < 3


# -- the three formulations -----------------------------------------------------------------------


def test_eq18_is_kajita_preview_control():
    """Eq. 18 with Kajita's weights (R/Q = 1e-6) against the preview controller: same CoM within 2 mm
    (docs/pbw.md: measured 1.2 mm on this walk; the laws differ by the horizon, 1.5 s against an infinite
    one, the period, 0.01 s against 0.005 s, and Katayama's jerk-increment weight)."""
    com, _, problem, polys = stage1(LISTING3["talos"], "talos", "setpbwparameters=FORMULATION,eq18")
    kajita = COM_GENERATORS["Kajita preview control"]().generate(problem)
    assert np.abs(com.position - kajita.position).max() < 2e-3
    # unconstrained: the heuristic's ZMP, and so this one, leaves the shrunk soles for a few samples
    assert polys.violation(com.zmp_reference).max() > 0.01


@pytest.fixture(scope="module")
def beta_runs():
    runs = {}
    for beta in (0.0, 1e6):
        com, gen, problem, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwconstraint=T,0.02,N,75",
                                          f"setpbwparameters=FORMULATION,eq20,WEIGHTS,0,{beta}")
        tl = problem.timeline
        walk = slice(tl.swings[0].ds, tl.swings[-1].end)
        margin = -polys.violation(com.zmp_reference)
        dist = np.linalg.norm(com.zmp_reference - com.extra["zmp/heuristic"][0], axis=1)
        assert margin.min() > -TOL
        runs[beta] = (margin[walk], dist[walk])
    return runs


def test_large_beta_follows_the_heuristic(beta_runs):
    _, dist = beta_runs[1e6]
    assert np.median(dist) < 3e-3  # measured 1.6 mm
    assert np.median(dist) < 0.1 * np.median(beta_runs[0.0][1])


def test_zero_beta_sits_on_the_boundary(beta_runs):
    m0, m6 = beta_runs[0.0][0], beta_runs[1e6][0]
    # the paper's remark: eq. 19-like plans run along the edges of the polygons
    assert np.mean(m0 < 1e-3) > 0.25 and np.median(m0) < 0.012  # measured 34 %, 8 mm
    assert np.mean(m6 < 1e-3) < 0.02 and np.median(m6) > 0.035  # measured 0.6 %, 43 mm


def test_eq19_min_jerk_ends_at_rest():
    com, gen, _, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwconstraint=T,0.02,N,75",
                                "setpbwparameters=FORMULATION,eq19")
    assert polys.violation(com.zmp_reference).max() < TOL
    assert np.abs(com.velocity[-1]).max() < 1e-9 and np.abs(com.acceleration[-1]).max() < 1e-9


# -- whole walk, solvers ------------------------------------------------------------------------


def test_whole_walk_default_is_the_banded_active_set_and_hands_over_to_piqp():
    """β ≥ BETA_MIN: the banded active set solves it; eq. 19 (β = 0) and a small β go to piqp, with the same
    guarantees (ZMP inside, rest at the end), and the stats say so."""
    from hwpg_cli.com.pbw import active_set

    com, gen, _, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwparameters=HORIZON,whole")
    assert com.stats.backend == "banded" and com.stats.fallback_from is None
    assert 0 < com.stats.active[0] <= active_set.MAX_ACTIVE
    for weights in ("FORMULATION,eq19", f"WEIGHTS,0,{active_set.BETA_MIN / 2:g}"):
        com, gen, _, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", f"setpbwparameters=HORIZON,whole,{weights}")
        assert com.stats.backend == "piqp" and com.stats.fallback_from == "banded"
        assert polys.violation(com.zmp_reference).max() < 1e-9
        assert np.abs(com.velocity[-1]).max() < 1e-9


def test_banded_form_is_the_jerk_model():
    """Independent of any solver: B-spline coefficients → the QP's rows and the jerks it reports. The ZMP
    rows evaluated on random coefficients equal the ZMP of the cart-table states obtained by integrating
    those jerks exactly (integrate_jerk), and the rest rows equal the final velocity and acceleration."""
    from hwpg_cli.com.pbw import bspline_qp

    rng = np.random.default_rng(3)
    T, r, h, M = 0.005, 2, 0.08, 40
    x0 = np.array([[0.01, -0.02], [0.1, 0.05], [0.3, -0.2]])  # position, velocity, acceleration of x and y
    box = make_polygon(np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]), Phase("single", 1, "box"))
    c, s_ = math.cos(0.3), math.sin(0.3)  # the same square turned by 0.3 rad: edges that couple x and y
    turned = make_polygon(box.vertices @ np.array([[c, s_], [-s_, c]]), Phase("single", 2, "turned"))
    from hwpg_cli.com.pbw.constraints import SupportPolygons

    polys = SupportPolygons((box, turned), (np.arange(M * r) // 7 % 2).astype(np.int32), T)
    qp = bspline_qp.banded_qp(T, r, h, M, 1.0, 1.0, x0, np.zeros((M, 2)), polys, np.ones(M * r, bool))
    w = rng.normal(scale=0.01, size=2 * M)
    states = integrate_jerk(T, r, x0, qp.jerks(w))  # (M·r, 3, 2)
    zmp = states[:, 0, :] - h * states[:, 2, :]
    # Each row reads n·p(k) ≤ 1 for the box's four sides (the known coefficients moved into the bound).
    value = np.einsum("ij,ij->i", qp.normal[qp.ne:], zmp[qp.sample[qp.ne:]])
    rows = qp.values(w)
    np.testing.assert_allclose(rows[qp.ne:], value - 1.0, atol=1e-9)
    assert rows.size - qp.ne == 4 * M * r and 0 < qp.nbox < M * r
    np.testing.assert_allclose(rows[:qp.ne], [states[-1, 1, 0], states[-1, 2, 0], states[-1, 1, 1],
                                              states[-1, 2, 1]], atol=1e-9)
    # One row at a time (what the active set adds) is the same row.
    for i in (0, 3, qp.ne, qp.ne + 5, rows.size - 1):
        idx, wz = qp.row(i)
        ax_part = np.concatenate((qp.normal[i, 0] * wz, qp.normal[i, 1] * wz))
        np.testing.assert_allclose(ax_part @ w[np.concatenate((idx, idx + M))] - qp.b[i], rows[i], atol=1e-12)


def test_turned_feet_couple_x_and_y():
    """An arc: the soles turn, so the constraints couple x and y (the coupled QP is needed)."""
    arc = ":SetAlgoForZmpTrajectory PBW\n:supportfoot 1\n:arc 0.0 0.75 30.0 -1\n:lastsupport\n:finish\n"
    for horizon in ("receding", "whole"):
        com, gen, _, polys = stage1(arc, "hrp2-lipm", f"setpbwparameters=HORIZON,{horizon}")
        assert polys.violation(com.zmp_reference).max() < TOL
        assert np.abs(com.velocity[-1]).max() < 1e-9
    assert com.stats.mode == "whole"
    assert any(not p.is_box for p in polys.polygons if p.phase.kind == "single")
    com, gen, _, _ = stage1(arc, "hrp2-lipm", "setpbwparameters=HORIZON,receding")
    assert com.stats.coupled > 0


def test_constraints_only_at_qp_samples_leave_the_polygon_in_between():
    """SAMPLES qp is jrl-walkgen's choice (constraints every T only): the ZMP between QP samples leaves
    the polygon; hwpg's default constrains every control sample."""
    com, _, problem, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwparameters=SAMPLES,qp")
    v = polys.violation(com.zmp_reference)
    r = 2
    assert v[r - 1::r].max() < TOL and v.max() > 1e-3


# -- infeasible plans and script errors ----------------------------------------------------------


@pytest.mark.parametrize("setting, pattern", [
    ("setpbwconstraint=XY,0.25,0.05", r"PBW: no support polygon at t = 0\.005 s \(step 0, initial double support\): "
                                      r"the x margins 0\.25 m take the whole sole length"),
    ("setpbwconstraint=N,10 setpbwparameters=HORIZON,receding",
     r"PBW: the ZMP cannot stay inside the support polygon at t = \d+\.\d{3} s, step \d: "
                              r".*QP planned at t = \d+\.\d{3} s"),
])
def test_infeasible_exits_3(tmp_path, setting, pattern):
    out = tmp_path / "walk.h5"
    sets = [a for one in setting.split() for a in ("--set", one)]  # a short horizon fails in receding mode only
    r = run_hwpg("plan", LISTING3["hrp2-lipm"], "--robot", "hrp2-lipm", "-o", out, *sets)
    assert r.returncode == 3, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), lines
    assert not out.exists()


def test_infeasible_names_the_time_and_the_step():
    with pytest.raises(PlanRejected, match=r"at t = \d+\.\d{3} s, step [1-6]: (single|double) support"):
        stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwconstraint=N,10", "setpbwparameters=HORIZON,receding")


def test_T_not_a_multiple_of_the_period_is_located(tmp_path):
    script = tmp_path / "walk.txt"
    script.write_text(":SetAlgoForZmpTrajectory PBW\n:setpbwconstraint T 0.013\n"
                      ":stepseq 0.0 -0.095 0.0 0.2 0.19 0.0 0.0 -0.19 0.0\n")
    r = run_hwpg("plan", script, "--robot", "hrp2-lipm", "-o", tmp_path / "w.h5")
    assert r.returncode == 2
    assert r.stderr.startswith(f"{script}:2:21: error: :setpbwconstraint T 0.013 is not a multiple of the sampling "
                               f"period 0.005 s"), r.stderr


@pytest.mark.parametrize("line, col, message", [
    (":setpbwconstraint Z 1", 19, "unknown keyword 'Z' (expected XY | T | N)"),
    (":setpbwconstraint XY 0.07", 19, ":setpbwconstraint XY takes 2 values, got 1"),
    (":setpbwconstraint XY 0.07 -0.1", 27, ":setpbwconstraint XY: -0.1 is out of range"),
    (":setpbwconstraint T 0.01 N 1.5", 28, ":setpbwconstraint N: '1.5' is not an integer"),
    (":setpbwparameters FORMULATION eq21", 31, "unknown value 'eq21' (expected one of eq18, eq19, eq20)"),
    (":setpbwparameters SOLVER gurobi", 26, "SOLVER: unknown value 'gurobi' (expected one of auto, "),
    (":setpbwconstraint N 2001", 21, ":setpbwconstraint N: 2001 is out of range (expected an integer in [1, 2000])"),
    (":setpbwparameters HORIZON sometimes", 27, "unknown value 'sometimes' (expected one of receding, whole)"),
])
def test_command_errors_are_located(line, col, message):
    with pytest.raises(ScriptError) as info:
        parse_text(":omega 0.0\n" + line + "\n", "walk.txt")
    assert str(info.value).startswith(f"walk.txt:2:{col}: error: ") and message in str(info.value), str(info.value)


def test_commands_and_defaults():
    state = parse_text(":setpbwconstraint XY 0.07 0.05 T 0.01 N 150\n:setpbwparameters WEIGHTS 1 2\n", "w.txt")
    s = read_settings(state, 0.005)
    assert (s.margins, s.T, s.r, s.N) == ((0.07, 0.05), 0.01, 2, 150)
    assert (s.alpha, s.beta, s.formulation, s.horizon, s.every_sample) == (1.0, 2.0, "eq20", "whole", True)
    d = read_settings(parse_text(":omega 0.0\n", "w.txt"), 0.005)
    assert (d.margins, d.T, d.N) == ((0.04, 0.04), 0.02, 75)  # jrl-walkgen's defaults
    assert (d.alpha, d.beta) == (200.0, 1000.0)


# -- the pieces ---------------------------------------------------------------------------------


def test_polygons_are_the_shrunk_soles_and_their_hull():
    sole = SoleSpec(-0.1, 0.12, -0.06, 0.07)
    rect = shrunk_sole(sole, 0.07, 0.05)
    assert rect == pytest.approx((-0.065, 0.085, -0.035, 0.045))  # half of each total margin per side
    turned = make_polygon(sole_corners(Pose2D(1.0, 2.0, math.radians(30)), rect), Phase("single", 1, ""))
    assert not turned.is_box and np.allclose(np.abs(turned.normals @ [math.cos(math.radians(30)),
                                                                       math.sin(math.radians(30))]).max(), 1.0)
    left, right = Pose2D(0.2, 0.1, 0.0), Pose2D(0.0, -0.1, 0.0)
    pts = np.vstack((sole_corners(left, rect), sole_corners(right, rect)))
    hull = make_polygon(convex_hull(pts), Phase("double", 1, ""))
    assert hull.vertices.shape[0] == 6 and not hull.is_box
    assert hull.violation(pts).max() < 1e-15  # both soles inside
    # the hull is its bounding box and one slab parallel to the segment joining the feet
    odd = [n for n in hull.normals if not (n == 0.0).any()]
    assert len(odd) == 2 and np.allclose(odd[0], -odd[1]) and abs(odd[0] @ [0.2, 0.2]) < 1e-12
    side_by_side = make_polygon(convex_hull(np.vstack((sole_corners(Pose2D(0, 0.1, 0), rect),
                                                       sole_corners(Pose2D(0, -0.1, 0), rect)))), Phase("d", 0, ""))
    assert side_by_side.is_box


def test_prediction_and_exact_integration():
    T, r, N, h = 0.005, 2, 40, 0.09
    p = prediction(T, r, N, h)
    rng = np.random.default_rng(3)
    x0, U = rng.normal(size=(3, 1)), rng.normal(size=(N, 1))
    states = integrate_jerk(T, r, x0, U)[:, :, 0]  # (N r, 3)
    A, B, C = discrete(T, h)
    x, ref = x0[:, 0].copy(), []
    for k in range(N * r):
        x = A @ x + B * U[k // r, 0]
        ref.append(x)
    np.testing.assert_allclose(states, np.array(ref), atol=1e-12)
    np.testing.assert_allclose(p.Pfs @ x0[:, 0] + p.Pfu @ U[:, 0], states @ C, atol=1e-12)
    np.testing.assert_allclose(p.Pzs @ x0[:, 0] + p.Pzu @ U[:, 0], states[r - 1::r] @ C, atol=1e-12)
    # the change of variables: Z ↔ X exactly, the QP-sample rows of Mf are unit rows
    zf = z_form(p, 1.0, 10.0)
    Z = p.Pzs @ x0[:, 0] + p.Pzu @ U[:, 0]
    np.testing.assert_allclose(zf.D @ (Z - p.Pzs @ x0[:, 0]), U[:, 0], atol=1e-9)
    np.testing.assert_allclose(zf.Mf @ Z + zf.Ef @ x0[:, 0], states @ C, atol=1e-12)


def test_one_cart_table_model_is_the_jerk_polynomial():
    """The one cart-table model (preview control's CartTable and the PBW matrices): a step of held jerk u is the
    Taylor polynomial c + ċ t + c̈ t²/2 + u t³/6 (exact for a cubic), and the ZMP row is c − z_c/g c̈."""
    from hwpg_cli.com.cart_table import CartTable

    dt, zc, g = 0.01, 0.8, 9.81
    x, u = np.array([0.02, -0.3, 1.7]), 4.0
    A, B, C = discrete(dt, zc / g)
    expected = [x[0] + x[1] * dt + x[2] * dt**2 / 2 + u * dt**3 / 6, x[1] + x[2] * dt + u * dt**2 / 2, x[2] + u * dt]
    np.testing.assert_allclose(A @ x + B * u, expected, rtol=0, atol=1e-15)
    assert C @ x == pytest.approx(x[0] - zc / g * x[2], abs=1e-15)
    model = CartTable(dt, zc, g)
    for mine, theirs in zip((model.A, model.B, model.C), (A, B, C)):
        np.testing.assert_array_equal(mine, theirs)
    p = prediction(dt, 1, 3, zc / g)  # the PBW horizon over one QP period is the same model
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.B, B)


def test_plan_imports_only_its_solver(tmp_path):
    argv = ['plan', str(LISTING3['hrp2-lipm']), '--robot', 'hrp2-lipm', '-o', str(tmp_path / 'w.h5'), '-q']
    code = ("import sys\nfrom hwpg_cli.cli.main import main\n"
            f"try:\n    main({argv!r})\n"
            "except SystemExit as e:\n    assert e.code == 0, e.code\n"
            "mods = ('piqp', 'osqp', 'clarabel', 'proxsuite', 'quadprog', 'casadi')\n"
            "print(sorted(m for m in mods if m in sys.modules))\n")
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("script", [LISTING3["hrp2-lipm"], "arc"])
def test_banded_active_set_answer_is_the_optimum(script, monkeypatch):
    """An optimality certificate independent of how the active set got there (warm-started or not): the KKT
    conditions of the B-spline QP, P w + q + Gᵀλ = 0 with λ ≥ 0 on the inequality rows, every row satisfied and
    λ = 0 off the binding ones. The warm start and the textbook start (rest rows only) reach the same optimum."""
    from hwpg_cli.com.pbw import active_set

    arc = ":SetAlgoForZmpTrajectory PBW\n:supportfoot 1\n:arc 0.0 0.75 30.0 -1\n:lastsupport\n:finish\n"
    captured = {}
    real = active_set.solve

    def spy(qp, warm=True):
        captured["qp"] = qp
        return real(qp, warm)

    monkeypatch.setattr(active_set, "solve", spy)
    stage1(arc if script == "arc" else script, "hrp2-lipm")
    monkeypatch.undo()
    qp = captured["qp"]
    M = qp.M
    Pa = np.zeros((M, M))  # the band (lower storage) as a dense matrix
    for d in range(4):
        i = np.arange(M - d)
        Pa[i + d, i] = Pa[i, i + d] = qp.band[d, : M - d]
    for warm in (True, False):
        res = active_set.solve(qp, warm)
        assert res is not None
        rows = np.nonzero(res.lam)[0]
        idx, wz = qp.rows_of(np.arange(qp.b.size))
        grad = np.concatenate((Pa @ res.w[:M], Pa @ res.w[M:])) + qp.q
        for i in rows:
            np.add.at(grad, idx[i], res.lam[i] * qp.normal[i, 0] * wz[i])
            np.add.at(grad, idx[i] + M, res.lam[i] * qp.normal[i, 1] * wz[i])
        # stationarity, to the rounding of products with entries of 1e11 (measured 1e-13 relative)
        assert np.abs(grad).max() < 1e-10 * np.abs(qp.q).max()
        values = qp.values(res.w)
        assert values[qp.ne:].max() < 1e-9 and np.abs(values[:qp.ne]).max() < 1e-9  # feasible
        assert (res.lam[qp.ne:] >= 0).all() and np.abs(values[rows[rows >= qp.ne]]).max() < 1e-9  # complementary
        captured[warm] = res
    np.testing.assert_allclose(captured[True].w, captured[False].w, rtol=0, atol=1e-9)
    assert captured[True].active == captured[False].active
