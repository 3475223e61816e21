"""Run the stages in order: plan samples → IK → q̇, q̈ (Jacobian and drift) → τ (RNEA) → cross-checks → limits.

One sequence for every arm and task (:func:`solve_arm`); what differs between arms is the IK stage object
(:func:`loopkin.ik.registry.path_ik`): the arm's closed-form family when it has one for the task (the paper's three
arms with the position task: the 3×3 path; the UR arms with ``fixed``), else the numerical IK on the tool task.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from loopkin.arms.base import Arm
from loopkin.crosschecks import Check, motion_checks, tool_positions
from loopkin.dynamics import rnea_torques, scratch_data
from loopkin.enforce import enforce_joint_limits
from loopkin.errors import IKNotConverged, SingularConfiguration, UnknownBranch
from loopkin.ik.analytic import COND_LIMIT
from loopkin.ik.family import COLD_STARTS, PathIK, PathPoints
from loopkin.ik.registry import IK_SOLVERS, path_ik
from loopkin.ik.tasks import Orientation, ToolTask, corner_orientation, make_task, validate_held
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JERK_STEP, JUMP_TOL, JointJerk, JointTrajectory, joint_coordinates, joint_jerk_from_qdd
from loopkin.paths.path import CartesianSamples
from loopkin.paths.plan import Plan

__all__ = [
    "COLD_STARTS",
    "IK_SOLVERS",
    "JERK_STEP",
    "JUMP_TOL",
    "ArmSolution",
    "IKNotConverged",
    "JointJerk",
    "acceleration_jump_times",
    "check_limits",
    "enforce_joint_limits",
    "joint_jerk",
    "scratch_data",
    "smooth_breaks",
    "solve_arm",
    "stage_checks",
    "tool_task",
]

#: Old name of :func:`loopkin.enforce.enforce_joint_limits` (limit enforcement), kept as an alias.
check_limits = enforce_joint_limits


@dataclass(frozen=True)
class ArmSolution:
    """One arm following the plan. ``motion`` holds q, q̇, q̈ (N, nv); ``tau`` (N, nv) [N·m or N];
    ``tool_world`` (N, 3) [m] is Pinocchio's FK of q in the world frame (computed on first use); ``condition``
    (N,) the condition number of the Jacobian the IK stage solved with; ``checks`` the cross-checks (empty when not
    validated); ``ik`` the IK stage's solver ("analytic" or "numerical"); ``task`` the tool task (None for a closed
    form on the tool position alone)."""

    arm: Arm
    branch: str
    samples: CartesianSamples
    motion: JointTrajectory
    tau: FloatArray
    condition: FloatArray
    checks: tuple[Check, ...]
    ik: str = "analytic"
    task: ToolTask | None = None

    @property
    def orientation_mode(self) -> str:
        """ "fixed", "axis" or "free" (the paper's arms: "free")."""
        return "free" if self.task is None else self.task.mode

    @functools.cached_property
    def joint_positions(self) -> FloatArray:
        """(N, nv) joint positions [rad or m] (continuous joints as unwrapped angles)."""
        return joint_coordinates(self.arm.model, self.motion.q)

    @functools.cached_property
    def tool_rotation_world(self) -> FloatArray:
        """(N, 3) the tool's rotation vector [rad] in the world frame (log of world_R_tool), by FK of q."""
        model = self.arm.model
        data = model.createData()
        out = np.empty((len(self.motion), 3))
        base = self.arm.base_rotation
        for i, qi in enumerate(self.motion.q):
            pin.forwardKinematics(model, data, qi)
            out[i] = pin.log3(base @ pin.updateFramePlacement(model, data, self.arm.tool_frame_id).rotation)
        return out

    @functools.cached_property
    def tool_world(self) -> FloatArray:
        """(N, 3) the tool's position [m] in the world frame, by FK of q."""
        model = self.arm.model
        return self.arm.to_world(tool_positions(model, model.createData(), self.arm.tool_frame_id, self.motion.q))

    @property
    def passed(self) -> bool:
        """Whether every cross-check passed (True when not validated)."""
        return all(check.passed for check in self.checks)


def acceleration_jump_times(plan: Plan) -> FloatArray:
    """``(K,)`` times [s] where the plan's acceleration jumps (T1 and T2 of a loop: the centripetal acceleration
    v_max²/R switches on and off)."""
    return np.asarray(plan.acceleration_jumps, dtype=float).reshape(-1)


def smooth_breaks(plan: Plan) -> FloatArray:
    """``(P + 1,)`` sorted times [s] that cut the plan into pieces on which the motion is smooth: its segment joins
    (``timing.boundaries``) with the start and end."""
    return np.asarray(plan.timing.boundaries, dtype=float)


def _shortest_segment(plan: Plan) -> float:
    return float(plan.timing.shortest_segment)


def joint_jerk(
    plan: Plan,
    samples: CartesianSamples,
    arm: Arm,
    branch: str | None = None,
    *,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> JointJerk:
    """q‴ at the samples (:func:`~loopkin.joint_motion.joint_jerk_from_qdd`): differences of the exact q̈ that
    :func:`solve_arm` gives at t ± h, h = :data:`~loopkin.joint_motion.JERK_STEP` × the plan's shortest segment,
    never across a segment join. ``ik`` and ``orientation`` as for :func:`solve_arm`."""

    def qdd_at(times: FloatArray) -> FloatArray:
        return solve_arm(
            plan, plan.sample(times), arm, branch, validate=False, enforce_limits=False, ik=ik, orientation=orientation
        ).motion.qdd

    return joint_jerk_from_qdd(
        samples.t, smooth_breaks(plan), _shortest_segment(plan), acceleration_jump_times(plan), qdd_at
    )


def solve_arm(
    plan: Plan,
    samples: CartesianSamples,
    arm: Arm,
    branch: str | None = None,
    *,
    validate: bool = True,
    enforce_limits: bool = True,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
    num_threads: int = 1,
) -> ArmSolution:
    """Map the planned tool motion to joint motion and torques of ``arm`` and (optionally) cross-check it.

    IK along the path (one branch, continuous), q̇ and q̈ from the task Jacobian and its drift, τ by RNEA, then
    the cross-checks (FK of the IK, a second IK, finite differences, RNEA against CRBA, the power balance) and the
    joint limits. Limits and checks see only the given samples: sample every segment densely enough (the CLI
    requires at least 4 samples on the shortest segment) or a short loop can pass unseen.

    Parameters
    ----------
    plan : Plan
        A plan from :func:`~loopkin.plan_loop` or :func:`~loopkin.paths.polyline.plan_polyline`.
    samples : CartesianSamples
        The plan sampled at N times (``plan.sample_uniform(dt)``), arrays (N, 3) [m, m/s, m/s², m/s³].
    arm : Arm
        From :func:`~loopkin.robots.load_arm` or :func:`~loopkin.arms.urdf.load_urdf_arm`.
    branch : str, optional
        The IK branch to keep (the paper's arms and the UR family); default the arm's (the paper's).
    validate : bool
        Run the cross-checks (``checks`` is empty without them).
    enforce_limits : bool
        Refuse a motion over a joint limit (position, velocity, acceleration, jerk, effort).
    ik : str, optional
        ``"analytic"`` (the arm's closed form: the paper's arms, the UR family with ``fixed`` orientation) or
        ``"numerical"`` (any arm); default analytic where the arm has it for the task.
    orientation : str or Orientation, optional
        A mode (``"fixed"``, ``"axis"``, ``"free"``) or an :class:`Orientation` (mode and world target); default the
        arm's mode (``free`` below 6 joints, else ``fixed``) with the corner's default target.
    num_threads : int
        Threads of :func:`~loopkin.dynamics.rnea_torques` (keep 1 in anything concurrent: a service, a sweep).

    Returns
    -------
    ArmSolution
        ``motion.q``, ``motion.qd``, ``motion.qdd`` (N, nv) [rad or m, /s, /s²], ``tau`` (N, nv) [N·m or N],
        ``condition`` (N,), ``checks`` (each with ``name``, ``max_error``, ``tolerance``, ``passed``).

    Raises
    ------
    UnreachablePoint
        A sample out of the arm's reach (sample, time, point, how far out).
    BranchLost, SingularConfiguration
        The IK branch merges with another, or the task Jacobian's condition number passes 1e6.
    JointLimitExceeded
        With ``enforce_limits``: joint, quantity, time, value and limit; :class:`JerkImpulse` where the
        acceleration jumps on a joint with a jerk limit.
    InvalidInput
        An unknown ``ik`` or orientation mode, or an IK the arm does not have for the task.

    Examples
    --------
    >>> import loopkin
    >>> from loopkin.pipeline import solve_arm
    >>> from loopkin.robots import load_arm
    >>> plan = loopkin.plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), vmax=0.25, delta=0.02)
    >>> scara = solve_arm(plan, plan.sample_uniform(0.001), load_arm("scara"))
    >>> scara.motion.q.shape, scara.passed
    ((815, 3), True)
    """
    wanted = orientation if isinstance(orientation, Orientation) else Orientation(orientation)
    mode = wanted.mode or arm.spec.default_orientation
    stage = path_ik(arm, mode, ik)  # the arm's closed form for the task, else numerical
    task = tool_task(plan, arm, wanted, mode) if stage.uses_task() else None
    name = arm.spec.default_branch if branch is None else branch
    if name not in arm.spec.branches:
        raise UnknownBranch("branch", str(name), arm.spec.branches)
    data = scratch_data(arm.model)
    points = PathPoints(t=samples.t, world=samples.position, arm=arm)
    # IK
    path = stage.solve(arm, task, points, name)
    # Joint motion: q̇, q̈ from the tool's velocity and acceleration in the base frame.
    rotation = arm.base_rotation
    velocity, acceleration = samples.velocity @ rotation, samples.acceleration @ rotation  # world → base
    motion, condition = stage.joint_motion(arm, data, task, samples.t, path, velocity, acceleration)
    singular = np.flatnonzero(~(condition <= COND_LIMIT))
    if singular.size:
        k = int(singular[0])
        raise SingularConfiguration(
            arm=arm.name, sample=k, t=float(samples.t[k]), condition=float(condition[k]), limit=COND_LIMIT
        )
    # Dynamics
    tau = rnea_torques(arm.model, data, motion.q, motion.qd, motion.qdd, num_threads=num_threads)
    # Cross-checks
    checks: tuple[Check, ...] = ()
    if validate:
        checks = stage_checks(plan, arm, stage, task, data, motion, tau, points.base, velocity, acceleration)
    solution = ArmSolution(
        arm=arm,
        branch=name,
        samples=samples,
        motion=motion,
        tau=tau,
        condition=condition,
        checks=checks,
        ik=stage.solver,
        task=task,
    )
    # Limits
    if enforce_limits:
        limited = np.isfinite(arm.limits.jerk).any()
        jerk = joint_jerk(plan, samples, arm, name, ik=stage.solver, orientation=wanted) if limited else None
        enforce_joint_limits(solution, jerk)
    return solution


def stage_checks(
    plan: Plan,
    arm: Arm,
    stage: PathIK,
    task: ToolTask | None,
    data: pin.Data,
    motion: JointTrajectory,
    tau: FloatArray,
    points_base: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[Check, ...]:
    """The cross-check stage: the IK stage's own checks, then those of every solution
    (:func:`loopkin.crosschecks.motion_checks`; the finite differences of q on the nv joint coordinates, continuous
    joints as unwrapped angles, never across the plan's acceleration jumps)."""
    m = motion
    coordinates = joint_coordinates(arm.model, m.q)
    own = stage.checks(arm, task, data, m, points_base)
    every = motion_checks(
        arm.model,
        data,
        arm.tool_frame_id,
        m.q,
        m.t,
        m.qd,
        m.qdd,
        tau,
        velocity,
        acceleration,
        coordinates,
        plan.acceleration_jumps,
    )
    return (*own, *every)


def tool_task(plan: Plan, arm: Arm, orientation: Orientation, mode: str) -> ToolTask:
    """The arm's :class:`ToolTask` for ``mode``: target ``orientation.rotation`` or the corner's default, in the
    base frame; redundant joints held at the home configuration (``arm.spec.hold_order``)."""
    if orientation.rotation is not None:
        world = orientation.rotation
    else:  # the paper's corner its own frame, a polyline its best-fit plane's
        world = corner_orientation(*plan.frame_corner, arm.base_translation)
    home = np.array(arm.spec.neutral, dtype=float)
    validate_held(arm, mode)
    return make_task(arm.model, mode, arm.base_rotation.T @ world, arm.spec.hold_order, home)
