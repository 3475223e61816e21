"""Run the stages in order: plan samples → IK (analytic or numerical, on the tool task) → q̇, q̈ (Jacobian and
drift) → τ (RNEA) → checks.

The paper's three arms with the position task and their closed forms keep the 3×3 path (:func:`joint_motion`);
every other combination (any arm, ``fixed``/``axis``/``free`` orientation, analytic UR or numerical IK) runs the
task path: :func:`loopkin.ik.tasks.make_task`, then :func:`loopkin.joint_motion.task_joint_motion`."""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.crosschecks import (
    TOL_FK,
    TOL_NUMERICAL_IK,
    Check,
    check_crba,
    check_finite_differences,
    check_fk,
    check_gravity,
    check_orientation,
    check_power,
    check_tool_angular,
    check_tool_motion,
    tool_positions,
)
from loopkin.dynamics import energies, rnea_torques
from loopkin.errors import (
    InvalidInput,
    JerkImpulse,
    JointLimitExceeded,
    SingularConfiguration,
    TrajectoryError,
    UnknownBranch,
)
from loopkin.ik.analytic import COND_LIMIT, ik_branches, solve_path_conditioned, wrap_angle
from loopkin.ik.general import TOL_POSITION, solve_task_path
from loopkin.ik.numerical import solve_dls_path
from loopkin.ik.tasks import TASK_ROWS, Orientation, ToolTask, corner_orientation, make_task, path_orientation
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JointTrajectory, joint_coordinates, joint_motion, task_joint_motion
from loopkin.paths.path import CartesianSamples
from loopkin.paths.plan import Plan
from loopkin.robots import Arm

#: The IK solvers ``solve_arm(ik=...)`` accepts.
IK_SOLVERS = ("analytic", "numerical")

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


#: Step h of the differences of the chain's q̈ that give the joint jerk, as a fraction of the plan's shortest
#: segment. q̈ is exact to round-off (~1e-15 relative), so the second-order differences err by ~h² q⁽⁵⁾/6 (~1e-9
#: relative at 1e-4 of a segment; measured against the Cartesian arm's exact q‴ = J⁻¹ x‴ in the tests) plus
#: round-off ~1e-15 / 1e-4 = 1e-11 relative.
JERK_STEP = 1e-4
#: A joint's acceleration counts as jumping at an acceleration jump of the path when |q̈(t+) − q̈(t−)| exceeds this
#: fraction of the joint's largest |q̈| (q̈(t±) are taken 1e-9 of the shortest segment either side).
JUMP_TOL = 1e-9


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


def joint_jerk(
    plan: Plan,
    samples: CartesianSamples,
    arm: Arm,
    branch: str | None = None,
    *,
    ik: str | None = None,
    orientation: Orientation | str | None = None,
) -> JointJerk:
    """q‴ at the samples: second-order differences of the chain's exact q̈ at t ± h (h = :data:`JERK_STEP` × the
    shortest segment), one-sided (3 points) within h of a segment join so that no stencil straddles one. ``ik`` and
    ``orientation`` as for :func:`solve_arm`."""
    t = samples.t
    breaks = smooth_breaks(plan)
    shortest = _shortest_segment(plan)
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
    jump_times = acceleration_jump_times(plan)
    side = 1e-9 * shortest
    stencil = np.column_stack([t, t[:, None] + offsets])
    wanted = np.concatenate([stencil.ravel(), jump_times, jump_times + side])
    times, inverse = np.unique(np.clip(wanted, breaks[0], breaks[-1]), return_inverse=True)
    qdd = solve_arm(plan, plan.sample(times), arm, branch, validate=False, enforce_limits=False, ik=ik,
                    orientation=orientation).motion.qdd  # fmt: skip
    at = qdd[inverse]
    n, k = stencil.size, jump_times.size
    jerk = np.einsum("ns,nsv->nv", weights, at[:n].reshape(t.size, 3, -1))
    jumps = at[n + k :] - at[n : n + k]
    scale = np.abs(at).max(axis=0)
    impulsive = np.abs(jumps) > JUMP_TOL * np.where(scale > 0.0, scale, np.inf)
    return JointJerk(jerk=jerk, jump_times=jump_times, jumps=jumps, impulsive=impulsive)


def check_limits(solution: ArmSolution, jerk: JointJerk | None = None) -> None:
    """Raise :class:`JointLimitExceeded` for the first sample where a joint leaves its position range or exceeds
    its velocity, acceleration, jerk (when ``jerk`` is given) or effort limit (the arm's
    :class:`~loopkin.limits.JointLimits`), or :class:`JerkImpulse` where a jerk-limited joint's acceleration jumps."""
    m, limits = solution.motion, solution.arm.limits
    values = {"position": solution.joint_positions, "velocity": m.qd, "acceleration": m.qdd, "effort": solution.tau}
    if jerk is not None:
        values["jerk"] = jerk.jerk
    violation = limits.first_violation(m.t, values)
    # An impulse is reported before a velocity, acceleration or effort excess: no speed avoids it, while the hint
    # of those (lower vmax) would only lead to it. A position excess, which no speed avoids either, comes first.
    if jerk is not None and (violation is None or violation.quantity != "position"):
        bad = jerk.impulsive & np.isfinite(limits.jerk)[None, :]
        if bad.any():
            k, j = np.argwhere(bad)[0]
            t_jump = float(jerk.jump_times[k])
            raise JerkImpulse(arm=solution.arm.name, joint=limits.names[j], sample=int(np.searchsorted(m.t, t_jump)),
                              t=t_jump, jump=float(jerk.jumps[k, j]), limit=float(limits.jerk[j]))  # fmt: skip
    if violation is not None:
        v = violation
        raise JointLimitExceeded(arm=solution.arm.name, joint=v.joint, quantity=v.quantity, sample=v.sample, t=v.t,
                                 value=v.value, limit=v.limit)  # fmt: skip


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

    ``ik``: "analytic" (the arm's closed form: the paper's arms, the UR family with ``fixed`` orientation) or
    "numerical" (any arm); default analytic where the arm has it for the task. ``orientation``: a mode
    ("fixed", "axis", "free") or an :class:`Orientation` (mode and world target); default the arm's mode
    (``free`` below 6 joints, else ``fixed``) with the corner's default target (:func:`corner_orientation`).

    Raises the IK errors (:class:`UnreachablePoint`, :class:`BranchLost`, :class:`SingularConfiguration`) and, with
    ``enforce_limits``, :class:`JointLimitExceeded` (acceleration, and jerk by :func:`joint_jerk` when the arm has a
    jerk limit) or :class:`JerkImpulse`. Limits and checks see only the given samples: sample every
    segment densely enough (the CLI requires at least 4 samples on the shortest segment) or a short loop can pass
    unseen. ``num_threads`` goes to :func:`~loopkin.dynamics.rnea_torques` (keep 1 in anything concurrent: a
    service, a sweep).
    """
    spec = arm.spec
    wanted = orientation if isinstance(orientation, Orientation) else Orientation(orientation)
    mode = wanted.mode or spec.default_orientation
    if ik is not None and ik not in IK_SOLVERS:
        raise InvalidInput("ik", f"unknown solver {ik!r}", "one of " + ", ".join(IK_SOLVERS))
    if spec.source == "paper" and mode == "free" and ik in (None, "analytic"):
        return _solve_paper(plan, samples, arm, branch, validate=validate, enforce_limits=enforce_limits,
                            num_threads=num_threads)  # fmt: skip
    analytic_ok = (spec.analytic == "ur" and mode == "fixed") or (spec.analytic == "paper" and mode == "free")
    solver = ("analytic" if analytic_ok else "numerical") if ik is None else ik
    if solver == "analytic" and not analytic_ok:
        raise InvalidInput("ik", f"{arm.name} has no closed-form IK for orientation {mode!r}",
                           "ik numerical" + (" or orientation fixed" if spec.analytic == "ur" else ""))  # fmt: skip
    task = tool_task(plan, arm, wanted, mode)
    model, frame = arm.model, arm.tool_frame_id
    data = scratch_data(model)
    points_base = arm.to_base(samples.position)
    name = spec.default_branch if branch is None else branch
    if name not in spec.branches:
        raise UnknownBranch("branch", str(name), spec.branches)
    if solver == "analytic":
        from loopkin.ik.ur import URGeometry, solve_path_ur

        geometry = URGeometry.from_model(model, spec.tool_frame)
        q = solve_path_ur(arm.name, geometry, task.rotation, points_base, samples.t, name, samples.position)
    else:
        q = numerical_path(arm, task, points_base, samples, name)
    rotation = arm.base_rotation
    velocity, acceleration = samples.velocity @ rotation, samples.acceleration @ rotation  # world → base
    motion, condition = task_joint_motion(model, data, frame, task, samples.t, q, velocity, acceleration)
    singular = np.flatnonzero(~(condition <= COND_LIMIT))
    if singular.size:
        k = int(singular[0])
        raise SingularConfiguration(arm=arm.name, sample=k, t=float(samples.t[k]), condition=float(condition[k]),
                                    limit=COND_LIMIT)  # fmt: skip
    tau = rnea_torques(model, data, motion.q, motion.qd, motion.qdd, num_threads=num_threads)
    checks: tuple[Check, ...] = ()
    if validate:
        checks = task_checks(plan, arm, task, solver, name, data, motion, tau, points_base, velocity, acceleration)
    solution = ArmSolution(arm=arm, branch=name, samples=samples, motion=motion, tau=tau, condition=condition,
                           checks=checks, ik=solver, task=task)  # fmt: skip
    if enforce_limits:
        limited = np.isfinite(arm.limits.jerk).any()
        jerk = joint_jerk(plan, samples, arm, name, ik=solver, orientation=wanted) if limited else None
        check_limits(solution, jerk)
    return solution


def tool_task(plan: Plan, arm: Arm, orientation: Orientation, mode: str) -> ToolTask:
    """The arm's :class:`ToolTask` for ``mode``: target ``orientation.rotation`` or the corner's default, in the
    base frame; redundant joints held at the home configuration (``arm.spec.hold_order``)."""
    if orientation.rotation is not None:
        world = orientation.rotation
    elif (g := plan.geometry) is not None:  # the paper's corner: its own frame
        world = corner_orientation(g.B, g.M, g.E, arm.base_translation)
    else:
        world = path_orientation(plan.sample(np.linspace(0.0, plan.duration, 64)).position, arm.base_translation)
    home = np.array(arm.spec.neutral, dtype=float)
    check_held(arm, mode)
    return make_task(arm.model, mode, arm.base_rotation.T @ world, arm.spec.hold_order, home)


def check_held(arm: Arm, mode: str) -> None:
    """Refuse joints named to hold (``arm.spec.held``) beyond the nv - k that task ``mode`` (k rows) leaves."""
    held = arm.spec.held
    rows = TASK_ROWS.get(mode, 0)
    free = max(arm.model.nv - rows, 0)
    if len(held) > free:
        raise InvalidInput("hold", f"orientation {mode} ({rows} task rows) leaves {arm.name}'s {arm.model.nv} joints "
                           f"{free} to hold, {len(held)} named ({', '.join(held)})",
                           f"at most {free} joint(s) to hold, or an orientation with fewer rows (axis: 5, free: 3)",
                           related=("orientation",))  # fmt: skip


class IKNotConverged(TrajectoryError):
    """The numerical IK did not reach a sample's target within its tolerances."""

    def __init__(self, *, arm: str, sample: int, t: float, position_error: float, orientation_error: float) -> None:
        super().__init__(
            f"path: {arm} numerical IK did not converge at sample {sample}, t={t:.6g} s (left {position_error:.3g} m"
            f", {orientation_error:.3g} rad); the pose may be out of reach or past a joint singularity — move the "
            "base or the path, or choose another orientation",
            sample=sample,
            t=t,
            parameter="path",
        )
        self.arm = arm


def numerical_path(
    arm: Arm, task: ToolTask, points_base: FloatArray, samples: CartesianSamples, branch: str
) -> FloatArray:
    """Numerical IK along the path, warm-started sample to sample. Sample 0 starts at the home configuration, or
    (UR arms, a named branch other than the home's) at that analytic branch's solution."""
    start = np.array(arm.spec.neutral, dtype=float)
    if arm.spec.analytic == "ur" and branch != arm.spec.default_branch and task.mode == "fixed":
        from loopkin.ik.ur import URGeometry, ur_branches

        sol = ur_branches(URGeometry.from_model(arm.model, arm.spec.tool_frame), task.rotation, points_base[:1])
        start = sol.branch(branch)[0]
    result = solve_task_path(arm.model, arm.tool_frame_id, task, points_base, start)
    if not result.all_converged:
        k = int(np.flatnonzero(~result.success)[0])
        raise IKNotConverged(arm=arm.name, sample=k, t=float(samples.t[k]),
                             position_error=float(result.position_error[k]),
                             orientation_error=float(result.orientation_error[k]))  # fmt: skip
    return result.q


def _wrapped_distance(model: pin.Model, a: FloatArray, b: FloatArray) -> FloatArray:
    """(N,) largest |a ⊖ b| per row [rad or m] (``pin.difference``: angles compared on the circle)."""
    return np.array([np.abs(pin.difference(model, bi, ai)).max() for ai, bi in zip(a, b, strict=True)])


def _task_ik_checks(arm: Arm, task: ToolTask, solver: str, q: FloatArray, points_base: FloatArray) -> tuple[Check, ...]:
    """Numerical IK against the path's solution. With a closed form (UR): the numerical IK warm-started from the home
    along the path lands on an analytic branch (the check names it), and cold-started from the home at
    :data:`COLD_STARTS` samples each lands on some analytic branch. Without one: the cold starts land on the path's
    own solution (q(t) is a function of the path, not of the solver's history)."""
    model = arm.model
    home = np.array(arm.spec.neutral, dtype=float)
    picks = np.unique(np.linspace(0, len(points_base) - 1, min(COLD_STARTS, len(points_base))).astype(int))
    cold = np.empty((picks.size, model.nq))
    cold_ok = True
    for k, i in enumerate(picks):
        one = solve_task_path(model, arm.tool_frame_id, task, points_base[i : i + 1], home)
        cold[k], cold_ok = one.q[0], cold_ok and bool(one.success[0])
    if arm.spec.analytic != "ur" or task.mode != "fixed":
        error = float(_wrapped_distance(model, cold, q[picks]).max()) if cold_ok else float("inf")
        return (Check("numerical_ik_cold", f"numerical IK from the home at {picks.size} samples vs the path's "
                      "solution", error, TOL_NUMERICAL_IK, "rad|m"),)  # fmt: skip
    from loopkin.ik.ur import BRANCHES, URGeometry, ur_branches

    sol = ur_branches(URGeometry.from_model(model, arm.spec.tool_frame), task.rotation, points_base)
    if solver == "analytic":
        warm = solve_task_path(model, arm.tool_frame_id, task, points_base, home)
        q_num = warm.q if warm.all_converged else None
        label = "numerical IK warm-started along the path"
    else:
        q_num, label = q, "the path's numerical IK"
    per_branch = {b: float(_wrapped_distance(model, q_num, sol.q[k]).max()) if q_num is not None else float("inf")
                  for k, b in enumerate(BRANCHES) if np.isfinite(sol.q[k]).all()}  # fmt: skip
    landed = min(per_branch, key=lambda b: per_branch[b]) if per_branch else "none"
    nearest = np.min(np.stack([_wrapped_distance(model, cold, sol.q[k][picks]) for k in range(len(BRANCHES))
                               if np.isfinite(sol.q[k][picks]).all()]), axis=0)  # fmt: skip
    return (
        Check("numerical_ik_warm", f"{label} vs analytic branch {landed}", per_branch.get(landed, float("inf")),
              TOL_NUMERICAL_IK, "rad"),
        Check("numerical_ik_cold", f"numerical IK from the home at {picks.size} samples vs nearest analytic branch",
              float(nearest.max()) if cold_ok else float("inf"), TOL_NUMERICAL_IK, "rad"),
    )  # fmt: skip


def task_checks(
    plan: Plan,
    arm: Arm,
    task: ToolTask,
    solver: str,
    branch: str,
    data: pin.Data,
    motion: JointTrajectory,
    tau: FloatArray,
    points_base: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[Check, ...]:
    """Every cross-check of a task-path solution (see :mod:`loopkin.crosschecks`); the finite differences of q
    run on the nv joint coordinates (continuous joints as unwrapped angles)."""
    model, frame = arm.model, arm.tool_frame_id
    m = motion
    orientation: tuple[Check, ...] = ()
    if task.mode != "free":
        orientation = (check_orientation(model, data, frame, m.q, task),
                       *check_tool_angular(model, data, frame, m.q, m.qd, m.qdd, task))  # fmt: skip
    return (
        check_fk(model, data, frame, m.q, points_base, TOL_FK if solver == "analytic" else TOL_POSITION, solver),
        *orientation,
        *_task_ik_checks(arm, task, solver, m.q, points_base),
        *_motion_checks(plan, arm, data, m, tau, velocity, acceleration, joint_coordinates(model, m.q)),
    )


def _motion_checks(
    plan: Plan,
    arm: Arm,
    data: pin.Data,
    motion: JointTrajectory,
    tau: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
    coordinates: FloatArray,
) -> tuple[Check, ...]:
    """The checks every solution gets after those of its IK: the tool's velocity and acceleration (base frame) by
    the Jacobian, q̇ and q̈ against finite differences of ``coordinates`` (N, nv) [rad or m] and of q̇, gravity, the
    CRBA and the power balance."""
    model, frame = arm.model, arm.tool_frame_id
    m = motion
    jumps = plan.acceleration_jumps  # q̈ jumps where the path's acceleration does (T1, T2 of a loop)
    kinetic, potential = energies(model, data, m.q, m.qd)
    return (
        *check_tool_motion(model, data, frame, m.q, m.qd, m.qdd, velocity, acceleration),
        check_finite_differences("fd_qd", m.t, coordinates, m.qd, jumps, "rad/s|m/s"),
        check_finite_differences("fd_qdd", m.t, m.qd, m.qdd, jumps, "rad/s²|m/s²"),
        check_gravity(model, data, m.q),
        check_crba(model, data, m.q, m.qd, m.qdd, tau),
        check_power(m.t, tau, m.qd, kinetic, potential, jumps),
    )


#: Per-thread scratch ``pin.Data``: (model, its structure, data) by id(model). The entry holds the model itself, so
#: its id cannot be reused while cached; two threads never share a Data.
_SCRATCH = threading.local()
_SCRATCH_SIZE = 8


def scratch_data(model: pin.Model) -> pin.Data:
    """This thread's reusable ``pin.Data`` for ``model`` (made on first use, ~45 µs for a paper arm, about 0.05 µs
    per sample of the paper's path). Safe to reuse: every Pinocchio call of the stages and checks recomputes what it
    reads from (q, q̇, q̈) (the CRBA's unfilled lower triangle is not read: the check mirrors the upper one); a
    model whose joint or frame counts changed gets a new Data."""
    cache: dict[int, tuple[pin.Model, tuple[int, ...], pin.Data]] = getattr(_SCRATCH, "cache", None) or {}
    _SCRATCH.cache = cache
    shape = (model.njoints, model.nframes, model.nq, model.nv)
    entry = cache.get(id(model))
    if entry is None or entry[0] is not model or entry[1] != shape:
        if len(cache) >= _SCRATCH_SIZE:
            cache.clear()
        entry = cache[id(model)] = (model, shape, model.createData())
    return entry[2]


def _solve_paper(
    plan: Plan,
    samples: CartesianSamples,
    arm: Arm,
    branch: str | None,
    *,
    validate: bool,
    enforce_limits: bool,
    num_threads: int,
) -> ArmSolution:
    """The paper's arms with their closed forms and the position task (the 3×3 path)."""
    model, frame = arm.model, arm.tool_frame_id
    data = scratch_data(model)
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
        jerk = joint_jerk(plan, samples, arm, branch) if np.isfinite(arm.limits.jerk).any() else None
        check_limits(solution, jerk)
    return solution


def validation_checks(
    plan: Plan,
    arm: Arm,
    data: pin.Data,
    motion: JointTrajectory,
    tau: FloatArray,
    points_base: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> tuple[Check, ...]:
    """Every cross-check of one arm's solution on the paper's path (see :mod:`loopkin.crosschecks`)."""
    return (
        check_fk(arm.model, data, arm.tool_frame_id, motion.q, points_base),
        *numerical_ik_checks(arm, points_base),
        *_motion_checks(plan, arm, data, motion, tau, velocity, acceleration, motion.q),
    )
