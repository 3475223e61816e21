"""Numerical IK for any fixed-base arm and any :class:`~loopkin.ik.tasks.ToolTask` (fixed, axis, free).

Newton steps on the square system of :mod:`loopkin.ik.tasks` (task rows plus the held joints): with J_r the task
rows of the LWA frame Jacobian restricted to the moving joints (k × k), one step is the damped least-squares step
Δ = J_rᵀ (J_r J_rᵀ + λ² 1)⁻¹ e (λ = 1e-6: far below the smallest singular values on a useful path, so the step is
Newton's to ~1e-12 relative, and still defined at a singularity), integrated with ``pin.integrate`` (continuous
joints stay on their circle), capped at ``max_step`` and shortened by backtracking until |e| drops (Armijo,
c = 1e-4). The held joints are set to their home values first and never move.

Success: position error ≤ ``tol_position`` (1e-10 m) and orientation error ≤ ``tol_orientation`` (1e-9 rad; the
full rotation angle for ``fixed``, the angle between the z axes for ``axis``); the iteration aims at 1/100 of both
(:data:`AIM`). Joint limits are not enforced here;
``pipeline.check_limits`` reports them (clipping would stop the solver from finding the branch the equations give).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.errors import InvalidInput
from loopkin.ik.tasks import Configuration, ToolTask
from loopkin.inputs import FloatArray

TOL_POSITION = 1e-10  # [m]
TOL_ORIENTATION = 1e-9  # [rad]
#: The iteration aims 100× below the tolerances (Newton converges quadratically: usually one step more at most),
#: so that a solution is not just at its tolerance and checks against it have room; success is still judged on
#: the tolerances, e.g. when round-off stops the line search short of the aim.
AIM = 1e-2
DAMPING = 1e-6
#: Error-proportional damping of the cold solver (:func:`solve_task_cold`), λ² = DAMPING² + ADAPTIVE·|e|².
ADAPTIVE = 1.0
_ARMIJO = 1e-4
_MIN_ALPHA = 1.0 / 2**20


@dataclass(frozen=True)
class TaskIKResult:
    """Numerical IK along a path: ``q`` (N, nq), ``success`` (N,), ``iterations`` (N,) Newton steps,
    ``position_error`` (N,) [m], ``orientation_error`` (N,) [rad]."""

    q: FloatArray
    success: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    position_error: FloatArray
    orientation_error: FloatArray

    @property
    def all_converged(self) -> bool:
        return bool(self.success.all())


def _errors(task: ToolTask, config: Configuration, target: FloatArray) -> tuple[FloatArray, float, float]:
    e = task.error(config.placement, target)
    return e, float(np.linalg.norm(e[:3])), task.orientation_error(config.placement.rotation)


def solve_task(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    task: ToolTask,
    target: Any,
    q0: Any,
    *,
    tol_position: float = TOL_POSITION,
    tol_orientation: float = TOL_ORIENTATION,
    max_iter: int = 100,
    max_step: float = 0.5,
) -> tuple[FloatArray, bool, int, float, float]:
    """Solve ``task`` for the tool position ``target`` (3,) [m] (base frame) from ``q0`` (nq,).

    Returns ``(q, success, iterations, position error [m], orientation error [rad])``; ``data`` is overwritten.
    """
    goal = np.asarray(target, dtype=float)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise InvalidInput("target", f"got {goal!r}", "three finite coordinates [m]")
    q = _start(model, q0)
    return _solve(model, data, frame_id, task, goal, q, tol_position, tol_orientation, max_iter, max_step)


def _start(model: pin.Model, q0: Any) -> FloatArray:
    """``q0`` as a fresh (nq,) array, or :class:`InvalidInput`."""
    q = np.array(q0, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise InvalidInput("q0", f"got shape {q.shape}", f"({model.nq},) finite joint positions")
    return q


def _solve(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    task: ToolTask,
    goal: FloatArray,
    q: FloatArray,
    tol_position: float,
    tol_orientation: float,
    max_iter: int,
    max_step: float,
    adaptive: float = 0.0,
) -> tuple[FloatArray, bool, int, float, float]:
    held_q = list(task.held_q)
    q[held_q] = task.home[held_q]
    active = task.active
    P = task.selector
    lam2 = DAMPING * DAMPING
    eye = np.eye(task.rows)
    config = Configuration(model, data, frame_id, q)
    e, ep, eo = _errors(task, config, goal)
    merit = float(np.linalg.norm(e))
    it = 0
    dq = np.zeros(model.nv)
    aim_p, aim_o = AIM * tol_position, AIM * tol_orientation
    while not (ep <= aim_p and eo <= aim_o) and it < max_iter:
        it += 1
        Jr = (P @ config.jacobian)[:, active]
        # With ``adaptive`` > 0 the damping grows with the error (λ² = λ0² + adaptive·|e|², Sugihara's
        # Levenberg-Marquardt): long, well-damped steps far from the solution, Newton's close to it.
        damping2 = lam2 + adaptive * merit * merit
        step = Jr.T @ np.linalg.solve(Jr @ Jr.T + damping2 * eye, e)
        norm = float(np.linalg.norm(step))
        alpha = 1.0 if norm <= max_step else max_step / norm
        q_prev = config.q
        while True:
            dq[active] = alpha * step
            config.update(pin.integrate(model, q_prev, dq))
            e_new, ep_new, eo_new = _errors(task, config, goal)
            merit_new = float(np.linalg.norm(e_new))
            if merit_new <= (1.0 - _ARMIJO * alpha) * merit:
                break
            alpha *= 0.5
            if alpha < _MIN_ALPHA:  # no descent: round-off near the solution, or a local minimum (unreachable)
                config.update(q_prev)
                return config.q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo
        e, ep, eo, merit = e_new, ep_new, eo_new, merit_new
    return config.q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo


def solve_task_path(
    model: pin.Model,
    frame_id: int,
    task: ToolTask,
    points_base: Any,
    q0: Any,
    *,
    predict: bool = True,
    max_iter: int = 100,
) -> TaskIKResult:
    """:func:`solve_task` for every point of ``points_base`` (N, 3) [m] in order, each sample warm-started from the
    previous solution (with ``predict``, from its linear extrapolation q_k-1 ⊕ (q_k-1 ⊖ q_k-2)). Sample 0 starts at
    ``q0``. The result is the branch continued from sample 0 (the square system has isolated solutions)."""
    points = np.asarray(points_base, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise InvalidInput("points", f"got shape {points.shape}", "an (N, 3) array of finite points [m]")
    start = _start(model, q0)
    n = points.shape[0]
    data = model.createData()
    q = np.empty((n, model.nq))
    success = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    ep = np.empty(n)
    eo = np.empty(n)
    previous = current = start
    for k in range(n):
        guess = (
            pin.integrate(model, current, pin.difference(model, previous, current)) if predict and k > 1 else current
        )
        result, success[k], iterations[k], ep[k], eo[k] = _solve(
            model, data, frame_id, task, points[k], np.array(guess), TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5
        )
        previous, current = current, result
        q[k] = result
    return TaskIKResult(q=q, success=success, iterations=iterations, position_error=ep, orientation_error=eo)


def solve_task_cold(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    task: ToolTask,
    target: Any,
    q0: Any,
    *,
    budget: float = 5e-3,
    max_iter: int = 30,
    seed: int = 0,
) -> tuple[FloatArray, bool, int, float, float]:
    """:func:`solve_task` without a good seed: from ``q0``, then, while unsolved and within ``budget`` [s] of wall
    time, from random configurations (numpy ``seed``; uniform in each joint's position range clipped to ±π; models
    with continuous joints use ``pin.randomConfiguration``), as TRAC-IK restarts. The held joints stay at home.
    Returns as :func:`solve_task`, the iterations summed over the attempts."""
    import time

    goal = np.asarray(target, dtype=float)
    rng = np.random.default_rng(seed)
    lower = np.maximum(np.asarray(model.lowerPositionLimit, dtype=float), -np.pi)
    upper = np.minimum(np.asarray(model.upperPositionLimit, dtype=float), np.pi)
    plain = model.nq == model.nv
    start = time.perf_counter()
    q = np.array(q0, dtype=float)
    total = 0
    while True:
        q, ok, it, ep, eo = _solve(model, data, frame_id, task, goal, q, TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5,
                                   ADAPTIVE)  # fmt: skip
        total += it
        if ok or time.perf_counter() - start > budget:
            return q, ok, total, ep, eo
        q = rng.uniform(lower, upper) if plain else np.asarray(pin.randomConfiguration(model), dtype=float)
