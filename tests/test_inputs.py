"""The boundary checks (loopkin.inputs) and the entry points that share them: every malformed input is an
InvalidInput (a LoopkinError) naming the parameter, never a ValueError/TypeError from numpy or a silent conversion."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from loopkin import LoopkinError, plan_loop
from loopkin.errors import InvalidInput
from loopkin.ik.analytic import ik_branches, solve_path
from loopkin.ik.numerical import IKPathResult, solve_dls, solve_dls_path
from loopkin.joint_motion import JointTrajectory, joint_motion
from loopkin.robots import Arm, base_pose, load_arm
from paper_corner import CORNER, DELTA, VMAX

#: Points that are not three finite real coordinates in range, each with the word the message must contain.
BAD_POINTS: list[tuple[Any, str]] = [
    ((0.5 + 1j, 0.5, 1.0), "complex"),
    ((True, False, True), "boolean"),
    (("a", "b", "c"), "text"),
    ((object(), 0.0, 0.0), "numeric"),
    ("0.5,0.5,1", "text"),
    ((0.5, 0.5), "shape"),
    ((0.5, float("nan"), 1.0), "finite"),
    ((2e6, 0.0, 0.0), "range"),
]


@pytest.fixture(scope="module")
def plan():
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


@pytest.mark.parametrize(("value", "word"), BAD_POINTS)
def test_every_point_entry_refuses_the_same_inputs(arms: dict[str, Arm], value: Any, word: str) -> None:
    """The five places that take points (plan, analytic IK, numerical IK, base pose, replay) share one check."""
    from loopkin.output.replay import ReplayArm

    arm = arms["scara"]
    many = [value, value] if word != "shape" else [[0.5, 0.5], [0.5, 0.5]]
    entries: list[tuple[str, Callable[[], object]]] = [
        ("B", lambda: plan_loop(value, CORNER[1], CORNER[2], vmax=VMAX, delta=DELTA)),
        ("points", lambda: ik_branches(arm, many)),
        ("points", lambda: solve_path(arm, many, [0.0, 1.0])),
        ("points", lambda: solve_dls_path(arm, many, arm.spec.neutral)),
        ("target", lambda: solve_dls(arm.model, arm.model.createData(), arm.tool_frame_id, value, arm.spec.neutral)),
        ("base", lambda: base_pose(value)),
        ("path", lambda: ReplayArm("x", arm.model, arm.visual_model, arm.base, np.zeros((2, 3)), many, {}, 0)),
        (
            "markers[B]",
            lambda: ReplayArm(
                "x", arm.model, arm.visual_model, arm.base, np.zeros((2, 3)), np.zeros((2, 3)), {"B": value}, 0
            ),
        ),
    ]
    for parameter, call in entries:
        with pytest.raises(InvalidInput) as info:
            call()
        assert parameter in str(info.value.parameter), (parameter, info.value)
        assert word in str(info.value), (parameter, str(info.value))


@pytest.mark.parametrize("t", [["a"], [object()], [0.1 + 0j], [True], [[0.1, 0.2]], "0.1"])
def test_sample_times_must_be_real_numbers(plan, t: Any) -> None:
    with pytest.raises(InvalidInput) as info:
        plan.sample(t)
    assert info.value.parameter == "t"


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"vmax": True, "delta": DELTA}, "vmax"),
        ({"vmax": VMAX + 0j, "delta": DELTA}, "vmax"),
        ({"vmax": str(VMAX), "delta": DELTA}, "vmax"),
        ({"vmax": np.array([VMAX]), "delta": DELTA}, "vmax"),
        ({"vmax": VMAX, "delta": True}, "delta"),
        ({"vmax": VMAX, "radius": 1j}, "radius"),
    ],
)
def test_plan_numbers_must_be_real(kwargs: dict[str, Any], parameter: str) -> None:
    with pytest.raises(InvalidInput) as info:
        plan_loop(*CORNER, **kwargs)
    assert info.value.parameter == parameter


def test_dt_must_be_a_real_number(plan) -> None:
    for dt in (True, "0.001", 1e-3j):
        with pytest.raises(InvalidInput) as info:
            plan.times(dt)
        assert info.value.parameter == "dt"


def test_base_yaw_is_checked() -> None:
    for yaw in (float("inf"), True, 1e9, 0.5j):
        with pytest.raises(InvalidInput) as info:
            base_pose((0.0, 0.0, 0.0), yaw)
        assert info.value.parameter == "base"
    np.testing.assert_allclose(base_pose((1.0, 2.0, 3.0), 0.5).translation, [1, 2, 3], atol=0)


def test_shape_checks_of_the_stage_dataclasses_are_loopkin_errors(plan) -> None:
    """errors.py promises a LoopkinError for every expected failure: the dataclasses' shape checks keep it."""
    samples = plan.sample_uniform(0.01)
    with pytest.raises(InvalidInput, match=r"CartesianSamples\.position"):
        dataclasses.replace(samples, position=samples.position[:, :2])
    with pytest.raises(InvalidInput, match=r"CornerGeometry\.T"):
        dataclasses.replace(plan.geometry, T=np.eye(3))
    t = samples.t
    with pytest.raises(InvalidInput, match=r"JointTrajectory\.qdd"):
        JointTrajectory(t=t, q=np.zeros((t.size, 3)), qd=np.zeros((t.size, 3)), qdd=np.zeros((t.size, 2)))
    with pytest.raises(InvalidInput, match=r"IKPathResult\.error"):
        IKPathResult(q=np.zeros((3, 3)), success=np.ones(3, bool), iterations=np.ones(3, np.int64), error=np.ones(2))
    limits = load_arm("scara").limits
    with pytest.raises(InvalidInput, match=r"JointLimits\.effort"):
        dataclasses.replace(limits, effort=np.ones(2))


def test_joint_motion_checks_shapes_and_returns_only_the_motion(arms: dict[str, Arm], plan) -> None:
    arm = arms["cartesian"]
    samples = plan.sample_uniform(0.01)
    q = solve_path(arm, samples.position, samples.t)
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    v, a = samples.velocity @ arm.base_rotation, samples.acceleration @ arm.base_rotation
    motion = joint_motion(model, data, frame, samples.t, q, v, a)
    assert isinstance(motion, JointTrajectory)  # no (motion, jacobians) pair: the Jacobians were never used
    with pytest.raises(LoopkinError) as info:
        joint_motion(model, data, frame, samples.t, q, v[:-1], a)
    assert info.value.parameter == "velocity"
    six = pin.buildSampleModelManipulator()
    with pytest.raises(InvalidInput) as info:
        joint_motion(six, six.createData(), 1, samples.t, np.zeros((len(q), six.nq)), v, a)
    assert info.value.parameter == "model"


def test_arm_has_no_unused_collision_model(arms: dict[str, Arm]) -> None:
    """The collision geometry was parsed for every arm and read by nothing; it is gone."""
    assert "collision_model" not in {f.name for f in dataclasses.fields(arms["scara"])}
