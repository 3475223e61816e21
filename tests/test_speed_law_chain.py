"""The ``fastest`` law's compiled effort split (issue 24): :class:`loopkin.speedlaw.joint_path.ChainArrays` and
:class:`~loopkin.speedlaw.joint_path.JointPathSolver` against Pinocchio's RNEA and the pipeline's own solve."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from loopkin.dynamics import rnea_torques
from loopkin.joint_motion import frame_drifts, frame_jacobians
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm
from loopkin.speedlaw.joint_path import ChainArrays, JointPathSolver, geometric_samples
from loopkin.trajectory import plan_loop

#: Relative to the largest |value| of each quantity: the kernels sum in another order than Pinocchio (measured
#: ≤ 3e-15 on the arms below).
TOL = 1e-13


def _pinocchio(model: pin.Model, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> tuple[np.ndarray, ...]:
    data = model.createData()
    zero = np.zeros(model.nv)
    g = np.array([pin.rnea(model, data, qi, zero, zero) for qi in q])
    a = np.array([pin.rnea(model, data, qi, zero, v) for qi, v in zip(q, dq, strict=True)]) - g
    b = np.array([pin.rnea(model, data, qi, v, w) for qi, v, w in zip(q, dq, ddq, strict=True)]) - g
    return a, b, g


@pytest.mark.parametrize("name", ["ur5", "anthropomorphic", "scara", "cartesian", "panda"])
@pytest.mark.parametrize("changed", [False, True])
def test_chain_efforts_match_pin_rnea(name: str, changed: bool) -> None:
    """a = RNEA(q, 0, q′) − g, b = RNEA(q, q′, q″) − g, c = g at random states, also with armature and a tilted
    gravity (``changed``), against pin.rnea call by call."""
    arm = load_arm(name)
    model = arm.model.copy()
    rng = np.random.default_rng(3)
    if changed:
        model.armature = rng.uniform(0.1, 1.0, model.nv)
        model.gravity = pin.Motion(np.array([1.5, -2.0, -9.0]), np.zeros(3))
    chain = ChainArrays.of(model, arm.tool_frame_id)
    assert chain is not None
    n = 300
    q = np.array([pin.randomConfiguration(model) for _ in range(n)])
    dq, ddq = rng.normal(size=(n, model.nv)), rng.normal(scale=5.0, size=(n, model.nv))
    for ours, theirs in zip(chain.efforts(q, dq, ddq), _pinocchio(model, q, dq, ddq), strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=TOL * np.abs(theirs).max())


@pytest.mark.parametrize("name", ["ur5", "anthropomorphic", "scara", "cartesian", "panda"])
def test_chain_jacobians_and_drifts_match_pinocchio(name: str) -> None:
    """The compiled tool Jacobian and J̇ q̇ against Pinocchio's (computeFrameJacobian, and
    computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation, LOCAL_WORLD_ALIGNED) at random states."""
    arm = load_arm(name)
    model, data = arm.model, arm.model.createData()
    chain = ChainArrays.of(model, arm.tool_frame_id)
    assert chain is not None
    rng = np.random.default_rng(5)
    n = 300
    q = np.array([pin.randomConfiguration(model) for _ in range(n)])
    dq = rng.normal(size=(n, model.nv))
    for ours, theirs in (
        (chain.jacobians(q), frame_jacobians(model, data, arm.tool_frame_id, q)),
        (chain.drifts(q, dq), frame_drifts(model, data, arm.tool_frame_id, q, dq)),
    ):
        np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=TOL * max(np.abs(theirs).max(), 1.0))


def test_chain_refuses_other_joints() -> None:
    """A model with a joint of another type (a free flyer, spherical joints) gets no arrays: pin.rnea is used."""
    assert ChainArrays.of(pin.buildSampleModelHumanoidRandom(), 0) is None
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    assert ChainArrays.of(model, 0) is None


@pytest.mark.parametrize("name", ["ur5", "scara", "anthropomorphic", "cartesian"])
def test_solver_matches_solve_arm(name: str) -> None:
    """The solver's q is solve_arm's bit for bit (the same IK); q′, q″ (compiled Jacobians and J̇ q̇: the UR5's task
    Jacobian, the paper arms' 3×3 position Jacobian) and a, b, c (compiled RNEA) equal solve_arm's and the three
    RNEA batches of before to round-off (TOL); the solver without its arrays (Pinocchio throughout) gives all of
    them exactly."""
    plan = plan_loop([0.5, 0.5, 1.0], [0.54, 0.53, 1.0], [0.54, 0.5, 1.0], vmax=0.25, delta=0.02)
    arm = load_arm(name)
    starts = plan.path.starts
    s = np.linspace(0.0, plan.length, 500)
    piece = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(plan.path.pieces) - 1)
    rates = np.zeros((4, s.size))
    rates[1] = 1.0
    samples = geometric_samples(plan, piece, s, rates, with_jerk=False)
    m = solve_arm(plan, samples, arm, validate=False, enforce_limits=False).motion
    data = arm.model.createData()
    zero = np.zeros(m.qd.shape)
    g = rnea_torques(arm.model, data, m.q, zero, zero)
    a = rnea_torques(arm.model, data, m.q, zero, m.qd) - g
    b = rnea_torques(arm.model, data, m.q, m.qd, m.qdd) - g
    solver = JointPathSolver(plan, arm)
    assert solver.chain is not None and (solver.generic or solver.paper)
    jp = solver(piece, s)
    np.testing.assert_array_equal(jp.q, m.q)
    for ours, theirs in ((jp.dq, m.qd), (jp.ddq, m.qdd), (jp.a, a), (jp.b, b), (jp.c, g)):
        np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=TOL * np.abs(theirs).max())
    solver.chain = None
    plain = solver(piece, s)
    for ours, theirs in (
        (plain.q, m.q),
        (plain.dq, m.qd),
        (plain.ddq, m.qdd),
        (plain.a, a),
        (plain.b, b),
        (plain.c, g),
    ):
        np.testing.assert_array_equal(ours, theirs)
