"""THE table of loopkin's request parameters: one row per parameter, from which the CLI options
(:meth:`Param.add_to`), the HTTP request fields and their OpenAPI descriptions (:meth:`Param.field`) and the
words of the errors (:attr:`Param.expected`, :data:`EXPECTED`) are made.

Spelling rule (one spelling per parameter): a parameter has one name, the Python keyword and the JSON field
(``vmax``, ``clothoid_length``, ``fit_samples``); its CLI option is that name with ``--`` in front and ``-`` for
``_`` (``--vmax``, ``--clothoid-length``, ``--fit-samples``); the corner points keep the paper's capitals (``B``,
``--B``). Old spellings stay accepted for one release as aliases, listed in :attr:`Param.aliases`: the CLI's
``--samples`` (now ``--fit-samples``: ``samples`` also means the sampled motion) and HTTP's ``speed`` (now
``slowdown``, as the CLI and the library spell it). An error names the parameter as it was given.

The rows live by idea: :mod:`~loopkin.params.path` (the corner, the loop, the speed, the polyline),
:mod:`~loopkin.params.arm` (the arm, its IK task, an arm of one's own), :mod:`~loopkin.params.speed` (fit and the
speed law), :mod:`~loopkin.params.search` (compare and place), :mod:`~loopkin.params.output` (export, replay, the
memory budget) and :mod:`~loopkin.params.serve` (``loopkin serve``'s settings, not request parameters:
:data:`SERVE_PARAMS`, outside :data:`PARAMS`); this module joins them into one table.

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

import re

from loopkin.params.arm import ARM_FILE_ROWS, ARM_ROWS, ONE_ARM
from loopkin.params.kinds import (
    Choice,
    EpochTime,
    Flag,
    Floats,
    Kind,
    Names,
    Number,
    Points,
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
from loopkin.params.output import EXPORT_ROWS, OUTPUT_ROWS
from loopkin.params.path import MIN_CLOTHOID_LENGTH, MIN_JERK, MIN_SPEED, PATH_ROWS, STRATEGIES
from loopkin.params.row import Param, flag
from loopkin.params.search import SEARCH_ROWS
from loopkin.params.serve import SERVE_PARAMS
from loopkin.params.speed import SPEED_ROWS

#: A value that starts with a minus sign and then a number: a value, never an option (``--B -0.1,0,1``,
#: ``--waypoints "-0.1,0.4,0.9;…"``, ``--radius -1:1:3``); every loopkin option starts with ``--``.
NEGATIVE_VALUE = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)

#: Every request parameter's row, in the table's order.
_ROWS = (*PATH_ROWS, *ARM_ROWS, *SPEED_ROWS, *SEARCH_ROWS, *EXPORT_ROWS, *ARM_FILE_ROWS, *OUTPUT_ROWS)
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
    "ALL_ARMS",
    "ARM_ALIASES",
    "ARM_NAMES",
    "COMPARE_STRATEGIES",
    "EXPECTED",
    "MIN_CLOTHOID_LENGTH",
    "MIN_JERK",
    "MIN_SPEED",
    "NEGATIVE_VALUE",
    "ONE_ARM",
    "PARAMS",
    "SERVE_PARAMS",
    "STRATEGIES",
    "Choice",
    "EpochTime",
    "Flag",
    "Floats",
    "Kind",
    "Names",
    "Number",
    "Param",
    "Points",
    "Whole",
    "arm_name",
    "compare_strategies",
    "corner_strategies",
    "flag",
    "parse_float",
    "parse_floats",
    "parse_swept",
    "parse_whole",
]
