"""How fast, where, and which corner: the fastest feasible speed in closed form (:func:`fit`), the base placement
that maximises it (:func:`place`), the corner strategies compared (:func:`compare`) and the loop radius swept
(:func:`radius_sweep`).

One room per idea: :mod:`~loopkin.feasibility.motion` (the speed-free joint motion u = v·t and its closed-form
speed bounds, the dry-run solve), :mod:`~loopkin.feasibility.fit` (with :mod:`~loopkin.feasibility.fit_result`,
what it returns, and :mod:`~loopkin.feasibility.refine`, its minimum between the samples),
:mod:`~loopkin.feasibility.place`, :mod:`~loopkin.feasibility.compare`, :mod:`~loopkin.feasibility.sweep` and
:mod:`~loopkin.feasibility.report` (the four together, as one record). Every public name is importable from here,
as before the split (``from loopkin.feasibility import fit``).
"""

from __future__ import annotations

from loopkin.feasibility.compare import (
    COMPARE_PER_SEGMENT,
    COMPARE_SAMPLES,
    PASS_TOL,
    STRATEGIES,
    Comparison,
    Metrics,
    compare,
    corner_plans,
    strategy_metrics,
)
from loopkin.feasibility.fit import ACCURACY, QUANTITY_ORDER, ROUND_DOWN, fit
from loopkin.feasibility.fit_result import Binding, Fit, base_record, json_number
from loopkin.feasibility.motion import (
    MIN_PER_PIECE,
    UnitMotion,
    dry_run,
    fit_times,
    speed_bounds,
    unit_motion,
)
from loopkin.feasibility.place import (
    OBJECTIVES,
    PLACE_CONDITION_LIMIT,
    PLACE_SAMPLES,
    Placement,
    PlaceResult,
    min_manipulability,
    place,
)
from loopkin.feasibility.refine import REFINE_MAX, REFINE_WITHIN, REFINE_XTOL
from loopkin.feasibility.report import FeasibilityReport, LawProfile
from loopkin.feasibility.sweep import RadiusSweep, radius_sweep
from loopkin.fit_grid import FIT_SAMPLES, JERK_IMPULSES
from loopkin.geometry import polyline_distance

#: The old name of :func:`dry_run` (a dry-run solve of the tool task on the path's first sample), kept one release.
check_task = dry_run

__all__ = [
    "ACCURACY",
    "COMPARE_PER_SEGMENT",
    "COMPARE_SAMPLES",
    "FIT_SAMPLES",
    "JERK_IMPULSES",
    "MIN_PER_PIECE",
    "OBJECTIVES",
    "PASS_TOL",
    "PLACE_CONDITION_LIMIT",
    "PLACE_SAMPLES",
    "QUANTITY_ORDER",
    "REFINE_MAX",
    "REFINE_WITHIN",
    "REFINE_XTOL",
    "ROUND_DOWN",
    "STRATEGIES",
    "Binding",
    "Comparison",
    "FeasibilityReport",
    "Fit",
    "LawProfile",
    "Metrics",
    "PlaceResult",
    "Placement",
    "RadiusSweep",
    "UnitMotion",
    "base_record",
    "check_task",
    "compare",
    "corner_plans",
    "dry_run",
    "fit",
    "fit_times",
    "json_number",
    "min_manipulability",
    "place",
    "polyline_distance",
    "radius_sweep",
    "speed_bounds",
    "strategy_metrics",
    "unit_motion",
]
