"""Joint torques by Pinocchio's recursive Newton-Euler algorithm, and the energies used to check them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from loopkin.checks import FloatArray


def rnea_torques(model: pin.Model, data: pin.Data, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
    """``(N, nv)`` τ = RNEA(q, q̇, q̈) [N·m or N] with the model's gravity, at each of N samples."""
    tau = np.empty(qd.shape)
    for i in range(q.shape[0]):
        tau[i] = pin.rnea(model, data, q[i], qd[i], qdd[i])
    return tau


def energies(model: pin.Model, data: pin.Data, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(N,)`` kinetic and ``(N,)`` potential energy [J] at each sample (potential zero at the base origin)."""
    kinetic = np.empty(q.shape[0])
    potential = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        kinetic[i] = pin.computeKineticEnergy(model, data, q[i], qd[i])
        potential[i] = pin.computePotentialEnergy(model, data, q[i])
    return kinetic, potential
