"""Faults in real subprocesses: signals at each phase, a full disk, special output files, bad options.

Signals are delivered deterministically: ``HWPG_FAULT=PHASE:SIG`` makes hwpg send
itself ``SIG`` when it reaches ``PHASE`` (``hwpg_cli.signals.phase``), so each
test interrupts exactly the phase it names, whatever the machine's load. The
promises checked are those of docs/cli.md: the exit code, one line on stderr
and no traceback, no temporary file left, the previous output untouched.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.faults

SCRIPT = ROOT / "commands" / "talos-listing1.txt"
PREVIOUS = b"the user's previous file"
SHORT = ":stepseq 0.0 -0.085 0.0\n 0.1 0.17 0.0\n 0.0 -0.17 0.0\n"


def hwpg(*args, fault: str = "", cwd: Path = ROOT, env: dict | None = None,
         timeout: float = 300) -> subprocess.CompletedProcess:
    environ = dict(os.environ if env is None else env)
    environ.pop("HWPG_FAULT", None)
    if fault:
        environ["HWPG_FAULT"] = fault
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env=environ, check=False)


def one_line(r: subprocess.CompletedProcess, code: int) -> str:
    assert r.returncode == code, f"exit {r.returncode}, expected {code}\n{r.stderr}"
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob(".hwpg-tmp-*"))


@pytest.fixture(scope="module")
def short_plan(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("short")
    (folder / "short.txt").write_text(SHORT)
    r = hwpg("plan", folder / "short.txt", "-o", folder / "short.h5", "-q")
    assert r.returncode == 0, r.stderr
    return folder / "short.h5"


# -- signals ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("phase", ["plan", "validate", "write", "rename"])
@pytest.mark.parametrize("sig, code", [("TERM", 143), ("INT", 130)])
def test_signal_while_planning_keeps_the_previous_file(tmp_path, phase, sig, code):
    out = tmp_path / "walk.h5"
    out.write_bytes(PREVIOUS)
    r = hwpg("plan", SCRIPT, "-o", out, fault=f"{phase}:{sig}")
    line = one_line(r, code)
    assert "no partial output" in line
    assert out.read_bytes() == PREVIOUS
    assert temporaries(tmp_path) == []


def test_sigkill_leaves_a_temporary_that_the_next_run_removes(tmp_path):
    out = tmp_path / "walk.h5"
    out.write_bytes(PREVIOUS)
    r = hwpg("plan", SCRIPT, "-o", out, "--no-validate", fault="write:KILL")
    assert r.returncode == -signal.SIGKILL
    assert out.read_bytes() == PREVIOUS
    stale = temporaries(tmp_path)
    assert len(stale) == 1  # what SIGKILL cannot clean up
    r = hwpg("plan", SCRIPT, "-o", out, "--no-validate", "-q")
    assert r.returncode == 0, r.stderr
    assert temporaries(tmp_path) == []  # its process is gone: removed by the next output into the folder


def test_a_live_process_temporary_is_left_alone(tmp_path):
    mine = tmp_path / f".hwpg-tmp-{os.getpid()}-abc.h5"  # this test process is alive
    mine.write_bytes(b"in progress")
    r = hwpg("plan", SCRIPT, "-o", tmp_path / "walk.h5", "--no-validate", "-q")
    assert r.returncode == 0, r.stderr
    assert mine.read_bytes() == b"in progress"


@pytest.fixture()
def batch(tmp_path) -> tuple[list[Path], Path]:
    scripts = []
    for i in range(3):
        p = tmp_path / f"w{i}.txt"
        p.write_text(SHORT)
        scripts.append(p)
    out = tmp_path / "out"
    out.mkdir()
    return scripts, out


@pytest.mark.parametrize("sig, code", [("TERM", 143), ("INT", 130)])
def test_signal_during_a_batch(batch, sig, code):
    scripts, out = batch
    r = hwpg("plan", *scripts, "-o", f"{out}/", "-j", "2", "--no-validate", "-q", fault=f"batch:{sig}")
    assert r.returncode == code, r.stderr
    assert "Traceback" not in r.stderr and "AttributeError" not in r.stderr, r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("hwpg: ")
    assert temporaries(out.parent) == []
    for f in out.iterdir():  # the jobs that finished wrote whole files, the others nothing
        assert f.suffix == ".h5" and f.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"


def _children(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(x) for x in (task / "children").read_text().split()]
    return kids


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
def test_batch_workers_die_with_their_parent(batch):
    scripts, out = batch
    environ = dict(os.environ, HWPG_FAULT="batch:STOP")  # the parent stops itself after the first job
    p = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "plan", *map(str, scripts), "-o", f"{out}/", "-j", "2",
                          "--no-validate", "-q"], cwd=ROOT, env=environ, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    try:
        for _ in range(6000):  # wait until it has stopped itself (no fixed sleep decides the outcome)
            state = Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            if state == "T":
                break
            time.sleep(0.05)
        assert state == "T", "the batch never reached its first finished job"
        workers = _children(p.pid)
        assert workers
        os.kill(p.pid, signal.SIGKILL)
        p.wait(30)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() and _alive(w) for w in workers):
            time.sleep(0.05)
        assert not [w for w in workers if Path(f"/proc/{w}").exists() and _alive(w)], "orphaned workers"
    finally:
        if p.poll() is None:
            p.kill()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("phase", ["simulate", "frames"])
def test_signal_during_a_simulation_leaves_no_frame(short_plan, tmp_path, phase):
    before = short_plan.read_bytes()
    frames = tmp_path / "frames"
    r = hwpg("simulate", short_plan, "-o", tmp_path / "sim.h5", "--frames", frames, "--every", "20", "-q",
             fault=f"{phase}:TERM")
    one_line(r, 143)
    assert not (frames.exists() and list(frames.iterdir())) and not (tmp_path / "sim.h5").exists()
    assert temporaries(tmp_path) == [] and temporaries(short_plan.parent) == []
    assert short_plan.read_bytes() == before


# -- full disk, write errors -----------------------------------------------------------------------

@pytest.mark.parametrize("command", ["plan", "validate", "export", "simulate"])
def test_injected_enospc_is_one_line_and_loses_nothing(short_plan, tmp_path, command):
    target = tmp_path / "copy.h5"
    shutil.copy(short_plan, target)
    kept = target.read_bytes()
    args = {"plan": ["plan", tmp_path / "s.txt", "-o", target, "--no-validate"],
            "validate": ["validate", target],
            "export": ["export", target, "-o", tmp_path / "seq"],
            "simulate": ["simulate", target, "-q"]}[command]
    (tmp_path / "s.txt").write_text(SHORT)
    line = one_line(hwpg(*args, fault="disk:ENOSPC"), 1)
    assert "No space left on device" in line
    assert target.read_bytes() == kept
    assert temporaries(tmp_path) == [] and not list(tmp_path.glob("seq*"))


@pytest.fixture()
def small_tmpfs(tmp_path):
    """A 200 KiB tmpfs (root only; skipped where the machine does not allow mounts)."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    if shutil.which("mount") is None or os.geteuid() != 0:
        pytest.skip("needs root and mount(8) for a tmpfs")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)], capture_output=True,
                       check=False)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_full_tmpfs(small_tmpfs, short_plan, tmp_path):
    previous = small_tmpfs / "walk.h5"
    previous.write_bytes(PREVIOUS)
    (tmp_path / "s.txt").write_text(SHORT)
    for args in (["plan", tmp_path / "s.txt", "-o", previous, "--no-validate"],
                 ["plan", SCRIPT, "-o", previous],
                 ["export", short_plan, "-o", small_tmpfs / "seq"],
                 ["export", short_plan, "-f", "csv", "-o", small_tmpfs / "csv"]):
        line = one_line(hwpg(*args), 1)
        assert "No space left on device" in line, line
        assert previous.read_bytes() == PREVIOUS
        assert sorted(p.name for p in small_tmpfs.iterdir()) == ["walk.h5"]


# -- outputs that must not be clobbered -----------------------------------------------------------

def test_output_equal_to_the_script_is_refused(tmp_path):
    script = tmp_path / "walk.txt"
    script.write_text(SHORT)
    line = one_line(hwpg("plan", script, "-o", script), 2)
    assert "is the input" in line
    assert script.read_text() == SHORT


def test_symlink_output_is_written_through(tmp_path):
    (tmp_path / "s.txt").write_text(SHORT)
    target = tmp_path / "real.h5"
    target.write_bytes(PREVIOUS)
    link = tmp_path / "link.h5"
    link.symlink_to("real.h5")
    r = hwpg("plan", tmp_path / "s.txt", "-o", link, "--no-validate", "-q")
    assert r.returncode == 0, r.stderr
    assert link.is_symlink() and os.readlink(link) == "real.h5"
    assert target.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"


@pytest.mark.parametrize("kind", ["fifo", "device", "directory", "hard link"])
def test_special_outputs_are_refused(tmp_path, kind):
    (tmp_path / "s.txt").write_text(SHORT)
    out = tmp_path / "out.h5"
    if kind == "fifo":
        os.mkfifo(out)
    elif kind == "device":
        if os.geteuid() != 0:
            pytest.skip("mknod needs root")
        os.mknod(out, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a /dev/null
    elif kind == "directory":
        out.mkdir()
    else:
        out.write_bytes(PREVIOUS)
        os.link(out, tmp_path / "other-name.h5")
    mode = os.lstat(out).st_mode
    if kind == "directory":  # (plan -o DIR writes into the folder: the summary cannot)
        args = ["plan", tmp_path / "s.txt", "-o", f"{tmp_path}/", "--summary", out.with_suffix(".json")]
        out = out.rename(out.with_suffix(".json"))
    else:
        args = ["plan", tmp_path / "s.txt", "-o", out, "--no-validate"]
    line = one_line(hwpg(*args), 2)
    assert any(w in line for w in {"fifo": ["FIFO"], "device": ["device"], "directory": ["directory", "folder"],
                                   "hard link": ["hard links"]}[kind]), line
    assert os.lstat(out).st_mode == mode
    if kind == "hard link":
        assert out.read_bytes() == PREVIOUS and os.stat(out).st_nlink == 2


def test_validate_keeps_hard_links(short_plan, tmp_path):
    f = tmp_path / "a.h5"
    shutil.copy(short_plan, f)
    os.link(f, tmp_path / "b.h5")
    kept = f.read_bytes()
    line = one_line(hwpg("validate", f, "--no-collision"), 2)
    assert "hard links" in line and "--no-write" in line
    assert f.read_bytes() == kept and os.stat(f).st_nlink == 2
    r = hwpg("validate", f, "--no-write", "--no-collision")
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("reader", ["validate", "export", "plot", "plan"])
def test_reading_a_fifo_does_not_block(tmp_path, reader):
    fifo = tmp_path / ("in.txt" if reader == "plan" else "in.h5")
    os.mkfifo(fifo)
    one_line(hwpg(reader, fifo, timeout=120), 2)


# -- options ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("option", [["--kp", "inf"], ["--settle", "inf"], ["--settle", "nan"], ["--friction", "nan"],
                                    ["--dt", "1_0"], ["--settle", "1e9"], ["--kd", "-inf"]])
def test_non_finite_simulation_options_are_bad_input(short_plan, tmp_path, option):
    line = one_line(hwpg("simulate", short_plan, "-o", tmp_path / "s.h5", *option), 2)
    assert option[0] in line
    assert not (tmp_path / "s.h5").exists()


def test_usage_errors_are_one_line(tmp_path):
    for args in (["plan", SCRIPT, "-j", "0"], ["validate"], ["export", SCRIPT, "--format", "xml"]):
        line = one_line(hwpg(*args), 2)
        assert line.startswith(f"hwpg {args[0]}: error: ")


def test_total_job_count_is_capped(tmp_path):
    line = one_line(hwpg("plan", SCRIPT, "--sweep", "stepheight=0:0.1:0.0001", "--sweep",
                         "singlesupporttime=0.7:0.8:0.0001", "-o", f"{tmp_path}/", timeout=60), 2)
    assert "1002001 jobs" in line and "at most 10000" in line
    assert list(tmp_path.iterdir()) == []


def _silent_x_server() -> tuple[socket.socket, int]:
    """A TCP port that accepts connections and never answers (an unreachable display)."""
    for number in range(60, 120):
        s = socket.socket()
        try:
            s.bind(("127.0.0.1", 6000 + number))
        except OSError:
            s.close()
            continue
        s.listen(4)
        return s, number
    pytest.skip("no free port for a fake display")


@pytest.mark.parametrize("display", ["silent", "refused", "http", "unset"])
def test_gui_without_a_reachable_display_fails_fast(short_plan, tmp_path, display):
    env = dict(os.environ)
    server = None
    if display == "silent":
        server, number = _silent_x_server()
        env["DISPLAY"] = f"127.0.0.1:{number}"
    elif display == "refused":
        env["DISPLAY"] = ":97"
    elif display == "http":
        env["DISPLAY"] = "not a display"
    else:
        env.pop("DISPLAY", None)
    try:  # (a hang would end in TimeoutExpired: the check is bounded by display.TIMEOUT)
        line = one_line(hwpg("simulate", short_plan, "--gui", "-o", tmp_path / "s.h5", env=env, timeout=120), 2)
    finally:
        if server is not None:
            server.close()
    assert "--gui" in line
    assert not (tmp_path / "s.h5").exists()


@pytest.mark.parametrize("script, advice", [
    (":stepheight 2.0\n" + SHORT, "lower :stepheight"),  # the swing lifts the foot out of reach
    (":stepseq 0.0 -0.085 0.0\n 0.9 0.17 0.0\n 0.0 -0.17 0.0\n", "shorten the steps")])
def test_out_of_reach_advice_names_the_cause(tmp_path, script, advice):
    (tmp_path / "s.txt").write_text(script)
    line = one_line(hwpg("plan", tmp_path / "s.txt", "-o", tmp_path / "s.h5", "--no-validate"), 3)
    assert "out of reach" in line and advice in line


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="needs root and setpriv(1) to run hwpg as another user")
def test_read_only_folder_is_bad_input_for_a_user(short_plan):
    """As root every folder is writable; a real user's read-only folder must be one line, exit 2."""
    import tempfile

    base = Path(tempfile.mkdtemp(prefix="hwpg-ro-"))
    try:
        os.chmod(base, 0o755)
        plan = base / "p.h5"
        shutil.copy(short_plan, plan)
        os.chmod(plan, 0o644)
        (base / "s.txt").write_text(SHORT)
        ro = base / "ro"
        ro.mkdir(mode=0o555)
        os.chmod(ro, 0o555)
        env = dict(os.environ, HOME=str(base))
        user = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable]
        probe = subprocess.run([*user, "-c", "import click, h5py"], cwd=base, capture_output=True, text=True,
                               timeout=60, env=dict(env, PYTHONPATH=str(ROOT)), check=False)
        assert probe.returncode == 0, f"uid 65534 cannot run {sys.executable} (make its venv readable): {probe.stderr}"
        for args in (["export", plan, "-o", ro / "seq"], ["export", plan, "-f", "csv", "-o", ro / "csv"],
                     ["plan", base / "s.txt", "-o", ro / "x.h5", "--no-validate"],
                     ["validate", plan]):  # (base itself is root's: not writable for the user)
            r = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable, "-m",
                                "hwpg_cli", *map(str, args)], cwd=base, capture_output=True, text=True, timeout=300,
                               env=dict(env, PYTHONPATH=str(ROOT)), check=False)
            line = one_line(r, 2)
            assert "not writable" in line or "Permission denied" in line, line
        assert list(ro.iterdir()) == [] and temporaries(base) == []
    finally:
        shutil.rmtree(base, ignore_errors=True)


def test_a_diverging_simulation_is_a_fall_not_stood():
    import numpy as np

    from hwpg_cli.simulate.verdict import FallDetector

    class Plan:  # the planned base: standing still at 1 m
        q = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], (3, 1))

    detector = FallDetector(Plan())
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    assert detector.check(1, np.array([0.0, 0.0, 1.0]), upright) == ""
    for position, orientation in ((np.array([np.nan, 0.0, 1.0]), upright),
                                  (np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, np.inf, 1.0]))):
        assert "NaN or infinite" in detector.check(1, position, orientation)
