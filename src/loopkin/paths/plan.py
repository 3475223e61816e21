"""The one plan type: a timed :class:`~loopkin.paths.path.Path` through waypoints, with a strategy at every corner.

Every planner returns a :class:`Plan` — :func:`loopkin.paths.polyline.plan_polyline` for any polyline,
:func:`loopkin.trajectory.plan_loop` for the paper's three-point loop (a polyline of B, M, E with one loop
corner) — and every consumer (solve, fit, compare, study, exports, figures, the service) takes a :class:`Plan`.
What differs between the paper's view of its corner and a general polyline (the ``plan --json`` document, the
figures' marks and labels, the text summary, how it is re-planned at another speed) is the plan's
:class:`PlanView`, an object the plan carries, never a test of its type.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from loopkin.geometry import plane_corner
from loopkin.inputs import FloatArray
from loopkin.paths.path import CartesianSamples, CornerMark, OnPath, Path
from loopkin.paths.strategies import strategy
from loopkin.paths.strategies.base import Corner, PolylineOptions

if TYPE_CHECKING:
    from loopkin.geometry import CornerGeometry


class PlanTiming(Protocol):
    """What every plan's ``timing`` answers: ``boundaries`` (P + 1,) [s] the start of each segment and the end,
    ``shortest_segment`` [s], ``t_e`` the duration [s]. The paper's :class:`~loopkin.trajectory.LoopTiming` adds
    its named times (t_BM … t_M2)."""

    @property
    def boundaries(self) -> FloatArray: ...

    @property
    def shortest_segment(self) -> float: ...

    @property
    def t_e(self) -> float: ...


class SampledMotion(Protocol):
    """What :meth:`PlanView.frame_corner` samples: a plan, or a plan retimed by a speed law
    (:class:`loopkin.speedlaw.timed.TimedPlan`), answering ``duration`` [s] and ``sample(t)``."""

    @property
    def duration(self) -> float: ...

    def sample(self, t: Any) -> CartesianSamples: ...


class PlanView:
    """How a plan presents itself: its JSON document, marks, markers, summary, timing and re-planning.

    The base class is the general polyline's view; :class:`loopkin.trajectory.PaperLoop` is the paper's.
    Subclasses override what they show differently.
    """

    #: What the plan is, in a title ("loopkin demo: a polyline on three arms").
    title = "a polyline"

    def corner_geometry(self) -> CornerGeometry | None:
        """The corner's :class:`~loopkin.geometry.CornerGeometry` when the plan is the paper's loop, else None."""
        return None

    def frame_corner(self, plan: SampledMotion) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The corner B, M, E (3,) [m] the default tool frame is made from: for a polyline, the corner in the
        best-fit plane of 64 samples along ``plan`` (the plan, or the plan retimed:
        :func:`loopkin.geometry.plane_corner`)."""
        return plane_corner(plan.sample(np.linspace(0.0, plan.duration, 64)).position)

    def loop_delta(self) -> float | None:
        """Δ [m] to plan the other corner strategies with when comparing them on this plan's waypoints: the
        paper's loop's own; None for a polyline (the strategies' defaults)."""
        return None

    def clothoid_companion(self, plan: Plan) -> Plan | None:
        """The same corner and loop radius with clothoid transitions (Fig. 7's companion), for the paper's loop;
        None for a polyline (it chooses its transitions itself)."""
        return None

    def timing(self, plan: Plan) -> PlanTiming:
        """The plan's times (:class:`~loopkin.paths.path.PathTiming` of its path)."""
        return plan.path.timing

    def markers(self, plan: Plan) -> dict[str, FloatArray]:
        """Named points for figures and the replay: the ends, every corner point, every loop centre."""
        out = {"start": plan.waypoints[0]}
        for c in plan.corners:
            out |= c.markers
        out["end"] = plan.waypoints[-1]
        return out

    def marks(self, plan: Plan) -> tuple[CornerMark, ...]:
        """Every corner for the figures: loops and blends shaded over their span, every passage marked."""
        return tuple(
            CornerMark(
                f"{c.name} {c.strategy}",
                c.span,
                tuple((c.name if len(c.passages) == 1 else f"{c.name}.{i + 1}", t) for i, t in enumerate(c.passages)),
            )
            for c in plan.corners
        )

    def jump_labels(self, plan: Plan) -> tuple[str | None, ...]:
        """A label per acceleration jump for the figures (None: unlabelled)."""
        return (None,) * len(plan.acceleration_jumps)

    def record(self, plan: Plan) -> dict[str, Any]:
        """The ``loopkin plan --json`` document of a polyline (SI units)."""
        bounds = plan.path.boundaries
        segments = [
            {
                "name": p.name,
                **p.segment.record(),
                "law": type(p.law).__name__.lower(),
                "t_start": float(bounds[k]),
                "duration": p.duration,
            }
            for k, p in enumerate(plan.path.pieces)
        ]
        return {
            "waypoints": plan.waypoints.tolist(),
            "v_max": plan.v_max,
            "transition": plan.options.transition,
            "corners": [c.record() for c in plan.corners],
            "segments": segments,
            "totals": {
                "length": plan.length,
                "duration": plan.duration,
                "acceleration_jumps": plan.acceleration_jumps.tolist(),
            },
        }

    def summary(self, plan: Plan) -> str:
        """The ``loopkin plan`` text summary."""
        o = plan.options
        lines = [
            f"polyline plan: {len(plan.waypoints)} waypoints, {len(plan.corners)} corners, transition "
            f"{o.transition}, v_max {plan.v_max:.6g} m/s"
        ]
        for c in plan.corners:
            size = strategy(c.strategy).size_text(c.geometry)
            times = ", ".join(f"{t:.6g}" for t in c.passages)
            lines.append(f"  {c.name} {c.strategy} at {_vec(c.point)} m{size}; passes at t = {times} s")
        lines.append(
            f"  length {plan.length:.6g} m, t_e {plan.duration:.6g} s, {len(plan.path.pieces)} segments, "
            f"acceleration jumps at {len(plan.acceleration_jumps)} joins"
        )
        return "\n".join(lines)

    def with_vmax(self, plan: Plan, vmax: float) -> Plan:
        """The same geometry at another speed ``vmax`` [m/s]: each view knows its builder (the general polyline's is
        :class:`loopkin.paths.polyline.PolylineView`, the paper's :class:`loopkin.trajectory.PaperLoop`)."""
        raise NotImplementedError(f"{type(self).__name__} cannot re-plan")


def _vec(p: Any) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in p) + ")"


@dataclass(frozen=True)
class Plan(OnPath):
    """A planned path: the :class:`~loopkin.paths.path.Path` (sampling, duration, length, jumps come from it),
    the ``waypoints`` (n, 3) [m], the ``corners`` (n − 2 of them) and the ``options`` it was planned with;
    ``sizes`` the (R, L) [m] each corner was built with (None: nothing to keep), so :meth:`with_vmax` keeps the
    geometry; ``view`` how it presents itself (:class:`PlanView`).

    Examples
    --------
    >>> from loopkin.paths.polyline import plan_polyline
    >>> plan = plan_polyline([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0]], "stop", vmax=0.1)
    >>> [c.strategy for c in plan.corners], round(plan.duration, 6) == round(plan.with_vmax(0.2).duration * 2, 6)
    (['stop'], True)
    """

    path: Path
    waypoints: FloatArray
    corners: tuple[Corner, ...]
    options: PolylineOptions
    sizes: tuple[tuple[float, float] | None, ...]
    view: PlanView

    @property
    def v_max(self) -> float:
        """Tool speed on loops, blends and constant legs [m/s]."""
        return self.path.v_max

    @property
    def timing(self) -> PlanTiming:
        """The plan's times: :class:`~loopkin.trajectory.LoopTiming` for the paper's loop, else the path's."""
        return self.view.timing(self)

    @property
    def geometry(self) -> CornerGeometry | None:
        """The paper's corner geometry (B, M, E, O1, T1, T2, R, Δ …) for its three-point loop, else None."""
        return self.view.corner_geometry()

    @property
    def title(self) -> str:
        """What the plan is, in a title: "the paper's loop corner" or "a polyline"."""
        return self.view.title

    @property
    def frame_corner(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The corner B, M, E (3,) [m] whose plane and first leg give the default tool orientation
        (:func:`loopkin.ik.tasks.corner_orientation`): the paper's own corner, or a polyline's best-fit one."""
        return self.view.frame_corner(self)

    @property
    def loop_delta(self) -> float | None:
        """Δ [m] to compare the corner strategies on this plan's waypoints with: the paper's loop's |MO1|; None for
        a polyline (each strategy's default size)."""
        return self.view.loop_delta()

    @functools.cached_property
    def clothoid_companion(self) -> Plan | None:
        """The same corner and loop radius R with clothoid transitions (default length min(R, Rβ/2)): the loop that
        keeps the acceleration continuous, Fig. 7's companion (planned once). For the paper's loop; None for a
        polyline."""
        return self.view.clothoid_companion(self)

    @functools.cached_property
    def markers(self) -> dict[str, FloatArray]:
        """Named points (3,) [m] for figures and the replay."""
        return self.view.markers(self)

    @property
    def marks(self) -> tuple[CornerMark, ...]:
        """What the figures mark of every corner."""
        return self.view.marks(self)

    @property
    def jump_labels(self) -> tuple[str | None, ...]:
        """A figure label per acceleration jump (the paper's T1, T2), None where unlabelled."""
        return self.view.jump_labels(self)

    def record(self) -> dict[str, Any]:
        """The ``loopkin plan --json`` document (SI units)."""
        return self.view.record(self)

    def summary(self) -> str:
        """The ``loopkin plan`` text summary."""
        return self.view.summary(self)

    def with_vmax(self, vmax: float) -> Plan:
        """The same path geometry planned at another speed ``vmax`` [m/s]."""
        return self.view.with_vmax(self, vmax)

    def with_v_max(self, v_max: float) -> Plan:
        """Deprecated: the old spelling of :meth:`with_vmax` (kept one release, with a DeprecationWarning)."""
        warnings.warn(
            "with_v_max is now with_vmax (the old spelling goes in the next release)", DeprecationWarning, stacklevel=2
        )
        return self.with_vmax(v_max)
