"""Reference numerical IK: damped least squares on Pinocchio's tool-frame Jacobian (position task only).

One step solves (J Jᵀ + λ² 1) w = e, Δq = Jᵀ w, with J the 3×nv position rows of the LOCAL_WORLD_ALIGNED frame
Jacobian, e = target - p(q) [m] and λ the damping [m]; the step is capped at ``max_step`` and shortened by
backtracking until the error norm drops (Armijo, c = 1e-4). Joint limits are not enforced: the solver finds the
configuration the equations give, limits are checked downstream (clipping would also stop it from matching analytic
branches that lie outside the limits).

For the paper's 3-DoF arms (nq = nv = 3) the iteration runs on Python floats with a closed-form (adjugate) 3×3
solve, about 10× faster than numpy on such small arrays; other models take a general numpy path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.robots import Arm

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_ARMIJO = 1e-4  # sufficient-decrease constant of the line search
_MIN_ALPHA = 1.0 / 2**20  # give up the line search below this step fraction


@dataclass(frozen=True)
class IKPathResult:
    """Numerical IK along a path: ``q`` (N, nq) [rad or m], ``success`` (N,) bool, ``iterations`` (N,) Newton
    steps taken, ``error`` (N,) final tool position error |target - p(q)| [m]."""

    q: FloatArray
    success: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    error: FloatArray

    def __post_init__(self) -> None:
        n = self.q.shape[0]
        if self.q.ndim != 2:
            raise ValueError("IKPathResult.q must have shape (N, nq)")
        for name in ("success", "iterations", "error"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"IKPathResult.{name} must have shape (N,) with N = {n}")

    @property
    def all_converged(self) -> bool:
        return bool(self.success.all())


def _check_options(tol: float, max_iter: int, damping: float, max_step: float) -> None:
    if not (math.isfinite(tol) and tol > 0.0):
        raise InvalidInput("tol", f"{tol!r}", "a finite tolerance > 0 [m]")
    if int(max_iter) != max_iter or max_iter < 1:
        raise InvalidInput("max_iter", f"{max_iter!r}", "an integer ≥ 1")
    if not (math.isfinite(damping) and damping >= 0.0):
        raise InvalidInput("damping", f"{damping!r}", "a finite damping ≥ 0 [m]")
    if not (math.isfinite(max_step) and max_step > 0.0):
        raise InvalidInput("max_step", f"{max_step!r}", "a finite step bound > 0 [rad or m]")


def solve_dls(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    target: Any,
    q0: Any,
    tol: float = 1e-10,
    max_iter: int = 50,
    damping: float = 1e-4,
    max_step: float = 0.5,
) -> tuple[FloatArray, bool, int, float]:
    """Move frame ``frame_id``'s origin to ``target`` (3,) [m], expressed in the model's world (the arm's base).

    Starts at ``q0`` (nq,), stops when the error is ≤ ``tol`` [m] (success), after ``max_iter`` steps, or when
    the line search cannot reduce the error (both failures). ``data`` is overwritten. Returns
    ``(q (nq,), success, iterations, error [m])``.
    """
    _check_options(tol, max_iter, damping, max_step)
    goal = np.asarray(target, dtype=float)
    q = np.array(q0, dtype=float)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise InvalidInput("target", f"got {goal!r}", "three finite coordinates [m]")
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise InvalidInput("q0", f"got shape {q.shape}", f"({model.nq},) finite joint positions")
    if not 0 <= frame_id < model.nframes:
        raise InvalidInput("frame_id", f"{frame_id!r}", f"a frame index in [0, {model.nframes})")
    if model.nq == 3 and model.nv == 3:
        return _solve_3dof(model, data, frame_id, goal, q, tol, int(max_iter), damping, max_step)
    return _solve_general(model, data, frame_id, goal, q, tol, int(max_iter), damping, max_step)


def _solve_3dof(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    goal: FloatArray,
    q: FloatArray,
    tol: float,
    max_iter: int,
    damping: float,
    max_step: float,
) -> tuple[FloatArray, bool, int, float]:
    """DLS for nq = nv = 3 on Python floats; ``q`` is used as the buffer handed to Pinocchio."""
    p = data.oMf[frame_id].translation  # a view into data: follows every later update of data.oMf
    tx, ty, tz = goal.tolist()
    q0_, q1_, q2_ = q.tolist()
    r0, r1, r2, ok, it, err, _ = _dls3(
        model, data, frame_id, p, q, tx, ty, tz, q0_, q1_, q2_, tol, max_iter, damping * damping, max_step
    )
    q[0], q[1], q[2] = r0, r1, r2
    return q, ok, it, err


def _dls3(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    p: FloatArray,
    q: FloatArray,
    tx: float,
    ty: float,
    tz: float,
    q0_: float,
    q1_: float,
    q2_: float,
    tol: float,
    max_iter: int,
    lam2: float,
    max_step: float,
    J: FloatArray | None = None,
) -> tuple[float, float, float, bool, int, float, FloatArray]:
    """The 3-DoF iteration. ``p`` is the view of the frame's translation in ``data``, ``q`` a (3,) scratch buffer,
    (tx, ty, tz) the target [m], (q0_, q1_, q2_) the start, ``lam2`` = λ² [m²]. ``J``: the Jacobian at the start
    when ``data`` already holds the kinematics there (the last evaluation of the previous call ended on it), which
    saves one Pinocchio call. Returns the joint positions, success, steps taken, final error [m] and the Jacobian
    of the last evaluation (at the returned q when successful)."""
    jacobian = pin.computeFrameJacobian
    q[0], q[1], q[2] = q0_, q1_, q2_
    if J is None:
        J = jacobian(model, data, q, frame_id, _LWA)
    px, py, pz = p.tolist()
    ex, ey, ez = tx - px, ty - py, tz - pz
    err = math.sqrt(ex * ex + ey * ey + ez * ez)
    it = 0
    while err > tol and it < max_iter:
        it += 1
        (a, b, c), (d, e, f), (g, h, i) = J.tolist()[:3]  # tolist then slice: cheaper than slicing the array
        # A = J Jᵀ + λ² 1 (symmetric) and its adjugate: w = adj(A) e / det(A)
        A00, A01, A02 = a * a + b * b + c * c + lam2, a * d + b * e + c * f, a * g + b * h + c * i
        A11, A12, A22 = d * d + e * e + f * f + lam2, d * g + e * h + f * i, g * g + h * h + i * i + lam2
        C00, C01, C02 = A11 * A22 - A12 * A12, A02 * A12 - A01 * A22, A01 * A12 - A02 * A11
        C11, C12, C22 = A00 * A22 - A02 * A02, A01 * A02 - A00 * A12, A00 * A11 - A01 * A01
        det = A00 * C00 + A01 * C01 + A02 * C02
        if not det > 0.0:  # J = 0 and no damping: no direction to move in
            break
        w0 = (C00 * ex + C01 * ey + C02 * ez) / det
        w1 = (C01 * ex + C11 * ey + C12 * ez) / det
        w2 = (C02 * ex + C12 * ey + C22 * ez) / det
        d0, d1, d2 = a * w0 + d * w1 + g * w2, b * w0 + e * w1 + h * w2, c * w0 + f * w1 + i * w2
        norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            r0, r1, r2 = q0_ + alpha * d0, q1_ + alpha * d1, q2_ + alpha * d2
            q[0], q[1], q[2] = r0, r1, r2
            J = jacobian(model, data, q, frame_id, _LWA)
            px, py, pz = p.tolist()
            nx, ny, nz = tx - px, ty - py, tz - pz
            new = math.sqrt(nx * nx + ny * ny + nz * nz)
            if new <= (1.0 - _ARMIJO * alpha) * err:
                break
            alpha *= 0.5
            if alpha < _MIN_ALPHA:  # no descent: a local minimum of the error (e.g. an unreachable target)
                return q0_, q1_, q2_, False, it, err, J
        q0_, q1_, q2_ = r0, r1, r2
        ex, ey, ez, err = nx, ny, nz, new
    return q0_, q1_, q2_, err <= tol, it, err, J


def _solve_general(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    goal: FloatArray,
    q: FloatArray,
    tol: float,
    max_iter: int,
    damping: float,
    max_step: float,
) -> tuple[FloatArray, bool, int, float]:
    """The same iteration with numpy and ``pin.integrate``, for any model."""
    lam2 = damping * damping
    J = pin.computeFrameJacobian(model, data, q, frame_id, _LWA)[:3]
    e = goal - data.oMf[frame_id].translation
    err = float(np.linalg.norm(e))
    it = 0
    while err > tol and it < max_iter:
        it += 1
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(3), e)
        norm = float(np.linalg.norm(dq))
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            trial = pin.integrate(model, q, alpha * dq)
            J_trial = pin.computeFrameJacobian(model, data, trial, frame_id, _LWA)[:3]
            e_trial = goal - data.oMf[frame_id].translation
            new = float(np.linalg.norm(e_trial))
            if new <= (1.0 - _ARMIJO * alpha) * err:
                break
            alpha *= 0.5
            if alpha < _MIN_ALPHA:
                return q, False, it, err
        q, J, e, err = trial, J_trial, e_trial, new
    return np.asarray(q, dtype=float), err <= tol, it, err


def solve_dls_path(
    arm: Arm,
    points_base: Any,
    q0: Any,
    tol: float = 1e-10,
    max_iter: int = 50,
    damping: float = 1e-4,
    max_step: float = 0.5,
    predict: bool = False,
) -> IKPathResult:
    """:func:`solve_dls` for every point of ``points_base`` (N, 3) [m] (the arm's base frame), in order.

    Sample 0 starts at ``q0`` (nq,); every later sample starts at the previous sample's result, or with
    ``predict`` at its linear extrapolation q_k-1 + (q_k-1 - q_k-2) (about one Newton step per sample instead of
    two on a finely sampled path). One ``pin.Data`` is reused for the whole path.
    """
    _check_options(tol, max_iter, damping, max_step)
    points = np.asarray(points_base, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise InvalidInput("points", f"got shape {points.shape}", "an (N, 3) array of finite points [m]")
    model = arm.model
    start = np.array(q0, dtype=float)
    if start.shape != (model.nq,) or not np.all(np.isfinite(start)):
        raise InvalidInput("q0", f"got shape {start.shape}", f"({model.nq},) finite joint positions")
    data = model.createData()
    n = points.shape[0]
    frame_id = arm.tool_frame_id
    if model.nq == 3 and model.nv == 3:
        p = data.oMf[frame_id].translation  # view, see _solve_3dof
        buffer = np.zeros(3)
        lam2 = damping * damping
        rows: list[tuple[float, float, float, bool, int, float]] = []
        q0_, q1_, q2_ = start.tolist()
        v0 = v1 = v2 = 0.0  # previous step, for the predictor
        J: FloatArray | None = None  # the Jacobian at the start, when data already holds it
        for tx, ty, tz in points.tolist():
            s0, s1, s2, ok, it, err, J_last = _dls3(
                model,
                data,
                frame_id,
                p,
                buffer,
                tx,
                ty,
                tz,
                q0_ + v0,
                q1_ + v1,
                q2_ + v2,
                tol,
                int(max_iter),
                lam2,
                max_step,
                J,
            )
            if predict and rows:
                v0, v1, v2 = s0 - q0_, s1 - q1_, s2 - q2_
            # Without the predictor the next sample starts where this one ended, where data (and J_last) already
            # are after a success: its first Jacobian is free.
            J = J_last if ok and not predict else None
            q0_, q1_, q2_ = s0, s1, s2
            rows.append((q0_, q1_, q2_, ok, it, err))
        table = np.array(rows, dtype=float).reshape(n, 6)
        return IKPathResult(
            q=table[:, :3].copy(),
            success=table[:, 3] > 0.5,
            iterations=table[:, 4].astype(np.int64),
            error=table[:, 5].copy(),
        )
    q = np.empty((n, model.nq))
    success = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    error = np.empty(n)
    step = np.zeros(model.nv)
    current = start
    for k in range(n):
        guess = pin.integrate(model, current, step) if predict and k > 1 else current
        result, ok, it, err = _solve_general(
            model, data, frame_id, points[k], guess, tol, int(max_iter), damping, max_step
        )
        if predict and k > 0:
            step = pin.difference(model, current, result)
        current = result
        q[k], success[k], iterations[k], error[k] = current, ok, it, err
    return IKPathResult(q=q, success=success, iterations=iterations, error=error)
