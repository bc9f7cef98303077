"""The fixed CPU cost of one ``hwpg plan`` process: a one-step plan, split into imports and the rest.

    python benchmarks/startup_cost.py              # 7 processes per figure
    python benchmarks/startup_cost.py --repeat 11

Prints, each the least process CPU of the repeats (noise on a shared machine only adds):
- ``hwpg plan`` of a one-step script, with and without validation (``getrusage(RUSAGE_CHILDREN)``);
- the same process split: interpreter start, importing every module the plan imports, and the rest
  (robot model, plan, validation, write);
- what the big imports cost, one after the other in a fresh interpreter (each after the ones above it).

Run from a source checkout where PYTHONDONTWRITEBYTECODE=1 is set, every process compiles hwpg's
own modules (about 0.1 s of CPU); ``pip install .`` compiles them once, at install.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ONE_STEP = ":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n"
#: the imports measured one after the other (the first import of a package pays for what it pulls in);
#: scipy.linalg is the preview gains' solve_discrete_are (com/preview.py), the plan's only scipy
IMPORTS = ("numpy", "pinocchio", "click", "h5py", "scipy.linalg", "hwpg_cli.pipeline", "hwpg_cli.planning",
           "hwpg_cli.validation")
SPLIT = """
import importlib, json, sys, time
t0 = time.process_time()
for m in json.loads(sys.argv[1]):
    try:
        importlib.import_module(m)
    except ImportError:  # aliases such as typing.io that only their parent makes
        pass
t1 = time.process_time()
from hwpg_cli.cli.main import main
try:
    main(["plan", *sys.argv[2:]])
except SystemExit as exc:
    assert not exc.code, exc.code
print(json.dumps([t0, t1 - t0, time.process_time() - t1]))
"""
LIST = """
import json, sys
from hwpg_cli.cli.main import main
try:
    main(["plan", *sys.argv[1:]])
except SystemExit as exc:
    assert not exc.code, exc.code
print(json.dumps(sorted(m for m in sys.modules if not m.startswith("__"))))
"""


def _last_json(args: list[str]) -> list:
    r = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.splitlines()[-1])


def process_cpu(args: list[str]) -> float:
    """Process CPU (user + system) of one ``python ARGS`` subprocess [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, *args], cwd=ROOT, check=True, capture_output=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def least(rows: list[list[float]]) -> list[float]:
    return [min(col) for col in zip(*rows)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    n = ap.parse_args().repeat
    print(f"load average {os.getloadavg()[0]:.1f}, {n} processes per figure, least process CPU")
    with tempfile.TemporaryDirectory() as d:
        script, out = Path(d) / "one.txt", str(Path(d) / "one.h5")
        script.write_text(ONE_STEP)
        for label, opts in (("hwpg plan --no-validate", ["--no-validate"]), ("hwpg plan (validation)", [])):
            plan = [str(script), "-o", out, "-q", *opts]
            mods = _last_json(["-c", LIST, *plan])
            split = ["-c", SPLIT, json.dumps(mods), *plan]
            runs = [[process_cpu(["-m", "hwpg_cli", "plan", *plan]), *_last_json(split)] for _ in range(n)]
            whole, start, imports, rest = least(runs)
            print(f"{label:<26}{whole * 1e3:6.0f} ms: start {start * 1e3:.0f}, imports {imports * 1e3:.0f} "
                  f"({len(mods)} modules, {sum(m.startswith('hwpg_cli') for m in mods)} of hwpg), "
                  f"the rest {rest * 1e3:.0f}")
    code = "import json, time\nout = []\n" + "".join(
        f"t = time.process_time()\nimport {m}\nout.append(time.process_time() - t)\n" for m in IMPORTS) + \
        "print(json.dumps(out))"
    costs = least([_last_json(["-c", code]) for _ in range(n)])
    print("imports one after the other:")
    for m, c in zip(IMPORTS, costs):
        print(f"  {m:<28}{c * 1e3:6.0f} ms")


if __name__ == "__main__":
    main()
