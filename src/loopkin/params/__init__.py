"""THE table of loopkin's request parameters: one row per parameter, from which the CLI options
(:meth:`Param.add_to`), the HTTP request fields and their OpenAPI descriptions (:meth:`Param.field`) and the
words of the errors (:attr:`Param.expected`, :data:`EXPECTED`) are made.

Spelling rule (one spelling per parameter): a parameter has one name, the Python keyword and the JSON field
(``vmax``, ``clothoid_length``, ``fit_samples``); its CLI option is that name with ``--`` in front and ``-`` for
``_`` (``--vmax``, ``--clothoid-length``, ``--fit-samples``); the corner points keep the paper's capitals (``B``,
``--B``). Old spellings stay accepted for one release as aliases, listed in :attr:`Param.aliases`: the CLI's
``--samples`` (now ``--fit-samples``: ``samples`` also means the sampled motion) and HTTP's ``speed`` (now
``slowdown``, as the CLI and the library spell it). An error names the parameter as it was given.

Each row holds: the name, its :class:`Kind` (type, bounds, choices, shape; how text is parsed, the JSON-schema
words), the default, the unit, a one-line help and the ``expected`` text of its errors. Help texts name other
parameters as ``{name}``; each front end writes them its own way (``--delta`` on the CLI, ``delta`` over HTTP).

Example
-------
>>> PARAMS["vmax"].flag, PARAMS["vmax"].default, PARAMS["vmax"].unit
('--vmax', 0.25, 'm/s')
>>> PARAMS["clothoid_length"].kind.schema()
{'minimum': 1e-09, 'maximum': 1000000.0}
>>> PARAMS["fit_samples"].flag, PARAMS["slowdown"].json_aliases
('--fit-samples', ('speed',))
"""

from __future__ import annotations

import math
import re

from loopkin.budget import DEFAULT_MAX_MEMORY, ENVIRONMENT, size_text
from loopkin.inputs import MAX_MAGNITUDE
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX
from loopkin.params.kinds import (
    Choice,
    EpochTime,
    FilePath,
    Flag,
    Floats,
    Kind,
    Names,
    Number,
    Pairs,
    Points,
    Size,
    Texts,
    Whole,
    parse_float,
    parse_floats,
    parse_swept,
    parse_whole,
)
from loopkin.params.names import (
    ALL_ARMS,
    ARM_ALIASES,
    ARM_NAMES,
    COMPARE_STRATEGIES,
    arm_name,
    compare_strategies,
    corner_strategies,
)
from loopkin.params.row import Param, flag
from loopkin.paths.corners import TRANSITIONS

#: The smallest clothoid length [m] and peak clothoid jerk [m/s³] accepted: far below any cell's, far above where
#: the clothoid's series overflow (1e-300 m and 1e-200 m/s³ did).
MIN_CLOTHOID_LENGTH = 1e-9
MIN_JERK = 1e-6
#: The slowest tool speed accepted [m/s]: with legs of at most 3.5e6 m (coordinates within ±1e6 m) the paper's
#: t_BM⁹ stays below 1e113, far inside the float range (v = 1e-300 m/s overflowed it; compare gave an empty table).
MIN_SPEED = 1e-6
STRATEGIES = corner_strategies()
ONE_ARM = ("branch", "base", "limits", "ik", "orientation", "tool_rpy", "hold", "home")

#: A value that starts with a minus sign and then a number: a value, never an option (``--B -0.1,0,1``,
#: ``--waypoints "-0.1,0.4,0.9;…"``, ``--radius -1:1:3``); every loopkin option starts with ``--``.
NEGATIVE_VALUE = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)


_M = "a finite number > 0 [m]"
_ROWS = (
    Param("B", Floats(), "start point B, world frame", "three numbers x,y,z [m]", "m", PAPER_B, metavar="X,Y,Z"),
    Param("M", Floats(), "corner point M, world frame", "three numbers x,y,z [m]", "m", PAPER_M, metavar="X,Y,Z"),
    Param("E", Floats(), "end point E, world frame", "three numbers x,y,z [m]", "m", PAPER_E, metavar="X,Y,Z"),
    Param(
        "delta",
        Number(),
        f"distance M to loop centre O1 (neither this nor {{radius}}: {PAPER_DELTA} m)",
        _M,
        "m",
        metavar="D",
    ),
    Param("radius", Number(), "loop radius R, instead of {delta}", _M, "m", metavar="R"),
    Param(
        "vmax",
        Number(MIN_SPEED, closed=True),
        "loop speed v_max",
        f"a finite number from {MIN_SPEED:g} to {MAX_MAGNITUDE:g} [m/s]",
        "m/s",
        PAPER_VMAX,
        metavar="V",
        arm_default=True,
    ),
    Param("dt", Number(), "sample period", "a finite number > 0 [s]", "s", DEFAULT_DT, metavar="DT"),
    Param(
        "waypoints",
        Points(),
        "a polyline instead of {B}, {M}, {E}: at least three waypoints",
        "a list of at least three points [[x, y, z], …] [m] or null",
        "m",
        metavar="X,Y,Z;X,Y,Z;…",
    ),
    Param(
        "corners",
        Names(corner_strategies),
        f"corner strategy, one for every corner or one each: {', '.join(STRATEGIES)}",
        f"a strategy for every corner ({', '.join(STRATEGIES)}) or a list, one per corner",
        "",
        "loop",
        metavar="S,S,…",
    ),
    Param(
        "tolerance",
        Number(),
        "blend size: largest distance from the corner point (or {radius})",
        f"{_M} or null",
        "m",
        metavar="EPS",
    ),
    Param(
        "transition",
        Choice(TRANSITIONS),
        "clothoids between straights and arcs of loops and blends",
        " or ".join(TRANSITIONS),
        "",
        "none",
        arm_default=True,
    ),
    Param(
        "clothoid_length",
        Number(MIN_CLOTHOID_LENGTH, closed=True),
        "clothoid length (default min(R, R·Θ/2))",
        f"a finite number from {MIN_CLOTHOID_LENGTH:g} to {MAX_MAGNITUDE:g} [m] or null",
        "m",
        metavar="L",
    ),
    Param(
        "jerk_max",
        Number(MIN_JERK, closed=True),
        "peak jerk on the clothoids, instead of {clothoid_length}",
        f"a finite number from {MIN_JERK:g} to {MAX_MAGNITUDE:g} [m/s³] or null",
        "m/s³",
        metavar="J",
    ),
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
    Param(
        "fit_samples",
        Whole(10),
        "samples along the path for the closed-form bounds",
        "a whole number of at least 10 (samples along the path)",
        "",
        1500,
        metavar="N",
        cli_aliases=("samples",),
    ),
    Param(
        "jerk_impulses",
        Choice(("infeasible", "ignore")),
        "where acceleration jumps and a joint has a jerk "
        "limit: no speed is feasible (infeasible), or the jerk limit applies between the jumps only (ignore)",
        "infeasible or ignore",
        "",
        "infeasible",
    ),
    Param(
        "speed_law",
        Choice(("paper", "fastest")),
        "speed law along the path: the paper's (constant {vmax}) or "
        "the time-optimal one under the arm's limits (solve and fit)",
        "paper or fastest",
        "",
        "paper",
    ),
    Param(
        "corner_speed",
        Number(),
        "fastest law: pass every loop corner M at this tool speed, both passages",
        "a finite number > 0 [m/s], at most what the limits allow at M, with speed_law fastest",
        "m/s",
        metavar="V",
    ),
    Param(
        "corner_hold",
        Number(),
        "fastest law: hold {corner_speed} over this length of the legs on each side of M",
        "a finite number > 0 [m], at most the straight leg next to M, with corner_speed",
        "m",
        metavar="D",
    ),
    Param(
        "tool_speed_max",
        Number(),
        "fastest law: bound on the tool speed",
        "a finite number > 0 [m/s], with speed_law fastest",
        "m/s",
        metavar="V",
    ),
    Param(
        "tool_acc_max",
        Number(),
        "fastest law: bound on the tool's acceleration |a| (held everywhere, not only at gridpoints)",
        "a finite number > 0 [m/s²], with speed_law fastest",
        "m/s²",
        metavar="A",
    ),
    Param(
        "strategies",
        Names(compare_strategies),
        "corner strategies to compare (default all)",
        f"a list of corner strategies among {', '.join(COMPARE_STRATEGIES)}, or null (all)",
        metavar="S,S,…",
    ),
    Param(
        "radii",
        Floats(tuple(range(1, 101)), "1 to 100 radii R1,R2,… in metres"),
        "loop radii for the radius sweep (default 9, 0.25 to 4 × the plan's R)",
        "a list of 1 to 100 loop radii [m], each a finite number > 0, or null",
        "m",
        metavar="R,R,…",
    ),
    Param(
        "objective",
        Choice(("vmax", "manipulability")),
        "maximise the fastest feasible speed (vmax) or the smallest manipulability",
        "vmax or manipulability",
        "",
        "vmax",
    ),
    Param(
        "reach",
        Number(0.0, closed=True),
        "search x, y, z within this distance of {base} or the default base",
        "a finite number >= 0 [m]",
        "m",
        0.15,
        metavar="D",
    ),
    Param(
        "yaw_range",
        Number(0.0, closed=True),
        "search yaw within this angle of the base's",
        "a finite number >= 0 [rad]",
        "rad",
        math.pi / 2,
        metavar="A",
    ),
    Param(
        "seed",
        Whole(0, 2**32 - 1, checked=False),
        "seed of the differential evolution",
        "a whole number from 0 to 4294967295",
        "",
        0,
        metavar="SEED",
    ),
    Param(
        "maxiter",
        Whole(1, 1000),
        "generations of the differential evolution",
        "a whole number from 1 to 1000",
        "",
        12,
        metavar="N",
    ),
    Param(
        "popsize",
        Whole(1, 1000),
        "population per searched dimension",
        "a whole number from 1 to 1000",
        "",
        6,
        metavar="K",
    ),
    Param(
        "format",
        Choice(("rosbag", "urscript", "csv")),
        "rosbag: a rosbag2 folder (MCAP) for ROS 2; urscript: a "
        "servoj program for UR arms; csv: the solve CSV at {rate}",
        "rosbag, urscript or csv",
    ),
    Param(
        "rate",
        Number(),
        "csv: controller rate, solved exactly",
        "a finite number > 0 [Hz] (format csv only)",
        "Hz",
        metavar="HZ",
    ),
    Param(
        "start_time",
        EpochTime(),
        "rosbag: plan time 0 as seconds since the epoch (default 1)",
        "a finite number of seconds >= 0 (format rosbag only)",
        "s",
        metavar="S",
    ),
    Param(
        "lookahead_time",
        Number(),
        "urscript: servoj lookahead_time (UR allows 0.03-0.2)",
        "a finite number > 0 [s] (format urscript only)",
        "s",
        0.05,
        metavar="S",
    ),
    Param(
        "gain",
        Number(),
        "urscript: servoj gain (UR allows 100-2000)",
        "a finite number > 0 (format urscript only)",
        "",
        500.0,
        metavar="K",
    ),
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
    Param(
        "slowdown",
        Number(),
        "play K times slower than real time (2: half speed)",
        f"a finite number in (0, {MAX_MAGNITUDE:g}] (slow-down factor)",
        "",
        1.0,
        metavar="K",
        json_aliases=("speed",),
    ),
    Param(
        "max_memory",
        Size(),
        f"memory budget: refuse what would need more (e.g. 8G; default ${ENVIRONMENT} or "
        f"{size_text(DEFAULT_MAX_MEMORY)}; CLI only, the service reads ${ENVIRONMENT})",
        "a size in bytes, or with a unit K, M, G or T (powers of 1024), e.g. 4G",
        "bytes",
        metavar="SIZE",
    ),
)
PARAMS: dict[str, Param] = {p.name: p for p in _ROWS}

_BOUND = "a finite number > 0 [rad or m per s^k, N·m or N] or null (not limited)"
#: What each request field accepts, in the words of the library's errors (for type errors found by pydantic):
#: every row of the table under its name and its old spellings, and the fields of a limits table.
EXPECTED: dict[str, str] = {
    **{name: p.expected for p in _ROWS for name in (p.name, *p.json_aliases)},
    "samples": "true or false",
    "validate": "true or false",
    "radius_sweep": "true or false",
    "limits.joints.*": "a row's keys among joint, kind, lower, upper, velocity, acceleration, jerk, effort, units",
    "limits.joints.*.joint": "a joint name of the arm (GET /arms/{name}/limits)",
    "limits.joints.*.kind": "the joint's kind, revolute or prismatic, or none",
    "limits.joints.*.units": "the joint's units as GET /arms/{name}/limits gives them, or none",
    **{f"limits.joints.*.{end}": "a finite number [rad or m] or null (not limited)" for end in ("lower", "upper")},
    **{f"limits.joints.*.{q}": _BOUND for q in ("velocity", "acceleration", "jerk", "effort")},
    "limits.sources": "quantity → text, quantities among position, velocity, acceleration, jerk, effort",
}


__all__ = [
    "ALL_ARMS", "ARM_ALIASES", "ARM_NAMES", "COMPARE_STRATEGIES", "EXPECTED", "MIN_CLOTHOID_LENGTH", "MIN_JERK",
    "MIN_SPEED", "NEGATIVE_VALUE", "ONE_ARM", "PARAMS", "STRATEGIES", "Choice", "EpochTime", "Flag", "Floats",
    "Kind", "Names", "Number", "Param", "Points", "Whole", "arm_name", "compare_strategies", "corner_strategies",
    "flag", "parse_float", "parse_floats", "parse_swept", "parse_whole",
]  # fmt: skip
