"""JointLimits: read from the URDF model, and the first violation found in sample order."""

from __future__ import annotations

import numpy as np

from loopkin.limits import JointLimits
from loopkin.robots import load_arm


def test_from_model_reads_the_urdf_limits() -> None:
    arm = load_arm("scara")
    limits = arm.limits
    assert limits.names == arm.joint_names
    np.testing.assert_array_equal(limits.lower, arm.model.lowerPositionLimit)
    np.testing.assert_array_equal(limits.upper, arm.model.upperPositionLimit)
    np.testing.assert_array_equal(limits.velocity, arm.model.velocityLimit)
    np.testing.assert_array_equal(limits.effort, arm.model.effortLimit)
    assert np.all(np.isinf(limits.acceleration)) and np.all(np.isinf(limits.jerk))


def _limits() -> JointLimits:
    one = np.ones(2)
    return JointLimits(("a", "b"), -one, one, 2 * one, np.full(2, np.inf), np.full(2, np.inf), 3 * one)


def test_first_violation_is_the_first_sample_of_the_first_quantity() -> None:
    t = np.array([0.0, 0.1, 0.2])
    q = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, -1.5]])
    qd = np.array([[0.0, 0.0], [0.0, 2.5], [0.0, 0.0]])
    v = _limits().first_violation(t, {"position": q, "velocity": qd})
    assert v is not None
    assert (v.joint, v.quantity, v.sample, v.t, v.value, v.limit) == ("b", "position", 2, 0.2, -1.5, -1.0)
    v = _limits().first_violation(t, {"velocity": qd})
    assert v is not None and (v.joint, v.quantity, v.sample, v.limit) == ("b", "velocity", 1, 2.0)
    assert _limits().first_violation(t, {"effort": np.zeros((3, 2))}) is None
