"""Closed-form inverse kinematics of the paper's three arms (Eqs. 18-20, 24-26, 30-32), vectorised over samples, and
their IK family (:class:`PaperClosedForm`: the position task, the 3×3 joint motion).

Every branch is returned (the formulas are in :mod:`loopkin.ik.paper_forms`). Cosines and sines that the formulas
feed to arccos/arcsin are clipped to [-1, 1] only for points at most
:data:`~loopkin.ik.paper_forms.REACH_TOL` outside the workspace; farther points are reported unreachable (NaN joints
and a negative reach margin). The workspace is the set of points the joint equations can reach with the prismatic joints
inside their strokes (read from the URDF); revolute joint limits are not part of it (check them downstream).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from loopkin.arms.base import Arm, ArmSpec
from loopkin.arms.paper import position_limits
from loopkin.crosschecks import TOL_NUMERICAL_IK, Check, check_fk
from loopkin.errors import BranchLost, InvalidInput, SingularConfiguration, UnknownBranch, UnreachablePoint
from loopkin.ik.family import AnalyticFamily, IKPath, PathPoints, cold_picks
from loopkin.ik.numerical import solve_dls_path
from loopkin.ik.paper_forms import CLOSED_FORMS, MERGE_TOL, ClosedForm
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray, as_points
from loopkin.joint_motion import JointTrajectory, joint_motion
from loopkin.linalg3 import condition_numbers

#: Default bound on the condition number of the 3×3 position Jacobian along a path.
COND_LIMIT = 1e6


class IKBranches(NamedTuple):
    """All closed-form solutions for N points given in the base frame.

    ``q``: branch name → (N, nq) joint positions [rad or m], angles wrapped to [-π, π), NaN where the point is out
    of reach; ``margin``: (N,) signed distance [m] from the workspace boundary, positive inside, negative outside
    (then it is how far out the point lies).
    """

    q: dict[str, FloatArray]
    margin: FloatArray


def wrap_angle(angle: FloatArray) -> FloatArray:
    """Angles [rad] wrapped to [-π, π) (any shape)."""
    return np.asarray((angle + np.pi) % (2.0 * np.pi) - np.pi, dtype=float)


def _solve(spec: ArmSpec, points_base: FloatArray) -> ClosedForm:
    lower, upper = position_limits(spec.name)
    return CLOSED_FORMS[spec.name](spec.lengths, points_base, lower, upper)


def ik_branches(arm: Arm | ArmSpec, points_base: Any) -> IKBranches:
    """Every closed-form IK branch of ``arm`` for ``points_base`` (N, 3) [m] given in the arm's base frame.

    Returns :class:`IKBranches` (``q`` per branch name in ``spec.branches`` order, ``margin``).
    """
    spec = arm.spec  # an arm and its registry entry both answer spec (an ArmSpec: itself)
    solution = _solve(spec, as_points("points", points_base))
    revolute = np.array(spec.revolute)
    q = {}
    for name in spec.branches:
        q[name] = solution.q[name].copy()
        q[name][:, revolute] = wrap_angle(q[name][:, revolute])
    return IKBranches(q, solution.margin)


def position_jacobian(arm: Arm | ArmSpec, q: Any) -> FloatArray:
    """Analytic 3×3 position Jacobians ∂p/∂q (N, 3, 3) [m/rad or m/m] of the tool point in the base frame.

    Equals the first three rows of Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of the tool frame.
    """
    spec = arm.spec  # an arm and its registry entry both answer spec (an ArmSpec: itself)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    J = np.zeros((3, 3, q.shape[0]))  # entry-major, returned as its (N, 3, 3) view: no copy for condition_numbers
    L = spec.lengths
    if spec.name == "anthropomorphic":
        l2, l3 = L["l2"], L["l3"]
        t1, t2, t23 = q[:, 0], q[:, 1], q[:, 1] + q[:, 2]
        c1, s1 = np.cos(t1), np.sin(t1)
        s23 = np.sin(t23)
        w = l2 * np.cos(t2) + l3 * np.cos(t23)  # horizontal reach, Eqs. (15)-(16)
        h = l2 * np.sin(t2) + l3 * s23
        J[0, 0], J[1, 0] = -s1 * w, c1 * w
        J[0, 1], J[1, 1], J[2, 1] = -c1 * h, -s1 * h, w
        J[0, 2], J[1, 2], J[2, 2] = -c1 * l3 * s23, -s1 * l3 * s23, l3 * np.cos(t23)
    elif spec.name == "scara":
        l1, l2 = L["l1"], L["l2"]
        t1, t12 = q[:, 0], q[:, 0] + q[:, 1]
        s12, c12 = np.sin(t12), np.cos(t12)
        J[0, 0] = -l1 * np.sin(t1) - l2 * s12
        J[1, 0] = l1 * np.cos(t1) + l2 * c12
        J[0, 1], J[1, 1] = -l2 * s12, l2 * c12
        J[2, 2] = -1.0
    else:
        J[2, 0], J[1, 1], J[0, 2] = 1.0, 1.0, -1.0
    return J.transpose(2, 0, 1)


def _first(mask: NDArray[np.bool_]) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def solve_path(
    arm: Arm, points_world: Any, t: Any, branch: str | None = None, cond_limit: float = COND_LIMIT
) -> FloatArray:
    """Joint positions (N, nq) along a path: :func:`solve_path_conditioned` without the condition numbers."""
    return solve_path_conditioned(arm, points_world, t, branch, cond_limit)[0]


def solve_path_conditioned(
    arm: Arm, points_world: Any, t: Any, branch: str | None = None, cond_limit: float = COND_LIMIT
) -> tuple[FloatArray, FloatArray]:
    """Joint positions (N, nq) [rad or m] along tool points ``points_world`` (N, 3) [m] at times ``t`` (N,) [s].

    Keeps one ``branch`` (default: the paper's, ``arm.spec.default_branch``) along the whole path; revolute angles
    are continuous (unwrapped from the first sample, which lies in [-π, π)). At the first sample that fails, in this
    order of precedence at a sample: :class:`UnreachablePoint` (out of the workspace, with how far),
    :class:`BranchLost` (the branch merges with another), :class:`SingularConfiguration` (condition number of the
    position Jacobian above ``cond_limit``).

    Returns q and the (N,) condition numbers of the position Jacobian at q (the same as Pinocchio's, see
    :func:`position_jacobian`).
    """
    spec = arm.spec
    name = spec.default_branch if branch is None else branch
    if name not in spec.branches:
        raise UnknownBranch("branch", str(name), spec.branches)
    points = as_points("points", points_world)
    times = np.asarray(t, dtype=float)
    if times.shape != (points.shape[0],) or not np.all(np.isfinite(times)):
        raise InvalidInput("t", f"got shape {times.shape}", f"({points.shape[0]},) finite times [s], one per point")
    if not cond_limit > 1.0:
        raise InvalidInput("cond_limit", f"{cond_limit!r}", "a condition-number bound > 1")

    solution = _solve(spec, arm.to_base(points))
    q = solution.q[name]
    cond: FloatArray | None = None
    if bool(np.isfinite(q).all()) and all(bool((m.value > MERGE_TOL).all()) for m in solution.merges):
        cond = _conditions(spec, q)  # the usual case: every sample reachable, unmerged
        if bool((cond <= cond_limit).all()):
            return _continuous(spec, q), cond
    unreachable = np.asarray(~np.isfinite(q).all(axis=1), dtype=bool)
    merged = [m.value <= MERGE_TOL for m in solution.merges]
    any_merged: NDArray[np.bool_] = np.zeros(len(q), dtype=bool)
    for hit in merged:
        any_merged |= hit
    fine = ~unreachable & ~any_merged
    if cond is not None:  # every sample was fine: some are singular
        pass
    elif fine.all():  # no copies through the mask
        cond = _conditions(spec, q)
    else:
        cond = np.full(len(q), np.nan)
        cond[fine] = _conditions(spec, q[fine])
    singular: NDArray[np.bool_] = fine & ~(cond <= cond_limit)

    firsts = [i for i in (_first(unreachable), _first(any_merged), _first(singular)) if i is not None]
    if firsts:
        k = min(firsts)
        if unreachable[k]:
            raise UnreachablePoint(
                arm=spec.name, sample=k, t=float(times[k]), point=points[k], distance=float(-solution.margin[k])
            )
        if any_merged[k]:
            merge = next(m for m, hit in zip(solution.merges, merged, strict=True) if hit[k])
            detail = merge.detail(float(merge.value[k]))
            raise BranchLost(arm=spec.name, branch=name, sample=k, t=float(times[k]), detail=detail)
        raise SingularConfiguration(
            arm=spec.name, sample=k, t=float(times[k]), condition=float(cond[k]), limit=float(cond_limit)
        )

    return _continuous(spec, q), cond


def _conditions(spec: ArmSpec, q: FloatArray) -> FloatArray:
    """(N,) condition numbers of the position Jacobian at ``q`` (N, nq). The Cartesian arm's Jacobian does not
    depend on q (Eqs. 30-32 are linear), so its condition number is computed once and repeated: the same number
    the per-sample computation gives at every sample (tests/test_ik.py checks it bit for bit)."""
    if spec.name == "cartesian" and len(q):
        return np.full(len(q), condition_numbers(position_jacobian(spec, q[:1]))[0])
    return condition_numbers(position_jacobian(spec, q))


def _continuous(spec: ArmSpec, q: FloatArray) -> FloatArray:
    """A copy of ``q`` (N, nq) with continuous angles: the raw closed-form angles unwrapped, then the path shifted
    by whole turns so that its first sample lies in [-π, π) (the same as wrapping each sample, then unwrapping)."""
    revolute = np.array(spec.revolute)
    q = q.copy()
    if revolute.any():
        angles = _unwrap(q[:, revolute])
        q[:, revolute] = angles - 2.0 * np.pi * np.floor((angles[0] + np.pi) / (2.0 * np.pi))
    return q


def _unwrap(angles: FloatArray) -> FloatArray:
    """``np.unwrap(angles, axis=0)`` (N, k) [rad], bit for bit, without its correction passes when no step between
    samples reaches π (the usual case along a path): then every correction is +0.0 and unwrap returns the first row
    and ``angles[1:] + 0.0``."""
    step = np.abs(np.diff(angles, axis=0))
    if not bool(np.all(step < np.pi)):  # a jump to unwrap (or NaN): numpy's own
        return np.unwrap(angles, axis=0)
    out = angles.copy()
    out[1:] += 0.0  # as np.unwrap adds its (zero) corrections: −0.0 becomes +0.0
    return out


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
    Cold-started from the neutral pose at :data:`~loopkin.ik.family.COLD_STARTS` samples, each must land on some
    analytic branch. A sample where DLS reports no convergence makes the error infinite.
    """
    neutral = np.array(arm.spec.neutral, dtype=float)
    warm = solve_dls_path(arm, points_base, neutral)
    per_branch = {name: float(e.max()) for name, e in _branch_errors(arm, warm.q, points_base).items()}
    landed = min(per_branch, key=lambda name: per_branch[name])
    warm_error = per_branch[landed] if warm.success.all() else float("inf")
    picks = cold_picks(len(points_base))
    cold_q = np.empty((picks.size, len(neutral)))
    cold_ok = np.empty(picks.size, dtype=bool)
    for k, i in enumerate(picks):
        one = solve_dls_path(arm, points_base[i : i + 1], neutral)
        cold_q[k], cold_ok[k] = one.q[0], one.success[0]
    nearest = np.min(np.stack(list(_branch_errors(arm, cold_q, points_base[picks]).values())), axis=0)
    cold_error = float(nearest.max()) if cold_ok.all() else float("inf")
    return (
        Check(
            "numerical_ik_warm",
            f"DLS IK warm-started along the path vs analytic branch {landed}",
            warm_error,
            TOL_NUMERICAL_IK,
            "rad|m",
        ),
        Check(
            "numerical_ik_cold",
            f"DLS IK from the neutral pose at {picks.size} samples vs nearest analytic branch",
            cold_error,
            TOL_NUMERICAL_IK,
            "rad|m",
        ),
    )


class PaperClosedForm(AnalyticFamily):
    """The paper's three arms (``spec.analytic == "paper"``) with the position task (orientation ``free``): the
    closed forms above on the tool positions, q̇ and q̈ by the 3×3 position Jacobian
    (:func:`~loopkin.joint_motion.joint_motion`), checked against DLS on Pinocchio's Jacobian.

    Example
    -------
    >>> from loopkin.robots import arm_spec
    >>> PaperClosedForm().supports(arm_spec("scara"), "free")
    True
    """

    modes = ("free",)

    def uses_task(self) -> bool:
        return False

    def solve(self, arm: Arm, task: ToolTask | None, points: PathPoints, branch: str) -> IKPath:
        q, condition = solve_path_conditioned(arm, points.world, points.t, branch)
        return IKPath(q, condition)

    def joint_motion(
        self,
        arm: Arm,
        data: pin.Data,
        task: ToolTask | None,
        t: FloatArray,
        path: IKPath,
        velocity: FloatArray,
        acceleration: FloatArray,
    ) -> tuple[JointTrajectory, FloatArray]:
        assert path.condition is not None
        return joint_motion(arm.model, data, arm.tool_frame_id, t, path.q, velocity, acceleration), path.condition

    def checks(
        self, arm: Arm, task: ToolTask | None, data: pin.Data, motion: JointTrajectory, points_base: FloatArray
    ) -> tuple[Check, ...]:
        fk = check_fk(arm.model, data, arm.tool_frame_id, motion.q, points_base)
        return (fk, *numerical_ik_checks(arm, points_base))
