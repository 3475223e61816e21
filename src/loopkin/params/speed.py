"""The rows of how fast: the closed-form fit's samples and jerk rule, and the speed law along the path (the
paper's or the fastest one, its corner speed and hold, its tool-speed bound)."""

from __future__ import annotations

from loopkin.fit_grid import DEFAULT_JERK_IMPULSES, FIT_MIN_SAMPLES, FIT_SAMPLES, JERK_IMPULSES
from loopkin.params.kinds import (
    Choice,
    Number,
    Whole,
)
from loopkin.params.row import Param

SPEED_ROWS = (
    Param(
        "fit_samples",
        Whole(FIT_MIN_SAMPLES),
        "samples along the path for the closed-form bounds",
        f"a whole number of at least {FIT_MIN_SAMPLES} (samples along the path)",
        "",
        FIT_SAMPLES,
        metavar="N",
        cli_aliases=("samples",),
    ),
    Param(
        "jerk_impulses",
        Choice(JERK_IMPULSES),
        "where acceleration jumps and a joint has a jerk "
        "limit: no speed is feasible (infeasible), or the jerk limit applies between the jumps only (ignore)",
        " or ".join(JERK_IMPULSES),
        "",
        DEFAULT_JERK_IMPULSES,
    ),
    Param(
        "speed_law",
        Choice(("paper", "fastest")),
        "speed law along the path: the paper's (constant {vmax}) or the time-optimal one under the arm's limits",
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
)
