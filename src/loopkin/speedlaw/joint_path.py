"""The joint path q(s) of a plan by arc length s, with q′, q″, the effort coefficients and the tool's p′, p″.

A speed law s(t) only needs the path's geometry as functions of s: with ṡ = 1 and s̈ = 0 the pipeline's own joint
motion (:func:`~loopkin.pipeline.solve_arm`: IK, q̇ = J⁻¹ v, q̈ = J⁻¹ (a − J̇ q̇) and their task-space forms) gives
q̇ = q′(s) and q̈ = q″(s) exactly, and RNEA splits the effort into the powers of the speed:

    q̇ = q′ ṡ,   q̈ = q′ s̈ + q″ ṡ²,   τ = a(s) s̈ + b(s) ṡ² + c(s),

    a = RNEA(q, 0, q′) − g(q),   b = RNEA(q, q′, q″) − g(q),   c = g(q) = RNEA(q, 0, 0)

(τ = M q̈ + C(q, q̇) q̇ + g is linear in q̈ and quadratic in q̇; tests/test_speed_law.py checks a, b, c against
``pin.rnea`` at the composed motion). Each sample belongs to one piece of the path: at a join both one-sided values
are kept (q″ steps where the curvature steps, at T1 and T2 of a loop without clothoids).

Speed (issue 24): the IK is the pipeline's; the Jacobians, J̇ q̇ and the three RNEA terms are compiled for a chain
of revolute and prismatic joints (:class:`ChainArrays`, :class:`JointPathSolver`), equal to Pinocchio's to
round-off: per sample about 1.7 µs for the UR5 instead of about 6 µs through Pinocchio's Python calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.dynamics import rnea_torques, scratch_data
from loopkin.errors import SingularConfiguration, UnknownBranch
from loopkin.ik.analytic import COND_LIMIT, PaperClosedForm
from loopkin.ik.family import PathIK, PathPoints
from loopkin.ik.registry import path_ik
from loopkin.ik.tasks import Orientation
from loopkin.inputs import FloatArray, require_shape
from loopkin.joint_motion import joint_motion, task_joint_motion
from loopkin.paths.path import CartesianSamples
from loopkin.paths.plan import Plan
from loopkin.pipeline import tool_task
from loopkin.robots import Arm
from loopkin.speedlaw import chain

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
    plan: PathPlan,
    piece: NDArray[np.intp],
    s: FloatArray,
    rates: FloatArray,
    t: FloatArray | None = None,
    *,
    with_jerk: bool = True,
) -> CartesianSamples:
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
    return CartesianSamples(
        t=s.copy() if t is None else t,
        segment=piece.astype(np.int16),
        position=derivs[0],
        velocity=velocity,
        acceleration=acceleration,
        jerk=jerk,
        distance=s.copy(),
        names=path.segment_names,
    )


@dataclass(frozen=True)
class ChainArrays:
    """A serial chain's joints and bodies as arrays for the compiled kernels of :mod:`loopkin.speedlaw.chain`
    (:func:`~loopkin.speedlaw.chain.chain_rnea` names them), from a Pinocchio model whose joints are all
    one-coordinate revolute or prismatic ones; ``tool_joint``, ``tool_p`` (3,) and ``support`` (nj,) the tool frame:
    its joint, its origin in that joint's frame and the joints that move it."""

    parent: NDArray[np.int64]
    kind: NDArray[np.int64]
    axis: FloatArray
    rotation: FloatArray
    translation: FloatArray
    mass: FloatArray
    com: FloatArray
    inertia: FloatArray
    armature: FloatArray
    gravity: FloatArray
    tool_joint: int
    tool_p: FloatArray
    support: NDArray[np.bool_]

    @classmethod
    def of(cls, model: pin.Model, frame_id: int) -> ChainArrays | None:
        """The arrays of ``model`` and its tool frame ``frame_id``, or None where a joint is of another type (the
        caller then uses Pinocchio)."""
        nj = model.njoints
        if model.nq != model.nv or model.nv != nj - 1 or bool(np.asarray(model.gravity.angular).any()):
            return None
        kind = np.zeros(nj, dtype=np.int64)
        axis = np.zeros((nj, 3))
        for j in range(1, nj):
            joint = model.joints[j]
            name = joint.shortname()
            if joint.idx_q != j - 1 or joint.idx_v != j - 1 or name not in _JOINTS:
                return None
            kind[j] = 0 if name.startswith("JointModelR") else 1
            axis[j] = _JOINTS[name] if name[-1] in "XYZ" else np.asarray(joint.extract().axis, dtype=float)
        placements, inertias = model.jointPlacements, model.inertias
        frame = model.frames[frame_id]
        support = np.zeros(nj, dtype=np.bool_)
        j = int(frame.parentJoint)
        while j > 0:
            support[j] = True
            j = int(model.parents[j])
        return cls(
            parent=np.array(model.parents, dtype=np.int64),
            kind=kind,
            axis=axis,
            rotation=np.array([placements[j].rotation for j in range(nj)]),
            translation=np.array([placements[j].translation for j in range(nj)]),
            mass=np.array([inertias[j].mass for j in range(nj)]),
            com=np.array([inertias[j].lever for j in range(nj)]),
            inertia=np.array([inertias[j].inertia for j in range(nj)]),
            armature=np.array(model.armature, dtype=float),
            gravity=np.array(model.gravity.linear),
            tool_joint=int(frame.parentJoint),
            tool_p=np.array(frame.placement.translation),
            support=support,
        )

    def jacobians(self, q: FloatArray) -> FloatArray:
        """(N, 6, nv) the tool frame's LOCAL_WORLD_ALIGNED Jacobians at q (N, nq), compiled (as
        :func:`loopkin.joint_motion.frame_jacobians`, to round-off)."""
        out = np.empty((q.shape[0], 6, self.parent.size - 1))
        q = np.ascontiguousarray(q, dtype=float)
        chain.chain_jacobians(
            q,
            self.parent,
            self.kind,
            self.axis,
            self.rotation,
            self.translation,
            self.tool_joint,
            self.tool_p,
            self.support,
            out,
        )
        return out

    def drifts(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """(N, 6) J̇ q̇ of :meth:`jacobians` at (q, q̇) (N, nq), compiled (as :func:`loopkin.joint_motion.frame_drifts`,
        to round-off)."""
        out = np.empty((q.shape[0], 6))
        q, dq = (np.ascontiguousarray(x, dtype=float) for x in (q, dq))
        chain.chain_drifts(
            q, dq, self.parent, self.kind, self.axis, self.rotation, self.translation, self.tool_joint, self.tool_p, out
        )
        return out

    def efforts(self, q: FloatArray, dq: FloatArray, ddq: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(a, b, c) of the module docstring at q, q′, q″ (N, nv), in one compiled pass."""
        c, a, b = (np.empty(dq.shape) for _ in range(3))
        q, dq, ddq = (np.ascontiguousarray(x, dtype=float) for x in (q, dq, ddq))
        chain.chain_rnea(
            q,
            dq,
            ddq,
            self.parent,
            self.kind,
            self.axis,
            self.rotation,
            self.translation,
            self.mass,
            self.com,
            self.inertia,
            self.armature,
            self.gravity,
            c,
            a,
            b,
        )
        return a, b, c


#: The joint types :class:`ChainArrays` handles: the aligned ones with their axis, the unaligned ones (own axis).
_JOINTS: dict[str, FloatArray] = {
    **{f"JointModel{k}{x}": np.eye(3)[i] for k in ("R", "P") for i, x in enumerate("XYZ")},
    "JointModelRevoluteUnaligned": np.zeros(3),
    "JointModelPrismaticUnaligned": np.zeros(3),
}


class JointPathSolver:
    """:func:`joint_path` with its setup made once, for a caller that solves one plan and arm at many point sets
    (the ``fastest`` law's refinement rounds): the IK stage, the tool task (its orientation), the branch and, for
    a chain of revolute and prismatic joints, the arrays of the compiled kernels (:class:`ChainArrays`).

    Each call does what :func:`~loopkin.pipeline.solve_arm` does without checks and limits: the same IK (q bit for
    bit) and errors. Where the chain has its arrays, the rest is compiled and equal to round-off (≤ 1e-13 relative,
    tests/test_speed_law_chain.py): the effort coefficients in one RNEA pass per sample
    (:func:`loopkin.speedlaw.chain.chain_rnea`) instead of three Pinocchio batches, and, where the IK stage maps
    the motion by the task Jacobian (the UR family) or the paper's 3×3 position Jacobian (the paper's arms), the
    tool Jacobians and J̇ q̇ (:meth:`ChainArrays.jacobians`, :meth:`ChainArrays.drifts`) instead of one to two
    Pinocchio calls per sample; otherwise Pinocchio's, exactly as :func:`~loopkin.pipeline.solve_arm`.
    """

    def __init__(
        self,
        plan: PathPlan,
        arm: Arm,
        *,
        branch: str | None = None,
        ik: str | None = None,
        orientation: Orientation | str | None = None,
    ) -> None:
        wanted = orientation if isinstance(orientation, Orientation) else Orientation(orientation)
        mode = wanted.mode or arm.spec.default_orientation
        self.plan, self.arm = plan, arm
        self.stage = path_ik(arm, mode, ik)
        self.task = tool_task(plan, arm, wanted, mode) if self.stage.uses_task() else None
        self.branch = arm.spec.default_branch if branch is None else branch
        if self.branch not in arm.spec.branches:
            raise UnknownBranch("branch", str(self.branch), arm.spec.branches)
        self.chain = ChainArrays.of(arm.model, arm.tool_frame_id)
        #: The stage maps the motion by the generic task Jacobian: the compiled Jacobians and drifts can stand in.
        self.generic = type(self.stage).joint_motion is PathIK.joint_motion and self.task is not None
        #: The paper's closed forms: the 3×3 position Jacobian (:func:`loopkin.joint_motion.joint_motion`).
        self.paper = type(self.stage).joint_motion is PaperClosedForm.joint_motion

    def __call__(self, piece: NDArray[np.intp], s: FloatArray) -> JointPathSamples:
        """The joint path at arc lengths ``s`` (N,) [m], sorted, each on its ``piece`` (N,) (see :func:`joint_path`)."""
        n = s.size
        rates = np.zeros((4, n))
        rates[1] = 1.0
        samples = geometric_samples(self.plan, piece, s, rates, with_jerk=False)  # the IK reads no jerk
        arm = self.arm
        data = scratch_data(arm.model)
        path = self.stage.solve(arm, self.task, PathPoints(t=samples.t, world=samples.position, arm=arm), self.branch)
        rotation = arm.base_rotation
        velocity, acceleration = samples.velocity @ rotation, samples.acceleration @ rotation  # world → base
        if self.chain is not None and self.generic:
            assert self.task is not None
            jac, drift = self.chain.jacobians, self.chain.drifts
            m, condition = task_joint_motion(
                arm.model,
                data,
                arm.tool_frame_id,
                self.task,
                samples.t,
                path.q,
                velocity,
                acceleration,
                jacobians=jac,
                drifts=drift,
            )
        elif self.chain is not None and self.paper and path.condition is not None:
            jac, drift = self.chain.jacobians, self.chain.drifts
            m = joint_motion(
                arm.model,
                data,
                arm.tool_frame_id,
                samples.t,
                path.q,
                velocity,
                acceleration,
                jacobians=jac,
                drifts=drift,
            )
            condition = path.condition
        else:
            m, condition = self.stage.joint_motion(arm, data, self.task, samples.t, path, velocity, acceleration)
        singular = np.flatnonzero(~(condition <= COND_LIMIT))
        if singular.size:
            k = int(singular[0])
            raise SingularConfiguration(
                arm=arm.name, sample=k, t=float(samples.t[k]), condition=float(condition[k]), limit=COND_LIMIT
            )
        if self.chain is not None:
            a, b, gravity = self.chain.efforts(m.q, m.qd, m.qdd)
        else:
            zero = np.zeros(m.qd.shape)
            gravity = rnea_torques(arm.model, data, m.q, zero, zero)
            a = rnea_torques(arm.model, data, m.q, zero, m.qd) - gravity
            b = rnea_torques(arm.model, data, m.q, m.qd, m.qdd) - gravity
        return JointPathSamples(
            s=s,
            piece=piece,
            q=m.q,
            dq=m.qd,
            ddq=m.qdd,
            a=a,
            b=b,
            c=gravity,
            point=samples.position,
            tangent=samples.velocity,
            curvature=samples.acceleration,
        )


def joint_path(
    plan: PathPlan,
    arm: Arm,
    piece: NDArray[np.intp],
    s: FloatArray,
    *,
    branch: str | None = None,
    ik: str | None = None,
    orientation: str | None = None,
) -> JointPathSamples:
    """Solve ``arm`` along ``plan`` at arc lengths ``s`` (N,) [m], sorted, each on its ``piece`` (N,), at unit
    speed (ṡ = 1, s̈ = 0), and split the effort by RNEA (see the module docstring; :class:`JointPathSolver`).

    Raises the IK errors of :func:`~loopkin.pipeline.solve_arm` (unreachable, singular, branch lost).
    """
    return JointPathSolver(plan, arm, branch=branch, ik=ik, orientation=orientation)(piece, s)
