"""The bag's messages, serialised with numpy (``loopkin.output.export.rosbag.bag_messages``), against the same messages
built as ``rosbags`` objects and serialised by ``rosbags`` itself: byte for byte, for every message of every topic."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from loopkin.output.export import root_link
from loopkin.output.export.cdr import CdrLayout, repeated
from loopkin.output.export.rosbag import (
    BAG_VERSION,
    DEFAULT_START_NS,
    TOPIC_JOINT_STATES,
    TOPIC_PATH,
    TOPIC_TRAJECTORY,
    TYPE_JOINT_STATE,
    TYPE_PATH,
    TYPE_TRAJECTORY,
    bag_messages,
    bag_metadata,
    nanoseconds,
    path_quaternions,
    path_rotations,
    write_rosbag,
)
from loopkin.pipeline import ArmSolution, solve_arm
from loopkin.robots import load_arm
from loopkin.trajectory import LoopTrajectory, plan_loop
from paper_corner import CORNER, DELTA, VMAX

STORE = get_typestore(Stores.ROS2_JAZZY)
TYPES = STORE.types


def reference_messages(solution: ArmSolution, start_ns: int) -> list[tuple[str, str, list[tuple[int, Any]]]]:
    """The three topics as ``rosbags`` message objects, one Python object per field (how the writer built them
    before it serialised with numpy, 8226e33)."""
    time, duration, header = (
        TYPES[k] for k in ("builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration", "std_msgs/msg/Header")
    )
    arm, m = solution.arm, solution.motion
    names, position = list(arm.joint_names), solution.joint_positions
    t_ns = nanoseconds(m.t)
    stamps = start_ns + t_ns

    def stamp(ns: int) -> Any:
        return time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))

    point = TYPES["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [
        point(
            positions=position[i],
            velocities=m.qd[i],
            accelerations=m.qdd[i],
            effort=solution.tau[i],
            time_from_start=duration(sec=int(t_ns[i] // 1_000_000_000), nanosec=int(t_ns[i] % 1_000_000_000)),
        )
        for i in range(len(m))
    ]
    trajectory = TYPES[TYPE_TRAJECTORY](header=header(stamp=stamp(0), frame_id=""), joint_names=names, points=points)
    states = [
        (
            int(stamps[i]),
            TYPES[TYPE_JOINT_STATE](
                header=header(stamp=stamp(int(stamps[i])), frame_id=""),
                name=names,
                position=position[i],
                velocity=m.qd[i],
                effort=solution.tau[i],
            ),
        )
        for i in range(len(m))
    ]
    frame = root_link(arm.model)
    quaternions = path_quaternions(path_rotations(solution), len(m))
    in_base = arm.to_base(solution.samples.position)
    pose_stamped, pose = TYPES["geometry_msgs/msg/PoseStamped"], TYPES["geometry_msgs/msg/Pose"]
    point3, quaternion = TYPES["geometry_msgs/msg/Point"], TYPES["geometry_msgs/msg/Quaternion"]
    poses = [
        pose_stamped(
            header=header(stamp=stamp(int(stamps[i])), frame_id=frame),
            pose=pose(
                position=point3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=quaternion(x=float(r[0]), y=float(r[1]), z=float(r[2]), w=float(r[3])),
            ),
        )
        for i, (p, r) in enumerate(zip(in_base, quaternions, strict=True))
    ]
    path = TYPES[TYPE_PATH](header=header(stamp=stamp(start_ns), frame_id=frame), poses=poses)
    return [
        (TOPIC_TRAJECTORY, TYPE_TRAJECTORY, [(start_ns, trajectory)]),
        (TOPIC_PATH, TYPE_PATH, [(start_ns, path)]),
        (TOPIC_JOINT_STATES, TYPE_JOINT_STATE, states),
    ]


@pytest.fixture(scope="module")
def plan() -> LoopTrajectory:
    return plan_loop(*CORNER, vmax=VMAX, delta=DELTA)


# The paper's three arms (3 joints, root link base_link) and the UR5 (6 joints, root "world", held orientation):
# different name lengths put the trajectory's points at either CDR alignment phase (see test below).
@pytest.fixture(scope="module", params=["anthropomorphic", "scara", "cartesian", "ur5"])
def solution(request: pytest.FixtureRequest, plan: LoopTrajectory) -> ArmSolution:
    return solve_arm(plan, plan.sample_uniform(0.001), load_arm(request.param), validate=False)


@pytest.mark.parametrize("start_ns", [DEFAULT_START_NS, 1_766_000_000_123_456_789])
def test_every_message_is_the_bytes_rosbags_serialises(solution: ArmSolution, start_ns: int) -> None:
    reference = reference_messages(solution, start_ns)
    ours = bag_messages(solution, start_ns)
    assert [(topic, msgtype) for topic, msgtype, *_ in ours] == [(topic, msgtype) for topic, msgtype, _ in reference]
    for (topic, msgtype, batch), (_, _, stamps, payloads) in zip(reference, ours, strict=True):
        assert stamps == [stamp for stamp, _ in batch], topic
        assert len(payloads) == len(batch), topic
        for (_, message), payload in zip(batch, payloads, strict=True):
            assert bytes(payload) == bytes(STORE.serialize_cdr(message, msgtype)), topic


def test_bag_files_are_the_bytes_of_the_rosbags_writer(tmp_path: Path, solution: ArmSolution) -> None:
    """The whole folder (MCAP and metadata.yaml) equals a bag written from the reference messages: MCAP holds no
    wall-clock time, so the bytes are reproducible."""
    path = write_rosbag(tmp_path / "bag", solution)
    reference = tmp_path / "reference" / "bag"
    reference.parent.mkdir()
    writer = Writer(reference, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    for key, value in bag_metadata(solution, DEFAULT_START_NS).items():
        writer.set_custom_data(key, value)
    with writer:
        for topic, msgtype, batch in reference_messages(solution, DEFAULT_START_NS):
            connection = writer.add_connection(topic, msgtype, typestore=STORE)
            for stamp, message in batch:
                writer.write(connection, stamp, STORE.serialize_cdr(message, msgtype))
    for name in ("bag.mcap", "metadata.yaml"):
        assert (path / name).read_bytes() == (reference / name).read_bytes(), name


NAME_LISTS = [[], ["a"], ["ab"], ["abcd", "e"], ["j1", "j2", "j3"], ["x" * 7] * 6, ["q"] * 7]


def _trajectory_head(names: list[str], n: int) -> CdrLayout:
    """A JointTrajectory's header (stamp 0, frame_id ""), joint names and point count."""
    head = CdrLayout(0)
    head.constant(bytes(8))
    head.string("")
    head.strings(names)
    head.constant(n.to_bytes(4, "little"))
    return head


@pytest.mark.parametrize("names", NAME_LISTS)
def test_points_at_either_alignment_phase(names: list[str]) -> None:
    """JointTrajectory points laid out by :func:`repeated` for joint-name lists that start the point sequence at
    payload offsets 0 and 4 (mod 8): the first point is laid out alone when its size shifts the alignment."""
    rng = np.random.default_rng(len(names))
    n, nq = 5, len(names)
    values = {name: rng.normal(size=(n, nq)) for name in ("position", "velocity", "accelerations", "effort")}
    values["time_from_start"] = rng.integers(0, 3_000_000_000, size=n)
    head = _trajectory_head(names, n)

    def point(start: int) -> CdrLayout:
        layout = CdrLayout(start)
        for name in ("position", "velocity", "accelerations", "effort"):
            layout.doubles(name, nq)
        layout.stamp("time_from_start")
        return layout

    chunks, _ = repeated(point, head.end, n, values)
    ours = b"".join([b"\x00\x01\x00\x00", head.fill(1, {}).tobytes(), *chunks])
    duration, header, time = (
        TYPES[k] for k in ("builtin_interfaces/msg/Duration", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    points = [
        TYPES["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=values["position"][i],
            velocities=values["velocity"][i],
            accelerations=values["accelerations"][i],
            effort=values["effort"][i],
            time_from_start=duration(
                sec=int(values["time_from_start"][i] // 1_000_000_000),
                nanosec=int(values["time_from_start"][i] % 1_000_000_000),
            ),
        )
        for i in range(n)
    ]
    message = TYPES[TYPE_TRAJECTORY](
        header=header(stamp=time(sec=0, nanosec=0), frame_id=""), joint_names=names, points=points
    )
    assert ours == bytes(STORE.serialize_cdr(message, TYPE_TRAJECTORY))


def test_the_name_lists_cover_both_alignment_phases() -> None:
    assert {_trajectory_head(names, 5).end % 8 for names in NAME_LISTS} == {0, 4}
