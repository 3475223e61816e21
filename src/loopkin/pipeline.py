"""Run the stages in order: plan samples → analytic IK → q̇, q̈ (Jacobian and drift) → τ (RNEA) → checks."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from loopkin.crosschecks import (
    TOL_NUMERICAL_IK,
    Check,
    check_crba,
    check_finite_differences,
    check_fk,
    check_gravity,
    check_power,
    check_tool_motion,
    tool_positions,
)
from loopkin.dynamics import energies, rnea_torques
from loopkin.errors import JointLimitExceeded
from loopkin.ik.analytic import ik_branches, solve_path_conditioned, wrap_angle
from loopkin.ik.numerical import solve_dls_path
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JointTrajectory, joint_motion
from loopkin.robots import Arm
from loopkin.trajectory import CartesianSamples, LoopTrajectory

#: Samples cold-started from the neutral pose in the numerical-IK check (evenly spread along the path).
COLD_STARTS = 20


@dataclass(frozen=True)
class ArmSolution:
    """One arm following the plan. ``motion`` holds q, q̇, q̈ (N, nv); ``tau`` (N, nv) [N·m or N];
    ``tool_world`` (N, 3) [m] is Pinocchio's FK of q in the world frame (computed on first use); ``condition``
    (N,) the position
    Jacobian's condition number; ``checks`` the cross-checks (empty when not validated)."""

    arm: Arm
    branch: str
    samples: CartesianSamples
    motion: JointTrajectory
    tau: FloatArray
    condition: FloatArray
    checks: tuple[Check, ...]

    @functools.cached_property
    def tool_world(self) -> FloatArray:
        model = self.arm.model
        return self.arm.to_world(tool_positions(model, model.createData(), self.arm.tool_frame_id, self.motion.q))

    @property
    def passed(self) -> bool:
        return all(check.passed for check in self.checks)


def _branch_errors(arm: Arm, q: FloatArray, points_base: FloatArray) -> dict[str, FloatArray]:
    """Per analytic branch, (N,) largest |Δq| between ``q`` (N, nq) and that branch at the same points
    (revolute angles wrapped, so a 2π turn counts as the same configuration)."""
    revolute = np.array(arm.spec.revolute)
    errors = {}
    for name, q_branch in ik_branches(arm, points_base).q.items():
        diff = q - q_branch
        diff[:, revolute] = wrap_angle(diff[:, revolute])
        errors[name] = np.abs(diff).max(axis=1)
    return errors


def numerical_ik_checks(arm: Arm, points_base: FloatArray) -> tuple[Check, Check]:
    """Damped least squares on Pinocchio's Jacobian against the analytic branches.

    Warm-started along the path from the neutral pose (each sample from the previous solution), it must follow
    one analytic branch over the whole path: the check reports the branch it lands on and the largest difference.
    Cold-started from the neutral pose at :data:`COLD_STARTS` samples, each must land on some analytic branch.
    A sample where DLS reports no convergence makes the error infinite.
    """
    neutral = np.array(arm.spec.neutral, dtype=float)
    warm = solve_dls_path(arm, points_base, neutral)
    per_branch = {name: float(e.max()) for name, e in _branch_errors(arm, warm.q, points_base).items()}
    landed = min(per_branch, key=lambda name: per_branch[name])
    warm_error = per_branch[landed] if warm.success.all() else float("inf")
    picks = np.unique(np.linspace(0, len(points_base) - 1, min(COLD_STARTS, len(points_base))).astype(int))
    cold_q = np.empty((picks.size, len(neutral)))
    cold_ok = np.empty(picks.size, dtype=bool)
    for k, i in enumerate(picks):
        one = solve_dls_path(arm, points_base[i : i + 1], neutral)
        cold_q[k], cold_ok[k] = one.q[0], one.success[0]
    nearest = np.min(np.stack(list(_branch_errors(arm, cold_q, points_base[picks]).values())), axis=0)
    cold_error = float(nearest.max()) if cold_ok.all() else float("inf")
    return (
        Check("numerical_ik_warm", f"DLS IK warm-started along the path vs analytic branch {landed}", warm_error,
              TOL_NUMERICAL_IK, "rad|m"),
        Check("numerical_ik_cold", f"DLS IK from the neutral pose at {picks.size} samples vs nearest analytic branch",
              cold_error, TOL_NUMERICAL_IK, "rad|m"),
    )  # fmt: skip


def check_limits(solution: ArmSolution) -> None:
    """Raise :class:`JointLimitExceeded` for the first sample where a joint leaves its position range or exceeds
    its velocity or effort limit (the arm's :class:`~loopkin.limits.JointLimits`)."""
    m = solution.motion
    values = {"position": m.q, "velocity": m.qd, "effort": solution.tau}
    violation = solution.arm.limits.first_violation(m.t, values)
    if violation is not None:
        v = violation
        raise JointLimitExceeded(arm=solution.arm.name, joint=v.joint, quantity=v.quantity, sample=v.sample, t=v.t,
                                 value=v.value, limit=v.limit)  # fmt: skip


def solve_arm(
    plan: LoopTrajectory,
    samples: CartesianSamples,
    arm: Arm,
    branch: str | None = None,
    *,
    validate: bool = True,
    enforce_limits: bool = True,
    num_threads: int = 1,
) -> ArmSolution:
    """Map the planned tool motion to joint motion and torques of ``arm`` and (optionally) cross-check it.

    Raises the IK errors of :func:`loopkin.ik.analytic.solve_path` and, with ``enforce_limits``,
    :class:`JointLimitExceeded`. Limits and checks see only the given samples: sample every segment densely enough
    (the CLI requires at least 4 samples on the shortest segment) or a short loop can pass unseen.
    ``num_threads`` goes to :func:`~loopkin.dynamics.rnea_torques` (keep 1 in anything concurrent: a service, a
    sweep).
    """
    model, frame = arm.model, arm.tool_frame_id
    data = model.createData()
    branch = arm.spec.default_branch if branch is None else branch
    q, condition = solve_path_conditioned(arm, samples.position, samples.t, branch)
    rotation = arm.base_rotation
    velocity, acceleration = samples.velocity @ rotation, samples.acceleration @ rotation  # world → base
    motion = joint_motion(model, data, frame, samples.t, q, velocity, acceleration)
    tau = rnea_torques(model, data, motion.q, motion.qd, motion.qdd, num_threads=num_threads)
    checks: tuple[Check, ...] = ()
    if validate:
        points_base = arm.to_base(samples.position)
        checks = validation_checks(plan, arm, data, motion, tau, points_base, velocity, acceleration)
    solution = ArmSolution(arm=arm, branch=branch, samples=samples, motion=motion, tau=tau, condition=condition,
                           checks=checks)  # fmt: skip
    if enforce_limits:
        check_limits(solution)
    return solution


def validation_checks(
    plan: LoopTrajectory,
    arm: Arm,
    data: pin.Data,
    motion: JointTrajectory,
    tau: FloatArray,
    points_base: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[Check, ...]:
    """Every cross-check of one arm's solution (see :mod:`loopkin.crosschecks`)."""
    model, frame = arm.model, arm.tool_frame_id
    m = motion
    jumps = plan.timing.boundaries[[2, 3]]  # T1, T2: q̈ jumps with the centripetal acceleration
    kinetic, potential = energies(model, data, m.q, m.qd)
    return (
        check_fk(model, data, frame, m.q, points_base),
        *numerical_ik_checks(arm, points_base),
        *check_tool_motion(model, data, frame, m.q, m.qd, m.qdd, velocity, acceleration),
        check_finite_differences("fd_qd", m.t, m.q, m.qd, jumps, "rad/s|m/s"),
        check_finite_differences("fd_qdd", m.t, m.qd, m.qdd, jumps, "rad/s²|m/s²"),
        check_gravity(model, data, m.q),
        check_crba(model, data, m.q, m.qd, m.qdd, tau),
        check_power(m.t, tau, m.qd, kinetic, potential, jumps),
    )
