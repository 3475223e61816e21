"""The replay as one self-contained HTML file (meshcat's three.js viewer inlined; works offline)."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from loopkin.errors import InvalidInput, OutputExists
from loopkin.output.files import atomic_write_text
from loopkin.output.replay.motion import (
    DEFAULT_FPS,
    LOOP_MARKER_SHARE,
    ReplayArm,
    _Layout,
    _views,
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
<style>
body {{ margin: 0; font: 13px sans-serif; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#loopkin-bar {{ position: fixed; left: 8px; top: 8px; z-index: 10; }}
#loopkin-bar button {{ margin-right: 4px; }} #loopkin-bar button.on {{ font-weight: bold; }}
#loopkin-time {{ display: inline-block; margin-left: 8px; padding: 2px 6px; background: #fffc; }}
#loopkin-labels {{ position: fixed; left: 0; top: 0; pointer-events: none; z-index: 5; }}
.loopkin-label {{ position: absolute; padding: 0 3px; background: #fffc; transform: translate(8px, -130%);
  white-space: nowrap; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="loopkin-bar"><span id="loopkin-views"></span><span id="loopkin-time">t = 0.000 s</span></div>
<div id="loopkin-labels"></div>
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
<script>
var loopkin_config = {config};
{overlay_js}
</script>
</body>
</html>
"""


#: The page's own controls: camera presets (buttons and ``#view=NAME`` in the URL), a pause at a trajectory time
#: (``#t=SECONDS``, or ``at=`` when the page is written), labels projected every frame (HTML over the canvas, at the
#: drawn objects' origins), and the trajectory time t = t_0 + τ / slowdown of the playback time τ. The tool sphere is
#: drawn over everything (no depth test, drawn last): it stays visible inside the B, M and E markers and behind the
#: links. Eye and target are meshcat's world (z up) shifted by −centre; the camera lives in the Rx(90°) 'rotated'
#: node, so they are set as (x, z, −y).
_OVERLAY_JS = """
(function () {
  const C = loopkin_config;
  const three = (p) => [p[0], p[2], -p[1]];
  const node = (path) => viewer.scene_tree.find(["meshcat", "loopkin", ...path]).object;
  const layer = document.getElementById("loopkin-labels");
  const labels = C.labels.map((spec) => {
    const el = document.createElement("div");
    el.className = "loopkin-label";
    el.textContent = spec.text;
    layer.appendChild(el);
    return { el: el, spec: spec };
  });
  for (const arm of C.arms) {
    const tool = node([arm.label, "robot", "tool", "<object>"]);
    tool.renderOrder = 10;
    tool.material.depthTest = false;
    tool.material.depthWrite = false;
  }
  function params() {
    const out = {};
    for (const part of location.hash.replace(/^#/, "").split("&")) {
      const eq = part.indexOf("=");
      if (eq > 0) out[part.slice(0, eq)] = decodeURIComponent(part.slice(eq + 1));
    }
    return out;
  }
  function setHash(key, value) {
    const p = params();
    p[key] = value;
    location.hash = Object.entries(p).map(([k, v]) => k + "=" + encodeURIComponent(v)).join("&");
  }
  const bar = document.getElementById("loopkin-views");
  for (const view of C.views) {
    const button = document.createElement("button");
    button.textContent = view.title;
    button.dataset.view = view.name;
    button.onclick = () => setHash("view", view.name);
    bar.appendChild(button);
  }
  let current = C.views[0];
  function applyView(name) {
    current = C.views.find((v) => v.name === name) || C.views[0];
    viewer.camera.position.set(...three(current.eye));
    viewer.controls.target.set(...three(current.target));
    viewer.controls.update();
    for (const arm of C.arms) {
      const close = current.arm === arm.label;
      node([arm.label, "tube_scene"]).visible = !close;
      node([arm.label, "tube_loop"]).visible = close;
      const scale = close ? current.marker_scale : 1.0;
      for (const key of arm.markers) node([arm.label, "markers", key, "<object>"]).scale.setScalar(scale);
      node([arm.label, "robot", "tool", "<object>"]).scale.setScalar(scale);
    }
    for (const b of bar.children) b.classList.toggle("on", b.dataset.view === current.name);
    viewer.set_dirty();
  }
  function applyTime(text) {
    const animator = viewer.animator;
    const t = text === undefined || text === null || text === "" ? NaN : Number(text);
    if (!Number.isFinite(t)) {
      if (!animator.playing) animator.play();
      return;
    }
    const clamped = Math.min(Math.max(t, C.t0), C.t1);
    animator.pause();
    animator.seek((clamped - C.t0) * C.slowdown);
  }
  function apply() {
    const p = params();
    applyView(p.view === undefined ? C.default_view : p.view);
    applyTime(p.t === undefined ? C.at : p.t);
  }
  window.addEventListener("hashchange", apply);
  apply();
  const clock = document.getElementById("loopkin-time");
  function frame() {
    requestAnimationFrame(frame);
    const action = viewer.animator.actions[0];
    const tau = action ? action.time : 0.0;
    const paused = viewer.animator.playing ? "" : " (paused)";
    clock.textContent = "t = " + (C.t0 + tau / C.slowdown).toFixed(3) + " s" + paused;
    const cam = viewer.camera;
    const V = cam.matrixWorldInverse.elements, P = cam.projectionMatrix.elements;
    const w = layer.parentElement.clientWidth, h = window.innerHeight;
    for (const { el, spec } of labels) {
      const shown = spec.views === null || spec.views.includes(current.name);
      const m = node(spec.node).matrixWorld.elements;  // the origin of the drawn object, where it is drawn
      const p = [m[12], m[13], m[14], 1.0];
      const v = [0, 1, 2, 3].map((i) => V[i] * p[0] + V[4 + i] * p[1] + V[8 + i] * p[2] + V[12 + i] * p[3]);
      const c = [0, 1, 3].map((i) => P[i] * v[0] + P[4 + i] * v[1] + P[8 + i] * v[2] + P[12 + i] * v[3]);
      if (!shown || c[2] <= 0.0) { el.style.display = "none"; continue; }
      el.style.display = "block";
      el.style.left = ((c[0] / c[2] + 1.0) / 2.0 * w).toFixed(1) + "px";
      el.style.top = ((1.0 - c[1] / c[2]) / 2.0 * h).toFixed(1) + "px";
    }
  }
  frame();
})();
"""


def _overlay_config(
    arms: Sequence[ReplayArm],
    layout: _Layout,
    span: tuple[float, float],
    slowdown: float,
    view: str,
    at: float | None,
) -> dict[str, Any]:
    """The page's views, labels, clock and pause time as JSON-ready data (see :data:`_OVERLAY_JS`)."""
    views = _views(arms, layout)
    names = [v.name for v in views]
    if view not in names:
        raise InvalidInput("view", repr(view), "one of " + ", ".join(names))
    t0, t1 = span
    if at is not None and not (np.isfinite(at) and t0 <= at <= t1):
        raise InvalidInput("at", repr(at), f"a trajectory time in [{t0:g}, {t1:g}] s, or none to play")

    labels: list[dict[str, Any]] = []
    for arm, label, loop in zip(arms, layout.labels, views[1:], strict=True):
        labels.append({"text": arm.name, "node": [label, "robot"], "views": None})  # at the arm's base
        for key in arm.markers:
            labels.append({"text": key, "node": [label, "markers", key], "views": [loop.name]})
    return {
        "t0": t0,
        "t1": t1,
        "at": at,
        "slowdown": slowdown,
        "default_view": view,
        "views": [
            {
                "name": v.name,
                "title": "scene" if v.arm is None else f"loop: {arms[v.arm].name}",
                "target": [float(x) for x in v.target],
                "eye": [float(x) for x in v.eye],
                "arm": None if v.arm is None else layout.labels[v.arm],
                "marker_scale": min(1.0, LOOP_MARKER_SHARE * v.reach / layout.radius),
            }
            for v in views
        ],
        "arms": [
            {"label": label, "markers": list(arm.markers)} for arm, label in zip(arms, layout.labels, strict=True)
        ],
        "labels": labels,
    }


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
    import json

    meshcat = _import_meshcat()
    motions, layout, tau = _prepare(arms, t, slowdown, offsets, fps)
    times = np.asarray(t, dtype=float)
    config = _overlay_config(arms, layout, (float(times[0]), float(times[-1])), float(slowdown), view, at)
    recorder = _SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    _build_scene(vis, arms, motions, layout)
    # 10⁶ repetitions: the page loops "forever" (msgpack has no integer infinity).
    vis.set_animation(_animation(motions, layout, tau, fps), play=True, repetitions=1_000_000)
    commands = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in recorder.commands())
    title = "loopkin replay: " + ", ".join(arm.name for arm in arms)
    return _HTML.format(
        title=html.escape(title),
        viewer_js=_viewer_js(),
        commands=commands,
        config=json.dumps(config).replace("<", "\\u003c"),  # no "</script>" can end the script early
        overlay_js=_OVERLAY_JS,
    )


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
