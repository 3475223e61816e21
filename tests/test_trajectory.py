"""Invariants of the sampled loop trajectory over random 3-D corners (§2.3-§2.5)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings

from loopkin import SEGMENTS, InvalidInput, TooManySamples, plan_loop
from loopkin.timing import Poly7Law
from paper_corner import CORNER, DELTA, VMAX
from strategies import plans

ON_PATH = 1e-12  # [m] distance of a sample to its line or arc (the bound)


def scales(plan):
    """Scales of |v| [m/s], |a| [m/s²], |jerk| [m/s³] on this plan, for relative tolerances."""
    t_min = min(plan.timing.t_BM, plan.timing.t_ME)
    v = plan.v_max
    return v, max(v / t_min, v**2 / plan.geometry.R), max(v / t_min**2, v**3 / plan.geometry.R**2)


def just_after(t):
    return np.nextafter(t, math.inf)


@given(plans())
def test_position_and_velocity_continuous_at_every_join(plan):
    joins = plan.timing.boundaries[1:-1]
    left, right = plan.sample(joins), plan.sample(just_after(joins))
    assert list(left.segment) == [0, 1, 2, 3] and list(right.segment) == [1, 2, 3, 4]
    v, a, _ = scales(plan)
    step = just_after(joins) - joins
    np.testing.assert_allclose(right.position, left.position, atol=ON_PATH + v * step.max())
    np.testing.assert_allclose(right.velocity, left.velocity, atol=1e-12 * v + a * step.max())


@given(plans())
def test_rest_and_zero_acceleration_and_jerk_at_B_M_E(plan):
    tm = plan.timing
    g = plan.geometry
    at = plan.sample([0.0, tm.t_M1, just_after(tm.t_M2), tm.t_e])  # B, M (end of BM), M (start of ME), E
    assert list(at.segment) == [0, 0, 4, 4]
    v, a, j = scales(plan)
    np.testing.assert_allclose(at.position, [g.B, g.M, g.M, g.E], atol=ON_PATH + v * 1e-15)
    np.testing.assert_allclose(np.linalg.norm(at.velocity, axis=1), [0, plan.v_max, plan.v_max, 0], atol=1e-12 * v)
    np.testing.assert_allclose(at.acceleration, 0.0, atol=1e-12 * a)
    np.testing.assert_allclose(at.jerk, 0.0, atol=1e-12 * j)


@given(plans())
def test_speed_is_v_max_on_the_loop_and_below_elsewhere(plan):
    s = plan.sample(np.linspace(0.0, plan.timing.t_e, 2001))
    speed = np.linalg.norm(s.velocity, axis=1)
    loop = (s.segment >= 1) & (s.segment <= 3)
    np.testing.assert_allclose(speed[loop], plan.v_max, rtol=1e-12)
    assert np.all(speed <= plan.v_max * (1 + 1e-12))


@given(plans())
def test_every_sample_lies_on_its_line_or_arc(plan):
    g = plan.geometry
    s = plan.sample(np.linspace(0.0, plan.timing.t_e, 2001))
    p = s.position
    on_line_BM = np.linalg.norm(np.cross(p - g.M, g.a_hat), axis=1)
    on_line_EM = np.linalg.norm(np.cross(p - g.M, g.d_hat), axis=1)
    normal = g.rotation[:, 2]
    on_arc = np.hypot(np.linalg.norm(p - g.O1, axis=1) - g.R, (p - g.O1) @ normal)
    distance = np.select([s.segment <= 1, s.segment == 2], [on_line_BM, on_arc], on_line_EM)
    scale = 1 + np.abs(p).max()  # coordinates up to ~3.5 m: rounding grows with them
    assert distance.max() <= ON_PATH * scale
    # Ordering along each line: B→M→T1 moves along â, T2→M→E along −d̂.
    along = np.where(s.segment <= 1, (p - g.B) @ g.a_hat, (g.T2 - p) @ g.d_hat)
    for k in (0, 1, 3, 4):
        assert np.all(np.diff(along[s.segment == k]) >= -1e-15)


@settings(max_examples=50)
@given(plans())
def test_derivatives_match_finite_differences_away_from_T1_T2(plan):
    """Central differences of position ≈ velocity, velocity ≈ acceleration, acceleration ≈ jerk.

    Away from T1 and T2 only: there the centripetal acceleration v²/R switches on (T1) and off (T2), so the
    acceleration jumps and its finite difference is meaningless. The joins at M are smooth enough (a and jerk
    vanish on both sides) to keep.
    """
    tm = plan.timing
    h = 1e-4 * min(tm.t_BM, tm.t_ME, plan.geometry.R / plan.v_max)  # well below the shortest time scale [s]
    t = np.linspace(2 * h, tm.t_e - 2 * h, 4001)
    bounds = tm.boundaries
    near_jump = np.min(np.abs(t[:, None] - bounds[[2, 3]]), axis=1) < 2 * h
    t = t[~near_jump]
    lo, mid, hi = plan.sample(t - h), plan.sample(t), plan.sample(t + h)
    v, a, j = scales(plan)
    # Central-difference error h²/6·|next derivative| ≈ 2e-9 of each scale (h is 1e-4 of the time scale), plus
    # rounding ~ eps·|x|/h: 1e-5 of the scale + 1e-9·|x|/h covers both with a wide margin.
    for f, df, scale in (("position", "velocity", v), ("velocity", "acceleration", a), ("acceleration", "jerk", j)):
        fd = (getattr(hi, f) - getattr(lo, f)) / (2 * h)
        np.testing.assert_allclose(fd, getattr(mid, df), atol=1e-5 * scale + 1e-9 * np.abs(getattr(mid, f)).max() / h)


@given(plans())
def test_length_and_time_add_up(plan):
    g, tm = plan.geometry, plan.timing
    assert g.total == pytest.approx(g.ds_BM + g.ds_MT1 + g.arc + g.ds_T2M + g.ds_ME, rel=1e-15)
    assert tm.t_e == pytest.approx(tm.boundaries[-1], rel=1e-15)
    # Independent: the path length is the time integral of the speed (Simpson, error ~ (dt)^4).
    t = np.linspace(0.0, tm.t_e, 20001)
    speed = np.linalg.norm(plan.sample(t).velocity, axis=1)
    dt = t[1] - t[0]
    simpson = dt / 3 * (speed[0] + speed[-1] + 4 * speed[1:-1:2].sum() + 2 * speed[2:-1:2].sum())
    assert simpson == pytest.approx(g.total, rel=1e-6)  # the speed's kinks at T1, T2 cost Simpson its 4th order
    # The distance travelled is continuous, grows from 0 to the total, and its finite difference is the speed.
    samples = plan.sample(t)
    d = samples.distance
    assert d[0] == 0.0 and d[-1] == pytest.approx(g.total, rel=1e-14) and np.all(np.diff(d) >= -1e-15)
    # The trapezoid rule's error on one step is dt²/12 · d³s/dt³ somewhere in it (per unit time); |d³s/dt³| is the
    # jerk on the straights and 0 on the loop, so it is at most the largest sampled jerk. The 5 % covers the jerk
    # between samples; eps·d/dt the rounding of the difference. A fixed 1e-4·v_max failed on a short, fast B→M leg
    # (0.026 s, where the error is 2.7e-3 m/s and the bound 2.72e-3).
    jerk = np.linalg.norm(samples.jerk, axis=1).max()
    bound = 1.05 * dt**2 / 12 * jerk + 4 * np.finfo(float).eps * g.total / dt
    np.testing.assert_allclose(np.diff(d) / dt, 0.5 * (speed[1:] + speed[:-1]), rtol=0, atol=bound)


def test_ME_segment_matches_the_paper_shift_tau():
    """Eq. (13): the braking half of Eq. (3) shifted by τ, evaluated directly, gives the same M→E motion."""
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    tm, g = plan.timing, plan.geometry
    t = np.linspace(tm.t_M2, tm.t_e, 200)
    law = Poly7Law(p=tm.p_ME, t_f=2 * tm.t_ME)
    s, vel, acc, jerk = law.sample(t - tm.tau)
    s = s - law.sample(np.array([tm.t_ME]))[0]  # distance from M
    ours = plan.sample(t)
    np.testing.assert_allclose(ours.position, g.M - s[:, None] * g.d_hat, atol=1e-15)  # [m]
    np.testing.assert_allclose(ours.velocity, -vel[:, None] * g.d_hat, atol=1e-13)  # [m/s]
    np.testing.assert_allclose(ours.acceleration, -acc[:, None] * g.d_hat, atol=1e-10)  # [m/s²]
    np.testing.assert_allclose(ours.jerk, -jerk[:, None] * g.d_hat, atol=1e-7)  # [m/s³]


def test_uniform_sampling_ends_exactly_at_t_e():
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    t = plan.times(0.001)
    assert t[0] == 0.0 and t[-1] == plan.timing.t_e and len(t) == 815
    np.testing.assert_allclose(np.diff(t[:-1]), 0.001, rtol=1e-9)
    assert 0 < t[-1] - t[-2] <= 0.001
    assert list(plan.times(10.0)) == [0.0, plan.timing.t_e]
    exact = plan.times(plan.timing.t_e / 4)  # dt dividing t_e: no extra sample
    assert len(exact) == 5 and exact[-1] == plan.timing.t_e
    assert set(plan.sample(t).segment_names) == set(SEGMENTS)


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, "x"])
def test_bad_dt(dt):
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    with pytest.raises(InvalidInput, match="dt"):
        plan.times(dt)


def test_too_many_samples():
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    with pytest.raises(TooManySamples, match="at most 10000000 samples"):
        plan.times(1e-8)


@pytest.mark.parametrize("t", [[-0.1], [1.0], [math.nan]])
def test_times_outside_the_plan(t):
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    with pytest.raises(InvalidInput, match=r"\[0, 0.813681\] s"):
        plan.sample(t)


@given(plans())
def test_unsorted_times_give_the_same_samples(plan):
    """Sorted times take slices, unsorted ones masks: both must give the same samples."""
    t = np.linspace(0.0, plan.timing.t_e, 301)
    t = np.concatenate([t, plan.timing.boundaries])
    order = np.random.default_rng(0).permutation(t.size)
    sorted_t = np.sort(t)
    a, b = plan.sample(sorted_t), plan.sample(t[order])
    inverse = np.argsort(np.argsort(t[order]))
    for name in ("segment", "position", "velocity", "acceleration", "jerk", "distance"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name)[inverse], err_msg=name)


@given(plans())
def test_duration_length_and_shortest_segment_from_the_path_are_the_papers_to_the_bit(plan):
    # The plan answers these from its Path (paths.path.OnPath); they must be the very numbers of Eqs. (7)-(14) and
    # the corner geometry: exact equality, no tolerance (the same additions in the same order).
    tm, g = plan.timing, plan.geometry
    assert plan.duration == tm.t_e == float(tm.boundaries[-1])
    assert plan.shortest_segment == tm.shortest_segment
    assert plan.length == g.total
    np.testing.assert_array_equal(plan.path.boundaries, tm.boundaries)
