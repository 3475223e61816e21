"""Polylines: waypoints W0 … W(n−1) with a strategy at every corner (loop, blend, stop), as one :class:`Plan`.

Legs are named ``leg1`` … ``leg(n−1)``, corners ``c1`` … ``c(n−2)`` (corner ck at waypoint Wk) and the pieces of
a corner ``ck.MT1``, ``ck.arc``, ``ck.T2M`` (a loop), ``ck.arc`` (a blend), with ``ck.clothoid1`` / ``ck.clothoid2``
around the arc when the transitions are clothoids. Each corner is built by its strategy object
(:mod:`loopkin.paths.strategies`); each leg's law follows from the speeds its end corners ask for
(:meth:`~loopkin.paths.strategies.CornerStrategy.leg_speed`): 0 at the path's ends and at stops, v_max at loops
and blends (see :mod:`loopkin.paths.timing`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from loopkin.errors import DegenerateCorner, InvalidInput
from loopkin.geometry import MIN_SEGMENT_LENGTH, CornerGeometry
from loopkin.inputs import FloatArray, as_points, as_positive, renamed_keyword
from loopkin.paths.corners import Turn, as_line
from loopkin.paths.path import Path, Piece
from loopkin.paths.plan import Plan, PlanView
from loopkin.paths.segments import Line
from loopkin.paths.strategies import (
    DEFAULT_DELTA,
    DEFAULT_TOLERANCE,
    TRANSITIONS,
    BuiltCorner,
    Corner,
    CornerSite,
    CornerStrategy,
    PolylineOptions,
    strategy,
)
from loopkin.paths.timing import Braking, Constant, SpeedLaw, StartUp

#: The most waypoints a polyline may have.
MAX_WAYPOINTS = 1000
#: The plan type of a polyline (kept as a name: every plan is a :class:`~loopkin.paths.plan.Plan`).
PolylinePlan = Plan


@dataclass(frozen=True)
class Naming:
    """How the pieces are named and the legs written: legs ``leg1`` … and corner pieces ``c1.MT1`` …, or the
    given ``legs`` and unprefixed corner pieces (the paper's BM, MT1, arc, T2M, ME). ``last_leg_backwards``: the
    last leg's direction is written as minus the unit vector from its end to its start (the paper's −d̂ of Eq. 4,
    whose signed zeros its outputs carry) instead of the unit vector from its start to its end."""

    legs: tuple[str, ...] = ()
    prefixed: bool = True
    last_leg_backwards: bool = False

    def line(self, j: int, count: int, start: FloatArray, end: FloatArray) -> Line:
        """The straight of leg ``j`` (1-based) of ``count`` from ``start`` to ``end`` (3,) [m]."""
        if not (self.last_leg_backwards and j == count):
            return as_line(start, end)
        back = start - end
        length = float(np.linalg.norm(back))
        return Line.between(start, end, -(back / length), length)

    def leg(self, j: int) -> str:
        """Name of leg ``j`` (1-based)."""
        return self.legs[j - 1] if self.legs else f"leg{j}"

    def prefix(self, k: int) -> str:
        """Prefix of corner ``k``'s pieces."""
        return f"c{k}." if self.prefixed else ""


#: The piece names of every general polyline: leg1 …, c1.MT1 ….
POLYLINE_NAMING = Naming()


@renamed_keyword("v_max", "vmax")
def plan_polyline(
    waypoints: Any,
    corners: str | Sequence[str] = "loop",
    *,
    vmax: float,
    delta: float | None = None,
    radius: float | None = None,
    tolerance: float | None = None,
    transition: str = "none",
    clothoid_length: float | None = None,
    jerk_max: float | None = None,
) -> PolylinePlan:
    """Plan the polyline through ``waypoints`` with a strategy at every corner, at speed ``vmax``.

    Each leg's law follows from the speeds at its ends (the paper's start-up half, braking half, full rest-to-rest
    profile, or constant speed); loops and blends run at ``v_max``; a stop comes to rest at its corner.

    Parameters
    ----------
    waypoints : array_like, shape (n, 3)
        The polyline's points W0 … W(n−1) [m], world frame, n ≥ 3; corner k is at waypoint Wk.
    corners : str or sequence of str
        ``"loop"``, ``"blend"`` or ``"stop"`` for every corner, or one per corner (n − 2 of them).
    vmax : float
        Speed v_max on loops and blends and the peak speed of the legs [m/s], > 0 (``v_max=``, its old spelling,
        still works for one release with a :class:`DeprecationWarning`).
    delta, radius : float, optional
        Loop size: |MO1| or the radius [m] (default Δ = 0.02 m); ``radius`` also sizes blends.
    tolerance : float, optional
        Blend size: the largest distance from the corner point [m] (default 0.005 m).
    transition : str
        ``"none"`` or ``"clothoid"``: clothoids between straights and arcs, so the acceleration never jumps.
    clothoid_length : float, optional
        Clothoid length L [m] (default min(R, RΘ/2)); or ``jerk_max`` [m/s³], the peak jerk on the clothoids.
    jerk_max : float, optional
        Peak jerk on the clothoids [m/s³], instead of ``clothoid_length``; must exceed v³/R².

    Returns
    -------
    PolylinePlan
        The plan: ``sample(t)``, ``sample_uniform(dt)``, ``duration`` [s], ``length`` [m], ``acceleration_jumps``,
        ``with_vmax(v)``; segment names ``leg1`` …, ``c1.arc`` ….

    Raises
    ------
    InvalidInput
        Fewer than three waypoints, an unknown strategy, the wrong number of strategies, a leg too short for its
        law, a clothoid too long or a jerk bound too low; the message names the corner or leg.
    DegenerateCorner
        Consecutive duplicate waypoints, or a loop or blend at a corner whose legs are collinear.

    Examples
    --------
    >>> from loopkin.paths.polyline import plan_polyline
    >>> plan = plan_polyline([(0, 0, 1), (0.1, 0, 1), (0.1, 0.1, 1), (0.2, 0.1, 1)], ["loop", "stop"], vmax=0.1)
    >>> round(plan.length, 6), len(plan.acceleration_jumps) > 0
    (0.394928, True)
    """
    points = as_points("waypoints", waypoints, min_count=3)
    if len(points) > MAX_WAYPOINTS:
        raise InvalidInput("waypoints", f"{len(points)} waypoints", f"at most {MAX_WAYPOINTS}")
    count = len(points) - 2
    strategies = (corners,) * count if isinstance(corners, str) else tuple(corners)
    if len(strategies) != count:
        raise InvalidInput(
            "corners", f"{len(strategies)} strategies for {count} corners", f"one strategy, or {count} (one per corner)"
        )
    for k, s in enumerate(strategies, start=1):
        strategy(s, f"c{k}")
    if transition not in TRANSITIONS:
        raise InvalidInput("transition", f"unknown transition {transition!r}", " or ".join(TRANSITIONS))
    for name, value in (("delta", delta), ("radius", radius), ("tolerance", tolerance)):
        if value is not None:
            as_positive(name, value, "m")
    if delta is not None and radius is not None:
        raise InvalidInput("delta", "both delta and radius given", "either delta or radius for the loops")
    if tolerance is not None and radius is not None:
        raise InvalidInput("tolerance", "both tolerance and radius given", "either tolerance or radius for blends")
    if clothoid_length is not None and jerk_max is not None:
        raise InvalidInput("jerk_max", "both clothoid_length and jerk_max given", "one of them")
    if transition == "none" and (clothoid_length is not None or jerk_max is not None):
        raise InvalidInput(
            "transition", "clothoid_length / jerk_max given without clothoid transitions", "transition clothoid"
        )
    clothoid_length = None if clothoid_length is None else as_positive("clothoid_length", clothoid_length, "m")
    jerk_max = None if jerk_max is None else as_positive("jerk_max", jerk_max, "m/s³")
    options = PolylineOptions(
        corners=strategies,
        v_max=as_positive("vmax", vmax, "m/s"),
        delta=delta,
        radius=radius,
        tolerance=tolerance,
        transition=transition,
        clothoid_length=clothoid_length,
        jerk_max=jerk_max,
    )
    try:  # a clothoid far too short (or a jerk far too low) overflows the float range of its rates
        plan = build_plan(points, options)
        plan.acceleration_jumps  # noqa: B018 (evaluates every join: the rates there must be finite)
    except (OverflowError, ZeroDivisionError):
        name, value = ("jerk_max", jerk_max) if jerk_max is not None else ("clothoid_length", clothoid_length)
        raise InvalidInput(
            name,
            f"{name}={value!r} gives clothoids whose curvature rates overflow the float range",
            f"a larger {name} (or the default)",
        ) from None
    return plan


def _leg_pieces(name: str, line: Line, v0: float, v1: float, v: float) -> list[Piece]:
    """The pieces of leg ``name`` along ``line`` between the speeds ``v0`` and ``v1`` (each 0 or ``v``) [m/s]."""
    start, end, length = line.origin, line.end, line.length
    law: SpeedLaw
    if v0 and v1:
        return [Piece(name, line, Constant(v, length))]
    if v0 or v1:
        law = Braking.over(length, v) if v0 else StartUp.over(length, v)
        return [Piece(name, line, law)]
    mid = start + 0.5 * length * line.direction  # rest to rest: start-up half, then braking half
    return [
        Piece(name, as_line(start, mid), StartUp.over(0.5 * length, v)),
        Piece(name, as_line(mid, end), Braking.over(0.5 * length, v)),
    ]


class PolylineView(PlanView):
    """The general polyline's view: :class:`~loopkin.paths.plan.PlanView`'s documents, re-planned by
    :func:`replan`."""

    def with_vmax(self, plan: Plan, vmax: float) -> Plan:
        """The same geometry (every loop and blend keeps its R and clothoid length) at another speed [m/s]."""
        return replan(plan, vmax)


#: The view of every general polyline.
POLYLINE_VIEW = PolylineView()


def replan(plan: Plan, v_max: float) -> Plan:
    """``plan``'s waypoints, corners and sizes (every loop and blend keeps its R and clothoid length) planned at
    another speed ``v_max`` [m/s]."""
    options = replace(plan.options, v_max=as_positive("vmax", v_max, "m/s"))
    return build_plan(plan.waypoints, options, plan.sizes)


def build_plan(
    points: FloatArray,
    options: PolylineOptions,
    sizes: Sequence[tuple[float, float] | None] | None = None,
    naming: Naming = POLYLINE_NAMING,
    view: PlanView = POLYLINE_VIEW,
    fitted: Sequence[CornerGeometry | None] | None = None,
) -> Plan:
    """The :class:`Plan` through checked ``points`` (n, 3) [m]: each corner built by its strategy (keeping
    ``sizes[k − 1]``, the (R, L) [m] of corner k, when given), the legs timed between the speeds their end corners
    ask for, the pieces named by ``naming``; the plan presents itself through ``view``. ``fitted[k − 1]``: corner
    k's loop geometry when the caller has fitted it already (the paper's plan)."""
    v = options.v_max
    n = len(points)
    for j in range(n - 1):
        gap = float(np.linalg.norm(points[j + 1] - points[j]))
        if gap < MIN_SEGMENT_LENGTH:
            raise DegenerateCorner(
                "waypoints",
                f"waypoints {j} and {j + 1} coincide ({gap:.3g} m apart)",
                f"consecutive waypoints at least {MIN_SEGMENT_LENGTH:g} m apart",
            )
    sites: list[CornerSite] = []
    chosen: list[CornerStrategy] = []
    built: list[BuiltCorner] = []
    for k in range(1, n - 1):
        site = CornerSite(
            f"c{k}",
            naming.prefix(k),
            k,
            points[k - 1],
            points[k],
            points[k + 1],
            options,
            None if sizes is None else sizes[k - 1],
            None if fitted is None else fitted[k - 1],
        )
        sites.append(site)
        chosen.append(strategy(options.corners[k - 1], site.name))
        built.append(chosen[-1].build(site))
    pieces: list[Piece] = []
    first: list[int] = []  # index of each corner's first piece
    for j in range(n - 1):
        start_at = chosen[j - 1] if j >= 1 else None  # the corner at the leg's start (None: the path's start)
        end_at = chosen[j] if j + 1 <= n - 2 else None
        start = built[j - 1].exit if start_at is not None else points[j]
        end = built[j].entry if end_at is not None else points[j + 1]
        full = float(np.linalg.norm(points[j + 1] - points[j]))
        remaining = float((end - start) @ (points[j + 1] - points[j])) / full
        if remaining < MIN_SEGMENT_LENGTH:
            raise DegenerateCorner(
                "corners",
                f"{_short_leg(j, start_at, end_at, remaining)} ({full:.6g} m long, {full - remaining:.6g} m used)",
                "smaller blends (tolerance or radius), or waypoints farther apart",
            )
        v0 = 0.0 if start_at is None else start_at.leg_speed(v)
        v1 = 0.0 if end_at is None else end_at.leg_speed(v)
        try:
            pieces += _leg_pieces(naming.leg(j + 1), naming.line(j + 1, n - 1, start, end), v0, v1, v)
        except (OverflowError, ZeroDivisionError):
            raise InvalidInput(
                "vmax",
                f"vmax={v:g} m/s gives a plan of leg{j + 1} that cannot be computed",
                "a speed and leg lengths that give a finite, positive plan",
            ) from None
        if end_at is not None:
            first.append(len(pieces))
            pieces += built[j].pieces
    path = Path(pieces=tuple(pieces), v_max=v)
    if not (math.isfinite(path.duration) and path.duration > 0):
        raise InvalidInput(
            "vmax",
            f"vmax={v:g} m/s gives a plan of {path.duration:.3g} s that cannot be computed",
            "a speed and path lengths that give a finite, positive plan",
        )
    bounds = path.boundaries
    corners = tuple(
        s.corner(site, b, bounds[i : i + len(b.pieces) + 1])
        for s, site, b, i in zip(chosen, sites, built, first, strict=True)
    )
    return Plan(
        path=path, waypoints=points, corners=corners, options=options, sizes=tuple(b.size for b in built), view=view
    )


def _short_leg(j: int, start_at: CornerStrategy | None, end_at: CornerStrategy | None, remaining: float) -> str:
    """Why leg j + 1 has no room: the corners that cut it (blends) overlap or overrun it, or it is too short."""
    cutters = [(f"c{i}", s) for i, s in ((j, start_at), (j + 1, end_at)) if s is not None and s.cuts_legs]
    names = " and ".join(name for name, _ in cutters)
    if len(cutters) == 2:
        kind = cutters[0][1].name if cutters[0][1].name == cutters[1][1].name else "corner"
        return f"the {kind}s at {names} overlap on leg{j + 1}"
    if remaining < 0 and cutters:
        return f"the {cutters[0][1].name} at {names} overruns leg{j + 1}"
    return f"leg{j + 1} is too short ({max(remaining, 0.0):.3g} m) for its law"


__all__ = [
    "DEFAULT_DELTA",
    "DEFAULT_TOLERANCE",
    "MAX_WAYPOINTS",
    "Corner",
    "Naming",
    "Plan",
    "PolylineOptions",
    "PolylinePlan",
    "Turn",
    "build_plan",
    "plan_polyline",
    "replan",
]
