"""What a corner strategy is: the options a polyline is planned with, the corner it is asked to turn, what it
builds there, and the :class:`CornerStrategy` base class every strategy (loop, blend, stop, …) derives from.

A strategy is one object in the registry (:mod:`loopkin.paths.strategies`). The polyline builder
(:func:`loopkin.paths.polyline.plan_polyline`) asks each corner's strategy for its pieces
(:meth:`CornerStrategy.build`), the speed the legs meet it at (:meth:`CornerStrategy.leg_speed`) and, once the
path is timed, its ``corners[]`` record (:meth:`CornerStrategy.corner`); it never compares strategy names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from loopkin.errors import InvalidInput
from loopkin.geometry import CornerGeometry
from loopkin.inputs import FloatArray
from loopkin.paths.path import Piece

#: Loop size when neither a radius nor Δ is given: the paper's Δ [m].
DEFAULT_DELTA = 0.02
#: Blend size when neither a radius nor a tolerance is given [m].
DEFAULT_TOLERANCE = 0.005


@dataclass(frozen=True)
class PolylineOptions:
    """What a polyline plan was asked for: ``corners`` one strategy name per corner; ``v_max`` [m/s]; loop size
    ``delta`` or ``radius`` [m]; blend size ``tolerance`` or ``radius`` [m]; ``transition`` "none" or "clothoid"
    with ``clothoid_length`` [m] or ``jerk_max`` [m/s³] (neither: L = min(R, R Θ / 2))."""

    corners: tuple[str, ...]
    v_max: float
    delta: float | None = None
    radius: float | None = None
    tolerance: float | None = None
    transition: str = "none"
    clothoid_length: float | None = None
    jerk_max: float | None = None


@dataclass(frozen=True)
class CornerSite:
    """The corner a strategy is asked to turn: waypoint ``waypoint`` (index k ≥ 1) named ``name`` (``c1`` …),
    its pieces named ``prefix`` + label (``c1.arc``; the paper's plan uses no prefix); ``before``, ``point``,
    ``after`` (3,) [m] the waypoints k−1, k, k+1; ``options`` the plan's; ``size`` the (R, L) [m] to keep (from
    :meth:`loopkin.paths.plan.Plan.with_vmax`) or None to size the corner from the options; ``fitted`` the
    paper's loop geometry of this corner and options when the caller has fitted it already
    (:func:`loopkin.trajectory.plan_loop`)."""

    name: str
    prefix: str
    waypoint: int
    before: FloatArray
    point: FloatArray
    after: FloatArray
    options: PolylineOptions
    size: tuple[float, float] | None = None
    fitted: CornerGeometry | None = None

    @property
    def a_hat(self) -> FloatArray:
        """(3,) unit direction of the incoming leg."""
        d = self.point - self.before
        out: FloatArray = d / np.linalg.norm(d)
        return out

    @property
    def e_hat(self) -> FloatArray:
        """(3,) unit direction of the outgoing leg."""
        d = self.after - self.point
        out: FloatArray = d / np.linalg.norm(d)
        return out

    @property
    def v_max(self) -> float:
        return self.options.v_max

    def located(self, error: InvalidInput) -> InvalidInput:
        """``error`` (same class) with the corner named in its problem."""
        return type(error)(
            error.parameter or "corners", f"corner {self.name} (waypoint {self.waypoint}): {error.problem}", error.valid
        )


@dataclass(frozen=True)
class BuiltCorner:
    """What a strategy built at one corner: its ``pieces`` in travel order (none for a stop); ``entry`` and
    ``exit`` (3,) [m] where the incoming leg ends and the outgoing one starts (the corner point, or a blend's
    tangent points); ``size`` the (R, L) [m] it was built with (None: nothing to keep); ``geometry`` its plain-data
    record (radius, centre, tangent points …) and ``markers`` its named points (3,) [m] for figures."""

    pieces: tuple[Piece, ...]
    entry: FloatArray
    exit: FloatArray
    size: tuple[float, float] | None
    geometry: dict[str, Any]
    markers: dict[str, FloatArray]


@dataclass(frozen=True)
class Corner:
    """One corner as planned: ``name`` (c1 …), ``waypoint`` index, ``strategy`` its name, ``point`` (3,) [m],
    ``geometry`` (plain data: radius, centre, tangent points …), ``passages`` the times [s] the tool passes the
    corner point (a loop twice, a stop once at rest) or comes closest to it (a blend), ``span`` the (start, end)
    times [s] of the loop or blend (None for a stop), ``markers`` named points for figures."""

    name: str
    waypoint: int
    strategy: str
    point: FloatArray
    geometry: dict[str, Any]
    passages: tuple[float, ...]
    span: tuple[float, float] | None
    markers: dict[str, FloatArray]

    def record(self) -> dict[str, Any]:
        """The corner's entry in ``loopkin plan --json``'s ``corners[]`` (SI units)."""
        return {
            "name": self.name,
            "waypoint": self.waypoint,
            "strategy": self.strategy,
            "point": self.point.tolist(),
            "geometry": self.geometry,
            "passages": list(self.passages),
            "span": None if self.span is None else list(self.span),
        }


@dataclass(frozen=True)
class Variant:
    """One entry of ``loopkin compare``: ``name`` (e.g. ``clothoid_loop``), planned with this strategy, the
    ``transition`` and the compare keywords in ``keywords`` (of delta, radius, tolerance, clothoid_length,
    jerk_max)."""

    name: str
    transition: str
    keywords: tuple[str, ...]


class CornerStrategy:
    """Base class of a corner strategy: one instance per strategy, registered by :attr:`name`.

    Subclasses set :attr:`name`, :attr:`parameters` (the :func:`~loopkin.paths.polyline.plan_polyline` keywords
    they read) and :attr:`variants` (their entries in ``loopkin compare``), and implement :meth:`build`,
    :meth:`leg_speed` and :meth:`passages`.

    Examples
    --------
    >>> from loopkin.paths.strategies import strategy
    >>> strategy("stop").leg_speed(0.25)
    0.0
    """

    #: The name users give (``--corners NAME``) and the ``strategy`` of its JSON record.
    name: ClassVar[str] = ""
    #: The plan_polyline keywords this strategy reads.
    parameters: ClassVar[tuple[str, ...]] = ()
    #: Its entries in ``loopkin compare`` (none: not compared).
    variants: ClassVar[tuple[Variant, ...]] = ()
    #: Whether it takes the legs' ends off the corner point (a blend): overlapping corners are then refused.
    cuts_legs: ClassVar[bool] = False

    def leg_speed(self, v_max: float) -> float:
        """Speed [m/s] the legs meet this corner at: ``v_max`` (a loop, a blend) or 0 (a stop)."""
        raise NotImplementedError

    def build(self, site: CornerSite) -> BuiltCorner:
        """The corner's pieces and geometry at ``site``; raises :class:`InvalidInput` naming the corner."""
        raise NotImplementedError

    def passages(self, built: BuiltCorner, times: FloatArray) -> tuple[float, ...]:
        """Times [s] the tool passes (or comes closest to) the corner point, given ``times`` (P + 1,) [s], the
        start of each of the corner's P pieces and the end of the last (P = 0: the one time it is at the point)."""
        raise NotImplementedError

    def span(self, built: BuiltCorner, times: FloatArray) -> tuple[float, float] | None:
        """(start, end) [s] of the corner's pieces, None when it has none."""
        return (float(times[0]), float(times[-1])) if built.pieces else None

    def size_text(self, geometry: dict[str, Any]) -> str:
        """The size part of the corner's line in the ``loopkin plan`` summary, from its ``geometry`` record."""
        size = f"  R {geometry['R']:.6g} m" if "R" in geometry else ""
        return size + (f"  L {geometry['clothoid_length']:.6g} m" if "clothoid_length" in geometry else "")

    def corner(self, site: CornerSite, built: BuiltCorner, times: FloatArray) -> Corner:
        """The planned :class:`Corner` (its JSON record) from ``built`` and its piece ``times`` (see
        :meth:`passages`)."""
        return Corner(
            site.name,
            site.waypoint,
            self.name,
            site.point,
            built.geometry,
            self.passages(built, times),
            self.span(built, times),
            built.markers,
        )
