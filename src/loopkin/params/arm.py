"""The rows of the arm: which arm, its IK branch, base, solver and tool task (``ARM_ROWS``), and an arm of the
user's own: its URDF, tool frame, locked and held joints, home pose and limits file (``ARM_FILE_ROWS``)."""

from __future__ import annotations

from loopkin.params.kinds import (
    Choice,
    FilePath,
    Floats,
    Kind,
    Pairs,
    Texts,
)
from loopkin.params.names import ALL_ARMS, ARM_ALIASES, ARM_NAMES
from loopkin.params.row import Param

#: The options that apply to one arm only (refused with ``arm all``).
ONE_ARM = ("branch", "base", "limits", "ik", "orientation", "tool_rpy", "hold", "home")

ARM_ROWS = (
    Param(
        "arm",
        Choice((*ARM_NAMES, ALL_ARMS), ARM_ALIASES),
        f"which arm ({ALL_ARMS}: the paper's three side by side; `loopkin arms` lists them)",
        "an arm name (GET /arms)",
        "",
        ALL_ARMS,
    ),
    Param(
        "branch",
        Kind(),
        "IK branch to keep along the path (one arm; default: the paper's or the home pose's)",
        "an IK branch name of the arm (GET /arms) or null",
        metavar="NAME",
    ),
    Param(
        "base",
        Floats((3, 4, 6), "X,Y,Z or X,Y,Z,YAW or X,Y,Z,ROLL,PITCH,YAW (m, rad)"),
        "base position and turn about z, or roll, pitch, yaw (one arm; default: the arm's default base)",
        "x,y,z or x,y,z,yaw or x,y,z,roll,pitch,yaw [m, rad] or null",
        "m, rad",
        metavar="X,Y,Z[,YAW|,R,P,Y]",
    ),
    Param(
        "ik",
        Choice(("analytic", "numerical")),
        "IK solver (one arm; default: the closed form where the arm has one for the task)",
        "analytic, numerical or null",
    ),
    Param(
        "orientation",
        Choice(("fixed", "axis", "free")),
        "tool task: hold the orientation (default for >= 6 joints), only the tool z axis, or position only (one arm)",
        "fixed, axis, free or null",
    ),
    Param(
        "tool_rpy",
        Floats((3,), "three angles ROLL,PITCH,YAW in radians"),
        "tool orientation to hold, roll, "
        "pitch, yaw in the world frame (default: z against the corner's upward normal, x along B->M)",
        "three angles roll, pitch, yaw [rad] or null",
        "rad",
        metavar="R,P,Y",
    ),
)

ARM_FILE_ROWS = (
    Param(
        "urdf",
        FilePath(),
        "a fixed-base serial arm's URDF (instead of {arm})",
        "a URDF file whose meshes resolve",
        metavar="PATH",
    ),
    Param(
        "tool_frame",
        Kind(),
        "the URDF's tool frame (link or frame name)",
        "a link or frame of the URDF",
        metavar="NAME",
    ),
    Param(
        "lock",
        Pairs(),
        "remove a joint, fixed at VALUE [rad or m] (repeatable)",
        "JOINT=VALUE, a joint of the URDF and a finite value [rad or m]",
    ),
    Param(
        "package_dir",
        Texts(),
        "folder that package:// mesh paths resolve against, besides the URDF's own (repeatable)",
        "a folder",
        metavar="DIR",
    ),
    Param(
        "hold",
        Pairs(),
        "redundancy: hold this joint at VALUE [rad or m] (repeatable, held in this order, "
        "before the arm's own hold list; also for the example-robot-data arms; default: the arm's own list at "
        "its home values, hold_order in `loopkin arms --json`)",
        "an object joint → value [rad or m] (held first, in the order given) or null",
    ),
    Param(
        "home",
        Pairs(),
        "set a joint of the home configuration (the IK's start; the default base follows it; "
        "repeatable; also for the example-robot-data arms)",
        "an object joint → value [rad or m] or null",
    ),
    Param(
        "limits",
        FilePath(),
        "joint limits file (TOML, one table per joint) merged over the URDF's and loopkin's own (one arm)",
        "a limits table as GET /arms/{name}/limits gives it: {joints: [{joint, "
        "lower, upper, velocity, acceleration, jerk, effort}, …], sources} (numbers in the joint's units; null: "
        "not limited)",
        metavar="FILE",
    ),
)
