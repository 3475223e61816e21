"""Hand a solved motion to a controller: a rosbag2 (MCAP) for ROS 2, a URScript program for UR arms, the solve CSV
at a controller rate.

Every format that needs another sample rate is **resampled exactly**: the plan is sampled again at the target
period (:meth:`~loopkin.trajectory.LoopTrajectory.sample_uniform`) and the arm is solved again on those samples
(IK, q̇, q̈, τ), never interpolated from the planning samples. The modules that need an optional dependency
(``rosbags`` for :mod:`loopkin.output.export.rosbag`) import it when called.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, as_positive
from loopkin.pipeline import ArmSolution
from loopkin.trajectory import CartesianSamples

#: The export formats, in the order ``loopkin export --format`` lists them.
FORMATS = ("rosbag", "urscript", "csv")

#: Solves the arm on a set of plan samples (the same arm, branch and IK options as the planning solve).
Solver = Callable[[CartesianSamples], ArmSolution]


def resample(plan: Any, solve: Solver, period: float) -> ArmSolution:
    """The arm solved at ``plan.times(period)``: 0, T, 2T, … and the end time t_e (the last step may be shorter
    than ``period`` [s]). Exact: the plan is sampled at those times and solved, nothing is interpolated."""
    period = as_positive("rate", period, "s")
    return solve(plan.sample_uniform(period))


def joint_positions(model: pin.Model, q: FloatArray) -> FloatArray:
    """(N, nv) one position per joint [rad or m] from configurations ``q`` (N, nq): one-DoF joints as they are,
    unbounded revolute joints (stored as cos θ, sin θ) as θ = atan2(sin, cos) ∈ (-π, π]. Other joints (free
    flyers, spherical) have no single position a controller takes: :class:`InvalidInput`."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.empty((q.shape[0], model.nv))
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == joint.nv == 1:
            out[:, joint.idx_v] = q[:, joint.idx_q]
        elif joint.nq == 2 and joint.nv == 1:
            out[:, joint.idx_v] = np.arctan2(q[:, joint.idx_q + 1], q[:, joint.idx_q])
        else:
            raise InvalidInput("arm", f"joint {model.names[j]} ({joint.shortname()}) has nq={joint.nq}, "
                               f"nv={joint.nv}", "one-DoF joints (revolute, prismatic, continuous)")  # fmt: skip
    return out


def root_link(model: pin.Model) -> str:
    """The URDF's root link: the frame the model's world (the arm's base frame) is, and the root of the TF tree
    ``robot_state_publisher`` publishes for the same URDF."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == 0:
            return str(frame.name)
    return "universe"
