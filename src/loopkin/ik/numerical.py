"""Reference numerical IK: damped least squares on Pinocchio's tool-frame Jacobian (position task only).

One step solves (J Jᵀ + λ² 1) w = e, Δq = Jᵀ w, with J the 3×nv position rows of the LOCAL_WORLD_ALIGNED frame
Jacobian, e = target - p(q) [m] and λ the damping [m]; the step is capped at ``max_step`` and shortened by
backtracking until the error norm drops (Armijo, c = 1e-4). Joint limits are not enforced: the solver finds the
configuration the equations give, limits are checked downstream (clipping would also stop it from matching analytic
branches that lie outside the limits).

The iteration (:func:`_dls`) is written once. What it iterates on is a kinematics object: for the paper's 3-DoF
arms (nq = nv = 3, :class:`_Floats3`) configurations are tuples of Python floats and the 3×3 solve is a closed-form
adjugate, about 10× faster than numpy on such small arrays; any other model (:class:`_General`) uses numpy and
``pin.integrate``. Both give the same iterates up to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.arms.base import Arm
from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, as_point, as_points, as_real_array, require_shape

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
        require_shape("IKPathResult.q", self.q, (None, None))
        n = self.q.shape[0]
        for name in ("success", "iterations", "error"):
            require_shape(f"IKPathResult.{name}", getattr(self, name), (n,))

    @property
    def all_converged(self) -> bool:
        return bool(self.success.all())


def _validate_options(tol: float, max_iter: int, damping: float, max_step: float) -> None:
    if not (math.isfinite(tol) and tol > 0.0):
        raise InvalidInput("tol", f"{tol!r}", "a finite tolerance > 0 [m]")
    if int(max_iter) != max_iter or max_iter < 1:
        raise InvalidInput("max_iter", f"{max_iter!r}", "an integer ≥ 1")
    if not (math.isfinite(damping) and damping >= 0.0):
        raise InvalidInput("damping", f"{damping!r}", "a finite damping ≥ 0 [m]")
    if not (math.isfinite(max_step) and max_step > 0.0):
        raise InvalidInput("max_step", f"{max_step!r}", "a finite step bound > 0 [rad or m]")


Config = TypeVar("Config")


class _Kinematics(Protocol[Config]):
    """What :func:`_dls` needs of a model: the error at a configuration, the DLS direction there, and a move."""

    def error(self, q: Config) -> float:
        """|target - p(q)| [m]; remembers e and J at ``q`` for :meth:`direction`."""
        ...

    def direction(self, q: Config) -> tuple[Config, float] | None:
        """The DLS step Δq = Jᵀ (J Jᵀ + λ² 1)⁻¹ e at ``q`` (the last configuration passed to :meth:`error`) and its
        norm, or None when there is no direction to move in."""
        ...

    def moved(self, q: Config, alpha: float, step: Config) -> Config:
        """q ⊕ alpha Δq."""
        ...


def _dls(
    kin: _Kinematics[Config], q: Config, tol: float, max_iter: int, max_step: float
) -> tuple[Config, bool, int, float]:
    """Damped least squares with a capped step and Armijo backtracking, from ``q``: the one iteration of this module.

    Returns ``(q, success, iterations, error [m])``; on failure q is the best configuration reached. After a success
    ``kin`` was last evaluated at the returned q.
    """
    err = kin.error(q)
    it = 0
    while err > tol and it < max_iter:
        it += 1
        found = kin.direction(q)
        if found is None:
            break
        step, norm = found
        alpha = 1.0 if norm <= max_step else max_step / norm
        while True:
            trial = kin.moved(q, alpha, step)
            new = kin.error(trial)
            if new <= (1.0 - _ARMIJO * alpha) * err:
                break
            alpha *= 0.5
            if alpha < _MIN_ALPHA:  # no descent: a local minimum of the error (e.g. an unreachable target)
                return q, False, it, err
        q, err = trial, new
    return q, err <= tol, it, err


Floats3 = tuple[float, float, float]


class _Floats3:
    """nq = nv = 3 on Python floats. ``data`` is reused; the Jacobian of the last evaluated q is kept, so starting
    again where the last evaluation ended (the next sample of a warm-started path) costs no Pinocchio call."""

    def __init__(self, model: pin.Model, data: pin.Data, frame_id: int, damping: float) -> None:
        self.model, self.data, self.frame_id = model, data, frame_id
        self.lam2 = damping * damping
        self.buffer = np.zeros(3)  # the q handed to Pinocchio
        self.p = data.oMf[frame_id].translation  # a view into data: follows every later update of data.oMf
        self.target: Floats3 = (0.0, 0.0, 0.0)
        self.at: Floats3 | None = None  # the q that data, J and e belong to
        self.J: list[list[float]] = []
        self.e: Floats3 = (0.0, 0.0, 0.0)

    def error(self, q: Floats3) -> float:
        if q != self.at:
            b = self.buffer
            b[0], b[1], b[2] = q
            self.J = pin.computeFrameJacobian(self.model, self.data, b, self.frame_id, _LWA).tolist()[:3]
            self.at = q
        px, py, pz = self.p.tolist()
        tx, ty, tz = self.target
        ex, ey, ez = tx - px, ty - py, tz - pz
        self.e = (ex, ey, ez)
        return math.sqrt(ex * ex + ey * ey + ez * ez)

    def direction(self, q: Floats3) -> tuple[Floats3, float] | None:
        (a, b, c), (d, e, f), (g, h, i) = self.J
        ex, ey, ez = self.e
        lam2 = self.lam2
        # A = J Jᵀ + λ² 1 (symmetric) and its adjugate: w = adj(A) e / det(A)
        A00, A01, A02 = a * a + b * b + c * c + lam2, a * d + b * e + c * f, a * g + b * h + c * i
        A11, A12, A22 = d * d + e * e + f * f + lam2, d * g + e * h + f * i, g * g + h * h + i * i + lam2
        C00, C01, C02 = A11 * A22 - A12 * A12, A02 * A12 - A01 * A22, A01 * A12 - A02 * A11
        C11, C12, C22 = A00 * A22 - A02 * A02, A01 * A02 - A00 * A12, A00 * A11 - A01 * A01
        det = A00 * C00 + A01 * C01 + A02 * C02
        if not det > 0.0:  # J = 0 and no damping: no direction to move in
            return None
        w0 = (C00 * ex + C01 * ey + C02 * ez) / det
        w1 = (C01 * ex + C11 * ey + C12 * ez) / det
        w2 = (C02 * ex + C12 * ey + C22 * ez) / det
        d0, d1, d2 = a * w0 + d * w1 + g * w2, b * w0 + e * w1 + h * w2, c * w0 + f * w1 + i * w2
        return (d0, d1, d2), math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)

    def moved(self, q: Floats3, alpha: float, step: Floats3) -> Floats3:
        return (q[0] + alpha * step[0], q[1] + alpha * step[1], q[2] + alpha * step[2])


class _General:
    """Any model, on numpy arrays, configurations moved by ``pin.integrate``."""

    def __init__(self, model: pin.Model, data: pin.Data, frame_id: int, damping: float) -> None:
        self.model, self.data, self.frame_id = model, data, frame_id
        self.lam2 = damping * damping
        self.target = np.zeros(3)
        self.J = np.zeros((3, model.nv))
        self.e = np.zeros(3)

    def error(self, q: FloatArray) -> float:
        self.J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LWA)[:3]
        self.e = self.target - self.data.oMf[self.frame_id].translation
        return float(np.linalg.norm(self.e))

    def direction(self, q: FloatArray) -> tuple[FloatArray, float] | None:
        A = self.J @ self.J.T + self.lam2 * np.eye(3)
        if not np.linalg.det(A) > 0.0:
            return None
        step = self.J.T @ np.linalg.solve(A, self.e)
        return step, float(np.linalg.norm(step))

    def moved(self, q: FloatArray, alpha: float, step: FloatArray) -> FloatArray:
        return np.asarray(pin.integrate(self.model, q, alpha * step), dtype=float)


def _kinematics(model: pin.Model, data: pin.Data, frame_id: int, damping: float, general: bool) -> _Floats3 | _General:
    if model.nq == 3 and model.nv == 3 and not general:
        return _Floats3(model, data, frame_id, damping)
    return _General(model, data, frame_id, damping)


def _validate_start(model: pin.Model, q0: Any) -> FloatArray:
    start = as_real_array("q0", q0, f"({model.nq},) finite joint positions")
    if start.shape != (model.nq,) or not np.all(np.isfinite(start)):
        raise InvalidInput("q0", f"got shape {start.shape}", f"({model.nq},) finite joint positions")
    return start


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
    *,
    general: bool = False,
) -> tuple[FloatArray, bool, int, float]:
    """Move frame ``frame_id``'s origin to ``target`` (3,) [m], expressed in the model's world (the arm's base).

    Starts at ``q0`` (nq,), stops when the error is ≤ ``tol`` [m] (success), after ``max_iter`` steps, or when
    the line search cannot reduce the error (both failures). ``data`` is overwritten. ``general`` forces the numpy
    kinematics for a 3-DoF model too (the same iteration; for tests). Returns
    ``(q (nq,), success, iterations, error [m])``.
    """
    _validate_options(tol, max_iter, damping, max_step)
    goal = as_point("target", target)
    q = _validate_start(model, q0)
    if not 0 <= frame_id < model.nframes:
        raise InvalidInput("frame_id", f"{frame_id!r}", f"a frame index in [0, {model.nframes})")
    kin = _kinematics(model, data, frame_id, damping, general)
    if isinstance(kin, _Floats3):
        kin.target = (float(goal[0]), float(goal[1]), float(goal[2]))
        r, ok, it, err = _dls(kin, (float(q[0]), float(q[1]), float(q[2])), tol, int(max_iter), max_step)
        return np.array(r, dtype=float), ok, it, err
    kin.target = goal
    result, ok, it, err = _dls(kin, q, tol, int(max_iter), max_step)
    return np.array(result, dtype=float), ok, it, err


def solve_dls_path(
    arm: Arm,
    points_base: Any,
    q0: Any,
    tol: float = 1e-10,
    max_iter: int = 50,
    damping: float = 1e-4,
    max_step: float = 0.5,
    predict: bool = False,
    *,
    general: bool = False,
) -> IKPathResult:
    """:func:`solve_dls` for every point of ``points_base`` (N, 3) [m] (the arm's base frame), in order.

    Sample 0 starts at ``q0`` (nq,); every later sample starts at the previous sample's result, or with
    ``predict`` at its linear extrapolation q_k-1 ⊕ (q_k-1 ⊖ q_k-2) (about one Newton step per sample instead of
    two on a finely sampled path). One ``pin.Data`` is reused for the whole path.
    """
    _validate_options(tol, max_iter, damping, max_step)
    points = as_points("points", points_base)
    model = arm.model
    start = _validate_start(model, q0)
    kin = _kinematics(model, model.createData(), arm.tool_frame_id, damping, general)
    n = points.shape[0]
    q = np.empty((n, model.nq))
    success = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    error = np.empty(n)
    if isinstance(kin, _Floats3):
        current: Floats3 = (float(start[0]), float(start[1]), float(start[2]))
        previous = current
        for k, target in enumerate(points.tolist()):
            kin.target = (target[0], target[1], target[2])
            guess = current
            if predict and k > 1:
                guess = (2 * current[0] - previous[0], 2 * current[1] - previous[1], 2 * current[2] - previous[2])
            previous = current
            current, success[k], iterations[k], error[k] = _dls(kin, guess, tol, int(max_iter), max_step)
            q[k] = current
        return IKPathResult(q=q, success=success, iterations=iterations, error=error)
    now = start
    before = start
    for k in range(n):
        kin.target = points[k]
        seed: FloatArray = pin.integrate(model, now, pin.difference(model, before, now)) if predict and k > 1 else now
        before = now
        now, success[k], iterations[k], error[k] = _dls(kin, seed, tol, int(max_iter), max_step)
        q[k] = now
    return IKPathResult(q=q, success=success, iterations=iterations, error=error)
