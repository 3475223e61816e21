"""Benchmark 1: the whole chain per sample against the Pinocchio floor, for each arm.

Chain: ``solve_arm(plan, plan.sample_uniform(dt), arm, validate=False)``: plan sampling, analytic IK (with its
reach, branch and condition checks), Pinocchio Jacobian and FK, q̇, drift, q̈, RNEA, condition numbers and the
joint-limit check, on the paper's path (815 samples).

Floor: the bare Pinocchio calls the chain needs per sample, in the tightest Python loop: ``forwardKinematics(q)``,
``computeFrameJacobian(q)``, ``computeJointJacobiansTimeVariation(q, q̇)`` + ``getFrameJacobianTimeVariation`` (the
drift) and ``rnea(q, q̇, q̈)``, over rows split into lists beforehand, results discarded.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np
import pinocchio as pin

from common import PAPER_DT, Row, paper_plan, ratio, time_interleaved
from loopkin.dynamics import rnea_torques
from loopkin.ik.analytic import solve_path
from loopkin.joint_motion import joint_motion
from loopkin.pipeline import ArmSolution, solve_arm
from loopkin.robots import ARM_NAMES, Arm, load_arm
from loopkin.trajectory import LoopTrajectory

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def chain_once(plan: LoopTrajectory, arm: Arm, dt: float = PAPER_DT) -> ArmSolution:
    """The whole chain: sample the plan every ``dt`` [s] and solve the arm without the cross-checks."""
    return solve_arm(plan, plan.sample_uniform(dt), arm, validate=False)


def floor_loop(model: pin.Model, data: pin.Data, frame: int, q: list[Any], qd: list[Any], qdd: list[Any]) -> None:
    """The bare per-sample Pinocchio calls of the chain, nothing else."""
    fk, jacobian, rnea = pin.forwardKinematics, pin.computeFrameJacobian, pin.rnea
    variation, derivative = pin.computeJointJacobiansTimeVariation, pin.getFrameJacobianTimeVariation
    lwa = _LWA
    for qi, vi, ai in zip(q, qd, qdd, strict=True):
        fk(model, data, qi)
        jacobian(model, data, qi, frame, lwa)
        variation(model, data, qi, vi)
        derivative(model, data, frame, lwa)
        rnea(model, data, qi, vi, ai)


def _floor_parts(arm: Arm, q: list[Any], qd: list[Any], qdd: list[Any]) -> dict[str, Any]:
    """One loop per Pinocchio call of the floor, for the breakdown (plus the other drift form)."""
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    zero = np.zeros(model.nv)

    def fk() -> None:
        for qi in q:
            pin.forwardKinematics(model, data, qi)

    def jacobian() -> None:
        for qi in q:
            pin.computeFrameJacobian(model, data, qi, frame, _LWA)

    def time_variation() -> None:
        for qi, vi in zip(q, qd, strict=True):
            pin.computeJointJacobiansTimeVariation(model, data, qi, vi)
            pin.getFrameJacobianTimeVariation(model, data, frame, _LWA)

    def classical() -> None:
        for qi, vi in zip(q, qd, strict=True):
            pin.forwardKinematics(model, data, qi, vi, zero)
            pin.getFrameClassicalAcceleration(model, data, frame, _LWA)

    def rnea() -> None:
        for qi, vi, ai in zip(q, qd, qdd, strict=True):
            pin.rnea(model, data, qi, vi, ai)

    return {
        "forwardKinematics": fk,
        "computeFrameJacobian": jacobian,
        "Jacobian time variation (drift)": time_variation,
        "forwardKinematics(q, v, 0) + getFrameClassicalAcceleration (drift)": classical,
        "rnea": rnea,
    }


def _stages(arm: Arm) -> dict[str, Any]:
    """The chain's stages one by one, on the inputs the chain gives them."""
    plan = paper_plan()
    samples = plan.sample_uniform(PAPER_DT)
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    q = solve_path(arm, samples.position, samples.t)
    rotation = arm.base_rotation
    velocity, acceleration = samples.velocity @ rotation, samples.acceleration @ rotation
    motion = joint_motion(model, data, frame, samples.t, q, velocity, acceleration)
    return {
        "plan sampling": lambda: plan.sample_uniform(PAPER_DT),
        "analytic IK with condition numbers (solve_path)": lambda: solve_path(arm, samples.position, samples.t),
        "Jacobian pass, q̇, drift pass, q̈ (joint_motion)": lambda: joint_motion(
            model, data, frame, samples.t, q, velocity, acceleration
        ),
        "RNEA (rnea_torques)": lambda: rnea_torques(model, data, motion.q, motion.qd, motion.qdd),
    }


def run(quick: bool) -> list[Row]:
    repeats = 9 if quick else 51
    plan = paper_plan()
    rows: list[Row] = []
    for name in ARM_NAMES:
        arm = load_arm(name)
        solution = chain_once(plan, arm)
        n = len(solution.samples)
        q, qd, qdd = list(solution.motion.q), list(solution.motion.qd), list(solution.motion.qdd)
        data = arm.model.createData()
        chain_name, floor_name = f"loopkin chain ({name})", f"Pinocchio floor ({name})"
        timings = time_interleaved(
            {
                chain_name: partial(chain_once, plan, arm),
                floor_name: partial(floor_loop, arm.model, data, arm.tool_frame_id, q, qd, qdd),
            },
            n,
            repeats,
        )
        chain, floor = timings[chain_name], timings[floor_name]
        rows.append(Row("chain", floor_name, None, floor.best_us, None, floor.median_us, n))
        rows.append(
            Row("chain", chain_name, floor_name, chain.best_us, ratio(chain.best_us, floor.best_us), chain.median_us, n)
        )
        parts = time_interleaved(_floor_parts(arm, q, qd, qdd), n, max(3, repeats // 3))
        for part, timing in parts.items():
            rows.append(Row("chain: floor parts", f"{part} ({name})", None, timing.best_us, None, timing.median_us, n))
        stages = time_interleaved(_stages(arm), n, max(3, repeats // 3))
        for stage, timing in stages.items():
            rows.append(
                Row(
                    "chain: stages",
                    f"{stage} ({name})",
                    floor_name,
                    timing.best_us,
                    ratio(timing.best_us, floor.best_us),
                    timing.median_us,
                    n,
                )
            )
    return rows
