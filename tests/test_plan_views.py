"""What callers ask a plan instead of testing whether it is the paper's loop (``plan.geometry is None``): its
title, the Δ to compare strategies with, and Fig. 7's clothoid companion; each answered by the plan's view."""

import math

import numpy as np
import pytest

from loopkin import plan_loop
from loopkin.paths.polyline import plan_polyline

B, M, E = (0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1)
W = [(0, 0, 0), (0.4, 0, 0.1), (0.4, 0.4, 0), (0.8, 0.5, 0.2)]


def test_the_papers_loop_and_a_polyline_say_what_they_are():
    assert plan_loop(B, M, E, vmax=0.25, delta=0.02).title == "the paper's loop corner"
    assert plan_polyline(W, "loop", vmax=0.25).title == "a polyline"
    # the paper's three points planned as a polyline are a polyline: the view, not the points, decides
    assert plan_polyline([B, M, E], "loop", vmax=0.25).title == "a polyline"


def test_loop_delta_is_the_papers_mo1_or_none():
    assert plan_loop(B, M, E, vmax=0.25, delta=0.02).loop_delta == 0.02
    R = 0.01
    by_radius = plan_loop(B, M, E, vmax=0.25, radius=R)
    MB, ME = np.subtract(B, M), np.subtract(E, M)
    phi = math.acos(MB @ ME / (np.linalg.norm(MB) * np.linalg.norm(ME)))  # the angle BME
    assert by_radius.loop_delta == pytest.approx(R / math.sin(phi / 2), rel=1e-12)  # Δ = R / sin(φ/2)
    assert plan_polyline(W, ["loop", "blend"], vmax=0.25).loop_delta is None


def test_the_clothoid_companion_keeps_the_corner_and_radius_and_the_acceleration_continuous():
    plan = plan_loop(B, M, E, vmax=0.25, delta=0.02)
    companion = plan.clothoid_companion
    assert companion is plan.clothoid_companion  # planned once
    assert companion.options.transition == "clothoid" and companion.v_max == plan.v_max
    np.testing.assert_array_equal(companion.waypoints, plan.waypoints)
    assert companion.corners[0].geometry["R"] == plan.geometry.R
    # Fig. 7's jumps at T1 and T2 (v²/R = 6.99 m/s²) are gone: the largest step of |a| between samples 1 µs apart
    # is far below the jump (5e-3 m/s²: clothoid jerk ≤ v³/(R L) times 1 µs, with margin)
    dt = 1e-6
    a = companion.sample(np.arange(0.0, companion.duration, dt)).acceleration
    assert np.abs(np.diff(a, axis=0)).max() < 5e-3
    a_old = plan.sample(np.arange(0.0, plan.duration, dt)).acceleration
    assert np.abs(np.diff(a_old, axis=0)).max() > 6.0  # the check can fail: the plain loop jumps
    assert plan_polyline(W, "loop", vmax=0.25).clothoid_companion is None


def test_the_default_tool_frame_comes_from_the_plans_frame_corner():
    """The paper's loop: its own B, M, E. A polyline: a corner in its best-fit plane; for a horizontal one the
    tool z axis points down (against the upward normal) and x runs along the first leg."""
    from loopkin.ik.tasks import corner_orientation

    paper = plan_loop(B, M, E, vmax=0.25, delta=0.02)
    for got, want in zip(paper.frame_corner, (B, M, E), strict=True):
        np.testing.assert_array_equal(got, want)
    flat = plan_polyline([(0, 0, 1), (0.3, 0, 1), (0.3, 0.2, 1), (0.5, 0.3, 1)], ["blend", "loop"], vmax=0.25)
    R = corner_orientation(*flat.frame_corner, base_position=(0, 0, 0))
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)  # z along -ẑ
    np.testing.assert_allclose(R[:, 0], [1, 0, 0], atol=1e-12)  # x along the first leg (+x)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
