"""Joint velocities and accelerations from the tool motion, through Pinocchio's frame Jacobian and drift term.

For a 3-DoF arm with a position task, q̇ = J⁻¹ v and q̈ = J⁻¹ (a − J̇ q̇), with J the 3×3 position Jacobian of the
tool frame (LOCAL_WORLD_ALIGNED) and J̇ q̇ the tool's classical acceleration at q̈ = 0.

Speed: Pinocchio is called once per sample and stage, in a plain loop that only appends what the call returns (a
list append is ~30 ns, storing into a preallocated numpy row ~300 ns); the returned arrays are then joined as raw
bytes (:func:`_collect`, ~0.04 µs per array against ~0.2 µs for ``np.array(list)``), chunk by chunk
(:data:`CHUNK` samples) so that memory does not grow with a list of N small arrays. The 3×3 solves are batched over
all samples in closed form (adjugate / determinant on (N,) entry arrays): one ``np.linalg.solve`` on a single 3×3
costs ~6 µs from Python, the batched closed form ~0.1 µs per sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, require_shape
from loopkin.linalg3 import apply3, inverse3

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointTrajectory:
    """Joint motion at N samples: ``t`` (N,) [s], ``q`` (N, nq), ``qd`` (N, nv), ``qdd`` (N, nv), in rad or m
    (per joint type) and their time derivatives."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    def __post_init__(self) -> None:
        require_shape("JointTrajectory.t", self.t, (None,))
        n = self.t.shape[0]
        require_shape("JointTrajectory.q", self.q, (n, None))
        require_shape("JointTrajectory.qd", self.qd, (n, None))
        require_shape("JointTrajectory.qdd", self.qdd, self.qd.shape)

    def __len__(self) -> int:
        return int(self.t.shape[0])


#: Samples per chunk of the per-sample Pinocchio loops: the arrays Pinocchio returns for one chunk are held in a list
#: (~250 B each) and then copied out, so memory stays bounded whatever N is.
CHUNK = 4096


def _collect(rows: list[Any], out: FloatArray) -> None:
    """Copy the C-contiguous float64 arrays in ``rows`` into ``out`` (their stacked shape) by joining their raw
    bytes, ~4× cheaper than ``np.array(rows)``; a wrong total size raises ``ValueError``."""
    out[...] = np.frombuffer(b"".join(rows), dtype=np.float64).reshape(out.shape)


def position_jacobians(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray) -> FloatArray:
    """``(N, 3, nv)`` position rows of the tool frame Jacobian (LOCAL_WORLD_ALIGNED) at each q (N, nq), in the
    model's world (the arm's base frame): the linear rows of :func:`frame_jacobians`."""
    return frame_jacobians(model, data, frame_id, q)[:, :3]


def drift_accelerations(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray, qd: FloatArray) -> FloatArray:
    """``(N, 3)`` J̇ q̇: the tool's classical acceleration [m/s²] at (q, q̇) with q̈ = 0.

    Computed as the position rows of Pinocchio's LOCAL_WORLD_ALIGNED Jacobian time variation times q̇ (equal to
    ``getFrameClassicalAcceleration`` after ``forwardKinematics(q, q̇, 0)`` to round-off, and ~0.3 µs per sample
    cheaper from Python: the returned array needs no ``Motion.linear`` conversion): the linear rows of
    :func:`frame_drifts`.
    """
    return np.ascontiguousarray(frame_drifts(model, data, frame_id, q, qd)[:, :3])


def joint_motion(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    t: FloatArray,
    q: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
    *,
    jacobians: Callable[[FloatArray], FloatArray] | None = None,
    drifts: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
) -> JointTrajectory:
    """q̇ and q̈ of a 3-DoF arm that moves its tool frame with ``velocity`` (N, 3) [m/s] and ``acceleration``
    (N, 3) [m/s²], both expressed in the arm's base frame, at configurations ``q`` (N, nq).

    Shapes are checked (:class:`~loopkin.errors.InvalidInput`); the model must have nv = 3. ``jacobians`` and
    ``drifts`` as for :func:`task_joint_motion` (default Pinocchio's; of ``drifts`` the linear rows are used).
    """
    if model.nv != 3:
        raise InvalidInput("model", f"nv = {model.nv}", "a 3-DoF arm (nv = 3) with a position task")
    require_shape("q", q, (None, model.nq))
    n = q.shape[0]
    require_shape("velocity", velocity, (n, 3))
    require_shape("acceleration", acceleration, (n, 3))
    jac = frame_jacobians(model, data, frame_id, q) if jacobians is None else jacobians(q)
    inverse = inverse3(np.ascontiguousarray(jac[:, :3].transpose(1, 2, 0)))  # batched 3×3
    qd = apply3(inverse, velocity)
    if drifts is not None:
        return JointTrajectory(t=t, q=q, qd=qd, qdd=apply3(inverse, acceleration - drifts(q, qd)[:, :3]))
    # J̇ q̇ as in frame_drifts, by Pinocchio's one-call form of computeJointJacobiansTimeVariation +
    # getFrameJacobianTimeVariation (frameJacobianTimeVariation: the same numbers, bit for bit, one call fewer).
    variation = pin.frameJacobianTimeVariation
    dJ = np.empty((n, 6, 3))
    for start in range(0, n, CHUNK):
        pairs = zip(q[start : start + CHUNK], qd[start : start + CHUNK], strict=True)
        _collect([variation(model, data, qi, vi, frame_id, _LWA) for qi, vi in pairs], dJ[start : start + CHUNK])
    # Only the three linear rows: the same sums as frame_drifts' six rows, then sliced (tests/test_linalg3.py).
    drift = np.asarray(np.einsum("nij,nj->ni", dJ[:, :3], qd), dtype=float)
    qdd = apply3(inverse, acceleration - drift)
    return JointTrajectory(t=t, q=q, qd=qd, qdd=qdd)


def frame_jacobians(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray) -> FloatArray:
    """``(N, 6, nv)`` LWA frame Jacobians [v; ω] of the tool at each q (N, nq). One Pinocchio call per sample."""
    jacobian = pin.computeFrameJacobian
    out = np.empty((q.shape[0], 6, model.nv))
    for start in range(0, q.shape[0], CHUNK):
        chunk = q[start : start + CHUNK]
        _collect([jacobian(model, data, qi, frame_id, _LWA) for qi in chunk], out[start : start + len(chunk)])
    return out


def frame_drifts(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray, qd: FloatArray) -> FloatArray:
    """``(N, 6)`` J̇ q̇ of the LWA frame Jacobian: the tool's classical linear and angular acceleration at q̈ = 0."""
    variation = pin.computeJointJacobiansTimeVariation
    derivative = pin.getFrameJacobianTimeVariation
    out = np.empty((q.shape[0], 6, model.nv))
    for start in range(0, q.shape[0], CHUNK):
        rows: list[FloatArray] = []
        for qi, vi in zip(q[start : start + CHUNK], qd[start : start + CHUNK], strict=True):
            variation(model, data, qi, vi)
            rows.append(derivative(model, data, frame_id, _LWA))
        _collect(rows, out[start : start + len(rows)])
    return np.asarray(np.einsum("nij,nj->ni", out, qd), dtype=float)


def task_joint_motion(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    task: Any,
    t: FloatArray,
    q: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
    *,
    jacobians: Callable[[FloatArray], FloatArray] | None = None,
    drifts: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
) -> tuple[JointTrajectory, FloatArray]:
    """q̇ and q̈ of any arm (any nv) following a :class:`loopkin.ik.tasks.ToolTask` whose tool origin moves with
    ``velocity`` (N, 3) [m/s] and ``acceleration`` (N, 3) [m/s²] (base frame) at configurations ``q`` (N, nq), with
    the orientation rows held (ω = 0 and α = 0 along the task's rows: the target orientation is constant).
    ``jacobians`` (q → (N, 6, nv)) and ``drifts`` ((q, q̇) → (N, 6)) replace :func:`frame_jacobians` and
    :func:`frame_drifts` of the tool frame (the ``fastest`` law's compiled ones; default Pinocchio's).

    q̇ = J_aug⁻¹ [v; 0] and q̈ = J_aug⁻¹ ([a; 0] - [P J̇ q̇; 0]), J_aug = [P J; S] (see :mod:`loopkin.ik.tasks`),
    batched over the samples (one ``np.linalg.inv`` on an (N, k, k) stack of the moving joints' columns). Returns
    the :class:`JointTrajectory` and the (N,) Frobenius condition numbers of those k × k task Jacobians.
    """
    J = frame_jacobians(model, data, frame_id, q) if jacobians is None else jacobians(q)
    # J_aug = [P J; S] is block triangular after ordering the held joints last: its held rows give q̇_held = 0
    # exactly, the rest is the square k × k system of the moving joints, inverted once per sample (batched).
    # ``fixed`` and ``free`` select rows of J (P = [I 0]): sliced, not multiplied.
    k = task.rows
    rows = J[:, :k] if task.mode in ("fixed", "free") else task.selector @ J
    held = len(task.held) > 0
    active = task.active
    A = rows[:, :, active] if held else rows
    inverse = np.linalg.inv(A)
    qd_active = np.einsum("nij,nj->ni", inverse[:, :, :3], velocity)
    qd = _scatter(qd_active, active, model.nv) if held else qd_active
    # Two calls per sample (computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation): for the UR5 the
    # one-call frameJacobianTimeVariation measured slower (1.38 against 1.21 µs/sample, best of 150, load ≈ 16).
    drift = frame_drifts(model, data, frame_id, q, qd) if drifts is None else drifts(q, qd)  # (N, 6)
    rhs = -(drift[:, :k] if task.mode in ("fixed", "free") else drift @ task.selector.T)  # (N, k)
    rhs[:, :3] += acceleration
    qdd_active = np.einsum("nij,nj->ni", inverse, rhs)
    qdd = _scatter(qdd_active, active, model.nv) if held else qdd_active
    # Frobenius condition number ‖A‖ ‖A⁻¹‖ (≥ the 2-norm one, at most k times it): no SVD per sample.
    condition = np.sqrt(np.einsum("nij,nij->n", A, A) * np.einsum("nij,nij->n", inverse, inverse))
    return JointTrajectory(t=t, q=q, qd=qd, qdd=qdd), np.asarray(condition, dtype=float)


def _scatter(values: FloatArray, active: Any, nv: int) -> FloatArray:
    """(N, nv) with ``values`` (N, k) in the ``active`` columns and zeros in the held ones."""
    out = np.zeros((values.shape[0], nv))
    out[:, active] = values
    return out


def joint_coordinates(model: pin.Model, q: FloatArray) -> FloatArray:
    """``(N, nv)`` joint positions [rad or m] of configurations ``q`` (N, nq): one-coordinate joints as they are,
    continuous (cos, sin) joints as their angle, unwrapped along the samples (the first in [-π, π))."""
    if model.nq == model.nv:
        return q
    out = np.empty((q.shape[0], model.nv))
    for j in range(1, model.njoints):
        joint = model.joints[j]
        iq, iv = joint.idx_q, joint.idx_v
        if joint.nq == 2 and joint.nv == 1:
            out[:, iv] = np.unwrap(np.arctan2(q[:, iq + 1], q[:, iq]))
        else:
            out[:, iv : iv + joint.nv] = q[:, iq : iq + joint.nq]
    return out


#: Step h of the differences of the chain's q̈ that give the joint jerk, as a fraction of the plan's shortest
#: segment. q̈ is exact to round-off (~1e-15 relative), so the second-order differences err by ~h² q⁽⁵⁾/6 (~1e-9
#: relative at 1e-4 of a segment; measured against the Cartesian arm's exact q‴ = J⁻¹ x‴ in the tests) plus
#: round-off ~1e-15 / 1e-4 = 1e-11 relative.
JERK_STEP = 1e-4
#: A joint's acceleration counts as jumping at an acceleration jump of the path when |q̈(t+) − q̈(t−)| exceeds this
#: fraction of the joint's largest |q̈| (q̈(t±) are taken 1e-9 of the shortest segment either side).
JUMP_TOL = 1e-9


@dataclass(frozen=True)
class JointJerk:
    """Joint jerk of a solved path.

    ``jerk`` (N, nv) [rad/s³ or m/s³] at the samples, from the side of a join the sample belongs to;
    ``jump_times`` (K,) [s] the path's acceleration jumps; ``jumps`` (K, nv) q̈(t+) − q̈(t−) there [rad/s² or
    m/s²]; ``impulsive`` (K, nv) where a joint's acceleration really jumps (:data:`JUMP_TOL`): there its jerk is an
    impulse of that size, not a number ``jerk`` can hold.
    """

    jerk: FloatArray
    jump_times: FloatArray
    jumps: FloatArray
    impulsive: Any


def joint_jerk_from_qdd(
    t: FloatArray,
    breaks: FloatArray,
    shortest: float,
    jump_times: FloatArray,
    qdd_at: Callable[[FloatArray], FloatArray],
) -> JointJerk:
    """q‴ at the sample times ``t`` (N,) [s]: second-order differences of the exact q̈ that ``qdd_at`` (times (M,)
    [s] → (M, nv)) gives at t ± h (h = :data:`JERK_STEP` × ``shortest`` [s], the plan's shortest segment),
    one-sided (3 points) within h of a break of ``breaks`` (P + 1,) [s] (the pieces on which the motion is smooth)
    so that no stencil straddles one; q̈ either side of each acceleration jump of ``jump_times`` (K,) [s]."""
    h = JERK_STEP * shortest
    piece = np.clip(np.searchsorted(breaks, t, side="left") - 1, 0, breaks.size - 2)
    lo, hi = breaks[piece], breaks[piece + 1]
    backward = t + h > hi
    forward = ~backward & (t - h <= lo)
    offsets = np.tile([-h, h], (t.size, 1))
    weights = np.tile([0.0, -1.0, 1.0], (t.size, 1))
    offsets[forward], weights[forward] = [h, 2 * h], [-3.0, 4.0, -1.0]
    offsets[backward], weights[backward] = [-h, -2 * h], [3.0, -4.0, 1.0]
    weights /= 2 * h
    side = 1e-9 * shortest
    stencil = np.column_stack([t, t[:, None] + offsets])
    wanted = np.concatenate([stencil.ravel(), jump_times, jump_times + side])
    times, inverse = np.unique(np.clip(wanted, breaks[0], breaks[-1]), return_inverse=True)
    qdd = qdd_at(times)
    at = qdd[inverse]
    n, k = stencil.size, jump_times.size
    jerk = np.einsum("ns,nsv->nv", weights, at[:n].reshape(t.size, 3, -1))
    jumps = at[n + k :] - at[n : n + k]
    scale = np.abs(at).max(axis=0)
    impulsive = np.abs(jumps) > JUMP_TOL * np.where(scale > 0.0, scale, np.inf)
    return JointJerk(jerk=jerk, jump_times=jump_times, jumps=jumps, impulsive=impulsive)
