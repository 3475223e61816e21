"""The cold numerical IK (:func:`solve_task_cold`): Levenberg-Marquardt from the nearest seeds of the cold-seed table
(:mod:`loopkin.ik.seeds`), then random restarts, within a wall-time budget. A ``fixed`` task on a model whose joints
all have nq = nv runs a written-out loop (:func:`fixed_evaluator`, :func:`_damped_solve_fixed`: few array operations
per step, full Newton steps while the error is below :data:`NEWTON_BELOW`); other tasks the general damped solver."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv, dposv

from loopkin.errors import InvalidInput
from loopkin.ik.kinematics import (
    ADAPTIVE,
    AIM,
    ARMIJO,
    DAMPING,
    TOL_ORIENTATION,
    TOL_POSITION,
    TaskKinematics,
    damped_solve,
    goal_point,
    pose_view,
    start_configuration,
)
from loopkin.ik.seeds import SEED_STARTS, ColdSeeds, cold_seeds, pose_feature, wrap_into_limits
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

#: The cold solver gives up a start after 6 halvings of a step (a local minimum): the next start is cheaper than
#: more halvings (measured on 400 random UR5 poses: 99.5 % solved within 150 evaluations, against 99.0 % with 20).
COLD_MIN_ALPHA = 1.0 / 2**6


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
    Levenberg-Marquardt solver (``max_iter`` steps per start; for a ``fixed`` task on a model with nq = nv, full
    Newton steps while |e| < :data:`NEWTON_BELOW`) from ``q0`` or the seed of ``seeds`` nearest to the
    target pose, whichever is nearer, then the other, then the next :data:`SEED_STARTS` seeds in order of pose
    distance (``seeds`` True: the cached :func:`cold_seeds`; False or None: ``q0`` only), then from random
    configurations (numpy ``seed``; uniform in each joint's position range clipped to ±π; models with continuous
    joints use ``pin.randomConfiguration``), as TRAC-IK restarts. The held joints stay at home. A solution counts
    only within the joint position limits (revolute joints wrapped by 2π into them). Returns as :func:`solve_task`
    (the best attempt when none succeeds; iterations summed over the attempts). The budget starts once the seed
    table is built (the first call for a model and task builds it). ``clock`` [s] measures it: wall time by
    default; ``time.thread_time`` gives a budget of this thread's CPU time, which a loaded machine does not eat."""
    goal = goal_point(target)
    start = start_configuration(model, q0)
    if not (math.isfinite(budget) and budget > 0.0):
        raise InvalidInput("budget", f"{budget!r}", "a finite time > 0 [s]")
    table = cold_seeds(model, frame_id, task) if seeds is True else (seeds or None)
    deadline = clock() + budget  # a table built on this call (once per model and task) is not counted
    kin = TaskKinematics(model, data, frame_id, task)
    info = kin.info
    pose = _pose_view(data, frame_id, kin) if info.plain and kin.mode == "fixed" else None
    evaluate = fixed_evaluator(kin, pose, goal) if pose is not None else None
    starts = _ColdStarts(kin, table, goal, start, seed)
    total = 0
    best: tuple[FloatArray, int, float, float] | None = None
    while True:
        q = starts.next()
        if evaluate is not None:
            q, ok, it, ep, eo = _damped_solve_fixed(
                kin, evaluate, q, max_iter, 0.5, ADAPTIVE, deadline, COLD_MIN_ALPHA, clock, NEWTON_BELOW
            )
        else:
            q, ok, it, ep, eo = damped_solve(
                kin, goal, q, TOL_POSITION, TOL_ORIENTATION, max_iter, 0.5, ADAPTIVE, deadline, COLD_MIN_ALPHA, clock
            )
        total += it
        if ok and info.plain:
            ok = wrap_into_limits(q, info.revolute, info.lower, info.upper)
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

    def __init__(self, kin: TaskKinematics, table: ColdSeeds | None, goal: FloatArray, q0: FloatArray, seed: int):
        self.kin, self.table, self.q0, self.seed = kin, table, q0, seed
        self.queue: list[FloatArray] = [q0]
        self.ranked = False
        self.taken = 0
        self.rng: np.random.Generator | None = None
        if table is not None:
            f = pose_feature(goal, kin.target_R, kin.mode)
            self.f32 = f32 = f.astype(np.float32)
            cell = int((f32 @ table.center_ranking).argmin())  # the nearest seed is nearly always in this cell
            dc = f32 @ table.cell_ranking[cell]
            j = int(dc.argmin())
            nearest = int(table.cell_index[cell][j])
            kin.hold(q0)
            key = q0.tobytes()
            hit = table.start_features.get(key)
            if hit is None:  # the start's feature [f0, 0] and |f0|², kept: callers mostly start every pose from one q0
                pin.framesForwardKinematics(kin.model, kin.data, q0)
                f0 = pose_feature(kin.p, kin.R, kin.mode)
                f0[12] = 0.0
                if len(table.start_features) >= 64:
                    table.start_features.clear()
                hit = table.start_features[key] = (f0, float(f0 @ f0))
            d0 = hit[1] - 2.0 * float(hit[0] @ f)  # |f0|² - 2 f0·f: the same offset -|f|² as in d
            seed_q = table.q[nearest]
            self.queue = [q0, seed_q] if d0 <= dc[j] else [seed_q, q0]
            self.nearest = nearest

    def next(self) -> FloatArray:
        if self.queue:
            return np.array(self.queue.pop(0), dtype=float)
        if self.table is not None and not self.ranked:
            self.ranked = True
            d = self.f32 @ self.table.ranking  # the whole table, now that the nearest cell's seed did not do
            count = min(SEED_STARTS + 1, d.size)
            best = np.argpartition(d, count - 1)[:count]
            best = best[np.argsort(d[best])]
            self.queue = [self.table.q[i] for i in best if i != self.nearest][:SEED_STARTS]
            if self.queue:
                return np.array(self.queue.pop(0), dtype=float)
        if self.rng is None:
            self.rng = np.random.default_rng(self.seed)
        info = self.kin.info
        if info.plain:
            return self.rng.uniform(np.maximum(info.lower, -np.pi), np.minimum(info.upper, np.pi))
        return np.asarray(pin.randomConfiguration(self.kin.model), dtype=float)


_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_POSE_VIEWS: dict[tuple[int, int], tuple[pin.Data, FloatArray | None]] = {}


def _pose_view(data: pin.Data, frame_id: int, kin: TaskKinematics) -> FloatArray | None:
    """The cached :func:`~loopkin.ik.kinematics.pose_view` of frame ``frame_id`` of ``data`` (its placements stay
    where they are for the life of ``data``)."""
    key = (id(data), frame_id)
    hit = _POSE_VIEWS.get(key)
    if hit is not None and hit[0] is data:
        return hit[1]
    if len(_POSE_VIEWS) >= 16:
        _POSE_VIEWS.clear()
    view = pose_view(kin.R, kin.p)
    _POSE_VIEWS[key] = (data, view)  # data is kept alive with its view, so the id stays its own
    return view


#: Below this merit |e| (position [m] and angle [rad] together) the ``fixed``-task loop of the cold solver takes full
#: Newton steps J⁻¹ e (LAPACK ``dgesv``; a singular J: the damped step) instead of damped ones, still capped and
#: backtracked: one LAPACK call instead of four array operations per step. From the nearest seeds (|e| 0.3-0.6)
#: Newton needs no more steps than the damping: measured on 1500 random UR5 poses, median 7 steps either way,
#: 99.6 % solved within 100 steps against 98.9 % with damped steps only (0), 99.1 % below 1e-3.
NEWTON_BELOW = 1.0


def rotation_weights(target_R: FloatArray) -> FloatArray:
    """(12, 7) W with [-p, vee(R* Rᵀ - R R*ᵀ), tr(R* Rᵀ)] = [vec(R), p] W (vec column-major, R*: ``target_R``): the
    position error (less the goal) and what the SO(3) log of R* Rᵀ needs, from a tool placement in one product.
    The entries of R* go where :data:`_W_TO`, :data:`_W_FROM` and :data:`_W_SIGN` say (built once below from the
    products written out)."""
    W = _W_BASE.copy()
    W.ravel()[_W_TO] = np.asarray(target_R, dtype=float).ravel()[_W_FROM] * _W_SIGN
    return W


def _weight_layout() -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """W's constant part (-1 on the position rows) and where each entry of R* (C order) goes, with its sign: row
    3k + b of W multiplies R[b, k]; (R* Rᵀ)ab = Σ_k R*[a, k] R[b, k]."""
    base = np.zeros((12, 7))
    base[9, 0] = base[10, 1] = base[11, 2] = -1.0
    to, source, sign = [], [], []
    for k in range(3):
        for col, (plus, minus) in enumerate(((2, 1), (0, 2), (1, 0))):  # vee: (M21 - M12, M02 - M20, M10 - M01)
            for a, b, s in ((plus, minus, 1.0), (minus, plus, -1.0)):  # +M[a, b]: R[b, k] times R*[a, k]
                to.append((3 * k + b) * 7 + 3 + col)
                source.append(3 * a + k)
                sign.append(s)
        for b in range(3):  # tr M = Σ R*[b, k] R[b, k]
            to.append((3 * k + b) * 7 + 6)
            source.append(3 * b + k)
            sign.append(1.0)
    return base, np.array(to), np.array(source), np.array(sign)


_W_BASE, _W_TO, _W_FROM, _W_SIGN = _weight_layout()
_EYE6 = np.eye(6)
_EYE6.flags.writeable = False


#: (J_r (6, k), e (6 floats, a list: LAPACK takes it as it is), position error [m], orientation error [rad]).
Evaluation = tuple[FloatArray, list[float], float, float]


def fixed_evaluator(kin: TaskKinematics, pose: FloatArray, goal: FloatArray) -> Callable[[FloatArray], Evaluation]:
    """:meth:`TaskKinematics.evaluate` of a ``fixed`` task for ``goal`` (3,) [m] with few array operations: the
    returned call gives ``(J_r, e, position error [m], orientation error [rad])`` at q, as ``evaluate`` does to
    round-off (e as a list of floats). ``pose`` is the (12,) live view [R column-major, p] of the tool placement
    (:func:`~loopkin.ik.kinematics.pose_view`): one product with :func:`rotation_weights` gives the position error
    and the vee and trace of R* Rᵀ, and the log is taken on Python floats (θ/(2 sin θ)·vee, as
    :func:`~loopkin.ik.so3.log3_parts`; ``pin.log3`` within 0.45 rad of π)."""
    model, data, frame, target_R, R = kin.model, kin.data, kin.frame_id, kin.target_R, kin.R
    active = kin.active
    jacobian, log3, dot = pin.computeFrameJacobian, pin.log3, np.dot
    sqrt, atan2 = math.sqrt, math.atan2
    W = rotation_weights(target_R)
    gx, gy, gz = goal.tolist()

    def evaluate(x: FloatArray) -> Evaluation:
        J = jacobian(model, data, x, frame, _LWA)
        o = pose.dot(W).tolist()
        ex, ey, ez = gx + o[0], gy + o[1], gz + o[2]
        ux, uy, uz, c = o[3], o[4], o[5], o[6] - 1.0
        if c < -1.8:  # within 0.45 rad of π: vee → 0, the axis comes from R's symmetric part
            wx, wy, wz = log3(dot(target_R, R.T)).tolist()
            eo = sqrt(wx * wx + wy * wy + wz * wz)
        else:
            s = sqrt(ux * ux + uy * uy + uz * uz)
            if s > 2e-8:
                eo = atan2(s, c)
                f = eo / s
            else:  # θ/(2 sin θ) = 1/2 in double precision
                f, eo = 0.5, 0.5 * s
            wx, wy, wz = ux * f, uy * f, uz * f
        if active is not None:
            J = J[:, active]
        return J, [ex, ey, ez, wx, wy, wz], sqrt(ex * ex + ey * ey + ez * ez), eo

    return evaluate


def _damped_solve_fixed(
    kin: TaskKinematics,
    evaluate: Callable[[FloatArray], Evaluation],
    q: FloatArray,
    max_iter: int,
    max_step: float,
    adaptive: float,
    deadline: float,
    min_alpha: float,
    clock: Callable[[], float],
    newton_below: float = NEWTON_BELOW,
) -> tuple[FloatArray, bool, int, float, float]:
    """:func:`~loopkin.ik.kinematics.damped_solve` for a ``fixed`` task on a model whose joints all have nq = nv
    (``evaluate``: the task's :func:`fixed_evaluator`), written out in one loop with few array
    operations per step, at :data:`TOL_POSITION` and :data:`TOL_ORIENTATION`. The steps: below a merit of
    ``newton_below`` full Newton steps J⁻¹ e (``dgesv``), else (and where J is singular) the damped solver's
    Jᵀ (J Jᵀ + λ² 1)⁻¹ e (``dposv``); either capped at ``max_step`` and backtracked (Armijo). With ``newton_below``
    = 0 the iterates are the damped solver's, up to round-off."""
    kin.hold(q)
    active = kin.active
    dot, sqrt, eye = np.dot, math.sqrt, _EYE6
    lam2 = DAMPING * DAMPING
    aim_p, aim_o = AIM * TOL_POSITION, AIM * TOL_ORIENTATION
    timed = deadline < math.inf
    J, e, ep, eo = evaluate(q)
    merit = math.hypot(ep, eo)
    it = 0
    while not (ep <= aim_p and eo <= aim_o) and it < max_iter:
        if timed and clock() > deadline:
            break
        it += 1
        info = 1
        if merit < newton_below:
            _, _, step, info = dgesv(J, e)
        if info != 0:
            A = dot(J, J.T)
            A += (lam2 + adaptive * merit * merit) * eye
            _, w, info = dposv(A, e)
            # λ² > 0 keeps A positive definite unless |e| and DAMPING underflow: then least squares
            step = dot(J.T, w) if info == 0 else np.asarray(np.linalg.lstsq(J, e, rcond=None)[0], dtype=float)
        norm = sqrt(step.dot(step))
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            if active is None:
                trial = q + step if alpha == 1.0 else q + alpha * step
            else:
                trial = q.copy()
                trial[active] += alpha * step
            J_new, e_new, ep_new, eo_new = evaluate(trial)
            merit_new = math.hypot(ep_new, eo_new)
            if merit_new <= (1.0 - ARMIJO * alpha) * merit:
                break
            alpha *= 0.5
            if alpha < min_alpha:  # no descent: round-off near the solution, or a local minimum (unreachable)
                return q, bool(ep <= TOL_POSITION and eo <= TOL_ORIENTATION), it, ep, eo
        q, J, e, ep, eo, merit = trial, J_new, e_new, ep_new, eo_new, merit_new
    return q, bool(ep <= TOL_POSITION and eo <= TOL_ORIENTATION), it, ep, eo
