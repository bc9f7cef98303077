"""Size rules of the code base: no hwpg_cli module over 400 lines, no function outside tests over 60.

A function's length runs from its ``def`` line to its last line (docstring included, decorators not).
``ALLOWED`` is an explicit allow-list of today's offenders. It only shrinks: an entry is removed when
its module or function is split, and the test fails if an entry no longer needs its exemption (so the
list cannot go stale) or if an offender is missing from it (so no new one can appear).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
#: the folders whose functions are held to MAX_FUNCTION_LINES (tests/ is not)
CODE_DIRS = ("hwpg_cli", "benchmarks", "examples")

#: today's offenders, "path" for a module and "path::function" for a function; shrink it, never grow it
#: (empty since every oversized module and function was split)
ALLOWED: frozenset[str] = frozenset()


def _sources(root: Path = ROOT) -> list[Path]:
    return sorted(p for d in CODE_DIRS for p in (root / d).rglob("*.py"))


def offenders(root: Path = ROOT) -> dict[str, int]:
    """Every module and function under ``root`` over its limit, with its length [lines]."""
    found: dict[str, int] = {}
    for path in _sources(root):
        rel = path.relative_to(root).as_posix()
        text = path.read_text(encoding="utf-8")
        n = len(text.splitlines())
        if rel.startswith("hwpg_cli/") and n > MAX_MODULE_LINES:
            found[rel] = n
        for node in ast.walk(ast.parse(text, filename=rel)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    found[f"{rel}::{node.name}"] = length
    return found


def test_sources_are_found():
    # a wrong ROOT or CODE_DIRS would make every other test here pass vacuously
    names = {p.relative_to(ROOT).as_posix() for p in _sources()}
    assert "hwpg_cli/pipeline.py" in names and len(names) > 50


def test_no_new_oversized_module_or_function():
    new = {k: v for k, v in offenders().items() if k not in ALLOWED}
    limits = f"modules <= {MAX_MODULE_LINES} lines, functions <= {MAX_FUNCTION_LINES} lines"
    assert not new, f"over the size limits ({limits}): {new}"


def test_allow_list_only_holds_current_offenders():
    stale = sorted(ALLOWED - set(offenders()))
    assert not stale, f"now within the limits, remove from ALLOWED: {stale}"


def test_the_rules_catch_a_long_module_and_function(tmp_path):
    # the measure itself, on a synthetic tree: one line over each limit is caught, the limit itself is not
    pkg = tmp_path / "hwpg_cli"
    pkg.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (pkg / "long.py").write_text(f"def long():\n{body}\n" + "\n" * (MAX_MODULE_LINES - MAX_FUNCTION_LINES))
    (pkg / "fine.py").write_text("def fine():\n" + "\n".join(["    pass"] * (MAX_FUNCTION_LINES - 1)) + "\n")
    assert offenders(tmp_path) == {"hwpg_cli/long.py": MAX_MODULE_LINES + 1,
                                   "hwpg_cli/long.py::long": MAX_FUNCTION_LINES + 1}
