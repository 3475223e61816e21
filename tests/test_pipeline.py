"""The whole chain on the paper's example for all three arms: every cross-check passes with its tolerance, and the
checks themselves catch a wrong answer."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from loopkin import JointLimitExceeded, plan_loop
from loopkin.ik.registry import path_ik
from loopkin.pipeline import solve_arm, stage_checks
from loopkin.robots import ARM_NAMES, load_arm
from paper_corner import CORNER, DELTA, VMAX


@pytest.fixture(scope="module")
def plan():
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


@pytest.fixture(scope="module")
def samples(plan):
    return plan.sample_uniform(0.001)


@pytest.fixture(scope="module", params=ARM_NAMES)
def solution(request, plan, samples):
    return solve_arm(plan, samples, load_arm(request.param))


def test_every_check_passes_on_the_paper_example(solution):
    names = {c.name for c in solution.checks}
    assert names == {
        "fk_position",
        "numerical_ik_warm",
        "numerical_ik_cold",
        "fk_velocity",
        "fk_acceleration",
        "fd_qd",
        "fd_qdd",
        "rnea_gravity",
        "rnea_crba",
        "power_balance",
    }
    failed = [(c.name, c.max_error, c.tolerance) for c in solution.checks if not c.passed]
    assert failed == []
    fk = next(c for c in solution.checks if c.name == "fk_position")
    assert fk.tolerance == 1e-12  # the target [m]


def test_tool_follows_the_plan_in_the_world_frame(solution, samples):
    # FK(q) mapped back through the base pose: 1e-12 m, rounding of O(1 m) coordinates.
    np.testing.assert_allclose(solution.tool_world, samples.position, atol=1e-12)


def test_joint_velocities_match_fine_finite_differences(solution, plan, samples):
    """Independent of the sample grid: analytic IK at t ± h, h = 1e-6 s, away from T1 and T2."""
    from loopkin.ik.analytic import solve_path

    arm = solution.arm
    h = 1e-6
    t = samples.t[5:-5:7]
    t = t[np.min(np.abs(t[:, None] - plan.timing.boundaries[[2, 3]]), axis=1) > 2 * h]
    q_plus = solve_path(arm, plan.sample(t + h).position, t + h, solution.branch)
    q_minus = solve_path(arm, plan.sample(t - h).position, t - h, solution.branch)
    fd = (q_plus - q_minus) / (2 * h)
    idx = np.searchsorted(samples.t, t)
    # Central difference with h = 1e-6 s: truncation h²/6·|q'''| < 1e-9, rounding eps·|q|/h ≈ 1e-9.
    np.testing.assert_allclose(fd, solution.motion.qd[idx], atol=1e-7)


def test_cartesian_torques_match_the_closed_form(plan, samples):
    """For the PPP arm, RNEA must reduce to Newton's law per axis: τ1 = m₁(λ̈1 + g), τ2 = m₂ λ̈2, τ3 = m₃ λ̈3, with
    m_k the mass carried by joint k (the sum of the URDF link masses beyond it)."""
    sol = solve_arm(plan, samples, load_arm("cartesian"))
    model = sol.arm.model
    masses = [inertia.mass for inertia in model.inertias]
    carried = [sum(masses[j:]) for j in range(1, 4)]  # joint k carries the links k … end
    q_dd = sol.motion.qdd
    g = 9.81
    # Axis signs: λ1 moves the tool along +z, λ2 along +y, λ3 along −x (Eqs. 27-29); τ is along each joint axis.
    expected = np.column_stack([carried[0] * (q_dd[:, 0] + g), carried[1] * q_dd[:, 1], carried[2] * q_dd[:, 2]])
    np.testing.assert_allclose(sol.tau, expected, rtol=1e-12, atol=1e-10)  # [N]


def test_checks_catch_a_wrong_answer(plan, samples):
    """Each check is sensitive: a small error in q̇, q̈ or τ makes the matching check fail."""
    sol = solve_arm(plan, samples, load_arm("scara"), validate=False)
    arm, m = sol.arm, sol.motion
    data = arm.model.createData()
    rotation = arm.base_rotation
    args = (arm.to_base(samples.position), samples.velocity @ rotation, samples.acceleration @ rotation)

    def failed(motion, tau):
        stage = path_ik(arm, "free", None)  # the paper's closed form, as solve_arm chose
        return {c.name for c in stage_checks(plan, arm, stage, None, data, motion, tau, *args) if not c.passed}

    assert failed(m, sol.tau) == set()
    bad_qd = dataclasses.replace(m, qd=m.qd * (1 + 1e-3))
    assert {"fk_velocity", "fd_qd"} <= failed(bad_qd, sol.tau)
    # The grid check of q̈ resolves O(dt²) ≈ 2e-2 rad/s² at dt = 1 ms (its tolerance); 0.05 rad/s² is 0.2 % of
    # the peak q̈. The FK acceleration check resolves 1e-8 m/s².
    bad_qdd = dataclasses.replace(m, qdd=m.qdd + 0.05)
    assert {"fk_acceleration", "fd_qdd"} <= failed(bad_qdd, sol.tau)
    # CRBA resolves 1e-9 of |τ|; the power balance, a grid check like fd_qdd, about 1e-3 of the peak power.
    assert "rnea_crba" in failed(m, sol.tau * (1 + 1e-6))
    assert {"rnea_crba", "power_balance"} <= failed(m, sol.tau * (1 + 1e-2))


def test_rnea_gravity_in_a_rotated_base():
    """Gravity is world −z expressed in the base frame: a base turned about the vertical leaves it −z, a tilted one
    does not, and RNEA at rest then equals the generalized gravity of the tilted model."""
    turned = load_arm("scara", pin.SE3(pin.rpy.rpyToMatrix(0, 0, 1.0), np.zeros(3)))
    np.testing.assert_allclose(turned.model.gravity.linear, [0, 0, -9.81], atol=1e-15)
    tilted = load_arm("scara", pin.SE3(pin.rpy.rpyToMatrix(0.3, 0, 0), np.zeros(3)))
    np.testing.assert_allclose(tilted.model.gravity.linear, tilted.base_rotation.T @ [0, 0, -9.81], atol=1e-15)


def test_joint_limit_violation_is_reported(plan):
    fast = plan_loop(*CORNER, vmax=8 * VMAX, delta=DELTA)  # 8× the paper's speed: θ3 of the RRR arm > 180°/s
    with pytest.raises(JointLimitExceeded) as info:
        solve_arm(fast, fast.sample_uniform(0.001), load_arm("anthropomorphic"), validate=False)
    error = info.value
    assert error.quantity in ("velocity", "effort") and abs(error.value) > error.limit
    assert error.joint in load_arm("anthropomorphic").joint_names and 0 <= error.t <= fast.timing.t_e


def test_gravity_check_catches_a_wrong_torque_stage(monkeypatch, plan, samples):
    """The gravity check runs loopkin's own torque stage: one that works on a stale model (here: gravity of a
    base tilted by 0.3 rad, what a pool cached for another model would give) fails it, although every Pinocchio
    routine is right."""
    import loopkin.dynamics as dynamics
    from loopkin.crosschecks import check_gravity

    arm = load_arm("scara")
    q = solve_arm(plan, samples, arm, validate=False).motion.q
    good = check_gravity(arm.model, arm.model.createData(), q)
    assert good.passed and good.max_error <= 1e-12  # [N·m|N] same algorithm on the same model
    stale = pin.Model(arm.model)
    stale.gravity = pin.Motion(pin.rpy.rpyToMatrix(0.3, 0, 0) @ stale.gravity.linear, np.zeros(3))
    monkeypatch.setattr(dynamics, "_pool", lambda model, threads: pin.ModelPool(stale, threads))
    bad = check_gravity(arm.model, arm.model.createData(), q)
    assert not bad.passed and bad.max_error > 1e-3  # [N·m|N] ~0.3 of the gravity torque


def test_joint_jerk_from_qdd_against_a_closed_form():
    """joint_jerk_from_qdd on q̈(t) = (sin 3t, t³) with a break at t = 0.5 s, where the second joint's q̈ jumps by
    +1 (the sample at the break belongs to the piece before it): q‴ = (3 cos 3t, 3t²) at every sample, one-sided
    next to the break and the ends (error O(h²) ≈ 1e-9 of the
    peaks at h = 1e-4 × 0.5 s), and the jump found at the break on the second joint only."""
    from loopkin.joint_motion import JERK_STEP, joint_jerk_from_qdd

    def qdd_at(times):
        return np.column_stack([np.sin(3 * times), times**3 + (times > 0.5)])  # the join's value: the left side's

    t = np.linspace(0.0, 1.0, 201)
    breaks = np.array([0.0, 0.5, 1.0])
    jj = joint_jerk_from_qdd(t, breaks, 0.5, np.array([0.5]), qdd_at)
    exact = np.column_stack([3 * np.cos(3 * t), 3 * t**2])
    h = JERK_STEP * 0.5
    # Central differences err by h² q⁽⁵⁾/6, one-sided ones by h² q⁽⁵⁾/3: ≤ 27 h²/3 ≈ 2e-8; round-off ~1e-16 / h.
    np.testing.assert_allclose(jj.jerk, exact, rtol=0, atol=27 * h**2 / 3 + 1e-10)
    np.testing.assert_allclose(jj.jumps, [[0.0, 1.0]], rtol=0, atol=1e-6)  # q̈ taken 1e-9 × 0.5 s either side
    assert jj.impulsive.tolist() == [[False, True]]
