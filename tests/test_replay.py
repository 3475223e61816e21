"""The meshcat replay: the self-contained HTML page, its rendering in headless Chromium, and the live server.

The arms are the registry's three, on their default bases, following the paper's path (Table 1) solved with the
analytic IK. The HTML tests decode the page's meshcat commands (base64 msgpack) and check them against Pinocchio.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from loopkin.errors import InvalidInput, OutputError, OutputExists
from loopkin.ik.analytic import solve_path
from loopkin.output import replay
from loopkin.output.replay import MARKER_NAMES, PATH_COLOUR, ReplayArm, write_replay_html
from loopkin.robots import ARM_NAMES, load_arm
from loopkin.trajectory import CartesianSamples, plan_loop

BROWSER_DIR = Path(__file__).resolve().parent
sys.path.insert(0, str(BROWSER_DIR))
import browser  # noqa: E402 -- the helper lives beside the tests, not in the package
from cli_run import spawn  # noqa: E402 -- the CLI runner beside the tests
from cli_run import start as start_cli  # noqa: E402
from paper_corner import CORNER, DELTA, VMAX, M  # noqa: E402 -- Table 1 of the paper
from processes import children as _children  # noqa: E402
from processes import gone as _gone  # noqa: E402
from processes import listening as _listening  # noqa: E402
from processes import port_free as _port_free  # noqa: E402

DT = 0.01  # [s] replay samples: 82 of them over the 0.81 s loop


@pytest.fixture(scope="module")
def samples_and_markers() -> tuple[CartesianSamples, dict[str, np.ndarray]]:
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    markers = {name: np.asarray(getattr(plan.geometry, name), dtype=float) for name in MARKER_NAMES}
    return plan.sample_uniform(DT), markers


@pytest.fixture(scope="module")
def replay_arms(samples_and_markers: tuple[CartesianSamples, dict[str, np.ndarray]]) -> dict[str, ReplayArm]:
    """Each arm following the paper's path (analytic IK, default branch). Loaded once for the module."""
    samples, markers = samples_and_markers
    out = {}
    for name in ARM_NAMES:
        arm = load_arm(name)
        q = solve_path(arm, samples.position, samples.t)
        out[name] = ReplayArm(
            name, arm.model, arm.visual_model, arm.base, q, samples.position, markers, arm.tool_frame_id
        )
    return out


def decode_commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands the page replays, decoded, in order."""
    encoded = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, flags=re.MULTILINE)
    return [umsgpack.unpackb(base64.b64decode(item)) for item in encoded]


def by_path(commands: list[dict[str, Any]], kind: str) -> dict[str, dict[str, Any]]:
    return {c["path"]: c for c in commands if c["type"] == kind}


def overlay_config(commands: list[dict[str, Any]]) -> dict[str, Any]:
    """The page overlay's settings, as the scene gives them (the one ``loopkin_config`` property)."""
    (config,) = [c["value"] for c in commands if c["type"] == "set_property" and c["property"] == "loopkin_config"]
    return dict(config)


def matrix(command: dict[str, Any]) -> np.ndarray:
    """A set_transform's 4×4 matrix (meshcat sends it column-major)."""
    return np.array(command["matrix"], dtype=float).reshape(4, 4).T


def tool_world(arm: ReplayArm, q: np.ndarray) -> np.ndarray:
    """(N, 3) tool positions in the world frame [m] by Pinocchio FK."""
    data = arm.model.createData()
    out = np.empty((len(q), 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(arm.model, data, qk)
        out[k] = arm.base.act(data.oMf[arm.tool_frame_id].translation)
    return out


def distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """(P,) distance [m] of each of ``points`` (P, 3) to the polyline through ``line`` (K, 3)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    u = np.clip(np.einsum("pkj,kj->pk", points[:, None, :] - a[None], ab) / np.einsum("kj,kj->k", ab, ab), 0.0, 1.0)
    nearest = a[None] + u[..., None] * ab[None]
    return np.asarray(np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1))


# --------------------------------------------------------------------------------------------------------------------
# The HTML file


def test_page_is_self_contained_and_animates(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    arm = replay_arms["anthropomorphic"]
    t = np.arange(arm.q.shape[0]) * DT
    out = write_replay_html([arm], t, tmp_path / "replay.html", slowdown=2.0)
    html = out.read_text(encoding="utf-8")

    assert re.search(r"<script[^>]*\bsrc\s*=", html, flags=re.IGNORECASE) is None, "no external script"
    assert re.search(r"""\b(?:src|href)\s*=\s*["']?(?:https?:)?//""", html, flags=re.IGNORECASE) is None
    assert "MeshCat.Viewer" in html and "THREE" in html and len(html) > 500_000, "three.js/meshcat inlined"

    commands = decode_commands(html)
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1 and commands[-1] is animations[0], "one animation, sent after the scene"
    assert animations[0]["options"]["play"] is True, "the page plays on load"
    clips = {a["path"]: a["clip"] for a in animations[0]["animations"]}
    root = "/meshcat/loopkin/anthropomorphic/robot"
    expected = {f"{root}/visuals/{g.name}" for g in arm.visual_model.geometryObjects} | {f"{root}/tool"}
    assert set(clips) == expected
    objects = by_path(commands, "set_object")
    assert expected <= set(objects), "every animated node has its geometry"
    for name in MARKER_NAMES:
        assert f"/meshcat/loopkin/anthropomorphic/markers/{name}" in objects
    line = objects["/meshcat/loopkin/anthropomorphic/path"]["object"]
    assert line["object"]["type"] == "Line"
    assert line["materials"][0]["color"] == PATH_COLOUR

    # slowdown = 2: playback lasts twice the trajectory, key frames at 30 per second of playback (last key = end).
    tool = clips[f"{root}/tool"]
    keys = [k["time"] for k in tool["tracks"][0]["keys"]]
    fps = tool["fps"]
    assert keys[-1] / fps == pytest.approx(2.0 * t[-1], abs=1e-9)
    assert len(keys) == math.floor(2.0 * t[-1] * fps) + 2
    assert np.all(np.diff(keys) > 0.0)


def test_tool_sphere_rides_on_the_path(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    """The animated tool sphere, placed by the robot node's transform, stays on the planned path."""
    arm = replay_arms["scara"]
    t = np.arange(arm.q.shape[0]) * DT
    html = replay.replay_html([arm], t, slowdown=1.0)
    commands = decode_commands(html)
    # Under /meshcat (shifted as a whole by -centre) the robot node holds offset · world_from_base, offset 0 here.
    robot = matrix(by_path(commands, "set_transform")["/meshcat/loopkin/scara/robot"])
    np.testing.assert_allclose(robot, arm.base.homogeneous, atol=1e-12)
    clip = {a["path"]: a["clip"] for a in commands[-1]["animations"]}["/meshcat/loopkin/scara/robot/tool"]
    positions = np.array([k["value"] for k in clip["tracks"][0]["keys"]])
    in_world = positions @ robot[:3, :3].T + robot[:3, 3]
    distance = distance_to_polyline(in_world, arm.path)
    # 0.3 mm: key frames fall between the 10 ms samples; joint-space interpolation there leaves the path by the
    # chord error, about (2.5 mm)² / (8 R) ≈ 0.09 mm on the arc of radius R = 8.9 mm.
    assert distance.max() < 3e-4
    np.testing.assert_allclose(in_world[[0, -1]], tool_world(arm, arm.q[[0, -1]]), atol=1e-9)


def test_camera_frames_arm_and_path(replay_arms: dict[str, ReplayArm]) -> None:
    """Every joint origin along the motion and every path point lies inside the camera's vertical field of view."""
    arm = replay_arms["anthropomorphic"]
    t = np.arange(arm.q.shape[0]) * DT
    commands = decode_commands(replay.replay_html([arm], t))
    centre = -matrix(by_path(commands, "set_transform")["/meshcat"])[:3, 3]
    np.testing.assert_allclose(matrix(by_path(commands, "set_transform")["/Grid"])[:3, 3], -centre)
    local = np.array(by_path(commands, "set_property")["/Cameras/default/rotated/<object>"]["value"])
    eye = np.array([local[0], -local[2], local[1]])  # the 'rotated' node is Rx(+90°): world = Rx · local
    data = arm.model.createData()
    points = [arm.path]
    for q in arm.q[::10]:
        pin.forwardKinematics(arm.model, data, q)
        points.append(np.array([arm.base.act(m.translation) for m in data.oMi]))
    scene = np.vstack(points) - centre  # the camera orbits the scene origin, where the centre now sits
    rays = scene - eye
    cos = rays @ (-eye) / (np.linalg.norm(rays, axis=1) * np.linalg.norm(eye))
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))  # [deg] off the camera's axis
    assert angle.max() < 37.5 - 2.0, "inside the 75° field of view, 2° to spare"
    path_middle = 0.5 * (arm.path.min(axis=0) + arm.path.max(axis=0))
    np.testing.assert_allclose(centre, path_middle, atol=1e-12)


def test_several_arms_stand_side_by_side(replay_arms: dict[str, ReplayArm]) -> None:
    arms = [replay_arms[name] for name in ARM_NAMES]
    t = np.arange(arms[0].q.shape[0]) * DT
    commands = decode_commands(replay.replay_html(arms, t))
    transforms, objects = by_path(commands, "set_transform"), by_path(commands, "set_object")
    offsets = []
    for arm in arms:
        robot = matrix(transforms[f"/meshcat/loopkin/{arm.name}/robot"])
        offset = robot[:3, 3] - np.asarray(arm.base.translation)
        np.testing.assert_allclose(robot[:3, :3], arm.base.rotation, atol=1e-12)
        assert offset[1] == 0.0 and offset[2] == 0.0, "side by side along world x"
        line = objects[f"/meshcat/loopkin/{arm.name}/path"]["object"]["geometries"][0]["data"]["attributes"]
        vertices = np.frombuffer(line["position"]["array"].data, dtype=np.float32).reshape(-1, 3)
        np.testing.assert_allclose(vertices, arm.path + offset, atol=1e-6)  # float32 in the page
        marker = matrix(transforms[f"/meshcat/loopkin/{arm.name}/markers/M"])[:3, 3]
        np.testing.assert_allclose(marker, np.asarray(M) + offset, atol=1e-12)
        offsets.append(offset[0])
    assert np.all(np.diff(offsets) >= replay.DEFAULT_SPACING - 0.3 - 1e-9)
    custom = decode_commands(replay.replay_html(arms[:2], t, offsets=[[0, 0, 0], [0, 2.0, 0]]))
    second = matrix(by_path(custom, "set_transform")[f"/meshcat/loopkin/{arms[1].name}/robot"])
    np.testing.assert_allclose(second[:3, 3], np.asarray(arms[1].base.translation) + np.array([0, 2.0, 0]), atol=1e-12)


def test_existing_file_is_kept(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    arm = replay_arms["cartesian"]
    t = np.arange(arm.q.shape[0]) * DT
    out = tmp_path / "replay.html"
    out.write_text("mine", encoding="utf-8")
    with pytest.raises(OutputExists) as raised:
        write_replay_html([arm], t, out)
    assert raised.value.parameter == "html" and raised.value.path == str(out)
    assert "already exists" in str(raised.value) and "--" not in str(raised.value)  # the CLI adds its option
    assert out.read_text(encoding="utf-8") == "mine"
    write_replay_html([arm], t, out, overwrite=True)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"], "no temporary file left"


def test_file_appearing_meanwhile_is_kept(
    tmp_path: Path, replay_arms: dict[str, ReplayArm], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A file created after atomic_write's own existence check, while the page is being written, is not replaced:
    the final move is a hard link, which fails on an existing name."""
    from loopkin.output import files

    arm = replay_arms["cartesian"]
    t = np.arange(arm.q.shape[0]) * DT
    out = tmp_path / "replay.html"
    moves: list[Path] = []
    real_move = files._move_no_clobber

    def racing(path: Path, text: str, *, parameter: str, overwrite: bool) -> Path:
        def write(handle: Any) -> None:
            path.write_text("theirs", encoding="utf-8")  # another program, after the check, before the move
            handle.write(text)

        return files.atomic_write(path, write, parameter=parameter, overwrite=overwrite)

    def spy(tmp: Path, path: Path, parameter: str) -> None:
        moves.append(path)
        real_move(tmp, path, parameter)

    monkeypatch.setattr(replay.html, "atomic_write_text", racing)
    monkeypatch.setattr(files, "_move_no_clobber", spy)
    with pytest.raises(OutputExists):
        write_replay_html([arm], t, out)
    assert moves == [out]  # the refusal came from the move itself, not from the check before writing
    assert out.read_text(encoding="utf-8") == "theirs"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]


@pytest.mark.parametrize("overwrite", [False, True])
def test_failed_write_leaves_nothing_behind(
    tmp_path: Path, replay_arms: dict[str, ReplayArm], monkeypatch: pytest.MonkeyPatch, overwrite: bool
) -> None:
    arm = replay_arms["cartesian"]
    t = np.arange(arm.q.shape[0]) * DT
    out = tmp_path / "replay.html"
    if overwrite:
        out.write_text("old", encoding="utf-8")

    def fail(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    monkeypatch.setattr(os, "link", fail)
    with pytest.raises(OutputError, match="No space"):
        write_replay_html([arm], t, out, overwrite=overwrite)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["replay.html"] if overwrite else [])
    if overwrite:
        assert out.read_text(encoding="utf-8") == "old"


def test_bad_inputs_are_named(replay_arms: dict[str, ReplayArm]) -> None:
    arm = replay_arms["cartesian"]
    t = np.arange(arm.q.shape[0]) * DT
    cases: list[tuple[str, Callable[[], object]]] = [
        ("t", lambda: replay.replay_html([arm], t[::-1])),
        ("t", lambda: replay.replay_html([arm], t[:-1])),
        ("slowdown", lambda: replay.replay_html([arm], t, slowdown=0.0)),
        ("slowdown", lambda: replay.replay_html([arm], t, slowdown=1e6)),
        ("offsets", lambda: replay.replay_html([arm], t, offsets=[[0, 0]])),
        ("arms", lambda: replay.replay_html([], t)),
        ("q", lambda: ReplayArm("x", arm.model, arm.visual_model, arm.base, arm.q[:, :2], arm.path, {}, 0)),
        ("markers", lambda: ReplayArm("x", arm.model, arm.visual_model, arm.base, arm.q, arm.path, {"a/b": M}, 0)),
    ]
    for parameter, call in cases:
        with pytest.raises(InvalidInput) as raised:
            call()
        assert parameter in str(raised.value.parameter), (parameter, raised.value)


# --------------------------------------------------------------------------------------------------------------------
# Rendering in headless Chromium

GREEN = np.array([0.0, 1.0, 0.0, 1.0])  # the arm is painted pure green for the pixel count


@pytest.mark.browser
def test_page_renders_and_moves_in_chromium(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    """Two screenshots at different moments of the page's own playback (paused there when its clock shows a time
    early on, then one later on, t_N / 4 or more apart): arm and path drawn, the arm moved, no JavaScript error."""
    browser.require_chromium()
    arm = replay_arms["anthropomorphic"]
    painted = pin.GeometryModel(arm.visual_model)
    for geometry in painted.geometryObjects:
        geometry.meshColor = GREEN
    green = ReplayArm(arm.name, arm.model, painted, arm.base, arm.q, arm.path, arm.markers, arm.tool_frame_id)
    t = np.arange(arm.q.shape[0]) * DT
    page = write_replay_html([green], t, tmp_path / "replay.html", slowdown=2.0)  # 1.63 s of playback
    broken = tmp_path / "broken.html"
    broken.write_text("<html><head></head><body><script>console.error('bad'); null.x;</script></body></html>")

    (control,) = browser.screenshots([(broken, tmp_path / "x.png", 100)])
    assert len(control.errors) >= 2, f"the error hook must see console.error and the TypeError: {control.console}"
    with browser.DevTools(broken.resolve().as_uri()) as tab:
        # Chromium's first document is about:blank, already 'complete': wait for the broken page itself.
        loaded = f"location.href === {json.dumps(broken.resolve().as_uri())} && document.readyState === 'complete'"
        tab.wait_for(loaded, 60.0, "the broken page to load")
        assert len(tab.errors) >= 2, f"DevTools must report console.error and the TypeError: {tab.errors}"

    early, late = tmp_path / "early.png", tmp_path / "late.png"
    moments = [(early, 0.05 * t[-1], 0.3 * t[-1]), (late, 0.55 * t[-1], 0.85 * t[-1])]  # [s] of the trajectory
    times, errors = browser.shots_while_playing(page, moments)
    assert errors == [], f"JavaScript errors in {page}: {errors}"
    print(f"paused at t = {times} s")
    images = []
    for png in (early, late):
        rgb = browser.load_rgb(png)
        robot = browser.hue_mask(rgb, hue=120.0, width=10.0, min_saturation=0.85, min_value=0.15).sum()
        path = browser.hue_mask(rgb, hue=300.0, width=15.0, min_saturation=0.5, min_value=0.5).sum()
        # ≥ 5000 px of arm (it covers ~10⁵ at 1280×960; meshcat's green y axis adds ~300); ≥ 5 px of the 6 cm loop
        # (≈ 25 px, part of it hidden behind the tool).
        assert robot > 5000, f"arm not drawn in {png}: {robot} green pixels"
        assert path >= 5, f"path not drawn in {png}: {path} magenta pixels"
        images.append(rgb.astype(int))
    changed = (np.abs(images[0] - images[1]).sum(axis=-1) > 30).sum()
    assert changed > 200, f"the arm did not move between {early} and {late}: {changed} pixels changed"


CYAN_TOOL = dict(hue=180.0, width=12.0, min_saturation=0.8, min_value=0.6)  # TOOL_COLOUR 0x00FFFF
MAGENTA_PATH = dict(hue=300.0, width=15.0, min_saturation=0.5, min_value=0.5)  # PATH_COLOUR 0xFF00FF


def path_and_tool_in_loop_view(png: Path) -> tuple[float, np.ndarray]:
    """In the loop-view screenshot ``png``: the path's pixel bounding box spans ≥ 25 % of the frame width, and the
    tool sphere is seen (≥ 30 cyan pixels; it is drawn over the markers and links) on the path (its centre ≤ 25 px
    from a path pixel). Returns the path's share of the width and the tool's centre (row, column) [px]."""
    rgb = browser.load_rgb(png)
    path = browser.hue_mask(rgb, **MAGENTA_PATH)
    columns = np.flatnonzero(path.any(axis=0))
    assert columns.size, f"no path pixel in {png}"
    share = (columns[-1] - columns[0] + 1) / rgb.shape[1]
    assert share >= 0.25, f"the path spans {share:.0%} of the frame width in {png}, not ≥ 25 %"
    tool = browser.hue_mask(rgb, **CYAN_TOOL)
    assert tool.sum() >= 30, f"tool sphere not seen in {png}: {tool.sum()} cyan pixels"
    centre = np.argwhere(tool).mean(axis=0)  # (row, column) [px]
    gap = np.linalg.norm(np.argwhere(path) - centre, axis=1).min()
    assert gap <= 25.0, f"the tool sphere is {gap:.0f} px from the path in {png}"
    print(f"{png.name}: path bbox {share:.1%} of the width, tool at {centre.round(1)}, {gap:.1f} px off")
    return float(share), centre


@pytest.mark.browser
def test_loop_view_frames_the_path_and_the_tool_moves_along_it(
    tmp_path: Path, replay_arms: dict[str, ReplayArm]
) -> None:
    """The SCARA's loop view (the arm whose quill hid the loop), paused at two trajectory times (``at=``, one on the
    straight B→M, one on the loop): the path's pixel bounding box spans ≥ 25 % of the frame width, the tool sphere is
    seen (≥ 30 cyan pixels, it is drawn over the markers and links) on the path (its centre ≤ 25 px from a path pixel)
    and moves ≥ 40 px between the two; the clock reads the paused time to the millisecond. Also: an unknown view and a
    time outside the trajectory are refused, and the page offers every preset."""
    browser.require_chromium()
    arms = [replay_arms[name] for name in ARM_NAMES]
    t = np.arange(arms[0].q.shape[0]) * DT
    with pytest.raises(InvalidInput, match="view"):
        replay.replay_html(arms, t, view="loop-nobody")
    with pytest.raises(InvalidInput, match="at"):
        replay.replay_html(arms, t, at=t[-1] + 0.1)
    times = (0.2 * t[-1], 0.6 * t[-1])  # [s] on B→M, and on the loop (between T1 and T2 for this plan)
    pages = [
        write_replay_html(arms, t, tmp_path / f"loop-{i}.html", slowdown=2.0, view="loop-scara", at=at)
        for i, at in enumerate(times)
    ]
    config = overlay_config(decode_commands(pages[0].read_text(encoding="utf-8")))
    assert [v["name"] for v in config["views"]] == ["scene", *(f"loop-{name}" for name in ARM_NAMES)]
    assert config["default_view"] == "loop-scara" and config["at"] == times[0] and config["seek"] is True
    for page, at in zip(pages, times, strict=True):
        dom = browser.dump_dom(page, 1500)
        clock = re.search(r'id="loopkin-time">([^<]*)<', dom)
        assert clock is not None, "no clock in the rendered page"
        assert clock[1] == f"t = {at:.3f} s (paused)", f"clock reads {clock[1]!r} at {at} s"
    shots = browser.screenshots([(page, tmp_path / f"at-{i}.png", 1500) for i, page in enumerate(pages)])
    centres = []
    for shot in shots:
        assert shot.errors == (), f"JavaScript errors in {shot.png}: {shot.errors}"
        centres.append(path_and_tool_in_loop_view(shot.png)[1])
    moved = float(np.linalg.norm(centres[1] - centres[0]))
    print(f"tool moved {moved:.1f} px")
    assert moved >= 40.0, f"the tool sphere moved {moved:.0f} px between {shots[0].png} and {shots[1].png}, not ≥ 40"


@pytest.mark.browser
def test_every_arms_loop_view_shows_its_loop(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    """The other two arms' loop views (the SCARA's is tested above), paused on the loop: the path is seen across
    ≥ 25 % of the width with the tool on it, although their links come between the camera and the loop (they are
    drawn over them)."""
    browser.require_chromium()
    arms = [replay_arms[name] for name in ARM_NAMES]
    t = np.arange(arms[0].q.shape[0]) * DT
    names = [name for name in ARM_NAMES if name != "scara"]
    pages = [
        write_replay_html(arms, t, tmp_path / f"{name}.html", view=f"loop-{name}", at=0.6 * t[-1]) for name in names
    ]
    shots = browser.screenshots([(page, page.with_suffix(".png"), 1500) for page in pages])
    for shot in shots:
        assert shot.errors == (), f"JavaScript errors in {shot.png}: {shot.errors}"
        path_and_tool_in_loop_view(shot.png)


@pytest.mark.browser
def test_tool_sphere_is_seen_at_the_end_inside_the_e_marker(tmp_path: Path, replay_arms: dict[str, ReplayArm]) -> None:
    """Paused at t_N, the tool sits inside the (larger) E marker; it is drawn over it, so ≥ 30 cyan pixels show."""
    browser.require_chromium()
    arms = [replay_arms[name] for name in ARM_NAMES]
    t = np.arange(arms[0].q.shape[0]) * DT
    page = write_replay_html(arms, t, tmp_path / "end.html", view="loop-scara", at=float(t[-1]))
    (shot,) = browser.screenshots([(page, tmp_path / "end.png", 1500)])
    assert shot.errors == (), f"JavaScript errors in {shot.png}: {shot.errors}"
    tool = browser.hue_mask(browser.load_rgb(shot.png), **CYAN_TOOL)
    assert tool.sum() >= 30, f"tool sphere not seen at the end in {shot.png}: {tool.sum()} cyan pixels"


# --------------------------------------------------------------------------------------------------------------------
# The live server

_LIVE_SCRIPT = """
import sys

import numpy as np
from loopkin.output.replay import ReplayArm, serve_live
from loopkin.robots import load_arm

arm = load_arm("cartesian")
t = np.linspace(0.0, 0.5, 11)
q = np.linspace([0.2, -0.1, -0.1], [0.3, 0.1, 0.1], 11)
path = np.linspace([0.5, 0.5, 1.0], [0.55, 0.55, 1.0], 11)
replay = ReplayArm("cartesian", arm.model, arm.visual_model, arm.base, q, path, {}, arm.tool_frame_id)
serve_live([replay], t, wait_for_browser=False, zmq_url=sys.argv[1] if len(sys.argv) > 1 else None)
print("serve_live returned", flush=True)
"""


def _start_live(tmp_path: Path, *args: str) -> tuple[subprocess.Popen[str], str]:
    """Run :data:`_LIVE_SCRIPT`; return the process and its output up to the end of the playback."""
    script = tmp_path / "live.py"
    script.write_text(textwrap.dedent(_LIVE_SCRIPT), encoding="utf-8")
    proc = subprocess.Popen(
        [sys.executable, "-u", str(script), *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    lines = []
    assert proc.stdout is not None
    for line in proc.stdout:
        lines.append(line)
        if line.startswith("replayed"):
            break
    return proc, "".join(lines)


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc to list listening sockets")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL], ids=["TERM", "INT", "KILL"])
def test_live_server_is_loopback_only_and_stops(tmp_path: Path, signum: int) -> None:
    proc, output = _start_live(tmp_path)
    try:
        assert "replayed" in output, output
        web_url = re.search(r"open (http://\S+)", output)
        assert web_url, output
        assert web_url[1].startswith("http://127.0.0.1:")
        (server,) = _children(proc.pid)
        sockets = _listening(server)
        assert len(sockets) == 2, sockets  # ZMQ and web
        assert all(address == "127.0.0.1" for address, _ in sockets), f"listens beyond loopback: {sockets}"
        web_port = int(web_url[1].split(":")[2].split("/")[0])
        assert web_port in {port for _, port in sockets}
        with urllib.request.urlopen(web_url[1], timeout=10) as response:  # our own loopback URL
            assert b"MeshCat" in response.read() and response.status == 200

        os.kill(proc.pid, signum)
        proc.wait(timeout=15)
        assert proc.stdout is not None
        rest = proc.stdout.read()
        if signum == signal.SIGKILL:
            assert proc.returncode == -signal.SIGKILL
        else:
            assert proc.returncode == 0 and "serve_live returned" in rest, rest
        # After SIGKILL the server notices its stdin closing and stops by itself.
        assert _gone(server, timeout=10.0), f"server {server} outlived the replay"
        assert all(_port_free(port) for _, port in sockets), f"ports still taken: {sockets}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_live_replay_on_a_running_server_leaves_it_running(tmp_path: Path) -> None:
    server = replay.ServerProcess.start()
    try:
        proc, output = _start_live(tmp_path, server.zmq_url)
        try:
            assert f"open {server.web_url}" in output and "replayed" in output, output
            assert _children(proc.pid) == [], "no server of its own"
            proc.send_signal(signal.SIGTERM)
            assert proc.wait(timeout=15) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert server.proc.poll() is None, "the server it was given is still running"
        assert replay.ask_web_url(server.zmq_url) == server.web_url, "and still answering"
    finally:
        server.stop()
    assert server.proc.returncode == 0


def _hold_meshcat_ports() -> list[socket.socket]:
    """Listen on meshcat's default ports 6000 (ZMQ) and 7000 (web) on loopback where they are free, so that a server
    that still took them would fail to start."""
    held = []
    for port in (6000, 7000):
        probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            probe.bind(("127.0.0.1", port))
            probe.listen()
            held.append(probe)
        except OSError:  # taken already: by another program, which serves the purpose as well
            probe.close()
    return held


def _clock_seconds(text: str) -> float:
    """The time the page's clock shows, from its text ``t = 0.123 s``."""
    match = re.fullmatch(r"t = (\d+\.\d{3}) s", text)
    assert match, f"the clock reads {text!r}"
    return float(match[1])


#: The labels the page shows inside its 1280×960 frame: text → the (x, y) [px] they are placed at.
_LABELS = """Object.fromEntries([...document.querySelectorAll('.loopkin-label')]
  .filter((e) => e.style.display === 'block')
  .map((e) => [e.textContent, [parseFloat(e.style.left), parseFloat(e.style.top)]])
  .filter(([text, [x, y]]) => x >= 0 && x <= 1280 && y >= 0 && y <= 960))"""
#: Hues [deg] of the markers' colours (MARKER_COLOURS) that stand apart from the sky, the arms, the path and the tool.
MARKER_HUES = {"B": 345.4, "M": 52.2, "T1": 127.5, "T2": 24.8}
_CLOCK = browser.CLOCK  # '' while the page loads


@pytest.mark.browser
@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc to list listening sockets")
def test_live_page_shows_the_loop_view_labels_and_clock(tmp_path: Path) -> None:
    """``loopkin replay --arm all --view loop-scara`` (the real CLI and its own server, meshcat's ports 6000/7000
    held by the test) opened in headless Chromium, driven over the DevTools pipe while the replay streams at
    slowdown 12: in the SCARA's loop view, at two moments of the stream, the path's pixel bounding box spans ≥ 25 % of
    the frame width and the tool sphere (≥ 30 cyan pixels) is on the path (centre ≤ 25 px from a path pixel) and
    moves ≥ 40 px; the clock shows a time inside the trajectory that grows, t_N once the stream has ended, and the
    time of meshcat's animation once that is played and moved; the
    labels B, M, E, T1, T2, O1 and the arm's name are shown inside the frame; the scene button brings the whole-scene
    view (path still drawn, smaller). The server listens on 127.0.0.1 only and stops with the replay."""
    browser.require_chromium()
    t_end = plan_loop(*CORNER, vmax=VMAX, delta=DELTA).sample_uniform(DT).t[-1]  # the CLI's default plan at --dt
    held = _hold_meshcat_ports()
    command = ["replay", "--arm", "all", "--dt", str(DT), "--view", "loop-scara", "--slowdown", "12"]
    proc = start_cli(*command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert proc.stdout is not None
        output = []
        for line in proc.stdout:
            output.append(line)
            if line.startswith("waiting for a browser"):
                break
        else:
            raise AssertionError(("".join(output), proc.communicate(timeout=30)))
        url = re.search(r"open (http://127\.0\.0\.1:\d+/static/)", "".join(output))
        assert url, output
        (server,) = _children(proc.pid)
        sockets = _listening(server)
        assert len(sockets) == 2 and all(address == "127.0.0.1" for address, _ in sockets), sockets
        assert not {port for _, port in sockets} & {6000, 7000}, f"meshcat's fixed ports: {sockets}"
        for probe in held:
            probe.close()

        with browser.DevTools(url[1]) as page:
            # The replay streams once the page is connected (9.8 s at slowdown 12). A screenshot in software WebGL
            # takes a while (the clock moved by 0.2–0.7 s of trajectory, 1.7–5.5 s of playback, during one at load
            # average 5–10), so the shots are taken when the clock has passed 0.1·t_N, then 0.25·t_N after the first
            # one ended (or at the end).
            centres, seen, widths = [], [], []
            start = 0.1 * t_end
            for i in range(2):
                page.wait_for(f"Number(({_CLOCK}).split(' ')[2]) >= {min(start, t_end)}", 60.0, f"t ≥ {start} s")
                before = _clock_seconds(str(page.evaluate(_CLOCK)))
                shot = page.screenshot(tmp_path / f"live-{i}.png")
                after = _clock_seconds(str(page.evaluate(_CLOCK)))
                assert 0.0 < before <= after <= round(t_end, 3), (before, after, t_end)  # the clock shows ms
                seen.append(before)
                start = after + 0.25 * t_end
                print(f"{shot.name} at t = {before:.3f}..{after:.3f} s")
                width, centre = path_and_tool_in_loop_view(shot)
                centres.append(centre)
                widths.append(width)
            moved = float(np.linalg.norm(centres[1] - centres[0]))
            print(f"tool moved {moved:.1f} px")
            assert moved >= 40.0, f"the tool sphere moved {moved:.0f} px between the two shots, not ≥ 40"
            assert seen[1] > seen[0]

            final = f"t = {t_end:.3f} s"
            page.wait_for(f"{_CLOCK} === {final!r}", 60.0, "the clock to show t_N after the stream")
            buttons = page.evaluate(
                "[...document.querySelectorAll('#loopkin-views button')].map((b) => [b.dataset.view, b.className])"
            )
            assert buttons == [["scene", ""], *([f"loop-{n}", "on" if n == "scara" else ""] for n in ARM_NAMES)]
            labels = page.evaluate(_LABELS)
            assert isinstance(labels, dict) and set(MARKER_NAMES) <= set(labels), f"labels in the loop view: {labels}"
            # meshcat's own animation, sent after the stream (it may arrive after the last time): once played and
            # moved, the clock follows it
            page.wait_for("viewer.animator.actions.length > 0", 60.0, "the animation sent after the stream")
            # the overlay notes a new animation in its next frame and follows only later changes of its time: moved
            # before that frame (this script runs within milliseconds of the animation's arrival), the clock would
            # never follow it
            page.frames()
            page.evaluate("viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek(0.3 * 12); true")
            page.wait_for(f"{_CLOCK} === 't = 0.300 s (paused)'", 60.0, "the clock to follow the animation")
            page.evaluate("viewer.animator.seek(viewer.animator.duration); true")  # back to t_N, as the stream ended
            page.wait_for(f"{_CLOCK} === {final + ' (paused)'!r}", 60.0, "the clock to follow the animation")
            rgb = browser.load_rgb(page.screenshot(tmp_path / "live-end.png"))
            for name, hue in MARKER_HUES.items():  # each label at its marker (E is under the tool at t_N)
                blob = browser.hue_mask(rgb, hue=hue, width=10.0, min_saturation=0.6, min_value=0.3)
                assert blob.sum() >= 10, f"marker {name} not seen in live-end.png: {blob.sum()} pixels"
                off = np.linalg.norm(np.argwhere(blob).mean(axis=0)[::-1] - labels[name])  # (x, y) [px]
                print(f"label {name}: {off:.1f} px from its marker's centre ({blob.sum()} px)")
                assert off <= 15.0, f"label {name} is {off:.0f} px from its marker"

            page.evaluate("document.querySelector('#loopkin-views button[data-view=scene]').click()")
            page.wait_for("document.querySelector('button.on').dataset.view === 'scene'", 60.0, "the scene view")
            page.frames()  # labels placed from the new camera (meshcat renders it, then the overlay projects)
            labels = page.evaluate(_LABELS)
            assert isinstance(labels, dict) and set(labels) == set(ARM_NAMES), f"labels in the scene view: {labels}"
            rgb = browser.load_rgb(page.screenshot(tmp_path / "live-scene.png"))
            path = browser.hue_mask(rgb, **MAGENTA_PATH)
            columns = np.flatnonzero(path.any(axis=0))
            # three copies of the 6 cm path in a 2.6 m wide scene: each ~20 px wide, the tube ~1.5 px thick
            assert path.sum() >= 30 and columns.size, f"path not drawn in the scene view: {path.sum()} pixels"
            width = (columns[-1] - columns[0] + 1) / rgb.shape[1]
            print(f"scene view: {path.sum()} path pixels spanning {width:.1%} of the width")
            assert width < min(widths), "the scene view shows the paths smaller than the loop view"
            assert page.errors == [], page.errors

        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0, proc.communicate()
        assert _gone(server, timeout=10.0), f"server {server} outlived the replay"
        assert all(_port_free(port) for _, port in sockets), f"ports still taken: {sockets}"
    finally:
        for probe in held:
            probe.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _live_cli(*args: str) -> subprocess.Popen[str]:
    return start_cli("replay", "--arm", "all", "--dt", str(DT), *args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _read_until(proc: subprocess.Popen[str], prefix: str, timeout: float = 120.0) -> str:
    """The replay's output up to and including its first line starting with ``prefix`` (``timeout`` [s] bounds a
    hang only: it reads in a thread, the output arrives when the machine gets to it)."""
    import threading

    assert proc.stdout is not None
    stdout = proc.stdout
    lines: list[str] = []
    found = threading.Event()

    def read() -> None:
        for line in stdout:
            lines.append(line)
            if line.startswith(prefix):
                found.set()
                return

    threading.Thread(target=read, daemon=True).start()
    if not found.wait(timeout):
        raise AssertionError(f"no line starting {prefix!r} within {timeout} s: {''.join(lines)!r}")
    return "".join(lines)


def _stop_live(proc: subprocess.Popen[str]) -> None:
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 0, proc.communicate()


@contextmanager
def _live(*args: str) -> Iterator[subprocess.Popen[str]]:
    """The live replay (:func:`_live_cli`), killed on the way out if the test did not stop it (:func:`_stop_live`)."""
    proc = _live_cli(*args)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.browser
def test_live_replay_at_opens_paused_there(tmp_path: Path) -> None:
    """``loopkin replay --at S`` without --html streams nothing and waits for no browser: the page opens paused at
    t = S (the clock says so) with the SCARA's tool where the HTML page paused at S shows it (≤ 5 px: the same scene
    and camera drawn by the same code), and ``#t=`` in its URL moves it (≥ 40 px, as between the HTML page's two
    times in the test above). ``--at`` outside the trajectory is refused in one line before any server starts."""
    browser.require_chromium()
    at, later = 0.51, 0.2  # [s] (0.51: between two key frames, 1/30 s apart at slowdown 1)
    refused = spawn("replay", "--arm", "scara", "--dt", str(DT), "--at", "5", timeout=120)
    lines = refused.stderr.splitlines()
    assert refused.returncode == 2 and len(lines) == 1 and "at" in lines[0], refused.stderr
    assert "meshcat" not in refused.stdout, "refused before any server started"

    html = tmp_path / "at.html"
    done = spawn(
        "replay",
        "--arm",
        "all",
        "--dt",
        str(DT),
        "--view",
        "loop-scara",
        "--at",
        str(at),
        "--html",
        str(html),
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    (shot,) = browser.screenshots([(html, tmp_path / "html.png", 1500)])
    assert shot.errors == (), shot.errors
    _, expected = path_and_tool_in_loop_view(shot.png)

    with _live("--view", "loop-scara", "--at", str(at)) as proc:
        output = _read_until(proc, "paused at")
        assert "waiting for a browser" not in output, output
        url = re.search(r"open (http://127\.0\.0\.1:\d+/static/)", output)
        assert url, output
        with browser.DevTools(url[1]) as page:
            page.wait_for(f"{_CLOCK} === 't = {at:.3f} s (paused)'", 60.0, f"the clock to show t = {at} s paused")
            page.frames()
            _, centre = path_and_tool_in_loop_view(page.screenshot(tmp_path / "live-at.png"))
            off = float(np.linalg.norm(centre - expected))
            print(f"live tool {off:.1f} px from the HTML page's at t = {at} s")
            assert off <= 5.0, f"the live page paused at {at} s shows the tool {off:.1f} px from the HTML page's"
            _moves_the_tool(
                page, f"location.hash = 'view=loop-scara&t={later}'; true", later, centre, tmp_path / "live-later.png"
            )
            assert page.errors == [], page.errors
        _stop_live(proc)


def _moves_the_tool(page: Any, script: str, t: float, start: Any, shot: Path) -> None:
    """Run ``script`` in ``page`` (it moves the replay to time ``t`` [s]), wait for the clock to read t paused, and
    check that the tool moved ≥ 40 px from ``start`` ((x, y) [px]) in the loop view's screenshot ``shot``."""
    page.evaluate(script)
    page.wait_for(f"{_CLOCK} === 't = {t:.3f} s (paused)'", 60.0, f"the clock to show t = {t} s")
    page.frames()
    _, moved_to = path_and_tool_in_loop_view(page.screenshot(shot))
    moved = float(np.linalg.norm(moved_to - start))
    assert moved >= 40.0, f"{script!r} moved the tool {moved:.0f} px, not ≥ 40"


@pytest.mark.browser
def test_a_page_opened_after_the_live_stream_shows_the_scene_and_the_final_pose(tmp_path: Path) -> None:
    """A first page starts the stream (at real speed); once it has ended and that page is closed, a second page
    gets the whole scene from the server: the clock at t_N, the SCARA's tool at the E marker (its centre ≤ 15 px
    from E's label, which sits at the marker's origin), every marker labelled; the scene view shows every arm's name
    and the three paths; and meshcat's animation, moved to t = 0.3 s, moves the tool (≥ 40 px) with the clock."""
    browser.require_chromium()
    t_end = plan_loop(*CORNER, vmax=VMAX, delta=DELTA).sample_uniform(DT).t[-1]
    final = f"t = {t_end:.3f} s"
    with _live("--view", "loop-scara") as proc:
        url = re.search(r"open (http://127\.0\.0\.1:\d+/static/)", _read_until(proc, "waiting for a browser"))
        assert url
        with browser.DevTools(url[1]) as first:
            _read_until(proc, "replayed")
            first.wait_for("viewer.animator.actions.length > 0", 60.0, "the animation, sent after the stream")
        with browser.DevTools(url[1]) as page:
            page.wait_for(f"{_CLOCK} === {final!r} && viewer.animator.actions.length > 0", 60.0, "the scene")
            page.frames()
            labels = page.evaluate(_LABELS)
            assert isinstance(labels, dict) and set(MARKER_NAMES) <= set(labels), f"labels in the loop view: {labels}"
            _, tool = path_and_tool_in_loop_view(page.screenshot(tmp_path / "late-end.png"))
            off = float(np.linalg.norm(tool[::-1] - labels["E"]))  # (x, y) [px]
            print(f"tool {off:.1f} px from E")
            assert off <= 15.0, f"the late page shows the tool {off:.0f} px from E, not at the end of the motion"

            _moves_the_tool(
                page,
                "viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek(0.3); true",
                0.3,
                tool,
                tmp_path / "late-0.3.png",
            )

            page.evaluate("document.querySelector('#loopkin-views button[data-view=scene]').click()")
            page.wait_for("document.querySelector('button.on').dataset.view === 'scene'", 60.0, "the scene view")
            page.frames()
            labels = page.evaluate(_LABELS)
            assert isinstance(labels, dict) and set(labels) == set(ARM_NAMES), f"labels in the scene view: {labels}"
            path = browser.hue_mask(browser.load_rgb(page.screenshot(tmp_path / "late-scene.png")), **MAGENTA_PATH)
            assert path.sum() >= 30, f"paths not drawn in the late page's scene view: {path.sum()} pixels"
            assert page.errors == [], page.errors
        _stop_live(proc)


def test_live_server_keeps_the_last_value_of_each_property() -> None:
    """The live clock sets a property 30 times a second; loopkin's server keeps only its last value for pages that
    open later (meshcat's own keeps every one), and other properties beside it."""
    meshcat = replay.scene.import_meshcat()  # without pyzmq's deprecation warning
    server = replay.ServerProcess.start()
    try:
        vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        node = vis["/loopkin_overlay"]
        node.set_property("loopkin_config", {"views": []})
        for k in range(100):
            node.set_property("loopkin_time", 0.01 * k)
        html = vis.window.get_scene()  # the server's scene tree, as a page opened now would get it
        vis.window.zmq_socket.close(linger=0)
    finally:
        server.stop()
    commands = [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    ]
    kept = [
        (c["property"], c["value"]) for c in commands if c["type"] == "set_property" and c["path"] == "/loopkin_overlay"
    ]
    assert kept == [("loopkin_config", {"views": []}), ("loopkin_time", 0.01 * 99)], kept


def test_live_replay_refuses_an_unknown_view_before_starting_a_server() -> None:
    done = spawn("replay", "--arm", "scara", "--dt", str(DT), "--view", "loop-nobody", timeout=120)
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, (done.returncode, done.stderr)
    assert "--view" in lines[0] and "scene, loop-scara" in lines[0], lines[0]
    assert "meshcat" not in done.stdout, "refused before any server started"


@pytest.mark.parametrize("ci", ["", "true"])
def test_missing_chromium_skips_or_fails_on_ci(monkeypatch: pytest.MonkeyPatch, ci: str) -> None:
    monkeypatch.setattr(browser, "find_chromium", lambda: None)
    monkeypatch.setenv("CI", ci)
    outcome = pytest.fail.Exception if ci else pytest.skip.Exception
    with pytest.raises(outcome, match="apt-get install chromium"):
        browser.require_chromium()


@pytest.mark.skipif(not Path("/proc").exists(), reason="needs Linux /proc to find the server process")
def test_live_replay_notices_its_server_dying_while_waiting_for_a_browser() -> None:
    """The meshcat server child is killed while the replay waits for a browser: within a second the replay says
    so in one line and then exits non-zero, instead of waiting forever."""
    proc = start_cli("replay", "--arm", "cartesian", "--dt", "0.01", stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("waiting for a browser"):
                break
        else:
            raise AssertionError(proc.communicate(timeout=30))
        (server,) = _children(proc.pid)
        os.kill(server, signal.SIGKILL)  # the server this test's replay started
        killed = time.monotonic()
        assert proc.stderr is not None
        said = proc.stderr.readline()  # blocks until the replay says something
        noticed = time.monotonic() - killed
        rest = proc.stderr.read()
        proc.wait(timeout=30)
        assert proc.returncode == 2, (proc.returncode, said, rest)
        assert "meshcat server exited" in said and rest == "", (said, rest)  # one line, no traceback
        # polled every 0.2 s: noticed well within the second (1.0 s allowed for a loaded machine)
        assert noticed <= 1.0, f"{noticed:.2f} s"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


# --------------------------------------------------------------------------------------------------------------------
# Framing of a single arm (issue 23): projected as three.js's PerspectiveCamera does, from the page's own views


def _project(points: np.ndarray, view: dict[str, Any], width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(P, 2) pixel coordinates (x right, y down) of ``points`` (P, 3) in the shifted world (meshcat's, z up) seen
    from ``view``'s eye towards its target with world z up and a vertical field of view of 75° (meshcat's camera;
    three.js's ``fov`` is vertical), and (P,) whether each lies in front of the camera and inside the frame."""
    eye, target = np.asarray(view["eye"], dtype=float), np.asarray(view["target"], dtype=float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = points - eye
    depth = d @ forward
    half = math.tan(math.radians(75.0) / 2.0)
    x = (d @ right) / (depth * half * width / height)
    y = (d @ up) / (depth * half)
    pixels = np.stack([(x + 1.0) / 2.0 * width, (1.0 - y) / 2.0 * height], axis=1)
    return pixels, (depth > 0) & (np.abs(x) <= 1.0) & (np.abs(y) <= 1.0)


#: Radius of the disc the UR5's base stands on [m] (its mounting flange is 149 mm across, UR5 User Manual).
BASE_RADIUS = 0.075


@pytest.fixture(scope="module")
def ur5_replay() -> tuple[ReplayArm, np.ndarray]:
    """The UR5 on its default base following the paper's corner (what `loopkin replay --arm ur5` shows)."""
    from loopkin import api

    result = api.solve(api.SolveRequest(path=api.PlanRequest(dt=DT), arm="ur5", validate=False))
    (arm,) = replay.replay_arms(result.trajectory, result.solutions)
    return arm, result.samples.t


@pytest.mark.parametrize(("width", "height"), [(800, 600), (1280, 800)])  # Chromium's default window; a laptop's
def test_single_arm_scene_view_frames_base_arm_and_loop(
    ur5_replay: tuple[ReplayArm, np.ndarray], width: int, height: int
) -> None:
    """The scene view (the page's first) of a single arm has inside the frame, with 2 % of the frame to spare: the
    base (its origin and a disc of :data:`BASE_RADIUS` around it, where the base's mesh stands), the pedestal's foot
    (the bottom rim of the cylinder the page draws under the base, from its own geometry and placement), every
    joint origin along the motion, the tool path and the loop's bounding box (its 8 corners). The loop view has the
    loop ≥ 60 px across (its projected bounding box's larger side)."""
    arm, t = ur5_replay
    commands = decode_commands(replay.replay_html([arm], t))
    centre = -matrix(by_path(commands, "set_transform")["/meshcat"])[:3, 3]
    robot = matrix(by_path(commands, "set_transform")[f"/meshcat/loopkin/{arm.name}/robot"])
    offset = robot[:3, 3] - np.asarray(arm.base.translation)  # 0 for one arm
    views = {v["name"]: v for v in overlay_config(commands)["views"]}
    o1, t1 = (np.asarray(arm.markers[k], dtype=float) for k in ("O1", "T1"))
    radius = float(np.linalg.norm(t1 - o1))
    loop = arm.path[np.linalg.norm(arm.path - o1, axis=1) <= radius * (1 + 1e-6)]
    assert len(loop) >= 10, "the samples on the loop's circle (15 at dt = 10 ms)"
    lo, hi = loop.min(axis=0), loop.max(axis=0)
    box = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    data = arm.model.createData()
    joints = []
    for q in arm.q[::5]:
        pin.forwardKinematics(arm.model, data, q)
        joints += [arm.base.act(m.translation) for m in data.oMi]
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    disc = BASE_RADIUS * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    base = np.vstack([[0.0, 0.0, 0.0], disc]) @ np.asarray(arm.base.rotation).T + np.asarray(arm.base.translation)
    # The pedestal as drawn: a three.js cylinder along its y axis, turned upright; its foot is the rim at -height/2.
    (cylinder,) = by_path(commands, "set_object")[f"/meshcat/loopkin/{arm.name}/pedestal"]["object"]["geometries"]
    upright = matrix(by_path(commands, "set_transform")[f"/meshcat/loopkin/{arm.name}/pedestal"])
    rim = np.stack([np.cos(angles), np.full_like(angles, -cylinder["height"] / 2), np.sin(angles)], axis=1)
    rim[:, [0, 2]] *= cylinder["radiusBottom"]
    foot = rim @ upright[:3, :3].T + upright[:3, 3]  # the world (meshcat's node is already shifted by the offset)
    np.testing.assert_allclose(foot[:, 2], 0.0, atol=1e-9)  # [m] it stands on the floor
    parts = {
        "base": base,
        "pedestal foot": foot - offset,
        "joints": np.array(joints),
        "path": arm.path,
        "loop box": box,
    }
    for name, points in parts.items():
        pixels, inside = _project(points + offset - centre, views["scene"], width, height)
        margin = 0.02 * np.array([width, height])
        within = np.all((pixels >= margin) & (pixels <= np.array([width, height]) - margin), axis=1)
        assert inside.all() and within.all(), f"{name} outside the scene view at {width}x{height}: {pixels[~within]}"
    pixels, inside = _project(loop + offset - centre, views[f"loop-{arm.name}"], width, height)
    across = float(np.ptp(pixels, axis=0).max())
    print(f"{width}x{height}: loop {across:.0f} px across in the loop view")
    assert inside.all() and across >= 60.0, across
