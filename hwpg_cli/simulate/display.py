"""Is there an X display to open the pybullet window on? Asked with a timeout, before pybullet.

pybullet's GUI connects to ``$DISPLAY`` inside C code that neither times out nor
lets a Python signal handler run: with an unreachable display ``--gui`` hung
forever and ignored SIGTERM. An X11 connection setup sent to the display,
answered within :data:`TIMEOUT`, tells first.
"""

from __future__ import annotations

import os
import re
import socket

from hwpg_cli.errors import OptionError

#: seconds to wait for the X server to accept a connection
TIMEOUT = 3.0
_DISPLAY = re.compile(r"^(?P<host>[^:]*):(?P<number>\d+)(\.\d+)?$")


def check_display(environ: dict[str, str] | None = None) -> None:
    """Raise an :class:`OptionError` (exit 2) unless the X server of ``$DISPLAY`` accepts a connection."""
    env = os.environ if environ is None else environ
    display = env.get("DISPLAY", "")
    hint = "use --gif or --frames to render headless"
    if not display:
        raise OptionError(f"--gui needs a display (DISPLAY is not set); {hint}")
    m = _DISPLAY.match(display)
    if m is None:
        raise OptionError(f"--gui: DISPLAY={display!r} is not a display name (expected HOST:N or :N); {hint}")
    host, number = m.group("host"), int(m.group("number"))
    try:
        if host in ("", "unix"):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.settimeout(TIMEOUT)
            _connect_unix(s, number)
        else:
            s = socket.create_connection((host, 6000 + number), timeout=TIMEOUT)
        with s:
            reply = _setup_reply(s)
    except OSError as exc:
        reason = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc) or "no answer")
        raise OptionError(f"--gui: cannot reach the X display {display!r} ({reason}); {hint}") from None
    if len(reply) < 4 or reply[0] not in (0, 1, 2) or (reply[0] < 2 and reply[2:4] != b"\x0b\0"):
        raise OptionError(f"--gui: DISPLAY={display!r} does not answer as an X server; {hint}")
    if reply[0] != 1:
        raise OptionError(f"--gui: the X display {display!r} refused the connection (authorization?); {hint}")


def _setup_reply(s: socket.socket) -> bytes:
    """The first bytes an X server answers to a connection setup (little-endian, protocol 11.0)."""
    s.sendall(b"l\0\x0b\0\0\0\0\0\0\0\0\0")
    reply = b""
    while len(reply) < 4:
        chunk = s.recv(4 - len(reply))
        if not chunk:
            break
        reply += chunk
    return reply


def _connect_unix(s: socket.socket, number: int) -> None:
    path = f"/tmp/.X11-unix/X{number}"
    try:
        s.connect(path)
    except OSError:
        s.connect("\0" + path)  # Linux abstract socket of the X server
