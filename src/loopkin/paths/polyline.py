"""Polylines: waypoints W0 … W(n−1) with a strategy at every corner (loop, blend, stop), as one :class:`Path`.

Legs are named ``leg1`` … ``leg(n−1)``, corners ``c1`` … ``c(n−2)`` (corner ck at waypoint Wk) and the pieces of
a corner ``ck.MT1``, ``ck.arc``, ``ck.T2M`` (a loop), ``ck.arc`` (a blend), with ``ck.clothoid1`` / ``ck.clothoid2``
around the arc when the transitions are clothoids. Each leg's law follows from the speeds at its ends: 0 at the
path's ends and at stops, v_max at loops and blends (see :mod:`loopkin.paths.timing`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from loopkin.errors import DegenerateCorner, InvalidInput
from loopkin.geometry import MIN_SEGMENT_LENGTH, CornerGeometry, corner_geometry
from loopkin.inputs import FloatArray, as_points, as_positive
from loopkin.paths.corners import (
    MIN_CORNER_SINE,
    STRATEGIES,
    TRANSITIONS,
    Turn,
    as_line,
    check_bounded,
    corner_sine,
    loop_pieces,
    size_for,
    turn,
    unit,
)
from loopkin.paths.path import CornerMark, OnPath, Path, PathTiming, Piece
from loopkin.paths.segments import Line
from loopkin.paths.timing import Braking, Constant, SpeedLaw, StartUp

#: Loop size when neither a radius nor Δ is given: the paper's Δ [m].
DEFAULT_DELTA = 0.02
#: Blend size when neither a radius nor a tolerance is given [m].
DEFAULT_TOLERANCE = 0.005
#: The most waypoints a polyline may have.
MAX_WAYPOINTS = 1000


@dataclass(frozen=True)
class PolylineOptions:
    """What a polyline plan was asked for: ``corners`` one strategy per corner; loop size ``delta`` or ``radius``
    [m]; blend size ``tolerance`` or ``radius`` [m]; ``transition`` "none" or "clothoid" with ``clothoid_length``
    [m] or ``jerk_max`` [m/s³] (neither: L = min(R, R Θ / 2))."""

    corners: tuple[str, ...]
    v_max: float
    delta: float | None = None
    radius: float | None = None
    tolerance: float | None = None
    transition: str = "none"
    clothoid_length: float | None = None
    jerk_max: float | None = None


@dataclass(frozen=True)
class Corner:
    """One corner as planned: ``name`` (c1 …), ``waypoint`` index, ``strategy``, ``point`` (3,) [m], ``geometry``
    (plain data: radius, centre, tangent points …), ``passages`` the times [s] the tool passes the corner point
    (a loop twice, a stop once at rest) or comes closest to it (a blend), ``span`` the (start, end) times [s] of
    the loop or blend (None for a stop), ``markers`` named points for figures."""

    name: str
    waypoint: int
    strategy: str
    point: FloatArray
    geometry: dict[str, Any]
    passages: tuple[float, ...]
    span: tuple[float, float] | None
    markers: dict[str, FloatArray]

    def record(self) -> dict[str, Any]:
        return {"name": self.name, "waypoint": self.waypoint, "strategy": self.strategy, "point": self.point.tolist(),
                "geometry": self.geometry, "passages": list(self.passages),
                "span": None if self.span is None else list(self.span)}  # fmt: skip


@dataclass(frozen=True)
class PolylinePlan(OnPath):
    """A planned polyline: the :class:`Path`, the waypoints (n, 3) [m], the corners and the options."""

    path: Path
    waypoints: FloatArray
    corners: tuple[Corner, ...]
    options: PolylineOptions
    #: The (R, L) [m] each corner was built with (None for stops), so :meth:`with_v_max` keeps the geometry.
    sizes: tuple[tuple[float, float] | None, ...] = ()

    @property
    def v_max(self) -> float:
        return self.path.v_max

    @property
    def timing(self) -> PathTiming:
        return self.path.timing

    def with_v_max(self, v_max: float) -> PolylinePlan:
        """The same geometry (every loop and blend keeps its R and clothoid length) at another v_max [m/s]."""
        return _plan(self.waypoints, replace(self.options, v_max=as_positive("vmax", v_max, "m/s")), self.sizes)

    @functools.cached_property
    def markers(self) -> dict[str, FloatArray]:
        """Named points for figures and the replay: the ends, every corner point, every loop centre."""
        out = {"start": self.waypoints[0]}
        for c in self.corners:
            out |= c.markers
        out["end"] = self.waypoints[-1]
        return out

    @property
    def marks(self) -> tuple[CornerMark, ...]:
        """Every corner for the figures: loops and blends shaded over their span, every passage marked."""
        return tuple(
            CornerMark(f"{c.name} {c.strategy}", c.span,
                       tuple((c.name if len(c.passages) == 1 else f"{c.name}.{i + 1}", t)
                             for i, t in enumerate(c.passages)))
            for c in self.corners
        )  # fmt: skip

    def record(self) -> dict[str, Any]:
        """The ``loopkin plan --json`` document of a polyline (SI units)."""
        bounds = self.path.boundaries
        segments = [
            {"name": p.name, **p.segment.record(), "law": type(p.law).__name__.lower(), "t_start": float(bounds[k]),
             "duration": p.duration}
            for k, p in enumerate(self.path.pieces)
        ]  # fmt: skip
        o = self.options
        return {
            "waypoints": self.waypoints.tolist(),
            "v_max": self.v_max,
            "transition": o.transition,
            "corners": [c.record() for c in self.corners],
            "segments": segments,
            "totals": {"length": self.length, "duration": self.duration,
                       "acceleration_jumps": self.acceleration_jumps.tolist()},
        }  # fmt: skip


def plan_polyline(
    waypoints: Any,
    corners: str | Sequence[str] = "loop",
    *,
    v_max: float,
    delta: float | None = None,
    radius: float | None = None,
    tolerance: float | None = None,
    transition: str = "none",
    clothoid_length: float | None = None,
    jerk_max: float | None = None,
) -> PolylinePlan:
    """Plan the polyline through ``waypoints`` with a strategy at every corner, at speed ``v_max``.

    Each leg's law follows from the speeds at its ends (the paper's start-up half, braking half, full rest-to-rest
    profile, or constant speed); loops and blends run at ``v_max``; a stop comes to rest at its corner.

    Parameters
    ----------
    waypoints : array_like, shape (n, 3)
        The polyline's points W0 … W(n−1) [m], world frame, n ≥ 3; corner k is at waypoint Wk.
    corners : str or sequence of str
        ``"loop"``, ``"blend"`` or ``"stop"`` for every corner, or one per corner (n − 2 of them).
    v_max : float
        Speed on loops and blends and the peak speed of the legs [m/s], > 0.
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
        ``with_v_max(v)``; segment names ``leg1`` …, ``c1.arc`` ….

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
    >>> plan = plan_polyline([(0, 0, 1), (0.1, 0, 1), (0.1, 0.1, 1), (0.2, 0.1, 1)], ["loop", "stop"], v_max=0.1)
    >>> round(plan.length, 6), len(plan.acceleration_jumps) > 0
    (0.394928, True)
    """
    points = as_points("waypoints", waypoints, min_count=3)
    if len(points) > MAX_WAYPOINTS:
        raise InvalidInput("waypoints", f"{len(points)} waypoints", f"at most {MAX_WAYPOINTS}")
    count = len(points) - 2
    strategies = (corners,) * count if isinstance(corners, str) else tuple(corners)
    if len(strategies) != count:
        raise InvalidInput("corners", f"{len(strategies)} strategies for {count} corners",
                           f"one strategy, or {count} (one per corner)")  # fmt: skip
    for k, s in enumerate(strategies, start=1):
        if s not in STRATEGIES:
            raise InvalidInput("corners", f"corner c{k}: unknown strategy {s!r}", " or ".join(STRATEGIES))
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
        raise InvalidInput("transition", "clothoid_length / jerk_max given without clothoid transitions",
                           "transition clothoid")  # fmt: skip
    clothoid_length = None if clothoid_length is None else as_positive("clothoid_length", clothoid_length, "m")
    jerk_max = None if jerk_max is None else as_positive("jerk_max", jerk_max, "m/s³")
    options = PolylineOptions(corners=strategies, v_max=as_positive("vmax", v_max, "m/s"), delta=delta,
                              radius=radius, tolerance=tolerance, transition=transition,
                              clothoid_length=clothoid_length, jerk_max=jerk_max)  # fmt: skip
    return _plan(points, options, None)


def _clothoid_length(options: PolylineOptions, name: str, v: float) -> Any:
    """L as a function of R for this plan's transition options."""
    if options.transition == "none":
        return lambda R: 0.0
    if options.clothoid_length is not None:
        return lambda R: options.clothoid_length
    if options.jerk_max is not None:
        J = options.jerk_max

        def from_jerk(R: float) -> float:
            # Peak jerk on a clothoid at speed v: v³ √(1/(R L)² + 1/R⁴) = J  →  L = 1 / (R √(J²/v⁶ − 1/R⁴)).
            excess = (J / v**3) ** 2 - 1.0 / R**4
            if excess <= 0.0:
                raise InvalidInput("jerk_max", f"jerk_max={J:g} m/s³ is below v³/R² = "
                                   f"{v**3 / R**2:.6g} m/s³, the jerk of the arc itself",
                                   f"jerk_max > {v**3 / R**2:.6g} m/s³, a larger radius or a lower vmax")  # fmt: skip
            return 1.0 / (R * math.sqrt(excess))

        return from_jerk
    return None  # the default, min(R, R Θ / 2), needs Θ: resolved by the caller


def _smallest_radius(options: PolylineOptions) -> float:
    """Below this radius [m] no clothoid keeps the peak jerk within ``jerk_max`` (the arc alone has v³/R²)."""
    return 0.0 if options.jerk_max is None else math.sqrt(options.v_max**3 / options.jerk_max)


def _resolve(points: FloatArray, k: int, options: PolylineOptions) -> tuple[float, float, str | None]:
    """(R, L, how) for corner k (1-based): how is "delta"/"radius" for a plain loop (the paper's own fit)."""
    strategy = options.corners[k - 1]
    name = f"c{k}"
    a_hat, e_hat = unit(points[k] - points[k - 1]), unit(points[k + 1] - points[k])
    long_way = strategy == "loop"
    L_of_R = _clothoid_length(options, name, options.v_max)
    deflection = math.acos(float(np.clip(a_hat @ e_hat, -1.0, 1.0)))
    angle = 2 * math.pi - deflection if long_way else deflection
    if L_of_R is None:

        def L_of_R(R: float) -> float:
            return min(R, 0.5 * R * angle)

    if options.radius is not None:
        R = options.radius
    elif long_way:
        target = DEFAULT_DELTA if options.delta is None else options.delta
        if options.transition == "none":
            return 0.0, 0.0, "delta"
        R = size_for(target, "delta", a_hat, e_hat, L_of_R, True, _smallest_radius(options))
    else:
        target = DEFAULT_TOLERANCE if options.tolerance is None else options.tolerance
        if options.transition == "none":
            # A plain fillet: |M centre| − R = ε with |M centre| = R / cos(Θ/2)  →  R = ε cos(Θ/2) / (1 − cos(Θ/2)).
            half = math.cos(0.5 * angle)
            R = target * half / (1.0 - half)
        else:
            R = size_for(target, "miss", a_hat, e_hat, L_of_R, False, _smallest_radius(options))
    if long_way and options.transition == "none":
        return R, 0.0, "radius"
    return R, float(L_of_R(R)), None


def _leg_pieces(name: str, start: FloatArray, end: FloatArray, v0: float, v1: float, v: float) -> list[Piece]:
    line = as_line(start, end)
    length = line.length
    law: SpeedLaw
    if v0 and v1:
        return [Piece(name, line, Constant(v, length))]
    if v0 or v1:
        law = Braking.over(length, v) if v0 else StartUp.over(length, v)
        return [Piece(name, line, law)]
    mid = start + 0.5 * length * line.direction  # rest to rest: start-up half, then braking half
    return [Piece(name, as_line(start, mid), StartUp.over(0.5 * length, v)),
            Piece(name, as_line(mid, end), Braking.over(0.5 * length, v))]  # fmt: skip


def _plan(
    points: FloatArray, options: PolylineOptions, sizes: Sequence[tuple[float, float] | None] | None
) -> PolylinePlan:
    v = options.v_max
    n = len(points)
    for j in range(n - 1):
        gap = float(np.linalg.norm(points[j + 1] - points[j]))
        if gap < MIN_SEGMENT_LENGTH:
            raise DegenerateCorner("waypoints", f"waypoints {j} and {j + 1} coincide ({gap:.3g} m apart)",
                                   f"consecutive waypoints at least {MIN_SEGMENT_LENGTH:g} m apart")  # fmt: skip
    strategies = options.corners
    built: dict[int, tuple[str, Any, list[Piece], tuple[float, float] | None]] = {}
    for k in range(1, n - 1):
        strategy, name = strategies[k - 1], f"c{k}"
        if strategy == "stop":
            built[k] = ("stop", None, [], None)
            continue
        a_hat, e_hat = unit(points[k] - points[k - 1]), unit(points[k + 1] - points[k])
        if corner_sine(a_hat, e_hat) < MIN_CORNER_SINE:
            straight = a_hat @ e_hat > 0
            raise DegenerateCorner("corners", f"corner {name} (waypoint {k}): the legs are collinear ("
                                   + ("the path runs straight on" if straight else "a full reversal")
                                   + f"), so a {strategy} cannot be fitted",
                                   f"a stop at {name}, or waypoint {k} off the line")  # fmt: skip
        try:
            if sizes is not None and sizes[k - 1] is not None:
                R, L = sizes[k - 1]  # type: ignore[misc]
                how = "radius" if strategy == "loop" and options.transition == "none" else None
            else:
                R, L, how = _resolve(points, k, options)
            if how is not None:
                size = R if how == "radius" else (DEFAULT_DELTA if options.delta is None else options.delta)
                g = corner_geometry(points[k - 1], points[k], points[k + 1], **{how: size})
                loop = loop_pieces(g, v, f"c{k}.")
                built[k] = ("loop", g, loop, (g.R, 0.0))
                continue
            t = turn(points[k], a_hat, e_hat, R, L, long_way=strategy == "loop")
        except InvalidInput as error:  # say which corner
            raise type(error)(error.parameter or "corners", f"corner {name} (waypoint {k}): {error.problem}",
                              error.valid) from None  # fmt: skip
        check_bounded("corners", {f"{name} centre": t.centre, f"{name} TS": t.TS, f"{name} ST": t.ST},
                      "a corner that is not nearly straight or reversed")  # fmt: skip
        curve = [Piece(f"{name}.{label}", seg, Constant(v, seg.length)) for label, seg in t.segments()]
        if strategy == "loop":
            if t.x_M > 0.0:
                raise InvalidInput("clothoid_length", f"corner {name} (waypoint {k}): with L={t.L:.6g} m the "
                                   "loop's tangent points fall before the corner point",
                                   "a shorter clothoid or a larger radius")  # fmt: skip
            reach = -t.x_M
            curve = [Piece(f"{name}.MT1", Line.between(t.M, t.TS, a_hat, reach), Constant(v, reach)), *curve,
                     Piece(f"{name}.T2M", Line.between(t.ST, t.M, e_hat, reach), Constant(v, reach))]  # fmt: skip
        built[k] = (strategy, t, curve, (t.R, t.L))
    pieces: list[Piece] = []
    owners: list[int] = []  # for each piece: the corner it belongs to (0 for legs)
    for j in range(n - 1):
        start_kind = built[j][0] if j >= 1 else "end"
        end_kind = built[j + 1][0] if j + 1 <= n - 2 else "end"
        start = built[j][1].ST if start_kind == "blend" else points[j]
        end = built[j + 1][1].TS if end_kind == "blend" else points[j + 1]
        full = float(np.linalg.norm(points[j + 1] - points[j]))
        remaining = float((end - start) @ (points[j + 1] - points[j])) / full
        if remaining < MIN_SEGMENT_LENGTH:
            blends = [f"c{i}" for i, kind in ((j, start_kind), (j + 1, end_kind)) if kind == "blend"]
            problem = (f"the blends at {' and '.join(blends)} overlap on leg{j + 1}" if len(blends) == 2
                       else f"the blend at {blends[0]} overruns leg{j + 1}" if remaining < 0 and blends
                       else f"leg{j + 1} is too short ({max(remaining, 0.0):.3g} m) for its law")  # fmt: skip
            raise DegenerateCorner("corners", f"{problem} ({full:.6g} m long, {full - remaining:.6g} m used)",
                                   "smaller blends (tolerance or radius), or waypoints farther apart")  # fmt: skip
        v0 = v if start_kind in ("loop", "blend") else 0.0
        v1 = v if end_kind in ("loop", "blend") else 0.0
        try:
            leg = _leg_pieces(f"leg{j + 1}", start, end, v0, v1, v)
        except (OverflowError, ZeroDivisionError):
            raise InvalidInput("vmax", f"v_max={v:g} m/s gives a plan of leg{j + 1} that cannot be computed",
                               "a speed and leg lengths that give a finite, positive plan") from None  # fmt: skip
        pieces += leg
        owners += [0] * len(leg)
        if j + 1 <= n - 2:
            pieces += built[j + 1][2]
            owners += [j + 1] * len(built[j + 1][2])
    path = Path(pieces=tuple(pieces), v_max=v)
    if not (math.isfinite(path.duration) and path.duration > 0):
        raise InvalidInput("vmax", f"v_max={v:g} m/s gives a plan of {path.duration:.3g} s that cannot be computed",
                           "a speed and path lengths that give a finite, positive plan")  # fmt: skip
    bounds = path.boundaries
    corners = []
    for k in range(1, n - 1):
        strategy, geo, _, _ = built[k]
        mine = [i for i, owner in enumerate(owners) if owner == k]
        name = f"c{k}"
        markers = {name: points[k]}
        if strategy == "stop":
            stop = next(i for i, owner in enumerate(owners) if owner == 0 and pieces[i].name == f"leg{k + 1}")
            corners.append(Corner(name, k, "stop", points[k], {}, (float(bounds[stop]),), None, markers))
            continue
        span = (float(bounds[mine[0]]), float(bounds[mine[-1] + 1]))
        if isinstance(geo, CornerGeometry):
            record = {"R": geo.R, "delta": geo.delta, "beta": geo.beta, "beta_b": geo.beta_b, "O1": geo.O1.tolist(),
                      "T1": geo.T1.tolist(), "T2": geo.T2.tolist()}  # fmt: skip
            markers[f"{name}.O1"] = geo.O1
            passages: tuple[float, ...] = span
        else:
            record = geo.record() | {"delta": geo.centre_distance, "miss": geo.miss}
            markers[f"{name}.O"] = geo.centre
            arc = next(i for i in mine if pieces[i].name.endswith(".arc"))
            passages = span if strategy == "loop" else (float(bounds[arc] + 0.5 * pieces[arc].duration),)
        corners.append(Corner(name, k, strategy, points[k], record, passages, span, markers))
    sizes_out = tuple(built[k][3] for k in range(1, n - 1))
    return PolylinePlan(path=path, waypoints=points, corners=tuple(corners), options=options, sizes=sizes_out)


__all__ = ["DEFAULT_DELTA", "DEFAULT_TOLERANCE", "Corner", "PolylineOptions", "PolylinePlan", "Turn", "plan_polyline"]
