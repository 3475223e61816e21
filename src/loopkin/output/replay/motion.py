"""The replay's arms and their motion at the animation's key frames: pure numpy and Pinocchio, no meshcat.

:class:`ReplayArm` is what the replay shows of a solved arm; :func:`replay_arms` builds them from solutions."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, as_number, as_point, as_points, as_real_array
from loopkin.paths.plan import Plan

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
#: Colour of the sphere riding on the tool frame (pure cyan: apart in hue from the path, markers and sky).
TOOL_COLOUR = 0x00FFFF
#: Radii of the path tube, the markers and the tool sphere in a view, as shares of the view's reach (the radius of
#: the sphere it frames): the scene view's tube is ~1.5 px thick at 960 px, the loop view's ~5 px.
TUBE_SHARE = {"scene": 0.003, "loop": 0.006}
LOOP_MARKER_SHARE = 0.02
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
#: Direction from a loop's centre to the camera of its loop view: from below, in front, a little to the right (the
#: arms reach the tool from above, so from below no link hides the path).
_LOOP_DIRECTION = np.array([0.3, -0.6, -1.0])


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
class ReplayMotion:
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
class ReplayLayout:
    """Where everything goes: ``offsets`` (A, 3) per arm [m], scene ``centre`` (3,) [m], camera ``eye`` (3,)
    relative to the centre [m], marker ``radius`` [m], node ``labels`` per arm, scene ``reach`` [m] (radius of the
    sphere the scene view frames)."""

    offsets: FloatArray
    centre: FloatArray
    eye: FloatArray
    radius: float
    labels: tuple[str, ...]
    reach: float = 1.0


@dataclass(frozen=True)
class _View:
    """One camera preset, in the shifted world (scene centre at the origin): orbit ``target`` (3,) [m], camera
    ``eye`` (3,) [m] (absolute), the ``reach`` [m] it frames, and the arm it frames (None: the whole scene)."""

    name: str
    target: FloatArray
    eye: FloatArray
    reach: float
    arm: int | None


def camera_views(arms: Sequence[ReplayArm], layout: ReplayLayout) -> list[_View]:
    """The whole-scene view, then one view per arm framing its path and markers (``loop-<label>``): the camera looks
    from :data:`_LOOP_DIRECTION`, at the distance where the sphere holding path and markers (+10 %) just fits
    the vertical field of view."""
    views = [_View("scene", np.zeros(3), layout.eye.copy(), layout.reach, None)]
    direction = _LOOP_DIRECTION / np.linalg.norm(_LOOP_DIRECTION)
    for i, (arm, shift, label) in enumerate(zip(arms, layout.offsets, layout.labels, strict=True)):
        points = np.vstack([arm.path, *arm.markers.values()]) + shift - layout.centre
        target = 0.5 * (points.min(axis=0) + points.max(axis=0))
        reach = 1.1 * float(np.linalg.norm(points - target, axis=1).max())
        distance = reach / math.tan(math.radians(_CAMERA_FOV) / 2.0)
        views.append(_View(f"loop-{label}", target, target + distance * direction, reach, i))
    return views


def tube_mesh(path: FloatArray, radius: float, sides: int = 8, max_rings: int = 400) -> tuple[FloatArray, FloatArray]:
    """A closed-side tube of ``radius`` [m] around the polyline ``path`` (K, 3) [m]: vertices (R·sides, 3) [m] and
    triangles (2·(R−1)·sides, 3) (vertex indices). At most ``max_rings`` rings (evenly spaced path points); each
    ring is normal to the local tangent, its frame carried along by projection (no twist)."""
    keep = np.unique(np.linspace(0, path.shape[0] - 1, min(max_rings, path.shape[0])).round().astype(int))
    points = path[keep]
    steps = np.diff(points, axis=0)
    points = points[np.r_[True, np.linalg.norm(steps, axis=1) > 1e-12]]
    tangent = np.gradient(points, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normals = np.empty_like(points)
    seed = np.eye(3)[int(np.argmin(np.abs(tangent[0])))]
    n = seed - tangent[0] * (seed @ tangent[0])
    for k in range(points.shape[0]):  # carry the normal along: project the previous one on the new ring plane
        n = n - tangent[k] * (n @ tangent[k])
        n /= np.linalg.norm(n)
        normals[k] = n
    binormals = np.cross(tangent, normals)
    angle = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.cos(angle)[None, :, None] * normals[:, None] + np.sin(angle)[None, :, None] * binormals[:, None]
    vertices = (points[:, None] + radius * ring).reshape(-1, 3)
    r, j = np.meshgrid(np.arange(points.shape[0] - 1), np.arange(sides), indexing="ij")
    a, b = r * sides + j, r * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([b, d, c], -1).reshape(-1, 3)])
    return vertices, faces


def check_times(t: Any, arms: Sequence[ReplayArm]) -> FloatArray:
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


def check_slowdown(slowdown: Any) -> float:
    """``slowdown`` as a float > 0 (the playback's slow-down factor); else :class:`InvalidInput` naming it."""
    valid = "a finite slow-down factor > 0 (2 plays twice as slow)"
    value = as_number("slowdown", slowdown, "1")
    if value <= 0.0:
        raise InvalidInput("slowdown", f"{value!r}", valid)
    return value


def frame_times(t: FloatArray, slowdown: float, fps: float) -> tuple[FloatArray, FloatArray]:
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


def sample_motion(arm: ReplayArm, t: FloatArray, s: FloatArray) -> ReplayMotion:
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
    return ReplayMotion(names, oMg, scale, tool, joints)


def _world(arm: ReplayArm, points: FloatArray) -> FloatArray:
    """(…, 3) points in the arm's base frame -> world frame [m]."""
    R, p = np.asarray(arm.base.rotation), np.asarray(arm.base.translation)
    return np.asarray(points @ R.T + p)


def pedestal_height(base: FloatArray) -> float:
    """Height [m] of the pedestal drawn under a base at world ``base`` (3,) [m]: from the floor (world z = 0) to
    :data:`PEDESTAL_GAP` under it, so the arm does not float; 0 or less: none (a base on or below the floor)."""
    return float(base[2]) - PEDESTAL_GAP


def pedestal_foot(base: FloatArray, sides: int = 32) -> FloatArray:
    """(sides, 3) points [m] on the rim of the pedestal's foot under a base at world ``base`` (3,) [m] (the circle of
    :data:`PEDESTAL_RADIUS` on the floor; within 0.4 mm of every point of it at 32 sides); (0, 3) without one."""
    if pedestal_height(base) <= 0.0:
        return np.zeros((0, 3))
    angles = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    rim = PEDESTAL_RADIUS * np.stack([np.cos(angles), np.sin(angles), np.zeros(sides)], axis=1)
    return np.asarray(rim + np.array([float(base[0]), float(base[1]), 0.0]))


def _labels(arms: Sequence[ReplayArm]) -> tuple[str, ...]:
    """Unique meshcat node names, one per arm (meshcat paths split on '/')."""
    labels: list[str] = []
    for i, arm in enumerate(arms):
        label = re.sub(r"[^A-Za-z0-9_.-]+", "_", arm.name) or "arm"
        labels.append(label if label not in labels else f"{label}_{i}")
    return tuple(labels)


#: Degrees of the vertical half field of view kept free, and the margin [m] around each point for the links.
_FRAME_SPARE_DEG, _FRAME_MARGIN = 2.5, 0.08


def _framing_distance(points: FloatArray) -> float:
    """The camera distance [m] from the orbit centre, along :data:`_CAMERA_DIRECTION`, at which every one of
    ``points`` (P, 3) [m] (relative to the centre) lies inside the cone of half-angle fov/2 − :data:`_FRAME_SPARE_DEG`
    around the view axis (three.js's fov is vertical, so the cone is inside the frame of any window at least as wide
    as it is tall): for a point at depth d in front of the camera and distance r off the axis, r + margin ≤
    tan(half) d. Tighter than a bounding sphere, whose farthest points set the distance for all the others."""
    back = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)  # from the centre towards the eye
    along = points @ back  # depth = distance − along
    off_axis = np.linalg.norm(points - np.outer(along, back), axis=1)
    half = math.tan(math.radians(_CAMERA_FOV / 2.0 - _FRAME_SPARE_DEG))
    return float(((off_axis + _FRAME_MARGIN) / half + along).max())


def lay_out(arms: Sequence[ReplayArm], motions: Sequence[ReplayMotion], offsets: Any) -> ReplayLayout:
    """Place the arms side by side along world x (unless ``offsets`` (A, 3) [m] is given) and frame the camera."""
    clouds = [  # the base's origin too: the base's mesh stands on it, below the first joint
        np.vstack(
            [
                _world(arm, np.zeros((1, 3))),
                _world(arm, m.joints.reshape(-1, 3)),
                _world(arm, m.tool),
                arm.path,
                *arm.markers.values(),
            ]
        )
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
    # The pedestal under each base is part of the scene too: its foot on the floor, below the base's own mesh.
    feet = [pedestal_foot(np.asarray(arm.base.translation) + shift) for arm, shift in zip(arms, shifts, strict=True)]
    everything = np.vstack([*(cloud + shift for cloud, shift in zip(clouds, shifts, strict=True)), *feet])
    # Orbit (and zoom) about the middle of the paths, the part worth a closer look; see every arm from there.
    centre = np.mean(
        [0.5 * (arm.path.min(axis=0) + arm.path.max(axis=0)) + shift for arm, shift in zip(arms, shifts, strict=True)],
        axis=0,
    )
    reach = float(np.linalg.norm(everything - centre, axis=1).max()) + 0.15  # [m] margin for link thickness
    eye = _framing_distance(everything - centre) * _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    path_size = max(float(np.ptp(arm.path, axis=0).max()) for arm in arms)
    radius = float(np.clip(max(0.06 * path_size, 0.004 * reach), 0.002, 0.03))
    return ReplayLayout(shifts, centre, eye, radius, _labels(arms), reach)


def replay_arms(plan: Plan, solutions: Sequence[Any]) -> list[ReplayArm]:
    """The replay's view of solved arms (:class:`~loopkin.pipeline.ArmSolution`): model, visuals, base, q (N, nq),
    the planned path (N, 3) [m] and the plan's markers (``plan.markers``: name → (3,) [m])."""
    markers = plan.markers
    return [
        ReplayArm(
            name=s.arm.name,
            model=s.arm.model,
            visual_model=s.arm.visual_model,
            base=s.arm.base,
            q=s.motion.q,
            path=s.samples.position,
            markers=markers,
            tool_frame_id=s.arm.tool_frame_id,
        )
        for s in solutions
    ]
