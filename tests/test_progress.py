"""hwpg plan's progress line: on a terminal only, never with -q or when stderr is a pipe (real subprocesses)."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys

from conftest import ROOT

SCRIPT = "commands/talos-listing1.txt"


def read_terminal(master: int, timeout: float) -> bytes:
    """Everything the child writes to the pseudo-terminal until it closes it (or is silent ``timeout`` s)."""
    err = b""
    while select.select([master], [], [], timeout)[0]:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        err += chunk
    return err


def plan_on_a_terminal(tmp_path, *options: str) -> tuple[int, bytes, bytes]:
    """Run hwpg plan with stderr on a pseudo-terminal (the line shows at once: delay 0)."""
    env = dict(os.environ, HWPG_PROGRESS_DELAY="0")
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "plan", SCRIPT, "-o", str(tmp_path / "w.h5"),
                             *options], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=slave,
                            stdin=subprocess.DEVNULL)
    os.close(slave)
    err = read_terminal(master, 120)
    out = proc.stdout.read() if proc.stdout else b""
    proc.wait(timeout=120)
    os.close(master)
    return proc.returncode, out, err


def test_a_terminal_shows_the_stages_then_erases_the_line(tmp_path):
    code, out, err = plan_on_a_terminal(tmp_path)
    assert code == 0
    assert b"planning talos-listing1.txt: [" in err and b"validation" in err
    assert err.endswith(b"\r\x1b[K")  # erased before the summary
    assert out.startswith(str(tmp_path / "w.h5").encode())


def test_quiet_draws_nothing_on_a_terminal(tmp_path):
    code, out, err = plan_on_a_terminal(tmp_path, "-q")
    assert code == 0 and err == b"" and out == b""


def test_a_pipe_gets_no_progress(tmp_path):
    env = dict(os.environ, HWPG_PROGRESS_DELAY="0")
    r = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", SCRIPT, "-o", str(tmp_path / "w.h5")], cwd=ROOT,
                       env=env, capture_output=True, text=True, timeout=300, check=False)
    assert r.returncode == 0 and r.stderr == ""


#: a child drawing through the shared terminal line: two draws 1 ms apart (the second too soon), a forced one,
#: an erase before a message of its own, a draw again, and the end
LINE_CHILD = """
import sys, time
from hwpg_cli.terminal_line import TerminalLine
line = TerminalLine.on_stderr(quiet=sys.argv[1] == "-q", min_interval=60.0)
line.draw("one")
line.draw("two")
line.draw("three", force=True)
line.clear()
sys.stderr.write("message\\n")
line.draw("four")
line.close()
line.close()
"""


def line_child(*args: str, terminal: bool = True) -> bytes:
    """The child's stderr bytes, with stderr on a pseudo-terminal or on a pipe."""
    if not terminal:
        r = subprocess.run([sys.executable, "-c", LINE_CHILD, *args], cwd=ROOT, capture_output=True, timeout=60)
        assert r.returncode == 0, r.stderr
        return r.stderr
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", LINE_CHILD, *args], cwd=ROOT, stderr=slave,
                            stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    os.close(slave)
    err = read_terminal(master, 60)
    assert proc.wait(timeout=60) == 0
    os.close(master)
    return err


def test_the_shared_terminal_line_redraws_in_place_and_erases_itself():
    # the terminal turns "\n" into "\r\n"; the line itself is carriage return + erase-to-end-of-line
    assert line_child("-v") == (b"\r\x1b[Kone" b"\r\x1b[Kthree" b"\r\x1b[K" b"message\r\n" b"\r\x1b[Kfour"
                                b"\r\x1b[K")


def test_the_shared_terminal_line_is_silent_with_q_or_on_a_pipe():
    assert line_child("-q") == b"message\r\n"
    assert line_child("-v", terminal=False) == b"message\n"
