"""Hostile HDF5 files: a structure-aware fuzzer of a real plan against plot, simulate, validate and export.

Each example takes the file of a real (short, whole-body) plan and breaks one
dataset the way a damaged or hand-edited file would: drops it, retypes it
(strings, complex numbers, a group), reshapes it, fills it with NaN or infinity,
truncates its rows, flips bits in its stored bytes, or truncates the file. Every
tool then runs on it through the real CLI entry point (in-process: a subprocess
per run would cost seconds). What must hold (docs/cli.md): no traceback, no
exit 1 (a broken file is bad input, 2), one line on stderr, and no NaN or
infinity in any text the tools write. Seeded and bounded (a fixed number of
examples), so a failure reproduces.
"""

from __future__ import annotations

import contextlib
import io
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from hwpg_cli.cli.main import main

pytestmark = pytest.mark.faults

SHORT = ":stepseq 0.0 -0.085 0.0\n 0.1 0.17 0.0\n 0.0 -0.17 0.0\n"
#: a NaN or an infinity as a value: a whole field of a CSV, JSON list or whitespace-separated table
#: (the prose of an attribute, "NaN: not computed at this sample", is no value)
NOT_FINITE = re.compile(r"(?:^|[\s,\[])[-+]?(nan|inf|infinity)(?=$|[\s,\]])", re.IGNORECASE | re.MULTILINE)
OPS = ("drop", "group", "strings", "complex", "add-column", "drop-column", "flatten", "scalar", "nan-one",
       "nan-all", "inf-one", "truncate-rows", "empty", "bit-flip", "truncate-file")


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory) -> tuple[Path, list[str]]:
    folder = tmp_path_factory.mktemp("fuzz-plan")
    (folder / "short.txt").write_text(SHORT)
    out = folder / "short.h5"
    r = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", str(folder / "short.txt"), "-o", str(out), "-q"],
                       cwd=ROOT, capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    names: list[str] = []
    with h5py.File(out) as f:
        f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return out, sorted(names)


def run_main(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            main(args)
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def _replace(f, name: str, values) -> None:
    del f[name]
    f.create_dataset(name, data=values)


def _bit_flip(path: Path, name: str, where: int) -> None:
    with h5py.File(path) as f:
        d = f[name]
        if d.chunks is not None and d.id.get_num_chunks():
            info = d.id.get_chunk_info(0)
            offset, size = info.byte_offset, info.size
        else:
            offset, size = d.id.get_offset(), d.id.get_storage_size()
    if offset is None or not size:
        return
    raw = bytearray(path.read_bytes())
    raw[offset + where % size] ^= 0xFF
    path.write_bytes(bytes(raw))


def break_file(path: Path, name: str, op: str, where: int) -> None:
    """Apply one structural fault ``op`` to dataset ``name`` of the file ``path`` (``where`` picks an element)."""
    if op == "bit-flip":
        return _bit_flip(path, name, where)
    if op == "truncate-file":
        size = path.stat().st_size
        with open(path, "r+b") as fh:
            fh.truncate(where % size)
        return
    with h5py.File(path, "r+") as f:
        v = f[name][()]
        rows = v.shape[0] if v.ndim else 1
        if op == "drop":
            del f[name]
        elif op == "group":
            del f[name]
            f.create_group(name)
        elif op == "strings":
            _replace(f, name, np.array([b"abc"] * rows))
        elif op == "complex":
            _replace(f, name, np.asarray(v, dtype=complex) + 1j)
        elif op == "add-column":
            _replace(f, name, np.column_stack([v.reshape(rows, -1), np.zeros(rows)]))
        elif op == "drop-column":
            _replace(f, name, v.reshape(rows, -1)[:, :-1])
        elif op == "flatten":
            _replace(f, name, v.ravel())
        elif op == "scalar":
            _replace(f, name, np.float64(1.0))
        elif op in ("nan-one", "nan-all", "inf-one"):
            w = np.array(v, dtype=float)
            bad = np.inf if op == "inf-one" else np.nan
            if op == "nan-all":
                w[...] = bad
            elif w.size:
                w.flat[where % w.size] = bad
            _replace(f, name, w)
        elif op == "truncate-rows":
            _replace(f, name, v[: where % max(rows, 1)] if v.ndim else v)
        elif op == "empty":
            _replace(f, name, v[:0] if v.ndim else np.zeros(0))


def _no_non_finite_text(folder: Path) -> None:
    for p in folder.rglob("*"):
        if p.is_file() and p.suffix in (".pos", ".zmp", ".waist", ".optionaldata", ".csv", ".joints"):
            hit = NOT_FINITE.search(p.read_text(errors="replace"))
            assert hit is None, f"{p.name} holds {hit.group()!r}"


def check_tool(args: list[str], out_dir: Path) -> int:
    code, out, err = run_main(args)
    assert "Traceback" not in err, err
    assert code in (0, 2, 3), f"{args[0]}: exit {code}: {err.strip()}"
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("hwpg: error: "), err
    if code in (0, 3):
        assert NOT_FINITE.search(out) is None, f"{args[0]} printed a non-finite value:\n{out}"
        _no_non_finite_text(out_dir)
    return code


@settings(max_examples=30, deadline=None, derandomize=True, database=None, phases=(Phase.generate,),
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_broken_datasets_are_bad_input_never_a_crash(plan_file, tmp_path_factory, data):
    source, names = plan_file
    name = data.draw(st.sampled_from(names), label="dataset")
    op = data.draw(st.sampled_from(OPS), label="fault")
    where = data.draw(st.integers(0, 2**31), label="where")
    work = tmp_path_factory.mktemp("fuzz")
    broken = work / "broken.h5"
    shutil.copy(source, broken)
    break_file(broken, name, op, where)
    codes = {
        "validate": check_tool(["validate", str(broken), "--no-write", "--collision-stride", "10"], work),
        "hrpsys": check_tool(["export", str(broken), "-o", str(work / "seq")], work),
        "csv": check_tool(["export", str(broken), "-f", "csv", "-o", str(work / "csv")], work),
        "plot": check_tool(["plot", str(broken), "-o", str(work / "figures")], work),
    }
    codes["simulate"] = check_tool(["simulate", str(broken), "-o", str(work / "sim.h5"), "-q"], work)
    if op in ("group", "strings", "complex", "nan-all"):  # never a file of the layout: every reader refuses it
        assert codes == dict.fromkeys(codes, 2), codes
    assert list(work.glob(".hwpg-tmp-*")) == []
