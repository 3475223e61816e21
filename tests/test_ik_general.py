"""The general numerical IK (``loopkin.ik.general``): the batched path solver against the one-sample-at-a-time
solver and against Pinocchio FK, the batched SE(3) log against ``pin.log3``, and the cold solver's starts, limits
and time budget."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import pytest

from loopkin.errors import InvalidInput
from loopkin.ik import general
from loopkin.ik.general import (
    TOL_ORIENTATION,
    TOL_POSITION,
    ColdSeeds,
    cold_seeds,
    log3_batch,
    solve_task_cold,
    solve_task_path,
    wrap_into_limits,
)
from loopkin.ik.tasks import Orientation, ToolTask, make_task
from loopkin.pipeline import tool_task
from loopkin.robots import Arm, load_arm
from loopkin.trajectory import CartesianSamples, plan_loop
from paper_corner import CORNER, DELTA, VMAX

#: Two converged solutions of the same square system (each within 1e-12 m / 1e-11 rad of the target) differ by
#: about cond(J)·1e-12; 1e-10 rad leaves two orders for the conditioning of a useful path (cond ≤ 1e3 here).
SAME_SOLUTION = 1e-10  # [rad]


@pytest.fixture(scope="module")
def ur5() -> Arm:
    return load_arm("ur5")


@pytest.fixture(scope="module")
def panda() -> Arm:
    return load_arm("panda")


def _fk_errors(arm: Arm, task: ToolTask, q: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation-angle [rad] errors of Pinocchio FK at ``q`` (N, nq) against the targets."""
    data = arm.model.createData()
    ep, eo = np.empty(len(q)), np.empty(len(q))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(arm.model, data, qk)
        placement = data.oMf[arm.tool_frame_id]
        ep[k] = np.linalg.norm(placement.translation - targets[k])
        eo[k] = np.linalg.norm(pin.log3(task.rotation.T @ placement.rotation))
    return ep, eo


def _path(arm: Arm, samples: CartesianSamples) -> tuple[ToolTask, np.ndarray]:
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    return tool_task(plan, arm, Orientation(), "fixed"), arm.to_base(samples.position)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_batched_path_matches_one_sample_at_a_time_and_fk(
    name: str, ur5: Arm, panda: Arm, paper_samples: CartesianSamples
) -> None:
    """On the paper's path (815 samples, 6-D task): the batched blocks (predict) and the plain one-sample-at-a-time
    solver (no predictor, no blocks) give the same q to 1e-10 rad, every sample succeeds, FK of the result is within
    the stated tolerances (1e-10 m, 1e-9 rad), and the Panda's held joint stays exactly at home."""
    arm = ur5 if name == "ur5" else panda
    task, targets = _path(arm, paper_samples)
    home = np.array(arm.spec.neutral)
    fast = solve_task_path(arm.model, arm.tool_frame_id, task, targets, home)
    plain = solve_task_path(arm.model, arm.tool_frame_id, task, targets, home, predict=False)
    assert fast.all_converged and plain.all_converged
    np.testing.assert_allclose(fast.q, plain.q, rtol=0, atol=SAME_SOLUTION)
    ep, eo = _fk_errors(arm, task, fast.q, targets)
    assert ep.max() <= TOL_POSITION and eo.max() <= TOL_ORIENTATION
    np.testing.assert_allclose(fast.position_error, ep, rtol=0, atol=1e-15)  # the reported errors are FK's
    for j in task.held_q:
        assert np.all(fast.q[:, j] == home[j])
    # the predictor works: most samples take one or two Newton steps (without it a warm start takes two or more)
    assert np.median(fast.iterations) <= 2


def test_path_recovers_after_a_jump_and_reports_an_unreachable_sample(
    ur5: Arm, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A straight path with a 0.2 m jump in the middle and one sample 5 m away. The jump is beyond Newton's steps:
    the damped solver takes that sample, the history restarts there (a quadratic extrapolation across the jump
    walks joints through whole turns), and the result equals the one-sample-at-a-time solver's to 1e-10 rad and
    stays within ±2π. The unreachable sample is reported as failed with its remaining error, not hidden."""
    task = make_task(ur5.model, "fixed", np.diag([1.0, -1.0, -1.0]), ur5.spec.hold_order, ur5.spec.neutral)
    data = ur5.model.createData()
    home = np.array(ur5.spec.neutral)
    pin.framesForwardKinematics(ur5.model, data, home)
    p0 = data.oMf[ur5.tool_frame_id].translation.copy()
    s = np.linspace(0.0, 0.1, 120)
    points = p0 + np.outer(s, [0.0, 1.0, 0.0])
    points[60:] += [0.2, 0.0, 0.0]
    damped: list[int] = []
    solve = general.damped_solve

    def spy(kin: object, goal: np.ndarray, *args: object) -> object:
        damped.append(int(np.argmin(np.linalg.norm(points - goal, axis=1))))
        return solve(kin, goal, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(general, "damped_solve", spy)
    fast = solve_task_path(ur5.model, ur5.tool_frame_id, task, points, home)
    assert 60 in damped
    plain = solve_task_path(ur5.model, ur5.tool_frame_id, task, points, home, predict=False)
    assert fast.all_converged and plain.all_converged
    np.testing.assert_allclose(fast.q, plain.q, rtol=0, atol=SAME_SOLUTION)
    assert np.abs(fast.q).max() <= 2 * np.pi
    far = points.copy()
    far[80] = [5.0, 0.0, 0.0]
    bad = solve_task_path(ur5.model, ur5.tool_frame_id, task, far, home)
    assert not bad.success[80] and bad.position_error[80] > 1.0  # the UR5 reaches about 0.9 m
    assert bad.success[:80].all()


def test_batched_log3_matches_pinocchio() -> None:
    """log3_batch against pin.log3 on random rotations of every size of angle: tiny (1e-14..1e-6 rad, where the
    series branch works), generic, and within 1e-6 of π (the pin.log3 branch); to 1e-12 rad (round-off of a 3×3
    product of O(1) entries, amplified near π)."""
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    angles = np.concatenate(
        [10.0 ** rng.uniform(-14, -6, 100), rng.uniform(0.0, np.pi, 200), np.pi - 10.0 ** rng.uniform(-9, -6, 100)]
    )
    R = np.stack([pin.exp3(a * u) for a, u in zip(angles, axes, strict=True)])
    expected = np.stack([pin.log3(r) for r in R])
    np.testing.assert_allclose(log3_batch(R), expected, rtol=0, atol=1e-12)


def test_cold_solver_fails_explicitly_within_its_budget(ur5: Arm) -> None:
    """An unreachable pose (5 m away): no solution, the best attempt's errors returned (> 1 m), and the call returns
    after its 50 ms budget plus at most one step (without the budget it would restart forever; 0.5 s of slack for a
    loaded machine), by wall time and by CPU time."""
    task = make_task(ur5.model, "fixed", np.eye(3), ur5.spec.hold_order, ur5.spec.neutral)
    data = ur5.model.createData()
    cold_seeds(ur5.model, ur5.tool_frame_id, task)  # built before the clock starts, as the budget says
    start = time.perf_counter()
    _, ok, iterations, ep, _ = solve_task_cold(
        ur5.model, data, ur5.tool_frame_id, task, [5.0, 0.0, 0.0], ur5.spec.neutral, budget=0.05
    )
    elapsed = time.perf_counter() - start
    assert not ok and ep > 1.0 and iterations > 0
    assert 0.05 <= elapsed <= 0.55
    # the same with a budget of this thread's CPU time (what the benchmark also reports)
    start = time.thread_time()
    _, ok, *_ = solve_task_cold(
        ur5.model, data, ur5.tool_frame_id, task, [5.0, 0.0, 0.0], ur5.spec.neutral, budget=0.05, clock=time.thread_time
    )
    assert not ok and 0.05 <= time.thread_time() - start <= 0.55
    with pytest.raises(InvalidInput, match="budget"):
        solve_task_cold(ur5.model, data, ur5.tool_frame_id, task, [0.3, 0.0, 0.3], ur5.spec.neutral, budget=0.0)


def test_cold_solver_on_the_panda_holds_the_joint_and_lands_within_limits(panda: Arm) -> None:
    """Cold 6-D IK on the Panda (joint 3 held at home) for 20 poses FK'd from random configurations within its
    limits (held joint at home): every pose solved (1 s budget each so load cannot fail it), FK within 1e-10 m and
    1e-9 rad, the held joint exactly at home, every joint within its position limits."""
    model = panda.model
    home = np.array(panda.spec.neutral)
    probe = make_task(model, "fixed", np.eye(3), panda.spec.hold_order, home)
    rng = np.random.default_rng(11)
    q_true = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, (20, model.nq))
    q_true[:, list(probe.held_q)] = home[list(probe.held_q)]
    data = model.createData()
    for k, qk in enumerate(q_true):
        pin.framesForwardKinematics(model, data, qk)
        placement = data.oMf[panda.tool_frame_id]
        task = make_task(model, "fixed", placement.rotation.copy(), panda.spec.hold_order, home)
        target = placement.translation.copy()
        q, ok, *_ = solve_task_cold(model, data, panda.tool_frame_id, task, target, home, budget=1.0, seed=k)
        assert ok
        ep, eo = _fk_errors(panda, task, q[None], target[None])
        assert ep[0] <= TOL_POSITION and eo[0] <= TOL_ORIENTATION
        assert all(q[j] == home[j] for j in task.held_q)
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)


def test_seed_table_is_fixed_within_limits_and_cached(ur5: Arm) -> None:
    """The seed table: the same stream every time (built twice, equal), every seed within the joint limits clipped
    to ±π, its features the FK of its seeds; cold_seeds returns one table per model and task structure."""
    task = make_task(ur5.model, "fixed", np.eye(3), ur5.spec.hold_order, ur5.spec.neutral)
    a = ColdSeeds(ur5.model, ur5.tool_frame_id, task, count=64)
    b = ColdSeeds(ur5.model, ur5.tool_frame_id, task, count=64)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.all(np.abs(a.q) <= np.pi)
    data = ur5.model.createData()
    pin.framesForwardKinematics(ur5.model, data, a.q[5])
    placement = data.oMf[ur5.tool_frame_id]
    np.testing.assert_allclose(a.features[5, :3], placement.translation / general.SEED_LENGTH, rtol=0, atol=1e-15)
    other = make_task(ur5.model, "fixed", np.diag([1.0, -1.0, -1.0]), ur5.spec.hold_order, ur5.spec.neutral)
    assert cold_seeds(ur5.model, ur5.tool_frame_id, task) is cold_seeds(ur5.model, ur5.tool_frame_id, other)


def test_wrap_into_limits() -> None:
    """Revolute coordinates outside their limits move by 2π turns into them; a prismatic one cannot, and the result
    says so."""
    revolute = np.array([True, True, False])
    lower, upper = np.array([-np.pi, 0.0, 0.0]), np.array([np.pi, 2.0, 1.0])
    q = np.array([7.0, -5.0, 0.5])
    assert wrap_into_limits(q, revolute, lower, upper)
    np.testing.assert_allclose(q, [7.0 - 2 * np.pi, -5.0 + 2 * np.pi, 0.5], rtol=0, atol=1e-15)
    q = np.array([0.0, 1.0, 1.5])
    assert not wrap_into_limits(q, revolute, lower, upper)
    q = np.array([0.0, 3.0, 0.5])  # 3 - 2π < 0: no turn brings it into [0, 2]
    assert not wrap_into_limits(q, revolute, lower, upper)


@pytest.mark.parametrize("mode", ["fixed", "axis", "free"])
def test_batched_evaluation_matches_the_single_one(mode: str, panda: Arm) -> None:
    """The batched task error and Jacobian (placements as [R column-major, p] rows, the rotation error's vee and
    trace as one linear map) against the one-sample evaluation, on the Panda (a held joint) at 40 random
    configurations whose tool rotations are anything up to π from the target: to 1e-12 (round-off of O(1) sums; the
    near-π rows go through pin.log3 on both sides)."""
    model = panda.model
    home = np.array(panda.spec.neutral)
    target = pin.rpy.rpyToMatrix(0.3, -0.2, 2.0)
    task = make_task(model, mode, target, panda.spec.hold_order, home)
    kin = general.TaskKinematics(model, model.createData(), panda.tool_frame_id, task)
    rng = np.random.default_rng(2)
    Q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, (40, model.nq))
    goals = rng.uniform(-0.5, 0.5, (40, 3))
    J, e, ep, eo = kin.evaluate_batch(Q, goals)
    angles = []
    for i in range(len(Q)):
        J1, e1, ep1, eo1 = kin.evaluate(Q[i], goals[i])
        np.testing.assert_allclose(J[i], J1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(e[i], e1, rtol=0, atol=1e-12)
        np.testing.assert_allclose([ep[i], eo[i]], [ep1, eo1], rtol=0, atol=1e-12)
        angles.append(np.linalg.norm(pin.log3(target.T @ kin.R)))
    if mode == "fixed":
        assert max(angles) > np.pi - 0.45  # the near-π branch was exercised
