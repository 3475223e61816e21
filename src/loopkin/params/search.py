"""The rows of ``compare`` (its strategies and swept radii) and ``place`` (the base search: objective, reach, yaw
range and the differential evolution's seed, generations and population)."""

from __future__ import annotations

import math

from loopkin.params.kinds import (
    Choice,
    Floats,
    Names,
    Number,
    Whole,
)
from loopkin.params.names import COMPARE_STRATEGIES, compare_strategies
from loopkin.params.row import Param

SEARCH_ROWS = (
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
)
