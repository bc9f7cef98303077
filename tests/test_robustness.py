"""Interrupted and failing runs leave nothing behind and lose nothing a user had."""

from __future__ import annotations

import os
import pty
import re
import select
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT, run_hwpg


def _long_walk(path, steps: int = 700):
    seq = ["0.0 -0.085 0.0"] + [f"0.2 {0.17 if i % 2 == 0 else -0.17} 0.0" for i in range(steps)]
    seq.append(f"0.0 {0.17 if steps % 2 == 0 else -0.17} 0.0")
    path.write_text(":stepseq " + "\n ".join(seq) + "\n")


def _read_until(fd: int, pattern: bytes, timeout: float) -> bytes:
    """What a pseudo-terminal shows until ``pattern`` appears in it (or EOF / the timeout)."""
    buf, deadline = b"", time.monotonic() + timeout
    while pattern not in buf and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # EIO: the child closed the terminal
                break
            if not chunk:
                break
            buf += chunk
    return buf


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_leaves_no_partial_output(tmp_path, sig, code):
    script = tmp_path / "long.txt"
    _long_walk(script)
    out = tmp_path / "long.h5"
    out.write_bytes(b"previous plan")
    # stderr on a pseudo-terminal shows the progress line at once: the signal is sent once the
    # plan's stage 1 is running, not after a guessed delay
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "plan", str(script), "-o", str(out)], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=slave, env={**os.environ, "HWPG_PROGRESS_DELAY": "0"})
    os.close(slave)
    try:
        shown = _read_until(master, b"stage 1", timeout=120)
        assert b"stage 1" in shown and p.poll() is None, "the plan ended before it could be interrupted"
        p.send_signal(sig)
        p.communicate(timeout=60)
        shown += _read_until(master, b"\0never", timeout=5)
    finally:
        os.close(master)
    assert p.returncode == code
    text = re.sub(r"\x1b\[K", "", shown.decode())
    lines = [ln for ln in re.split(r"[\r\n]+", text) if ln.strip() and not ln.startswith("planning long.txt:")]
    assert "Traceback" not in text and len(lines) == 1, lines
    assert out.read_bytes() == b"previous plan"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["long.h5", "long.txt"]


def test_full_disk_is_one_line_and_keeps_the_old_file(tmp_path):
    out = tmp_path / "walk.h5"
    out.write_bytes(b"previous plan")
    code = (
        "import errno\n"
        "import hwpg_cli.io.trajectory_file as tf\n"
        "def full(*a, **k):\n"
        "    raise OSError(errno.ENOSPC, 'No space left on device')\n"
        "tf.write_trajectory = full\n"
        "from hwpg_cli.cli.main import main\n"
        f"main(['plan', 'commands/talos-listing1.txt', '-o', r'{out}'])\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 1
    assert r.stderr.strip() == f"hwpg: error: {out}: cannot write (No space left on device)"
    assert out.read_bytes() == b"previous plan"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["walk.h5"]


def test_output_path_that_is_a_directory(tmp_path):
    r = run_hwpg("plan", "commands/talos-listing1.txt", "-o", tmp_path)
    # a folder is a valid -o for a plan: the file goes inside it
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "talos-listing1.h5").is_file()
    (tmp_path / "x.h5").mkdir()
    r = run_hwpg("plan", "commands/talos-listing1.txt", "-o", tmp_path / "x.h5" / "")
    assert r.returncode == 0
    r = run_hwpg("plan", "commands/talos-listing1.txt", "-o", tmp_path / "missing" / "w.h5")
    assert r.returncode == 0 and (tmp_path / "missing" / "w.h5").is_file()  # missing folders are created


def test_unwritable_folder(tmp_path):
    r = run_hwpg("plan", "commands/talos-listing1.txt", "-o", "/proc/walk.h5")
    assert r.returncode in (1, 2)
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_debug_shows_the_traceback(tmp_path):
    (tmp_path / "far.txt").write_text(":stepseq 0.0 -0.085 0.0 0.6 0.17 0.0 0.0 -0.17 0.0\n")
    r = run_hwpg("plan", tmp_path / "far.txt", "-o", tmp_path / "w.h5", "--debug")
    assert r.returncode == 3
    assert "Traceback" in r.stderr and "OutOfReach" in r.stderr  # (a PlanRejected: exit 3)
    r = run_hwpg("--debug", "plan", tmp_path / "far.txt", "-o", tmp_path / "w.h5")
    assert r.returncode == 3 and "Traceback" in r.stderr
