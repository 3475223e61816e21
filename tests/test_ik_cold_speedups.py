"""The cold solver's fast path for ``fixed`` tasks (:mod:`loopkin.ik.cold`): its error evaluation against the general
one, its loop against the general damped solver, and its answers against Pinocchio's FK."""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin
import pytest

from loopkin.arms.base import Arm
from loopkin.ik import cold
from loopkin.ik.general import (
    ADAPTIVE,
    COLD_MIN_ALPHA,
    TOL_ORIENTATION,
    TOL_POSITION,
    TaskKinematics,
    cold_seeds,
    damped_solve,
    solve_task_cold,
)
from loopkin.ik.kinematics import pose_view
from loopkin.ik.seeds import SEED_CELL_OVERLAP
from loopkin.ik.so3 import log_weights
from loopkin.ik.tasks import make_task
from loopkin.robots import load_arm


@pytest.fixture(scope="module")
def ur5() -> Arm:
    return load_arm("ur5")


@pytest.fixture(scope="module")
def panda() -> Arm:
    return load_arm("panda")


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    return np.stack([pin.exp3(a * u) for a, u in zip(rng.uniform(0.0, np.pi, n), axes, strict=True)])


def _fk(arm: Arm, q: np.ndarray) -> pin.SE3:
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.tool_frame_id].copy()


def test_rotation_weights_give_position_error_vee_and_trace() -> None:
    """[vec(R), p] W = [-p, vee(R* Rᵀ - R R*ᵀ), tr(R* Rᵀ)] on 50 random rotation pairs (the product written out by
    hand), and its rotation columns equal :func:`log_weights` (tested through the batched log); to 1e-14 (round-off
    of 3-term sums of O(1) entries)."""
    rng = np.random.default_rng(5)
    R_star, R = _random_rotations(rng, 50), _random_rotations(rng, 50)
    for Rs, Rk in zip(R_star, R, strict=True):
        p = rng.uniform(-1.0, 1.0, 3)
        W = cold.rotation_weights(Rs)
        M = Rs @ Rk.T
        expected = np.concatenate([-p, [M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]], [np.trace(M)]])
        np.testing.assert_allclose(np.concatenate([Rk.ravel(order="F"), p]) @ W, expected, rtol=0, atol=1e-14)
        np.testing.assert_allclose(W[:9, 3:], log_weights(Rs), rtol=0, atol=0)
        np.testing.assert_array_equal(W[9:, 3:], 0.0)


@pytest.mark.parametrize("arm_name", ["ur5", "panda"])
def test_fixed_evaluator_matches_the_general_evaluation(arm_name: str, ur5: Arm, panda: Arm) -> None:
    """The fast evaluation (J_r, e, position and orientation errors) against ``TaskKinematics.evaluate`` at 60 random
    configurations, a third of them with the tool turned within 0.3 rad of π from the target (the ``pin.log3``
    branch) and one at the target itself (the small-angle branch): to 1e-12 (round-off of O(1) sums; near π both
    sides go through pin.log3). The Panda holds a joint (J_r has the moving joints' columns only)."""
    arm = ur5 if arm_name == "ur5" else panda
    model = arm.model
    home = np.array(arm.spec.neutral)
    rng = np.random.default_rng(9)
    lower = np.maximum(model.lowerPositionLimit, -np.pi)
    upper = np.minimum(model.upperPositionLimit, np.pi)
    Q = rng.uniform(lower, upper, (60, model.nq))
    held = list(make_task(model, "fixed", np.eye(3), arm.spec.hold_order, home).held_q)
    Q[:, held] = home[held]
    goals = rng.uniform(-0.5, 0.5, (60, 3))
    branches = {"near pi": 0, "small": 0}
    for i, q in enumerate(Q):
        placement = _fk(arm, q)
        if i % 3 == 0:  # the target turned by π - 0.3·u (u uniform in [0, 1]) about a random axis
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            target_R = pin.exp3((np.pi - 0.3 * rng.uniform()) * axis) @ placement.rotation
        elif i == 1:
            target_R, goals[i] = placement.rotation.copy(), placement.translation
        else:
            target_R = _random_rotations(rng, 1)[0]
        task = make_task(model, "fixed", target_R, arm.spec.hold_order, home)
        data = model.createData()
        kin = TaskKinematics(model, data, arm.tool_frame_id, task)
        view = pose_view(kin.R, kin.p)
        assert view is not None
        fast = cold.fixed_evaluator(kin, view, goals[i])
        J, e, ep, eo = fast(q)
        J1, e1, ep1, eo1 = kin.evaluate(q, goals[i])
        np.testing.assert_allclose(J, J1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(e, e1, rtol=0, atol=1e-12)
        np.testing.assert_allclose([ep, eo], [ep1, eo1], rtol=0, atol=1e-12)
        branches["near pi"] += eo1 > np.pi - 0.45
        branches["small"] += eo1 < 1e-7
    assert branches["near pi"] >= 10 and branches["small"] == 1


@pytest.mark.parametrize("arm_name", ["ur5", "panda"])
def test_fast_loop_without_newton_steps_is_the_damped_solver(arm_name: str, ur5: Arm, panda: Arm) -> None:
    """With Newton steps off (``newton_below`` = 0) the fast loop takes the damped solver's steps: from the same
    start (the nearest seed) on 150 random poses, the same success flag, and where both succeed the same number of
    iterations (at least 97 %: round-off can move one step across the aim) and, with equal counts, the same q to
    1e-9 rad (both iterate to 1e-12 m / 1e-11 rad; J's conditioning amplifies the last step's round-off)."""
    arm = ur5 if arm_name == "ur5" else panda
    model = arm.model
    home = np.array(arm.spec.neutral)
    rng = np.random.default_rng(13)
    lower = np.maximum(model.lowerPositionLimit, -np.pi)
    upper = np.minimum(model.upperPositionLimit, np.pi)
    probe = make_task(model, "fixed", np.eye(3), arm.spec.hold_order, home)
    table = cold_seeds(model, arm.tool_frame_id, probe)
    assert table is not None
    same_count, both_ok = 0, 0
    for _ in range(150):
        q_true = rng.uniform(lower, upper)
        q_true[list(probe.held_q)] = home[list(probe.held_q)]
        placement = _fk(arm, q_true)
        task = make_task(model, "fixed", placement.rotation.copy(), arm.spec.hold_order, home)
        goal = placement.translation.copy()
        data = model.createData()
        kin = TaskKinematics(model, data, arm.tool_frame_id, task)
        view = pose_view(kin.R, kin.p)
        assert view is not None
        start = table.q[cold._ColdStarts(kin, table, goal, home.copy(), 0).nearest]
        evaluate = cold.fixed_evaluator(kin, view, goal)
        fast = cold._damped_solve_fixed(
            kin, evaluate, start.copy(), 30, 0.5, ADAPTIVE, math.inf, COLD_MIN_ALPHA, time.perf_counter, 0.0
        )
        ref = damped_solve(
            kin, goal, start.copy(), TOL_POSITION, TOL_ORIENTATION, 30, 0.5, ADAPTIVE, math.inf, COLD_MIN_ALPHA
        )
        assert fast[1] == ref[1]
        if fast[1]:
            both_ok += 1
            if fast[2] == ref[2]:
                same_count += 1
                np.testing.assert_allclose(fast[0], ref[0], rtol=0, atol=1e-9)
    assert both_ok >= 100 and same_count >= 0.97 * both_ok


def test_cold_solver_answers_pass_pinocchios_fk(ur5: Arm) -> None:
    """The cold solver as the benchmark calls it (zero start, nearest seeds, Newton steps) on 300 joint-uniform UR5
    poses, each with a 1 s budget of CPU time (load cannot fail it): every pose solved, and every answer within
    1e-10 m and 1e-9 rad of its target by Pinocchio's FK (computed here, not the solver's own errors) and within the
    joint limits."""
    model = ur5.model
    zero = np.zeros(model.nq)
    rng = np.random.default_rng(21)
    data = model.createData()
    for k in range(300):
        target = _fk(ur5, rng.uniform(-np.pi, np.pi, model.nq))
        task = make_task(model, "fixed", target.rotation.copy(), ur5.spec.hold_order, zero)
        q, ok, *_ = solve_task_cold(
            model,
            data,
            ur5.tool_frame_id,
            task,
            target.translation.copy(),
            zero,
            budget=1.0,
            seed=k,
            clock=time.thread_time,
        )
        assert ok
        reached = _fk(ur5, q)
        assert np.linalg.norm(reached.translation - target.translation) <= TOL_POSITION
        assert np.linalg.norm(pin.log3(target.rotation.T @ reached.rotation)) <= TOL_ORIENTATION
        assert np.all(q >= model.lowerPositionLimit) and np.all(q <= model.upperPositionLimit)


def test_seed_ranking_orders_by_pose_distance(ur5: Arm) -> None:
    """The float32 ranking product's nearest seed is the nearest by the exact (float64) pose distance
    |f_i - f|² on 100 random targets, unless the two distances are within float32 round-off (1e-5 relative)."""
    model = ur5.model
    task = make_task(model, "fixed", np.eye(3), ur5.spec.hold_order, np.zeros(model.nq))
    table = cold_seeds(model, ur5.tool_frame_id, task)
    assert table is not None
    rng = np.random.default_rng(4)
    for _ in range(100):
        target = _fk(ur5, rng.uniform(-np.pi, np.pi, model.nq))
        f = cold.pose_feature(target.translation, target.rotation, "fixed")
        nearest = int(np.argmin(f.astype(np.float32) @ table.ranking))
        exact = np.sum((table.features - f[:12]) ** 2, axis=1)
        assert exact[nearest] <= exact.min() * (1.0 + 1e-5) + 1e-6


def test_seed_cells_cover_the_table_and_hold_the_nearest_seed(ur5: Arm) -> None:
    """Every seed is in a cell (SEED_CELL_OVERLAP of them), and the nearest seed of the target's nearest cell, the
    cold solver's first seed, is the table's nearest (exact, float64) on at least 88 % of 500 random targets
    (measured 92 % on another 2000) and at most 1.15× its pose distance at the 95th percentile (measured 1.07)."""
    model = ur5.model
    task = make_task(model, "fixed", np.eye(3), ur5.spec.hold_order, np.zeros(model.nq))
    table = cold_seeds(model, ur5.tool_frame_id, task)
    assert table is not None
    counts = np.bincount(np.concatenate(table.cell_index), minlength=len(table.q))
    np.testing.assert_array_equal(counts, SEED_CELL_OVERLAP)
    assert all(index.size for index in table.cell_index)
    assert table.center_ranking.shape == (13, len(table.cell_index))
    rng = np.random.default_rng(8)
    exact_hits, ratios = 0, []
    for _ in range(500):
        target = _fk(ur5, rng.uniform(-np.pi, np.pi, model.nq))
        f = cold.pose_feature(target.translation, target.rotation, "fixed")
        f32 = f.astype(np.float32)
        cell = int(np.argmin(f32 @ table.center_ranking))
        got = int(table.cell_index[cell][int(np.argmin(f32 @ table.cell_ranking[cell]))])
        exact = np.sum((table.features - f[:12]) ** 2, axis=1)
        exact_hits += bool(exact[got] <= exact.min() * (1.0 + 1e-5) + 1e-6)
        ratios.append(math.sqrt(exact[got] / exact.min()))
    assert exact_hits >= 0.88 * 500
    assert np.percentile(ratios, 95) <= 1.15
