"""The rows of the path: the paper's corner B, M, E and its loop (Δ or R), the speed, the sampling, and a
polyline's waypoints, corner strategies, blend tolerance and clothoid transitions (every command that plans)."""

from __future__ import annotations

from loopkin.inputs import MAX_MAGNITUDE
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX
from loopkin.params.kinds import (
    Choice,
    Floats,
    Names,
    Number,
    Points,
)
from loopkin.params.names import corner_strategies
from loopkin.params.row import Param
from loopkin.paths.corners import TRANSITIONS

#: The smallest clothoid length [m] and peak clothoid jerk [m/s³] accepted: far below any cell's, far above where
#: the clothoid's series overflow (1e-300 m and 1e-200 m/s³ did).
MIN_CLOTHOID_LENGTH = 1e-9
MIN_JERK = 1e-6
#: The slowest tool speed accepted [m/s]: with legs of at most 3.5e6 m (coordinates within ±1e6 m) the paper's
#: t_BM⁹ stays below 1e113, far inside the float range (v = 1e-300 m/s overflowed it; compare gave an empty table).
MIN_SPEED = 1e-6
STRATEGIES = corner_strategies()

_M = "a finite number > 0 [m]"
PATH_ROWS = (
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
)
