"""The ``fastest`` speed law (issue 24): its effort model, its derivatives, its limits at and between samples, its
positions on the path, its corner speed, its bad inputs, and two independent solvers beside it (HiGHS on the same
rows; TOPP-RA on the same joint path and limits).

Tolerances are written beside each assertion. Grids are coarser than the default (3000) where the property does not
depend on it, to keep the file fast; the limits are exact at any grid size (the refinement checks between nodes).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog
from scipy.spatial import cKDTree

from loopkin.crosschecks import tool_positions
from loopkin.errors import InvalidInput
from loopkin.paths.polyline import PolylinePlan, plan_polyline
from loopkin.pipeline import solve_arm
from loopkin.robots import Arm, load_arm
from loopkin.speedlaw import NodeLaw, SpeedLawInfeasible, cartesian, fastest, held_stretches, solve_law, utilisation
from loopkin.speedlaw.constraints import kinds, rows
from loopkin.speedlaw.jerk import fastest_jerk
from loopkin.speedlaw.jerk_check import check_times, jerk_use
from loopkin.speedlaw.joint_path import joint_path
from loopkin.speedlaw.law import coefficients
from loopkin.speedlaw.reachability import Inequalities, IntervalProblem, inequalities
from loopkin.speedlaw.smooth import SmoothLaw
from loopkin.speedlaw.timed import timed
from loopkin.trajectory import LoopTrajectory, plan_loop
from paper_corner import CORNER, DELTA, VMAX

GRID = 800  # intervals, for the tests where the grid size does not matter
#: A limit counts as held at value ≤ limit · (1 + EXCESS) (issue 24: 1e-9 relative).
EXCESS = 1e-9
ARMS = ("scara", "anthropomorphic", "cartesian", "ur5")


@pytest.fixture(scope="module")
def plan() -> LoopTrajectory:
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


@pytest.fixture(scope="module")
def speed_arms() -> dict[str, Arm]:
    return {name: load_arm(name) for name in ARMS}


@pytest.fixture(scope="module")
def laws(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> dict[str, NodeLaw]:
    return {name: fastest(plan, arm, gridpoints=GRID) for name, arm in speed_arms.items()}


def _everywhere(plan: LoopTrajectory, n: int) -> tuple[np.ndarray, np.ndarray]:
    starts = plan.path.starts
    s = np.linspace(0.0, plan.length, n)
    return np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(plan.path.pieces) - 1), s


@pytest.mark.parametrize("name", ["scara", "ur5", "anthropomorphic"])
def test_effort_split_matches_rnea(plan: LoopTrajectory, speed_arms: dict[str, Arm], name: str) -> None:
    """τ = a s̈ + b ṡ² + c equals pin.rnea(q, q′ ṡ, q′ s̈ + q″ ṡ²) at random (ṡ, s̈), to 1e-9 of the torque scale."""
    arm = speed_arms[name]
    piece, s = _everywhere(plan, 200)
    jp = joint_path(plan, arm, piece, s)
    rng = np.random.default_rng(7)
    sd, sdd = rng.uniform(0.0, 1.0, s.size), rng.uniform(-20.0, 20.0, s.size)
    model, data = arm.model, arm.model.createData()
    ours = jp.a * sdd[:, None] + jp.b * (sd**2)[:, None] + jp.c
    theirs = np.array(
        [
            pin.rnea(model, data, jp.q[k], jp.dq[k] * sd[k], jp.dq[k] * sdd[k] + jp.ddq[k] * sd[k] ** 2)
            for k in range(s.size)
        ]
    )
    np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=1e-9 * np.abs(theirs).max())


def test_law_derivatives_by_finite_differences(laws: dict[str, NodeLaw]) -> None:
    """ṡ, s̈, s⃛ against central differences of s, ṡ, s̈ at the middle of every interval (h = 1e-3 of it; s⃛ is
    piecewise constant, so the differences are exact up to round-off: 1e-6 relative to each rate's scale)."""
    law = laws["scara"]
    nodes = law.times
    t = 0.5 * (nodes[:-1] + nodes[1:])
    h = 1e-3 * np.diff(nodes)
    for order in range(3):
        ahead, behind = law(t + h, order), law(t - h, order)
        difference = (ahead - behind) / (2 * h)
        exact = law(t, order + 1)
        scale = np.abs(exact).max()
        np.testing.assert_allclose(difference, exact, rtol=0.0, atol=1e-6 * scale, err_msg=f"order {order + 1}")


def test_cartesian_samples_by_finite_differences(plan: LoopTrajectory, laws: dict[str, NodeLaw]) -> None:
    """The composed tool velocity and acceleration against central differences of the composed positions and
    velocities inside every interval (h = 1e-3 of it; 1e-5 of the peak, the O(h²) of the path's curvature)."""
    law = laws["ur5"]
    nodes = law.times
    t = 0.5 * (nodes[:-1] + nodes[1:])
    h = 1e-3 * np.diff(nodes)[:, None]
    at, ahead, behind = (cartesian(plan, law, x) for x in (t, t + h[:, 0], t - h[:, 0]))
    for name, lower in (("velocity", "position"), ("acceleration", "velocity")):
        difference = (getattr(ahead, lower) - getattr(behind, lower)) / (2 * h)
        exact = getattr(at, name)
        np.testing.assert_allclose(difference, exact, rtol=0.0, atol=1e-5 * np.abs(exact).max(), err_msg=name)


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_limits_hold_at_user_and_ten_times_finer_sampling(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], laws: dict[str, NodeLaw], name: str, dt: float
) -> None:
    """Joint velocity, acceleration and effort, solved as ``solve`` does at uniform times, ≤ limit·(1 + 1e-9), and
    some limit is reached (within 1e-6): the law is as fast as the limits allow somewhere."""
    use = utilisation(plan, speed_arms[name], laws[name], laws[name].times_uniform(dt))
    assert use.worst <= 1.0 + EXCESS
    if dt == 1e-4:
        assert use.worst >= 1.0 - 1e-6


def test_limits_hold_at_the_default_grid_where_a_peak_drifts(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """The anthropomorphic arm at the default 3000 intervals: θ3's velocity peaks inside an interval at a point
    that moves towards the interval's start as x changes between refinement rounds; every limit still holds at
    0.1 ms (1e-9 relative). (The refinement once took one probe within the bound, out of a burst, as the peak
    found, and left θ3 4.7e-9 over its limit there.)"""
    arm = speed_arms["anthropomorphic"]
    law = fastest(plan, arm)
    assert utilisation(plan, arm, law, law.times_uniform(1e-4)).worst <= 1.0 + EXCESS


@pytest.mark.parametrize("name", ["scara", "ur5"])
def test_limits_hold_on_both_sides_of_every_node(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], laws: dict[str, NodeLaw], name: str
) -> None:
    """s̈ steps at every node: both one-sided values (1e-10 s either side) hold every limit (1e-9 relative)."""
    law = laws[name]
    t = np.clip(np.concatenate([law.times - 1e-10, law.times + 1e-10]), 0.0, law.duration)
    assert utilisation(plan, speed_arms[name], law, t).worst <= 1.0 + EXCESS


def _polyline_distance(dense: np.ndarray, j: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) distance [m] of each point to the chords of ``dense`` either side of its nearest vertex ``j``."""
    out = np.full(points.shape[0], np.inf)
    for lo in (j - 1, j):
        a, b = dense[np.clip(lo, 0, len(dense) - 1)], dense[np.clip(lo + 1, 0, len(dense) - 1)]
        ab = b - a
        length2 = np.einsum("ij,ij->i", ab, ab)
        f = np.clip(np.einsum("ij,ij->i", points - a, ab) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(a + f[:, None] * ab - points, axis=1))
    return out


def test_positions_on_the_planned_path(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], laws: dict[str, NodeLaw]
) -> None:
    """Every composed position is within 1e-9 m of the plan's own path (its paper-law samples every 0.5 µs: chord
    sag < 1e-12 m), and FK of the solved joints within 1e-9 m of it."""
    dense = plan.sample_uniform(5e-7).position
    tree = cKDTree(dense)
    for name in ("scara", "ur5"):
        arm, law = speed_arms[name], laws[name]
        use = utilisation(plan, arm, law, law.times_uniform(1e-4))
        points = use.solution.samples.position
        _, j = tree.query(points)
        assert _polyline_distance(dense, j, points).max() <= 1e-9
        fk = tool_positions(arm.model, arm.model.createData(), arm.tool_frame_id, use.solution.motion.q)
        np.testing.assert_allclose(fk, arm.to_base(points), rtol=0.0, atol=1e-9)


def test_starts_and_ends_at_rest_with_zero_acceleration(plan: LoopTrajectory, laws: dict[str, NodeLaw]) -> None:
    """ṡ = s̈ = 0 at t = 0 and at the end (1e-12), s runs from 0 to the path's length (1e-12 m), the tool's velocity
    and acceleration vanish there (1e-12)."""
    for law in laws.values():
        at = law.sample([0.0, law.duration])
        np.testing.assert_allclose(at.s, [0.0, plan.length], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(at.sd, 0.0, atol=1e-12)
        np.testing.assert_allclose(at.sdd, 0.0, atol=1e-12)
        ends = cartesian(plan, law, [0.0, law.duration])
        np.testing.assert_allclose(ends.velocity, 0.0, atol=1e-12)
        np.testing.assert_allclose(ends.acceleration, 0.0, atol=1e-12)


def test_reachability_matches_highs_on_the_same_rows(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """The two-pass reachability answer against HiGHS's LP max Σ x_i over the same rows (3 points per interval):
    both feasible (1e-9 of the largest right-hand side), and the same duration to 1e-5 relative, the nodes to 1e-3
    of max x. They are not equal: with rows at interior points (mixing x_i and x_{i+1} with both signs) the
    feasible set is not closed under the pointwise max, so neither the greedy answer nor the LP's is exactly the
    time-optimal one on this grid (measured: durations 1.3e-6 apart, the LP's shorter)."""
    arm = speed_arms["scara"]
    n = 300
    s = np.linspace(0.0, plan.length, n + 1)
    piece = np.clip(np.searchsorted(plan.path.starts, 0.5 * (s[:-1] + s[1:]), side="right") - 1, 0, 4)
    w = np.tile([0.0, 0.5, 1.0], (n, 1))
    kind = kinds(arm.limits, None)
    sigma = (s[:-1, None] + w * np.diff(s)[:, None]).ravel()
    r = rows(joint_path(plan, arm, np.repeat(piece, 3), sigma), arm.limits, kind)
    shape = (n, 3, len(kind))
    A, B, C = (m.reshape(shape) for m in (r.A, r.B, r.C))
    ineq = inequalities(coefficients(np.diff(s), w), A, B, C, kind.lo, kind.hi)
    fix_lo, fix_hi = np.zeros(n + 1), np.full(n + 1, np.inf)
    fix_hi[[0, -1]] = 0.0
    ours = IntervalProblem(ineq).solve(fix_lo, fix_hi)
    # The same rows as one LP: α x_i + β x_{i+1} ≤ γ_hi and −(…) ≤ γ_lo.
    i = np.repeat(np.arange(n), ineq.alpha.shape[1])
    a, b = ineq.alpha.ravel(), ineq.beta.ravel()
    rows_ub, rhs = [], []
    for sign, gamma in ((1.0, ineq.hi.ravel()), (-1.0, ineq.lo.ravel())):
        keep = np.isfinite(gamma)
        m = np.zeros((int(keep.sum()), n + 1))
        m[np.arange(m.shape[0]), i[keep]] = sign * a[keep]
        m[np.arange(m.shape[0]), i[keep] + 1] += sign * b[keep]
        rows_ub.append(m)
        rhs.append(gamma[keep])
    bounds = [(lo, None if hi == np.inf else hi) for lo, hi in zip(fix_lo, fix_hi, strict=True)]
    lp = linprog(-np.ones(n + 1), A_ub=np.vstack(rows_ub), b_ub=np.concatenate(rhs), bounds=bounds, method="highs")
    assert lp.status == 0
    a_ub, b_ub = np.vstack(rows_ub), np.concatenate(rhs)
    for x in (ours, lp.x):
        assert (a_ub @ x - b_ub).max() <= 1e-9 * np.abs(b_ub).max()
    np.testing.assert_allclose(ours, lp.x, rtol=0.0, atol=1e-3 * ours.max())

    def duration(x: np.ndarray) -> float:
        v, d = np.sqrt(np.maximum(x, 0.0)), np.diff(s)
        dt = 2 * d / (v[:-1] + v[1:])
        dt[0], dt[-1] = 3 * d[0] / v[1], 3 * d[-1] / v[-2]  # the constant-jerk end ramps
        return float(dt.sum())

    assert duration(ours) == pytest.approx(duration(lp.x), rel=1e-5)
    assert duration(ours) == pytest.approx(NodeLaw(s=s, x=ours, piece=piece).duration, rel=1e-12)


def test_duration_matches_toppra(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """On the same joint path and limits, the duration is within [0.99, 1.01] of TOPP-RA 0.6.10's at 3000
    gridpoints (which checks limits at its gridpoints only; ours hold between them too)."""
    import toppra  # in the test extra: the check runs in every `make test`
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    arm = speed_arms["scara"]
    piece, s = _everywhere(plan, 3001)
    q = joint_path(plan, arm, piece, s).q
    v, tau = arm.limits.velocity, arm.limits.effort
    model, data = arm.model, arm.model.createData()
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        constraint.JointTorqueConstraint(
            lambda a, b, c: pin.rnea(model, data, a, b, c), np.column_stack([-tau, tau]), np.zeros(3)
        ),
    ]
    grid = np.linspace(0.0, plan.length, 3001)
    traj = algo.TOPPRA(
        cons, toppra.SplineInterpolator(s, q), gridpoints=grid, parametrizer="ParametrizeConstAccel"
    ).compute_trajectory(0, 0)
    ours = fastest(plan, arm, gridpoints=3000).duration
    assert 0.99 <= ours / traj.duration <= 1.01


def test_corner_speed_is_exact_on_the_held_stretches(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """With corner_speed 0.25 m/s and corner_hold 0.02 m the tool speed is 0.25 m/s (1e-9) at 10 µs steps over the
    last 2 cm into M and the first 2 cm out of it, and at both passages of M; the limits still hold (1e-9)."""
    arm = speed_arms["scara"]
    law = fastest(plan, arm, gridpoints=GRID, corner_speed=0.25, corner_hold=0.02)
    held = held_stretches(plan, 0.25, 0.02)
    assert held is not None
    np.testing.assert_allclose(held.stretches, [(0.03, 0.05), (0.12217033, 0.14217033)], atol=1e-8)
    t = law.times_uniform(1e-5)
    samples = cartesian(plan, law, t)
    speed = np.linalg.norm(samples.velocity, axis=1)
    on = np.zeros(t.size, dtype=bool)
    for lo, hi in held.stretches:
        on |= (samples.distance >= lo) & (samples.distance <= hi)
    assert on.sum() > 1000
    np.testing.assert_allclose(speed[on], 0.25, rtol=0.0, atol=1e-9)
    m = np.interp([0.05, held.stretches[1][0]], law.s, law.speed)
    np.testing.assert_allclose(m, 0.25, atol=1e-9)
    assert utilisation(plan, arm, law, t[::10]).worst <= 1.0 + EXCESS
    assert law.duration > fastest(plan, arm, gridpoints=GRID).duration


def test_tool_speed_bound(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """tool_speed_max 0.3 m/s: the tool never exceeds it (1e-9 relative, 10 µs steps), and the law cannot beat the
    length over that speed."""
    law = fastest(plan, speed_arms["cartesian"], gridpoints=GRID, tool_speed_max=0.3)
    samples = cartesian(plan, law, law.times_uniform(1e-5))
    assert np.linalg.norm(samples.velocity, axis=1).max() <= 0.3 * (1 + EXCESS)
    assert law.duration >= plan.length / 0.3


@pytest.fixture(scope="module")
def acc_law(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> NodeLaw:
    return fastest(plan, speed_arms["ur5"], gridpoints=GRID, tool_acc_max=TOOL_ACC)


TOOL_ACC = 20.0  # [m/s²]: the UR5's free law reaches ~105 m/s² on the paper's corner


def test_tool_acceleration_bound_holds_everywhere_and_binds(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], acc_law: NodeLaw
) -> None:
    """tool_acc_max 20 m/s² on the UR5: |p̈| composed from the law ≤ 20·(1 + 1e-9) at 10 µs steps (100× finer than
    the CLI's 1 ms) and on both sides of every node (1e-10 s), where s̈ steps; it binds (some sample within 1e-6
    relative of 20: the straight legs, where the polygon is exact) and costs time; the joint limits still hold at
    0.1 ms (1e-9); the binding list names it once."""
    law = acc_law
    t = np.concatenate(
        [law.times_uniform(1e-5), np.clip(np.concatenate([law.times - 1e-10, law.times + 1e-10]), 0.0, law.duration)]
    )
    a = np.linalg.norm(cartesian(plan, law, t).acceleration, axis=1)
    assert a.max() <= TOOL_ACC * (1 + EXCESS)
    assert a.max() >= TOOL_ACC * (1 - 1e-6)
    assert law.duration > fastest(plan, speed_arms["ur5"], gridpoints=GRID).duration
    assert utilisation(plan, speed_arms["ur5"], law, law.times_uniform(1e-4)).worst <= 1.0 + EXCESS
    assert [(b.joint, b.quantity) for b in law.binding].count(("tool", "tool acceleration")) == 1


def test_tool_acceleration_matches_finite_differences_of_fk(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], acc_law: NodeLaw
) -> None:
    """The tool acceleration the bound limits (the law composed with the path, p′ s̈ + p″ ṡ²) against central
    differences (h = 10 µs) of FK positions of the joints solved at t − h, t, t + h, at the middle of 200 grid
    intervals longer than 4 h (s̈ is constant inside one): 1e-3 m/s² (truncation h²/12 · d⁴p/dt⁴ ≈ 1e-4 m/s² on the
    loop, round-off ≈ 1e-6 m/s²), against |p̈| up to 20 m/s²."""
    arm, law, h = speed_arms["ur5"], acc_law, 1e-5
    mid = 0.5 * (law.times[:-1] + law.times[1:])
    mid = mid[np.diff(law.times) > 4 * h]
    mid = mid[np.linspace(0, mid.size - 1, 200).astype(int)]
    data = arm.model.createData()
    fk = [
        tool_positions(arm.model, data, arm.tool_frame_id, solve_law(plan, arm, law, mid + d).motion.q)
        for d in (-h, 0.0, h)
    ]
    difference = (fk[2] - 2 * fk[1] + fk[0]) / h**2  # base frame
    exact = cartesian(plan, law, mid).acceleration  # world frame
    rotated = arm.to_base(exact) - arm.to_base(np.zeros_like(exact))
    assert np.linalg.norm(exact, axis=1).max() > 0.5 * TOOL_ACC
    np.testing.assert_allclose(difference, rotated, rtol=0.0, atol=1e-3)


@pytest.mark.parametrize("sides", [4, 16])
def test_tool_acceleration_rows_are_an_inscribed_polygon(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], sides: int
) -> None:
    """The rows of the bound at 500 points of the path, at random (s̈, ṡ²): the largest |row| over the polygon's
    normals lies in [cos(π/2n), 1] × |p′ s̈ + p″ ṡ²| (1e-12 relative), with p̈ computed in 3-D from the path's own
    p′, p″: every row within a_max·cos(π/2n) implies |p̈| ≤ a_max, and a direction along a vertex loses nothing."""
    piece, s = _everywhere(plan, 500)
    samples = joint_path(plan, speed_arms["ur5"], piece, s)
    kind = kinds(speed_arms["ur5"].limits, None, 1.0, sides)
    acc = [r for r, q in enumerate(kind.quantity) if q == "tool acceleration"]
    r = rows(samples, speed_arms["ur5"].limits, kind)
    rng = np.random.default_rng(7)
    u, x = rng.normal(0.0, 10.0, s.size), rng.uniform(0.0, 2.0, s.size)
    p_dd = samples.tangent * u[:, None] + samples.curvature * x[:, None]
    norm = np.linalg.norm(p_dd, axis=1)
    largest = np.abs(r.values(u, x)[:, acc]).max(axis=1)
    assert np.all(largest <= norm * (1 + 1e-12))
    assert np.all(largest >= norm * np.cos(np.pi / (2 * sides)) * (1 - 1e-12))
    assert np.allclose(kind.hi[acc], np.cos(np.pi / (2 * sides)), rtol=0.0, atol=1e-15)


def test_reachability_polygons_against_highs_per_interval(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """The controllable sets of the solver's own grid (with its short end ramps, where |α| ≈ |β| ≈ 10⁷ leave a
    sliver between nearly parallel rows) against HiGHS maximising and minimising x_i over interval i's rows with
    x_{i+1} in the next set, on the first and last 8 intervals and 40 others: the same bounds to 1e-9 of max x
    (a corrupted sliver polygon once gave 1.7 m²/s² where the LP gives 1.4e-5)."""
    from loopkin.speedlaw.grid import evaluate, grid
    from loopkin.speedlaw.joint_path import JointPathSolver

    arm = speed_arms["anthropomorphic"]
    s, piece = grid(plan, 3000, None)  # the default grid: its end ramps are the shortest intervals
    kind = kinds(arm.limits, None)
    w0 = np.array([0.0, 1.0, 0.5])
    A, B, C = evaluate(JointPathSolver(plan, arm), s, piece, w0, arm.limits, kind)
    n = s.size - 1
    ineq = inequalities(coefficients(np.diff(s), np.tile(w0, (n, 1))), A, B, C, kind.lo, kind.hi)
    fix_lo, fix_hi = np.zeros(n + 1), np.full(n + 1, np.inf)
    fix_hi[[0, -1]] = 0.0
    lo, hi = IntervalProblem(ineq).controllable(fix_lo, fix_hi)
    picked = np.unique(np.concatenate([np.arange(8), np.arange(n - 8, n), np.linspace(8, n - 9, 40).astype(int)]))
    for i in picked:
        a, b = ineq.alpha[i], ineq.beta[i]
        keep_hi, keep_lo = np.isfinite(ineq.hi[i]), np.isfinite(ineq.lo[i])
        m = np.vstack([np.column_stack([a, b])[keep_hi], -np.column_stack([a, b])[keep_lo]])
        rhs = np.concatenate([ineq.hi[i][keep_hi], ineq.lo[i][keep_lo]])
        bounds = [(0.0, None if fix_hi[i] == np.inf else fix_hi[i]), (lo[i + 1], hi[i + 1])]
        got = []
        for sign in (-1.0, 1.0):
            lp = linprog([sign, 0.0], A_ub=m, b_ub=rhs, bounds=bounds, method="highs")
            assert lp.status == 0
            got.append(lp.x[0])
        np.testing.assert_allclose([hi[i], lo[i]], got, rtol=0.0, atol=1e-9 * hi.max(), err_msg=f"interval {i}")


def test_binding_names_the_active_limits(laws: dict[str, NodeLaw], plan: LoopTrajectory) -> None:
    """SCARA: θ1's effort binds (as it does the paper's law), with stretches inside the path."""
    binding = {(a.joint, a.quantity): a for a in laws["scara"].binding}
    assert ("theta1", "effort") in binding
    for active in binding.values():
        for lo, hi in active.stretches:
            assert 0.0 <= lo < hi <= plan.length + 1e-12


@pytest.mark.parametrize(
    ("options", "parameter"),
    [
        ({"corner_speed": -1.0}, "corner_speed"),
        ({"corner_speed": float("nan")}, "corner_speed"),
        ({"corner_speed": float("inf")}, "corner_speed"),
        ({"corner_hold": 0.01}, "corner_hold"),
        ({"corner_speed": 0.25, "corner_hold": 0.04}, "corner_hold"),  # the leg out of M is 0.03 m
        ({"corner_speed": 0.25, "corner_hold": -0.01}, "corner_hold"),
        ({"corner_speed": 50.0}, "corner_speed"),  # above what the limits allow at M
        ({"tool_speed_max": 0.0}, "tool_speed_max"),
        ({"tool_acc_max": 0.0}, "tool_acc_max"),
        ({"tool_acc_max": -1.0}, "tool_acc_max"),
        ({"tool_acc_max": float("nan")}, "tool_acc_max"),
        ({"tool_acc_max": float("inf")}, "tool_acc_max"),
        ({"gridpoints": 1}, "gridpoints"),
    ],
)
def test_bad_input_names_the_parameter(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], options: dict[str, float], parameter: str
) -> None:
    with pytest.raises(InvalidInput) as caught:
        fastest(plan, speed_arms["scara"], **{"gridpoints": 200, **options})  # type: ignore[arg-type]
    assert caught.value.parameter == parameter
    assert "\n" not in caught.value.message


def test_corner_speed_above_the_limits_names_the_joint(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    with pytest.raises(InvalidInput, match=r"corner_speed: 50 m/s is above what theta\d (velocity|effort) limit"):
        fastest(plan, speed_arms["scara"], gridpoints=200, corner_speed=50.0)


def test_corner_speed_without_a_loop_corner(speed_arms: dict[str, Arm]) -> None:
    blend = plan_polyline(list(CORNER), "blend", vmax=VMAX, radius=0.005)
    with pytest.raises(InvalidInput, match="corner_speed: the path has no loop corner"):
        fastest(blend, speed_arms["scara"], gridpoints=200, corner_speed=0.25)


def test_gravity_beyond_the_effort_limit_is_a_one_line_error(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """An effort limit below the arm's own weight: no motion exists, and the error names the joint and limit."""
    arm = speed_arms["anthropomorphic"]
    weak = dataclasses.replace(arm.limits, effort=np.array([150.0, 1.0, 1.0]))
    with pytest.raises(SpeedLawInfeasible) as caught:
        fastest(plan, arm, gridpoints=200, limits=weak)
    assert caught.value.quantity == "effort"
    assert caught.value.joint in ("theta2", "theta3")
    assert "\n" not in caught.value.message


# --- The jerk-limited law (sequential LP on a C¹ x(s); :mod:`loopkin.speedlaw.jerk`) -----------------------------

JERK_GRID = 80


@pytest.fixture(scope="module")
def panda() -> Arm:
    return load_arm("panda")


@pytest.fixture(scope="module")
def clothoid_plan() -> PolylinePlan:
    return plan_polyline(list(CORNER), "loop", vmax=VMAX, delta=DELTA, transition="clothoid")


@pytest.fixture(scope="module")
def jerk_laws(plan: LoopTrajectory, clothoid_plan: PolylinePlan, panda: Arm) -> dict[str, SmoothLaw]:
    return {
        "corner": fastest_jerk(plan, panda, gridpoints=JERK_GRID),
        "clothoid": fastest_jerk(clothoid_plan, panda, gridpoints=JERK_GRID),
    }


@pytest.mark.parametrize("which", ["corner", "clothoid"])
def test_jerk_law_holds_the_pandas_table_at_fine_sampling(
    plan: LoopTrajectory, clothoid_plan: PolylinePlan, panda: Arm, jerk_laws: dict[str, SmoothLaw], which: str
) -> None:
    """The Panda's own table (velocity, acceleration, jerk, effort) at 20 µs steps: ≤ limit·(1 + 1e-9), q‴ by
    differences of the chain's q″; acceleration or jerk reaches its limit somewhere (within 1 %)."""
    path = plan if which == "corner" else clothoid_plan
    law = jerk_laws[which]
    use = jerk_use(path, panda, law, law.times_uniform(2e-5))
    assert use.worst <= 1.0 + EXCESS
    assert max(use.ratio["acceleration"].max(), use.ratio["jerk"].max()) >= 0.99


def test_jerk_law_is_checked_by_solve_too(plan: LoopTrajectory, panda: Arm, jerk_laws: dict[str, SmoothLaw]) -> None:
    """The same law composed and solved as ``solve`` does (numerical IK, J⁻¹ chain): velocity, acceleration and
    effort ≤ limit·(1 + 1e-9) at 0.1 ms."""
    law = jerk_laws["corner"]
    assert utilisation(plan, panda, law, law.times_uniform(1e-4)).worst <= 1.0 + EXCESS


def test_jerk_law_comes_to_rest_at_curvature_steps(
    plan: LoopTrajectory, clothoid_plan: PolylinePlan, jerk_laws: dict[str, SmoothLaw]
) -> None:
    """Without clothoids q″ steps at T1 and T2, so the law stops there (ṡ = 0 at those s, 1e-12 m/s); with them it
    runs through (ṡ > 0 everywhere inside the path)."""
    law = jerk_laws["corner"]
    t1t2 = plan.sample(plan.acceleration_jumps).distance
    np.testing.assert_allclose(np.interp(t1t2, law.s, np.sqrt(law.x)), 0.0, atol=1e-12)
    smooth = jerk_laws["clothoid"]
    assert np.all(smooth.x[1:-1] > 0.0)


def test_jerk_law_acceleration_is_continuous_and_derivatives_match(jerk_laws: dict[str, SmoothLaw]) -> None:
    """s̈ is continuous at every node (1e-6 of its peak across ±1e-9 s); ṡ, s̈, s⃛ match central differences of s, ṡ,
    s̈ at interval middles (h = 1e-4 of the interval; 1e-5 of each rate's peak)."""
    law = jerk_laws["clothoid"]
    nodes = law.times[1:-1]
    left, right = law(nodes - 1e-9, 2), law(nodes + 1e-9, 2)
    peak = np.abs(law(law.times_uniform(1e-4), 2)).max()
    np.testing.assert_allclose(left, right, rtol=0.0, atol=1e-6 * peak)
    t = 0.5 * (law.times[:-1] + law.times[1:])
    h = 1e-4 * np.diff(law.times)
    for order in range(3):
        difference = (law(t + h, order) - law(t - h, order)) / (2 * h)
        exact = law(t, order + 1)
        np.testing.assert_allclose(difference, exact, rtol=0.0, atol=1e-5 * np.abs(exact).max(), err_msg=str(order))


def test_jerk_law_needs_a_jerk_limit(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    with pytest.raises(InvalidInput, match="limits: no joint has a jerk limit"):
        fastest_jerk(plan, speed_arms["scara"], gridpoints=JERK_GRID)


# --- The hook for solve/fit: a plan retimed by the law runs through solve_arm unchanged ---------------------------


@pytest.mark.parametrize("name", ["scara", "ur5"])
def test_solve_passes_every_check_on_the_fastest_law(
    plan: LoopTrajectory, speed_arms: dict[str, Arm], laws: dict[str, NodeLaw], name: str
) -> None:
    """``solve_arm`` with its cross-checks (FK, IK, tool motion, finite differences of q̇ and q̈, gravity, CRBA, power
    balance) and its own limit check (≤ limit, no tolerance) passes on the retimed plan at 0.1 ms, FK on the path."""
    arm = speed_arms[name]
    tp = timed(plan, laws[name])
    solution = solve_arm(tp, tp.sample_uniform(1e-4), arm, validate=True, enforce_limits=True)
    assert solution.passed, [c.name for c in solution.checks if not c.passed]


def test_solve_passes_every_check_on_the_jerk_law(
    plan: LoopTrajectory, panda: Arm, jerk_laws: dict[str, SmoothLaw]
) -> None:
    """The Panda's jerk-limited law through ``solve_arm`` at 1 ms: every cross-check and the limit check, joint jerk
    by the pipeline's own differences included (the acceleration is continuous: no jerk impulse)."""
    tp = timed(plan, jerk_laws["corner"])
    assert tp.acceleration_jumps.size == 0
    solution = solve_arm(tp, tp.sample_uniform(1e-3), panda, validate=True, enforce_limits=True)
    assert solution.passed, [c.name for c in solution.checks if not c.passed]


def test_reachability_updates_match_a_fresh_solve(plan: LoopTrajectory, speed_arms: dict[str, Arm]) -> None:
    """The refinement's incremental path (rows of some intervals replaced, the per-interval columns rebuilt only
    there, unchanged stretches of both passes copied from the last answer) gives the answer a fresh problem on the
    same rows gives, to 1e-12 relative of max x; with a fixed stretch of nodes (a held corner speed) too."""
    arm = speed_arms["ur5"]
    n = 400
    s = np.linspace(0.0, plan.length, n + 1)
    piece = np.clip(np.searchsorted(plan.path.starts, 0.5 * (s[:-1] + s[1:]), side="right") - 1, 0, 4)
    w = np.tile([0.0, 1.0, 0.5, 0.25, 0.75], (n, 1))
    kind = kinds(arm.limits, None)
    sigma = (s[:-1, None] + w * np.diff(s)[:, None]).ravel()
    r = rows(joint_path(plan, arm, np.repeat(piece, w.shape[1]), sigma), arm.limits, kind)
    shape = (n, w.shape[1], len(kind))
    A, B, C = (m.reshape(shape) for m in (r.A, r.B, r.C))
    use = np.zeros(shape, dtype=bool)
    use[:, :2] = True  # both ends first, as the solver starts

    def ineq(index: np.ndarray) -> Inequalities:
        part = coefficients(np.diff(s), w[index], index)
        return inequalities(part, A[index], B[index], C[index], kind.lo, kind.hi, use[index])

    for fixed in (False, True):
        fix_lo, fix_hi = np.zeros(n + 1), np.full(n + 1, np.inf)
        fix_hi[[0, -1]] = 0.0
        if fixed:
            free = IntervalProblem(ineq(np.arange(n))).solve(fix_lo, fix_hi)
            fix_lo[150:171] = fix_hi[150:171] = 0.5 * free[150:171].min()
        problem = IntervalProblem(ineq(np.arange(n)))
        problem.solve(fix_lo, fix_hi)
        for index in (np.arange(3, n, 7), np.arange(200, 260), np.array([0, n - 1])):
            use[index, 2:] = True
            problem.update(index, ineq(index))
            ours = problem.solve(fix_lo, fix_hi)
            fresh = IntervalProblem(ineq(np.arange(n))).solve(fix_lo, fix_hi)
            np.testing.assert_allclose(ours, fresh, rtol=0.0, atol=1e-12 * fresh.max())
        use[:, 2:] = False


def test_jerk_check_reuses_the_path_for_a_slowed_law(
    plan: LoopTrajectory, panda: Arm, jerk_laws: dict[str, SmoothLaw]
) -> None:
    """The final check's shortcut: the law slowed uniformly (x, x′ × 0.9) reaches the first check's arc lengths at
    its own check times, so that check's joint path is reused (the same object) and gives the ratios (value /
    limit) a fresh check gives within 1e-9 of the limit (a joint at rest shows round-off, 1e-16, either way); a
    check at other times is solved anew."""
    law = jerk_laws["corner"]
    first = jerk_use(plan, panda, law, check_times(law))
    slow = dataclasses.replace(law, x=law.x * 0.9, d=law.d * 0.9, scale=law.scale * 0.9)
    reused = jerk_use(plan, panda, slow, check_times(slow), path=first.path)
    fresh = jerk_use(plan, panda, slow, check_times(slow))
    assert reused.path is first.path and fresh.path is not first.path
    for q in fresh.ratio:
        np.testing.assert_allclose(reused.ratio[q], fresh.ratio[q], rtol=0.0, atol=1e-9)
    other = jerk_use(plan, panda, law, law.times_uniform(1e-3), path=first.path)
    assert other.path is not first.path
