"""The SO(3) logarithm batched over rotations, as the numerical IK's orientation error needs it: rotation vectors
from the vee of R - Rᵀ and the trace (exact to round-off for small angles), ``pin.log3`` near π; and the weights that
give both straight from the tool rotation's entries."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.inputs import FloatArray

VEE_A = np.array([2, 0, 1])  # vee(R - Rᵀ) = (R21 - R12, R02 - R20, R10 - R01)
VEE_B = np.array([1, 2, 0])


def log3_batch(R: FloatArray) -> FloatArray:
    """(M, 3) rotation vectors of rotations ``R`` (M, 3, 3) (:func:`log3_parts`; near π by ``pin.log3``)."""
    w, near = log3_parts(R[:, VEE_A, VEE_B] - R[:, VEE_B, VEE_A], np.trace(R, axis1=1, axis2=2))
    for i in near:
        w[i] = pin.log3(R[i])
    return w


def log3_parts(u: FloatArray, trace: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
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


def log_weights(target_R: FloatArray) -> FloatArray:
    """(9, 4) W with [vee(R* Rᵀ - R R*ᵀ), tr(R* Rᵀ)] = vec(R) W, vec column-major (R*: ``target_R``)."""
    W = np.empty((9, 4))
    for index in range(9):
        E = np.zeros((3, 3))
        E[index % 3, index // 3] = 1.0
        M = target_R @ E.T
        W[index] = M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1], np.trace(M)
    return W
