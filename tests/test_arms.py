"""Every arm beyond the paper's: example-robot-data entries, your own URDF, tool tasks, redundancy, all checks.

Each example-robot-data model is parsed once per session (fixture ``erd_arms``); solves are shared per module.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from loopkin.arms.base import PAPER_CENTRE, PAPER_HEADING
from loopkin.arms.erd import ERD_ARM_NAMES
from loopkin.arms.urdf import UnknownJoint, load_urdf_arm, parse_locks
from loopkin.errors import InvalidInput, JointLimitExceeded, UnknownFrame
from loopkin.ik.registry import path_ik
from loopkin.ik.tasks import Orientation, corner_orientation
from loopkin.pipeline import ArmSolution, solve_arm, stage_checks
from loopkin.robots import Arm, load_arm
from loopkin.trajectory import LoopTrajectory, plan_loop
from paper_corner import CORNER, DELTA, VMAX
from urdf_maker import write

#: A corner tilted out of the horizontal (its plane's normal is 26° off vertical), same size as the paper's.
TILTED = ((0.5, 0.5, 1.0), (0.54, 0.53, 1.02), (0.54, 0.5, 1.035))


@pytest.fixture(scope="session")
def erd_arms() -> dict[str, Arm]:
    """Every example-robot-data arm on its default base, loaded once (read-only)."""
    return {name: load_arm(name) for name in ERD_ARM_NAMES}


@pytest.fixture(scope="session")
def urdf_arm(tmp_path_factory: pytest.TempPathFactory) -> Arm:
    """The 6R test arm of ``urdf_maker`` from a URDF written in the test."""
    return load_urdf_arm(write(tmp_path_factory.mktemp("urdf")), "tool")


def _plan(corner: tuple[tuple[float, ...], ...]) -> LoopTrajectory:
    return plan_loop(*corner, vmax=VMAX, delta=DELTA)


@pytest.fixture(scope="session")
def solutions(erd_arms: dict[str, Arm], urdf_arm: Arm) -> dict[tuple[str, str, str], ArmSolution]:
    """(arm, corner, ik) → solution with every check, for the arms the issue names, on both corners."""
    out = {}
    arms = {"ur5": erd_arms["ur5"], "panda": erd_arms["panda"], "xarm7": erd_arms["xarm7"], "urdf": urdf_arm}
    for corner_name, corner in (("paper", CORNER), ("tilted", TILTED)):
        plan = _plan(corner)
        samples = plan.sample_uniform(0.001)
        for name, arm in arms.items():
            # The Panda's published acceleration and jerk limits (limit_files/panda.toml) refuse the loop at any
            # speed (its acceleration jumps at T1, T2): these tests look at the kinematics, test_feasibility at that.
            out[name, corner_name, "default"] = solve_arm(plan, samples, arm, enforce_limits=name != "panda")
        out["ur5", corner_name, "numerical"] = solve_arm(plan, samples, arms["ur5"], ik="numerical")
    return out


def test_erd_models_as_stated(erd_arms: dict[str, Arm]) -> None:
    dims = {name: (arm.model.nq, arm.model.nv) for name, arm in erd_arms.items()}
    assert dims == {
        "ur3": (6, 6),
        "ur5": (6, 6),
        "ur10": (6, 6),
        "panda": (7, 7),
        "xarm7": (7, 7),
        "kinova": (9, 6),
        "z1": (6, 6),
    }
    panda = erd_arms["panda"]
    assert dict(panda.spec.locked) == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert panda.model.frames[panda.tool_frame_id].name == "panda_hand_tcp"
    assert "jointGripper" not in erd_arms["z1"].joint_names
    assert erd_arms["xarm7"].model.frames[erd_arms["xarm7"].tool_frame_id].name == "link_eef"


def test_ur3_is_the_ur3(erd_arms: dict[str, Arm]) -> None:
    """example-robot-data 5.0.0's load("ur3") gives the UR5: loopkin's ur3 must be the UR3 (d1 = 0.1519 m,
    upper arm 0.24365 m; the UR5 has 0.089159 m and 0.425 m)."""
    ur3, ur5 = erd_arms["ur3"], erd_arms["ur5"]
    assert ur3.spec.urdf_path.name == "ur3_robot.urdf"
    assert ur3.model.jointPlacements[1].translation[2] == pytest.approx(0.1519, abs=1e-12)
    assert ur3.model.jointPlacements[3].translation[2] == pytest.approx(0.24365, abs=1e-12)
    assert ur5.model.jointPlacements[1].translation[2] == pytest.approx(0.089159, abs=1e-12)


def test_default_bases_put_the_home_tool_at_the_corner(erd_arms: dict[str, Arm], urdf_arm: Arm) -> None:
    """The home pose puts the tool at the corner's centre (1e-12 m: one FK) with x along B→M (1e-9 rad)."""
    for arm in [*erd_arms.values(), urdf_arm]:
        data = arm.model.createData()
        pin.framesForwardKinematics(arm.model, data, np.array(arm.spec.neutral))
        tool = data.oMf[arm.tool_frame_id]
        np.testing.assert_allclose(arm.to_world(tool.translation[None])[0], PAPER_CENTRE, atol=1e-12)
        x = arm.base_rotation @ tool.rotation[:, 0]
        assert np.arctan2(x[1], x[0]) == pytest.approx(PAPER_HEADING, abs=1e-9)


@pytest.mark.parametrize("name", ["ur5", "panda", "xarm7", "urdf"])
@pytest.mark.parametrize("corner", ["paper", "tilted"])
def test_every_check_passes(solutions: dict[tuple[str, str, str], ArmSolution], name: str, corner: str) -> None:
    """FK position and orientation, numerical IK (vs analytic branches on the UR5), tool velocity/acceleration
    (linear and angular), finite differences of q̇ and q̈, RNEA vs gravity and CRBA, power balance; tolerances
    are those of loopkin.crosschecks, printed by each check."""
    sol = solutions[name, corner, "default"]
    names = {c.name for c in sol.checks}
    assert {
        "fk_position",
        "fk_orientation",
        "fd_qd",
        "fd_qdd",
        "rnea_crba",
        "power_balance",
        "numerical_ik_cold",
    } <= names
    failed = [(c.name, c.max_error, c.tolerance) for c in sol.checks if not c.passed]
    assert failed == []
    assert sol.orientation_mode == "fixed"
    assert sol.ik == ("analytic" if name == "ur5" else "numerical")


@pytest.mark.parametrize("corner", ["paper", "tilted"])
def test_ur5_analytic_and_numerical_agree(solutions: dict[tuple[str, str, str], ArmSolution], corner: str) -> None:
    """The issue's bound: --ik analytic and --ik numerical give the same q to 1e-9 rad, and both pass every check."""
    a, n = solutions["ur5", corner, "default"], solutions["ur5", corner, "numerical"]
    assert a.ik == "analytic" and n.ik == "numerical"
    assert np.abs(a.motion.q - n.motion.q).max() <= 1e-9
    assert n.passed


@pytest.mark.parametrize("corner", ["paper", "tilted"])
def test_tool_holds_the_default_orientation(solutions: dict[tuple[str, str, str], ArmSolution], corner: str) -> None:
    """Tool z along -n̂ (plane normal, upward), x along B→M, in the world frame, to 1e-9 rad along the path."""
    sol = solutions["panda", corner, "default"]
    B, M, E = (np.array(p) for p in (CORNER if corner == "paper" else TILTED))
    n = np.cross(M - B, E - M)
    n /= np.linalg.norm(n) * np.sign(n[2])
    target = corner_orientation(B, M, E, sol.arm.base_translation)
    np.testing.assert_allclose(target[:, 2], -n, atol=1e-15)
    for r in sol.tool_rotation_world[::50]:
        assert np.linalg.norm(pin.log3(target.T @ pin.exp3(r))) <= 1e-9


def test_redundant_joints_held_at_home(solutions: dict[tuple[str, str, str], ArmSolution]) -> None:
    """The redundancy rule: the Panda and xArm7 hold their upper-arm roll (joint 3) at the home value exactly."""
    for name, joint in (("panda", "panda_joint3"), ("xarm7", "joint3")):
        sol = solutions[name, "tilted", "default"]
        j = sol.arm.joint_names.index(joint)
        assert sol.task is not None and sol.task.held == (j,)
        assert np.all(sol.motion.q[:, j] == sol.arm.spec.neutral[j])
        assert np.all(sol.motion.qd[:, j] == 0.0) and np.all(sol.motion.qdd[:, j] == 0.0)


def test_q_is_a_function_of_the_path_not_of_dt(erd_arms: dict[str, Arm]) -> None:
    """Panda on the tilted corner at dt = 1 ms and 0.5 ms: the same q, q̇, q̈ at the common times (1e-9 rad: two
    IK solves each within 1e-10 m of the same pose; q̇, q̈ 1e-7 relative through the same linear solves)."""
    plan = _plan(TILTED)
    coarse = solve_arm(plan, plan.sample_uniform(0.001), erd_arms["panda"], validate=False, enforce_limits=False)
    fine = solve_arm(plan, plan.sample_uniform(0.0005), erd_arms["panda"], validate=False, enforce_limits=False)
    k = np.searchsorted(fine.motion.t, coarse.motion.t - 1e-12)
    ok = k < len(fine.motion.t)
    k, c = k[ok], np.flatnonzero(ok)
    assert np.abs(fine.motion.t[k] - coarse.motion.t[c]).max() <= 1e-12 and len(c) >= len(coarse.motion.t) - 1
    np.testing.assert_allclose(fine.motion.q[k], coarse.motion.q[c], atol=1e-9)
    np.testing.assert_allclose(fine.motion.qd[k], coarse.motion.qd[c], atol=1e-7 * np.abs(coarse.motion.qd).max())


@pytest.mark.parametrize(("name", "mode"), [("ur5", "fixed"), ("ur5", "axis"), ("panda", "fixed"), ("xarm7", "axis")])
def test_task_joint_motion_is_the_plain_composition(erd_arms: dict[str, Arm], name: str, mode: str) -> None:
    """task_joint_motion's shortcuts (J's rows sliced for fixed/free, no scatter without held joints, one batched
    inverse) against the plain formulas: J_aug = P J with the held columns dropped, q̇ = J_aug⁻¹ [v; 0] and
    q̈ = J_aug⁻¹ (P ([a; 0] - J̇ q̇)) by np.linalg.solve, J̇ q̇ from frame_drifts, the condition numbers by
    np.linalg.norm. 1e-12 relative: the inverse against solve differ in round-off only (task Jacobian condition
    numbers ≤ ~15 on this path)."""
    from loopkin.joint_motion import frame_drifts, frame_jacobians, task_joint_motion

    arm = erd_arms[name]
    plan = _plan(TILTED)
    samples = plan.sample_uniform(0.002)
    sol = solve_arm(plan, samples, arm, validate=False, enforce_limits=False, orientation=mode)
    task, q = sol.task, sol.motion.q
    assert task is not None
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    v, a = samples.velocity @ arm.base_rotation, samples.acceleration @ arm.base_rotation
    motion, condition = task_joint_motion(model, data, frame, task, samples.t, q, v, a)
    active = task.active
    P = task.selector
    A = np.einsum("kr,nrj->nkj", P, frame_jacobians(model, data, frame, q))[:, :, active]
    six = np.zeros((len(q), 6))
    six[:, :3] = v
    qd = np.zeros_like(motion.qd)
    qd[:, active] = np.linalg.solve(A, (six @ P.T)[..., None])[..., 0]
    six[:, :3] = a
    rhs = (six - frame_drifts(model, data, frame, q, qd)) @ P.T
    qdd = np.zeros_like(motion.qdd)
    qdd[:, active] = np.linalg.solve(A, rhs[..., None])[..., 0]
    np.testing.assert_allclose(motion.qd, qd, rtol=0, atol=1e-12 * np.abs(qd).max())
    np.testing.assert_allclose(motion.qdd, qdd, rtol=0, atol=1e-12 * np.abs(qdd).max())
    inverse = np.linalg.inv(A)
    expected = np.linalg.norm(A, axis=(1, 2)) * np.linalg.norm(inverse, axis=(1, 2))
    np.testing.assert_allclose(condition, expected, rtol=1e-12)


@pytest.mark.parametrize("mode", ["axis", "free"])
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_axis_and_free_modes(erd_arms: dict[str, Arm], name: str, mode: str) -> None:
    plan = _plan(TILTED)
    sol = solve_arm(plan, plan.sample_uniform(0.001), erd_arms[name], orientation=mode, enforce_limits=name != "panda")
    assert sol.orientation_mode == mode and sol.ik == "numerical"
    assert [c.name for c in sol.checks if not c.passed] == []
    assert ("fk_orientation" in {c.name for c in sol.checks}) == (mode == "axis")


def test_tool_rpy_target(erd_arms: dict[str, Arm]) -> None:
    """A --tool-rpy target (tool tilted 10° about world x from pointing down) is held to 1e-9 rad."""
    plan = _plan(CORNER)
    target = Orientation.from_rpy("fixed", (np.pi + 0.1745, 0.0, PAPER_HEADING))
    sol = solve_arm(plan, plan.sample_uniform(0.001), erd_arms["ur5"], orientation=target)
    assert sol.passed
    assert target.rotation is not None
    assert np.linalg.norm(pin.log3(target.rotation.T @ pin.exp3(sol.tool_rotation_world[0]))) <= 1e-9


def test_other_erd_arms(erd_arms: dict[str, Arm]) -> None:
    """UR3, UR10, z1 pass every check on the paper's corner within their limits; the Jaco2 (continuous joints, nq 9,
    nv 6) passes every check but its joints 1 and 3 need up to 0.709 rad/s at v_max = 0.25 m/s against a 0.628
    rad/s limit (no base avoids it: README, "Default bases"), which the limit check reports."""
    plan = _plan(CORNER)
    samples = plan.sample_uniform(0.001)
    for name in ("ur3", "ur10", "z1"):
        assert solve_arm(plan, samples, erd_arms[name]).passed, name
    jaco = solve_arm(plan, samples, erd_arms["kinova"], enforce_limits=False)
    assert jaco.passed and jaco.joint_positions.shape == (len(samples), 6)
    with pytest.raises(JointLimitExceeded, match=r"j2s6s200_joint_[13] velocity"):
        solve_arm(plan, samples, erd_arms["kinova"], validate=False)


def test_ur3_limits_are_the_ur3s_not_the_ur10s(erd_arms: dict[str, Arm]) -> None:
    """example-robot-data's ur3_robot.urdf carries the UR10's speeds and torques; loopkin's ur3 limits file puts
    Universal Robots' UR3 values over them. Checked against the arm's own physics: the published torques hold the
    UR3's own weight (its URDF's inertias, no payload) at 2000 random configurations, with at least a factor 1.5 to
    spare on every joint (the UR3 carries 3 kg; measured: 3.2 × on the shoulder, 4.9 × on the elbow), while being at
    most a fifth of the UR10's on the shoulder; its wrists turn at 360°/s, twice the UR10's."""
    ur3, ur10 = erd_arms["ur3"], erd_arms["ur10"]
    model, data = ur3.model, ur3.model.createData()
    rng = np.random.default_rng(11)
    q = rng.uniform(np.maximum(ur3.lower, -np.pi), np.minimum(ur3.upper, np.pi), size=(2000, model.nq))
    gravity = np.abs(np.array([pin.computeGeneralizedGravity(model, data, qk) for qk in q])).max(axis=0)
    effort, velocity = ur3.limits.effort, ur3.limits.velocity  # what solve, fit and the service check against
    assert np.all(1.5 * gravity < effort), (gravity, effort)
    assert effort[1] <= ur10.limits.effort[1] / 5 and np.all(effort < model.effortLimit)  # not the URDF's
    assert np.all(velocity[3:] > 1.9 * ur10.limits.velocity[3:])  # the UR3's wrists: 360°/s, the UR10's 180°/s
    assert "UR3 User Manual" in ur3.limits.sources["velocity"] and "torques" in ur3.limits.sources["effort"]


def test_checks_can_fail(solutions: dict[tuple[str, str, str], ArmSolution]) -> None:
    """Mutation: the Panda's q̈ without the drift term J̇q̇ fails the FD and acceleration checks."""
    sol = solutions["panda", "paper", "default"]
    arm, m = sol.arm, sol.motion
    wrong = np.array(m.qdd)
    wrong[:, :] *= 0.5
    motion = type(m)(t=m.t, q=m.q, qd=m.qd, qdd=wrong)
    assert sol.task is not None
    rotation = arm.base_rotation
    stage = path_ik(arm, sol.task.mode, sol.ik)
    checks = stage_checks(
        _plan(CORNER),
        arm,
        stage,
        sol.task,
        arm.model.createData(),
        motion,
        sol.tau,
        arm.to_base(sol.samples.position),
        sol.samples.velocity @ rotation,
        sol.samples.acceleration @ rotation,
    )
    failed = {c.name for c in checks if not c.passed}
    assert {"fd_qdd", "fk_acceleration", "rnea_crba"} <= failed


# --------------------------------------------------------------------------------------------------- own URDF


def test_own_urdf_errors_list_what_exists(tmp_path: Path) -> None:
    path = write(tmp_path)
    with pytest.raises(UnknownFrame) as frame:
        load_urdf_arm(path, "flange")
    assert "'flange'" in str(frame.value) and "tool" in frame.value.available and "link6" in frame.value.available
    with pytest.raises(UnknownJoint) as joint:
        load_urdf_arm(path, "tool", locked={"j9": 0.0})
    assert "j9" in str(joint.value) and joint.value.available == ("j1", "j2", "j3", "j4", "j5", "j6")
    floating = write(
        tmp_path,
        "floating.urdf",
        '  <link name="extra"/>\n  <joint name="free" type="floating">'
        '<parent link="tool"/><child link="extra"/></joint>\n',
    )
    with pytest.raises(InvalidInput, match="floating base"):
        load_urdf_arm(floating, "tool")
    closed = write(
        tmp_path,
        "closed.urdf",
        '  <joint name="loop" type="fixed"><parent link="link3"/><child link="link6"/></joint>\n',
    )
    with pytest.raises(InvalidInput, match="closed chain"):
        load_urdf_arm(closed, "tool")
    with pytest.raises(InvalidInput, match="does not exist"):
        load_urdf_arm(tmp_path / "missing.urdf", "tool")
    for error in (frame.value, joint.value):
        assert "\n" not in str(error)


def test_own_urdf_lock(tmp_path: Path) -> None:
    """Locking j6 leaves a 5-joint arm (default: position task), which passes every check on the paper's corner."""
    arm = load_urdf_arm(write(tmp_path), "tool", locked=parse_locks(["j6=0.3"]))
    assert arm.model.nv == 5 and arm.spec.default_orientation == "free"
    plan = _plan(CORNER)
    assert solve_arm(plan, plan.sample_uniform(0.001), arm).passed
    with pytest.raises(InvalidInput, match="JOINT=VALUE"):
        parse_locks(["j6"])
