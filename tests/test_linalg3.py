"""Batched closed-form 3×3 algebra against numpy's LAPACK routines, and the fast Pinocchio passes against the plain
ones they replace."""

import numpy as np
import pinocchio as pin
import pytest

from loopkin.dynamics import PARALLEL_MIN_SAMPLES, rnea_torques
from loopkin.joint_motion import drift_accelerations, position_jacobians
from loopkin.linalg3 import apply3, condition_numbers, inverse3

rng = np.random.default_rng(7)


def entry_major(J):
    return np.ascontiguousarray(J.transpose(1, 2, 0))


def test_inverse_and_apply_match_numpy():
    J = rng.normal(size=(500, 3, 3))
    x = rng.normal(size=(500, 3))
    ours = apply3(inverse3(entry_major(J)), x)
    # Random Gaussian 3×3 have condition numbers up to ~1e4 here: the solve is accurate to cond · eps.
    np.testing.assert_allclose(ours, np.linalg.solve(J, x[:, :, None])[:, :, 0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("spread", [1.0, 1e-3, 1e-6])
def test_condition_numbers_match_the_svd(spread):
    """Random matrices with singular values (1, s, s²·u): well and badly conditioned."""
    U, _ = np.linalg.qr(rng.normal(size=(300, 3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(300, 3, 3)))
    sigma = np.stack([np.ones(300), spread * rng.uniform(0.2, 1, 300), spread**2 * rng.uniform(0.2, 1, 300)], axis=1)
    J = U @ (sigma[:, :, None] * V)
    s = np.linalg.svd(J, compute_uv=False)
    # Closed form where |det J| is well above its round-off, the SVD elsewhere: ≤ 1e-7 relative (docstring), 1e-6 here.
    np.testing.assert_allclose(condition_numbers(J), s[:, 0] / s[:, -1], rtol=1e-6)


def test_condition_numbers_of_special_matrices():
    eye = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
    np.testing.assert_allclose(condition_numbers(eye), 1.0, rtol=1e-12)
    singular = np.array([[[1.0, 0, 0], [0, 1, 0], [0, 0, 0]]])
    assert np.isinf(condition_numbers(singular)[0])
    # Rank one with round-off: cofactors and det are both ~eps, their ratio meaningless; must still read singular.
    u, v = rng.normal(size=3), rng.normal(size=3)
    rank_one = (np.outer(u, v) + 1e-17 * rng.normal(size=(3, 3)))[None]
    assert condition_numbers(rank_one)[0] > 1e12
    assert np.isnan(condition_numbers(np.full((1, 3, 3), np.nan))[0])
    equal_top = np.diag([2.0, 2.0, 0.5])[None]  # a double largest singular value: the cubic's hard case
    assert condition_numbers(equal_top)[0] == pytest.approx(4.0, rel=1e-7)


def test_fast_passes_equal_the_plain_pinocchio_calls(arms, paper_samples):
    arm = arms["anthropomorphic"]
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    q = np.column_stack([np.linspace(-0.5, 0.5, 200), np.linspace(0.1, 1.0, 200), np.linspace(0.3, 2.0, 200)])
    qd = rng.normal(size=(200, 3))
    qdd = rng.normal(size=(200, 3))
    jac = position_jacobians(model, data, frame, q)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    plain_jac = np.array([pin.computeFrameJacobian(model, data, qi, frame, lwa)[:3] for qi in q])
    np.testing.assert_allclose(jac, plain_jac, atol=1e-15)
    classical = []
    for qi, vi in zip(q, qd, strict=True):
        pin.forwardKinematics(model, data, qi, vi, np.zeros(3))
        classical.append(pin.getFrameClassicalAcceleration(model, data, frame, lwa).linear.copy())
    # Two Pinocchio routes to J̇ q̇ (time variation of the Jacobian, classical acceleration): agree to round-off.
    np.testing.assert_allclose(drift_accelerations(model, data, frame, q, qd), classical, atol=1e-13)
    assert len(q) >= PARALLEL_MIN_SAMPLES
    loop = np.array([pin.rnea(model, data, qi, vi, ai) for qi, vi, ai in zip(q, qd, qdd, strict=True)])
    np.testing.assert_array_equal(rnea_torques(model, data, q, qd, qdd), loop)  # same algorithm, bit for bit
    np.testing.assert_array_equal(rnea_torques(model, data, q, qd, qdd, num_threads=0), loop)


def test_chunked_pinocchio_loops_match_one_chunk(arms, monkeypatch):
    """The per-sample loops copy Pinocchio's results out chunk by chunk: chunk edges must not shift a sample."""
    import loopkin.joint_motion as jm

    arm = arms["scara"]
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    q = np.column_stack([np.linspace(0.2, 0.9, 50), np.linspace(-1.7, -1.2, 50), np.linspace(0.0, 0.3, 50)])
    qd = rng.normal(size=(50, 3))
    whole = jm.position_jacobians(model, data, frame, q), jm.drift_accelerations(model, data, frame, q, qd)
    monkeypatch.setattr(jm, "CHUNK", 7)  # 50 = 7 · 7 + 1: a short last chunk
    chunked = jm.position_jacobians(model, data, frame, q), jm.drift_accelerations(model, data, frame, q, qd)
    for a, b in zip(whole, chunked, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", ["anthropomorphic", "scara", "cartesian"])
def test_joint_motion_is_the_plain_composition_bit_for_bit(arms, name, monkeypatch):
    """joint_motion's own loops (one frameJacobianTimeVariation call per sample, the drift's three linear rows
    only) give exactly the numbers of J from position_jacobians, J̇ q̇ from drift_accelerations
    (computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation, six rows then sliced) and the batched
    closed-form 3×3 solves: equality to the bit, also in chunks."""
    import loopkin.joint_motion as jm

    arm = arms[name]
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    n = 300
    q = arm.lower + (arm.upper - arm.lower) * rng.uniform(0.1, 0.9, size=(n, 3))
    q[::7] = np.round(q[::7], 1)  # some round configurations: exact zeros in J and J̇
    velocity, acceleration = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    velocity[::5, 1] = -0.0
    t = np.arange(n) * 1e-3
    inverse = inverse3(np.ascontiguousarray(jm.position_jacobians(model, data, frame, q).transpose(1, 2, 0)))
    qd = apply3(inverse, velocity)
    qdd = apply3(inverse, acceleration - jm.drift_accelerations(model, data, frame, q, qd))
    for chunk in (jm.CHUNK, 7):
        monkeypatch.setattr(jm, "CHUNK", chunk)
        motion = jm.joint_motion(model, data, frame, t, q, velocity, acceleration)
        assert motion.qd.tobytes() == qd.tobytes() and motion.qdd.tobytes() == qdd.tobytes()
