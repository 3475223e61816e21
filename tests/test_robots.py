"""The arm registry and its URDFs: kinematics equal the paper's, inertias are physical, limits are present."""

from __future__ import annotations

import math
import runpy
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from loopkin.errors import InvalidInput, UnknownArm, UnknownFrame
from loopkin.inputs import FloatArray
from loopkin.robots import ALL_ARM_NAMES, ARM_NAMES, PAPER_LENGTHS, Arm, arm_spec, base_pose, load_arm, urdf_dir

FK = Callable[[Arm, FloatArray], FloatArray]

# FK vs the paper: both are a handful of products of unit-size numbers, so they agree to round-off, ~1e-16 m.
FK_ATOL = 1e-12  # [m]


def paper_fk(name: str, q: FloatArray) -> FloatArray:
    """Tool position (N, 3) [m] in the base frame from the paper's Eqs. (15)-(17), (21)-(23), (27)-(29)."""
    L = PAPER_LENGTHS[name]
    a, b, c = q[:, 0], q[:, 1], q[:, 2]
    if name == "anthropomorphic":
        reach = L["l2"] * np.cos(b) + L["l3"] * np.cos(b + c)
        return np.stack(
            [np.cos(a) * reach, np.sin(a) * reach, L["lambda1"] + L["l2"] * np.sin(b) + L["l3"] * np.sin(b + c)],
            axis=1,
        )
    if name == "scara":
        return np.stack(
            [
                L["l1"] * np.cos(a) + L["l2"] * np.cos(a + b),
                L["l1"] * np.sin(a) + L["l2"] * np.sin(a + b),
                L["lambda1"] + L["lambda2"] - c,
            ],
            axis=1,
        )
    return np.stack([-c, b, a + L["l2"]], axis=1)


def random_q(arm: Arm, n: int, seed: int) -> FloatArray:
    """n configurations drawn uniformly within the joint position limits."""
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower, arm.upper, size=(n, arm.nq))


def test_fk_equals_paper_equations(arm: Arm, tool_positions: FK) -> None:
    q = random_q(arm, 300, seed=1)
    np.testing.assert_allclose(tool_positions(arm, q), paper_fk(arm.name, q), rtol=0, atol=FK_ATOL)


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_fk_equals_paper_equations_hypothesis(arms: dict[str, Arm], tool_positions: FK, data: st.DataObject) -> None:
    arm = arms[data.draw(st.sampled_from(ARM_NAMES))]
    q = np.array([[data.draw(st.floats(lo, hi)) for lo, hi in zip(arm.lower, arm.upper, strict=True)]])
    np.testing.assert_allclose(tool_positions(arm, q), paper_fk(arm.name, q), rtol=0, atol=FK_ATOL)


def test_joint_names_and_tool_frame(arm: Arm) -> None:
    assert tuple(arm.model.names[1:]) == arm.joint_names == arm.spec.joint_names
    assert arm.model.nq == arm.model.nv == 3
    assert arm.model.existFrame("tool")
    assert arm.tool_frame_id == arm.model.getFrameId("tool") < arm.model.nframes
    for name, revolute in zip(arm.joint_names, arm.spec.revolute, strict=True):
        shortname = arm.model.joints[arm.model.getJointId(name)].shortname()
        assert ("Revolute" in shortname or shortname.startswith("JointModelR")) == revolute, (name, shortname)


def test_bodies_have_physical_inertia(arm: Arm) -> None:
    for j in range(1, arm.model.njoints):
        inertia = arm.model.inertias[j]
        assert inertia.mass > 0.0
        moments = np.linalg.eigvalsh(inertia.inertia)  # about the centre of mass
        assert moments.min() > 0.0  # positive definite
        # triangle inequality of principal moments; 1e-12 relative absorbs round-off
        for k in range(3):
            assert moments[k] <= moments[(k + 1) % 3] + moments[(k + 2) % 3] + 1e-12 * moments.max()


def test_masses_follow_the_stated_assumption(arms: dict[str, Arm]) -> None:
    # The forearm of the anthropomorphic arm is an aluminium tube OD 70 / ID 60 mm, l3 long, and Pinocchio merges the
    # tool flange (solid disk D 50 mm, 10 mm thick) into it; computed here by hand from the density 2700 kg/m³.
    rho = 2700.0
    tube = rho * math.pi / 4 * (0.07**2 - 0.06**2) * 0.36
    flange = rho * math.pi / 4 * 0.05**2 * 0.01
    forearm = arms["anthropomorphic"].model.inertias[3]
    assert forearm.mass == pytest.approx(tube + flange, rel=1e-12)
    # its centre of mass: tube centre at l3/2, flange centre 5 mm before the tool point
    com_x = (tube * 0.18 + flange * (0.36 - 0.005)) / (tube + flange)
    np.testing.assert_allclose(forearm.lever, [com_x, 0.0, 0.0], atol=1e-12)


def test_limits_are_present_and_hold_gravity(arm: Arm) -> None:
    model = arm.model
    assert np.all(np.isfinite(arm.lower)) and np.all(np.isfinite(arm.upper))
    assert np.all(arm.lower < arm.upper)
    assert np.all(model.velocityLimit > 0.0) and np.all(model.effortLimit > 0.0)
    # Realism: every joint holds the arm's own weight with at least a factor 2 to spare (for accelerations and
    # payload), at any configuration within the limits.
    data = model.createData()
    gravity = np.array([np.abs(pin.computeGeneralizedGravity(model, data, q)) for q in random_q(arm, 200, seed=2)])
    assert np.all(2.0 * gravity.max(axis=0) < model.effortLimit)


GENERATOR = Path(__file__).resolve().parents[1] / "tools" / "generate_urdf.py"


def test_generated_urdfs_are_up_to_date() -> None:
    generators = runpy.run_path(str(GENERATOR))["GENERATORS"]
    assert set(generators) == set(ARM_NAMES)
    for name in ARM_NAMES:
        committed = (urdf_dir() / f"{name}.urdf").read_text(encoding="utf-8")
        assert generators[name]() == committed, f"{name}.urdf is stale: run python tools/generate_urdf.py"


def test_urdf_paths_exist() -> None:
    for name in ARM_NAMES:
        path = arm_spec(name).urdf_path
        assert path.is_file() and path.parent == urdf_dir()
    assert GENERATOR.is_file()


def test_the_urdf_package_ships_no_python_module() -> None:
    """urdf/ is installed as the package loopkin.urdf (data only): a script in it would become an importable
    module loopkin.urdf.generate. The generator lives in tools/."""
    repository_urdf = Path(__file__).resolve().parents[1] / "urdf"
    assert sorted(p.name for p in repository_urdf.iterdir() if p.suffix != ".urdf") == []


def test_unknown_arm_lists_the_valid_names() -> None:
    with pytest.raises(UnknownArm) as info:
        load_arm("puma")
    assert info.value.available == ALL_ARM_NAMES
    assert "anthropomorphic" in str(info.value) and "'puma'" in str(info.value)
    with pytest.raises(UnknownArm):
        arm_spec("SCARA")


def test_missing_tool_frame_raises_unknown_frame(monkeypatch: pytest.MonkeyPatch) -> None:
    import loopkin.arms.registry as robots  # the registry calls the paper arms' parser

    xml = arm_spec("cartesian").urdf_path.read_text(encoding="utf-8")
    start, end = xml.index('  <link name="tool">'), xml.index('  <joint name="lambda1"')
    xml = xml[:start] + xml[end:]
    start = xml.index('  <joint name="tool_joint"')
    xml = xml[:start] + xml[xml.index("</joint>", start) + len("</joint>\n") :]
    model = pin.buildModelFromXML(xml)
    assert not model.existFrame("tool")
    monkeypatch.setattr(robots, "paper_models", lambda name: (model, pin.GeometryModel()))
    with pytest.raises(UnknownFrame) as info:
        load_arm("cartesian")
    assert "link3" in info.value.available


def test_base_frames_round_trip(arm: Arm) -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, size=(50, 3))
    # a rigid transform and its inverse: round-off only, ~1e-16 m
    np.testing.assert_allclose(arm.to_world(arm.to_base(points)), points, rtol=0, atol=1e-14)
    np.testing.assert_allclose(arm.to_base(arm.base_translation[None, :]), np.zeros((1, 3)), atol=1e-15)


def test_base_pose_yaw_and_gravity() -> None:
    base = base_pose([1.0, 2.0, 0.5], math.pi / 2)
    arm = load_arm("scara", base)
    # base x points along world y: world point base + (0, 1, 0) is at base-frame (1, 0, 0)
    np.testing.assert_allclose(arm.to_base([[1.0, 3.0, 0.5]]), [[1.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(arm.model.gravity.linear, [0.0, 0.0, -9.81], atol=1e-15)
    # A base tipped 90° about world x (a wall mount): world -z is base +y.
    tipped = pin.SE3(pin.utils.rotate("x", math.pi / 2), np.zeros(3))
    wall = load_arm("scara", tipped)
    np.testing.assert_allclose(wall.model.gravity.linear, [0.0, -9.81, 0.0], atol=1e-14)
    # each load_arm returns its own model: the first one's gravity is unchanged
    np.testing.assert_allclose(arm.model.gravity.linear, [0.0, 0.0, -9.81], atol=1e-15)


def test_tool_in_world_uses_the_base(tool_positions: FK) -> None:
    arm = load_arm("anthropomorphic", base_pose([0.2, -0.1, 0.5], math.pi / 3))
    q = np.array([[0.0, 0.0, 0.0]])  # arm stretched along base x at the shoulder height
    world = arm.to_world(tool_positions(arm, q))
    reach = 0.42 + 0.36
    expected = [0.2 + reach * math.cos(math.pi / 3), -0.1 + reach * math.sin(math.pi / 3), 0.5 + 0.33]
    np.testing.assert_allclose(world, [expected], rtol=0, atol=1e-15)


def test_bad_bases_are_rejected() -> None:
    with pytest.raises(InvalidInput):
        base_pose([0.0, 0.0], 0.0)
    with pytest.raises(InvalidInput):
        base_pose([0.0, 0.0, math.nan], 0.0)
    with pytest.raises(InvalidInput):
        load_arm("scara", np.eye(4))
    mirror = pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(InvalidInput):
        load_arm("scara", mirror)
