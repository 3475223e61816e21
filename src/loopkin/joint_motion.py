"""Joint velocities and accelerations from the tool motion, through Pinocchio's frame Jacobian and drift term.

For a 3-DoF arm with a position task, q̇ = J⁻¹ v and q̈ = J⁻¹ (a − J̇ q̇), with J the 3×3 position Jacobian of the
tool frame (LOCAL_WORLD_ALIGNED) and J̇ q̇ the tool's classical acceleration at q̈ = 0. The small solves are
batched over samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from loopkin.checks import FloatArray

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
        n = self.t.shape[0]
        if self.t.shape != (n,) or self.q.ndim != 2 or self.q.shape[0] != n:
            raise ValueError("JointTrajectory.t must be (N,) and q (N, nq)")
        if self.qd.shape != self.qdd.shape or self.qd.shape[0] != n:
            raise ValueError("JointTrajectory.qd and qdd must be (N, nv)")

    def __len__(self) -> int:
        return int(self.t.shape[0])


def position_jacobians(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray) -> FloatArray:
    """``(N, 3, nv)`` position rows of the tool frame Jacobian (LOCAL_WORLD_ALIGNED) at each q (N, nq)."""
    jac = np.empty((q.shape[0], 3, model.nv))
    for i, qi in enumerate(q):
        jac[i] = pin.computeFrameJacobian(model, data, qi, frame_id, _LWA)[:3]
    return jac


def drift_accelerations(model: pin.Model, data: pin.Data, frame_id: int, q: FloatArray, qd: FloatArray) -> FloatArray:
    """``(N, 3)`` J̇ q̇: the tool's classical acceleration [m/s²] at (q, q̇) with q̈ = 0."""
    drift = np.empty((q.shape[0], 3))
    zero = np.zeros(model.nv)
    for i in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[i], qd[i], zero)
        drift[i] = pin.getFrameClassicalAcceleration(model, data, frame_id, _LWA).linear
    return drift


def joint_motion(
    model: pin.Model,
    data: pin.Data,
    frame_id: int,
    t: FloatArray,
    q: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[JointTrajectory, FloatArray]:
    """q̇ and q̈ of a 3-DoF arm that moves its tool frame with ``velocity`` (N, 3) [m/s] and ``acceleration``
    (N, 3) [m/s²], both expressed in the arm's base frame, at configurations ``q`` (N, nq).

    Returns the :class:`JointTrajectory` and the ``(N, 3, 3)`` position Jacobians (for condition checks).
    """
    if model.nv != 3:
        raise ValueError(f"joint_motion needs a 3-DoF arm with a position task, got nv = {model.nv}")
    jac = position_jacobians(model, data, frame_id, q)
    qd = np.linalg.solve(jac, velocity[:, :, None])[:, :, 0].astype(float)  # batched 3×3 solves
    drift = drift_accelerations(model, data, frame_id, q, qd)
    qdd = np.linalg.solve(jac, (acceleration - drift)[:, :, None])[:, :, 0].astype(float)
    return JointTrajectory(t=t, q=q, qd=qd, qdd=qdd), jac
