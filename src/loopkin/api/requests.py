"""What may be asked: the path options (:class:`PlanRequest`), the arms and their task (:class:`SolveRequest`), limits
sent as a document (:class:`LimitsDocument`), and every rule about them that needs no planning."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from loopkin.errors import (
    InvalidInput,
)
from loopkin.paths.plan import Plan
from loopkin.paths.polyline import plan_polyline
from loopkin.trajectory import plan_loop

if TYPE_CHECKING:
    import pinocchio as pin

    from loopkin.arms.base import ArmSpec
    from loopkin.limits import LimitsTable
    from loopkin.robots import Arm
from loopkin.api.arms import LIMIT_UNITS, arm_names, registry_names
from loopkin.api.speed import SpeedRequest
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M
from loopkin.params import ALL_ARMS as PARAM_ALL_ARMS
from loopkin.params import PARAMS, arm_name

#: Solving needs at least this many samples on every segment (the joint-limit and finite-difference checks run on
#: samples; a loop shorter than dt would go unseen).
SAMPLES_PER_SEGMENT = 4
#: The ``arm`` value that asks for every arm of the registry, side by side (:data:`loopkin.params.ALL_ARMS`).
ALL_ARMS = PARAM_ALL_ARMS


@dataclass(frozen=True)
class PlanRequest:
    """The path options. Corner points ``B``, ``M``, ``E`` (3,) [m] in the world frame; the loop size as ``delta``
    (distance M to the loop centre O1) [m] or ``radius`` [m] (neither: Δ of the paper); loop speed ``vmax``
    [m/s]; sample period ``dt`` [s]. Defaults: the paper's example. Values are checked when planning.

    ``vmax`` and ``transition`` None: not given. Solving one registry arm (:class:`SolveRequest`) they are that
    arm's own where it has them (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`, stated by ``loopkin arms``: the
    Panda's clothoid transitions at 0.14 m/s), else, and for a plan alone, the paper's: 0.25 m/s, no transitions
    (:meth:`given_or`). A value given always wins."""

    B: Sequence[float] = PAPER_B
    M: Sequence[float] = PAPER_M
    E: Sequence[float] = PAPER_E
    delta: float | None = None
    radius: float | None = None
    vmax: float | None = None
    dt: float = DEFAULT_DT
    #: A polyline instead of B, M, E: (n, 3) waypoints [m], n ≥ 3, and one strategy for every corner or one each.
    #: ``corners`` None: not given, the loop at every corner (compare refuses any that is given).
    waypoints: Sequence[Sequence[float]] | None = None
    corners: str | Sequence[str] | None = None
    #: Blend size: largest distance from the corner point [m] (or ``radius``).
    tolerance: float | None = None
    #: "none" or "clothoid" (loops and blends), with ``clothoid_length`` [m] or ``jerk_max`` [m/s³]; None: not given.
    transition: str | None = None
    clothoid_length: float | None = None
    jerk_max: float | None = None

    def given_or(self, own: Mapping[str, float | str]) -> PlanRequest:
        """This request with ``vmax`` and ``transition`` where not given (None) taken from ``own`` (an arm's
        :attr:`~loopkin.arms.base.ArmSpec.plan_defaults`; empty: none), else from the parameter table (the paper's
        0.25 m/s, no transitions); the values given are kept.

        Examples
        --------
        >>> from loopkin.api import PlanRequest
        >>> r = PlanRequest().given_or({"vmax": 0.14, "transition": "clothoid"})
        >>> r.vmax, r.transition
        (0.14, 'clothoid')
        >>> r = PlanRequest(vmax=0.3).given_or({"vmax": 0.14})
        >>> r.vmax, r.transition
        (0.3, 'none')
        """
        vmax = PARAMS["vmax"].given_or(self.vmax, own)
        transition = PARAMS["transition"].given_or(self.transition, own)
        if (vmax, transition) == (self.vmax, self.transition):
            return self
        return replace(self, vmax=vmax, transition=transition)

    @property
    def loop_speed(self) -> float:
        """``vmax`` [m/s], or the table's default (the paper's) where not given."""
        return float(PARAMS["vmax"].given_or(self.vmax, {}))

    @property
    def is_polyline(self) -> bool:
        """Whether this asks for more than the paper's loop (waypoints, other strategies or transitions)."""
        return (
            self.waypoints is not None
            or self.corners not in (None, "loop")
            or (
                self.transition not in (None, "none")
                or self.tolerance is not None
                or self.clothoid_length is not None
                or self.jerk_max is not None
            )
        )

    def check(self) -> None:
        """The rules of the parameter table (:mod:`loopkin.params`) that planning does not check itself: the
        speed, the clothoid's length and peak jerk within their bounds (the plan's powers and the clothoid's series
        overflow below them)."""
        for name in ("vmax", "clothoid_length", "jerk_max"):
            PARAMS[name].check(getattr(self, name))

    def trajectory(self) -> Plan:
        """The planned trajectory (paper §2, or a polyline); :class:`InvalidInput` for a bad option (the clothoid's
        length and jerk within the bounds of :mod:`loopkin.params`, where its series would overflow)."""
        self.check()
        vmax, transition = self.loop_speed, str(PARAMS["transition"].given_or(self.transition, {}))
        if not self.is_polyline:
            delta = PAPER_DELTA if self.delta is None and self.radius is None else self.delta
            return plan_loop(self.B, self.M, self.E, vmax=vmax, delta=delta, radius=self.radius)
        points = [self.B, self.M, self.E] if self.waypoints is None else self.waypoints
        corners = "loop" if self.corners is None else self.corners
        return plan_polyline(
            points,
            corners,
            vmax=vmax,
            delta=self.delta,
            radius=self.radius,
            tolerance=self.tolerance,
            transition=transition,
            clothoid_length=self.clothoid_length,
            jerk_max=self.jerk_max,
        )


@dataclass(frozen=True)
class SolveRequest:
    """Plan ``path``, then solve ``arm`` (a registry name, or :data:`ALL_ARMS` for every arm) along it.

    ``branch``: the IK branch to keep (one arm; None: the arm's default, the paper's); ``base``: x, y, z [m] and
    optionally a turn about the vertical axis, yaw [rad] (one arm; None: the arm's default base); ``limits``: a
    limits file (TOML, :mod:`loopkin.limits`; a file the process can read, not for untrusted callers) or a
    :class:`LimitsDocument` (the table of :func:`limits_table`, e.g. from a request body), merged over the arm's own
    per joint and quantity (one arm); ``validate``: run the cross-checks; ``enforce_limits``: refuse a motion that
    leaves the joint limits.

    ``path``, once made, is the path as solved: its ``vmax`` and ``transition`` not given (None) are the one
    registry arm's own (:attr:`plan_defaults`: the Panda's clothoid transitions at 0.14 m/s), else the paper's
    (0.25 m/s, no transitions: for ``arm`` :data:`ALL_ARMS`, a ``urdf``, and every arm without its own);
    ``given_path`` is the path as given.

    Examples
    --------
    >>> from loopkin.api import PlanRequest, SolveRequest
    >>> SolveRequest(arm="panda").path.vmax, SolveRequest(arm="panda").path.transition
    (0.14, 'clothoid')
    >>> SolveRequest(PlanRequest(vmax=0.1), arm="panda").path.vmax, SolveRequest(arm="ur5").path.vmax
    (0.1, 0.25)
    >>> SolveRequest(arm="all").path.vmax
    0.25
    """

    path: PlanRequest = field(default_factory=PlanRequest)
    arm: str = ALL_ARMS
    branch: str | None = None
    base: Sequence[float] | None = None
    limits: str | Path | LimitsDocument | None = None
    validate: bool = True
    enforce_limits: bool = True
    ik: str | None = None
    orientation: str | None = None
    tool_rpy: Sequence[float] | None = None
    urdf: str | Path | None = None
    tool_frame: str | None = None
    lock: Mapping[str, float] | None = None
    package_dirs: Sequence[str] = ()
    #: Joint → value [rad or m]: the joints the redundancy rule holds (first, in this order) and where; and joints
    #: of the home configuration (the IK's start; the default base follows it). One arm.
    hold: Mapping[str, float] | None = None
    home: Mapping[str, float] | None = None
    #: The speed law and its options (:mod:`loopkin.api.speed`; default the paper's law).
    speed: SpeedRequest = field(default_factory=SpeedRequest)
    #: The path as given (``path`` before the arm's own options were filled in).
    given_path: PlanRequest = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "given_path", self.path)
        object.__setattr__(self, "path", self.path.given_or(self.plan_defaults))

    @property
    def plan_defaults(self) -> Mapping[str, float | str]:
        """The path options of the one registry arm ``arm`` names where none is given
        (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`); empty for :data:`ALL_ARMS` (the arms share one path: the
        paper's speed), a ``urdf``, and a name the registry lacks (refused by :attr:`arms`)."""
        if self.urdf is not None or self.arm == ALL_ARMS or not isinstance(self.arm, str):
            return {}
        name = arm_name(self.arm)
        if name not in registry_names():
            return {}
        from loopkin.arms.registry import arm_spec

        return arm_spec(name).plan_defaults

    @property
    def arms(self) -> tuple[str, ...]:
        """The arm names this request solves; :class:`UnknownArm` for a name the registry lacks."""
        from loopkin.errors import UnknownArm

        if self.urdf is not None:
            if self.arm != ALL_ARMS:
                raise InvalidInput("urdf", "a URDF is an arm of its own", "urdf without arm, or arm without urdf")
            if not self.tool_frame:
                raise InvalidInput("tool_frame", "a URDF needs its tool frame named", "tool_frame NAME with urdf")
            return (Path(self.urdf).stem,)
        if self.tool_frame is not None or self.lock or self.package_dirs:
            raise InvalidInput("tool_frame", "tool_frame, lock and package_dirs belong to a URDF", "urdf PATH")
        if self.arm == ALL_ARMS:
            return arm_names()
        names = registry_names()
        name = arm_name(self.arm)  # an alias (the README's jaco2) is the registry's name (kinova)
        if name not in names:
            raise UnknownArm("arm", str(self.arm), (*names, ALL_ARMS))
        return (name,)

    def orientation_target(self) -> Any:
        """The :class:`~loopkin.ik.tasks.Orientation` of ``orientation`` and ``tool_rpy``."""
        from loopkin.ik.tasks import Orientation

        if self.tool_rpy is None:
            return Orientation(self.orientation)
        if self.orientation == "free":
            raise InvalidInput("tool_rpy", "a free orientation has no target", "tool_rpy with orientation fixed/axis")
        return Orientation.from_rpy(self.orientation, tuple(self.tool_rpy))

    @property
    def customised(self) -> bool:
        """Whether an arm of this request differs from the registry's own (a URDF, limits, home or hold)."""
        return self.urdf is not None or self.limits is not None or bool(self.home) or bool(self.hold)

    def arm_spec(self, name: str) -> tuple[ArmSpec, str | Path | LimitsTable | None]:
        """The entry of arm ``name`` of this request, your own ``urdf`` or the registry's, with ``home`` and
        ``hold`` applied (:func:`loopkin.arms.registry.with_home`), and the ``limits`` to merge over its own."""
        from loopkin.arms.registry import arm_spec, with_home

        if self.urdf is not None:
            from loopkin.arms.urdf import urdf_spec

            assert self.tool_frame is not None
            spec = urdf_spec(self.urdf, self.tool_frame, self.lock, tuple(self.package_dirs))
        else:
            spec = arm_spec(name)
        limits = self.limits.table(spec) if isinstance(self.limits, LimitsDocument) else self.limits
        return with_home(spec, self.home, self.hold), limits

    def load_arm(self, name: str, base: pin.SE3 | None) -> Arm:
        """Arm ``name`` of this request (:meth:`arm_spec`) on ``base`` (world_from_base; None: its default)."""
        from loopkin.arms.registry import arm_from_spec

        spec, limits = self.arm_spec(name)
        arm: Arm = arm_from_spec(spec, base, limits=limits)
        return arm

    def load_arms(self) -> list[Arm]:
        """Every arm of this request (:meth:`check` first), on ``base`` or its default base."""
        names = self.check()
        base = self.base_pose()
        return [self.load_arm(name, base) for name in names]

    def require_one_arm(self, parameter: str, problem: str) -> None:
        """Refuse ``parameter`` (an option that applies to one arm) when this request solves several."""
        if len(self.arms) > 1:
            raise InvalidInput(parameter, problem, f"{parameter} together with a single arm")

    def base_pose(self) -> pin.SE3 | None:
        """world_from_base from ``base`` (x, y, z [m] or x, y, z, yaw [m, rad]), None for the default base."""
        if self.base is None:
            return None
        from loopkin.robots import base_pose

        values = tuple(self.base)
        if len(values) not in (3, 4, 6):
            raise InvalidInput("base", f"got {len(values)} values", "x,y,z or x,y,z,yaw or x,y,z,roll,pitch,yaw")
        if len(values) == 6:
            from loopkin.arms.base import base_pose_rpy

            return base_pose_rpy(values[:3], values[3:])
        return base_pose(values[:3], float(values[3]) if len(values) == 4 else 0.0)

    def check(self) -> tuple[str, ...]:
        """Every rule that needs no planning; returns the arm names."""
        names = self.arms
        if self.branch is not None:
            self.require_one_arm("branch", "the arms have different branches")
        if self.base is not None:
            self.require_one_arm("base", "each arm stands on its own base")
        if self.limits is not None:
            self.require_one_arm("limits", "a limits file names one arm's joints")
        if self.ik is not None:
            self.require_one_arm("ik", "the arms have different IK solvers")
        if self.orientation is not None or self.tool_rpy is not None:
            self.require_one_arm("orientation", "the orientation task is set per arm")
        if self.hold:
            self.require_one_arm("hold", "the arms have different joints")
        if self.home:
            self.require_one_arm("home", "the arms have different joints")
        return names


@dataclass(frozen=True)
class LimitsDocument:
    """Limits to merge over an arm's own, in the form :func:`limits_table` gives them (``GET /arms/{name}/limits``):
    ``joints``: rows ``{"joint": NAME, QUANTITY: value, ...}`` with any of ``lower``, ``upper`` (position [rad or
    m]), ``velocity``, ``acceleration``, ``jerk``, ``effort`` (symmetric bounds, > 0, in the joint's units); a
    value that is None means not limited (a limits file's ``inf``), a key that is absent keeps the arm's value, as a
    limits file does. ``kind`` and ``units``, when a row has them (a table sent back as it came), must be the
    joint's. ``sources``: quantity → where its values come from (None: not said). ``arm``, when given, must be the
    arm solved. ``parameter`` names the document in errors (each field as ``limits.joints.2.velocity``)."""

    joints: Sequence[Mapping[str, Any]] = ()
    sources: Mapping[str, str | None] | None = None
    arm: str | None = None
    parameter: str = "limits"

    def table(self, spec: ArmSpec) -> LimitsTable:
        """The :class:`~loopkin.limits.LimitsTable` of this document for arm ``spec``; every field checked (one
        :class:`InvalidInput` naming it and what would be valid)."""
        from loopkin.arms.urdf import UnknownJoint
        from loopkin.limits import FILE_KEYS, QUANTITIES, LimitsTable

        p = self.parameter
        if self.arm is not None and self.arm != spec.name:
            raise InvalidInput(
                f"{p}.arm", f"is {self.arm!r}, but the request solves {spec.name}", f"{spec.name!r} (or no arm)"
            )
        keys = ("joint", "kind", *FILE_KEYS, "units")
        joints: dict[str, dict[str, float]] = {}
        for i, row in enumerate(self.joints):
            where = f"{p}.joints.{i}"
            unknown = sorted(set(row) - set(keys))
            if unknown:
                raise InvalidInput(
                    f"{where}.{unknown[0]}", f"unknown quantity {unknown[0]!r}", f"keys among {', '.join(keys)}"
                )
            name = row.get("joint")
            if name not in spec.joint_names:
                raise UnknownJoint(f"{where}.joint", str(name), spec.joint_names)
            if name in joints:
                raise InvalidInput(f"{where}.joint", f"joint {name} is given twice", "one row per joint")
            kind = "revolute" if spec.revolute[spec.joint_names.index(name)] else "prismatic"
            units = LIMIT_UNITS[kind]
            if row.get("kind", kind) != kind:
                raise InvalidInput(f"{where}.kind", f"is {row['kind']!r}, but {name} is {kind}", f"{kind!r} (or none)")
            if row.get("units", units) != units:
                raise InvalidInput(
                    f"{where}.units", f"are {row['units']!r}, but {name} is {kind}", f"{units} (or none)"
                )
            values: dict[str, float] = {}
            for key in FILE_KEYS:
                if key not in row:
                    continue
                quantity = "position" if key in ("lower", "upper") else key
                value = row[key]
                if value is None:
                    values[key] = -math.inf if key == "lower" else math.inf
                    continue
                bound = key not in ("lower", "upper")
                valid = (
                    f"a finite number > 0 [{units[quantity]}] (null: not limited)"
                    if bound
                    else f"a finite number [{units[quantity]}] (null: not limited)"
                )
                if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                    raise InvalidInput(f"{where}.{key}", f"is {value!r}", valid)
                if bound and not value > 0.0:
                    raise InvalidInput(f"{where}.{key}", f"is {value:g}", valid)
                values[key] = float(value)
            joints[str(name)] = values
        sources = {str(k): v for k, v in (self.sources or {}).items() if v is not None}
        unknown = sorted(set(sources) - set(QUANTITIES))
        if unknown:
            raise InvalidInput(
                f"{p}.sources.{unknown[0]}",
                f"unknown quantity {unknown[0]!r}",
                f"quantities among {', '.join(QUANTITIES)}",
            )
        return LimitsTable(joints=joints, sources=sources, origin=f"the request's {p}")
