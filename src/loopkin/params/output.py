"""The rows of what the outputs take: the export's format and its per-format options (``EXPORT_ROWS``), the
replay's slow-down and the memory budget of every command (``OUTPUT_ROWS``)."""

from __future__ import annotations

from loopkin.budget import DEFAULT_MAX_MEMORY, ENVIRONMENT, size_text
from loopkin.inputs import MAX_MAGNITUDE
from loopkin.params.kinds import (
    Choice,
    EpochTime,
    Number,
    Size,
)
from loopkin.params.row import Param

EXPORT_ROWS = (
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
)

OUTPUT_ROWS = (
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
