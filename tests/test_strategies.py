"""The corner-strategy registry (issue 22): the built-in strategies are objects found by name, the names other
layers offer come from the registry, and a strategy defined in the tests folder (tests/toy_strategy.py) plans.

Tolerances are written beside each assertion.
"""

import numpy as np
import pytest

from loopkin import InvalidInput
from loopkin.paths import strategies
from loopkin.paths.polyline import plan_polyline
from paper_corner import CORNER, DELTA, VMAX
from toy_strategy import DWELL, Dwell  # the toy strategy beside the tests

WAYPOINTS = np.array([*CORNER, (0.5, 0.48, 1.02)])  # the paper's corner and a fourth point
V_MAX = VMAX


@pytest.fixture
def dwell():
    """The toy strategy registered for one test, and removed after it."""
    strategies.register(Dwell())
    try:
        yield
    finally:
        strategies.unregister("dwell")


def test_the_registry_holds_each_strategy_once_and_derives_the_compare_names() -> None:
    from loopkin.feasibility import STRATEGIES

    assert strategies.strategy_names() == ("loop", "blend", "stop")
    assert [strategies.strategy(n).name for n in strategies.strategy_names()] == ["loop", "blend", "stop"]
    assert strategies.compare_names() == STRATEGIES == ("loop", "clothoid_loop", "blend", "stop")
    assert [strategies.strategy(n).leg_speed(V_MAX) for n in ("loop", "blend", "stop")] == [V_MAX, V_MAX, 0.0]
    assert "transition" in strategies.strategy("loop").parameters
    assert "tolerance" in strategies.strategy("blend").parameters and strategies.strategy("stop").parameters == ()


def test_unknown_and_duplicate_strategies_are_refused_by_name() -> None:
    with pytest.raises(
        InvalidInput, match=r"corners: corner c2: unknown strategy 'dwell'; expected loop or blend or stop"
    ):
        plan_polyline(WAYPOINTS, ["loop", "dwell"], vmax=V_MAX)
    with pytest.raises(InvalidInput, match="cannot register 'stop'"):
        strategies.register(strategies.strategy("stop"))


def test_a_strategy_from_the_tests_folder_plans_a_polyline(dwell) -> None:
    """``dwell`` at c2: the plan is the ``stop`` plan with the tool held at W2 for DWELL seconds, sample for sample
    (1e-12 m: the same laws, shifted by DWELL in time), at rest on both sides of the dwell, and continuous."""
    assert "dwell" in strategies.strategy_names()
    plan = plan_polyline(WAYPOINTS, ["loop", "dwell"], vmax=V_MAX)
    stop = plan_polyline(WAYPOINTS, ["loop", "stop"], vmax=V_MAX)
    assert plan.duration == pytest.approx(stop.duration + DWELL, rel=1e-12)
    c2 = plan.corners[1]
    assert c2.strategy == "dwell" and c2.record()["geometry"] == {"dwell": DWELL}
    arrive, leave = c2.passages
    assert leave - arrive == pytest.approx(DWELL, rel=1e-12) and c2.span == (arrive, leave)
    assert arrive == pytest.approx(stop.corners[1].passages[0], rel=1e-12)
    # Positions on the geometric path: before the dwell as the stop plan, during it at W2, after it shifted by DWELL.
    t = np.linspace(0.0, plan.duration, 20_001)
    before, during, after = t < arrive, (t >= arrive) & (t <= leave), t > leave
    got = plan.sample(t)
    np.testing.assert_allclose(got.position[before], stop.sample(t[before]).position, atol=1e-12, rtol=0)
    np.testing.assert_allclose(got.position[during], np.broadcast_to(WAYPOINTS[2], (during.sum(), 3)), atol=1e-15)
    shifted = np.clip(t[after] - DWELL, 0.0, stop.duration)
    np.testing.assert_allclose(got.position[after], stop.sample(shifted).position, atol=1e-12, rtol=0)
    # At rest, with no acceleration, on both sides of the dwell (the legs brake to it and start up from it).
    edges = plan.sample(np.array([arrive, leave]))
    np.testing.assert_allclose(edges.velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(edges.acceleration, 0.0, atol=1e-9)
    # Continuity: no sample step longer than v_max dt (plus 1e-12 m of round-off).
    steps = np.linalg.norm(np.diff(got.position, axis=0), axis=1)
    assert steps.max() <= V_MAX * (t[1] - t[0]) + 1e-12
    # Re-planned at another speed: the legs scale as 1/v, the dwell stays.
    slower = plan.with_vmax(V_MAX / 2)
    assert slower.duration == pytest.approx(2 * stop.duration + DWELL, rel=1e-12)
    assert plan.record()["corners"][1]["strategy"] == "dwell"


def test_the_papers_loop_is_the_three_point_polyline_with_one_loop_corner() -> None:
    """plan_loop is plan_polyline through B, M, E with a loop corner, seen through the paper's view: the same
    pieces' times bit for bit, the same samples (exactly equal, signed zeros aside), the paper's segment names."""
    from loopkin.output.records import plan_record
    from loopkin.trajectory import LoopTiming, plan_loop

    B, M, E = WAYPOINTS[:3]
    paper = plan_loop(B, M, E, vmax=V_MAX, delta=DELTA)
    polyline = plan_polyline([B, M, E], "loop", vmax=V_MAX, delta=DELTA)
    assert paper.path.segment_names == ("BM", "MT1", "arc", "T2M", "ME")
    assert polyline.path.segment_names == ("leg1", "c1.MT1", "c1.arc", "c1.T2M", "leg2")
    np.testing.assert_array_equal(paper.path.boundaries, polyline.path.boundaries)
    np.testing.assert_array_equal(paper.timing.boundaries, paper.path.boundaries)  # LoopTiming's own cumsum
    t = paper.times(1e-3)
    a, b = paper.sample(t), polyline.sample(t)
    for name in ("position", "velocity", "acceleration", "jerk", "distance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert isinstance(paper.timing, LoopTiming) and paper.geometry is not None and polyline.geometry is None
    assert paper.corners[0].passages == (paper.timing.t_M1, paper.timing.t_M2)
    assert set(plan_record(paper)) == {"geometry", "timing", "lengths"}
    assert set(plan_record(polyline)) == {"waypoints", "v_max", "transition", "corners", "segments", "totals"}
    faster = paper.with_vmax(2 * V_MAX)
    assert plan_record(faster) == plan_record(plan_loop(B, M, E, vmax=2 * V_MAX, delta=DELTA))


def test_the_clothoid_companion_figure_asks_for_the_papers_corner() -> None:
    from loopkin.output.plots import clothoid_companion

    with pytest.raises(InvalidInput, match="plan: a polyline has no paper corner"):
        clothoid_companion(plan_polyline(WAYPOINTS, "loop", vmax=V_MAX))
