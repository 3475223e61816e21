"""The replay as one self-contained HTML file (meshcat's three.js viewer inlined; works offline)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from loopkin.errors import OutputExists
from loopkin.output.files import atomic_write_text
from loopkin.output.replay.motion import DEFAULT_FPS, ReplayArm
from loopkin.output.replay.page import page
from loopkin.output.replay.scene import (
    SceneRecorder,
    build_animation,
    build_scene,
    import_meshcat,
    overlay_settings,
    prepare_scene,
)

# --------------------------------------------------------------------------------------------------------------------
# Static HTML

#: Replays the recorded meshcat commands (base64 msgpack) into the viewer, as a server would send them.
_SCENE_JS = """var loopkin_commands = [
{commands}
];
for (const command of loopkin_commands) {{
    viewer.handle_command_bytearray(Uint8Array.from(atob(command), (c) => c.charCodeAt(0)));
}}"""


def _viewer_js() -> str:
    from meshcat.servers.zmqserver import VIEWER_ROOT

    return (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")


def replay_html(
    arms: Sequence[ReplayArm],
    t: Any,
    *,
    slowdown: float = 1.0,
    offsets: Any = None,
    fps: float = DEFAULT_FPS,
    view: str = "scene",
    at: float | None = None,
) -> str:
    """The replay page as a string: meshcat's viewer (three.js) inlined, the scene, and an animation that starts on
    load and loops. Parameters as :func:`write_replay_html`."""
    import base64

    meshcat = import_meshcat()
    motions, layout, tau = prepare_scene(arms, t, slowdown, offsets, fps)
    times = np.asarray(t, dtype=float)
    config = overlay_settings(arms, layout, (float(times[0]), float(times[-1])), float(slowdown), view, at)
    recorder = SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    build_scene(vis, arms, motions, layout, config)
    # 10⁶ repetitions: the page loops "forever" (msgpack has no integer infinity).
    vis.set_animation(build_animation(motions, layout, tau, fps), play=True, repetitions=1_000_000)
    commands = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in recorder.commands())
    title = "loopkin replay: " + ", ".join(arm.name for arm in arms)
    viewer = f"<script>\n{_viewer_js()}\n</script>"
    return page(title, viewer, _SCENE_JS.format(commands=commands))


def write_replay_html(
    arms: Sequence[ReplayArm],
    t: Any,
    out_path: Path,
    *,
    slowdown: float = 1.0,
    offsets: Any = None,
    overwrite: bool = False,
    fps: float = DEFAULT_FPS,
    view: str = "scene",
    at: float | None = None,
) -> Path:
    """Write one self-contained HTML file (works offline, no server) that replays the arms' motion.

    ``t``: (N,) strictly increasing times [s] of every arm's ``q`` rows; ``slowdown``: factor K (playback
    lasts K·(t_N − t_0)); ``offsets``: (A, 3) world shifts of each arm and its path [m], by default side by side
    along x, at least :data:`DEFAULT_SPACING` apart; ``fps``: key frames per second of playback; ``view``: the
    camera preset shown first, ``"scene"`` (every arm) or ``"loop-<arm>"`` (one arm's path and markers, labelled
    B, M, E, T1, T2, O1); the page has a button per preset, ``#view=NAME`` in its URL picks one, and it shows the
    trajectory time; ``at``: a trajectory time [s] in [t_0, t_N] at which the page opens paused (``#t=SECONDS`` in
    its URL does the same; without either it plays and loops). The tool sphere is drawn over everything, so it is
    seen inside the B, M, E markers and behind links.

    The file is written to a temporary file in the same folder and moved in place; an existing file is refused with
    :class:`~loopkin.errors.OutputExists` unless ``overwrite``. Returns ``out_path``.
    """
    out_path = Path(out_path)
    if out_path.exists() and not overwrite:  # fail before the (slower) scene is built
        raise OutputExists("html", str(out_path))
    page = replay_html(arms, t, slowdown=slowdown, offsets=offsets, fps=fps, view=view, at=at)
    return atomic_write_text(out_path, page, parameter="html", overwrite=overwrite)
