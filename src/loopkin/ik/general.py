"""Numerical IK for any fixed-base arm and any :class:`~loopkin.ik.tasks.ToolTask` (fixed, axis, free).

The system is square (:mod:`loopkin.ik.tasks`: task rows plus the held joints): with J_r the task rows of the LWA
frame Jacobian restricted to the moving joints (k × k) and e the task error, three solvers share one kinematics
object (:class:`~loopkin.ik.kinematics.TaskKinematics`: Pinocchio's frame Jacobian and live views of the tool
placement, raw numpy, no SE(3) copies); the damped and cold solvers live in :mod:`loopkin.ik.kinematics` and
:mod:`loopkin.ik.cold` (re-exported here), the cold-seed table in :mod:`loopkin.ik.seeds`, the SO(3) log in
:mod:`loopkin.ik.so3`:

- **along a path** (:func:`solve_task_path`): blocks of up to :data:`BLOCK_MAX` samples, each sample started from
  the extrapolation of the previous solutions, take full Newton steps Δ = J_r⁻¹ e together (batched LU); a sample a
  block cannot finish is solved alone by Newton steps (LAPACK ``dgesv``), and where a step is singular, longer than
  ``max_step`` or does not reduce |e|, by the damped solver below, from the same start;
- **damped** (:func:`solve_task`, the fallback): the damped least-squares step Δ = J_rᵀ (J_r J_rᵀ + λ² 1)⁻¹ e
  (λ = 1e-6: far below the smallest singular values on a useful path, so the step is Newton's to ~1e-12 relative,
  and still defined at a singularity), capped at ``max_step`` and shortened by backtracking until |e| drops
  (Armijo, c = 1e-4);
- **cold** (:func:`solve_task_cold`): the damped solver with error-proportional damping (Levenberg-Marquardt) from
  the starts nearest to the target pose (``q0`` and a table of random configurations within the joint limits,
  :class:`ColdSeeds`), then random restarts, within a wall-time budget (a ``fixed`` task on a model with nq = nv:
  a written-out loop, full Newton steps while |e| < 1).

Steps move q by ``pin.integrate`` (continuous joints stay on their circle; on models whose joints all have nq = nv
that is q + Δ). The held joints are set to their home values first and never move.

Success: position error ≤ ``tol_position`` (1e-10 m) and orientation error ≤ ``tol_orientation`` (1e-9 rad; the
full rotation angle for ``fixed``, the angle between the z axes for ``axis``), judged at the returned q; the
iteration aims at 1/100 of both (:data:`AIM`). Joint limits are not enforced along a path;
``loopkin.enforce.enforce_joint_limits`` reports them (clipping would stop the solver from finding the branch the
equations give).
The cold solver accepts only solutions within the position limits (revolute joints wrapped by 2π into them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv

from loopkin.errors import InvalidInput
from loopkin.ik.cold import COLD_MIN_ALPHA, solve_task_cold
from loopkin.ik.kinematics import (
    ADAPTIVE,
    AIM,
    ARMIJO,
    DAMPING,
    MIN_ALPHA,
    TOL_ORIENTATION,
    TOL_POSITION,
    TaskKinematics,
    damped_solve,
    damped_step,
    goal_point,
    start_configuration,
)
from loopkin.ik.seeds import SEED_COUNT, SEED_LENGTH, SEED_STARTS, ColdSeeds, cold_seeds, wrap_into_limits
from loopkin.ik.so3 import log3_batch
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

__all__ = [
    "ADAPTIVE",
    "AIM",
    "BLOCK_FIRST_STEP",
    "BLOCK_MAX",
    "BLOCK_START",
    "COLD_MIN_ALPHA",
    "DAMPING",
    "MIN_ALPHA",
    "PATH_NEWTON_STEPS",
    "SEED_COUNT",
    "SEED_LENGTH",
    "SEED_STARTS",
    "TOL_ORIENTATION",
    "TOL_POSITION",
    "ColdSeeds",
    "TaskIKResult",
    "TaskKinematics",
    "cold_seeds",
    "damped_solve",
    "damped_step",
    "log3_batch",
    "solve_task",
    "solve_task_cold",
    "solve_task_path",
    "wrap_into_limits",
]

#: Newton steps a path sample may take before it is handed to the damped solver (from a good prediction one or two
#: reach the aim).
PATH_NEWTON_STEPS = 4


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


def _newton(
    kin: TaskKinematics, goal: FloatArray, q: FloatArray, max_step: float
) -> tuple[FloatArray, int, float, float] | None:
    """Full Newton steps from ``q`` until the aim: ``(q, steps, position error [m], orientation error [rad])``, or
    None when a step is singular, longer than ``max_step`` (any joint), does not reduce |e| (Armijo) or
    :data:`PATH_NEWTON_STEPS` do not reach the aim."""
    J, e, ep, eo = kin.evaluate(q, goal)
    merit = kin.merit(e, ep, eo)
    for it in range(PATH_NEWTON_STEPS + 1):
        if kin.reached(ep, eo):
            return q, it, ep, eo
        if it == PATH_NEWTON_STEPS:
            return None
        _, _, step, info = dgesv(J, e)
        if info != 0 or not np.abs(step).max() <= max_step:
            return None
        q = kin.moved(q, step)
        J, e, ep, eo = kin.evaluate(q, goal)
        merit_new = kin.merit(e, ep, eo)
        if not merit_new <= (1.0 - ARMIJO) * merit:
            return None
        merit = merit_new
    return None  # pragma: no cover - the loop returns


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
    """Solve ``task`` for the tool position ``target`` (3,) [m] (base frame) from ``q0`` (nq,) with the damped
    solver. Returns ``(q, success, iterations, position error [m], orientation error [rad])``; ``data`` is
    overwritten."""
    goal = goal_point(target)
    q = start_configuration(model, q0)
    kin = TaskKinematics(model, data, frame_id, task)
    return damped_solve(kin, goal, q, tol_position, tol_orientation, max_iter, max_step)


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
    """Solve ``task`` at every point of ``points_base`` (N, 3) [m] in order, each sample warm-started from the
    previous solutions. Sample 0 starts at ``q0`` (damped solver). Then, with ``predict`` on models whose joints all
    have nq = nv, blocks of samples at once (:func:`_path_block`: each start the cubic extrapolation of the last four
    solutions, Newton steps batched over the block); a sample a block cannot finish, and every sample
    otherwise, is solved alone from the extrapolation of its predecessors (quadratic, 3 q_k-1 - 3 q_k-2 + q_k-3, or
    linear, q_k-1 ⊕ (q_k-1 ⊖ q_k-2), on other models; without ``predict`` the previous solution): Newton steps, then
    the damped solver (``max_iter`` steps) if they fail. A sample the Newton steps cannot finish (a poor start: a
    jump in the path, a failed sample) restarts the history: the next samples extrapolate only from it on. The
    result is the branch continued from sample 0 (the square system has isolated solutions; a block accepts a sample
    only if its first Newton step moves no joint by more than :data:`BLOCK_FIRST_STEP`)."""
    points = np.asarray(points_base, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise InvalidInput("points", f"got shape {points.shape}", "an (N, 3) array of finite points [m]")
    start = start_configuration(model, q0)
    n = points.shape[0]
    kin = TaskKinematics(model, model.createData(), frame_id, task)
    kin.hold(start)
    out = TaskIKResult(
        q=np.empty((n, model.nq)),
        success=np.zeros(n, dtype=bool),
        iterations=np.zeros(n, dtype=np.int64),
        position_error=np.empty(n),
        orientation_error=np.empty(n),
    )
    q = out.q
    batched = predict and kin.plain
    size = BLOCK_START
    smooth = 0  # the solutions from here on came from good predictions: the history a predictor may use
    k = 0
    while k < n:
        history = k - smooth
        if batched and history >= 3:
            done = _path_block(kin, points, out, k, min(n, k + size), history)
            if done:
                k += done
                size = min(BLOCK_MAX, 2 * size) if done == size else size
                continue
            size = max(BLOCK_START, size // 2)
        if k == 0:
            guess = start
        elif not predict or history < 2:
            guess = q[k - 1].copy()
        elif not kin.plain:
            guess = np.asarray(pin.integrate(model, q[k - 1], pin.difference(model, q[k - 2], q[k - 1])))
        elif history == 2:
            guess = 2.0 * q[k - 1] - q[k - 2]
        else:
            guess = 3.0 * (q[k - 1] - q[k - 2]) + q[k - 3]
        kin.hold(guess)
        goal = points[k]
        fast = _newton(kin, goal, guess.copy(), 0.5) if k > 0 else None
        if fast is not None:
            q[k], out.iterations[k], out.position_error[k], out.orientation_error[k] = fast
            out.success[k] = True
        else:
            q[k], out.success[k], out.iterations[k], out.position_error[k], out.orientation_error[k] = damped_solve(
                kin, goal, guess, TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5
            )
        if fast is None:
            # a poor prediction (a jump in the path, a failed sample): extrapolating across it would throw the next
            # starts further off (and can walk a joint through whole turns), so the history starts again here
            smooth = k
        k += 1
    return out


#: Samples per block of :func:`_path_block`: the first block, the largest (the block doubles after a block that
#: finishes every sample, and halves after one that does not).
BLOCK_START = 8
BLOCK_MAX = 128
#: Largest first Newton step [rad or m] (any joint) of a sample a block accepts: the extrapolated start must be
#: close to the continued branch.
BLOCK_FIRST_STEP = 0.05


def _path_block(kin: TaskKinematics, points: FloatArray, out: TaskIKResult, k: int, end: int, history: int) -> int:
    """Solve samples k..end-1 together from the extrapolation of the last solutions, d = 1, 2, … samples ahead:
    q_k-1 + d ∇q + d(d+1)/2 ∇²q (+ d(d+1)(d+2)/6 ∇³q when ``history`` ≥ 4; backward differences), then full
    Newton steps batched over the samples (one Pinocchio call per sample and step, the rest as (M, k, k) arrays).
    Writes the samples it finishes into ``out`` and returns how many, in order from k: it stops before the first
    sample whose step is singular or longer than :data:`BLOCK_FIRST_STEP` (first step) or 0.5 (later steps), that
    does not reduce |e| (Armijo), or that has not reached the aim after :data:`PATH_NEWTON_STEPS` steps."""
    q = out.q
    m = end - k
    d = np.arange(1.0, m + 1.0)[:, None]
    a, b, c = q[k - 1], q[k - 2], q[k - 3]
    Q = a + d * (a - b) + (0.5 * d * (d + 1.0)) * (a - 2.0 * b + c)
    if history >= 4:
        Q += (d * (d + 1.0) * (d + 2.0) / 6.0) * (a - 3.0 * b + 3.0 * c - q[k - 4])
    if kin.held_q:  # the cubic difference of a constant is round-off (3·0.3 ≠ 0.9), times d³/6: reset them exactly
        Q[:, kin.held_q] = kin.home[kin.held_q]
    goals = points[k:end]
    idx = np.arange(m)
    merit_prev = np.full(m, np.inf)
    limit = m  # the first sample that failed
    aim_p, aim_o, active = kin.aim_p, kin.aim_o, kin.active
    for it in range(PATH_NEWTON_STEPS + 1):
        J, e, ep, eo = kin.evaluate_batch(Q, goals)
        reached = (ep <= aim_p) & (eo <= aim_o)
        if reached.any():
            at = k + idx[reached]
            q[at], out.iterations[at], out.position_error[at], out.orientation_error[at] = (
                Q[reached],
                it,
                ep[reached],
                eo[reached],
            )
        if reached.all():
            break
        merit = np.sqrt(np.einsum("ij,ij->i", e, e))
        stuck = ~reached & ~(merit <= (1.0 - ARMIJO) * merit_prev)
        if it == PATH_NEWTON_STEPS:
            stuck = ~reached
        if stuck.any():
            limit = min(limit, int(idx[stuck][0]))
        keep = ~(reached | stuck) & (idx < limit)
        if not keep.any():
            break
        idx, Q, goals, J, e, merit_prev = idx[keep], Q[keep], goals[keep], J[keep], e[keep], merit[keep]
        try:
            step = np.linalg.solve(J, e[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:  # a singular sample: the ones before it go on alone
            limit = min(limit, int(idx[0]))
            break
        bad = ~(np.abs(step).max(axis=1) <= (BLOCK_FIRST_STEP if it == 0 else 0.5))
        if bad.any():
            limit = min(limit, int(idx[bad][0]))
            keep = idx < limit
            idx, Q, goals, merit_prev, step = idx[keep], Q[keep], goals[keep], merit_prev[keep], step[keep]
            if not idx.size:
                break
        if active is None:
            Q += step
        else:
            Q[:, active] += step
    out.success[k : k + limit] = True
    return limit
