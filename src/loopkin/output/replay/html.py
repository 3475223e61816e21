"""The replay as one self-contained HTML file (meshcat's three.js viewer inlined; works offline)."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from loopkin.errors import OutputExists
from loopkin.output.files import atomic_write_text
from loopkin.output.replay.motion import (
    DEFAULT_FPS,
    ReplayArm,
)
from loopkin.output.replay.scene import (
    _animation,
    _build_scene,
    _import_meshcat,
    _prepare,
    _SceneRecorder,
)

# --------------------------------------------------------------------------------------------------------------------
# Static HTML

_HTML = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var loopkin_commands = [
{commands}
];
for (const command of loopkin_commands) {{
    viewer.handle_command_bytearray(Uint8Array.from(atob(command), (c) => c.charCodeAt(0)));
}}
</script>
</body>
</html>
"""


def _viewer_js() -> str:
    from meshcat.servers.zmqserver import VIEWER_ROOT

    return (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")


def replay_html(
    arms: Sequence[ReplayArm], t: Any, *, slowdown: float = 1.0, offsets: Any = None, fps: float = DEFAULT_FPS
) -> str:
    """The replay page as a string: meshcat's viewer (three.js) inlined, the scene, and an animation that starts on
    load and loops. Parameters as :func:`write_replay_html`."""
    import base64

    meshcat = _import_meshcat()
    motions, layout, tau = _prepare(arms, t, slowdown, offsets, fps)
    recorder = _SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    _build_scene(vis, arms, motions, layout)
    # 10⁶ repetitions: the page loops "forever" (msgpack has no integer infinity).
    vis.set_animation(_animation(motions, layout, tau, fps), play=True, repetitions=1_000_000)
    commands = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in recorder.commands())
    title = "loopkin replay: " + ", ".join(arm.name for arm in arms)
    return _HTML.format(title=html.escape(title), viewer_js=_viewer_js(), commands=commands)


def write_replay_html(
    arms: Sequence[ReplayArm],
    t: Any,
    out_path: Path,
    *,
    slowdown: float = 1.0,
    offsets: Any = None,
    overwrite: bool = False,
    fps: float = DEFAULT_FPS,
) -> Path:
    """Write one self-contained HTML file (works offline, no server) that replays the arms' motion.

    ``t``: (N,) strictly increasing times [s] of every arm's ``q`` rows; ``slowdown``: factor K (playback
    lasts K·(t_N − t_0)); ``offsets``: (A, 3) world shifts of each arm and its path [m], by default side by side
    along x, at least :data:`DEFAULT_SPACING` apart; ``fps``: key frames per second of playback.

    The file is written to a temporary file in the same folder and moved in place; an existing file is refused with
    :class:`~loopkin.errors.OutputExists` unless ``overwrite``. Returns ``out_path``.
    """
    out_path = Path(out_path)
    if out_path.exists() and not overwrite:  # fail before the (slower) scene is built
        raise OutputExists("html", str(out_path))
    page = replay_html(arms, t, slowdown=slowdown, offsets=offsets, fps=fps)
    return atomic_write_text(out_path, page, parameter="html", overwrite=overwrite)
