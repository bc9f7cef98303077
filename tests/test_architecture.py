"""The architecture holds: a core that imports no strategy, a facade nothing below imports, the stages
callable one at a time, and docs/architecture.md's three-line Python example working as written."""

from __future__ import annotations

import ast
import re
import subprocess
import sys

import h5py
import numpy as np
import pytest
from conftest import ROOT, run_hwpg

from hwpg_cli.plugins import BUILTIN

#: modules above the strategies: they may import the facade
ABOVE = ("hwpg_cli/pipeline.py", "hwpg_cli/planning.py", "hwpg_cli/cli/", "hwpg_cli/batch/", "hwpg_cli/io/",
         "hwpg_cli/plugins.py")


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)


def _imports(path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_nothing_below_the_facade_imports_it():
    offenders = []
    for path in sorted((ROOT / "hwpg_cli").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if not rel.startswith(ABOVE) and "hwpg_cli.pipeline" in _imports(path):
            offenders.append(rel)
    assert not offenders


def test_the_core_loads_no_strategy_and_parses_the_core_parameters_alone():
    strategies = [m for m in BUILTIN if not m.startswith("hwpg_cli.core")]
    r = _python(
        "import sys\n"
        "import hwpg_cli.core, hwpg_cli.core.stages\n"
        "from hwpg_cli.language.parser import parse_text\n"
        "from hwpg_cli.parameters import walk_parameters\n"
        "p = walk_parameters(parse_text(':samplingperiod 0.01\\n:singlesupporttime 0.8\\n', 'w.txt'))\n"
        f"print(p.period, p.tss, p.algorithm, [m for m in {strategies!r} if m in sys.modules])\n")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["0.01", "0.8", "Kajita", "[]"]


STEP_SCRIPTS = (":walkmode 5\n:stepseq 0.0 -0.095 0.0 0.8 0.1  0.2 0.19 5.0 0.8 0.1\n",
                ":supportfoot 1\n:steps 0.2 0.0 0.0\n:arc 0.0 1.0 20.0 -1\n:lastsupport\n:finish\n")


@pytest.mark.parametrize("script", STEP_SCRIPTS)
def test_step_commands_parse_without_the_pipeline_or_any_strategy(script):
    # a fresh interpreter: the language alone knows the core's step commands
    strategies = [m for m in BUILTIN if not m.startswith("hwpg_cli.core")]
    r = _python(
        "import sys\n"
        "from hwpg_cli.language.parser import parse_text\n"
        f"st = parse_text({script!r}, 's.txt')\n"
        "print(repr([(i.kind, i.values, i.walkmode) for i in st.steps]))\n"
        f"print('hwpg_cli.pipeline' in sys.modules, [m for m in {strategies!r} if m in sys.modules])\n")
    assert r.returncode == 0, r.stderr
    parsed, loaded = r.stdout.strip().splitlines()
    assert loaded == "False []"
    # the same instructions as with every plugin loaded (this process has them)
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.plugins import load_plugins

    load_plugins()
    st = parse_text(script, "s.txt")
    assert parsed == repr([(i.kind, i.values, i.walkmode) for i in st.steps])
    assert len(st.steps) in (1, 4) and st.finished


def test_a_typed_registry_builds_its_family_and_names_an_unknown_strategy():
    from hwpg_cli.com.base import COM_GENERATORS
    from hwpg_cli.core import UnknownStrategy
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.robot.robot_file import load_robot_spec

    state = parse_text((ROOT / "commands" / "hrp2-listing3.txt").read_text(), "hrp2-listing3.txt")
    pg = PatternGenerator(load_robot_spec("hrp2-lipm"), state)
    gen = COM_GENERATORS.create("Kajita preview control", pg.ctx)
    assert type(gen) is COM_GENERATORS["Kajita preview control"] and gen.name == "Kajita preview control"
    with pytest.raises(UnknownStrategy, match="no CoM generator 'nope' is registered"):
        COM_GENERATORS.create("nope", pg.ctx)


def _example() -> str:
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_the_three_line_example_plans_from_python_as_hwpg_plan_does(tmp_path):
    code = _example()
    assert len(code.strip().splitlines()) == 3
    r = _python(code)
    assert r.returncode == 0, r.stderr
    com = np.array([float(x) for x in r.stdout.strip().strip("[]").split()])
    out = tmp_path / "walk.h5"
    assert run_hwpg("plan", "commands/talos-listing1.txt", "--robot", "talos", "-o", out, "-q").returncode == 0
    with h5py.File(out, "r") as f:
        np.testing.assert_allclose(com, f["com/position"][-1], atol=1e-7)  # the printed digits
        feet = f["footsteps/position"][()]
    # independent truth: the walk ends at rest with the feet side by side, the CoM above their middle
    np.testing.assert_allclose(com[:2], feet[-2:, :2].mean(axis=0), atol=0.01)
