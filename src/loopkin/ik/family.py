"""The IK stage of the pipeline as objects: one :class:`PathIK` solves a path and knows which joint-motion formula
and which cross-checks fit its solutions.

Two kinds: an :class:`AnalyticFamily` (one class per closed-form family: the paper's arms in
:mod:`loopkin.ik.analytic`, the UR arms in :mod:`loopkin.ik.ur`, found by the arm in :mod:`loopkin.ik.registry`)
and :class:`NumericalIK` (any arm, any task; it starts from and is checked against the arm's closed form when the
arm has one for the task). The pipeline asks the object, never the arm's name.

Example
-------
>>> from loopkin.ik.registry import path_ik
>>> from loopkin.robots import load_arm
>>> path_ik(load_arm("ur5"), "fixed", None).solver
'analytic'
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from loopkin.arms.base import Arm, ArmSpec
from loopkin.crosschecks import (
    TOL_FK,
    TOL_NUMERICAL_IK,
    Check,
    check_fk,
    check_orientation,
    check_tool_angular,
    wrapped_distance,
)
from loopkin.errors import IKNotConverged
from loopkin.ik.general import TOL_POSITION, solve_task_path
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JointTrajectory, task_joint_motion

#: Samples cold-started from the home in the numerical-IK checks (evenly spread along the path).
COLD_STARTS = 20


@dataclass(frozen=True)
class IKPath:
    """One branch solved along N samples: ``q`` (N, nq) [rad or m]; ``condition`` (N,) the condition number of the
    Jacobian the closed form solved with, or None (the joint-motion stage computes it)."""

    q: FloatArray
    condition: FloatArray | None = None


@dataclass(frozen=True)
class PathPoints:
    """The samples of a path as the IK stage sees them: ``t`` (N,) [s], ``world`` (N, 3) [m] tool positions in the
    world frame and (:attr:`base`) the same in the base frame of ``arm``."""

    t: FloatArray
    world: FloatArray
    arm: Arm

    @functools.cached_property
    def base(self) -> FloatArray:
        """(N, 3) [m] the tool positions in the arm's base frame (computed on first use)."""
        return self.arm.to_base(self.world)


def cold_picks(n: int) -> FloatArray:
    """(≤ :data:`COLD_STARTS`,) sample indices evenly spread over a path of ``n`` samples."""
    return np.unique(np.linspace(0, n - 1, min(COLD_STARTS, n)).astype(int))


class PathIK(ABC):
    """One IK stage: solve a path on one branch, map the tool motion to joint motion, cross-check the solution."""

    #: The IK's name in results and requests ("analytic" or "numerical").
    solver: str = ""

    def uses_task(self) -> bool:
        """Whether the stage solves a :class:`ToolTask` (built by the pipeline) or tool positions alone."""
        return True

    @abstractmethod
    def solve(self, arm: Arm, task: ToolTask | None, points: PathPoints, branch: str) -> IKPath:
        """Joint positions of ``branch`` along ``points``; raises the IK errors (:class:`UnreachablePoint`,
        :class:`BranchLost`, :class:`SingularConfiguration`, :class:`IKNotConverged`)."""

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
        """q̇, q̈ (N, nv) from the tool's base-frame ``velocity`` (N, 3) [m/s] and ``acceleration`` (N, 3) [m/s²]
        through the task Jacobian (:func:`~loopkin.joint_motion.task_joint_motion`), and its (N,) condition
        numbers."""
        assert task is not None
        return task_joint_motion(arm.model, data, arm.tool_frame_id, task, t, path.q, velocity, acceleration)

    def checks(
        self, arm: Arm, task: ToolTask | None, data: pin.Data, motion: JointTrajectory, points_base: FloatArray
    ) -> tuple[Check, ...]:
        """The IK's own cross-checks: FK(q) against the path, the held orientation, a numerical IK against the
        solution (:meth:`ik_agreement`)."""
        assert task is not None
        model, frame, m = arm.model, arm.tool_frame_id, motion
        orientation: tuple[Check, ...] = ()
        if task.mode != "free":
            orientation = (
                check_orientation(model, data, frame, m.q, task),
                *check_tool_angular(model, data, frame, m.q, m.qd, m.qdd, task),
            )
        tolerance = TOL_FK if self.solver == "analytic" else TOL_POSITION
        return (
            check_fk(model, data, frame, m.q, points_base, tolerance, self.solver),
            *orientation,
            *self.ik_agreement(arm, task, m.q, points_base),
        )

    def ik_agreement(self, arm: Arm, task: ToolTask, q: FloatArray, points_base: FloatArray) -> tuple[Check, ...]:
        """Numerical IK against the path's solution ``q`` (N, nq)."""
        return ()


class AnalyticFamily(PathIK):
    """A closed-form IK family: the arms it solves (``spec.analytic`` names the family in the registry), the
    orientation modes (tasks) it solves for, its branches. Subclasses implement :meth:`solve` and, where the closed
    form solves a :class:`ToolTask`, :meth:`task_branches`."""

    solver = "analytic"
    #: The orientation modes the closed form solves ("fixed", "axis", "free").
    modes: tuple[str, ...] = ()
    #: Words appended to "ik numerical" when a request asks this family for a mode it does not solve.
    other_modes_hint: str = ""

    def supports(self, spec: ArmSpec, mode: str) -> bool:
        """Whether the family solves arm ``spec`` with orientation ``mode``."""
        return mode in self.modes

    def branches(self, spec: ArmSpec) -> tuple[str, ...]:
        """The branch names of arm ``spec``, its default first."""
        return spec.branches

    def task_branches(self, arm: Arm, task: ToolTask, points_base: FloatArray) -> Mapping[str, FloatArray] | None:
        """Every branch's (N, nq) solution [rad or m] for a :class:`ToolTask` at ``points_base`` (N, 3) [m] (NaN
        where a branch does not reach), or None if the closed form does not solve tool tasks."""
        return None

    def ik_agreement(self, arm: Arm, task: ToolTask, q: FloatArray, points_base: FloatArray) -> tuple[Check, ...]:
        """The numerical IK warm-started from the home along the path lands on an analytic branch (the check names
        it), and cold-started from the home at :data:`COLD_STARTS` samples each lands on some analytic branch."""
        warm = solve_task_path(arm.model, arm.tool_frame_id, task, points_base, np.array(arm.spec.neutral, float))
        label = "numerical IK warm-started along the path"
        solutions = self.task_branches(arm, task, points_base)
        assert solutions is not None
        return branch_agreement(arm, task, solutions, warm.q if warm.all_converged else None, label, points_base)


def cold_solutions(arm: Arm, task: ToolTask, points_base: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
    """The numerical IK cold-started from the home at :func:`cold_picks` samples: (picks, (P, nq) solutions,
    whether all converged)."""
    model = arm.model
    home = np.array(arm.spec.neutral, dtype=float)
    picks = cold_picks(len(points_base))
    cold = np.empty((picks.size, model.nq))
    cold_ok = True
    for k, i in enumerate(picks):
        one = solve_task_path(model, arm.tool_frame_id, task, points_base[i : i + 1], home)
        cold[k], cold_ok = one.q[0], cold_ok and bool(one.success[0])
    return picks, cold, cold_ok


def branch_agreement(
    arm: Arm,
    task: ToolTask,
    solutions: Mapping[str, FloatArray],
    q_num: FloatArray | None,
    label: str,
    points_base: FloatArray,
    cold_starts: tuple[FloatArray, FloatArray, bool] | None = None,
) -> tuple[Check, Check]:
    """``q_num`` (N, nq) (None: it did not converge) against the closed form's branch ``solutions`` (name →
    (N, nq)) (``numerical_ik_warm``: the branch it lands on), and the cold starts from the home (``cold_starts``, or
    :func:`cold_solutions`) each against its nearest branch (``numerical_ik_cold``)."""
    model = arm.model
    picks, cold, cold_ok = cold_solutions(arm, task, points_base) if cold_starts is None else cold_starts
    per_branch = {
        b: float(wrapped_distance(model, q_num, qb).max()) if q_num is not None else float("inf")
        for b, qb in solutions.items()
        if np.isfinite(qb).all()
    }
    landed = min(per_branch, key=lambda b: per_branch[b]) if per_branch else "none"
    nearest = np.min(
        np.stack(
            [wrapped_distance(model, cold, qb[picks]) for qb in solutions.values() if np.isfinite(qb[picks]).all()]
        ),
        axis=0,
    )
    return (
        Check(
            "numerical_ik_warm",
            f"{label} vs analytic branch {landed}",
            per_branch.get(landed, float("inf")),
            TOL_NUMERICAL_IK,
            "rad",
        ),
        Check(
            "numerical_ik_cold",
            f"numerical IK from the home at {picks.size} samples vs nearest analytic branch",
            float(nearest.max()) if cold_ok else float("inf"),
            TOL_NUMERICAL_IK,
            "rad",
        ),
    )


class NumericalIK(PathIK):
    """Numerical IK along the path (:func:`~loopkin.ik.general.solve_task_path`), warm-started sample to sample.

    ``reference``: the arm's closed form for this task, if any: sample 0 of a named branch other than the home's
    starts at that branch's solution, and the cross-check compares with its branches. Without one, the cold starts
    must land on the path's own solution (q(t) is a function of the path, not of the solver's history).
    """

    solver = "numerical"

    def __init__(self, reference: AnalyticFamily | None = None) -> None:
        self.reference = reference

    def _reference_branches(self, arm: Arm, task: ToolTask, points_base: FloatArray) -> Mapping[str, FloatArray] | None:
        return None if self.reference is None else self.reference.task_branches(arm, task, points_base)

    def solve(self, arm: Arm, task: ToolTask | None, points: PathPoints, branch: str) -> IKPath:
        assert task is not None
        start = np.array(arm.spec.neutral, dtype=float)
        if branch != arm.spec.default_branch:
            solutions = self._reference_branches(arm, task, points.base[:1])
            if solutions is not None:
                start = solutions[branch][0]
        result = solve_task_path(arm.model, arm.tool_frame_id, task, points.base, start)
        if not result.all_converged:
            k = int(np.flatnonzero(~result.success)[0])
            raise IKNotConverged(
                arm=arm.name,
                sample=k,
                t=float(points.t[k]),
                position_error=float(result.position_error[k]),
                orientation_error=float(result.orientation_error[k]),
            )
        return IKPath(result.q)

    def ik_agreement(self, arm: Arm, task: ToolTask, q: FloatArray, points_base: FloatArray) -> tuple[Check, ...]:
        picks, cold, cold_ok = cold_solutions(arm, task, points_base)
        solutions = self._reference_branches(arm, task, points_base)
        if solutions is not None:
            label = "the path's numerical IK"
            return branch_agreement(arm, task, solutions, q, label, points_base, (picks, cold, cold_ok))
        error = float(wrapped_distance(arm.model, cold, q[picks]).max()) if cold_ok else float("inf")
        return (
            Check(
                "numerical_ik_cold",
                f"numerical IK from the home at {picks.size} samples vs the path's solution",
                error,
                TOL_NUMERICAL_IK,
                "rad|m",
            ),
        )
