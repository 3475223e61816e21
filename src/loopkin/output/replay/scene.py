"""The meshcat scene: arms, pedestals, path, markers, tool sphere, camera, and the animation (meshcat imported
lazily, here only)."""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.output.replay.motion import (
    LOOP_MARKER_SHARE,
    MARKER_COLOURS,
    PATH_COLOUR,
    PEDESTAL_COLOUR,
    PEDESTAL_RADIUS,
    TOOL_COLOUR,
    TUBE_SHARE,
    ReplayArm,
    ReplayLayout,
    ReplayMotion,
    camera_views,
    check_slowdown,
    check_times,
    frame_times,
    lay_out,
    pedestal_height,
    sample_motion,
    tube_mesh,
)
from loopkin.output.replay.page import OVERLAY_NODE

# --------------------------------------------------------------------------------------------------------------------
# The meshcat scene


def import_meshcat() -> Any:
    """Import meshcat (only here, lazily), without the pyzmq deprecation warning its server module raises."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver  # the module that warns
    return meshcat


class SceneRecorder:
    """A stand-in for meshcat's ``ViewerWindow`` that keeps the scene instead of sending it to a server (the
    self-contained page, :mod:`loopkin.output.replay.html`, is written from it).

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


def overlay_settings(
    arms: Sequence[ReplayArm],
    layout: ReplayLayout,
    span: tuple[float, float],
    slowdown: float,
    view: str,
    at: float | None = None,
    *,
    seek: bool = True,
) -> dict[str, Any]:
    """The page overlay's views, labels, clock and pause time as msgpack-ready data (see :data:`.page.OVERLAY_JS`).

    ``span``: (t_0, t_N) [s]; ``view``: the preset shown first; ``at``: a trajectory time [s] to open paused at;
    ``seek``: the page's animation is the playback (the HTML file, and the live replay paused at ``at``), so ``at``
    and ``#t=`` move it; the live replay that streams moves the arms itself and publishes its time instead.
    """
    views = camera_views(arms, layout)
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
        "seek": seek,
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


def build_scene(
    vis: Any,
    arms: Sequence[ReplayArm],
    motions: Sequence[ReplayMotion],
    layout: ReplayLayout,
    overlay: dict[str, Any] | None = None,
) -> None:
    """Draw every arm at its first key frame, its path, markers and tool sphere, and frame the camera; last, give
    the page's overlay its settings (``overlay``, from :func:`overlay_settings`)."""
    import meshcat.geometry as mg
    from pinocchio.visualize import MeshcatVisualizer

    vis["loopkin"].delete()
    vis[OVERLAY_NODE].delete()  # sent again last: a server replays its scene tree in the order nodes were made
    loop_views = camera_views(arms, layout)[1:]
    for arm, motion, shift, label, loop_view in zip(
        arms, motions, layout.offsets, layout.labels, loop_views, strict=True
    ):
        node = f"loopkin/{label}"
        viz = MeshcatVisualizer(arm.model, collision_model=None, visual_model=arm.visual_model)
        with contextlib.redirect_stdout(io.StringIO()):
            viz.initViewer(viewer=vis)
            viz.loadViewerModel(rootNodeName=f"{node}/robot")
        vis[f"{node}/robot"].set_transform(_translation(shift) @ arm.base.homogeneous)
        base = np.asarray(arm.base.translation) + shift
        height = pedestal_height(base)
        if height > 0.0:  # a pedestal from the floor (world z = 0) to just under the base, so the arm does not float
            pedestal = mg.Cylinder(height, PEDESTAL_RADIUS)  # meshcat cylinders run along their y axis
            vis[f"{node}/pedestal"].set_object(pedestal, mg.MeshPhongMaterial(color=PEDESTAL_COLOUR))
            upright = _translation([base[0], base[1], height / 2])
            upright[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # y → z
            vis[f"{node}/pedestal"].set_transform(upright)
        show_frame(vis, node, motion, 0)
        vis[f"{node}/robot/tool"].set_object(mg.Sphere(0.8 * layout.radius), mg.MeshPhongMaterial(color=TOOL_COLOUR))
        line = mg.PointsGeometry(np.ascontiguousarray((arm.path + shift).T, dtype=np.float32))
        vis[f"{node}/path"].set_object(mg.Line(line, mg.LineBasicMaterial(color=PATH_COLOUR)))
        # Two tubes around the path, one thick enough for the scene view, one for this arm's loop view; the page
        # shows the one that fits the view (see page.py).
        for kind, reach in (("scene", layout.reach), ("loop", loop_view.reach)):
            vertices, faces = tube_mesh(arm.path + shift, TUBE_SHARE[kind] * reach)
            mesh = mg.TriangularMeshGeometry(vertices.astype(np.float32), faces.astype(np.uint32))
            vis[f"{node}/tube_{kind}"].set_object(mesh, mg.MeshBasicMaterial(color=PATH_COLOUR))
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
    if overlay is not None:
        vis[OVERLAY_NODE].set_property("loopkin_config", overlay)


def publish_time(vis: Any, t: float) -> None:
    """Tell the page's clock the trajectory time ``t`` [s] the arms are shown at (the live replay)."""
    vis[OVERLAY_NODE].set_property("loopkin_time", float(t))


def show_frame(vis: Any, node: str, motion: ReplayMotion, f: int) -> None:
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


def build_animation(motions: Sequence[ReplayMotion], layout: ReplayLayout, tau: FloatArray, fps: float) -> Any:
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


def prepare_scene(
    arms: Sequence[ReplayArm], t: Any, slowdown: Any, offsets: Any, fps: float
) -> tuple[list[ReplayMotion], ReplayLayout, FloatArray]:
    """What both replays show, checked: each arm's motion at the key frames, where everything goes, and the key
    frames' playback times ``tau`` (F,) [s] (``slowdown`` times slower than ``t``, at ``fps``)."""
    times = check_times(t, arms)
    slow = check_slowdown(slowdown)
    if not math.isfinite(fps) or fps <= 0.0:
        raise InvalidInput("fps", f"{fps!r}", "a finite frame rate > 0 [1/s]")
    tau, s = frame_times(times, slow, fps)
    motions = [sample_motion(arm, times, s) for arm in arms]
    return motions, lay_out(arms, motions, offsets), tau
