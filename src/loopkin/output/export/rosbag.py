"""A solved motion as a rosbag2 in MCAP, written with the pure-Python ``rosbags`` library (no ROS installation).

Topics (message definitions from the ``rosbags`` ROS 2 Jazzy type store; Humble's definitions of these four types
are the same, down to their RIHS01 hashes):

- :data:`TOPIC_TRAJECTORY` ``trajectory_msgs/msg/JointTrajectory``: one message holding every planning sample as a
  point: ``positions`` [rad or m], ``velocities``, ``accelerations``, ``effort`` (the RNEA torques [N·m or N]) and
  ``time_from_start`` = t. Its ``header.stamp`` is 0: a ros2_control ``JointTrajectoryController`` then starts the
  trajectory when it receives it.
- :data:`TOPIC_JOINT_STATES` ``sensor_msgs/msg/JointState``: one message per planning sample (``position``,
  ``velocity``, ``effort``), for ``robot_state_publisher`` and RViz.
- :data:`TOPIC_PATH` ``nav_msgs/msg/Path``: one message, the planned tool positions, each pose stamped with the
  time the tool is planned to be there. Orientation (:func:`path_rotations`): with a ``fixed`` tool task the
  planned target orientation; with ``axis`` (only the tool z axis is planned) the tool's orientation by FK of the
  solved q; with ``free`` (the paper's 3-DoF arms, position only) the identity quaternion.

Frames: the Path is expressed in the URDF's root link (:func:`~loopkin.output.export.root_link`, the arm's base
frame, where ``robot_state_publisher`` roots the arm's TF tree), so the path sits on the arm in RViz with no extra
transform; the world pose of the base (``Arm.base``) is in the bag's metadata (``custom_data``). JointState and
JointTrajectory headers have an empty frame id (joint space).

Time base: plan time t [s] maps to ``start_ns`` + t. Message log times and header stamps (except the
JointTrajectory's 0) are ``start_ns`` [ns since the epoch] + t rounded to the nanosecond; ``start_ns`` defaults to
:data:`DEFAULT_START_NS` (1 s after the epoch, so the bag is the same on every run and no stamp is 0, which ROS 2
reads as "no time yet"). It is an integer: a float of seconds since the epoch resolves only ~0.2 µs today.
Replay with ``ros2 bag play --clock`` and ``use_sim_time`` for TF to agree with the bag.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.errors import InvalidInput, OutputError, OutputExists
from loopkin.inputs import FloatArray
from loopkin.output.export import root_link
from loopkin.output.files import temporary_folder
from loopkin.pipeline import ArmSolution

if TYPE_CHECKING:
    from typing import Literal

TOPIC_TRAJECTORY = "/loopkin/joint_trajectory"
TOPIC_PATH = "/loopkin/tool_path"
TOPIC_JOINT_STATES = "/joint_states"
TYPE_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
TYPE_PATH = "nav_msgs/msg/Path"
TYPE_JOINT_STATE = "sensor_msgs/msg/JointState"
#: Plan time 0 in the bag [ns since the epoch].
DEFAULT_START_NS = 1_000_000_000
#: Stamps must fit builtin_interfaces/Time (int32 seconds).
MAX_START_NS = (2**31 - 1) * 1_000_000_000
#: rosbag2 metadata version: 8 (Jazzy's; the oldest ``rosbags`` writes).
BAG_VERSION: Literal[8] = 8


def nanoseconds(t: Any) -> Any:
    """Times ``t`` [s] as integer nanoseconds (int64, rounded to nearest)."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def path_rotations(solution: ArmSolution) -> FloatArray | None:
    """(N, 3, 3) tool orientations base_R_tool along the path the bag's Path carries, or None (identity) when the
    arm holds no orientation: the ``fixed`` task's target, or for ``axis`` the FK orientation of the solved q."""
    mode, task = solution.orientation_mode, solution.task
    if mode == "free" or task is None:
        return None
    n = len(solution.motion)
    if mode == "fixed":
        return np.broadcast_to(task.rotation, (n, 3, 3)).copy()
    from scipy.spatial.transform import Rotation

    world = Rotation.from_rotvec(solution.tool_rotation_world).as_matrix()
    return np.asarray(np.einsum("ji,njk->nik", solution.arm.base_rotation, world), dtype=float)


def _quaternions(rotations: FloatArray | None, n: int) -> FloatArray:
    """(n, 4) quaternions x, y, z, w of ``rotations`` (n, 3, 3), or the identity when None."""
    if rotations is None:
        return np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_matrix(rotations).as_quat(), dtype=float)


def bag_metadata(solution: ArmSolution, start_ns: int) -> dict[str, str]:
    """The ``custom_data`` of the bag: what was exported, the frames and the time base."""
    arm = solution.arm
    return {
        "loopkin.arm": arm.name,
        "loopkin.branch": solution.branch,
        "loopkin.ik": solution.ik,
        "loopkin.orientation": solution.orientation_mode,
        "loopkin.joints": json.dumps(list(arm.joint_names)),
        "loopkin.frame": root_link(arm.model),
        "loopkin.world_from_base": json.dumps(np.asarray(arm.base.homogeneous).tolist()),
        "loopkin.time_base": f"stamp = {start_ns} ns + plan time t; JointTrajectory header.stamp = 0 (start on "
        "receipt), time_from_start = t",
    }


def write_rosbag(
    path: Path,
    solution: ArmSolution,
    *,
    start_ns: int = DEFAULT_START_NS,
    overwrite: bool = False,
) -> Path:
    """Write ``solution`` (one arm at the planning samples) as a rosbag2 folder ``path`` holding one MCAP file.

    ``start_ns`` [ns since the epoch] is plan time 0. The folder appears complete or not
    at all (written next to ``path`` under a temporary name, then renamed); an existing ``path`` is
    :class:`OutputExists` unless ``overwrite``, and even then only a rosbag2 folder (holding ``metadata.yaml``) is
    replaced.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    t_end = int(nanoseconds(solution.motion.t[-1]))
    if not (isinstance(start_ns, int) and start_ns >= 0 and start_ns + t_end <= MAX_START_NS):
        raise InvalidInput("start_time", f"{start_ns!r} ns", f"an integer number of ns since the epoch in "
                           f"[0, {MAX_START_NS - t_end}]")  # fmt: skip
    store = get_typestore(Stores.ROS2_JAZZY)
    messages = _messages(store, solution, start_ns)
    metadata = bag_metadata(solution, start_ns)

    def fill(folder: Path) -> None:
        writer = Writer(folder, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        for key, value in metadata.items():
            writer.set_custom_data(key, value)
        with writer:
            for topic, msgtype, batch in messages:
                connection = writer.add_connection(topic, msgtype, typestore=store)
                for stamp, message in batch:
                    writer.write(connection, stamp, store.serialize_cdr(message, msgtype))

    return write_folder_atomically(Path(path), fill, parameter="out", overwrite=overwrite)


def _messages(store: Any, solution: ArmSolution, start_ns: int) -> list[Any]:
    """[(topic, type, [(log time ns, message), …]), …] for the three topics."""
    types = store.types
    time, duration = types["builtin_interfaces/msg/Time"], types["builtin_interfaces/msg/Duration"]
    header = types["std_msgs/msg/Header"]
    arm, m = solution.arm, solution.motion
    names = list(arm.joint_names)
    position = solution.joint_positions
    t_ns = nanoseconds(m.t)
    stamps = start_ns + t_ns

    def stamp(ns: int) -> Any:
        return time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))

    point = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [
        point(positions=position[i], velocities=m.qd[i], accelerations=m.qdd[i], effort=solution.tau[i],
              time_from_start=duration(sec=int(t_ns[i] // 1_000_000_000), nanosec=int(t_ns[i] % 1_000_000_000)))
        for i in range(len(m))
    ]  # fmt: skip
    trajectory = types[TYPE_TRAJECTORY](header=header(stamp=stamp(0), frame_id=""), joint_names=names, points=points)

    joint_state = types[TYPE_JOINT_STATE]
    states = [
        (int(stamps[i]), joint_state(header=header(stamp=stamp(int(stamps[i])), frame_id=""), name=names,
                                     position=position[i], velocity=m.qd[i], effort=solution.tau[i]))
        for i in range(len(m))
    ]  # fmt: skip

    frame = root_link(arm.model)
    positions_base = arm.to_base(solution.samples.position)
    quaternions = _quaternions(path_rotations(solution), len(m))
    pose_stamped, pose = types["geometry_msgs/msg/PoseStamped"], types["geometry_msgs/msg/Pose"]
    point3, quaternion = types["geometry_msgs/msg/Point"], types["geometry_msgs/msg/Quaternion"]
    poses = [
        pose_stamped(header=header(stamp=stamp(int(stamps[i])), frame_id=frame),
                     pose=pose(position=point3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                               orientation=quaternion(x=float(r[0]), y=float(r[1]), z=float(r[2]), w=float(r[3]))))
        for i, (p, r) in enumerate(zip(positions_base, quaternions, strict=True))
    ]  # fmt: skip
    path = types[TYPE_PATH](header=header(stamp=stamp(start_ns), frame_id=frame), poses=poses)
    return [
        (TOPIC_TRAJECTORY, TYPE_TRAJECTORY, [(start_ns, trajectory)]),
        (TOPIC_PATH, TYPE_PATH, [(start_ns, path)]),
        (TOPIC_JOINT_STATES, TYPE_JOINT_STATE, states),
    ]


def write_folder_atomically(path: Path, fill: Any, *, parameter: str, overwrite: bool = False) -> Path:
    """Create folder ``path`` through ``fill(folder)`` (which must create ``folder``) so that ``path`` is either
    untouched or complete: ``fill`` works inside a temporary folder beside it
    (:func:`~loopkin.output.files.temporary_folder`, ``.NAME.PID.RANDOM.loopkin-tmp``; those of killed processes
    are removed by the next export into the same folder), renamed at the end.

    Without ``overwrite`` an existing ``path`` is refused (:class:`OutputExists`); a folder that appears between
    the check and the rename is refused too, unless it is empty (``rename`` replaces an empty folder). With
    ``overwrite`` only a rosbag2 folder (holding ``metadata.yaml``) is replaced, never a file or another folder.
    A write the OS refuses (a read-only folder, a full disk, a file-size limit) is :class:`OutputError`.
    """
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidInput(parameter, f"folder {parent} does not exist", "a path in an existing folder")
    if path.exists() or path.is_symlink():
        if not overwrite:
            raise OutputExists(parameter, str(path))
        if not (path.is_dir() and not path.is_symlink() and (path / "metadata.yaml").is_file()):
            raise InvalidInput(parameter, f"{path} exists and is not a rosbag2 folder",
                               "a new path, or an existing rosbag2 folder with overwriting allowed",
                               related=("force",))  # fmt: skip
    work = temporary_folder(path, parameter)
    try:
        staged = work / path.name  # the bag's MCAP file is named after its folder
        try:
            fill(staged)
        except OSError as error:
            raise OutputError(parameter, str(path), _reason(error)) from None
        except Exception as error:  # rosbags wraps the OS error of a write (WriterError from write_record)
            cause = error.__cause__ or error.__context__
            if not isinstance(cause, OSError):
                raise
            raise OutputError(parameter, str(path), _reason(cause)) from None
        replaced = work / "replaced"
        try:
            if overwrite and path.exists():
                os.rename(path, replaced)
        except OSError as error:
            raise OutputError(parameter, str(path), _reason(error)) from None
        try:
            os.rename(staged, path)
        except OSError:
            if replaced.exists():
                os.rename(replaced, path)
            raise OutputExists(parameter, str(path)) from None
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path


def _reason(error: OSError) -> str:
    return error.strerror or str(error)
