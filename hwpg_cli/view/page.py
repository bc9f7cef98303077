"""Assemble the self-contained HTML page: meshcat's viewer, the scene, the player.

Nothing is fetched when the page opens: meshcat's ``main.min.js`` (three.js,
msgpack, dat.gui) and hwpg's player are inlined, and the scene is a list of
meshcat commands, msgpack-encoded, one base64 line each.
"""

from __future__ import annotations

import base64
import html
import importlib.resources
import importlib.util
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.errors import HwpgError
from hwpg_cli.view.support import SupportPhase


class ViewerMissing(HwpgError):
    """meshcat (the viewer's JavaScript) is not installed: exit 1, an installation problem."""


@dataclass(frozen=True)
class PageInfo:
    """What the player needs besides the scene: the plan's timing and where the camera looks."""

    title: str
    t0: float  # plan time of animation time 0 [s]
    dt: float  # control period [s]
    fps: float  # animation frames per second of plan time [1/s]
    focus: np.ndarray  # (frames, 2): x, y the camera follows [m]
    focus_height: float  # [m]
    support: list[SupportPhase]
    legend: list[tuple[str, int]]  # label, colour 0xRRGGBB


def meshcat_javascript() -> str:
    """The text of meshcat's ``main.min.js``, found without importing meshcat (its import pulls in zmq)."""
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise ViewerMissing("hwpg view needs the Python package meshcat (pip install meshcat)")
    path = Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise ViewerMissing(f"meshcat is installed but has no viewer ({path} is missing)")
    return path.read_text(encoding="utf-8")


def encode_commands(commands: list[dict]) -> str:
    """One base64 line per meshcat command (msgpack, as meshcat's server sends them)."""
    import umsgpack

    return "\n".join(base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in commands)


def _info_json(info: PageInfo) -> str:
    payload: dict[str, Any] = {
        "t0": info.t0, "dt": info.dt, "fps": info.fps, "focusHeight": info.focus_height,
        "focus": np.round(info.focus, 4).tolist(),
        "support": [[p.t_start, p.t_end, [list(v) for v in p.polygon]] for p in info.support],
    }
    return json.dumps(payload, separators=(",", ":")).replace("</", "<\\/")


def _legend_html(legend: list[tuple[str, int]]) -> str:
    return "".join(f'<span><i style="background:#{c:06x}"></i>{html.escape(label)}</span>' for label, c in legend)


STYLE = """
body { margin: 0; font: 13px system-ui, sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#hwpg-bar { position: absolute; left: 0; right: 0; bottom: 0; display: flex; gap: 10px; align-items: center;
  padding: 6px 12px; background: rgba(255,255,255,0.85); }
#hwpg-time { flex: 1; }
#hwpg-title { position: absolute; left: 10px; top: 8px; background: rgba(255,255,255,0.8); padding: 4px 8px; }
#hwpg-title span { margin-right: 10px; white-space: nowrap; }
#hwpg-title i { display: inline-block; width: 10px; height: 10px; margin-right: 4px; }
"""

SPEEDS = ("0.1", "0.25", "0.5", "1", "2", "4")


def build_page(commands: list[dict], info: PageInfo) -> str:
    """The whole page as text."""
    player = importlib.resources.files("hwpg_cli.view").joinpath("player.js").read_text(encoding="utf-8")
    speeds = "".join(f'<option value="{s}">{s}\u00d7</option>' for s in SPEEDS)
    return f"""<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{html.escape(info.title)}</title><style>{STYLE}</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="hwpg-title"><b>{html.escape(info.title)}</b><br>{_legend_html(info.legend)}</div>
<div id="hwpg-bar">
  <button id="hwpg-play">pause</button>
  <input id="hwpg-time" type="range" min="0" max="1" step="0.001" value="0" aria-label="time">
  <span id="hwpg-label">t = 0 s</span>
  <label>speed <select id="hwpg-speed">{speeds}</select></label>
  <label><input id="hwpg-follow" type="checkbox" checked> follow</label>
</div>
<script>{meshcat_javascript()}</script>
<script type="application/json" id="hwpg-info">{_info_json(info)}</script>
<script type="text/plain" id="hwpg-scene">
{encode_commands(commands)}
</script>
<script>{player}</script>
</body>
</html>
"""
