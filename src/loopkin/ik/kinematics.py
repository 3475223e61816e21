"""What the numerical IK solvers share (:mod:`loopkin.ik.general`, :mod:`loopkin.ik.cold`): their tolerances, what
they need of a model (:class:`ModelInfo`), one task's error and Jacobian on raw arrays (:class:`TaskKinematics`)
and the damped least-squares solver (:func:`damped_solve`)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dposv

from loopkin.errors import InvalidInput
from loopkin.ik.so3 import log3_parts, log_weights
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

TOL_POSITION = 1e-10  # [m]
TOL_ORIENTATION = 1e-9  # [rad]
#: The iteration aims 100× below the tolerances (Newton converges quadratically: usually one step more at most),
#: so that a solution is not just at its tolerance and checks against it have room; success is still judged on
#: the tolerances, e.g. when round-off stops the line search short of the aim.
AIM = 1e-2
DAMPING = 1e-6
#: Error-proportional damping of the cold solver (:func:`solve_task_cold`), λ² = DAMPING² + ADAPTIVE·|e|².
ADAPTIVE = 1.0
#: Sufficient-decrease constant of the line search, and the step fraction below which it gives up.
ARMIJO = 1e-4
MIN_ALPHA = 1.0 / 2**20


@dataclass(frozen=True)
class ModelInfo:
    """What the solvers need of a model beyond Pinocchio's calls: ``plain`` (every joint has nq = nv, so
    q ⊕ Δ = q + Δ), ``revolute`` (nq,) (coordinates of 1-coordinate revolute joints: 2π turns give the same pose),
    the position limits ``lower``, ``upper`` (nq,)."""

    plain: bool
    revolute: NDArray[np.bool_]
    lower: FloatArray
    upper: FloatArray


_MODEL_INFO: dict[int, tuple[pin.Model, ModelInfo]] = {}


def model_info(model: pin.Model) -> ModelInfo:
    hit = _MODEL_INFO.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    revolute = np.zeros(model.nq, dtype=bool)
    for joint in model.joints[1:]:
        name = joint.shortname()
        if joint.nq == 1 and (name in ("JointModelRX", "JointModelRY", "JointModelRZ") or "Revolute" in name):
            revolute[joint.idx_q] = True
    info = ModelInfo(
        plain=all(joint.nq == joint.nv for joint in model.joints),
        revolute=revolute,
        lower=np.array(model.lowerPositionLimit, dtype=float),
        upper=np.array(model.upperPositionLimit, dtype=float),
    )
    if len(_MODEL_INFO) >= 64:
        _MODEL_INFO.clear()
    _MODEL_INFO[id(model)] = (model, info)  # the model is kept alive with its entry, so the id stays its own
    return info


def is_plain(model: pin.Model) -> bool:
    return model_info(model).plain


class TaskKinematics:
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
        self.info = model_info(model)
        self.plain = self.info.plain
        self.nv = model.nv
        self.aim_p, self.aim_o = AIM * TOL_POSITION, AIM * TOL_ORIENTATION
        self.p, self.R = placement_views(data, frame_id)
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
            self._pose, self._log_weights = pose_view(self.R, self.p), log_weights(self.target_R)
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
            w, near = log3_parts(parts[:, :3], parts[:, 3])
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


_PLACEMENT_VIEWS: dict[tuple[int, int], tuple[pin.Data, FloatArray, FloatArray]] = {}


def placement_views(data: pin.Data, frame_id: int) -> tuple[FloatArray, FloatArray]:
    """Live views (p (3,), R (3, 3)) of ``data.oMf[frame_id]``: every later frame placement shows through. Cached per
    ``data`` and frame (Pinocchio allocates the placements once per ``data``; making the views costs more than a
    Jacobian)."""
    key = (id(data), frame_id)
    hit = _PLACEMENT_VIEWS.get(key)
    if hit is not None and hit[0] is data:
        return hit[1], hit[2]
    if len(_PLACEMENT_VIEWS) >= 16:  # each entry keeps a pin.Data alive
        _PLACEMENT_VIEWS.clear()
    placement = data.oMf[frame_id]
    p, R = placement.translation, placement.rotation
    _PLACEMENT_VIEWS[key] = (data, p, R)  # data is kept alive with its views, so the id stays its own
    return p, R


def pose_view(R: FloatArray, p: FloatArray) -> FloatArray | None:
    """A (12,) read-only view [R column-major, p] of a placement whose views R (3, 3) and p (3,) lie back to back
    in memory (Pinocchio's SE3 stores the rotation, then the translation), or None if they do not."""
    r0 = R.__array_interface__["data"][0]
    if R.strides != (8, 24) or p.strides != (8,) or p.__array_interface__["data"][0] != r0 + 72:
        return None
    view: FloatArray = np.lib.stride_tricks.as_strided(R, shape=(12,), strides=(8,), writeable=False)
    return view


def damped_step(J: FloatArray, e: FloatArray, damping2: float) -> FloatArray:
    """Δ = Jᵀ (J Jᵀ + λ² 1)⁻¹ e (Cholesky, LAPACK ``dposv``); least squares if that matrix is not positive definite
    (λ too small at an exact singularity)."""
    A = J @ J.T
    A.flat[:: A.shape[0] + 1] += damping2
    _, w, info = dposv(A, e)
    if info != 0:
        return np.asarray(np.linalg.lstsq(J, e, rcond=None)[0], dtype=float)
    return np.asarray(J.T @ w, dtype=float)


def damped_solve(
    kin: TaskKinematics,
    goal: FloatArray,
    q: FloatArray,
    tol_position: float,
    tol_orientation: float,
    max_iter: int,
    max_step: float,
    adaptive: float = 0.0,
    deadline: float = math.inf,
    min_alpha: float = MIN_ALPHA,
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
        step = damped_step(J, e, lam2 + adaptive * merit * merit)
        norm = math.sqrt(step @ step)
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            trial = kin.moved(q, alpha * step)
            J_new, e_new, ep_new, eo_new = kin.evaluate(trial, goal)
            merit_new = kin.merit(e_new, ep_new, eo_new)
            if merit_new <= (1.0 - ARMIJO * alpha) * merit:
                break
            alpha *= 0.5
            if alpha < min_alpha:  # no descent: round-off near the solution, or a local minimum (unreachable)
                return q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo
        q, J, e, ep, eo, merit = trial, J_new, e_new, ep_new, eo_new, merit_new
    return q, bool(ep <= tol_position and eo <= tol_orientation), it, ep, eo


def goal_point(target: Any) -> FloatArray:
    goal = np.array(target, dtype=float)
    if goal.shape != (3,) or not np.isfinite(goal).all():
        raise InvalidInput("target", f"got {goal!r}", "three finite coordinates [m]")
    return goal


def start_configuration(model: pin.Model, q0: Any) -> FloatArray:
    """``q0`` as a fresh (nq,) array, or :class:`InvalidInput`."""
    q = np.array(q0, dtype=float)
    if q.shape != (model.nq,) or not np.isfinite(q).all():
        raise InvalidInput("q0", f"got shape {q.shape}", f"({model.nq},) finite joint positions")
    return q
