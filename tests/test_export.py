"""Export to controllers: every bag read back with ``rosbags``, every URScript program parsed back, the controller-rate
CSV against the plan. Tolerances are beside each assertion."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path
from typing import Any

import example_robot_data as erd
import numpy as np
import pinocchio as pin
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from ruamel.yaml import YAML

from cli_run import run as run_cli  # the in-process CLI runner beside the tests
from loopkin.crosschecks import tool_positions
from loopkin.errors import InvalidInput, JointLimitExceeded, OutputExists
from loopkin.joint_motion import JointTrajectory
from loopkin.limits import JointLimits
from loopkin.output.export import resample, root_link, same_solver
from loopkin.output.export.rate_csv import rate_period, write_rate_csv
from loopkin.output.export.rosbag import (
    TOPIC_JOINT_STATES,
    TOPIC_PATH,
    TOPIC_TRAJECTORY,
    TYPE_JOINT_STATE,
    TYPE_PATH,
    TYPE_TRAJECTORY,
    write_folder_atomically,
    write_rosbag,
)
from loopkin.output.export.urscript import (
    SERVO_PERIOD,
    UR_DH,
    UR_JOINTS,
    NotAUniversalRobot,
    ServoParameters,
    check_ur_conventions,
    dh_tool_poses,
    urscript_program,
    write_urscript,
)
from loopkin.pipeline import ArmSolution, solve_arm
from loopkin.robots import Arm, load_arm
from loopkin.trajectory import LoopTrajectory, plan_loop
from paper_corner import CORNER, DELTA, VMAX

STORE = get_typestore(Stores.ROS2_JAZZY)
START_NS = 1_000_000_000  # DEFAULT_START_NS = 1 s


@pytest.fixture(scope="module")
def plan() -> LoopTrajectory:
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


@pytest.fixture(scope="module")
def solutions(plan: LoopTrajectory, arms: dict[str, Arm]) -> dict[str, ArmSolution]:
    """Each paper arm solved at 1 ms (validation is the pipeline's own tests' business; here only the data)."""
    samples = plan.sample_uniform(0.001)
    return {name: solve_arm(plan, samples, arm, validate=False) for name, arm in arms.items()}


def read_bag(path: Path) -> tuple[dict[str, str], dict[str, list[tuple[int, Any]]], dict[str, str]]:
    """(topic → type, topic → [(log time ns, message)], custom_data) of a rosbag2 folder."""
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        messages: dict[str, list[tuple[int, Any]]] = {topic: [] for topic in types}
        for connection, stamp, raw in reader.messages():
            messages[connection.topic].append((stamp, STORE.deserialize_cdr(raw, connection.msgtype)))
    metadata = YAML(typ="safe").load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return types, messages, dict(metadata["custom_data"])


def ns(time: Any) -> int:
    return int(time.sec) * 1_000_000_000 + int(time.nanosec)


def test_bag_reads_back_as_the_solve_result(tmp_path: Path, solutions: dict[str, ArmSolution], arm: Arm) -> None:
    solution = solutions[arm.name]
    m, n = solution.motion, len(solution.motion)
    path = write_rosbag(tmp_path / "bag", solution)
    assert sorted(p.name for p in path.iterdir()) == ["bag.mcap", "metadata.yaml"]
    types, messages, custom = read_bag(path)
    assert types == {TOPIC_TRAJECTORY: TYPE_TRAJECTORY, TOPIC_PATH: TYPE_PATH, TOPIC_JOINT_STATES: TYPE_JOINT_STATE}
    expected_ns = START_NS + np.rint(m.t * 1e9).astype(np.int64)

    [(stamp, trajectory)] = messages[TOPIC_TRAJECTORY]
    assert stamp == START_NS and ns(trajectory.header.stamp) == 0  # 0: a JointTrajectoryController starts on receipt
    assert trajectory.joint_names == list(arm.joint_names) and len(trajectory.points) == n
    points = trajectory.points
    # Positions, velocities, accelerations and efforts to 1e-12 (they are the same doubles, CDR is lossless).
    np.testing.assert_allclose(np.array([p.positions for p in points]), m.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([p.velocities for p in points]), m.qd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([p.accelerations for p in points]), m.qdd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([p.effort for p in points]), solution.tau, rtol=0, atol=1e-12)
    # The plan starts and ends at rest, exactly: a JointTrajectoryController refuses a non-zero final velocity.
    assert not np.any(points[0].velocities) and not np.any(points[-1].velocities)
    from_start = np.array([ns(p.time_from_start) for p in points])
    assert np.abs(from_start - m.t * 1e9).max() <= 1.0  # times to 1 ns (rounded to the nearest: ≤ 0.5 ns + round-off)

    states = messages[TOPIC_JOINT_STATES]
    assert len(states) == n
    log_times = np.array([s for s, _ in states])
    header_times = np.array([ns(msg.header.stamp) for _, msg in states])
    np.testing.assert_array_equal(log_times, expected_ns)
    np.testing.assert_array_equal(header_times, expected_ns)
    assert np.abs(header_times - START_NS - m.t * 1e9).max() <= 1.0  # 1 ns
    assert all(msg.name == list(arm.joint_names) and msg.header.frame_id == "" for _, msg in states)
    np.testing.assert_allclose(np.array([msg.position for _, msg in states]), m.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([msg.velocity for _, msg in states]), m.qd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([msg.effort for _, msg in states]), solution.tau, rtol=0, atol=1e-12)

    [(stamp, tool_path)] = messages[TOPIC_PATH]
    assert stamp == START_NS and ns(tool_path.header.stamp) == START_NS
    assert tool_path.header.frame_id == "base_link" == root_link(arm.model)
    poses = tool_path.poses
    assert all(p.header.frame_id == "base_link" for p in poses)
    np.testing.assert_array_equal([ns(p.header.stamp) for p in poses], expected_ns)
    in_base = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in poses])
    # The Path is the planned path (in the base frame): back in the world it equals the plan at the stamped times
    # to 1e-12 m (one rigid transform each way, ~1e-16 m round-off).
    planned = solution.samples.position
    np.testing.assert_allclose(arm.to_world(in_base), planned, rtol=0, atol=1e-12)
    # … and the solved arm's tool is there too (FK of the bag's joint positions, IK accuracy 1e-9 m).
    fk = tool_positions(arm.model, arm.model.createData(), arm.tool_frame_id, np.array([p.positions for p in points]))
    np.testing.assert_allclose(fk, in_base, rtol=0, atol=1e-9)
    quaternions = np.array(
        [[p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w] for p in poses]
    )
    np.testing.assert_array_equal(quaternions, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))  # the paper's arms hold none

    assert custom["loopkin.arm"] == arm.name and json.loads(custom["loopkin.joints"]) == list(arm.joint_names)
    np.testing.assert_array_equal(json.loads(custom["loopkin.world_from_base"]), arm.base.homogeneous)


def test_path_stamps_are_the_plan_times(
    tmp_path: Path, plan: LoopTrajectory, solutions: dict[str, ArmSolution]
) -> None:
    """Independent of the solve: the plan sampled again at each pose's stamp gives that pose (1e-12 m)."""
    solution = solutions["cartesian"]
    _, messages, _ = read_bag(write_rosbag(tmp_path / "bag", solution, start_ns=1_700_000_000_250_000_001))
    [(_, tool_path)] = messages[TOPIC_PATH]
    t = (np.array([ns(p.header.stamp) for p in tool_path.poses]) - 1_700_000_000_250_000_001) * 1e-9
    t[-1] = min(t[-1], plan.timing.t_e)  # the last stamp is t_e rounded to 1 ns, maybe past it
    resampled = plan.sample(t).position  # within 1 ns of the sample times: the tool moves ≤ VMAX (0.25 m/s) · 1 ns
    in_base = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in tool_path.poses])
    np.testing.assert_allclose(solution.arm.to_world(in_base), resampled, rtol=0, atol=1e-9 * VMAX + 1e-12)


def test_bag_message_definitions_are_the_same_in_humble_and_jazzy() -> None:
    humble = get_typestore(Stores.ROS2_HUMBLE)
    for msgtype in (TYPE_TRAJECTORY, TYPE_PATH, TYPE_JOINT_STATE):
        assert humble.generate_msgdef(msgtype, ros_version=2) == STORE.generate_msgdef(msgtype, ros_version=2)
        assert humble.hash_rihs01(msgtype) == STORE.hash_rihs01(msgtype)


def test_bag_folder_is_written_atomically_and_never_clobbered(
    tmp_path: Path, solutions: dict[str, ArmSolution]
) -> None:
    solution = solutions["scara"]
    path = write_rosbag(tmp_path / "bag", solution)
    first = (path / "bag.mcap").read_bytes()
    with pytest.raises(OutputExists, match="already exists"):
        write_rosbag(path, solution)
    write_rosbag(path, solution, start_ns=2_000_000_000, overwrite=True)  # a rosbag2 folder may be replaced with force
    assert (path / "bag.mcap").read_bytes() != first
    assert read_bag(path)[1][TOPIC_PATH][0][0] == 2_000_000_000
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    (tmp_path / "notes.txt").write_text("keep")
    for other in (mine, tmp_path / "notes.txt"):  # never replaced, even with force
        with pytest.raises(InvalidInput, match="not a rosbag2 folder"):
            write_rosbag(other, solution, overwrite=True)
    assert (mine / "notes.txt").read_text() == "keep" and (tmp_path / "notes.txt").read_text() == "keep"
    with pytest.raises(InvalidInput, match="does not exist"):
        write_rosbag(tmp_path / "missing" / "bag", solution)

    def fail(folder: Path) -> None:
        folder.mkdir()
        (folder / "half.mcap").write_bytes(b"x")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_folder_atomically(tmp_path / "half", fail, parameter="out")
    assert not (tmp_path / "half").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "mine", "notes.txt"]  # no temporary left behind


# ----------------------------------------------------------------------------------------------------- URScript


def parse_urscript(text: str) -> list[tuple[str, list[float], dict[str, float | str]]]:
    """A small parser of the URScript loopkin writes: every non-comment line is ``def NAME():``, ``end`` or a call
    ``name(args)`` whose arguments are a list of numbers, numbers, ``key=number`` or one string. Returns
    (command, list argument, other arguments) per line; anything else fails the test."""
    number = r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"
    commands: list[tuple[str, list[float], dict[str, float | str]]] = []
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if match := re.fullmatch(r"def (\w+)\(\):", stripped):
            commands.append(("def", [], {"name": match[1]}))
            continue
        if stripped == "end":
            commands.append(("end", [], {}))
            continue
        match = re.fullmatch(r"(\w+)\((.*)\)", stripped)
        assert match, f"not a URScript call: {line!r}"
        name, args = match[1], match[2]
        vector: list[float] = []
        options: dict[str, float | str] = {}
        if text_arg := re.fullmatch(r'"([^"]*)"', args):
            options["text"] = text_arg[1]
        else:
            if list_arg := re.match(rf"\[((?:{number}, )*{number})\](?:, )?", args):
                vector = [float(x) for x in list_arg[1].split(", ")]
                args = args[list_arg.end() :]
            for k, part in enumerate(filter(None, args.split(", "))):
                key, _, value = part.rpartition("=")
                assert re.fullmatch(number, value), f"bad argument {part!r} in {line!r}"
                options[key or str(k)] = float(value)
        commands.append((name, vector, options))
    return commands


def ur5_motion(duration: float, amplitude: float) -> JointTrajectory:
    """A smooth UR5 joint motion sampled every 2 ms and at its end: q = q0 + A (1 - cos(π t / T)) / 2."""
    t = np.arange(0.0, duration, SERVO_PERIOD)
    t = np.append(t, duration) if duration - t[-1] > 1e-9 else t
    q0 = np.array([0.1, -1.2, 1.5, -1.9, -1.57, 0.3])
    direction = np.array([1.0, -0.5, 0.8, 0.3, -0.2, 1.0])
    w = np.pi / duration
    s = 0.5 * amplitude * np.column_stack([1 - np.cos(w * t), w * np.sin(w * t), w * w * np.cos(w * t)])
    return JointTrajectory(t=t, q=q0 + s[:, :1] * direction, qd=s[:, 1:2] * direction, qdd=s[:, 2:] * direction)


@pytest.fixture(scope="module")
def ur5_model() -> pin.Model:
    return erd.load("ur5").model


@pytest.fixture(scope="module")
def ur5_limits(ur5_model: pin.Model) -> JointLimits:
    return JointLimits.from_model(ur5_model, UR_JOINTS)


def test_urscript_parses_as_movej_then_servoj_at_500_hz(ur5_limits: JointLimits) -> None:
    motion = ur5_motion(0.8137, 0.5)
    servo = ServoParameters()
    program = urscript_program(motion, ur5_limits, name="loopkin_ur5")
    commands = parse_urscript(program)
    names = [c[0] for c in commands]
    n = len(motion)
    assert names == ["def", "textmsg", "movej", "textmsg", *["servoj"] * (n - 1), "stopj", "textmsg", "end"]
    assert commands[0][2] == {"name": "loopkin_ur5"}
    _, start, movej = commands[2]
    np.testing.assert_array_equal(start, motion.q[0])  # exact: each double is written so that it parses back
    assert movej == {"a": 0.5, "v": 0.5}
    servoj = [c for c in commands if c[0] == "servoj"]
    np.testing.assert_array_equal(np.array([c[1] for c in servoj]), motion.q[1:])  # exact, as above
    assert all(c[2] == {"t": 0.002, "lookahead_time": 0.05, "gain": 500.0} for c in servoj)
    assert servo.t == SERVO_PERIOD == 0.002
    assert "# joints (UR order): shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint" in program


def test_urscript_refuses_a_motion_beyond_the_limits(ur5_limits: JointLimits) -> None:
    fast = ur5_motion(0.3, 1.0)  # peak |qd| = π/0.3 · 0.5 ≈ 5.2 rad/s on joints 1 and 6 (limits 3.15, 3.2 rad/s)
    with pytest.raises(JointLimitExceeded, match="ur5 joint shoulder_pan_joint velocity") as error:
        urscript_program(fast, ur5_limits, name="p", arm="ur5")
    # The first sample past a limit: joint 1 (3.15 rad/s) crosses before joint 6 (3.2 rad/s), at
    # |qd| = (π/0.6) sin(π t/0.3) = 3.15 → t ≈ 0.0613 s, the sample at 0.062 s.
    assert error.value.limit == 3.15 and error.value.t == pytest.approx(0.062, abs=1e-12)
    slow = ur5_motion(1.0, 0.5)  # |qdd| ≤ 0.5 · 0.5 · π² ≈ 2.47 rad/s² on joint 6
    urscript_program(slow, ur5_limits, name="p")
    tight = dataclasses.replace(ur5_limits, acceleration=np.full(6, 2.0))
    with pytest.raises(JointLimitExceeded, match="acceleration") as error:
        urscript_program(slow, tight, name="p")
    assert error.value.value == pytest.approx(0.25 * np.pi**2, rel=1e-9)  # at t = 0, joint 6, |A w²/2|·1.0
    assert urscript_program(slow, dataclasses.replace(ur5_limits, acceleration=np.full(6, 2.5)), name="p")


def test_urscript_refuses_other_samplings_and_parameters(ur5_limits: JointLimits) -> None:
    motion = ur5_motion(0.5, 0.2)
    coarse = JointTrajectory(t=motion.t[::2], q=motion.q[::2], qd=motion.qd[::2], qdd=motion.qdd[::2])
    with pytest.raises(InvalidInput, match=r"every 0\.002 s"):
        urscript_program(coarse, ur5_limits, name="p")
    for bad in ({"lookahead_time": 0.01}, {"gain": 50.0}, {"t": 0.001}):
        with pytest.raises(InvalidInput):
            ServoParameters(**bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="movej_speed"):
        urscript_program(motion, ur5_limits, name="p", movej_speed=5.0)
    with pytest.raises(InvalidInput, match="name"):
        urscript_program(motion, ur5_limits, name="p(); popup")


def test_ur_conventions_match_the_dh_parameters(ur5_model: pin.Model) -> None:
    """ur5/ur10 of example-robot-data are UR's own kinematics (max |difference| 1e-6, found ~1e-11): joint order
    and signs as the controller's. The check can fail: erd.load('ur3') loads the UR5 URDF (example-robot-data
    5.0.0 maps 'ur3' to its UR5 loader), a flipped joint axis, and a wrong joint order are all refused."""
    from example_robot_data.robots_loader import UR3Loader

    assert check_ur_conventions("ur5", ur5_model, UR_JOINTS, "ur5") < 1e-9
    assert check_ur_conventions("ur10", erd.load("ur10").model, UR_JOINTS, "ur10") < 1e-9
    assert check_ur_conventions("ur3", UR3Loader().robot.model, UR_JOINTS, "ur3") < 1e-9
    with pytest.raises(NotAUniversalRobot, match="differ from ur3's DH"):
        check_ur_conventions("ur3", erd.load("ur3").model, UR_JOINTS, "ur3")
    with pytest.raises(NotAUniversalRobot, match="not UR's"):
        check_ur_conventions("ur5", ur5_model, UR_JOINTS[::-1], "ur5")
    with pytest.raises(NotAUniversalRobot, match="is not a UR arm"):
        check_ur_conventions("scara", ur5_model, UR_JOINTS, "scara")
    urdf = Path(erd.getModelPath("ur_description/urdf/ur5_robot.urdf")) / "ur_description/urdf/ur5_robot.urdf"
    text = urdf.read_text()
    wrist_2 = text.index('<joint name="wrist_2_joint"')
    axis = text.index("<axis", wrist_2)
    flipped_axis = text[axis : text.index("/>", axis)].replace('xyz="0 0 1', 'xyz="0 0 -1')
    flipped = text[:axis] + flipped_axis + text[text.index("/>", axis) :]
    assert flipped != text
    with pytest.raises(NotAUniversalRobot, match="joint signs"):
        check_ur_conventions("ur5", pin.buildModelFromXML(flipped), UR_JOINTS, "ur5")


def test_dh_chain_against_a_closed_form() -> None:
    """At q = 0 UR's DH chain is stretched out: tool at (a2 + a3, -d4 - d6, d1 - d5) (UR's zero pose, arm along -x)."""
    d1, a2, a3, d4, d5, d6 = UR_DH["ur5"]
    pose = dh_tool_poses(UR_DH["ur5"], np.zeros((1, 6)))[0]
    np.testing.assert_allclose(pose[:3, 3], [a2 + a3, -d4 - d6, d1 - d5], atol=1e-15)


# ------------------------------------------------------------------------------------------ the UR5, end to end


@pytest.fixture(scope="module")
def ur5(plan: LoopTrajectory) -> tuple[ArmSolution, ArmSolution]:
    """The UR5 (example-robot-data, tool0, fixed orientation, closed-form IK) solved at 1 ms with every check, and
    again at 2 ms the way ``loopkin export --format urscript`` does (:func:`same_solver`)."""
    arm = load_arm("ur5")
    solution = solve_arm(plan, plan.sample_uniform(0.001), arm)
    assert solution.passed and solution.orientation_mode == "fixed" and solution.ik == "analytic"
    return solution, resample(plan, same_solver(plan, solution), SERVO_PERIOD)


def test_ur5_bag_reads_back_with_the_held_orientation(tmp_path: Path, ur5: tuple[ArmSolution, ArmSolution]) -> None:
    solution, _ = ur5
    arm, m = solution.arm, solution.motion
    _, messages, custom = read_bag(write_rosbag(tmp_path / "ur5_bag", solution))
    [(_, trajectory)] = messages[TOPIC_TRAJECTORY]
    assert trajectory.joint_names == list(UR_JOINTS)
    for field, expected in (
        ("positions", m.q),
        ("velocities", m.qd),
        ("accelerations", m.qdd),
        ("effort", solution.tau),
    ):
        np.testing.assert_allclose([getattr(p, field) for p in trajectory.points], expected, rtol=0, atol=1e-12)
    [(_, tool_path)] = messages[TOPIC_PATH]
    assert tool_path.header.frame_id == root_link(arm.model) == "world"  # ur_description's root link
    in_base = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in tool_path.poses])
    np.testing.assert_allclose(arm.to_world(in_base), solution.samples.position, rtol=0, atol=1e-12)
    quaternions = [p.pose.orientation for p in tool_path.poses]
    rotations = np.array([pin.Quaternion(o.w, o.x, o.y, o.z).toRotationMatrix() for o in quaternions])
    assert solution.task is not None
    # The fixed task's target, through a quaternion and back (round-off ~1e-16) …
    np.testing.assert_allclose(rotations, np.broadcast_to(solution.task.rotation, rotations.shape), atol=1e-12)
    # … and where the solved arm's tool0 points (Pinocchio FK of the bag's joint positions; IK to 1e-9 rad).
    model, data = arm.model, arm.model.createData()
    tool = arm.tool_frame_id
    for k in range(0, len(m), 50):
        pin.framesForwardKinematics(model, data, np.array(trajectory.points[k].positions))
        np.testing.assert_allclose(data.oMf[tool].rotation, rotations[k], atol=1e-9)
    assert custom["loopkin.orientation"] == "fixed" and custom["loopkin.arm"] == "ur5"


def test_ur5_urscript_streams_the_plan_solved_every_2_ms(
    tmp_path: Path, plan: LoopTrajectory, ur5: tuple[ArmSolution, ArmSolution]
) -> None:
    solution, resampled = ur5
    arm = solution.arm
    path = write_urscript(tmp_path / "ur5.script", resampled, ur="ur5")
    commands = parse_urscript(path.read_text())
    q = resampled.motion.q
    assert [c[0] for c in commands] == [
        "def",
        "textmsg",
        "movej",
        "textmsg",
        *["servoj"] * (len(q) - 1),
        "stopj",
        "textmsg",
        "end",
    ]
    np.testing.assert_array_equal(commands[2][1], q[0])  # exact (repr round trip)
    servoj = np.array([c[1] for c in commands if c[0] == "servoj"])
    np.testing.assert_array_equal(servoj, q[1:])  # exact
    # The targets are the plan itself every 2 ms: times k · 2 ms and t_e, and tool0 (FK of every target) on the
    # planned path at those times to 1e-9 m (IK accuracy; linear interpolation of the 1 ms solve would be off by
    # up to ~1e-6 m on the loop).
    t = resampled.motion.t
    np.testing.assert_array_equal(t, plan.times(SERVO_PERIOD))
    assert len(t) == 408 and t[-1] == plan.timing.t_e  # 0, 2 ms, … 0.812 s (407 times) and t_e = 0.8137 s
    fk = arm.to_world(tool_positions(arm.model, arm.model.createData(), arm.tool_frame_id, np.vstack([q[0], servoj])))
    np.testing.assert_allclose(fk, plan.sample(t).position, rtol=0, atol=1e-9)
    # Same branch and task as the 1 ms solve: equal at the common times (t = 2k ms; the two grids' times differ by
    # ≤ 1 ulp, so 1e-12 rad).
    np.testing.assert_allclose(q[:-1], solution.motion.q[:-1:2], rtol=0, atol=1e-12)


def test_ur5_urscript_is_refused_beyond_an_acceleration_limit(
    tmp_path: Path, ur5: tuple[ArmSolution, ArmSolution]
) -> None:
    """The UR5's URDF gives no acceleration limit; with one of 10 rad/s² the program (peaks 14.5-17.2 rad/s² on
    joints 1-3 at the loop's centripetal jumps) is refused and nothing is written."""
    _, resampled = ur5
    limits = dataclasses.replace(resampled.arm.limits, acceleration=np.full(6, 10.0))
    with pytest.raises(JointLimitExceeded, match=r"ur5 joint \w+ acceleration") as error:
        write_urscript(tmp_path / "ur5.script", resampled, ur="ur5", limits=limits)
    assert abs(error.value.value) > 10.0 and not (tmp_path / "ur5.script").exists()
    peak = np.abs(resampled.motion.qdd).max(axis=0)
    assert peak[:3].min() > 14.0 and peak[:3].max() < 18.0  # the numbers in the docstring
    write_urscript(
        tmp_path / "ur5.script", resampled, ur="ur5", limits=dataclasses.replace(limits, acceleration=np.full(6, 18.0))
    )
    with pytest.raises(NotAUniversalRobot, match="differ from ur10's DH"):
        write_urscript(tmp_path / "ur10.script", resampled, ur="ur10")  # a UR5 is not a UR10


# -------------------------------------------------------------------------------------------- controller-rate CSV


def test_rate_csv_is_the_plan_solved_at_the_rate(tmp_path: Path, plan: LoopTrajectory, arms: dict[str, Arm]) -> None:
    arm = arms["anthropomorphic"]
    period = rate_period(250.0)
    resampled = resample(plan, lambda samples: solve_arm(plan, samples, arm, validate=False), period)
    path = write_rate_csv(tmp_path / "rate.csv", resampled)
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    header = path.read_text().splitlines()[0].split(",")
    t = table[:, 0]
    n = int(np.floor(plan.timing.t_e / period + 1e-9))
    np.testing.assert_allclose(t[:-1], np.arange(n + 1) * period, rtol=0, atol=1e-15)  # k / rate, then t_e
    assert t[-1] == pytest.approx(plan.timing.t_e, abs=1e-14)
    q = table[:, [header.index(f"q_{j}") for j in arm.joint_names]]
    # Exact resampling: the rows' joint positions put the tool on the plan at the rows' times (FK of IK, 1e-9 m;
    # the CSV's 15 significant digits add ≤ 1e-15 rad). A linear interpolation of 1 ms samples would miss the arc
    # by up to R (1 - cos(ω dt / 2)) ≈ 1e-6 m at 250 Hz; this is tighter than that.
    fk = arm.to_world(tool_positions(arm.model, arm.model.createData(), arm.tool_frame_id, q))
    np.testing.assert_allclose(fk, plan.sample(t).position, rtol=0, atol=1e-9)
    with pytest.raises(OutputExists):
        write_rate_csv(path, resampled)
    for bad in (0.0, -5.0, float("nan"), 1e5):
        with pytest.raises(InvalidInput, match="rate"):
            rate_period(bad)


# ----------------------------------------------------------------------------------------------------------- CLI


def test_cli_export_rosbag_and_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], solutions: dict[str, ArmSolution]
) -> None:
    bag = tmp_path / "scara_bag"
    code, out, err = run_cli(
        capsys,
        "export",
        "--arm",
        "scara",
        "--format",
        "rosbag",
        "--out",
        str(bag),
        "--start-time",
        "1700000000.000000001",
    )
    assert code == 0 and err == "" and "815 JointState" in out
    types, messages, _ = read_bag(bag)
    assert TOPIC_PATH in types and len(messages[TOPIC_JOINT_STATES]) == 815
    expected = solutions["scara"]  # the same solve in-process (1 ms, paper's path): bag positions to 1e-12
    [(stamp, trajectory)] = messages[TOPIC_TRAJECTORY]
    assert stamp == 1_700_000_000_000_000_001  # the decimal start time exactly, to the nanosecond
    np.testing.assert_allclose([p.positions for p in trajectory.points], expected.motion.q, rtol=0, atol=1e-12)
    code, _, err = run_cli(capsys, "export", "--arm", "scara", "--format", "rosbag", "--out", str(bag))
    assert code == 2 and err.count("\n") == 1 and "already exists" in err
    csv_path = tmp_path / "rate.csv"
    code, out, err = run_cli(
        capsys, "export", "--arm", "cartesian", "--format", "csv", "--rate", "125", "--out", str(csv_path)
    )
    assert code == 0 and err == "" and out.startswith("103 samples at 125 Hz")  # 0, 8 ms, …, 808 ms, t_e
    assert len(csv_path.read_text().splitlines()) == 1 + 103


def test_cli_export_ur5_rosbag_and_urscript_read_back_exactly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ur5: tuple[ArmSolution, ArmSolution]
) -> None:
    """``loopkin export --arm ur5`` with the defaults (paper's path, fixed orientation, closed-form IK) against the
    same solve in-process: the bag's points and the program's targets to 1e-12 (the same computation)."""
    solution, resampled = ur5
    code, out, err = run_cli(capsys, "export", "--arm", "ur5", "--format", "rosbag", "--out", str(tmp_path / "bag"))
    assert code == 0 and err == "", err
    _, messages, custom = read_bag(tmp_path / "bag")
    [(_, trajectory)] = messages[TOPIC_TRAJECTORY]
    np.testing.assert_allclose([p.positions for p in trajectory.points], solution.motion.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose([p.effort for p in trajectory.points], solution.tau, rtol=0, atol=1e-12)
    assert custom["loopkin.orientation"] == "fixed" and custom["loopkin.ik"] == "analytic"
    script = tmp_path / "ur5.script"
    code, out, err = run_cli(
        capsys,
        "export",
        "--arm",
        "ur5",
        "--format",
        "urscript",
        "--out",
        str(script),
        "--gain",
        "800",
        "--lookahead-time",
        "0.1",
    )
    assert code == 0 and err == "" and "407 servoj targets" in out, err
    assert "no acceleration limit is known for shoulder_pan_joint" in out  # the URDF gives none
    servoj = [c for c in parse_urscript(script.read_text()) if c[0] == "servoj"]
    np.testing.assert_allclose([c[1] for c in servoj], resampled.motion.q[1:], rtol=0, atol=1e-12)
    assert {(c[2]["gain"], c[2]["lookahead_time"]) for c in servoj} == {(800.0, 0.1)}
    code, _, err = run_cli(
        capsys, "export", "--arm", "ur5", "--format", "urscript", "--out", str(script), "--gain", "5000"
    )
    assert code == 2 and err.count("\n") == 1 and "gain" in err
    code, _, err = run_cli(capsys, "export", "--arm", "ur5", "--format", "urscript", "--out", str(script))
    assert code == 2 and "already exists" in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--format", "xml", "--out", "x"], "invalid choice: 'xml'"),
        (["--format", "rosbag"], "--out"),
        (["--arm", "scara", "--out", "x"], "--format"),
        (["--format", "rosbag", "--out", "x"], "one arm"),
        (["--arm", "scara", "--format", "urscript", "--out", "x.script"], "UR arms only"),
        (["--arm", "panda", "--format", "urscript", "--out", "x.script"], "UR arms only"),
        (["--arm", "scara", "--format", "csv", "--out", "x.csv"], "--rate HZ"),
        (["--arm", "scara", "--format", "csv", "--rate", "0", "--out", "x.csv"], "rate"),
        (["--arm", "scara", "--format", "csv", "--rate", "fast", "--out", "x.csv"], "--rate"),
        (["--arm", "scara", "--format", "rosbag", "--rate", "100", "--out", "b"], "does not apply"),
        (["--arm", "scara", "--format", "csv", "--rate", "1", "--start-time", "5", "--out", "c"], "does not apply"),
        (["--arm", "scara", "--format", "rosbag", "--start-time", "soon", "--out", "b"], "--start-time"),
        (["--arm", "scara", "--format", "rosbag", "--start-time", "-1", "--out", "b"], "start_time"),
        (["--arm", "scara", "--format", "rosbag", "--out", "/nonexistent-folder/bag"], "does not exist"),
        (
            ["--arm", "scara", "--format", "csv", "--rate", "100", "--out", "/nonexistent-folder/x.csv"],
            "does not exist",
        ),
        (["--arm", "scara", "--vmax", "1", "--format", "rosbag", "--out", "b"], "effort 168.9"),  # theta1 > 120 N·m
    ],
)
def test_cli_export_bad_input_is_one_line_and_status_2(
    argv: list[str], words: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "export", *argv)
    infeasible = "exceeds its limit" in err or "cannot reach" in err  # issue 8's rule: an infeasible motion exits 1
    assert code == (1 if infeasible else 2) and out == ""
    assert err.count("\n") == 1 and err.startswith("loopkin export: error: ") and words in err, err
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary left
