"""Replay of real robots: the UR5's and the Panda's meshes (example-robot-data) drawn and moving in Chromium."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import browser
from loopkin.output.replay import ReplayArm, write_replay_html
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm
from loopkin.trajectory import plan_loop
from paper_corner import CORNER, DELTA, VMAX

DT = 0.01  # [s]


def _replay(name: str, tmp_path: Path) -> tuple[Path, ReplayArm]:
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    samples = plan.sample_uniform(DT)
    arm = load_arm(name)
    q = solve_arm(plan, samples, arm, validate=False, enforce_limits=False).motion.q
    markers = {"B": np.array([0.5, 0.5, 1.0])}
    replay = ReplayArm(name, arm.model, arm.visual_model, arm.base, q, samples.position, markers, arm.tool_frame_id)
    return write_replay_html([replay], samples.t, tmp_path / f"{name}.html", slowdown=2.0), replay


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_real_meshes_in_the_page(tmp_path: Path, name: str) -> None:
    """Every visual of the URDF is a mesh file that exists, and the page inlines them (the paper arms' pages, made
    of primitives, are ~0.5 MB; these are several MB)."""
    page, replay = _replay(name, tmp_path)
    paths = [Path(g.meshPath) for g in replay.visual_model.geometryObjects]
    assert paths and all(p.suffix.lower() in (".dae", ".stl", ".obj") and p.is_file() for p in paths)
    assert page.stat().st_size > 2_000_000


@pytest.mark.browser
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_real_meshes_render_and_move_in_chromium(tmp_path: Path, name: str) -> None:
    """Two screenshots at different moments of the page's own playback (early on, and t_N / 4 or more later, as
    its clock shows): the robot's meshes drawn and moved (≥ 100 pixels changed), no JavaScript error.

    The meshes (COLLADA) bring their own materials, white/grey/black; meshcat's sky is saturated blue. Robot pixels
    are the unsaturated ones (HSV saturation < 0.2): ≥ 20 000 of the 1.2 M (the robot covers ~10⁵; meshcat's thin
    grid lines ~5 000)."""
    browser.require_chromium()
    page, replay = _replay(name, tmp_path)
    t_end = (replay.q.shape[0] - 1) * DT
    early, late = tmp_path / "early.png", tmp_path / "late.png"
    times, errors = browser.shots_while_playing(
        page, [(early, 0.05 * t_end, 0.3 * t_end), (late, 0.55 * t_end, 0.85 * t_end)]
    )
    assert errors == [], f"JavaScript errors in {page}: {errors}"
    print(f"paused at t = {times} s")
    images = []
    for png in (early, late):
        rgb = browser.load_rgb(png)
        value = rgb.max(axis=-1).astype(float)
        saturation = (value - rgb.min(axis=-1)) / np.maximum(value, 1.0)
        robot = int((saturation < 0.2).sum())
        assert robot > 20_000, f"{name} not drawn in {png}: {robot} unsaturated pixels"
        images.append(rgb.astype(int))
    changed = (np.abs(images[0] - images[1]).sum(axis=-1) > 30).sum()
    assert changed > 100, f"{name} did not move between {early} and {late}: {changed} pixels changed"
