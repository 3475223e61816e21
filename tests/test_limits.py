"""JointLimits: read from the URDF model, the first violation found in sample order, and the limits files
(shipped per arm, a user's file merged over them, bad files refused with one line)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from loopkin.errors import InvalidInput
from loopkin.limits import JointLimits, parse_limits, shipped_limits
from loopkin.robots import ARM_NAMES, load_arm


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


@pytest.mark.parametrize("name", ARM_NAMES)
def test_every_arm_ships_a_limits_file_naming_its_joints_with_sources(name: str) -> None:
    table = shipped_limits(name)
    assert table is not None and set(table.joints) == set(load_arm(name).joint_names)
    assert {"acceleration", "jerk"} <= set(table.sources)
    limits = load_arm(name).limits
    assert "limit_files" not in limits.sources["velocity"]  # the paper arms' files give no velocity
    assert np.all(np.isinf(limits.acceleration)) and np.all(np.isinf(limits.jerk))  # stated: none assumed


def test_a_user_file_replaces_what_it_gives_and_keeps_the_rest(tmp_path) -> None:
    path = tmp_path / "scara.toml"
    path.write_text(
        'source = "test"\n[sources]\njerk = "my datasheet"\n'
        "[joints.theta1]\nacceleration = 20.0\njerk = 400\n[joints.lambda3]\nupper = 0.2\n"
    )
    arm = load_arm("scara", limits=path)
    limits, urdf = arm.limits, load_arm("scara").limits
    assert limits.acceleration[0] == 20.0 and limits.jerk[0] == 400.0 and math.isinf(limits.jerk[1])
    assert limits.upper[2] == 0.2 and limits.lower[2] == urdf.lower[2]
    np.testing.assert_array_equal(limits.velocity, urdf.velocity)
    assert limits.sources["jerk"] == "my datasheet" and limits.sources["acceleration"] == str(path)
    assert limits.sources["velocity"] == "URDF"


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[joints.theta9]\nvelocity = 1.0\n", "theta9"),
        ("[joints.theta1]\nvelocity = -1.0\n", "a bound > 0"),
        ("[joints.theta1]\nspeed = 1.0\n", "unknown key"),
        ('[joints.theta1]\nvelocity = "fast"\n', "a number"),
        ("[joints.theta1\n", "not valid TOML"),
        ("[joints.lambda3]\nlower = 0.3\nupper = 0.1\n", "lower < upper"),
        ("colour = 1\n", "unknown top-level"),
    ],
)
def test_bad_limits_files_are_one_line_errors_naming_the_problem(tmp_path, text: str, fragment: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidInput) as error:
        load_arm("scara", limits=path)
    assert error.value.parameter == "limits" and fragment in str(error.value) and "\n" not in str(error.value)


def test_a_missing_limits_file_is_an_input_error(tmp_path) -> None:
    with pytest.raises(InvalidInput, match="cannot read"):
        load_arm("scara", limits=tmp_path / "none.toml")
    assert parse_limits("", "empty").joints == {}


def test_every_registered_arm_ships_a_limits_file_for_exactly_its_joints() -> None:
    from loopkin.arms.registry import ALL_ARM_NAMES, arm_spec

    for name in ALL_ARM_NAMES:
        table = shipped_limits(name)
        assert table is not None and set(table.joints) == set(arm_spec(name).joint_names), name
        assert table.sources.get("acceleration") and table.sources.get("jerk"), name


def test_panda_limits_are_frankas_table() -> None:
    """Franka Control Interface documentation, limits for Panda; the URDF's position, velocity and effort limits
    equal the same table (as the limits file states), acceleration and jerk come from the file."""
    limits = load_arm("panda").limits
    np.testing.assert_array_equal(limits.acceleration, [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
    np.testing.assert_array_equal(limits.jerk, [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
    np.testing.assert_allclose(limits.velocity, [2.175] * 4 + [2.61] * 3, rtol=1e-12)
    np.testing.assert_allclose(limits.effort, [87.0] * 4 + [12.0] * 3, rtol=1e-12)
    np.testing.assert_allclose(limits.upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973], atol=1e-4)
    np.testing.assert_allclose(limits.lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973], atol=1e-4)
    assert "Franka" in limits.sources["jerk"]
