"""The replay page shared by the HTML file and the live server: meshcat's viewer, and loopkin's overlay (camera
presets, labels, clock) that reads its settings from the scene itself (plain strings; no meshcat import)."""

from __future__ import annotations

import html

#: The scene node (outside ``/meshcat``, so that it is sent after the camera) holding the overlay's settings as the
#: property ``loopkin_config`` and, in the live replay, the trajectory time shown as ``loopkin_time`` [s].
OVERLAY_NODE = "/loopkin_overlay"

_PAGE = """<!DOCTYPE html>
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
<div id="loopkin-bar"><span id="loopkin-views"></span><span id="loopkin-time">t = –</span></div>
<div id="loopkin-labels"></div>
{viewer}
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{scene}
</script>
<script>
{overlay_js}
</script>
</body>
</html>
"""

#: The page's own controls, set up (again) whenever the scene's ``loopkin_config`` arrives or changes: camera
#: presets (buttons and ``#view=NAME`` in the URL), a pause at a trajectory time (``#t=SECONDS``, or the config's
#: ``at``; where the animation is the playback: the HTML page, and the live one paused at ``at``, whose animation
#: arrives after the config and is paused when it does), labels projected every frame (HTML over the canvas,
#: at the drawn objects' origins), and the trajectory time. In a loop view the arm's path and markers are drawn over
#: its links (from below, the flange and wrist of some arms hide the loop). The clock shows whichever changed last:
#: the time the live replay publishes (``loopkin_time``) or the animation's, t = t_0 + τ / slowdown of its playback
#: time τ. The tool sphere is drawn over everything (no depth test, drawn last): it stays visible inside the B, M and
#: E markers and behind the links. Eye and target are meshcat's world (z up) shifted by −centre; the camera lives in
#: the Rx(90°) 'rotated' node, so they are set as (x, z, −y).
OVERLAY_JS = """
(function () {
  const three = (p) => [p[0], p[2], -p[1]];
  function lookup(path) {  // the scene node at path, or undefined (meshcat's own find() would create it)
    let n = viewer.scene_tree;
    for (const part of path) {
      n = n.children[part];
      if (n === undefined) return undefined;
    }
    return n;
  }
  function object(path) {
    const n = lookup(["meshcat", "loopkin", ...path]);
    return n === undefined ? undefined : n.object;
  }
  const layer = document.getElementById("loopkin-labels");
  const bar = document.getElementById("loopkin-views");
  const clock = document.getElementById("loopkin-time");
  let C = null, labels = [], current = null;
  let shown = null, fromAnimation = false, published, actions = null, actionTime = null, wasPlaying = false;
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
  function setup(config) {
    C = config;
    bar.replaceChildren();
    layer.replaceChildren();
    labels = [];
    if (C === null) return;
    labels = C.labels.map((spec) => {
      const el = document.createElement("div");
      el.className = "loopkin-label";
      el.textContent = spec.text;
      layer.appendChild(el);
      return { el: el, spec: spec };
    });
    for (const arm of C.arms) {
      const tool = object([arm.label, "robot", "tool", "<object>"]);
      if (tool === undefined || tool.material === undefined) continue;
      tool.renderOrder = 10;
      tool.material.depthTest = false;
      tool.material.depthWrite = false;
    }
    for (const view of C.views) {
      const button = document.createElement("button");
      button.textContent = view.title;
      button.dataset.view = view.name;
      button.onclick = () => setHash("view", view.name);
      bar.appendChild(button);
    }
    shown = C.t0;
    fromAnimation = false;
    apply();
  }
  function applyView(name) {
    current = C.views.find((v) => v.name === name) || C.views[0];
    viewer.camera.position.set(...three(current.eye));
    viewer.controls.target.set(...three(current.target));
    viewer.controls.update();
    for (const arm of C.arms) {
      const close = current.arm === arm.label;
      const scale = close ? current.marker_scale : 1.0;
      const set = (path, change) => {
        const o = object([arm.label, ...path]);
        if (o !== undefined) change(o);
      };
      const overAll = (o, order) => {  // drawn over the links (after them, no depth test): nothing hides it
        o.renderOrder = close ? order : 0;
        o.material.depthTest = !close;
      };
      set(["tube_scene"], (o) => { o.visible = !close; });  // the tube sized for this view
      set(["tube_loop"], (o) => { o.visible = close; });
      set(["tube_loop", "<object>"], (o) => overAll(o, 8));
      for (const key of arm.markers) {
        set(["markers", key, "<object>"], (o) => { o.scale.setScalar(scale); overAll(o, 9); });
      }
      set(["robot", "tool", "<object>"], (o) => o.scale.setScalar(scale));
    }
    for (const b of bar.children) b.classList.toggle("on", b.dataset.view === current.name);
    viewer.set_dirty();
  }
  function applyTime(text) {
    const animator = viewer.animator;
    if (!C.seek || animator.actions.length === 0) return;  // live: the replay itself moves the arms
    const t = text === undefined || text === null || text === "" ? NaN : Number(text);
    if (!Number.isFinite(t)) {
      if (!animator.playing) animator.play();
      return;
    }
    const clamped = Math.min(Math.max(t, C.t0), C.t1);
    animator.play();  // an animation never played (the live one) moves nothing when only seeked
    animator.pause();
    animator.seek((clamped - C.t0) * C.slowdown);
    shown = clamped;
    fromAnimation = true;
  }
  function apply() {
    const p = params();
    applyView(p.view === undefined ? C.default_view : p.view);
    applyTime(p.t === undefined ? C.at : p.t);
  }
  window.addEventListener("hashchange", () => { if (C !== null) apply(); });
  function tick() {
    const animator = viewer.animator;
    const node = lookup(["loopkin_overlay"]);
    const config = node === undefined || node.object.loopkin_config === undefined ? null : node.object.loopkin_config;
    if (config !== C) setup(config);
    if (C === null) return;
    if (node.object.loopkin_time !== published) {
      published = node.object.loopkin_time;
      if (typeof published === "number") { shown = published; fromAnimation = false; }
    }
    // the animation's time as meshcat shows it: the latest of its actions (a clip may be shorter than the others)
    const now = animator.actions.length ? Math.max(...animator.actions.map((a) => a.time)) : null;
    if (animator.actions !== actions) {  // a new animation (live: after the config; paused at `at` if asked)
      actions = animator.actions;
      if (C.seek) applyTime(params().t === undefined ? C.at : params().t);
      actionTime = animator.actions.length ? Math.max(...animator.actions.map((a) => a.time)) : null;
    } else if (now !== null && now !== actionTime) {
      actionTime = now;
      if (animator.actions.some((a) => a.isScheduled())) {  // it moves the arms only once it has been played
        shown = C.t0 + now / C.slowdown;
        fromAnimation = true;
      }
    }
    if (wasPlaying && !animator.playing && !C.seek && now === 0) {
      shown = C.t1;  // meshcat rewinds a finished animation's time, but the arms stay at its end
    }
    wasPlaying = animator.playing;
    const paused = fromAnimation && !animator.playing ? " (paused)" : "";
    clock.textContent = "t = " + shown.toFixed(3) + " s" + paused;
  }
  function placeLabels() {
    const cam = viewer.camera;
    const V = cam.matrixWorldInverse.elements, P = cam.projectionMatrix.elements;
    const w = layer.parentElement.clientWidth, h = window.innerHeight;
    for (const { el, spec } of labels) {
      const wanted = spec.views === null || spec.views.includes(current.name);
      const o = object(spec.node);
      if (!wanted || o === undefined) { el.style.display = "none"; continue; }
      const m = o.matrixWorld.elements;  // the origin of the drawn object, where it is drawn
      const p = [m[12], m[13], m[14], 1.0];
      const v = [0, 1, 2, 3].map((i) => V[i] * p[0] + V[4 + i] * p[1] + V[8 + i] * p[2] + V[12 + i] * p[3]);
      const c = [0, 1, 3].map((i) => P[i] * v[0] + P[4 + i] * v[1] + P[8 + i] * v[2] + P[12 + i] * v[3]);
      if (c[2] <= 0.0) { el.style.display = "none"; continue; }
      el.style.display = "block";
      el.style.left = ((c[0] / c[2] + 1.0) / 2.0 * w).toFixed(1) + "px";
      el.style.top = ((1.0 - c[1] / c[2]) / 2.0 * h).toFixed(1) + "px";
    }
  }
  function frame() {
    requestAnimationFrame(frame);
    tick();
    if (C !== null) placeLabels();
  }
  frame();
})();
"""


def page(title: str, viewer: str, scene: str) -> str:
    """The replay page: ``viewer`` the HTML that loads meshcat's viewer (an inline script or a ``src``), ``scene``
    JavaScript run once the viewer exists (replays the commands, or connects to the live server)."""
    return _PAGE.format(title=html.escape(title), viewer=viewer, scene=scene, overlay_js=OVERLAY_JS)
