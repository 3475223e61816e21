"""Replay a joint trajectory in meshcat: a self-contained HTML file, or a live server on the loopback address.

The scene holds, for each arm, its URDF visuals, the planned tool path (a line), spheres at the corner points B, M,
E, T1, T2, O1 and a sphere riding on the tool frame. Several arms stand side by side along the world x axis, each
following its own copy of the path. meshcat is imported lazily, only by the functions that need it.

meshcat's camera always orbits the world origin, so the scene under ``/meshcat`` (and meshcat's grid and axes) is
shifted by ``-centre``, the middle of the paths: the camera then looks (and zooms) there, frames every arm, and the
grid and axes still mark the world's ``z = 0`` plane and origin.
"""

from __future__ import annotations

import contextlib
import html
import io
import math
import os
import re
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import webbrowser
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput, OutputExists, ServerError
from loopkin.inputs import FloatArray, as_number, as_point, as_points, as_real_array
from loopkin.output.files import atomic_write_text

#: The corner points drawn as markers, in path order.
MARKER_NAMES = ("B", "M", "E", "T1", "T2", "O1")
#: Marker colours (0xRRGGBB), chosen to stay apart in hue from each other and from the path.
MARKER_COLOURS: Mapping[str, int] = {
    "B": 0xE6194B,  # red
    "M": 0xFFE119,  # yellow
    "E": 0x4363D8,  # blue
    "T1": 0x3CB44B,  # green
    "T2": 0xF58231,  # orange
    "O1": 0x000000,  # black
}
#: Colour of the planned path line (pure magenta: no URDF colour or marker is near it).
PATH_COLOUR = 0xFF00FF
#: The pedestal drawn under each base (grey), its radius and its gap below the base plate (so the two faces do not
#: flicker against each other) [m].
PEDESTAL_COLOUR = 0x777777
PEDESTAL_RADIUS = 0.08
PEDESTAL_GAP = 0.003
#: Colour of the sphere riding on the tool frame.
TOOL_COLOUR = 0xFFFFFF
#: Distance between neighbouring arms' bases when several are shown [m] (at least; more if the arms are wider).
DEFAULT_SPACING = 1.2
#: Animation key frames per second of playback [1/s]; three.js interpolates between them.
DEFAULT_FPS = 30.0
#: The most key frames one replay may hold (20 min of playback at 30 fps).
MAX_FRAMES = 36_000
#: The loopback address the live server binds to; it never listens on other interfaces.
LOOPBACK = "127.0.0.1"
#: Vertical field of view of meshcat's default camera [deg].
_CAMERA_FOV = 75.0
#: Direction from the scene centre to the camera, world frame: in front (-y), a little to the right, above.
_CAMERA_DIRECTION = np.array([0.35, -1.0, 0.65])
#: How long to wait for the meshcat server to start or answer [s].
_SERVER_TIMEOUT = 20.0


@dataclass(frozen=True)
class ReplayArm:
    """One arm to replay: its models, where it stands, its joint trajectory and the path it should follow.

    ``base``: world_from_base placement; ``q``: (N, nq) joint positions at the replay times ``t``; ``path``:
    (K, 3) planned tool path in the world frame [m], drawn as a line (K ≥ 2, any sampling); ``markers``: some of
    ``B, M, E, T1, T2, O1`` -> (3,) world [m]; ``tool_frame_id``: index of the tool frame in ``model.frames``.
    """

    name: str
    model: pin.Model
    visual_model: pin.GeometryModel
    base: pin.SE3  # world_from_base: where the arm stands in the world
    q: FloatArray
    path: FloatArray
    markers: Mapping[str, FloatArray]
    tool_frame_id: int

    def __post_init__(self) -> None:
        where = f"arm {self.name!r}"
        q = as_real_array(f"{where} q", self.q, f"(N, {self.model.nq}) joint positions")
        if q.ndim != 2 or q.shape[1] != self.model.nq:
            raise InvalidInput(f"{where} q", f"shape {q.shape}", f"(N, {self.model.nq}) joint positions")
        if not np.all(np.isfinite(q)):
            raise InvalidInput(f"{where} q", "contains NaN or infinity", "finite numbers")
        path = as_points(f"{where} path", self.path, min_count=2)
        markers = {}
        for key, value in self.markers.items():
            if not (isinstance(key, str) and key.replace(".", "").replace("_", "").isalnum()):  # a meshcat path part
                raise InvalidInput(f"{where} markers", f"marker name {key!r}", "letters, digits, '.' and '_'")
            markers[key] = as_point(f"{where} markers[{key}]", value)
        if not 0 <= self.tool_frame_id < self.model.nframes:
            raise InvalidInput(
                f"{where} tool_frame_id", f"{self.tool_frame_id}", f"a frame index in [0, {self.model.nframes})"
            )
        if not isinstance(self.base, pin.SE3):
            raise InvalidInput(f"{where} base", f"{type(self.base).__name__}", "a pinocchio.SE3 world_from_base")
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "markers", markers)


# --------------------------------------------------------------------------------------------------------------------
# Motion sampled at the animation's key frames (pure numpy / Pinocchio, no meshcat)


@dataclass(frozen=True)
class _Motion:
    """One arm's motion at F key frames, in the arm's base frame.

    ``geometry_names``: G visual names; ``oMg``: (F, G, 4, 4) unscaled visual placements; ``scale``: (G, 3) mesh
    scales; ``tool``: (F, 3) tool-frame origin [m]; ``joints``: (F, J, 3) joint origins [m] (for framing).
    """

    geometry_names: tuple[str, ...]
    oMg: FloatArray
    scale: FloatArray
    tool: FloatArray
    joints: FloatArray


@dataclass(frozen=True)
class _Layout:
    """Where everything goes: ``offsets`` (A, 3) per arm [m], scene ``centre`` (3,) [m], camera ``eye`` (3,)
    relative to the centre [m], marker ``radius`` [m], node ``labels`` per arm."""

    offsets: FloatArray
    centre: FloatArray
    eye: FloatArray
    radius: float
    labels: tuple[str, ...]


def _check_times(t: Any, arms: Sequence[ReplayArm]) -> FloatArray:
    """``t`` as a finite, strictly increasing (N,) array [s] matching every arm's ``q``."""
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.shape[0] < 2:
        raise InvalidInput("t", f"shape {times.shape}", "(N,) sample times [s] with N ≥ 2")
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
        raise InvalidInput("t", "not finite and strictly increasing", "strictly increasing finite times [s]")
    if not arms:
        raise InvalidInput("arms", "no arm given", "at least one ReplayArm")
    for arm in arms:
        if arm.q.shape[0] != times.shape[0]:
            raise InvalidInput(f"arm {arm.name!r} q", f"{arm.q.shape[0]} rows", f"one row per time, N = {times.size}")
    return times


def _check_slowdown(slowdown: Any) -> float:
    valid = "a finite slow-down factor > 0 (2 plays twice as slow)"
    value = as_number("slowdown", slowdown, "1")
    if value <= 0.0:
        raise InvalidInput("slowdown", f"{value!r}", valid)
    return value


def _frame_times(t: FloatArray, slowdown: float, fps: float) -> tuple[FloatArray, FloatArray]:
    """Key frames: playback times ``tau`` (F,) [s] from 0 to ``slowdown·(t_N − t_0)`` at ``fps``, and the
    trajectory times ``s = t_0 + tau / slowdown`` (F,) [s] they show. The last frame is the trajectory's end."""
    duration = slowdown * float(t[-1] - t[0])
    count = math.floor(duration * fps + 1e-9) + 1
    if count + 1 > MAX_FRAMES:
        raise InvalidInput(
            "slowdown",
            f"{slowdown:g} makes {duration:.6g} s of playback ({count} frames)",
            f"at most {MAX_FRAMES} frames",
        )
    tau = np.arange(count) / fps
    if duration - tau[-1] > 1e-9:
        tau = np.append(tau, duration)
    s = np.minimum(t[0] + tau / slowdown, t[-1])
    return tau, s


def _sample_motion(arm: ReplayArm, t: FloatArray, s: FloatArray) -> _Motion:
    """Joint positions interpolated (on the configuration manifold) at times ``s`` and the placements they give."""
    model, data = arm.model, arm.model.createData()
    visuals = arm.visual_model
    vdata = visuals.createData()
    k = np.clip(np.searchsorted(t, s, side="right") - 1, 0, t.size - 2)
    alpha = np.clip((s - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0)
    n_frames, n_geoms = s.size, visuals.ngeoms
    oMg = np.empty((n_frames, n_geoms, 4, 4))
    tool = np.empty((n_frames, 3))
    joints = np.empty((n_frames, model.njoints, 3))
    for f in range(n_frames):  # Pinocchio needs one sample at a time
        q = pin.interpolate(model, arm.q[k[f]], arm.q[k[f] + 1], float(alpha[f]))
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, visuals, vdata)
        for g in range(n_geoms):
            oMg[f, g] = vdata.oMg[g].homogeneous
        tool[f] = pin.updateFramePlacement(model, data, arm.tool_frame_id).translation
        joints[f] = [placement.translation for placement in data.oMi]
    names = tuple(obj.name for obj in visuals.geometryObjects)
    scale = np.array([obj.meshScale for obj in visuals.geometryObjects], dtype=float).reshape(n_geoms, 3)
    return _Motion(names, oMg, scale, tool, joints)


def _world(arm: ReplayArm, points: FloatArray) -> FloatArray:
    """(…, 3) points in the arm's base frame -> world frame [m]."""
    R, p = np.asarray(arm.base.rotation), np.asarray(arm.base.translation)
    return np.asarray(points @ R.T + p)


def _labels(arms: Sequence[ReplayArm]) -> tuple[str, ...]:
    """Unique meshcat node names, one per arm (meshcat paths split on '/')."""
    labels: list[str] = []
    for i, arm in enumerate(arms):
        label = re.sub(r"[^A-Za-z0-9_.-]+", "_", arm.name) or "arm"
        labels.append(label if label not in labels else f"{label}_{i}")
    return tuple(labels)


def _layout(arms: Sequence[ReplayArm], motions: Sequence[_Motion], offsets: Any) -> _Layout:
    """Place the arms side by side along world x (unless ``offsets`` (A, 3) [m] is given) and frame the camera."""
    clouds = [
        np.vstack([_world(arm, m.joints.reshape(-1, 3)), _world(arm, m.tool), arm.path, *arm.markers.values()])
        for arm, m in zip(arms, motions, strict=True)
    ]
    if offsets is None:
        width = max(float(np.ptp(cloud[:, 0])) for cloud in clouds)
        spacing = max(DEFAULT_SPACING, width + 0.3)
        centres = [0.5 * (cloud[:, 0].min() + cloud[:, 0].max()) for cloud in clouds]
        shifts = np.array([[i * spacing - (c - centres[0]), 0.0, 0.0] for i, c in enumerate(centres)])
    else:
        shifts = np.asarray(offsets, dtype=float)
        if shifts.shape != (len(arms), 3) or not np.all(np.isfinite(shifts)):
            raise InvalidInput("offsets", f"shape {shifts.shape}", f"({len(arms)}, 3) finite world offsets [m]")
    everything = np.vstack([cloud + shift for cloud, shift in zip(clouds, shifts, strict=True)])
    # Orbit (and zoom) about the middle of the paths, the part worth a closer look; see every arm from there.
    centre = np.mean(
        [0.5 * (arm.path.min(axis=0) + arm.path.max(axis=0)) + shift for arm, shift in zip(arms, shifts, strict=True)],
        axis=0,
    )
    reach = float(np.linalg.norm(everything - centre, axis=1).max()) + 0.15  # [m] margin for link thickness
    distance = reach / math.tan(math.radians(_CAMERA_FOV) / 2.0)  # the sphere of radius `reach` just fits
    eye = distance * _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    path_size = max(float(np.ptp(arm.path, axis=0).max()) for arm in arms)
    radius = float(np.clip(max(0.06 * path_size, 0.004 * reach), 0.002, 0.03))
    return _Layout(shifts, centre, eye, radius, _labels(arms))


# --------------------------------------------------------------------------------------------------------------------
# The meshcat scene


def _import_meshcat() -> Any:
    """Import meshcat (only here, lazily), without the pyzmq deprecation warning its server module raises."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver  # the module that warns
    return meshcat


class _SceneRecorder:
    """A stand-in for meshcat's ``ViewerWindow`` that keeps the scene instead of sending it to a server.

    It stores the packed commands in the same tree the meshcat server keeps (one object, transform and property list
    per path), so the HTML it writes replays exactly what a server would send to a browser.
    """

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.animation: bytes | None = None

    def send(self, command: Any) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        lowered = command.lower()
        kind = lowered["type"]
        data = umsgpack.packb(lowered)
        path = [part for part in lowered["path"].split("/") if part]
        if kind == "set_animation":
            self.animation = data
            return
        if kind == "delete":
            if not path:
                self.tree = SceneTree()
            else:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = data, []
        elif kind == "set_transform":
            node.transform = data
        elif kind == "set_property":
            node.properties.append(data)
        else:
            raise ValueError(f"meshcat command {kind!r} cannot be kept in a static page")

    def commands(self) -> Iterator[bytes]:
        """Packed commands in the server's order (each node: object, properties, transform), the animation last."""
        from meshcat.servers.tree import walk

        for node in walk(self.tree):
            if node.object is not None:
                yield node.object
            yield from node.properties
            if node.transform is not None:
                yield node.transform
        if self.animation is not None:
            yield self.animation


def _translation(p: Any) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _build_scene(vis: Any, arms: Sequence[ReplayArm], motions: Sequence[_Motion], layout: _Layout) -> None:
    """Draw every arm at its first key frame, its path, markers and tool sphere, and frame the camera."""
    import meshcat.geometry as mg
    from pinocchio.visualize import MeshcatVisualizer

    vis["loopkin"].delete()
    for arm, motion, shift, label in zip(arms, motions, layout.offsets, layout.labels, strict=True):
        node = f"loopkin/{label}"
        viz = MeshcatVisualizer(arm.model, collision_model=None, visual_model=arm.visual_model)
        with contextlib.redirect_stdout(io.StringIO()):
            viz.initViewer(viewer=vis)
            viz.loadViewerModel(rootNodeName=f"{node}/robot")
        vis[f"{node}/robot"].set_transform(_translation(shift) @ arm.base.homogeneous)
        base = np.asarray(arm.base.translation) + shift
        height = float(base[2]) - PEDESTAL_GAP
        if height > 0.0:  # a pedestal from the floor (world z = 0) to just under the base, so the arm does not float
            pedestal = mg.Cylinder(height, PEDESTAL_RADIUS)  # meshcat cylinders run along their y axis
            vis[f"{node}/pedestal"].set_object(pedestal, mg.MeshPhongMaterial(color=PEDESTAL_COLOUR))
            upright = _translation([base[0], base[1], height / 2])
            upright[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # y → z
            vis[f"{node}/pedestal"].set_transform(upright)
        _show_frame(vis, node, motion, 0)
        vis[f"{node}/robot/tool"].set_object(mg.Sphere(0.8 * layout.radius), mg.MeshPhongMaterial(color=TOOL_COLOUR))
        line = mg.PointsGeometry(np.ascontiguousarray((arm.path + shift).T, dtype=np.float32))
        vis[f"{node}/path"].set_object(mg.Line(line, mg.LineBasicMaterial(color=PATH_COLOUR)))
        for key, point in arm.markers.items():
            material = mg.MeshPhongMaterial(color=MARKER_COLOURS.get(key, MARKER_COLOURS.get(key[-2:], 0x444444)))
            vis[f"{node}/markers/{key}"].set_object(mg.Sphere(layout.radius), material)
            vis[f"{node}/markers/{key}"].set_transform(_translation(point + shift))
    # The camera orbits the world origin: move the world so that the scene centre sits there.
    shift_all = _translation(-layout.centre)
    for path in ("/meshcat", "/Grid", "/Axes"):
        vis[path].set_transform(shift_all)
    x, y, z = (float(c) for c in layout.eye)
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])  # the 'rotated' node is Rx(90°)


def _show_frame(vis: Any, node: str, motion: _Motion, f: int) -> None:
    """Place the visuals and the tool sphere of one arm at key frame ``f`` (live playback and first frame)."""
    for g, name in enumerate(motion.geometry_names):
        T = motion.oMg[f, g] @ np.diag([*motion.scale[g], 1.0])
        vis[f"{node}/robot/visuals/{name}"].set_transform(T)
    vis[f"{node}/robot/tool"].set_transform(_translation(motion.tool[f]))


def _quaternions(rotations: FloatArray) -> FloatArray:
    """(F, 3, 3) rotations -> (F, 4) quaternions (x, y, z, w) as three.js orders them, sign-continuous."""
    quats = np.array([pin.Quaternion(R).coeffs() for R in rotations])
    flips = np.cumprod(np.where(np.einsum("ij,ij->i", quats[1:], quats[:-1]) < 0.0, -1.0, 1.0))
    quats[1:] *= flips[:, None]
    return quats


def _animation(motions: Sequence[_Motion], layout: _Layout, tau: FloatArray, fps: float) -> Any:
    """A meshcat Animation driving each visual (position, quaternion) and each tool sphere (position)."""
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.path import Path as MeshcatPath

    frames = [float(x) for x in tau * fps]  # three.js reads key times in frames of 1/fps
    clips: dict[Any, Any] = {}

    def clip(path: str, tracks: Sequence[tuple[str, str, FloatArray]]) -> None:
        key = MeshcatPath(("meshcat", *path.split("/")))
        clips[key] = AnimationClip(
            tracks={name: AnimationTrack(name, kind, list(frames), values.tolist()) for name, kind, values in tracks},
            fps=fps,
        )

    for motion, label in zip(motions, layout.labels, strict=True):
        for g, name in enumerate(motion.geometry_names):
            position = motion.oMg[:, g, :3, 3]
            quaternion = _quaternions(motion.oMg[:, g, :3, :3])
            clip(
                f"loopkin/{label}/robot/visuals/{name}",
                [("position", "vector3", position), ("quaternion", "quaternion", quaternion)],
            )
        clip(f"loopkin/{label}/robot/tool", [("position", "vector3", motion.tool)])
    return Animation(clips=clips, default_framerate=fps)


def _prepare(
    arms: Sequence[ReplayArm], t: Any, slowdown: Any, offsets: Any, fps: float
) -> tuple[list[_Motion], _Layout, FloatArray]:
    times = _check_times(t, arms)
    slow = _check_slowdown(slowdown)
    if not math.isfinite(fps) or fps <= 0.0:
        raise InvalidInput("fps", f"{fps!r}", "a finite frame rate > 0 [1/s]")
    tau, s = _frame_times(times, slow, fps)
    motions = [_sample_motion(arm, times, s) for arm in arms]
    return motions, _layout(arms, motions, offsets), tau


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


# --------------------------------------------------------------------------------------------------------------------
# Live server on the loopback address


def _run_loopback_server() -> None:
    """Entry point of the server subprocess: meshcat's ZMQ/WebSocket bridge, bound to 127.0.0.1 only.

    meshcat 0.3.2 binds its ZMQ socket to the ``host`` it is given but its web server to every interface
    (``app.listen(port)``); the application class below forces the loopback address. Ports are meshcat's: the
    first free one from 6000 (ZMQ) and 7000 (web). Prints ``zmq_url=`` and ``web_url=`` lines, then serves until
    SIGTERM/SIGINT or until its stdin closes (the parent died), so it never outlives the replay.
    """
    import tornado.web
    import tornado.websocket

    _import_meshcat()
    from meshcat.servers import zmqserver

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
            return super().listen(port, address=LOOPBACK, **kwargs)

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):  # type: ignore[misc]
        def make_app(self) -> tornado.web.Application:
            static = {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}
            return LoopbackApplication(
                [
                    (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache, static),
                    (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
                ]
            )

        def wait_for_websockets(self) -> None:
            # meshcat's version replies on the raw socket from a timer; ZMQStream then misses the next request
            # (edge-triggered events) and the client hangs on its next command. Reply through the stream instead.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

        def forward_to_websockets(self, frames: Sequence[bytes]) -> None:
            # meshcat's version raises when a browser has just closed its page, and the command then never gets
            # its ZMQ reply: the client would wait forever. Skip (and forget) closed connections instead.
            for websocket in list(self.websocket_pool):
                try:
                    websocket.write_message(frames[2], binary=True)
                except tornado.websocket.WebSocketClosedError:
                    self.websocket_pool.discard(websocket)

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- the bridge prints per message; nobody reads it any more
    loop = bridge.ioloop.asyncio_loop
    for signum in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(signum, bridge.ioloop.stop)

    def on_stdin() -> None:
        if not os.read(sys.stdin.fileno(), 4096):
            bridge.ioloop.stop()

    with contextlib.suppress(OSError, ValueError):  # stdin not a pipe (run by hand): no parent to watch
        loop.add_reader(sys.stdin.fileno(), on_stdin)
    bridge.run()
    bridge.zmq_socket.close(linger=0)


@dataclass
class _ServerProcess:
    """The meshcat server subprocess started by :func:`serve_live`."""

    proc: subprocess.Popen[bytes]
    zmq_url: str
    web_url: str
    log: Any = field(repr=False)

    @classmethod
    def start(cls) -> _ServerProcess:
        import loopkin

        env = dict(os.environ)
        src = str(Path(loopkin.__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
        log = tempfile.TemporaryFile()  # noqa: SIM115 -- the server's stderr, closed by stop(); a file never blocks it
        code = "from loopkin.output.replay import _run_loopback_server; _run_loopback_server()"
        proc = subprocess.Popen(
            [sys.executable, "-u", "-c", code],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            bufsize=0,  # unbuffered: select() on the pipe must see every line that readline() has not read
            stderr=log,
            env=env,
            start_new_session=True,  # a Ctrl-C in the terminal reaches us, and we stop the server ourselves
        )
        server = cls(proc, "", "", log)
        try:
            lines = server._read_urls()
        except BaseException:
            server.stop()
            raise
        server.zmq_url, server.web_url = lines["zmq_url"], lines["web_url"]
        return server

    def _read_urls(self) -> dict[str, str]:
        assert self.proc.stdout is not None
        found: dict[str, str] = {}
        deadline = time.monotonic() + _SERVER_TIMEOUT
        while len(found) < 2:
            remaining = deadline - time.monotonic()
            ready, _, _ = select.select([self.proc.stdout], [], [], max(0.0, remaining))
            line = self.proc.stdout.readline().decode("utf-8", "replace").strip() if ready else ""
            if "=" in line:
                key, value = line.split("=", 1)
                found[key] = value
            elif not ready or self.proc.poll() is not None:
                self.log.seek(0)
                detail = self.log.read().decode("utf-8", "replace").strip().splitlines()[-1:] or ["no output"]
                state = "did not start in time" if not ready else f"exited with status {self.proc.returncode}"
                raise ServerError(
                    f"zmq_url: the meshcat server {state} ({detail[0]}); give the zmq_url of a running one"
                )
        return found

    def stop(self) -> None:
        """Terminate the server and wait for it (kill it after 5 s); its ports are free when this returns."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            if stream is not None:
                stream.close()
        self.log.close()


def _ask_web_url(zmq_url: str) -> str:
    """Ask the server at ``zmq_url`` for its web URL, or raise :class:`ServerError` after a timeout."""
    import zmq

    socket: Any = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(_SERVER_TIMEOUT * 1000))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        return bytes(socket.recv()).decode("utf-8")
    except zmq.ZMQError as error:
        raise ServerError(
            f"zmq_url: no meshcat server answered at {zmq_url} ({error}); start one with meshcat-server or leave "
            "zmq_url out"
        ) from None
    finally:
        socket.close()


class _Stop(Exception):
    """Raised by the SIGINT/SIGTERM handler to leave :func:`serve_live` through its clean-up."""


@contextlib.contextmanager
def _signals_stop() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`_Stop` while inside.

    SIGINT is handled even where it was ignored (a process started in the background by a shell), so that Ctrl-C
    or ``kill -INT`` always stops the replay. Main thread only: Python delivers signals there alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise _Stop

    previous = {signum: signal.signal(signum, handler) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, action in previous.items():
            signal.signal(signum, action)


def serve_live(
    arms: Sequence[ReplayArm],
    t: Any,
    *,
    slowdown: float = 1.0,
    zmq_url: str | None = None,
    open_browser: bool = False,
    offsets: Any = None,
    wait_for_browser: bool = True,
    fps: float = DEFAULT_FPS,
) -> None:
    """Replay the arms live in meshcat, then keep the scene until Ctrl-C or SIGTERM.

    Without ``zmq_url`` a meshcat server is started on 127.0.0.1 only (see :func:`_run_loopback_server`); with it,
    the server at that ZMQ URL is used (and left running). Prints the web URL; with ``wait_for_browser`` the
    playback waits until a browser has the page open, on the server started here only: meshcat 0.3.2's own server
    stops answering after such a wait, so with ``zmq_url`` the replay starts at once. The motion is streamed at
    ``fps`` frames per second in real time, ``slowdown`` times slower; afterwards the scene also holds it as an
    animation that the page's "Animations → play" button replays. Ctrl-C or SIGTERM ends the call (it returns
    normally) after stopping the server it started, so no server process or port is left behind. Other parameters
    as :func:`write_replay_html`.
    """
    import zmq

    meshcat = _import_meshcat()
    motions, layout, tau = _prepare(arms, t, slowdown, offsets, fps)
    server: _ServerProcess | None = None
    window = None
    with _signals_stop():
        try:
            if zmq_url is None:
                server = _ServerProcess.start()
                zmq_url, web_url = server.zmq_url, server.web_url
            else:
                web_url = _ask_web_url(zmq_url)
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            window = vis.window
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(_SERVER_TIMEOUT * 1000))
            print(f"meshcat replay: open {web_url}  (Ctrl-C to stop)", flush=True)
            _build_scene(vis, arms, motions, layout)
            if open_browser:
                webbrowser.open(web_url, new=2)
            if wait_for_browser and server is not None:
                print("waiting for a browser to open the page ...", flush=True)
                _wait_for_browser(window, server)
            _stream(vis, motions, layout, tau)
            vis.set_animation(_animation(motions, layout, tau, fps), play=False)
            print(f"replayed {tau[-1]:.3f} s; the scene stays until Ctrl-C", flush=True)
            while True:  # keep the scene; notice a server that dies meanwhile
                time.sleep(_SERVER_POLL)
                _server_died(server)
        except (KeyboardInterrupt, _Stop):
            pass
        except zmq.ZMQError as error:
            raise ServerError(
                f"zmq_url: the meshcat server at {zmq_url} stopped answering ({error}); restart it or leave zmq_url out"
            ) from None
        finally:
            if window is not None:
                window.zmq_socket.close(linger=0)
            if server is not None:
                server.stop()


#: How often a waiting live replay looks whether its meshcat server is still alive [s].
_SERVER_POLL = 0.2


def _server_died(server: _ServerProcess | None) -> None:
    """Raise :class:`ServerError` when the server this replay started has exited."""
    if server is not None and server.proc.poll() is not None:
        raise ServerError(f"zmq_url: the meshcat server exited (status {server.proc.returncode}) while the replay "
                          "was running; start the replay again")  # fmt: skip


def _wait_for_browser(window: Any, server: _ServerProcess | None = None) -> None:
    """Block until the server has a browser connected (meshcat's ``wait``, without its receive timeout), looking
    every :data:`_SERVER_POLL` s whether the server started here is still alive."""
    import zmq

    socket = window.zmq_socket
    socket.send(b"wait")
    while not socket.poll(int(_SERVER_POLL * 1000), zmq.POLLIN):
        _server_died(server)
    socket.recv()


def _stream(vis: Any, motions: Sequence[_Motion], layout: _Layout, tau: FloatArray) -> None:
    """Send the key frames in real time (a late frame is skipped rather than sent behind time)."""
    start = time.monotonic()
    last = tau.size - 1
    for f in range(tau.size):
        delay = start + float(tau[f]) - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)
        elif f < last and start + float(tau[f + 1]) < time.monotonic():
            continue
        for motion, label in zip(motions, layout.labels, strict=True):
            _show_frame(vis, f"loopkin/{label}", motion, f)
