"""Hand a solved motion to a controller: a rosbag2 (MCAP) for ROS 2, a URScript program for UR arms, the solve CSV
at a controller rate.

Every format that needs another sample rate is **resampled exactly**: the plan is sampled again at the target
period (:meth:`~loopkin.trajectory.LoopTrajectory.sample_uniform`) and the arm is solved again on those samples
(IK, q̇, q̈, τ), never interpolated from the planning samples. The modules that need an optional dependency
(``rosbags`` for :mod:`loopkin.output.export.rosbag`) import it when called.
"""

from __future__ import annotations

from collections.abc import Callable

import pinocchio as pin

from loopkin.budget import Budget, current
from loopkin.inputs import as_positive
from loopkin.paths.plan import Plan
from loopkin.pipeline import ArmSolution
from loopkin.trajectory import CartesianSamples

#: The export formats, in the order ``loopkin export --format`` lists them.
FORMATS = ("rosbag", "urscript", "csv")

#: Solves the arm on a set of plan samples (the same arm, branch and IK options as the planning solve).
Solver = Callable[[CartesianSamples], ArmSolution]


def same_solver(plan: Plan, solution: ArmSolution) -> Solver:
    """A :data:`Solver` that solves ``solution``'s arm on other samples of ``plan`` as ``solution`` was solved: the
    same branch, IK solver and tool task (mode and target orientation), without the cross-checks (the planning
    solve ran them) but with the limit check."""
    from loopkin.ik.tasks import Orientation
    from loopkin.pipeline import solve_arm

    arm, task = solution.arm, solution.task
    if task is None:  # the paper's arms: position only, their closed form

        def solve(samples: CartesianSamples) -> ArmSolution:
            return solve_arm(plan, samples, arm, solution.branch, validate=False)

        return solve
    orientation = Orientation(task.mode, arm.base_rotation @ task.rotation)  # world_R_tool, as solve_arm takes it

    def solve_task(samples: CartesianSamples) -> ArmSolution:
        return solve_arm(plan, samples, arm, solution.branch, validate=False, ik=solution.ik, orientation=orientation)

    return solve_task


def resample(
    plan: Plan, solve: Solver, period: float, *, joints: int | None = None, budget: Budget | None = None
) -> ArmSolution:
    """The arm solved at ``plan.times(period)``: 0, T, 2T, … and the end time t_e (the last step may be shorter
    than ``period`` [s]). Exact: the plan is sampled at those times and solved, nothing is interpolated. With
    ``joints`` (the arm's) the samples are first checked against the memory ``budget``
    (:meth:`loopkin.budget.Budget.check_rate`)."""
    period = as_positive("rate", period, "s")
    if joints is not None:
        current(budget).check_rate(plan.duration, 1.0 / period, [joints])
    return solve(plan.sample_uniform(period))


def root_link(model: pin.Model) -> str:
    """The URDF's root link: the frame the model's world (the arm's base frame) is, and the root of the TF tree
    ``robot_state_publisher`` publishes for the same URDF."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == 0:
            return str(frame.name)
    return "universe"
