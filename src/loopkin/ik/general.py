"""Numerical IK for any fixed-base arm and any :class:`~loopkin.ik.tasks.ToolTask` (fixed, axis, free).

The system is square (:mod:`loopkin.ik.tasks`: task rows plus the held joints): with J_r the task rows of the LWA
frame Jacobian restricted to the moving joints (k × k) and e the task error, three solvers share one kinematics
object (:class:`_Kinematics`: Pinocchio's frame Jacobian and live views of the tool placement, raw numpy, no SE(3)
copies):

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
  :class:`ColdSeeds`), then random restarts, within a wall-time budget.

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

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv, dposv

from loopkin.errors import InvalidInput
from loopkin.ik.tasks import ToolTask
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
#: Newton steps a path sample may take before it is handed to the damped solver (from a good prediction one or two
#: reach the aim).
PATH_NEWTON_STEPS = 4
_ARMIJO = 1e-4
_MIN_ALPHA = 1.0 / 2**20
#: The cold solver gives up a start after 6 halvings of a step (a local minimum): the next start is cheaper than
#: more halvings (measured on 400 random UR5 poses: 99.5 % solved within 150 evaluations, against 99.0 % with 20).
_COLD_MIN_ALPHA = 1.0 / 2**6
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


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


@dataclass(frozen=True)
class _ModelInfo:
    """What the solvers need of a model beyond Pinocchio's calls: ``plain`` (every joint has nq = nv, so
    q ⊕ Δ = q + Δ), ``revolute`` (nq,) (coordinates of 1-coordinate revolute joints: 2π turns give the same pose),
    the position limits ``lower``, ``upper`` (nq,)."""

    plain: bool
    revolute: NDArray[np.bool_]
    lower: FloatArray
    upper: FloatArray


_MODEL_INFO: dict[int, tuple[pin.Model, _ModelInfo]] = {}


def _model_info(model: pin.Model) -> _ModelInfo:
    hit = _MODEL_INFO.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    revolute = np.zeros(model.nq, dtype=bool)
    for joint in model.joints[1:]:
        name = joint.shortname()
        if joint.nq == 1 and (name in ("JointModelRX", "JointModelRY", "JointModelRZ") or "Revolute" in name):
            revolute[joint.idx_q] = True
    info = _ModelInfo(plain=all(joint.nq == joint.nv for joint in model.joints), revolute=revolute,
                      lower=np.array(model.lowerPositionLimit, dtype=float),
                      upper=np.array(model.upperPositionLimit, dtype=float))  # fmt: skip
    if len(_MODEL_INFO) >= 64:
        _MODEL_INFO.clear()
    _MODEL_INFO[id(model)] = (model, info)  # the model is kept alive with its entry, so the id stays its own
    return info


def _is_plain(model: pin.Model) -> bool:
    return _model_info(model).plain


class _Kinematics:
    """One task's error and Jacobian on one model, on raw arrays: ``evaluate(q, goal)`` makes one Pinocchio call
    (``computeFrameJacobian``, which also places the tool frame) and reads the placement through live views of
    ``data.oMf`` (no SE(3) copies)."""

    def __init__(self, model: pin.Model, data: pin.Data, frame_id: int, task: ToolTask) -> None:
        self.model, self.data, self.frame_id, self.task = model, data, frame_id, task
        self.mode = task.mode
        self.rows = task.rows
        self.target_R = np.ascontiguousarray(task.rotation)
        self.selector = task.selector if task.mode == "axis" else None
        self.active: NDArray[np.intp] | None = np.flatnonzero(task.active) if task.held else None
        self.held_q = list(task.held_q)
        self.home = np.asarray(task.home, dtype=float)
        self.info = _model_info(model)
        self.plain = self.info.plain
        self.nv = model.nv
        self.aim_p, self.aim_o = AIM * TOL_POSITION, AIM * TOL_ORIENTATION
        placement = data.oMf[frame_id]
        self.p = placement.translation  # live views into data: every later frame placement shows through
        self.R = placement.rotation
        self._batch_ready = False  # the batch's helpers are made on the first batch (the cold solver never needs them)
        self._pose: FloatArray | None = None
        self._log_weights = np.zeros((9, 4))

    def hold(self, q: FloatArray) -> None:
        """Set the held joints of ``q`` (in place) to their home values."""
        if self.held_q:
            q[self.held_q] = self.home[self.held_q]

    def evaluate(self, q: FloatArray, goal: FloatArray) -> tuple[FloatArray, FloatArray, float, float]:
        """(J_r (k, k), e (k,) fresh, position error [m], orientation error [rad]) at ``q``."""
        J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LWA)
        e = np.empty(self.rows)
        e_p = e[:3]
        np.subtract(goal, self.p, out=e_p)
        ep = math.sqrt(e_p @ e_p)
        if self.mode == "fixed":
            w = pin.log3(self.target_R @ self.R.T)
            e[3:] = w
            eo = math.sqrt(w @ w)
        elif self.mode == "axis":
            z, z_t = self.R[:, 2], self.target_R[:, 2]
            cross = np.cross(z, z_t)
            e[3] = cross @ self.target_R[:, 0]
            e[4] = cross @ self.target_R[:, 1]
            eo = math.atan2(math.sqrt(cross @ cross), z @ z_t)
            J = self.selector @ J
        else:
            eo = 0.0
            J = J[:3]
        if self.active is not None:
            J = J[:, self.active]
        return J, e, ep, eo

    def evaluate_batch(self, Q: FloatArray, goals: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`evaluate` at the rows of ``Q`` (M, nq) for ``goals`` (M, 3): J_r (M, k, k), e (M, k), position
        and orientation errors (M,). The placements are kept as rows H (M, 12) = [R column-major, p]."""
        m = Q.shape[0]
        J = np.empty((m, 6, self.nv))
        H = np.empty((m, 12))
        if not self._batch_ready:
            self._pose, self._log_weights = _pose_view(self.R, self.p), _log_weights(self.target_R)
            self._batch_ready = True
        model, data, frame, pose = self.model, self.data, self.frame_id, self._pose
        if pose is not None:
            for i in range(m):
                J[i] = pin.computeFrameJacobian(model, data, Q[i], frame, _LWA)
                H[i] = pose
        else:  # pragma: no cover - a Pinocchio whose SE3 does not store p right after R
            for i in range(m):
                J[i] = pin.computeFrameJacobian(model, data, Q[i], frame, _LWA)
                H[i, :9] = self.R.ravel(order="F")
                H[i, 9:] = self.p
        e = np.empty((m, self.rows))
        e_p = e[:, :3]
        np.subtract(goals, H[:, 9:], out=e_p)
        ep = np.sqrt(np.einsum("ij,ij->i", e_p, e_p))
        if self.mode == "fixed":
            # vee(R* Rᵀ - R R*ᵀ) and tr(R* Rᵀ) are linear in R: one (M, 9) × (9, 4) product
            parts = H[:, :9] @ self._log_weights
            w, near = _log3_parts(parts[:, :3], parts[:, 3])
            for i in near:
                w[i] = pin.log3(self.target_R @ H[i, :9].reshape(3, 3))  # H[i, :9] as 3×3 (C order) is Rᵀ
            e[:, 3:] = w
            eo = np.sqrt(np.einsum("ij,ij->i", w, w))
        elif self.mode == "axis":
            z_t = self.target_R[:, 2]
            z = H[:, 6:9]
            cross = np.cross(z, z_t)
            e[:, 3] = cross @ self.target_R[:, 0]
            e[:, 4] = cross @ self.target_R[:, 1]
            eo = np.arctan2(np.sqrt(np.einsum("ij,ij->i", cross, cross)), z @ z_t)
            J = self.selector @ J
        else:
            eo = np.zeros(m)
            J = J[:, :3]
        if self.active is not None:
            J = J[:, :, self.active]
        return J, e, ep, eo

    def moved(self, q: FloatArray, step: FloatArray) -> FloatArray:
        """q ⊕ step (step over the moving joints), a new array."""
        if self.plain:
            if self.active is None:
                return q + step
            out = q.copy()
            out[self.active] += step
            return out
        dq = np.zeros(self.nv)
        if self.active is None:
            dq[:] = step
        else:
            dq[self.active] = step
        return np.asarray(pin.integrate(self.model, q, dq), dtype=float)

    def merit(self, e: FloatArray, ep: float, eo: float) -> float:
        """|e| (for ``fixed`` e = [e_p; log], so |e| = hypot(|e_p|, θ) without another product)."""
        return math.hypot(ep, eo) if self.mode == "fixed" else math.sqrt(e @ e)

    def reached(self, ep: float, eo: float) -> bool:
        return ep <= self.aim_p and eo <= self.aim_o


def _damped_step(J: FloatArray, e: FloatArray, damping2: float) -> FloatArray:
    """Δ = Jᵀ (J Jᵀ + λ² 1)⁻¹ e (Cholesky, LAPACK ``dposv``); least squares if that matrix is not positive definite
    (λ too small at an exact singularity)."""
    A = J @ J.T
    A.flat[:: A.shape[0] + 1] += damping2
    _, w, info = dposv(A, e)
    if info != 0:
        return np.asarray(np.linalg.lstsq(J, e, rcond=None)[0], dtype=float)
    return np.asarray(J.T @ w, dtype=float)


def _solve(
    kin: _Kinematics,
    goal: FloatArray,
    q: FloatArray,
    tol_position: float,
    tol_orientation: float,
    max_iter: int,
    max_step: float,
    adaptive: float = 0.0,
    deadline: float = math.inf,
    min_alpha: float = _MIN_ALPHA,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[FloatArray, bool, int, float, float]:
    """The damped solver from ``q`` (changed in place: held joints set): ``(q, success, iterations, position error
    [m], orientation error [rad])``. Stops at the aim, after ``max_iter`` steps, when the line search finds no
    descent (step fraction below ``min_alpha``), or once ``clock()`` passes ``deadline`` [s]."""
    kin.hold(q)
    lam2 = DAMPING * DAMPING
    aim_p, aim_o = AIM * tol_position, AIM * tol_orientation
    J, e, ep, eo = kin.evaluate(q, goal)
    merit = kin.merit(e, ep, eo)
    it = 0
    while not (ep <= aim_p and eo <= aim_o) and it < max_iter:
        if deadline < math.inf and clock() > deadline:
            break
        it += 1
        # With ``adaptive`` > 0 the damping grows with the error (λ² = λ0² + adaptive·|e|², Sugihara's
        # Levenberg-Marquardt): long, well-damped steps far from the solution, Newton's close to it.
        step = _damped_step(J, e, lam2 + adaptive * merit * merit)
        norm = math.sqrt(step @ step)
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            trial = kin.moved(q, alpha * step)
            J_new, e_new, ep_new, eo_new = kin.evaluate(trial, goal)
            merit_new = kin.merit(e_new, ep_new, eo_new)
            if merit_new <= (1.0 - _ARMIJO * alpha) * merit:
                break
            alpha *= 0.5
            if alpha < min_alpha:  # no descent: round-off near the solution, or a local minimum (unreachable)
                return q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo
        q, J, e, ep, eo, merit = trial, J_new, e_new, ep_new, eo_new, merit_new
    return q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo


def _newton(
    kin: _Kinematics, goal: FloatArray, q: FloatArray, max_step: float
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
        if not merit_new <= (1.0 - _ARMIJO) * merit:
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
    goal = _goal(target)
    q = _start(model, q0)
    kin = _Kinematics(model, data, frame_id, task)
    return _solve(kin, goal, q, tol_position, tol_orientation, max_iter, max_step)


def _goal(target: Any) -> FloatArray:
    goal = np.array(target, dtype=float)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise InvalidInput("target", f"got {goal!r}", "three finite coordinates [m]")
    return goal


def _start(model: pin.Model, q0: Any) -> FloatArray:
    """``q0`` as a fresh (nq,) array, or :class:`InvalidInput`."""
    q = np.array(q0, dtype=float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise InvalidInput("q0", f"got shape {q.shape}", f"({model.nq},) finite joint positions")
    return q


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
    start = _start(model, q0)
    n = points.shape[0]
    kin = _Kinematics(model, model.createData(), frame_id, task)
    kin.hold(start)
    out = TaskIKResult(q=np.empty((n, model.nq)), success=np.zeros(n, dtype=bool),
                       iterations=np.zeros(n, dtype=np.int64), position_error=np.empty(n),
                       orientation_error=np.empty(n))  # fmt: skip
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
            q[k], out.success[k], out.iterations[k], out.position_error[k], out.orientation_error[k] = _solve(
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


def _path_block(kin: _Kinematics, points: FloatArray, out: TaskIKResult, k: int, end: int, history: int) -> int:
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
        stuck = ~reached & ~(merit <= (1.0 - _ARMIJO) * merit_prev)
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


def _log3_batch(R: FloatArray) -> FloatArray:
    """(M, 3) rotation vectors of rotations ``R`` (M, 3, 3) (:func:`_log3_parts`; near π by ``pin.log3``)."""
    w, near = _log3_parts(R[:, _VEE_A, _VEE_B] - R[:, _VEE_B, _VEE_A], np.trace(R, axis1=1, axis2=2))
    for i in near:
        w[i] = pin.log3(R[i])
    return w


def _log3_parts(u: FloatArray, trace: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """Rotation vectors from u = vee(R - Rᵀ) = 2 sin θ · axis (M, 3) and tr R (M,): θ/(2 sin θ) · u with
    θ = atan2(|u|, tr R - 1), exact to round-off for small angles. Also the indices of the angles within 0.45 rad
    of π (tr R < -0.8; there u → 0 and the axis must come from R's symmetric part): the caller fills those in."""
    s = np.sqrt(np.einsum("ij,ij->i", u, u))
    c = trace - 1.0
    # θ/(2 sin θ) = (1 + θ²/6 + O(θ⁴))/2: below 2 sin θ = 2e-8 it is 1/2 in double precision.
    factor = np.full_like(s, 0.5)
    np.divide(np.arctan2(s, c), s, out=factor, where=s > 2e-8)
    w: FloatArray = u * factor[:, None]
    near = np.flatnonzero(c < -1.8) if c.min() < -1.8 else _NONE
    return w, near


_NONE = np.zeros(0, dtype=np.intp)


def _log_weights(target_R: FloatArray) -> FloatArray:
    """(9, 4) W with [vee(R* Rᵀ - R R*ᵀ), tr(R* Rᵀ)] = vec(R) W, vec column-major (R*: ``target_R``)."""
    W = np.empty((9, 4))
    for index in range(9):
        E = np.zeros((3, 3))
        E[index % 3, index // 3] = 1.0
        M = target_R @ E.T
        W[index] = M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1], np.trace(M)
    return W


def _pose_view(R: FloatArray, p: FloatArray) -> FloatArray | None:
    """A (12,) read-only view [R column-major, p] of a placement whose views R (3, 3) and p (3,) lie back to back
    in memory (Pinocchio's SE3 stores the rotation, then the translation), or None if they do not."""
    r0 = R.__array_interface__["data"][0]
    if R.strides != (8, 24) or p.strides != (8,) or p.__array_interface__["data"][0] != r0 + 72:
        return None
    view: FloatArray = np.lib.stride_tricks.as_strided(R, shape=(12,), strides=(8,), writeable=False)
    return view


_VEE_A = np.array([2, 0, 1])  # vee(R - Rᵀ) = (R21 - R12, R02 - R20, R10 - R01)
_VEE_B = np.array([1, 2, 0])


#: Random configurations in a cold seed table (:class:`ColdSeeds`) and the starts taken from it, nearest first,
#: before random restarts.
SEED_COUNT = 8192
SEED_STARTS = 16
#: Length [m] that weighs like 1 rad in the pose distance of :class:`ColdSeeds`.
SEED_LENGTH = 0.5
_SEED_RNG = 20261213  # the table's own stream: not the seed of any caller's poses


def _wrap_into_limits(q: FloatArray, revolute: NDArray[np.bool_], lower: FloatArray, upper: FloatArray) -> bool:
    """Move revolute joints of ``q`` (in place) by multiples of 2π into [lower, upper] where they are outside;
    True if ``q`` then lies within all the limits."""
    outside = (q < lower) | (q > upper)
    if not outside.any():
        return True
    fix = outside & revolute
    turns = np.ceil((lower[fix] - q[fix]) / (2.0 * np.pi))
    q[fix] += 2.0 * np.pi * turns
    return bool(np.all((q >= lower) & (q <= upper)))


class ColdSeeds:
    """Starts for the cold solver: :data:`SEED_COUNT` random configurations (uniform in each moving joint's
    position range clipped to ±π, held joints at home; a fixed random stream) with their tool poses
    (``features`` (count, 12), see :func:`_feature`), ranked for a target by the pose distance |Δp|²/L² + |ΔR|²_F/2
    (L = :data:`SEED_LENGTH`; |ΔR|²_F/2 ≈ θ² for a small rotation angle θ), so the solver starts near a solution
    instead of at a fixed home. Build it once per model and task (about 20 ms for the UR5): :func:`cold_seeds`
    caches it."""

    def __init__(self, model: pin.Model, frame_id: int, task: ToolTask, count: int = SEED_COUNT) -> None:
        if not _is_plain(model):
            raise InvalidInput("model", "seed tables need joints with nq = nv", "solve_task_cold without seeds")
        rng = np.random.default_rng(_SEED_RNG)
        lower = np.maximum(np.asarray(model.lowerPositionLimit, dtype=float), -np.pi)
        upper = np.minimum(np.asarray(model.upperPositionLimit, dtype=float), np.pi)
        q = rng.uniform(lower, upper, (count, model.nq))
        held = list(task.held_q)
        if held:
            q[:, held] = np.asarray(task.home, dtype=float)[held]
        data = model.createData()
        features = np.empty((count, 12))
        for k in range(count):
            pin.framesForwardKinematics(model, data, q[k])
            features[k] = _feature(data.oMf[frame_id].translation, data.oMf[frame_id].rotation, task.mode)[:12]
        self.q = q
        self.features = features
        #: (count, 13) [-2 f_i, |f_i|²]: ``ranking @ [f, 1]`` is |f_i - f|² - |f|² in one product (float32: it only
        #: orders the seeds, and half the bytes is a quarter less time).
        self.ranking = np.hstack([-2.0 * features, np.einsum("ij,ij->i", features, features)[:, None]]).astype(
            np.float32
        )


def _feature(position: Any, rotation: Any, mode: str) -> FloatArray:
    """(13,) pose feature: position / L, the rotation's columns / √2 (only z for ``axis``, none for ``free``), 1."""
    out = np.zeros(13)
    out[:3] = position
    out[:3] *= 1.0 / SEED_LENGTH
    if mode == "fixed":
        out[3:12] = np.asarray(rotation).T.ravel()
        out[3:12] *= _INV_SQRT2
    elif mode == "axis":
        out[3:6] = np.asarray(rotation)[:, 2]
        out[3:6] *= _INV_SQRT2
    out[12] = 1.0
    return out


_INV_SQRT2 = 1.0 / math.sqrt(2.0)


_SEED_CACHE: dict[tuple[Any, ...], tuple[pin.Model, ColdSeeds]] = {}


def cold_seeds(model: pin.Model, frame_id: int, task: ToolTask) -> ColdSeeds | None:
    """The cached :class:`ColdSeeds` of ``model``, ``frame_id`` and the task's held joints (None for models with
    continuous joints)."""
    if not _is_plain(model):
        return None
    held = task.held_q
    key = (id(model), frame_id, task.mode, held, tuple(float(task.home[j]) for j in held))
    hit = _SEED_CACHE.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    if len(_SEED_CACHE) >= 16:
        _SEED_CACHE.clear()
    seeds = ColdSeeds(model, frame_id, task)
    _SEED_CACHE[key] = (model, seeds)  # the model is kept alive with its table, so the id stays its own
    return seeds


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
    seeds: ColdSeeds | bool | None = True,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[FloatArray, bool, int, float, float]:
    """:func:`solve_task` without a good seed, within ``budget`` [s] of wall time (checked at every step): the
    Levenberg-Marquardt solver (``max_iter`` steps per start) from ``q0`` or the seed of ``seeds`` nearest to the
    target pose, whichever is nearer, then the other, then the next :data:`SEED_STARTS` seeds in order of pose
    distance (``seeds`` True: the cached :func:`cold_seeds`; False or None: ``q0`` only), then from random
    configurations (numpy ``seed``; uniform in each joint's position range clipped to ±π; models with continuous
    joints use ``pin.randomConfiguration``), as TRAC-IK restarts. The held joints stay at home. A solution counts
    only within the joint position limits (revolute joints wrapped by 2π into them). Returns as :func:`solve_task`
    (the best attempt when none succeeds; iterations summed over the attempts). The budget starts once the seed
    table is built (the first call for a model and task builds it). ``clock`` [s] measures it: wall time by
    default; ``time.thread_time`` gives a budget of this thread's CPU time, which a loaded machine does not eat."""
    goal = _goal(target)
    start = _start(model, q0)
    if not (math.isfinite(budget) and budget > 0.0):
        raise InvalidInput("budget", f"{budget!r}", "a finite time > 0 [s]")
    table = cold_seeds(model, frame_id, task) if seeds is True else (seeds or None)
    deadline = clock() + budget  # a table built on this call (once per model and task) is not counted
    kin = _Kinematics(model, data, frame_id, task)
    info = kin.info
    starts = _ColdStarts(kin, table, goal, start, seed)
    total = 0
    best: tuple[FloatArray, int, float, float] | None = None
    while True:
        q = starts.next()
        q, ok, it, ep, eo = _solve(kin, goal, q, TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5, ADAPTIVE, deadline,
                                   _COLD_MIN_ALPHA, clock)  # fmt: skip
        total += it
        if ok and info.plain:
            ok = _wrap_into_limits(q, info.revolute, info.lower, info.upper)
        elif ok:
            ok = bool(np.all((q >= info.lower) & (q <= info.upper)))
        if ok:
            return q, True, total, ep, eo
        if best is None or ep + eo < best[2] + best[3]:
            best = (q, total, ep, eo)
        if clock() > deadline:
            return best[0], False, total, best[2], best[3]


class _ColdStarts:
    """The starts of :func:`solve_task_cold` in order: the nearer of ``q0`` and the nearest seed, the other, the next
    seeds by pose distance, then random configurations (the ranking and the generator made only when needed)."""

    def __init__(self, kin: _Kinematics, table: ColdSeeds | None, goal: FloatArray, q0: FloatArray, seed: int):
        self.kin, self.table, self.q0, self.seed = kin, table, q0, seed
        self.queue: list[FloatArray] = [q0]
        self.ranked = False
        self.taken = 0
        self.rng: np.random.Generator | None = None
        if table is not None:
            f = _feature(goal, kin.target_R, kin.mode)
            d = table.ranking @ f.astype(np.float32)
            self.d = d
            nearest = int(np.argmin(d))
            kin.hold(q0)
            pin.framesForwardKinematics(kin.model, kin.data, q0)
            f0 = _feature(kin.p, kin.R, kin.mode)
            f0[12] = 0.0
            d0 = f0 @ (f0 - 2.0 * f)  # |f0|² - 2 f0·f: the same offset -|f|² as in d
            seed_q = table.q[nearest]
            self.queue = [q0, seed_q] if d0 <= d[nearest] else [seed_q, q0]
            self.nearest = nearest

    def next(self) -> FloatArray:
        if self.queue:
            return np.array(self.queue.pop(0), dtype=float)
        if self.table is not None and not self.ranked:
            self.ranked = True
            count = min(SEED_STARTS + 1, self.d.size)
            best = np.argpartition(self.d, count - 1)[:count]
            best = best[np.argsort(self.d[best])]
            self.queue = [self.table.q[i] for i in best if i != self.nearest][:SEED_STARTS]
            if self.queue:
                return np.array(self.queue.pop(0), dtype=float)
        if self.rng is None:
            self.rng = np.random.default_rng(self.seed)
        info = self.kin.info
        if info.plain:
            return self.rng.uniform(np.maximum(info.lower, -np.pi), np.minimum(info.upper, np.pi))
        return np.asarray(pin.randomConfiguration(self.kin.model), dtype=float)
