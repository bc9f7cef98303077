"""The PBW back-ends: every one that ``pip install '.[test]'`` installs agrees with the default, and one whose
package is missing is refused with one located line naming what to pip install (exit 2), never tried."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT
from test_pbw import LISTING3, stage1

from hwpg_cli.com.pbw.backends import BACKENDS
from hwpg_cli.com.pbw.commands import read_settings
from hwpg_cli.errors import ScriptError
from hwpg_cli.language.parser import parse_text

#: what `pip install '.[test]'` gives (pyproject: daqp, piqp, qpsolvers; clarabel in the test extra): these
#: must be available, so that the comparison below cannot silently shrink
INSTALLED = {("receding", "daqp"), ("whole", "banded"), ("whole", "piqp"), ("whole", "clarabel")}
#: proxsuite's sparse solver takes about 4 minutes on this walk (docs/pbw.md): left to the benchmark
TOO_SLOW = {("whole", "proxsuite")}


def test_ci_installs_the_default_and_the_compared_back_ends():
    for key in INSTALLED:
        assert BACKENDS[key].available(), key


WHOLE = sorted(name for (mode, name), b in BACKENDS.items()
               if mode == "whole" and name != "banded" and b.available() and (mode, name) not in TOO_SLOW)


@pytest.fixture(scope="module")
def banded():
    com, *_ = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwparameters=HORIZON,whole,SOLVER,banded")
    assert com.stats.backend == "banded" and com.stats.fallback_from is None
    return com


@pytest.mark.parametrize("name", WHOLE)
def test_every_installed_whole_walk_back_end_agrees_with_the_default(banded, name):
    """The same QP (eq. 20 over the walk, rest at the end): each solver's CoM within 1e-5 m of the banded active
    set's. 1e-5 because the B-spline form loses digits in the slow CoM motions (docs/pbw.md: 2.5 µm measured
    against piqp); the interior-point and ADMM solvers run at 1e-9 or tighter. Each one's own guarantees (ZMP
    inside at every control sample, at rest at the end) hold to 1e-9."""
    com, _, _, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", f"setpbwparameters=HORIZON,whole,SOLVER,{name}")
    assert com.stats.mode == "whole" and com.stats.qps == 1 and com.stats.backend == name
    assert polys.violation(com.zmp_reference).max() < 1e-9
    assert np.abs(com.velocity[-1]).max() < 1e-9 and np.abs(com.acceleration[-1]).max() < 1e-9
    assert np.abs(com.position - banded.position).max() < 1e-5


def test_whole_walk_interior_points_agree_closely():
    """piqp and clarabel (both installed in CI), two interior-point methods at 1e-9/1e-10: within 1e-6 m."""
    a, *_ = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwparameters=SOLVER,piqp")
    b, *_ = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm", "setpbwparameters=SOLVER,clarabel")
    assert np.abs(a.position - b.position).max() < 1e-6


def test_a_missing_package_is_a_located_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "osqp", None)  # `import osqp` raises ImportError, whatever is installed
    state = parse_text(":omega 0.0\n:setpbwparameters SOLVER osqp\n", "walk.txt")
    with pytest.raises(ScriptError) as info:
        read_settings(state, 0.005)
    assert str(info.value) == ("walk.txt:2:26: error: :setpbwparameters SOLVER osqp: the Python package 'osqp' is "
                               "not installed (pip install osqp)")


def test_a_missing_package_exits_2_with_one_line(tmp_path):
    """Through the CLI, in a real process: one line, exit 2, no output file."""
    out = tmp_path / "w.h5"
    argv = ["plan", str(ROOT / LISTING3["hrp2-lipm"]), "--robot", "hrp2-lipm", "-o", str(out),
            "--set", "setpbwparameters=HORIZON,receding,SOLVER,quadprog"]
    code = ("import sys\nsys.modules['quadprog'] = None\nfrom hwpg_cli.cli.main import main\n"
            f"main({argv!r})\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "SOLVER quadprog: the Python package 'quadprog' is not installed (pip install " \
                                "quadprog)" in lines[0], lines
    assert not out.exists()


@pytest.mark.parametrize("name", ["piqp", "clarabel"])
def test_generic_whole_walk_solve_says_infeasible_by_none(name):
    """The generic back-ends' one entry point on a tiny sparse QP: the optimum of a feasible one, None for an
    infeasible one (which the whole-walk bisection turns into a PlanRejected)."""
    import scipy.sparse as sp

    from hwpg_cli.com.pbw.formulation import SparseQP
    from hwpg_cli.com.pbw.whole import GENERIC, qpsolvers_solve

    solver, options = GENERIC[name]
    solve = qpsolvers_solve(solver, **options())
    P, c, A, b = sp.identity(8, format="csc"), np.zeros(8), sp.csc_matrix((0, 8)), np.zeros(0)
    G = sp.csc_matrix(np.eye(8)[:1])
    ok = SparseQP(P, c, A, b, G, np.array([1.0]), np.array([2.0]), 1)  # 1 ≤ z0 ≤ 2: z0 = 1
    z = solve(ok)
    assert z is not None and z[0] == pytest.approx(1.0, abs=1e-7) and np.abs(z[1:]).max() < 1e-7
    assert solve(SparseQP(P, c, A, b, G, np.array([2.0]), np.array([1.0]), 1)) is None  # 2 ≤ z0 ≤ 1


def test_whole_walk_infeasibility_is_located_by_bisection(monkeypatch):
    """The whole walk's rejection names the first control sample whose constraint cannot be met: with a solver
    that fails as soon as more than K samples are constrained, the bisection finds sample K."""
    from hwpg_cli.com.pbw import whole
    from hwpg_cli.com.pbw.strategy import PbwQpCom

    _, gen, problem, polys = stage1(LISTING3["hrp2-lipm"], "hrp2-lipm")
    walk = PbwQpCom(gen.settings)._walk(problem, polys)
    K = 777
    monkeypatch.setattr(whole, "_sparse_qp", lambda walk, mask: mask)
    exc = whole._whole_infeasible(walk, lambda mask: np.zeros(1) if mask.sum() <= K else None)
    t = (K + walk.offset + 1) * walk.T
    assert str(exc).startswith(f"PBW: the ZMP cannot stay inside the support polygon at t = {t:.3f} s, step ")
