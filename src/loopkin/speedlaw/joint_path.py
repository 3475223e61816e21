"""The joint path q(s) of a plan by arc length s, with q′, q″, the effort coefficients and the tool's p′, p″.

A speed law s(t) only needs the path's geometry as functions of s: with ṡ = 1 and s̈ = 0 the pipeline's own joint
motion (:func:`~loopkin.pipeline.solve_arm`: IK, q̇ = J⁻¹ v, q̈ = J⁻¹ (a − J̇ q̇) and their task-space forms) gives
q̇ = q′(s) and q̈ = q″(s) exactly, and RNEA splits the effort into the powers of the speed:

    q̇ = q′ ṡ,   q̈ = q′ s̈ + q″ ṡ²,   τ = a(s) s̈ + b(s) ṡ² + c(s),

    a = RNEA(q, 0, q′) − g(q),   b = RNEA(q, q′, q″) − g(q),   c = g(q) = RNEA(q, 0, 0)

(τ = M q̈ + C(q, q̇) q̇ + g is linear in q̈ and quadratic in q̇; tests/test_speed_law.py checks a, b, c against
``pin.rnea`` at the composed motion). Each sample belongs to one piece of the path: at a join both one-sided values
are kept (q″ steps where the curvature steps, at T1 and T2 of a loop without clothoids).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from loopkin.dynamics import rnea_torques
from loopkin.inputs import FloatArray, require_shape
from loopkin.paths.path import CartesianSamples
from loopkin.paths.plan import Plan
from loopkin.pipeline import scratch_data, solve_arm
from loopkin.robots import Arm

#: The plan a speed law is computed for: the one plan type (issue 22), whose ``path`` gives the geometry.
PathPlan = Plan


@dataclass(frozen=True)
class JointPathSamples:
    """The path at N arc lengths, each on one piece.

    ``s`` (N,) [m] from the path's start; ``piece`` (N,) index of the piece; ``q`` (N, nq); ``dq`` q′ (N, nv)
    [rad/m or m/m]; ``ddq`` q″ (N, nv) [rad/m² or 1/m]; ``a``, ``b`` (N, nv) effort coefficients of s̈ and ṡ²
    [N·m·s²/m or N·s²]; ``c`` (N, nv) gravity g(q) [N·m or N]; ``point`` (N, 3) tool position in the world [m];
    ``tangent`` p′ (N, 3) (unit); ``curvature`` p″ (N, 3) [1/m].
    """

    s: FloatArray
    piece: NDArray[np.intp]
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    a: FloatArray
    b: FloatArray
    c: FloatArray
    point: FloatArray
    tangent: FloatArray
    curvature: FloatArray

    def __post_init__(self) -> None:
        require_shape("JointPathSamples.s", self.s, (None,))
        n = self.s.shape[0]
        require_shape("JointPathSamples.piece", self.piece, (n,))
        for name in ("dq", "ddq", "a", "b", "c"):
            require_shape(f"JointPathSamples.{name}", getattr(self, name), (n, self.dq.shape[1]))
        for name in ("point", "tangent", "curvature"):
            require_shape(f"JointPathSamples.{name}", getattr(self, name), (n, 3))

    def __len__(self) -> int:
        return int(self.s.shape[0])


def geometric_samples(
    plan: PathPlan, piece: NDArray[np.intp], s: FloatArray, rates: FloatArray, t: FloatArray | None = None,
    *, with_jerk: bool = True,
) -> CartesianSamples:  # fmt: skip
    """The tool motion of ``plan`` at arc lengths ``s`` (N,) [m] (each on its ``piece``), moving with ``rates``
    (4, N): ṡ [m/s], s̈ [m/s²], s⃛ [m/s³] in rows 1..3 (row 0 is ignored), composed by Faà di Bruno:
    v = p′ ṡ, a = p″ ṡ² + p′ s̈, j = p‴ ṡ³ + 3 p″ ṡ s̈ + p′ s⃛. ``t`` (N,) [s] the sample times (default ``s``).
    Positions are the segments' own p(s): exactly on the geometric path. ``with_jerk=False``: the jerk is left zero
    (p‴ not evaluated), for a caller that reads only positions, velocities and accelerations."""
    path = plan.path
    starts = path.starts
    derivs = np.zeros((4, s.size, 3))
    for k in np.unique(piece):
        part = piece == k
        segment = path.pieces[int(k)].segment
        local = np.clip(s[part] - starts[k], 0.0, segment.length)
        for order in range(4 if with_jerk else 3):
            derivs[order, part] = segment(local, order)
    sd, sdd, sddd = rates[1][:, None], rates[2][:, None], rates[3][:, None]
    velocity = derivs[1] * sd
    acceleration = derivs[2] * sd**2 + derivs[1] * sdd
    jerk = derivs[3] * sd**3 + 3.0 * derivs[2] * sd * sdd + derivs[1] * sddd
    return CartesianSamples(t=s.copy() if t is None else t, segment=piece.astype(np.int16), position=derivs[0],
                            velocity=velocity, acceleration=acceleration, jerk=jerk, distance=s.copy(),
                            names=path.segment_names)  # fmt: skip


def joint_path(
    plan: PathPlan, arm: Arm, piece: NDArray[np.intp], s: FloatArray, *, branch: str | None = None,
    ik: str | None = None, orientation: str | None = None,
) -> JointPathSamples:  # fmt: skip
    """Solve ``arm`` along ``plan`` at arc lengths ``s`` (N,) [m], sorted, each on its ``piece`` (N,), at unit
    speed (ṡ = 1, s̈ = 0), and split the effort by RNEA (see the module docstring).

    Raises the IK errors of :func:`~loopkin.pipeline.solve_arm` (unreachable, singular, branch lost).
    """
    n = s.size
    rates = np.zeros((4, n))
    rates[1] = 1.0
    samples = geometric_samples(plan, piece, s, rates, with_jerk=False)  # solve_arm without limits reads no jerk
    solution = solve_arm(plan, samples, arm, branch, validate=False, enforce_limits=False, ik=ik,
                         orientation=orientation)  # fmt: skip
    m = solution.motion
    model = arm.model
    data = scratch_data(model)
    zero = np.zeros(m.qd.shape)
    gravity = rnea_torques(model, data, m.q, zero, zero)
    a = rnea_torques(model, data, m.q, zero, m.qd) - gravity
    b = solution.tau - gravity
    return JointPathSamples(s=s, piece=piece, q=m.q, dq=m.qd, ddq=m.qdd, a=a, b=b, c=gravity,
                            point=samples.position, tangent=samples.velocity,
                            curvature=samples.acceleration)  # fmt: skip
