"""Errors raised by loopkin.

Every failure has its own subclass of :class:`LoopkinError`, and every message says what was wrong and what would
be valid, so that a front end can print it as one line. The numbers behind the message are kept as attributes.

Messages name parameters as the API spells them (``vmax``, ``dt``, ``B``, ``base``), never a CLI flag or an HTTP
field: the front ends map ``parameter`` and ``related`` (the other parameters a hint mentions) to their own words.

Two kinds of failure: the input is wrong (:class:`InvalidInput`, :class:`UnknownName`, :class:`OutputExists`,
:class:`OutputError`, :class:`ServerError`), or the input is fine but the motion it asks for is infeasible for the
arm (:class:`TrajectoryError`: unreachable, singular, branch lost, joint limit exceeded). The CLI exits with 2 for
the first kind and 1 for the second.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


class LoopkinError(Exception):
    """Base class of every error loopkin raises on purpose.

    ``parameter`` names the input at fault (an API argument) when there is one; ``related`` names the other
    parameters the message's hint suggests changing.
    """

    def __init__(self, message: str, *, parameter: str | None = None, related: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.parameter = parameter
        self.related = tuple(related)

    @property
    def message(self) -> str:
        return str(self.args[0])

    @property
    def slower_arm(self) -> str | None:
        """The arm whose motion a lower speed can make feasible (a velocity, acceleration, jerk or effort limit
        exceeded: :class:`JointLimitExceeded`); None for every other failure (a slower loop does not change joint
        positions, reach or singularities)."""
        return None


class InvalidInput(LoopkinError, ValueError):
    """An input is malformed: wrong shape, not finite, not positive, out of its range."""

    def __init__(self, parameter: str, problem: str, valid: str, *, related: Sequence[str] = ()) -> None:
        super().__init__(f"{parameter}: {problem}; expected {valid}", parameter=parameter, related=related)
        self.problem = problem
        self.valid = valid


class DegenerateCorner(InvalidInput):
    """B, M, E do not define a corner a loop can be fitted to (coincident or collinear points)."""


class TooManySamples(InvalidInput):
    """The requested sampling would produce more samples than loopkin allows."""


class UnknownName(LoopkinError, KeyError):
    """A name (arm, branch, frame) is not one of those that exist; ``available`` lists them."""

    def __init__(self, parameter: str, name: str, available: Sequence[str]) -> None:
        choices = ", ".join(available)
        super().__init__(f"{parameter}: unknown {parameter} {name!r}; choose one of: {choices}", parameter=parameter)
        self.name = name
        self.available = tuple(available)

    def __str__(self) -> str:  # KeyError would otherwise print the repr of the message
        return self.message


class UnknownArm(UnknownName):
    """The arm name is not in the registry."""


class UnknownBranch(UnknownName):
    """The IK branch name is not one the arm has."""


class UnknownFrame(UnknownName):
    """A frame name is not in the Pinocchio model."""


class TrajectoryError(LoopkinError):
    """A failure tied to one sample of a trajectory: ``sample`` index and time ``t`` [s]."""

    def __init__(
        self, message: str, *, sample: int, t: float, parameter: str | None = None, related: Sequence[str] = ()
    ) -> None:
        super().__init__(message, parameter=parameter, related=related)
        self.sample = sample
        self.t = t


class UnreachablePoint(TrajectoryError):
    """A tool position lies outside the arm's workspace; ``distance`` [m] is how far out it lies."""

    def __init__(self, *, arm: str, sample: int, t: float, point: Sequence[float], distance: float) -> None:
        x, y, z = (float(c) for c in point)
        super().__init__(
            f"path: {arm} cannot reach sample {sample} at t={t:.6g} s, point ({x:.6g}, {y:.6g}, {z:.6g}) m is "
            f"{distance:.3g} m outside its workspace; move the base or the path closer",
            sample=sample,
            t=t,
            parameter="path",
            related=("base", "path"),
        )
        self.arm = arm
        self.point = (x, y, z)
        self.distance = distance


class SingularConfiguration(TrajectoryError):
    """The tool Jacobian is (near) singular at a sample; ``condition`` is its condition number."""

    def __init__(self, *, arm: str, sample: int, t: float, condition: float, limit: float) -> None:
        super().__init__(
            f"path: {arm} is near a singular configuration at sample {sample}, t={t:.6g} s (Jacobian condition "
            f"number {condition:.3g} > {limit:.3g}); move the base or the path away from the singularity",
            sample=sample,
            t=t,
            parameter="path",
            related=("base", "path"),
        )
        self.arm = arm
        self.condition = condition
        self.limit = limit


class BranchLost(TrajectoryError):
    """The chosen IK branch cannot be kept along the path (it merges with another one at a sample)."""

    def __init__(self, *, arm: str, branch: str, sample: int, t: float, detail: str) -> None:
        super().__init__(
            f"branch: {arm} cannot keep branch {branch!r} at sample {sample}, t={t:.6g} s ({detail}); "
            "choose another branch or move the path",
            sample=sample,
            t=t,
            parameter="branch",
            related=("branch", "path"),
        )
        self.arm = arm
        self.branch = branch


#: What can bring each limited quantity back inside its limit (the hint of :class:`JointLimitExceeded`) and the
#: parameters it names. Along a fixed path, joint velocities scale with v_max, accelerations with v_max², jerks with
#: v_max³; positions do not depend on v_max, and the gravity part of the effort does not either.
LIMIT_HINTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "position": ("a slower loop does not change joint positions: move the path or the base", ("path", "base")),
    "velocity": (
        "joint velocities scale with the loop speed: lower vmax, or move the path or the base",
        ("vmax", "path", "base"),
    ),
    "acceleration": (
        "joint accelerations scale with vmax²: lower vmax or make the loop larger (delta or radius)",
        ("vmax", "delta", "radius"),
    ),
    "jerk": (
        "joint jerks scale with vmax³: lower vmax or make the loop larger (delta or radius)",
        ("vmax", "delta", "radius"),
    ),
    "effort": (
        "lower vmax (the inertial part scales with vmax²) or move the base or the path (the gravity part "
        "does not depend on vmax)",
        ("vmax", "base", "path"),
    ),
}


class IKNotConverged(TrajectoryError):
    """The numerical IK did not reach a sample's target within its tolerances (``position_error`` [m],
    ``orientation_error`` [rad] left)."""

    def __init__(self, *, arm: str, sample: int, t: float, position_error: float, orientation_error: float) -> None:
        super().__init__(
            f"path: {arm} numerical IK did not converge at sample {sample}, t={t:.6g} s (left {position_error:.3g} m"
            f", {orientation_error:.3g} rad); the pose may be out of reach or past a joint singularity — move the "
            "base or the path, or choose another orientation",
            sample=sample,
            t=t,
            parameter="path",
        )
        self.arm = arm
        self.position_error = position_error
        self.orientation_error = orientation_error


class JointLimitExceeded(TrajectoryError):
    """A joint position, velocity, acceleration, jerk or effort exceeds its limit at a sample; the hint fits the
    quantity (:data:`LIMIT_HINTS`)."""

    def __init__(
        self, *, arm: str, joint: str, quantity: str, sample: int, t: float, value: float, limit: float
    ) -> None:
        hint, related = LIMIT_HINTS.get(quantity, ("move the path or the base", ("path", "base")))
        super().__init__(
            f"path: {arm} joint {joint} {quantity} {value:.6g} exceeds its limit {limit:.6g} at sample {sample}, "
            f"t={t:.6g} s; {hint}",
            sample=sample,
            t=t,
            parameter="path",
            related=related,
        )
        self.arm = arm
        self.joint = joint
        self.quantity = quantity
        self.value = value
        self.limit = limit

    @property
    def slower_arm(self) -> str | None:
        """The arm, unless the limit is a position one (joint positions do not depend on the speed)."""
        return None if self.quantity == "position" else self.arm


class JerkImpulse(JointLimitExceeded):
    """A joint's acceleration jumps (an impulse in jerk, not a large number) while the joint has a finite jerk
    limit: no speed avoids it. ``jump`` is the size of the jump in acceleration [rad/s² or m/s²]."""

    def __init__(self, *, arm: str, joint: str, sample: int, t: float, jump: float, limit: float) -> None:
        TrajectoryError.__init__(
            self,
            f"path: {arm} joint {joint} acceleration jumps by {jump:.6g} at t={t:.6g} s, an impulse in jerk, "
            f"while its jerk limit is {limit:.6g}; no speed avoids it: use a corner whose acceleration is continuous "
            "(clothoid transitions, or a stop) at a speed the limits allow (the fastest feasible speed says which), "
            "or a limits file without a jerk limit",
            sample=sample,
            t=t,
            parameter="path",
            related=("transition", "corner", "vmax", "limits"),
        )
        self.arm = arm
        self.joint = joint
        self.quantity = "jerk"
        self.value = math.inf
        self.limit = limit
        self.jump = jump


class OutputExists(LoopkinError):
    """An output path already holds something the user made; loopkin does not overwrite it unasked."""

    def __init__(
        self,
        parameter: str,
        path: str,
        hint: str = "choose another path or allow overwriting",
        related: tuple[str, ...] = ("force",),
    ) -> None:
        super().__init__(f"{parameter}: {path} already exists; {hint}", parameter=parameter, related=related)
        self.path = path


class OutputError(LoopkinError):
    """An output could not be written (read-only folder, full disk, file-size limit…): ``path`` and the OS
    ``reason``. Nothing was left at the path or beside it."""

    def __init__(self, parameter: str, path: str, reason: str) -> None:
        super().__init__(f"{parameter}: cannot write {path}: {reason}", parameter=parameter)
        self.path = path
        self.reason = reason


class ServerError(LoopkinError):
    """The meshcat server could not be started, did not answer, or died."""

    def __init__(self, message: str) -> None:
        super().__init__(message, parameter="zmq_url", related=("zmq_url",))
